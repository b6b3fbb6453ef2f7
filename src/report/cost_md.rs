//! The cost section of convergence.md: one row per level and the total
//! (`study::analysis::cost`), and the figure of how one variant's cost grows with nx.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::markdown::table as md;
use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::study::analysis::cost::Cost;

fn row(c: &Cost) -> Vec<String> {
    let level = match c.nx {
        0 => "**all**".to_string(),
        nx => format!("{} {nx}", c.scene),
    };
    vec![
        level,
        c.runs.to_string(),
        format!("{:.0}", c.core_seconds),
        c.steps.to_string(),
        format!("{:.3e}", c.particle_steps),
        format!("{:.0}", c.ns_per_particle_step()),
    ]
}

/// The table of `levels` (the total last) into `out`.
pub fn table(out: &mut String, levels: &[Cost]) {
    let _ = writeln!(out, "Per level: the distinct runs the report holds (a run planned in several families counts once, failed runs included), their core-seconds (wall time × threads; the study runs two one-thread jobs side by side on a shared machine, so a time is a cost, not a benchmark), steps, particle-steps (fluid particles × steps, over every level a grid sequence climbed) and core time per particle-step.\n");
    let head = [
        "level",
        "runs",
        "core-s",
        "steps",
        "particle-steps",
        "ns / particle-step",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = levels.iter().map(row).collect();
    md(out, &head, &body);
}

/// `convergence_cost.svg`: core-seconds of `variant`'s own runs against nx per problem, on
/// log-log axes with nx³ and nx⁴ guides (particles × steps at an acoustic step; × the
/// viscous step's extra nx). Returns the file name, or None without two levels anywhere.
pub fn figure(
    dir: &Path,
    variant: &str,
    growth: &BTreeMap<String, Vec<(usize, f64)>>,
) -> Result<Option<String>> {
    let mut series: Vec<Series> = growth
        .iter()
        .filter(|(_, p)| p.len() >= 2)
        .map(|(scene, p)| {
            let pts = p.iter().map(|&(nx, s)| (nx as f64, s)).collect();
            Series::new(scene.clone(), pts, Style::LinePoints)
        })
        .collect();
    let Some(first) = series.first().map(|s| s.points.clone()) else {
        return Ok(None);
    };
    let (x0, y0) = first[0];
    let hi = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(x0, f64::max);
    for (k, label) in [(3, "∝ nx³"), (4, "∝ nx⁴")] {
        series.push(Series::power_guide(label, k, (x0, y0), x0, hi));
    }
    let name = "convergence_cost.svg".to_string();
    let axes = Axes::linear(
        format!("{variant}: core-seconds per run against resolution"),
        "nx",
        "core-seconds",
    )
    .logs(true, true);
    svg::line_chart(&dir.join(&name), &axes, &series)?;
    Ok(Some(name))
}

/// The explicit and the implicit viscous step side by side, per level: steps, core-seconds,
/// the speed-up, and the errors with their difference against two standard errors.
pub fn viscous_table(
    out: &mut String,
    explicit: &str,
    implicit: &str,
    pairs: &[crate::study::analysis::cost::ViscousPair],
) {
    if pairs.is_empty() {
        return;
    }
    let _ = writeln!(out, "### The viscous step: explicit against implicit\n\n`{explicit}` steps the viscous term explicitly, within the Fourier limit; `{implicit}` steps it implicitly where that limit would bind at rest (docs/physics.md §8), so only the acoustic and force limits set its step. Core-seconds as above (study runs, one thread each, two side by side). The errors are each problem's scored error; \"same\" means their difference is within two standard errors of it (the larger SE of the two runs, or 0.05 % of U where none is given).\n");
    let head = [
        "level",
        "steps explicit / implicit",
        "core-s explicit / implicit",
        "speed-up",
        "error explicit / implicit",
        "same error",
    ]
    .map(String::from);
    let pct = |e: Option<f64>, status: &str| {
        e.map_or(status.to_string(), |e| format!("{:.3} %", 100.0 * e))
    };
    let body: Vec<Vec<String>> = pairs
        .iter()
        .map(|p| {
            let (e, i) = (&p.explicit, &p.implicit);
            let same = match (e.error, i.error) {
                (Some(a), Some(b)) => {
                    let bound = crate::study::analysis::verdicts::long_time_threshold(e.se, i.se);
                    let verdict = if (a - b).abs() <= bound { "yes" } else { "no" };
                    format!(
                        "{verdict} (|Δ| {:.3} %, 2 SE {:.3} %)",
                        100.0 * (a - b).abs(),
                        100.0 * bound
                    )
                }
                _ => "–".into(),
            };
            vec![
                format!("{} {}", p.scene, p.nx),
                format!("{} / {}", e.steps, i.steps),
                format!("{:.0} / {:.0}", e.core_seconds, i.core_seconds),
                format!("{:.1}×", e.core_seconds / i.core_seconds),
                format!("{} / {}", pct(e.error, &e.status), pct(i.error, &i.status)),
                same,
            ]
        })
        .collect();
    md(out, &head, &body);
}
