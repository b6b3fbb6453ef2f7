//! reports/convergence.md, convergence.csv and the work-precision figures, rendered from the
//! study's records alone (the store), never from a run.
//!
//! Length: one function per section of one report, in the report's order, sharing the
//! cell formats at the top; the analysis they print comes from `study::analysis`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use polars::prelude::{Column, DataFrame};

use super::markdown::{first_seen, table as md};
use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::study::analysis::verdicts::{ranks, status_of, usable, LongTime, SequenceRow};
use crate::study::store::Record;

/// What the renderer is told beside the records.
pub struct Context<'a> {
    pub command: &'a str,
    pub revision: &'a str,
    /// Planned runs without a record, as `scene nx spec` lines.
    pub missing: &'a [String],
    pub environment: String,
    /// Other codes' measured points, marked on the work-precision figures.
    pub peers: &'a [crate::study::peers::Peer],
    /// The analysis of the records (`study::analysis`): the long-time check and the
    /// sequences of resolutions.
    pub long_time: &'a [LongTime],
    pub sequences: &'a [SequenceRow],
    /// The cost per level and in all, and one variant's cost against nx per problem.
    pub cost: &'a [crate::study::analysis::cost::Cost],
    pub cost_growth: &'a (
        &'a str,
        std::collections::BTreeMap<String, Vec<(usize, f64)>>,
    ),
    /// How far the time per particle-step of one variant's stored runs spreads.
    pub pace_spread: Option<crate::study::analysis::cost::Spread>,
}

/// The CSV table: one row per planned run, in plan order.
pub fn table(rows: &[Record]) -> Result<DataFrame> {
    let rank = ranks(rows);
    let s = |f: fn(&Record) -> &str| rows.iter().map(f).collect::<Vec<_>>();
    let o = |f: fn(&Record) -> Option<f64>| rows.iter().map(f).collect::<Vec<_>>();
    let cols = vec![
        Column::new("scene".into(), s(|r| &r.scene)),
        Column::new("variant".into(), s(|r| &r.variant)),
        Column::new("spec".into(), s(|r| &r.spec)),
        Column::new("base".into(), s(|r| &r.base)),
        Column::new("family".into(), s(|r| &r.family)),
        Column::new("member".into(), s(|r| &r.member)),
        Column::new(
            "nx".into(),
            rows.iter().map(|r| r.nx as u64).collect::<Vec<_>>(),
        ),
        Column::new("kernel".into(), s(|r| &r.kernel)),
        Column::new("density".into(), s(|r| &r.density)),
        Column::new("viscosity".into(), s(|r| &r.viscosity)),
        Column::new("wall".into(), s(|r| &r.wall)),
        Column::new("eos".into(), s(|r| &r.eos)),
        Column::new("integrator".into(), s(|r| &r.integrator)),
        Column::new(
            "h_over_dx".into(),
            rows.iter().map(|r| r.h_over_dx).collect::<Vec<_>>(),
        ),
        Column::new("status".into(), s(|r| &r.status)),
        Column::new("reason".into(), s(|r| &r.reason)),
        Column::new(
            "soft_failure".into(),
            rows.iter()
                .map(|r| r.soft_failure.as_deref())
                .collect::<Vec<_>>(),
        ),
        Column::new("soft_failure_time".into(), o(|r| r.soft_failure_time)),
        Column::new(
            "drift".into(),
            rows.iter().map(|r| r.drift.as_deref()).collect::<Vec<_>>(),
        ),
        Column::new(
            "clean".into(),
            rows.iter().map(|r| r.clean).collect::<Vec<_>>(),
        ),
        Column::new("density_dev".into(), o(|r| r.density_dev)),
        Column::new(
            "steps".into(),
            rows.iter().map(|r| r.steps).collect::<Vec<_>>(),
        ),
        Column::new(
            "wall_seconds".into(),
            rows.iter().map(|r| r.wall_seconds).collect::<Vec<_>>(),
        ),
        Column::new(
            "simulated_time".into(),
            rows.iter().map(|r| r.simulated_time).collect::<Vec<_>>(),
        ),
        Column::new("field_rms".into(), o(|r| r.field_rms)),
        Column::new("field_l2".into(), o(|r| r.field_l2())),
        Column::new("field_linf".into(), o(|r| r.field_linf())),
        Column::new("u_rms".into(), o(|r| r.u_rms)),
        Column::new("v_rms".into(), o(|r| r.v_rms)),
        Column::new("u_rms_ghia".into(), o(|r| r.u_rms_ghia)),
        Column::new("v_rms_ghia".into(), o(|r| r.v_rms_ghia)),
        Column::new("u_sem".into(), o(|r| r.u_sem)),
        Column::new("v_sem".into(), o(|r| r.v_sem)),
        Column::new("steady_resolution".into(), o(|r| r.steady_resolution)),
        Column::new("l2".into(), o(|r| r.l2)),
        Column::new("linf".into(), o(|r| r.linf)),
        Column::new("decay_rate_error".into(), o(|r| r.decay_rate_error)),
        Column::new("dt".into(), o(|r| r.dt)),
        Column::new("t_end".into(), o(|r| r.t_end)),
        Column::new(
            "rank".into(),
            rank.iter().map(|r| r.map(|x| x as u64)).collect::<Vec<_>>(),
        ),
        Column::new("key".into(), s(|r| &r.key)),
    ];
    Ok(DataFrame::new(rows.len(), cols)?)
}

/// A share of U as a percentage cell.
pub(super) fn pct(x: Option<f64>) -> String {
    x.map(|v| format!("{:.3} %", 100.0 * v))
        .unwrap_or_else(|| "–".into())
}

/// The `± (SE)` cell: the larger of the u and v standard errors.
fn se(r: &Record) -> String {
    pct(r.u_sem.zip(r.v_sem).map(|(a, b)| a.max(b)))
}

/// A short reason for a table cell: the status and its flag, drift or failure.
fn short_reason(r: &Record) -> String {
    let full = status_of(r);
    let short: String = full
        .split(" at step")
        .next()
        .unwrap_or("")
        .chars()
        .take(80)
        .collect();
    if short.len() < full.len() && !short.ends_with(')') {
        format!("{short}…)")
    } else {
        short
    }
}

/// Status counts per scene.
fn statuses(out: &mut String, rows: &[Record]) {
    let mut by: BTreeMap<&str, BTreeMap<&str, usize>> = BTreeMap::new();
    for r in rows {
        *by.entry(&r.scene)
            .or_default()
            .entry(&r.status)
            .or_default() += 1;
    }
    let names = [
        "steady",
        "completed",
        "drifting",
        "not-steady",
        "degenerate",
        "failed",
    ];
    let head: Vec<String> = std::iter::once("scene".to_string())
        .chain(names.iter().map(|s| s.to_string()))
        .collect();
    let body: Vec<Vec<String>> = by
        .iter()
        .map(|(scene, c)| {
            std::iter::once(scene.to_string())
                .chain(
                    names
                        .iter()
                        .map(|n| c.get(n).copied().unwrap_or(0).to_string()),
                )
                .collect()
        })
        .collect();
    md(out, &head, &body);
}

/// The ranking of the steady rows of each scene at its finest nx.
fn rankings(out: &mut String, rows: &[Record], rank: &[Option<usize>]) {
    let mut scenes: Vec<&str> = rows
        .iter()
        .filter(|r| r.status == "steady")
        .map(|r| r.scene.as_str())
        .collect();
    scenes.dedup();
    scenes.sort();
    scenes.dedup();
    for scene in scenes {
        // The resolution with the most ranked variants (the finest such): the deep levels
        // hold one or two schemes, not a ranking.
        let mut per_nx: BTreeMap<usize, std::collections::BTreeSet<&str>> = BTreeMap::new();
        for (r, _) in rows
            .iter()
            .zip(rank)
            .filter(|(r, k)| r.scene == scene && k.is_some())
        {
            per_nx.entry(r.nx).or_default().insert(&r.key);
        }
        let Some((&nx, _)) = per_nx.iter().max_by_key(|(nx, keys)| (keys.len(), **nx)) else {
            continue;
        };
        let mut ranked: Vec<(usize, &Record)> = rows
            .iter()
            .zip(rank)
            .filter(|(r, k)| r.scene == scene && r.nx == nx && k.is_some())
            .map(|(r, k)| (k.unwrap_or(0), r))
            .collect();
        ranked.sort_by_key(|(k, r)| (*k, r.key.clone()));
        ranked.dedup_by(|a, b| a.1.key == b.1.key);
        if ranked.len() < 2 {
            // One clean variant is a score, not a ranking (the tables below hold it).
            continue;
        }
        let _ = writeln!(
            out,
            "### {scene}, nx = {nx} ({} clean steady variants)\n",
            ranked.len()
        );
        let head = [
            "rank", "variant", "error", "u error", "v error", "± (SE)", "wall s",
        ]
        .map(String::from);
        let body: Vec<Vec<String>> = ranked
            .iter()
            .take(12)
            .map(|(k, r)| {
                vec![
                    k.to_string(),
                    format!("`{}`", r.variant),
                    pct(r.error()),
                    pct(r.u_rms),
                    pct(r.v_rms),
                    se(r),
                    format!("{:.1}", r.wall_seconds),
                ]
            })
            .collect();
        md(out, &head, &body);
        if let Some((_, best)) = ranked.first() {
            let _ = writeln!(
                out,
                "Best on {scene} at nx = {nx}: `{}` ({} u, {} v).\n",
                best.variant,
                pct(best.u_rms),
                pct(best.v_rms)
            );
        }
    }
}

/// One table per family around a base: error and wall-time ratios against the base per
/// scene and nx, the status where a member did not finish, and a computed verdict.
fn family_tables(out: &mut String, rows: &[Record], base: &str) {
    let of_base: Vec<&Record> = rows
        .iter()
        .filter(|r| r.base == base && r.dt.is_none())
        .collect();
    let base_row = |scene: &str, nx| {
        of_base
            .iter()
            .find(|r| r.family == "base" && r.scene == scene && r.nx == nx)
            .copied()
    };
    // A family varies one variant key (a component, h/Δx, or a swept key), in plan order;
    // `base` is the base's own row.
    let is_key = |f: &str| crate::variant::keys::KEYS.iter().any(|k| k.name == f);
    let families = first_seen(
        of_base
            .iter()
            .map(|r| r.family.as_str())
            .filter(|f| *f != "base" && is_key(f)),
    );
    for family in families {
        let members = first_seen(
            of_base
                .iter()
                .filter(|r| r.family == family)
                .map(|r| r.member.as_str()),
        );
        if members.is_empty() {
            continue;
        }
        // Columns where the family ran (the h/Δx sweep has its own resolutions; the
        // cavities beyond Re = 100 have the base alone).
        let mut cells: Vec<(&str, usize)> = of_base
            .iter()
            .filter(|r| r.family == family)
            .map(|r| (r.scene.as_str(), r.nx))
            .collect();
        cells.sort();
        cells.dedup();
        let _ = writeln!(out, "#### {family} around `{base}`\n");
        let _ = writeln!(out, "Each cell: error ratio × and wall-time ratio × against the base, then the ratio of steps (error: mean of the u and v centreline RMS; for transient problems the particle L2 at the last scored time). Not finished: the status and why. A wall-time ratio is worth no more than the spread at the top of this section; the steps are exact (an integrator's rate evaluations per step, one or two, are not in them).\n");
        let head: Vec<String> = std::iter::once("member".to_string())
            .chain(cells.iter().map(|(s, n)| format!("{s} {n}")))
            .collect();
        let mut body = Vec::new();
        for m in &members {
            let mut line = vec![format!("`{m}`")];
            for &(scene, nx) in &cells {
                let r = of_base.iter().find(|r| {
                    r.family == family && r.member == *m && r.scene == scene && r.nx == nx
                });
                line.push(match (r, base_row(scene, nx)) {
                    (None, _) => "–".into(),
                    (Some(r), Some(b)) if counts(r) && counts(b) => match (r.error(), b.error()) {
                        (Some(e), Some(eb)) => format!(
                            "{:.2}× / {:.2}× ({:.2}× steps)",
                            e / eb,
                            r.wall_seconds / b.wall_seconds.max(1e-9),
                            r.steps as f64 / b.steps.max(1) as f64
                        ),
                        _ => "–".into(),
                    },
                    (Some(r), _) if counts(r) => {
                        format!("{} (base did not finish)", pct(r.error()))
                    }
                    (Some(r), _) => short_reason(r),
                });
            }
            body.push(line);
        }
        md(out, &head, &body);
        let _ = writeln!(out, "{}\n", verdict(&of_base, family));
    }
}

fn counts(r: &Record) -> bool {
    usable(r)
}

/// The verdict line of a family: at the finest nx of each scene, the member with the lowest
/// error among those that finished (`answers::cells`), against the base, and the members
/// that did not finish.
fn verdict(rows: &[&Record], family: &str) -> String {
    let mut parts = Vec::new();
    for c in crate::study::analysis::answers::cells(rows, family) {
        let (scene, nx) = (c.scene, c.nx);
        let failed: Vec<String> = rows
            .iter()
            .filter(|r| r.family == family && r.scene == scene && r.nx == nx && !counts(r))
            .map(|r| match &r.soft_failure {
                Some(kind) => format!("{} {}, {kind}", r.member, r.status),
                None => format!("{} {}", r.member, r.status),
            })
            .collect();
        let text = match (c.best, c.ratios()) {
            (Some(b), Some((e, t))) => format!(
                "{scene} nx={nx}: best `{}` at {e:.2}× the base's error and {t:.2}× its time",
                b.member
            ),
            (Some(b), None) => format!(
                "{scene} nx={nx}: best `{}` ({}; the base did not finish)",
                b.member,
                pct(b.error())
            ),
            (None, _) => format!("{scene} nx={nx}: no member finished clean"),
        };
        let fails = if failed.is_empty() {
            String::new()
        } else {
            format!(" (not clean or not finished: {})", failed.join("; "))
        };
        parts.push(format!("{text}{fails}"));
    }
    format!("**Verdict ({family}).** {}.", parts.join("; "))
}

/// A base on every cavity Ghia tabulates: the error against the FD reference beside
/// the error against Ghia's table, at every nx.
fn against_ghia(out: &mut String, rows: &[Record], base: &str) {
    let mut here: Vec<&Record> = rows
        .iter()
        .filter(|r| r.base == base && r.family == "base" && r.u_rms_ghia.is_some())
        .collect();
    here.sort_by(|a, b| (a.scene.as_str(), a.nx).cmp(&(b.scene.as_str(), b.nx)));
    here.dedup_by(|a, b| a.key == b.key);
    if here.is_empty() {
        return;
    }
    let _ = writeln!(out, "## `{base}` against the FD reference and against Ghia\n\nRMS over Ghia's interior points, in % of U. The FD reference is the Richardson extrapolation of sphbench's own n = 128 and 256 solutions (reports/reference.md); Ghia, Ghia & Shin 1982 is a 129 × 129 multigrid solution printed to five decimals, so where the errors are small the two columns differ by Ghia's own error.\n");
    let head = [
        "problem",
        "nx",
        "status",
        "u vs FD",
        "v vs FD",
        "u vs Ghia",
        "v vs Ghia",
        "± (SE)",
        "steps",
        "wall s",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = here
        .iter()
        .map(|r| {
            vec![
                r.scene.clone(),
                r.nx.to_string(),
                if counts(r) {
                    r.status.clone()
                } else {
                    short_reason(r)
                },
                pct(r.u_rms),
                pct(r.v_rms),
                pct(r.u_rms_ghia),
                pct(r.v_rms_ghia),
                se(r),
                r.steps.to_string(),
                format!("{:.1}", r.wall_seconds),
            ]
        })
        .collect();
    md(out, &head, &body);
}

/// The departure search: every set tried, its statuses, and the smallest that runs all
/// three cases.
/// The departure search in brief, from `study::paper`'s tables; paper.md holds its
/// whole table after the open-choice search.
fn departures(out: &mut String, rows: &[Record]) {
    use crate::study::paper::{rows as set_rows, smallest, Fate};
    let sets = set_rows(rows, "departure");
    if sets.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "{} sets of departures from `paper` (wall model, EOS, density form, sound-speed length, alone and combined, with the open choices one at a time) were tried at nx = 20 on the paper's three cases. The table of every set, after the search of the paper's open choices, is in [paper.md](paper.md) (`cargo run --release -- paper`).\n",
        sets.len()
    );
    out.push_str(&super::paper_md::set_line(
        "finishes all three",
        smallest(&sets, Fate::Flagged),
    ));
    out.push_str(&super::paper_md::set_line(
        "runs all three",
        smallest(&sets, Fate::Ran),
    ));
    out.push('\n');
}

/// Temporal order per integrator from the Δt-halving runs of one family:
/// p = log2((E₁ − E₂)/(E₂ − E₃)).
fn temporal(out: &mut String, rows: &[Record], family: &str, scheme: &str, intro: &str) {
    use crate::study::analysis::temporal::{departure_orders, temporal as rows_of};
    let t = rows_of(rows, family);
    if t.is_empty() {
        return;
    }
    // A family with an explicit row: the others' departures from it at the same steps.
    let explicit = t
        .iter()
        .find(|r| r.integrator.ends_with("explicit"))
        .cloned();
    let departures = explicit.is_some();
    let _ = writeln!(out, "### {scheme}\n");
    if !intro.is_empty() {
        let _ = writeln!(out, "{intro}\n");
    }
    // Only the transport velocity's family changes its scheme with Δt.
    let consistent = family != "temporal";
    let mut head = ["integrator", "nx", "L2 at Δt, Δt/2, Δt/4", "observed order"]
        .map(String::from)
        .to_vec();
    if departures {
        head.push("order of the departure from the explicit step".into());
    }
    let body: Vec<Vec<String>> = t
        .iter()
        .map(|r| {
            let list = r
                .errors
                .iter()
                .map(|e| match e {
                    Ok(x) => format!("{x:.6e}"),
                    Err(status) => status.clone(),
                })
                .collect::<Vec<_>>()
                .join(", ");
            let order = r.raw_order.map_or("–".into(), |p| format!("{p:.2}"));
            let mut cells = vec![format!("`{}`", r.integrator), r.nx.to_string(), list, order];
            if let Some(e) = &explicit {
                cells.push(match r.integrator == e.integrator {
                    true => "(the reference)".into(),
                    false => departure_orders(r, e)
                        .map_or("–".into(), |p| format!("{:.2}, {:.2}", p[0], p[1])),
                });
            }
            cells
        })
        .collect();
    md(out, &head, &body);
    let (orders, not): (Vec<_>, Vec<_>) = t.iter().partition(|r| r.order.is_some());
    let mut say = Vec::new();
    if t.iter().any(|r| r.errors.iter().any(|e| e.is_err())) {
        say.push("Some runs did not complete clean; see the table.".to_string());
    }
    if !consistent {
        say.push(
            "These are not temporal orders: the scheme itself changes with Δt (above).".into(),
        );
    } else if !orders.is_empty() {
        let list: Vec<String> = orders
            .iter()
            .map(|r| format!("{} {:.2}", r.integrator, r.order.unwrap_or(f64::NAN)))
            .collect();
        say.push(format!("The differences shrink geometrically for {}: these are temporal orders (the spatial error, which sets most of the L2 itself, cancels in the differences).", list.join(", ")));
    }
    if consistent && !not.is_empty() {
        let list: Vec<&str> = not.iter().map(|r| r.integrator.as_str()).collect();
        say.push(format!("For {} the differences do not shrink by at least {}× per halving (or change sign): the error is set by something that accumulates per step or per unit time, not by the time-integration error, so those numbers are not a temporal order.", list.join(", "), crate::study::analysis::temporal::SHRINK));
    }
    if departures {
        say.push("The last column isolates the implicit viscous step: the differences from the explicit row at the same Δt (the same scheme but for the viscous step, so both tend to the same limit), p = log₂(D₁/D₂), log₂(D₂/D₃), where the differences keep one sign. The θ-method is first order at θ = 1 (backward Euler) and second at θ = ½ (Crank–Nicolson).".into());
    }
    let _ = writeln!(out, "{}\n", say.join(" "));
}

/// Whether the best level of each factor of the factorial is the same at every combination
/// of the other factors (no interaction in the ranking), from the steady rows.
fn interactions(fact: &[Record]) -> String {
    let level = |r: &Record, k: usize| r.member.split('/').nth(k).unwrap_or("").to_string();
    let names = ["kernel", "density", "viscosity", "wall"];
    let mut lines = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let mut best: Vec<(String, String)> = Vec::new();
        let mut others: Vec<String> = fact
            .iter()
            .map(|r| {
                (0..4)
                    .filter(|&j| j != k)
                    .map(|j| level(r, j))
                    .collect::<Vec<_>>()
                    .join("/")
            })
            .collect();
        others.sort();
        others.dedup();
        for o in &others {
            let cand = fact.iter().filter(|r| {
                r.status == "steady"
                    && (0..4)
                        .filter(|&j| j != k)
                        .map(|j| level(r, j))
                        .collect::<Vec<_>>()
                        .join("/")
                        == *o
            });
            if let Some(b) = cand.min_by(|a, b| {
                a.error()
                    .unwrap_or(f64::INFINITY)
                    .total_cmp(&b.error().unwrap_or(f64::INFINITY))
            }) {
                best.push((o.clone(), level(b, k)));
            }
        }
        let mut winners: Vec<&str> = best.iter().map(|b| b.1.as_str()).collect();
        winners.sort();
        winners.dedup();
        lines.push(match winners.as_slice() {
            [w] => format!("- {name}: `{w}` is best at every combination of the other factors ({} combinations with a steady member): no interaction in the ranking.", best.len()),
            _ => format!("- {name}: the best level depends on the other factors ({}): the factors interact.", best.iter().map(|(o, w)| format!("{w} at {o}")).collect::<Vec<_>>().join("; ")),
        });
    }
    lines.join("\n")
}

/// Our sequences with the peers' after the last of the same problem.
fn with_peers(ctx: &Context) -> Vec<crate::study::analysis::verdicts::SequenceRow> {
    let mut all = ctx.sequences.to_vec();
    for p in crate::study::peers::sequences(ctx.peers) {
        let at = all
            .iter()
            .rposition(|s| s.scene == p.scene)
            .map_or(all.len(), |i| i + 1);
        all.insert(at, p);
    }
    all
}

/// The work-precision figure of a scene: wall time against error for each variant of the
/// base's matrix, one line per variant over nx.
fn work_precision(
    dir: &Path,
    rows: &[Record],
    scene: &str,
    base: &str,
    peers: &[crate::study::peers::Peer],
) -> Result<Option<String>> {
    let mut lines: BTreeMap<&str, Vec<(f64, f64)>> = BTreeMap::new();
    for r in rows
        .iter()
        .filter(|r| r.scene == scene && r.base == base && r.dt.is_none() && counts(r))
    {
        if let Some(e) = r.error() {
            lines
                .entry(&r.variant)
                .or_default()
                .push((r.wall_seconds.max(1e-3), e.max(1e-6)));
        }
    }
    if lines.is_empty() {
        return Ok(None);
    }
    let series: Vec<Series> = lines
        .into_iter()
        .map(|(v, mut p)| {
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label: String = v
                .strip_prefix(base)
                .unwrap_or(v)
                .trim_start_matches('+')
                .chars()
                .take(40)
                .collect();
            Series::new(
                if label.is_empty() {
                    "base".into()
                } else {
                    label
                },
                p,
                Style::LinePoints,
            )
        })
        .collect();
    // The peers first, so they take the palette's first colours, as points without a line.
    let mut all: Vec<Series> = Vec::new();
    for p in peers.iter().filter(|p| p.scene == scene) {
        match all.iter_mut().find(|s| s.name.starts_with(&p.label)) {
            Some(s) => s.points.push((p.wall_seconds, p.error)),
            None => all.push(Series::new(
                format!("{} (peer)", p.label),
                vec![(p.wall_seconds, p.error)],
                Style::Points,
            )),
        }
    }
    all.extend(series);
    let series = all;
    let name = format!("work_precision_{scene}_{base}.svg");
    let axes = Axes::linear(
        format!("{scene}: wall time vs error, variants of {base}"),
        "wall time (s)",
        "error (units of U)",
    )
    .logs(true, true);
    svg::line_chart(&dir.join(&name), &axes, &series)?;
    Ok(Some(name))
}

/// Where rows computed at other revisions came from: the store reuses the records of a
/// revision this one was shown to reproduce (`scripts/store_equivalence.py`).
fn provenance(rows: &[Record], revision: &str) -> String {
    let mut by: std::collections::BTreeMap<&str, usize> = Default::default();
    for r in rows.iter().filter(|r| r.revision != revision) {
        *by.entry(r.revision.as_str()).or_default() += 1;
    }
    by.iter()
        .map(|(rev, n)| format!("; {n} computed at `{rev}`, whose numbers this revision reproduces (store/equivalent.csv)"))
        .collect()
}

/// Writes convergence.md, convergence.csv and the figures into `dir`.
/// `bases` vary one factor at a time; `scored` are scored as the first base is, without
/// families.
pub fn write(
    dir: &Path,
    rows: &[Record],
    bases: &[&str],
    scored: &[&str],
    ctx: &Context,
) -> Result<()> {
    crate::table::write_csv(&table(rows)?, &dir.join("convergence.csv"))?;
    let rerun = format!("## How to rerun\n\n```\n{}\n```\n\nRe-render without running: `sphbench report` with the same flags. Machine: {}.", ctx.command, ctx.environment);
    let mut pages = Vec::new();
    let mut page = |name: String, title: String, body: String| -> Result<()> {
        let text = format!("# {title}\n\nPart of [convergence.md](convergence.md) (code revision `{}`).\n\n{body}{rerun}", ctx.revision);
        crate::output::write_atomic(&dir.join(&name), text.as_bytes())?;
        pages.push((name, title));
        Ok(())
    };
    page(
        "convergence-rankings.md".into(),
        "Rankings, and the bases against Ghia".into(),
        rankings_page(rows, bases, scored),
    )?;
    let mut flagged = String::new();
    super::verification_md::flagged_runs(&mut flagged, rows);
    page(
        "convergence-flagged.md".into(),
        "Runs that finished but are not clean".into(),
        flagged,
    )?;
    for base in bases {
        let body = around_page(dir, rows, base, ctx)?;
        page(
            super::summary_md::around_page(base),
            format!("One factor at a time around `{base}`"),
            body,
        )?;
    }
    let mut out = String::new();
    let _ = writeln!(out, "# Convergence and variant matrix\n");
    let _ = writeln!(out, "{} runs (code revision `{}`{}){}. Every verdict, ranking and ratio uses only clean rows that finished as intended: `steady` (or `completed` for a problem scored in time), no soft failure after the wall ramp, no drift. `±` is the batch-means standard error over the scored span.\n", rows.len(), ctx.revision, provenance(rows, ctx.revision), if ctx.missing.is_empty() { String::new() } else { format!("; {} planned runs have no record yet and are absent (listed at the end)", ctx.missing.len()) });
    super::summary_md::answers(&mut out, rows, bases);
    let named: Vec<&str> = bases.iter().chain(scored).copied().collect();
    super::summary_md::verdicts(&mut out, ctx.sequences, &named);
    let _ = writeln!(out, "## The other pages\n");
    for (name, title) in &pages {
        let _ = writeln!(out, "- [{title}]({name})");
    }
    let _ = writeln!(out, "\n## Statuses\n");
    statuses(&mut out, rows);
    let _ = writeln!(
        out,
        "## Convergence over resolutions: three-grid statistics\n"
    );
    super::verification_md::sequences(&mut out, &with_peers(ctx), rows);
    for (scene, f) in super::verification_md::figures(dir, ctx.sequences)? {
        let _ = writeln!(out, "![{scene}: error against Δx]({f})\n");
    }
    for v in scored {
        let scenes = crate::study::analysis::verdicts::unclean_sequences(rows, v);
        super::verification_md::unclean(&mut out, v, &scenes);
    }
    let _ = writeln!(out, "## Which change removes which floor\n");
    super::verification_md::floors(
        &mut out,
        &crate::study::analysis::verdicts::floors(ctx.sequences),
    );
    let _ = writeln!(out, "## Long-time check\n");
    super::verification_md::long_time(&mut out, ctx.long_time);
    let _ = writeln!(out, "## Warm starts against cold starts\n");
    super::verification_md::warm_starts(
        &mut out,
        &crate::study::analysis::verdicts::warm_pairs(rows),
    );
    let _ = writeln!(out, "## Cost per level\n");
    super::cost_md::table(&mut out, ctx.cost);
    let (variant, growth) = ctx.cost_growth;
    if let Some(f) = super::cost_md::figure(dir, variant, growth)? {
        let _ = writeln!(out, "![cost of `{variant}` against nx]({f})\n");
    }
    let (explicit, implicit) = ("recommended", crate::study::matrix::LOW_RE);
    let pairs = crate::study::analysis::cost::viscous_pairs(rows, explicit, implicit);
    super::cost_md::viscous_table(&mut out, explicit, implicit, &pairs);
    factorial(&mut out, rows);
    let _ = writeln!(out, "## The smallest departure from the paper\n");
    departures(&mut out, rows);
    temporal_section(&mut out, rows);
    if !ctx.missing.is_empty() {
        let _ = writeln!(out, "## Planned runs not in the store\n\nThe same command runs them (the store resumes); nothing in this report stands in for them.\n");
        for m in ctx.missing {
            let _ = writeln!(out, "- {m}");
        }
        out.push('\n');
    }
    out.push_str(&rerun);
    crate::output::write_atomic(&dir.join("convergence.md"), out.as_bytes())?;
    Ok(())
}

/// The rankings per problem and the headline bases against the FD reference and Ghia.
fn rankings_page(rows: &[Record], bases: &[&str], scored: &[&str]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Errors are RMS over the reference's interior points of the centreline velocities, in % of U, against the FD reference for the cavities and the exact solution otherwise; for the cavities at Re > 10 the scored span is the 24 L/U that end the run after its steady verdict.\n");
    let _ = writeln!(out, "## Rankings\n");
    rankings(&mut out, rows, &ranks(rows));
    for base in bases.iter().take(1).chain(scored) {
        against_ghia(&mut out, rows, base);
    }
    out
}

/// The family tables around one base and its work-precision figures.
fn around_page(dir: &Path, rows: &[Record], base: &str, ctx: &Context) -> Result<String> {
    let mut out = String::new();
    if let Some(s) = &ctx.pace_spread {
        let _ = writeln!(out, "The runs were made at different times, two at once on a shared machine. Between the stored runs of one variant on one problem and resolution, the core time per particle-step spreads up to {:.1}× (`{}` on {} at nx = {}), so a wall-time ratio inside that is noise.\n", s.ratio, s.spec, s.scene, s.nx);
    }
    family_tables(&mut out, rows, base);
    let mut scenes: Vec<&str> = rows
        .iter()
        .filter(|r| r.base == base)
        .map(|r| r.scene.as_str())
        .collect();
    scenes.sort();
    scenes.dedup();
    for scene in scenes {
        if let Some(f) = work_precision(dir, rows, scene, base, ctx.peers)? {
            let _ = writeln!(out, "![{scene}]({f})\n");
        }
    }
    Ok(out)
}

/// The full factorial at the coarsest nx, with its interactions.
fn factorial(out: &mut String, rows: &[Record]) {
    let fact: Vec<Record> = rows
        .iter()
        .filter(|r| r.family == "factorial")
        .cloned()
        .collect();
    if fact.is_empty() {
        return;
    }
    let _ = writeln!(out, "## Full factorial at the coarsest nx (cavity-re100)\n");
    let head = [
        "kernel/density/viscosity/wall",
        "status",
        "u error",
        "v error",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = fact
        .iter()
        .map(|r| {
            vec![
                format!("`{}`", r.member),
                r.status.clone(),
                pct(r.u_rms),
                pct(r.v_rms),
            ]
        })
        .collect();
    md(out, &head, &body);
    let _ = writeln!(out, "{}\n", interactions(&fact));
}

/// The temporal-order section: with and without the transport velocity, and the implicit
/// viscous step.
fn temporal_section(out: &mut String, rows: &[Record]) {
    let _ = writeln!(out, "## Temporal order\n\ntaylor-green (Re = 100) to t = 0.2 L/U with a fixed step Δt₀ = 0.2 h/(c + U), halved twice. The order is read from the differences of the L2 errors, p = log2((E₁ − E₂)/(E₂ − E₃)), so it means something only where the time error dominates those differences (the spatial error cancels in them) and the errors fall as Δt falls. Twice: with `recommended-summation` as it is, and without its transport velocity (summation density alone). The transport velocity moves the particles with ṽ = v + ½Δt â, a correction that shrinks with Δt, so halving Δt there changes the scheme as well as its time error (symplectic Euler moves them with v + Δt â).\n");
    temporal(
        out,
        rows,
        "temporal",
        "`recommended-summation` (with the transport velocity)",
        "",
    );
    temporal(
        out,
        rows,
        "temporal-no-tvf",
        "`recommended-summation+density=summation` (without the transport velocity)",
        "",
    );
    temporal(
        out,
        rows,
        "temporal-implicit",
        "The implicit viscous step: `recommended-no-tvf+integrator=predictor-corrector`, explicit and with `viscous_step=implicit`",
        "poiseuille (Re = 0.0125, where the viscous term sets the flow) at nx = 20 to t = 0.1 L²/ν with a fixed step Δt₀ = 5 × 10⁻⁴ L²/ν, halved twice, scored against the exact start-up series at t = 0.1 L²/ν. Δt₀ is inside the explicit step's Fourier limit (5.3 × 10⁻⁴ L²/ν at h = 1.3Δx), so the explicit step runs beside the implicit one at every Δt. No transport velocity here: its shift changes with Δt.",
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A family's table has a column only where that family ran: the base's extra problems
    /// (cavity-re1000 here) and the h/Δx sweep's resolutions do not add empty columns, and
    /// the Ghia table lists the base on every cavity that has Ghia's numbers.
    #[test]
    fn family_columns_follow_the_family_and_ghia_sits_beside_fd() {
        let base = Record {
            family: "base".into(),
            member: "base".into(),
            u_rms_ghia: Some(0.03),
            v_rms_ghia: Some(0.01),
            ..Record::example()
        };
        let row = |key: &str, scene: &str, nx: usize, family: &str, member: &str| Record {
            key: key.into(),
            scene: scene.into(),
            nx,
            family: family.into(),
            member: member.into(),
            ..base.clone()
        };
        let rows = vec![
            row("a", "cavity-re100", 20, "base", "base"),
            row("b", "cavity-re100", 20, "kernel", "cubic"),
            row("c", "cavity-re1000", 100, "base", "base"),
        ];
        let mut out = String::new();
        family_tables(&mut out, &rows, "b");
        assert!(out.contains("| member | cavity-re100 20 |\n"), "{out}");
        assert!(!out.contains("cavity-re1000"), "{out}");
        let mut g = String::new();
        against_ghia(&mut g, &rows, "b");
        assert!(
            g.contains("| cavity-re1000 | 100 | steady | 2.000 % | 2.000 % | 3.000 % | 1.000 % |"),
            "{g}"
        );
    }
}
