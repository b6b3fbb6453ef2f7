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
    /// Half-heights of error bars, one per point (empty: none).
    pub bars: Vec<f64>,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            name: name.into(),
            points,
            style,
            bars: Vec::new(),
        }
    }

    /// The same series with an error bar of half-height `bars[i]` at point i.
    pub fn with_bars(self, bars: Vec<f64>) -> Self {
        Self { bars, ..self }
    }

    /// A dashed guide y = y₀ (x/x₀)^k through `anchor` = (x₀, y₀), drawn over [lo, hi]
    /// (a slope on log-log axes).
    pub fn power_guide(label: &str, k: i32, anchor: (f64, f64), lo: f64, hi: f64) -> Self {
        let (x0, y0) = anchor;
        let y = |x: f64| y0 * (x / x0).powi(k);
        Self::new(label, vec![(lo, y(lo)), (hi, y(hi))], Style::Dashed)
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

    /// The same axes with a log scale on x and/or y.
    pub fn logs(self, log_x: bool, log_y: bool) -> Self {
        Self {
            log_x,
            log_y,
            ..self
        }
    }
}

/// Black, then Tableau's 10 colours and their light companions (tab20), so a figure of up to
/// 21 series never repeats a colour.
const PALETTE: [RGBColor; 21] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(255, 152, 150),
    RGBColor(174, 199, 232),
    RGBColor(152, 223, 138),
    RGBColor(197, 176, 213),
    RGBColor(255, 187, 120),
    RGBColor(196, 156, 148),
    RGBColor(158, 218, 229),
    RGBColor(247, 182, 210),
    RGBColor(199, 199, 199),
    RGBColor(219, 219, 141),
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
        match s.style {
            Style::Line | Style::LinePoints => {
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
                if matches!(s.style, Style::LinePoints) {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                        .map_err(|e| e.to_string())?;
                }
            }
            Style::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(1)))
                    .map_err(|e| e.to_string())?;
            }
            Style::Points => {
                chart
                    .draw_series(pts.iter().map(|&p| Cross::new(p, 4, c.stroke_width(2))))
                    .map_err(|e| e.to_string())?;
            }
        }
        // A bar below zero would leave a log axis: it stops at a tenth of its point.
        let bars = s
            .points
            .iter()
            .zip(&s.bars)
            .filter(|(p, b)| p.0.is_finite() && p.1.is_finite() && **b > 0.0);
        chart
            .draw_series(bars.map(|(&(x, y), &b)| {
                PathElement::new(
                    vec![(x, (y - b).max(0.1 * y)), (x, y + b)],
                    c.stroke_width(1),
                )
            }))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Rows of legend entries (sample glyph and name) that fit in `width` pixels.
fn legend_rows(series: &[Series], width: i32) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = vec![vec![]];
    let mut x = 0;
    for (k, s) in series.iter().enumerate() {
        let w = 34 + 7 * s.name.chars().count() as i32;
        if x + w > width && !rows[rows.len() - 1].is_empty() {
            rows.push(vec![]);
            x = 0;
        }
        x += w;
        rows.last_mut().map(|r| r.push(k));
    }
    rows
}

/// The legend, drawn in its own strip below the plot so it never covers the data.
fn legend_on(
    area: &DrawingArea<SVGBackend, Shift>,
    series: &[Series],
) -> std::result::Result<(), String> {
    let width = area.dim_in_pixel().0 as i32 - 24;
    let font = ("sans-serif", 13).into_font().color(&BLACK);
    for (row, keys) in legend_rows(series, width).iter().enumerate() {
        let (mut x, y) = (16, 10 + 20 * row as i32);
        for &k in keys {
            let (s, c) = (&series[k], PALETTE[k % PALETTE.len()]);
            let e =
                |r: std::result::Result<(), DrawingAreaErrorKind<_>>| r.map_err(|e| e.to_string());
            match s.style {
                Style::Points => e(area.draw(&Cross::new((x + 8, y), 4, c.stroke_width(2))))?,
                Style::Dashed => e(area.draw(&PathElement::new(
                    vec![(x, y), (x + 18, y)],
                    c.stroke_width(1),
                )))?,
                Style::Line | Style::LinePoints => e(area.draw(&PathElement::new(
                    vec![(x, y), (x + 18, y)],
                    c.stroke_width(2),
                )))?,
            }
            if matches!(s.style, Style::LinePoints) {
                e(area.draw(&Circle::new((x + 9, y), 3, c.filled())))?;
            }
            e(area.draw(&Text::new(s.name.clone(), (x + 24, y - 7), font.clone())))?;
            x += 34 + 7 * s.name.chars().count() as i32;
        }
    }
    Ok(())
}

/// Height of the legend strip under a chart of `width` pixels.
fn legend_height(series: &[Series], width: u32) -> u32 {
    12 + 20 * legend_rows(series, width as i32 - 24).len() as u32
}

/// A filled rectangle of a map: its x and y extents and a value in [0, 1], coloured from
/// dark blue (0) to yellow (1).
#[derive(Clone, Debug)]
pub struct Cell {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub value: f64,
}

fn chart_on(
    area: &DrawingArea<SVGBackend, Shift>,
    axes: &Axes,
    series: &[Series],
) -> std::result::Result<(), String> {
    chart_with_cells(area, axes, &[], series)
}

/// A chart whose cells are drawn under its series; the ranges cover both.
fn chart_with_cells(
    area: &DrawingArea<SVGBackend, Shift>,
    axes: &Axes,
    cells: &[Cell],
    series: &[Series],
) -> std::result::Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let (root, strip) = area.split_vertically(h - legend_height(series, w));
    legend_on(&strip, series)?;
    let root = &root;
    let corners = |f: fn(&Cell) -> (f64, f64)| {
        cells.iter().flat_map(move |c| {
            let (a, b) = f(c);
            [a, b]
        })
    };
    let xr = range(
        series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .chain(corners(|c| c.x)),
        axes.log_x,
    );
    let yr = range(
        series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(corners(|c| c.y)),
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
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(cells.iter().map(|c| {
                    Rectangle::new([(c.x.0, c.y.0), (c.x.1, c.y.1)], ramp(c.value).filled())
                }))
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

/// A tick label with at most four significant digits (log axes otherwise print the full
/// binary expansion, 0.30000000000000004).
fn tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.1e}")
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
    render(path, (720, 440 + legend_height(series, 720)), |root| {
        chart_on(root, axes, series)
    })
}

/// A map: coloured cells (see [`Cell`]) with line series drawn over them.
pub fn map_chart(path: &Path, axes: &Axes, cells: &[Cell], series: &[Series]) -> Result<()> {
    render(path, (720, 480 + legend_height(series, 720)), |root| {
        chart_with_cells(root, axes, cells, series)
    })
}

/// Two charts side by side (for a pair of centreline profiles).
pub fn line_chart_pair(
    path: &Path,
    left: (&Axes, &[Series]),
    right: (&Axes, &[Series]),
) -> Result<()> {
    let h = legend_height(left.1, 600).max(legend_height(right.1, 600));
    render(path, (1200, 440 + h), |root| {
        let (a, b) = root.split_horizontally(600);
        chart_on(&a, left.0, left.1)?;
        chart_on(&b, right.0, right.1)
    })
}

type Square<'a> = ChartContext<
    'a,
    SVGBackend<'a>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Axes x/L, y/L over the unit square (a small margin round it), for particle figures.
fn unit_square<'a>(
    area: &DrawingArea<SVGBackend<'a>, Shift>,
    title: &str,
) -> std::result::Result<Square<'a>, String> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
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
    Ok(chart)
}

/// Velocity vectors (x, y, u, v) on the unit square, arrows scaled so the longest is `len`.
pub fn quiver(path: &Path, title: &str, arrows: &[[f64; 4]], len: f64) -> Result<()> {
    let vmax = arrows
        .iter()
        .map(|a| a[2].hypot(a[3]))
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    render(path, (640, 640), |root| {
        let mut chart = unit_square(root, title)?;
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

/// A colour for t in [0, 1]: dark blue through teal to yellow (viridis-like, by hand, so
/// plotters needs no colormap feature).
fn ramp(t: f64) -> RGBColor {
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let (i, f) = (
        (x.floor() as usize).min(stops.len() - 2),
        x - x.floor().min((stops.len() - 2) as f64),
    );
    let (a, b) = (stops[i], stops[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The speed |u|/U of each particle (x, y, u, v on the unit square) as a square of side
/// `dx`, with a colour bar from 0 to the largest speed.
pub fn speed_map(path: &Path, title: &str, particles: &[[f64; 4]], dx: f64) -> Result<()> {
    let speed = |p: &[f64; 4]| p[2].hypot(p[3]);
    let vmax = particles
        .iter()
        .map(speed)
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    render(path, (760, 640), |root| {
        let (plot, bar) = root.split_horizontally(640);
        let mut chart = unit_square(&plot, title)?;
        let h = 0.5 * dx;
        chart
            .draw_series(particles.iter().map(|p| {
                let c = ramp(speed(p) / vmax);
                Rectangle::new([(p[0] - h, p[1] - h), (p[0] + h, p[1] + h)], c.filled())
            }))
            .map_err(|e| e.to_string())?;
        // Colour bar in pixels: 64 bands from 0 (bottom) to vmax (top), labelled at fifths.
        let (top, bottom, x0) = (52, 588, 12);
        let font = ("sans-serif", 12).into_font().color(&BLACK);
        let e = |r: std::result::Result<(), DrawingAreaErrorKind<_>>| r.map_err(|e| e.to_string());
        let n = 64;
        for k in 0..n {
            let y = |k: i32| bottom - (bottom - top) * k / n;
            let c = ramp((k as f64 + 0.5) / n as f64);
            e(bar.draw(&Rectangle::new(
                [(x0, y(k + 1)), (x0 + 24, y(k))],
                c.filled(),
            )))?;
        }
        for q in 0..=5 {
            let y = bottom - (bottom - top) * q / 5;
            let label = format!("{:.2}", vmax * q as f64 / 5.0);
            e(bar.draw(&PathElement::new(
                vec![(x0 + 24, y), (x0 + 29, y)],
                BLACK.stroke_width(1),
            )))?;
            e(bar.draw(&Text::new(label, (x0 + 32, y - 6), font.clone())))?;
        }
        e(bar.draw(&Text::new("|u|/U", (x0, top - 24), font.clone())))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn ticks_are_short() {
        let t = super::tick;
        assert_eq!(t(0.30000000000000004), "0.3");
        assert_eq!(t(0.25), "0.25");
        assert_eq!(t(2.0), "2");
        assert_eq!(t(1234.4), "1234");
        assert_eq!(t(12.345), "12.35");
        assert_eq!(t(0.0), "0");
        assert_eq!(t(2.5e-5), "2.5e-5");
        assert_eq!(t(-0.125), "-0.125");
    }
}
