//! The verification sections of reports/convergence.md: flagged runs, the long-time check,
//! the sequences of resolutions with their three-grid statistics, and warm against cold
//! starts. Each takes the tables of `study::analysis` and only formats them.

use std::fmt::Write as _;

use super::markdown::table as md;
use crate::study::analysis::gci::{Behaviour, Sequence, SAFETY};
use crate::study::analysis::verdicts::{
    flagged, status_of, LongTime, SequenceRow, UncleanRow, WarmPair, LONG_TIME_FLOOR,
};
use crate::study::store::Record;

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.3} %", 100.0 * x)
    } else {
        "–".into()
    }
}

fn opt(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map(f).unwrap_or_else(|| "–".into())
}

/// Every run that finished but is not clean, with its flag and when it fired.
pub fn flagged_runs(out: &mut String, rows: &[Record]) {
    let mut seen = std::collections::BTreeSet::new();
    let body: Vec<Vec<String>> = rows
        .iter()
        .filter(|r| flagged(r) && seen.insert(r.key.as_str()))
        .map(|r| {
            vec![
                r.scene.clone(),
                r.nx.to_string(),
                format!("`{}`", r.variant),
                r.status.clone(),
                r.soft_failure.clone().unwrap_or_else(|| "–".into()),
                opt(r.soft_failure_time, |t| format!("{t:.3}")),
                r.drift.clone().unwrap_or_else(|| "–".into()),
                opt(r.error(), pct),
            ]
        })
        .collect();
    let _ = writeln!(out, "{} distinct runs finished but are not clean. None of them is ranked, and none enters a \"best\" line, a verdict or an order. A flag counts from the end of the wall ramp (the lid's start; no grace where nothing ramps): a flag that fires during the ramp and does not fire again after it is not counted, because the ramp's transient is part of the start, not of the scheme's state. `first at t` is the first counted sample, in the problem's time unit: a flag just after the ramp's end (t = 1 L/U at Re ≥ 100) is the start's transient outlasting the ramp, and it counts. `drift`: a monitored quantity whose trend over the scored span exceeds its noise, or the long-time check below.\n", body.len());
    if body.is_empty() {
        return;
    }
    let head = [
        "scene",
        "nx",
        "variant",
        "status",
        "flag",
        "first at t",
        "drift",
        "error",
    ]
    .map(String::from);
    md(out, &head, &body);
}

/// The long-time check: each run again to twice its steady end.
pub fn long_time(out: &mut String, checks: &[LongTime]) {
    let _ = writeln!(out, "Each base, and the three best clean variants of each steady problem, run again from rest to twice the end of their steady run. A change beyond max({:.2} % of U, 2 standard errors of the difference) marks the first row `drifting`, and so does a rerun that fails, flags or drifts: it is then not ranked.\n", 100.0 * LONG_TIME_FLOOR);
    if checks.is_empty() {
        let _ = writeln!(out, "No long-time rerun is in the store yet.\n");
        return;
    }
    let head = [
        "scene",
        "nx",
        "variant",
        "t",
        "u, v",
        "t (rerun)",
        "u, v (rerun)",
        "change",
        "threshold",
        "verdict",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = checks
        .iter()
        .map(|c| {
            vec![
                c.scene.clone(),
                c.nx.to_string(),
                format!("`{}`", c.variant),
                format!("{:.3}", c.t_first),
                format!("{}, {}", pct(c.first.0), pct(c.first.1)),
                format!("{:.3}", c.t_long),
                c.long.map_or(c.long_status.clone(), |(u, v)| {
                    format!("{}, {}", pct(u), pct(v))
                }),
                opt(c.change, pct),
                pct(c.threshold),
                if c.drifting {
                    "drifting".into()
                } else {
                    "steady".into()
                },
            ]
        })
        .collect();
    md(out, &head, &body);
}

/// Which change removes which floor: the sequences of `FLOORS` on the problems with an
/// exact solution, in the field L2 metric.
pub fn floors(out: &mut String, rows: &[(&SequenceRow, &str)]) {
    let _ = writeln!(out, "The error of `recommended` stops falling at a fixed error on every problem with an exact solution. The Morris sum of a quadratic field on the lattice is κ∇²φ, with κ fixed by the kernel, h/Δx and η but not by the resolution, so the viscosity is κν at every nx (docs/physics.md §4, which tabulates κ). On the channels a second floor is the wall: Adami's mirrored dummy velocity acts as a slip of a fraction of Δx (docs/physics.md §6c). Each row changes one thing from the row above it. Metric: field L2 over every fluid particle, clean runs only; orders and verdicts as in the three-grid table.\n");
    let head = [
        "problem",
        "variant",
        "change",
        "errors by nx",
        "p (3 grids)",
        "E∞",
        "verdict",
        "left out",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|(r, change)| {
            let t = r.seq.three;
            vec![
                r.scene.clone(),
                format!("`{}`", r.variant),
                change.to_string(),
                r.seq
                    .levels
                    .iter()
                    .map(|l| format!("{}: {}", l.nx, pct(l.error)))
                    .collect::<Vec<_>>()
                    .join(", "),
                opt(t.and_then(|t| t.order), |x| format!("{x:.2}")),
                opt(t.and_then(|t| t.extrapolated), pct),
                verdict(&r.seq),
                r.left_out
                    .iter()
                    .map(|(nx, st)| format!("{nx}: {st}"))
                    .collect::<Vec<_>>()
                    .join("; "),
            ]
        })
        .collect();
    md(out, &head, &body);
}

/// A sequence's verdict in words: converging, approaching a floor, saturated, or why no
/// order is fitted.
pub fn verdict(s: &Sequence) -> String {
    let mut parts = Vec::new();
    if let Some(nx) = s.saturated_from {
        parts.push(format!("saturated from nx = {nx}"));
    }
    match s.three.map(|t| t.behaviour) {
        Some(Behaviour::Monotone) if s.saturated_from.is_none() => {
            let fine = s.levels.last().map_or(0.0, |l| l.error);
            if s.three.is_some_and(|t| t.floored(fine)) {
                parts.push("approaching a floor (E∞ above half the finest error)".into())
            } else {
                parts.push("converging".into())
            }
        }
        Some(Behaviour::Monotone) => {}
        Some(Behaviour::Oscillating) => parts.push("not monotone: no order fitted".into()),
        Some(Behaviour::NotConverging) => {
            parts.push("falls no slower on the finer pair: no order fitted".into())
        }
        None if !s.monotone => parts.push("not monotone".into()),
        None => {}
    }
    if parts.is_empty() {
        "–".into()
    } else {
        parts.join("; ")
    }
}

/// The sequences: errors by resolution, per-pair orders, and the three-grid statistics.
pub fn sequences(out: &mut String, rows: &[SequenceRow], records: &[Record]) {
    let _ = writeln!(out, "Every base and scored variant over all its resolutions, clean runs only (a flagged or failed level is named and left out). **The metric:** on stokes-mms, taylor-green, poiseuille and couette, the field L2 error `field_l2` (RMS over every fluid particle of |v − v_exact| at the last scored time, divided by the exact field's scale); on the cavities, the mean of the two centreline RMS errors against the FD reference (at Ghia's stations where Ghia tabulates the Re, else at the FD solution's 129 nodes per line); their field norm against the FD field is not recorded yet. Per-pair order p = ln(E_c/E_f)/ln(nx_f/nx_c). On the finest three grids of ratio 2 (Roache 1998; ASME V&V 20): R = (E₁ − E₂)/(E₂ − E₃); where 0 < R < 1, the observed order p = ln((E₃ − E₂)/(E₂ − E₁))/ln 2, the Richardson limit E∞ = E₁ + (E₁ − E₂)/(2^p − 1) (the error left as Δx → 0: zero if the scheme converges to the solution, its floor if it saturates), the fine-grid GCI₁₂ = {SAFETY} |E₂ − E₁|/(2^p − 1) in % of U, and the asymptotic ratio GCI₂₃/(2^p GCI₁₂), ≈ 1 in the asymptotic range. `saturated from nx`: the first pair whose error falls by less than the combined standard error (at least 0.01 % of U), or rises. Wall time: the finest level, its grid sequence included. A row marked *peer* is another code's own example (reference_data/peers/, reports/peers.md), its particles scored by `sphbench score` with the same metric; its wall time is its solve time on one core, and it has no standard error (one run per level).\n");
    sequence_table(out, rows, records);
}

/// The table of [`sequences`], without its explanation.
pub fn sequence_table(out: &mut String, rows: &[SequenceRow], records: &[Record]) {
    let head = [
        "variant",
        "scene",
        "errors by nx",
        "pair orders",
        "R",
        "p (3 grids)",
        "E∞",
        "GCI₁₂",
        "asympt.",
        "verdict",
        "left out",
        "wall s (finest)",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let s = &r.seq;
            let t = s.three;
            let finest = s.levels.last().and_then(|l| {
                records.iter().find(|x| {
                    x.scene == r.scene
                        && x.nx == l.nx
                        && x.family == r.family
                        && (x.spec == r.variant || x.base == r.variant && r.family != "base")
                })
            });
            let wall = r.peer.as_ref().map(|p| p.wall_seconds);
            vec![
                match (&r.peer, r.family.as_str()) {
                    (Some(p), _) => format!("{} (peer, {})", r.variant, p.measured),
                    (None, "base") => format!("`{}`", r.variant),
                    (None, family) => format!("`{}` ({family})", r.variant),
                },
                r.scene.clone(),
                s.levels
                    .iter()
                    .map(|l| format!("{}: {}", l.nx, pct(l.error)))
                    .collect::<Vec<_>>()
                    .join(", "),
                s.pair_orders
                    .iter()
                    .map(|p| opt(*p, |x| format!("{x:.2}")))
                    .collect::<Vec<_>>()
                    .join(", "),
                opt(t.map(|t| t.ratio), |x| format!("{x:.2}")),
                opt(t.and_then(|t| t.order), |x| format!("{x:.2}")),
                opt(t.and_then(|t| t.extrapolated), pct),
                opt(t.and_then(|t| t.gci_fine), pct),
                opt(t.and_then(|t| t.asymptotic), |x| format!("{x:.2}")),
                verdict(s),
                r.left_out
                    .iter()
                    .map(|(nx, st)| format!("{nx}: {st}"))
                    .collect::<Vec<_>>()
                    .join("; "),
                opt(wall.or(finest.map(|f| f.wall_seconds)), |x| {
                    format!("{x:.0}")
                }),
            ]
        })
        .collect();
    md(out, &head, &body);
}

/// Per problem on which `variant` never ran clean: its errors by resolution, with the flag
/// of each run, beside those of its ladders and sweeps there.
pub fn unclean(out: &mut String, variant: &str, scenes: &[(String, Vec<UncleanRow>)]) {
    for (scene, rows) in scenes {
        let _ = writeln!(out, "### {scene}: no run of `{variant}` is clean\n\nThe table above takes clean runs only, so it has nothing for {scene}. Here is every run of `{variant}` there, and of its ladders and sweeps, with the flag of each: none is ranked and none enters an order.\n");
        let mut nx: Vec<usize> = rows
            .iter()
            .flat_map(|r| r.levels.iter().map(|l| l.0))
            .collect();
        nx.sort_unstable();
        nx.dedup();
        let mut head = vec!["variant".to_string()];
        head.extend(nx.iter().map(|n| format!("nx = {n}")));
        let body: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let mut cells = vec![format!("`{}`", r.label)];
                cells.extend(
                    nx.iter()
                        .map(|n| match r.levels.iter().find(|l| l.0 == *n) {
                            Some((_, e, st)) => format!("{}: {st}", opt(*e, pct)),
                            None => "–".into(),
                        }),
                );
                cells
            })
            .collect();
        md(out, &head, &body);
    }
}

/// Warm starts beside cold ones at the same resolution.
pub fn warm_starts(out: &mut String, pairs: &[WarmPair]) {
    let _ = writeln!(out, "A warm start begins from the steady state of nx/2, moved onto the finer lattice by moving least squares, and is scored after three steady windows of its own. It is equivalent when both are clean and agree within two standard errors of their difference, √(SE_w² + SE_c²), in u and in v.\n");
    if pairs.is_empty() {
        let _ = writeln!(out, "No warm/cold pair is in the store yet.\n");
        return;
    }
    let head = [
        "scene",
        "nx",
        "variant",
        "cold u, v",
        "warm u, v",
        "cold status",
        "warm status",
        "cold s",
        "warm s (its coarse level)",
        "time ratio",
        "warm − cold, over its SE (u, v)",
        "equivalent",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = pairs
        .iter()
        .map(|p| {
            let uv = |r: &Record| format!("{}, {}", opt(r.u_rms, pct), opt(r.v_rms, pct));
            vec![
                p.cold.scene.clone(),
                p.cold.nx.to_string(),
                format!("`{}`", p.cold.variant),
                uv(p.cold),
                uv(p.warm),
                status_of(p.cold),
                status_of(p.warm),
                format!("{:.0}", p.cold.wall_seconds),
                format!("{:.0} ({:.0})", p.warm.wall_seconds, p.warm.climbed_seconds),
                format!("{:.2}", p.warm.wall_seconds / p.cold.wall_seconds.max(1e-9)),
                p.gap_in_se()
                    .map_or("–".into(), |(u, v)| format!("{u:.1}, {v:.1}")),
                if p.equivalent() { "yes" } else { "no" }.into(),
            ]
        })
        .collect();
    md(out, &head, &body);
}

/// One figure per problem: each sequence's error against Δx/L on log-log axes, its
/// standard errors as bars, and slope-1 and slope-2 guides through the coarsest point of
/// the first sequence. Returns the file names written, with their problem.
pub fn figures(
    dir: &std::path::Path,
    rows: &[SequenceRow],
) -> crate::Result<Vec<(String, String)>> {
    use super::svg::{self, Axes, Series, Style};
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.sort();
    scenes.dedup();
    let mut out = Vec::new();
    for scene in scenes {
        let here: Vec<&SequenceRow> = rows
            .iter()
            .filter(|r| r.scene == scene && r.seq.levels.len() >= 2)
            .collect();
        let Some(first) = here.first() else { continue };
        let mut series: Vec<Series> = here
            .iter()
            .map(|r| {
                let name = if r.family == "base" {
                    r.variant.clone()
                } else {
                    format!("{} ({})", r.variant, r.family)
                };
                let pts = r
                    .seq
                    .levels
                    .iter()
                    .map(|l| (1.0 / l.nx as f64, 100.0 * l.error))
                    .collect();
                let bars = r.seq.levels.iter().map(|l| 100.0 * l.se).collect();
                Series::new(name, pts, Style::LinePoints).with_bars(bars)
            })
            .collect();
        let dx: Vec<f64> = here
            .iter()
            .flat_map(|r| r.seq.levels.iter().map(|l| 1.0 / l.nx as f64))
            .collect();
        let (lo, hi) = dx
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let anchor = &first.seq.levels[0];
        let (x0, y0) = (1.0 / anchor.nx as f64, 100.0 * anchor.error);
        for (k, label) in [(1, "slope 1"), (2, "slope 2")] {
            series.push(Series::power_guide(label, k, (x0, y0), lo, hi));
        }
        let name = format!("convergence_{scene}.svg");
        let axes = Axes::linear(
            format!("{scene}: error against resolution (clean runs)"),
            "Δx / L",
            "error (% of U)",
        )
        .logs(true, true);
        svg::line_chart(&dir.join(&name), &axes, &series)?;
        out.push((scene.to_string(), name));
    }
    Ok(out)
}
