//! reports/race.md, race.csv and one figure per problem (`race.svg` for the cavity,
//! `race_<scene>.svg` otherwise), from the race's entries and the peers' points.

use std::fmt::Write as _;
use std::path::Path;

use polars::prelude::{Column, DataFrame};

use super::markdown::table as md;
use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::study::peers::Peer;
use crate::study::race::{l2, Entry, Target, CLOSE, TIMINGS};

/// race.csv: one row per problem, configuration and thread count (the status is in
/// race.md; `reached` implies `steady` on the cavity, `completed` on taylor-green). `err_u`
/// and `err_v` are the centreline errors; `l2` is taylor-green's particle L2 at t = 2;
/// `long_time_change` and `long_time_passed` are the long-time check of the steady rows
/// the choice considered (empty for the others).
pub fn table(entries: &[Entry]) -> Result<DataFrame> {
    let s = |f: &dyn Fn(&Entry) -> String| entries.iter().map(f).collect::<Vec<_>>();
    let o = |f: &dyn Fn(&Entry) -> Option<f64>| entries.iter().map(f).collect::<Vec<_>>();
    let u = |f: &dyn Fn(&Entry) -> u64| entries.iter().map(f).collect::<Vec<_>>();
    let b = |f: &dyn Fn(&Entry) -> bool| entries.iter().map(f).collect::<Vec<_>>();
    let cols = vec![
        Column::new("scene".into(), s(&|e| e.result.scene.clone())),
        Column::new("variant".into(), s(&|e| e.config.spec.to_string())),
        Column::new("nx".into(), u(&|e| e.config.nx as u64)),
        Column::new("threads".into(), u(&|e| e.threads as u64)),
        Column::new("wall_seconds".into(), o(&|e| Some(e.result.wall_seconds))),
        Column::new("steps".into(), u(&|e| e.result.steps)),
        Column::new("err_u".into(), o(&|e| e.result.errors.u_rms)),
        Column::new("err_v".into(), o(&|e| e.result.errors.v_rms)),
        Column::new("l2".into(), o(&|e| l2(&e.result))),
        Column::new("reached".into(), b(&|e| e.reached)),
        Column::new("c_over_u".into(), o(&|e| Some(e.result.c_over_u))),
        Column::new("density_dev".into(), o(&|e| e.result.scored_density_dev)),
        Column::new("clean".into(), b(&|e| e.result.clean)),
        Column::new("long_time_change".into(), o(&|e| e.long.as_ref()?.change)),
        Column::new(
            "long_time_passed".into(),
            entries
                .iter()
                .map(|e| e.long.as_ref().map(|l| l.passed))
                .collect::<Vec<_>>(),
        ),
        Column::new("chosen".into(), b(&|e| e.chosen)),
        Column::new("command".into(), s(&|e| e.command())),
    ];
    Ok(DataFrame::new(entries.len(), cols)?)
}

/// What the report needs besides the entries.
pub struct Context<'a> {
    pub target: Target,
    pub peers: &'a [Peer],
    pub command: &'a str,
    pub environment: String,
}

fn pct(x: Option<f64>) -> String {
    x.map(|v| format!("{:.2}", 100.0 * v))
        .unwrap_or_else(|| "–".into())
}

fn rows(entries: &[&Entry], peer: Option<&Peer>) -> Vec<Vec<String>> {
    entries
        .iter()
        .map(|e| {
            let r = &e.result;
            // A time ratio means something only at the peer's accuracy.
            let ratio = peer
                .filter(|_| e.eligible())
                .map(|p| format!("{:.1}×", p.wall_seconds / r.wall_seconds.max(1e-9)))
                .unwrap_or_else(|| "–".into());
            vec![
                format!("`{}`", e.config.spec),
                e.config.nx.to_string(),
                e.threads.to_string(),
                format!("{:.1}", r.wall_seconds),
                ratio,
                r.steps.to_string(),
                pct(r.errors.u_rms),
                pct(r.errors.v_rms),
                pct(l2(r)),
                format!("{:.0}", r.c_over_u),
                pct(r.scored_density_dev),
                if r.clean {
                    "yes".into()
                } else {
                    r.soft_failure
                        .map_or("no".to_string(), |s| s.kind.name().to_string())
                },
                r.status.label().to_string(),
                if e.chosen {
                    "**chosen**".into()
                } else if e.long.as_ref().is_some_and(|l| !l.passed) {
                    "eligible, long-time check failed".into()
                } else if e.eligible() {
                    "eligible".into()
                } else if e.reached {
                    "reached, not eligible".into()
                } else {
                    String::new()
                },
            ]
        })
        .collect()
}

/// The error over its target, the worse of u and v on the cavity (1: just reached).
fn over_target(e: &Entry, t: &Target) -> Option<f64> {
    let r = &e.result;
    match l2(r) {
        Some(x) => Some(x / t.l2),
        None => Some((r.errors.u_rms? / t.u).max(r.errors.v_rms? / t.v)),
    }
}

/// The figure's file name of a problem.
fn figure(scene: &str) -> String {
    match scene {
        "cavity-re100" => "race.svg".into(),
        _ => format!("race_{scene}.svg"),
    }
}

/// Wall time against the error over the target, per thread count, with the peer's point.
fn chart(path: &Path, scene: &str, entries: &[&Entry], ctx: &Context) -> Result<()> {
    let mut series: Vec<Series> = [1usize, 2]
        .iter()
        .map(|&t| {
            let pts = entries
                .iter()
                .filter(|e| e.threads == t)
                .filter_map(|e| Some((e.result.wall_seconds, over_target(e, &ctx.target)?)))
                .collect();
            Series::new(
                format!("sphbench, {t} thread{}", if t > 1 { "s" } else { "" }),
                pts,
                Style::Points,
            )
        })
        .collect();
    if let Some(p) = crate::study::race::race_peer(ctx.peers, scene) {
        series.push(Series::new(
            format!("{} (measured here)", p.label),
            vec![(p.wall_seconds, 1.0)],
            Style::Points,
        ));
    }
    let (lo, hi) = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    series.push(Series::new(
        "target (error / target = 1)",
        vec![(lo, 1.0), (hi, 1.0)],
        Style::Dashed,
    ));
    let y = match scene {
        "taylor-green" => "L2 at t = 2 / target",
        _ => "max(err_u / target_u, err_v / target_v)",
    };
    let title = format!("{scene}: wall time against the error over the target");
    let axes = Axes::linear(&title, "wall time (s)", y).logs(true, true);
    svg::line_chart(path, &axes, &series)
}

/// Writes race.csv, the figures and race.md into `dir`.
pub fn write(dir: &Path, entries: &[Entry], ctx: &Context) -> Result<()> {
    crate::table::write_csv(&table(entries)?, &dir.join("race.csv"))?;
    let mut out = String::new();
    let _ = writeln!(out, "# Race: time to a peer's accuracy\n");
    let _ = writeln!(out, "Runs go one at a time (run the race on an otherwise idle machine: its wall times are the result); wall time is the solve (the FD reference is read from its cache).\n");
    let _ = writeln!(out, "Only a configuration that reached the target, ran clean (no soft failure after the lid's ramp, or from t = 0 on taylor-green, which has none; no drift) and at c ≥ {:.0} U (Ma ≤ 0.1, the weak-compressibility convention the peer's own example keeps) may be chosen; the rows at a lower sound speed stay in the table with their density deviation (largest |ρ/ρ₀ − 1| over the scored span), which grows as Ma².\n", crate::study::race::MIN_C_OVER_U);
    let _ = writeln!(out, "Every configuration runs once per thread count. Those eligible within {:.0} % of the fastest of them are the finalists: each is run until it has {TIMINGS} timings, the finalists taking turns, and its wall time is their median (every timing is listed below the table). The ranking is by that median.\n", 100.0 * (CLOSE - 1.0));
    let _ = writeln!(out, "A steady row is chosen only if its long-time check passes: rerun to twice its simulated time, it ends clean and steady and its u and v move by at most max({:.2} % of U, two standard errors of the change), the convergence study's rule. The fastest eligible rows are checked in turn until one passes.\n", 100.0 * crate::study::analysis::verdicts::LONG_TIME_FLOOR);
    for scene in crate::study::race::scenes(entries.iter().map(|e| e.config)) {
        let here: Vec<&Entry> = entries.iter().filter(|e| e.config.scene == scene).collect();
        chart(&dir.join(figure(scene)), scene, &here, ctx)?;
        section(&mut out, scene, &here, ctx);
    }
    let _ = writeln!(out, "Environment: {}\n", ctx.environment);
    let _ = writeln!(
        out,
        "Regenerate with `{}`; every row's own command is in race.csv.",
        ctx.command
    );
    std::fs::write(dir.join("race.md"), out)?;
    Ok(())
}

/// The target and what it measures, on one problem.
fn target_line(scene: &str, t: &Target) -> String {
    match scene {
        "taylor-green" => format!("Target: particle L2 ≤ {:.2} % of max|v_exact| at t = 2, the run completed (Re = 100; the scored times are t = 1 and 2).", 100.0 * t.l2),
        _ => format!("Target: u ≤ {:.2} % and v ≤ {:.2} % of U, RMS over Ghia's 15 interior points against the FD reference, at a steady state (the case's own steady rule). Errors are the window means of the steady rule.", 100.0 * t.u, 100.0 * t.v),
    }
}

fn peer_line(p: &Peer) -> String {
    let errors = match (p.l2, p.u_rms, p.v_rms) {
        (Some(e), ..) => format!("L2 {:.2} % at t = 2", 100.0 * e),
        (None, Some(u), Some(v)) => format!("u {:.2} % and v {:.2} %", 100.0 * u, 100.0 * v),
        _ => "no error on record".into(),
    };
    format!("The peer: {}, nx = {}, {} steps, solve {:.1} s on one core of this machine, {errors} by the same metric (reference_data/peers/, with how it was measured). The target is its accuracy.", p.label, p.nx, p.steps, p.wall_seconds)
}

/// A passed long-time check, after the chosen row's errors.
fn long_line(l: &crate::study::race::LongCheck) -> String {
    match (l.errors, l.change) {
        (Some((u, v)), Some(c)) => format!(
            "; run to t = {:.0}: u {} %, v {} %, a change of {:.3} % of U (threshold {:.3} %)",
            l.t_end,
            pct(Some(u)),
            pct(Some(v)),
            100.0 * c,
            100.0 * l.threshold
        ),
        _ => String::new(),
    }
}

/// One problem's part of race.md: target, peer, the chosen rows, every row, the figure.
fn section(out: &mut String, scene: &str, entries: &[&Entry], ctx: &Context) {
    let peer = crate::study::race::race_peer(ctx.peers, scene);
    let _ = writeln!(out, "## {scene}\n");
    let _ = writeln!(out, "{}\n", target_line(scene, &ctx.target));
    if let Some(p) = peer {
        let _ = writeln!(out, "{}\n", peer_line(p));
    }
    for threads in [1usize, 2] {
        let s = if threads > 1 { "s" } else { "" };
        match entries.iter().find(|e| e.chosen && e.threads == threads) {
            Some(e) => {
                let ratio = peer
                    .map(|p| {
                        format!(
                            ", {:.1}× sooner than the peer",
                            p.wall_seconds / e.result.wall_seconds
                        )
                    })
                    .unwrap_or_default();
                let r = &e.result;
                let err = match l2(r) {
                    Some(x) => format!("L2 {} %", pct(Some(x))),
                    None => format!("u {} %, v {} %", pct(r.errors.u_rms), pct(r.errors.v_rms)),
                };
                let long = e.long.as_ref().map(long_line).unwrap_or_default();
                let _ = writeln!(out, "- **{threads} thread{s}**: `{}` at nx = {} reaches the target in {:.1} s{ratio} ({err}){long}. Reproduce: `{}`", e.config.spec, e.config.nx, r.wall_seconds, e.command());
            }
            None => {
                let _ = writeln!(
                    out,
                    "- **{threads} thread{s}**: no eligible configuration reached the target."
                );
            }
        }
    }
    let _ = writeln!(out);
    let head: Vec<String> = [
        "variant",
        "nx",
        "threads",
        "wall (s)",
        "peer / ours",
        "steps",
        "u %",
        "v %",
        "L2 %",
        "c/U",
        "max |ρ/ρ₀−1| %",
        "clean",
        "status",
        "",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    md(out, &head, &rows(entries, peer));
    for e in entries.iter().filter(|e| e.timings.len() > 1) {
        let all: Vec<String> = e.timings.iter().map(|t| format!("{t:.2}")).collect();
        let _ = writeln!(
            out,
            "- finalist `{}` at nx = {}, {} thread{}: {} s, median {:.2} s",
            e.config.spec,
            e.config.nx,
            e.threads,
            if e.threads > 1 { "s" } else { "" },
            all.join(", "),
            e.result.wall_seconds
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(out, "![{scene}]({})\n", figure(scene));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{RunResult, Status};
    use crate::study::race::{Config, LongCheck};

    /// The long-time check is in race.csv for the rows the choice checked, empty elsewhere.
    #[test]
    fn race_csv_holds_the_long_time_check() {
        let config = Config {
            scene: "cavity-re100",
            spec: "recommended",
            nx: 20,
        };
        let entry = |long| Entry {
            config,
            threads: 1,
            result: RunResult::default(),
            timings: vec![1.0],
            reached: true,
            long,
            chosen: false,
        };
        let check = LongCheck {
            t_end: 92.0,
            status: Status::Steady,
            errors: Some((0.007, 0.003)),
            change: Some(2e-4),
            threshold: 5e-4,
            passed: true,
        };
        let df = table(&[entry(Some(check)), entry(None)]).unwrap();
        let change = df.column("long_time_change").unwrap().f64().unwrap();
        assert_eq!(change.get(0), Some(2e-4));
        assert_eq!(change.get(1), None);
        let passed = df.column("long_time_passed").unwrap().bool().unwrap();
        assert_eq!((passed.get(0), passed.get(1)), (Some(true), None));
    }
}
