//! The files of `sphbench run`: summary.json, centerline_u.csv (y,u,u_ref),
//! centerline_v.csv (x,v,v_ref), field.csv and SVG figures, written into a (staged) folder.

use std::fmt::Write as _;
use std::path::Path;

use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::metrics::ProfileRow;
use crate::run::RunResult;

/// CSV text of a profile with the given column names. Values are written in Rust's
/// shortest round-trip form, so a recomputation from the file reproduces the norms exactly.
pub fn profile_csv(rows: &[ProfileRow], s: &str, val: &str) -> String {
    let mut out = format!("{s},{val},{val}_ref\n");
    for r in rows {
        let reference = r.reference.map(|x| x.to_string()).unwrap_or_default();
        let _ = writeln!(out, "{},{},{}", r.s, r.value, reference);
    }
    out
}

/// Series of a profile against its reference.
pub fn profile_series(rows: &[ProfileRow], label: &str, ref_label: &str) -> Vec<Series> {
    vec![
        Series::new(
            ref_label,
            rows.iter()
                .filter_map(|r| Some((r.s, r.reference?)))
                .collect(),
            Style::Points,
        ),
        Series::new(
            label,
            rows.iter().map(|r| (r.s, r.value)).collect(),
            Style::LinePoints,
        ),
    ]
}

/// Writes every file of a run into `p` (the caller's staging folder).
pub fn write_run(p: &Path, res: &RunResult) -> Result<()> {
    let summary =
        serde_json::to_string_pretty(res).map_err(|e| std::io::Error::other(e.to_string()))?;
    std::fs::write(p.join("summary.json"), summary + "\n")?;
    std::fs::write(p.join("field.csv"), field_csv(&res.field))?;
    if !res.u_line.is_empty() {
        std::fs::write(
            p.join("centerline_u.csv"),
            profile_csv(&res.u_line, "y", "u"),
        )?;
        std::fs::write(
            p.join("centerline_v.csv"),
            profile_csv(&res.v_line, "x", "v"),
        )?;
        let title = format!("{} / {} / nx = {}", res.scene, res.variant, res.nx);
        let ax = Axes::linear;
        svg::line_chart_pair(
            &p.join("centerlines.svg"),
            (
                &ax(&format!("u on x = 0.5, {title}"), "y/L", "u/U"),
                &profile_series(&res.u_line, "SPH", &res.reference_label),
            ),
            (
                &ax(&format!("v on y = 0.5, {title}"), "x/L", "v/U"),
                &profile_series(&res.v_line, "SPH", &res.reference_label),
            ),
        )?;
    }
    if !res.field.is_empty() {
        svg::quiver(
            &p.join("velocity_field.svg"),
            &format!("velocity vectors, {} nx = {}", res.scene, res.nx),
            &res.field,
            0.6 / res.nx as f64 * 2.0,
        )?;
    }
    Ok(())
}

/// field.csv: final particle positions and velocities (non-dimensional).
pub fn field_csv(field: &[[f64; 4]]) -> String {
    let mut out = String::from("x,y,u,v\n");
    for f in field {
        let _ = writeln!(out, "{},{},{},{}", f[0], f[1], f[2], f[3]);
    }
    out
}
