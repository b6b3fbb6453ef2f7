//! The files of `sphbench run`: summary.json, centerline_u.csv (y,u,u_ref),
//! centerline_v.csv (x,v,v_ref), field.csv and SVG figures, written into a (staged) folder.

use std::fmt::Write as _;
use std::path::Path;

use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::metrics::ProfileRow;
use crate::run::{Profiles, RunResult};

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
    std::fs::write(p.join("field.csv"), field_csv(&res.fields))?;
    if let Some(state) = &res.end_state {
        std::fs::write(p.join("state.csv"), state.to_csv())?;
    }
    std::fs::write(
        p.join("series.csv"),
        series_csv(&res.series, res.time_unit, res.velocity_scale),
    )?;
    let pr = &res.profiles;
    if !pr.u_line.is_empty() {
        std::fs::write(
            p.join("centerline_u.csv"),
            profile_csv(&pr.u_line, "y", "u"),
        )?;
        std::fs::write(
            p.join("centerline_v.csv"),
            profile_csv(&pr.v_line, "x", "v"),
        )?;
        let sph = "SPH, window mean (129 points)";
        let (title, label) = (run_title(res), &res.reference_label);
        centerlines_svg(&p.join("centerlines.svg"), &title, pr, label, sph)?;
    }
    if let Some((t, rows)) = res.fields.last() {
        let arrows: Vec<[f64; 4]> = rows.iter().map(|r| [r[0], r[1], r[2], r[3]]).collect();
        svg::quiver(
            &p.join("velocity_field.svg"),
            &format!(
                "velocity vectors, {} nx = {}, t = {t:.3}",
                res.scene, res.nx
            ),
            &arrows,
            1.2 / res.nx as f64,
        )?;
        // Particles are on the lattice spacing Δx = L / nx at the start; squares of that side
        // tile the box without overlap, so the colour field reads like a contour plot.
        svg::speed_map(
            &p.join("speed.svg"),
            &format!("speed |u|/U, {} nx = {}, t = {t:.3}", res.scene, res.nx),
            &arrows,
            1.0 / res.nx as f64,
        )?;
    }
    Ok(())
}

/// A run's figure title: problem, variant and resolution.
pub fn run_title(res: &RunResult) -> String {
    format!("{} / {} / nx = {}", res.scene, res.variant, res.nx)
}

/// The two centrelines `pr` against their reference (and Ghia's points where there are
/// some); `sph` labels the particle values.
pub fn centerlines_svg(
    path: &Path,
    title: &str,
    pr: &Profiles,
    reference_label: &str,
    sph: &str,
) -> Result<()> {
    let ax = Axes::linear;
    let lines = |rows: &[ProfileRow],
                 reference: &[(f64, f64)],
                 marks: &[(f64, f64)],
                 values: &[(f64, f64)]| {
        let mut s = if reference.is_empty() {
            profile_series(rows, "SPH at the scored points", reference_label)
        } else {
            vec![Series::new(
                reference_label,
                reference.to_vec(),
                Style::Line,
            )]
        };
        if !marks.is_empty() {
            s.push(Series::new(
                "Ghia et al. (1982)",
                marks.to_vec(),
                Style::Points,
            ));
        }
        s.push(Series::new(sph, values.to_vec(), Style::Line));
        s
    };
    svg::line_chart_pair(
        path,
        (
            &ax(&format!("u on x = 0.5, {title}"), "y/L", "u/U"),
            &lines(&pr.u_line, &pr.u_ref_dense, &pr.u_marks, &pr.u_dense),
        ),
        (
            &ax(&format!("v on y = 0.5, {title}"), "x/L", "v/U"),
            &lines(&pr.v_line, &pr.v_ref_dense, &pr.v_marks, &pr.v_dense),
        ),
    )?;
    Ok(())
}

/// field.csv: t (time unit), x/L, y/L, u/U, v/U and the exact u_ref, v_ref (empty without
/// an exact field), the fluid particles at every scored time (transient cases) or at the end.
pub fn field_csv(fields: &[(f64, Vec<[f64; 6]>)]) -> String {
    let mut out = String::from("t,x,y,u,v,u_ref,v_ref\n");
    let num = |x: f64| {
        if x.is_finite() {
            x.to_string()
        } else {
            String::new()
        }
    };
    for (t, rows) in fields {
        for r in rows {
            let _ = writeln!(
                out,
                "{t},{},{},{},{},{},{}",
                r[0],
                r[1],
                r[2],
                r[3],
                num(r[4]),
                num(r[5])
            );
        }
    }
    out
}

/// series.csv: the diagnostics series, t in the run's time unit (summary.json's
/// `time_unit`), the kinetic energy per unit mass in U², speeds in U.
pub fn series_csv(series: &[crate::driver::Sample], time_unit: f64, u0: f64) -> String {
    let mut out = String::from(
        "t,step,kinetic_energy,min_pair_over_dx,mean_nn_over_dx,close_fraction,kernel_sum_dev,density_dev,density_rms,density_spread,max_speed,viscous_iterations_per_step\n",
    );
    let mut last = (0u64, 0u64);
    for s in series {
        // Krylov iterations per step since the previous sample (0 with the explicit step).
        let (di, ds) = (s.viscous_iterations - last.0, s.step.saturating_sub(last.1));
        last = (s.viscous_iterations, s.step);
        let per_step = if ds > 0 { di as f64 / ds as f64 } else { 0.0 };
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            s.t / time_unit,
            s.step,
            s.ke / (u0 * u0),
            s.min_pair,
            s.mean_nn,
            s.close,
            s.kernel_sum,
            s.density_dev,
            s.density_rms,
            s.density_spread,
            s.max_speed,
            per_step
        );
    }
    out
}
