//! reports/convergence.md and its figures, rendered from the study's runs and table.

use std::fmt::Write as _;
use std::path::Path;

use super::run_output::profile_series;
use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::metrics::observed_order;
use crate::run::RunResult;
use crate::study::hdx_sweep::SweepRun;
use crate::variant::KernelKind;

fn fmt(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.3e}")).unwrap_or_else(|| "—".into())
}

/// The error a run is ranked by: the field error where there is an exact field, else the
/// mean of the u and v centreline errors.
pub fn primary_error(r: &RunResult) -> Option<f64> {
    match r.errors.field_rms {
        Some(e) => Some(e),
        None => Some(0.5 * (r.errors.u_rms? + r.errors.v_rms?)),
    }
}

fn order_cell(
    prev: Option<&RunResult>,
    r: &RunResult,
    e: &dyn Fn(&RunResult) -> Option<f64>,
) -> String {
    match prev.and_then(|p| observed_order(p.nx, e(p)?, r.nx, e(r)?)) {
        Some(p) => format!("{p:.2}"),
        None => "—".into(),
    }
}

fn scene_table(out: &mut String, runs: &[&RunResult]) {
    out.push_str("| variant | nx | fluid + wall | h/Δx | Δt (s) | steps | t_end | wall s | status | field RMS | u RMS | v RMS | order field | order u | order v |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (k, r) in runs.iter().enumerate() {
        let prev = (k > 0 && runs[k - 1].variant == r.variant).then(|| runs[k - 1]);
        let _ = writeln!(
            out,
            "| {} | {} | {} + {} | {} | {:.3e} | {} | {:.3} | {:.1} | {} | {} | {} | {} | {} | {} | {} |",
            r.variant,
            r.nx,
            r.n_fluid,
            r.n_wall,
            r.h_over_dx,
            r.dt,
            r.steps,
            r.simulated_time_scaled,
            r.wall_seconds,
            r.termination.label(),
            fmt(r.errors.field_rms),
            fmt(r.errors.u_rms),
            fmt(r.errors.v_rms),
            order_cell(prev, r, &|r| r.errors.field_rms),
            order_cell(prev, r, &|r| r.errors.u_rms),
            order_cell(prev, r, &|r| r.errors.v_rms),
        );
    }
}

/// Variants of a scene in first-seen order.
fn variant_names<'a>(runs: &[&'a RunResult]) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for r in runs {
        if !v.contains(&r.variant.as_str()) {
            v.push(&r.variant);
        }
    }
    v
}

/// Ranking by the scene error at every resolution, ordered at the largest resolution that
/// every variant ran (the headline resolutions of a few variants are columns too); failed
/// runs last.
fn ranking(out: &mut String, runs: &[&RunResult]) {
    let names = variant_names(runs);
    let mut nxs: Vec<usize> = runs.iter().map(|r| r.nx).collect();
    nxs.sort_unstable();
    nxs.dedup();
    let common = nxs
        .iter()
        .copied()
        .filter(|&n| {
            names
                .iter()
                .all(|v| runs.iter().any(|r| r.nx == n && r.variant == *v))
        })
        .max();
    let Some(nrank) = common.or(nxs.last().copied()) else {
        return;
    };
    let at = |v: &str, n: usize| runs.iter().find(|r| r.variant == v && r.nx == n);
    let key = |v: &str| at(v, nrank).and_then(|r| primary_error(r));
    let mut order = names.clone();
    order.sort_by(|a, b| match (key(a), key(b)) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => a.cmp(b),
    });
    let _ = writeln!(
        out,
        "\nRanking by {} at each resolution, ordered at nx = {nrank} (failed runs last; — : not run or failed):\n",
        if runs[0].errors.field_rms.is_some() {
            "the field RMS error"
        } else {
            "the mean of the u and v RMS errors"
        }
    );
    out.push_str("| rank | variant |");
    for n in &nxs {
        let _ = write!(out, " nx = {n} |");
    }
    let _ = writeln!(out, " wall s at {nrank} | status at {nrank} |");
    out.push_str(&"|---".repeat(nxs.len() + 4));
    out.push_str("|\n");
    for (k, v) in order.iter().enumerate() {
        let _ = write!(out, "| {} | {v} |", k + 1);
        for &n in &nxs {
            let _ = write!(out, " {} |", fmt(at(v, n).and_then(|r| primary_error(r))));
        }
        match at(v, nrank) {
            Some(r) => {
                let _ = writeln!(out, " {:.1} | {} |", r.wall_seconds, r.termination.label());
            }
            None => out.push_str(" — | not run |\n"),
        }
    }
}

/// Work-precision: wall-clock seconds against the scene error, one line per variant through
/// its resolutions; returns the figure and the variant that reaches twice the smallest error
/// of any run in the least time.
fn work_precision(
    dir: &Path,
    scene: &str,
    runs: &[&RunResult],
) -> Result<Option<(String, String)>> {
    let mut series = Vec::new();
    let mut best: Vec<(f64, f64, &str)> = Vec::new();
    for v in variant_names(runs) {
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| r.variant == v)
            .filter_map(|r| Some((primary_error(r)?, r.wall_seconds.max(1e-3))))
            .collect();
        if pts.is_empty() {
            continue;
        }
        best.extend(pts.iter().map(|p| (p.0, p.1, v)));
        series.push(Series::new(v, pts, Style::LinePoints));
    }
    if series.is_empty() {
        return Ok(None);
    }
    // Target: twice the smallest error any run reached.
    let target = 2.0 * best.iter().map(|b| b.0).fold(f64::INFINITY, f64::min);
    let fastest = best
        .iter()
        .filter(|b| b.0 <= target)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|b| format!("To reach an error of {target:.3e} (twice the smallest error of any run), `{}` needs the least time: {:.2} s (error {:.3e}).", b.2, b.1, b.0))
        .unwrap_or_default();
    let name = format!("work_precision_{}.svg", scene);
    let axes = Axes {
        title: format!("{}: work against precision", scene),
        x_label: "relative RMS error".into(),
        y_label: "wall-clock seconds".into(),
        log_x: true,
        log_y: true,
    };
    svg::line_chart(&dir.join(&name), &axes, &series)?;
    Ok(Some((name, fastest)))
}

fn error_figure(dir: &Path, scene: &str, runs: &[&RunResult]) -> Result<Option<String>> {
    let mut series = Vec::new();
    let mut all = Vec::new();
    for v in &variant_names(runs) {
        let rs: Vec<&&RunResult> = runs.iter().filter(|r| r.variant == *v).collect();
        let pts = |e: &dyn Fn(&RunResult) -> Option<f64>| {
            rs.iter()
                .filter_map(|r| Some((r.nx as f64, e(r)?)))
                .collect::<Vec<_>>()
        };
        if rs.iter().any(|r| r.errors.field_rms.is_some()) {
            let p = pts(&|r| r.errors.field_rms);
            all.extend(p.clone());
            series.push(Series::new(format!("{v}: field RMS"), p, Style::LinePoints));
        }
        for (name, e) in [
            (
                "u RMS",
                &(|r: &RunResult| r.errors.u_rms) as &dyn Fn(&RunResult) -> Option<f64>,
            ),
            ("v RMS", &|r: &RunResult| r.errors.v_rms),
        ] {
            let p = pts(e);
            all.extend(p.clone());
            series.push(Series::new(format!("{v}: {name}"), p, Style::LinePoints));
        }
    }
    series.retain(|s: &Series| !s.points.is_empty());
    let Some(&(x0, y0)) = all.iter().min_by(|a, b| a.0.total_cmp(&b.0)) else {
        return Ok(None);
    };
    let x1 = all.iter().map(|p| p.0).fold(x0, f64::max);
    for (slope, name) in [(1.0, "slope -1"), (2.0, "slope -2")] {
        series.push(Series::new(
            name,
            vec![(x0, y0), (x1, y0 * (x0 / x1).powf(slope))],
            Style::Dashed,
        ));
    }
    let name = format!("convergence_{}.svg", scene);
    let axes = Axes {
        title: format!("{}: error against resolution", scene),
        x_label: "nx (fluid particles per side)".into(),
        y_label: "relative RMS error".into(),
        log_x: true,
        log_y: true,
    };
    svg::line_chart(&dir.join(&name), &axes, &series)?;
    Ok(Some(name))
}

fn profile_figure(
    dir: &Path,
    scene: &str,
    runs: &[&RunResult],
    variant: &str,
) -> Result<Option<String>> {
    let rs: Vec<&&RunResult> = runs
        .iter()
        .filter(|r| r.variant == variant && !r.u_line.is_empty())
        .collect();
    let Some(first) = rs.first() else {
        return Ok(None);
    };
    let mut left = vec![profile_series(&first.u_line, "", &first.reference_label).remove(0)];
    let mut right = vec![profile_series(&first.v_line, "", &first.reference_label).remove(0)];
    for r in &rs {
        left.push(Series::new(
            format!("SPH nx = {}", r.nx),
            r.u_line.iter().map(|p| (p.s, p.value)).collect(),
            Style::Line,
        ));
        right.push(Series::new(
            format!("SPH nx = {}", r.nx),
            r.v_line.iter().map(|p| (p.s, p.value)).collect(),
            Style::Line,
        ));
    }
    let name = format!("profiles_{}_{variant}.svg", scene);
    let ax = Axes::linear;
    svg::line_chart_pair(
        &dir.join(&name),
        (
            &ax(format!("{}: u on x = 0.5 ({variant})", scene), "y/L", "u/U"),
            &left,
        ),
        (
            &ax(format!("{}: v on y = 0.5 ({variant})", scene), "x/L", "v/U"),
            &right,
        ),
    )?;
    Ok(Some(name))
}

/// Writes convergence.md and its SVGs into `dir`. `notes` is appended per scene (the
/// measured limits of the scheme), `command` is the command that regenerates the report.
pub fn write(
    dir: &Path,
    runs: &[RunResult],
    sweep: &[SweepRun],
    balances: &[(&str, crate::run::InitialBalance)],
    fd_vs_ghia: Option<(f64, f64)>,
    command: &str,
    env: &str,
) -> Result<()> {
    let mut out = String::new();
    out.push_str("# Convergence of the SPH variants\n\n");
    out.push_str("Each row is one run to a steady state (or its time cap, or a failure). Errors are relative RMS \
errors, velocities divided by the scene's velocity scale: for `stokes-mms` over all fluid particles (field) and on the \
two centrelines (u on x = 0.5, v on y = 0.5, 39 interior points); for the cavities at the reference's interior points \
(Ghia's 15 per line for Re = 100, the 127 interior nodes of the FD reference for Re = 1). The observed order is \
log(e₁/e₂)/log(nx₂/nx₁) between successive resolutions of the same variant. The full table is `convergence.csv`.\n\n");
    for scene in crate::problem::names() {
        let rs: Vec<&RunResult> = runs.iter().filter(|r| r.scene == scene).collect();
        if rs.is_empty() {
            continue;
        }
        let _ = writeln!(out, "## {}\n", scene);
        if let Some(r) = rs.first() {
            let _ = writeln!(
                out,
                "Reference: {}. Re = {}.\n",
                if r.reference.is_empty() {
                    r.reference_label.clone()
                } else {
                    r.reference.clone()
                },
                r.reynolds
            );
        }
        scene_table(&mut out, &rs);
        let failed: Vec<&&RunResult> = rs
            .iter()
            .filter(|r| !r.termination.reason().is_empty())
            .collect();
        if !failed.is_empty() {
            out.push_str("\nFailed runs:\n\n");
            for r in failed {
                let _ = writeln!(
                    out,
                    "- {} nx = {}: {}",
                    r.variant,
                    r.nx,
                    r.termination.reason()
                );
            }
        }
        if let Some(b) = balances.iter().find(|b| b.0 == scene) {
            let _ = writeln!(
                out,
                "\nWall-force balance of the paper variant at t = 0, nx = 40, fluid and lid at rest (`run::initial_balance`): \
the largest fluid acceleration is {:.3} c²/Δx, at (x, y) = ({:.4}, {:.4}); the Lennard-Jones scale D/r₀ is {:.2e} c²/Δx. \
At rest every force but the pressure term vanishes, so this is the pressure-gradient error of one wall row under the \
background pressure P = c²ρ: the LJ force, {:.0} times weaker, cannot hold it, and the first rows are accelerated to \
a good fraction of c within a few steps.",
                b.1.max_accel, b.1.at[0], b.1.at[1], b.1.lj_scale, b.1.max_accel / b.1.lj_scale
            );
        }
        if scene == "cavity-re100" {
            let best = rs
                .iter()
                .filter(|r| r.errors.u_rms.is_some())
                .max_by_key(|r| (r.nx, r.variant == "recommended"));
            let fdg = fd_vs_ghia
                .map(|(u, v)| format!("{u:.2e} / {v:.2e}"))
                .unwrap_or_else(|| "—".into());
            out.push_str("\nSide by side at the largest resolution that finished (u RMS / v RMS at Ghia's interior points):\n\n| comparison | u / v |\n|---|---|\n");
            match best {
                Some(r) => {
                    let _ = writeln!(out, "| SPH ({}, nx = {}) against Ghia | {} / {} |", r.variant, r.nx, fmt(r.errors.u_rms_ghia), fmt(r.errors.v_rms_ghia));
                    let _ = writeln!(out, "| SPH ({}, nx = {}) against the FD reference | {} / {} |", r.variant, r.nx, fmt(r.errors.u_rms), fmt(r.errors.v_rms));
                }
                None => out.push_str("| SPH against Ghia | no run finished |\n| SPH against the FD reference | no run finished |\n"),
            }
            // The paper's own scheme at its largest resolution, beside the best run.
            if let Some(p) = rs
                .iter()
                .filter(|r| r.variant == "paper")
                .max_by_key(|r| r.nx)
            {
                let figure = match p.termination.reason() {
                    r if r.is_empty() => {
                        format!(
                            "{} / {}",
                            fmt(p.errors.u_rms_ghia),
                            fmt(p.errors.v_rms_ghia)
                        )
                    }
                    // A reason quotes |ρ/ρ₀ − 1|: escape the bars inside a table cell.
                    r => format!("{} ({})", p.termination.label(), r.replace('|', "\\|")),
                };
                let _ = writeln!(
                    out,
                    "| SPH (paper, nx = {}) against Ghia | {figure} |",
                    p.nx
                );
            }
            let _ = writeln!(
                out,
                "| FD reference (Richardson, n = 128/256) against Ghia | {fdg} |"
            );
        }
        out.push('\n');
        ranking(&mut out, &rs);
        out.push('\n');
        if let Some(f) = error_figure(dir, scene, &rs)? {
            let _ = writeln!(out, "![error against nx]({f})\n");
        }
        if let Some((f, fastest)) = work_precision(dir, scene, &rs)? {
            let _ = writeln!(out, "{fastest}\n\n![work-precision]({f})\n");
        }
        for v in variant_names(&rs) {
            if let Some(f) = profile_figure(dir, scene, &rs, v)? {
                let _ = writeln!(out, "![profiles {v}]({f})\n");
            }
        }
        if scene == "stokes-mms" {
            // The paper variant's field if it ran, else the first variant's.
            let first = rs
                .iter()
                .find(|r| r.variant == "paper")
                .unwrap_or(&rs[0])
                .variant
                .clone();
            if let Some(r) = rs
                .iter()
                .filter(|r| !r.field.is_empty() && r.variant == first)
                .max_by_key(|r| r.nx)
            {
                let name = format!("velocity_field_stokes-mms_{}.svg", r.variant);
                svg::quiver(
                    &dir.join(&name),
                    &format!("stokes-mms velocity vectors, {} nx = {}", r.variant, r.nx),
                    &r.field,
                    1.2 / r.nx as f64,
                )?;
                let _ = writeln!(out, "![velocity field]({name})\n");
            }
        }
    }
    if !sweep.is_empty() {
        out.push_str(&sweep_section(dir, sweep)?);
    }
    let _ = write!(
        out,
        "---\nRegenerate with `{command}`.  \nGenerated by {env}.\n"
    );
    crate::output::write_atomic(&dir.join("convergence.md"), out.as_bytes())?;
    Ok(())
}

/// The h/Δx sweep: a table (error per kernel and ratio at each nx), one figure per kernel
/// (error against h/Δx, a line per nx) and one with every kernel at the largest nx.
fn sweep_section(dir: &Path, sweep: &[SweepRun]) -> Result<String> {
    let mut out = String::new();
    let first = &sweep[0].result;
    let base = first.variant.split('[').next().unwrap_or_default();
    let _ = writeln!(
        out,
        "## h/Δx sweep\n\n`{base}` with each kernel at h/Δx = 1.0, 1.3, 1.6, 2.0 on `{}`; only the kernel and h change \
(the dummy walls deepen to cover the support). Error: the field RMS error. Table: `hdx_sweep.csv`.\n",
        first.scene
    );
    let mut nxs: Vec<usize> = sweep.iter().map(|r| r.result.nx).collect();
    nxs.sort_unstable();
    nxs.dedup();
    out.push_str("| kernel | h/Δx |");
    for n in &nxs {
        let _ = write!(out, " nx = {n} | wall s |");
    }
    out.push('\n');
    out.push_str(&"|---".repeat(2 + 2 * nxs.len()));
    out.push_str("|\n");
    let kernels: Vec<KernelKind> = KernelKind::ALL
        .into_iter()
        .filter(|k| sweep.iter().any(|r| r.kernel == *k))
        .collect();
    let mut ratios: Vec<f64> = sweep.iter().map(|r| r.h_over_dx).collect();
    ratios.sort_by(f64::total_cmp);
    ratios.dedup();
    let find = |k: KernelKind, q: f64, n: usize| {
        sweep
            .iter()
            .find(|r| r.kernel == k && r.h_over_dx == q && r.result.nx == n)
    };
    for &k in &kernels {
        for &q in &ratios {
            let _ = write!(out, "| {} | {q:.1} |", k.name());
            for &n in &nxs {
                match find(k, q, n) {
                    Some(r) if r.result.termination.reason().is_empty() => {
                        let _ = write!(
                            out,
                            " {} | {:.1} |",
                            fmt(r.result.errors.field_rms),
                            r.result.wall_seconds
                        );
                    }
                    Some(r) => {
                        let _ = write!(
                            out,
                            " {} | {:.1} |",
                            r.result.termination.label(),
                            r.result.wall_seconds
                        );
                    }
                    None => out.push_str(" — | — |"),
                }
            }
            out.push('\n');
        }
    }
    let failed: Vec<&SweepRun> = sweep
        .iter()
        .filter(|r| !r.result.termination.reason().is_empty())
        .collect();
    if !failed.is_empty() {
        out.push_str("\nFailed sweep runs:\n\n");
        for r in failed {
            let _ = writeln!(
                out,
                "- {} nx = {}: {}",
                r.result.variant,
                r.result.nx,
                r.result.termination.reason()
            );
        }
    }
    out.push('\n');
    let curve = |k: KernelKind, n: usize| -> Vec<(f64, f64)> {
        ratios
            .iter()
            .filter_map(|&q| Some((q, find(k, q, n)?.result.errors.field_rms?)))
            .collect()
    };
    let axes = |title: String| Axes {
        title,
        x_label: "h/Δx".into(),
        y_label: "field RMS error".into(),
        log_x: false,
        log_y: true,
    };
    let nmax = *nxs.last().unwrap_or(&0);
    let overview: Vec<Series> = kernels
        .iter()
        .map(|&k| Series::new(k.name(), curve(k, nmax), Style::LinePoints))
        .filter(|s| !s.points.is_empty())
        .collect();
    if !overview.is_empty() {
        let name = "hdx_sweep.svg";
        svg::line_chart(
            &dir.join(name),
            &axes(format!("every kernel at nx = {nmax}")),
            &overview,
        )?;
        let _ = writeln!(out, "![h/dx sweep, all kernels]({name})\n");
    }
    for &k in &kernels {
        let series: Vec<Series> = nxs
            .iter()
            .map(|&n| Series::new(format!("nx = {n}"), curve(k, n), Style::LinePoints))
            .filter(|s| !s.points.is_empty())
            .collect();
        if series.is_empty() {
            continue;
        }
        let name = format!("hdx_sweep_{}.svg", k.name());
        svg::line_chart(
            &dir.join(&name),
            &axes(format!("{} kernel", k.name())),
            &series,
        )?;
        let _ = writeln!(out, "![h/dx sweep {}]({name})\n", k.name());
    }
    Ok(out)
}
