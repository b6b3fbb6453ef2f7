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
