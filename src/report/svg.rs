//! SVG figures with plotters (SVG backend, no system fonts: the viewer renders the text).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Style {
    Line,
    Dashed,
    Points,
    LinePoints,
}

/// One named series of (x, y) points.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            name: name.into(),
            points,
            style,
        }
    }
}

/// Axes of a chart.
#[derive(Clone, Debug)]
pub struct Axes {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
}

impl Axes {
    /// Linear axes with a title and labels.
    pub fn linear(title: impl Into<String>, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x: false,
            log_y: false,
        }
    }
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-12);
        (lo - pad, hi + pad)
    }
}

fn draw_series<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    series: &[Series],
) -> std::result::Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    for (k, s) in series.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let legend = |c: RGBColor| {
            move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
        };
        match s.style {
            Style::Line | Style::LinePoints => {
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(s.name.clone())
                    .legend(legend(c));
                if matches!(s.style, Style::LinePoints) {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                        .map_err(|e| e.to_string())?;
                }
            }
            Style::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(1)))
                    .map_err(|e| e.to_string())?
                    .label(s.name.clone())
                    .legend(legend(c));
            }
            Style::Points => {
                chart
                    .draw_series(pts.iter().map(|&p| Cross::new(p, 4, c.stroke_width(2))))
                    .map_err(|e| e.to_string())?
                    .label(s.name.clone())
                    .legend(move |(x, y)| Cross::new((x + 8, y), 4, c.stroke_width(2)));
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| e.to_string())
}

fn chart_on(
    root: &DrawingArea<SVGBackend, Shift>,
    axes: &Axes,
    series: &[Series],
) -> std::result::Result<(), String> {
    let xr = range(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
        axes.log_x,
    );
    let yr = range(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        axes.log_y,
    );
    let mut b = ChartBuilder::on(root);
    b.caption(&axes.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64);
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(axes.x_label.as_str())
                .y_desc(axes.y_label.as_str())
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| e.to_string())?;
            draw_series(&mut chart, series)
        }};
    }
    match (axes.log_x, axes.log_y) {
        (false, false) => finish!(b.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)),
        (true, true) => {
            finish!(b.build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale()))
        }
        (true, false) => finish!(b.build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1)),
        (false, true) => finish!(b.build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale())),
    }
}

/// Writes an SVG string through a temporary file (atomic, like every other output).
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> std::result::Result<(), String>,
) -> Result<()> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        draw(&root).map_err(|e| plot_err(path, e))?;
        root.present().map_err(|e| plot_err(path, e))?;
    }
    crate::output::write_atomic(path, buf.as_bytes()).map_err(Error::Io)
}

/// A line chart.
pub fn line_chart(path: &Path, axes: &Axes, series: &[Series]) -> Result<()> {
    render(path, (720, 480), |root| chart_on(root, axes, series))
}

/// Two charts side by side (for a pair of centreline profiles).
pub fn line_chart_pair(
    path: &Path,
    left: (&Axes, &[Series]),
    right: (&Axes, &[Series]),
) -> Result<()> {
    render(path, (1200, 480), |root| {
        let (a, b) = root.split_horizontally(600);
        chart_on(&a, left.0, left.1)?;
        chart_on(&b, right.0, right.1)
    })
}

/// Velocity vectors (x, y, u, v) on the unit square, arrows scaled so the longest is `len`.
pub fn quiver(path: &Path, title: &str, arrows: &[[f64; 4]], len: f64) -> Result<()> {
    let vmax = arrows
        .iter()
        .map(|a| a[2].hypot(a[3]))
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    render(path, (640, 640), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(-0.02..1.02, -0.02..1.02)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("x/L")
            .y_desc("y/L")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| e.to_string())?;
        let c = RGBColor(31, 119, 180);
        chart
            .draw_series(arrows.iter().map(|a| {
                let s = len / vmax;
                let (x1, y1) = (a[0] + s * a[2], a[1] + s * a[3]);
                // Arrow head: two short strokes at ±25° from the shaft.
                let (dx, dy) = (x1 - a[0], y1 - a[1]);
                let hl = 0.3;
                let rot =
                    |c: f64, s: f64| (x1 - hl * (c * dx - s * dy), y1 - hl * (s * dx + c * dy));
                let (ca, sa) = (0.906, 0.423);
                PathElement::new(
                    vec![(a[0], a[1]), (x1, y1), rot(ca, sa), (x1, y1), rot(ca, -sa)],
                    c.stroke_width(1),
                )
            }))
            .map_err(|e| e.to_string())?;
        Ok(())
    })
}
