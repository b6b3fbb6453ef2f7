//! reports/reference.md: the finite-difference reference, its grid study and Ghia.

use std::fmt::Write as _;
use std::path::Path;

use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::reference::fd_cavity::CachedReference;
use crate::reference::ghia;
use crate::study::reference::{compare_with_ghia, ReferenceCase};

fn ghia_figure(dir: &Path, case: &ReferenceCase) -> Result<String> {
    let re = case.re as u32;
    let name = format!("reference_re{re}.svg");
    let mut left = Vec::new();
    let mut right = Vec::new();
    for g in &case.study.grids {
        let s = &g.solution;
        left.push(Series::new(
            format!("FD n = {}", s.n),
            s.u_centerline(),
            Style::Line,
        ));
        right.push(Series::new(
            format!("FD n = {}", s.n),
            s.v_centerline(),
            Style::Line,
        ));
    }
    left.push(Series::new(
        "Ghia 1982",
        ghia::u_vertical(re)?
            .iter()
            .map(|p| (p.s, p.value))
            .collect(),
        Style::Points,
    ));
    right.push(Series::new(
        "Ghia 1982",
        ghia::v_horizontal(re)?
            .iter()
            .map(|p| (p.s, p.value))
            .collect(),
        Style::Points,
    ));
    let ax = Axes::linear;
    svg::line_chart_pair(
        &dir.join(&name),
        (&ax(format!("u on x = 0.5, Re = {re}"), "y", "u/U"), &left),
        (&ax(format!("v on y = 0.5, Re = {re}"), "x", "v/U"), &right),
    )?;
    Ok(name)
}

fn grid_table(out: &mut String, cases: &[ReferenceCase]) {
    out.push_str("| Re | n | unknowns | Newton iterations | time (s) | peak RSS (MiB) | vortex x | vortex y | ψ_min |\n|---|---|---|---|---|---|---|---|---|\n");
    for c in cases {
        for g in &c.study.grids {
            let s = &g.solution;
            let (x, y, psi) = s.primary_vortex();
            let iters = s.residuals.len() - 1;
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {:.2} | {} | {:.4} | {:.4} | {:.6} |",
                c.re,
                s.n,
                2 * (s.n - 1) * (s.n - 1) + 4 * (s.n - 1),
                iters,
                s.seconds,
                g.peak_rss_mib
                    .map(|m| format!("{m:.0}"))
                    .unwrap_or_else(|| "n/a".into()),
                x,
                y,
                psi
            );
        }
    }
}

/// Runs nothing itself: renders the cases and the list of caches into reference.md.
pub fn write(
    dir: &Path,
    cases: &[ReferenceCase],
    caches: &[CachedReference],
    command: &str,
    env: &str,
) -> Result<()> {
    let mut out = String::new();
    out.push_str("# Finite-difference reference for the lid-driven cavity\n\n");
    out.push_str(
        "Steady Navier–Stokes in stream function–vorticity form, second-order central differences on a \
uniform n × n-cell grid, second-order (Woods) wall vorticity, Newton's method with faer's sparse LU \
(one symbolic analysis per grid, one numeric factorisation per Newton step), continuation in Re through \
0, 100, 400, 1000 (`src/reference/fd_cavity/`). Velocities in units of the lid speed.\n\n",
    );
    out.push_str("## Grids, cost and primary vortex\n\n");
    grid_table(&mut out, cases);
    out.push_str("\nNewton iterations count the whole continuation path to that Re. Peak RSS is the process high-water mark after the solve (monotone over the run).\n\n");
    out.push_str("## Observed order and estimated error\n\n");
    out.push_str("Order from the three grids, p = log₂(‖q₆₄ − q₁₂₈‖ / ‖q₁₂₈ − q₂₅₆‖) (RMS over the 65 nodes of the coarsest grid on each centreline). \
The estimated error of the finest grid is max |q₂₅₆ − q_R|, q_R the Richardson extrapolation (p = 2) of n = 128 and 256.\n\n");
    out.push_str("| Re | order u | order v | est. error u (n = 256) | est. error v (n = 256) |\n|---|---|---|---|---|\n");
    for c in cases {
        let (ou, ov) = (c.study.observed_orders(0), c.study.observed_orders(1));
        let ((_, eu), (_, ev)) = (c.study.richardson(0), c.study.richardson(1));
        let _ = writeln!(
            out,
            "| {} | {:.3} | {:.3} | {:.2e} | {:.2e} |",
            c.re, ou[0], ov[0], eu, ev
        );
    }
    out.push_str("\n## Against Ghia, Ghia & Shin (1982)\n\n");
    out.push_str("Deviation at Ghia's interior points (walls and known misprints excluded), FD profiles interpolated by four-point cubics.\n\n");
    out.push_str("| Re | n | max abs Δu | RMS Δu | max abs Δv | RMS Δv | Ghia vortex (x, y, ψ) |\n|---|---|---|---|---|---|---|\n");
    for c in cases.iter().filter(|c| c.ghia.is_some()) {
        for g in &c.study.grids {
            let cmp = compare_with_ghia(&g.solution, c.re as u32)?;
            let gv = ghia::primary_vortex(c.re as u32)
                .map(|(x, y, p)| format!("({x}, {y}, {p})"))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                c.re, g.solution.n, cmp.u_max, cmp.u_rms, cmp.v_max, cmp.v_rms, gv
            );
        }
    }
    for c in cases.iter().filter(|c| c.ghia.is_some()) {
        let fig = ghia_figure(dir, c)?;
        let _ = writeln!(out, "\n![Re = {}]({fig})\n", c.re);
    }
    if let Some(c) = cases.iter().find(|c| c.re == 1000.0) {
        out.push_str("\n## Re = 1000 point by point\n\n");
        out.push_str("FD on n = 256, its Richardson extrapolation from n = 128 and 256 (at the 129 nodes of n = 128, interpolated), Ghia's printed value, and FD − Ghia.\n\n");
        out.push_str("| line | s | Ghia | FD n = 256 | FD Richardson | FD256 − Ghia | FD256 − Richardson |\n|---|---|---|---|---|---|---|\n");
        let finest = &c.study.grids[c.study.grids.len() - 1].solution;
        let cmp = compare_with_ghia(finest, 1000)?;
        let mid = crate::reference::fd_cavity::cache::GridStudy {
            re: c.re,
            grids: c.study.grids[1..].to_vec(),
        };
        let (ru, _) = mid.richardson(0);
        let (rv, _) = mid.richardson(1);
        for (tag, s, g, fd) in &cmp.rows {
            let r =
                crate::reference::fd_cavity::interp_cubic(if *tag == "u" { &ru } else { &rv }, *s);
            let _ = writeln!(
                out,
                "| {tag} | {s:.4} | {g:.5} | {fd:.5} | {r:.5} | {:+.5} | {:+.5} |",
                fd - g,
                fd - r
            );
        }
        out.push_str("\nWhere the size of FD256 − Ghia is much larger than that of FD256 − Richardson (the grid study's own error estimate), the grid study says the difference is Ghia's discretisation error on 129 points, not ours.\n");
    }
    if let Some(c) = cases.iter().find(|c| c.re == 0.0) {
        let (x, y, psi) = c.study.grids[c.study.grids.len() - 1]
            .solution
            .primary_vortex();
        let _ = write!(out, "\n## Stokes limit (Re = 0)\n\nOn n = 256 the primary vortex centre is at (x, y) = ({x:.4}, {y:.4}) with ψ_min = {psi:.6}.\n");
    }
    out.push_str("\n## Caches\n\n");
    for cache in caches {
        let _ = writeln!(
            out,
            "- `reference_data/fd_cavity_re{}.csv`: {}",
            cache.re,
            cache.describe()
        );
    }
    let _ = write!(
        out,
        "\n---\nRegenerate with `{command}`.  \nGenerated by {env}.\n"
    );
    crate::output::write_atomic(&dir.join("reference.md"), out.as_bytes())?;
    Ok(())
}
