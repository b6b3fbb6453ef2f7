//! reports/peers.md: every stored peer run (reference_data/peers/), by problem: its rows,
//! its three-grid statistics (the convergence table's columns) and its error against
//! resolution, from the stored rows alone.

use std::fmt::Write as _;
use std::path::Path;

use super::markdown::table as md;
use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::study::peers::Peer;

fn num(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{:.3} %", 100.0 * v))
}

/// One problem's stored rows.
fn rows(out: &mut String, peers: &[&Peer]) {
    let head = [
        "peer",
        "nx",
        "steps",
        "solve s",
        "error",
        "u, v (centrelines)",
        "measured here",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = peers
        .iter()
        .map(|p| {
            vec![
                p.label.clone(),
                p.nx.to_string(),
                p.steps.to_string(),
                format!("{:.1}", p.wall_seconds),
                format!("{:.3} %", 100.0 * p.error),
                format!("{}, {}", num(p.u_rms), num(p.v_rms)),
                p.measured(),
            ]
        })
        .collect();
    md(out, &head, &body);
}

/// Error against nx, log–log, a series per peer.
fn figure(dir: &Path, scene: &str, peers: &[&Peer]) -> Result<String> {
    let mut series: Vec<Series> = Vec::new();
    for p in peers {
        match series.iter_mut().find(|s| s.name == p.label) {
            Some(s) => s.points.push((p.nx as f64, p.error)),
            None => series.push(Series::new(
                &p.label,
                vec![(p.nx as f64, p.error)],
                Style::LinePoints,
            )),
        }
    }
    let name = format!("peers_{scene}.svg");
    let axes = Axes::linear(
        format!("{scene}: the peers' error against nx"),
        "nx",
        "error (fraction of the scale)",
    )
    .logs(true, true);
    svg::line_chart(&dir.join(&name), &axes, &series)?;
    Ok(name)
}

/// Writes `dir/peers.md` and its figures. `how` says whether the rows were rerun here.
/// `env` names the revision and machine (`output::environment`).
pub fn write(dir: &Path, peers: &[Peer], how: &str, env: &str) -> Result<()> {
    let mut out = String::from("# Other codes on our problems\n\n");
    let _ = writeln!(out, "{how} Each row is another code's own example, run unmodified on one core of this machine, its particles scored by `sphbench score` with the metric of our runs: on a problem with an exact solution the field L2 (RMS of |v − v_exact| over the particles at the scored time, over the exact field's scale), on the cavities the mean of the two centreline RMS errors against our FD reference. The rows, with the exact command of each, are in reference_data/peers/.\n");
    let mut scenes: Vec<&str> = peers.iter().map(|p| p.scene.as_str()).collect();
    scenes.dedup();
    scenes.sort_unstable();
    scenes.dedup();
    for scene in scenes {
        let mut here: Vec<&Peer> = peers.iter().filter(|p| p.scene == scene).collect();
        here.sort_by(|a, b| (&a.label, a.nx).cmp(&(&b.label, b.nx)));
        let _ = writeln!(out, "## {scene}\n");
        rows(&mut out, &here);
        let owned: Vec<Peer> = here.iter().map(|p| (*p).clone()).collect();
        let seqs = crate::study::peers::sequences(&owned);
        if !seqs.is_empty() {
            let _ = writeln!(out, "Three-grid statistics, as in convergence.md:\n");
            super::verification_md::sequence_table(&mut out, &seqs, &[]);
        }
        let f = figure(dir, scene, &here)?;
        let _ = writeln!(out, "![{scene}: the peers' error against nx]({f})\n");
    }
    let _ = writeln!(out, "## How to rerun\n\n```\ncargo run --release -- peers          # every peer where PySPH is importable (scripts/peers/README.md)\ncargo run --release -- peers --quick  # one small taylor-green run\n```\n\nRendered by {env}.");
    crate::output::write_atomic(&dir.join("peers.md"), out.as_bytes())?;
    Ok(())
}
