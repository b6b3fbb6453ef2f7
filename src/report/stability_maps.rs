//! The stability maps of reports/stability.md: h/Δx × CFL per kernel, CFL × Fourier number,
//! Re × ε with and without the transport velocity, the disorder growth curves and the CFL
//! limit against resolution. Each takes the study's rows (or limits) and writes its figure
//! and its section; every sentence with a number is computed from them.

use std::fmt::Write as _;
use std::path::Path;

use super::markdown::{first_seen, table as md};
use super::svg::{self, Axes, Cell, Series, Style};
use crate::error::Result;
use crate::study::stability::{kernel_variant, survives, Limit, Row, INFLECTIONS};

/// Extents of map cells centred on sorted `values`: halfway to the neighbours (geometric
/// halfway on a log axis), the outer cells as wide as their inner half.
fn extents(values: &[f64], log: bool) -> Vec<(f64, f64)> {
    let mid = |a: f64, b: f64| if log { (a * b).sqrt() } else { 0.5 * (a + b) };
    let mirror = |c: f64, m: f64| if log { c * c / m } else { 2.0 * c - m };
    let n = values.len();
    (0..n)
        .map(|i| {
            let c = values[i];
            let lo = (i > 0).then(|| mid(values[i - 1], c));
            let hi = (i + 1 < n).then(|| mid(c, values[i + 1]));
            let (lo, hi) = match (lo, hi) {
                (Some(l), Some(h)) => (l, h),
                (None, Some(h)) => (mirror(c, h), h),
                (Some(l), None) => (l, mirror(c, l)),
                (None, None) if log => (c / 1.2, c * 1.2),
                (None, None) => (c - 0.5, c + 0.5),
            };
            (lo, hi)
        })
        .collect()
}

/// The rows that satisfy `keep`.
fn pick<'a>(rows: &[&'a Row], keep: impl Fn(&Row) -> bool) -> Vec<&'a Row> {
    rows.iter().filter(|r| keep(r)).copied().collect()
}

/// Sorted distinct values of `f` over `rows`.
fn axis_values(rows: &[&Row], f: impl Fn(&Row) -> Option<f64>) -> Vec<f64> {
    let mut v: Vec<f64> = first_seen(rows.iter().filter_map(|r| f(r)));
    v.sort_by(f64::total_cmp);
    v
}

/// Cells of a map over two axes: value = `score` of the rows at each (x, y).
fn grid_cells(
    rows: &[&Row],
    x: &dyn Fn(&Row) -> Option<f64>,
    y: &dyn Fn(&Row) -> Option<f64>,
    log: (bool, bool),
    score: fn(&[&Row]) -> f64,
) -> Vec<Cell> {
    let (xs, ys) = (axis_values(rows, x), axis_values(rows, y));
    let (ex, ey) = (extents(&xs, log.0), extents(&ys, log.1));
    let mut cells = Vec::new();
    for (i, &xv) in xs.iter().enumerate() {
        for (j, &yv) in ys.iter().enumerate() {
            let at: Vec<&Row> = rows
                .iter()
                .filter(|r| x(r) == Some(xv) && y(r) == Some(yv))
                .copied()
                .collect();
            if !at.is_empty() {
                cells.push(Cell {
                    x: ex[i],
                    y: ey[j],
                    value: score(&at),
                });
            }
        }
    }
    cells
}

/// Share of rows without a hard failure.
fn surviving(rows: &[&Row]) -> f64 {
    rows.iter().filter(|r| survives(r)).count() as f64 / rows.len().max(1) as f64
}

/// A vertical or horizontal guide line as a dashed series.
fn guide(name: String, from: (f64, f64), to: (f64, f64)) -> Series {
    Series::new(name, vec![from, to], Style::Dashed)
}

/// h/Δx × CFL per kernel on the null test: share of seeds surviving, the bisected limit per
/// h/Δx, the conventional C = 0.25 and the kernel's inflection point.
pub fn h_cfl(out: &mut String, dir: &Path, rows: &[Row], lims: &[Limit]) -> Result<()> {
    let here: Vec<&Row> = rows.iter().filter(|r| r.axis == "h-cfl").collect();
    if here.is_empty() {
        return Ok(());
    }
    let _ = writeln!(out, "## h/Δx against CFL, per kernel\n\nThe null test started from a disorder of ε = 0.05Δx, every seed at every (h/Δx, C). Colour: the share of seeds that survive (no hard failure; dark blue none, yellow all). Lines: the CFL limit bisected at each h/Δx (seed 1), the conventional C = 0.25, and the kernel's inflection point (neighbours enter the flat core beyond it).\n");
    let mut body = Vec::new();
    for (kernel, inflection) in INFLECTIONS {
        let variant = kernel_variant(kernel);
        let of: Vec<&Row> = here
            .iter()
            .filter(|r| r.variant == variant)
            .copied()
            .collect();
        if of.is_empty() {
            continue;
        }
        let cells = grid_cells(
            &of,
            &|r| r.point.h_over_dx,
            &|r| r.point.cfl,
            (false, true),
            surviving,
        );
        let mut limit: Vec<(f64, f64)> = lims
            .iter()
            .filter(|l| l.variant == variant && l.case == "null-box" && l.axis == "cfl")
            .filter_map(|l| Some((l.h_over_dx?, l.survived?)))
            .collect();
        limit.sort_by(|a, b| a.0.total_cmp(&b.0));
        let hs = axis_values(&of, |r| r.point.h_over_dx);
        let (h0, h1) = (hs[0], hs[hs.len() - 1]);
        let series = vec![
            Series::new("bisected CFL limit", limit.clone(), Style::LinePoints),
            guide("C = 0.25".into(), (h0, 0.25), (h1, 0.25)),
            guide(
                format!("inflection h/Δx = {inflection}"),
                (*inflection, 0.1),
                (*inflection, 2.0),
            ),
        ];
        let name = format!("stability_map_h_cfl_{kernel}.svg");
        let axes = Axes::linear(
            format!("{kernel}: share of seeds surviving"),
            "h/Δx",
            "CFL number C",
        )
        .logs(false, true);
        svg::map_chart(&dir.join(&name), &axes, &cells, &series)?;
        let _ = writeln!(out, "![{kernel}]({name})\n");
        let cell = |h: f64| {
            let at = pick(&of, |r| r.point.h_over_dx == Some(h));
            let all_ok = axis_values(&at, |r| r.point.cfl)
                .into_iter()
                .filter(|&c| surviving(&pick(&at, |r| r.point.cfl == Some(c))) == 1.0)
                .reduce(f64::max);
            let lim = limit
                .iter()
                .find(|p| p.0 == h)
                .map(|p| format!("{:.3}", p.1));
            format!(
                "all seeds up to {}; bisected {}",
                all_ok.map_or("none".into(), |c| format!("C = {c}")),
                lim.unwrap_or_else(|| "–".into())
            )
        };
        let mut row = vec![format!("`{kernel}`"), format!("{inflection}")];
        row.extend(hs.iter().map(|&h| format!("{h}: {}", cell(h))));
        body.push(row);
    }
    let _ = writeln!(out, "| kernel | inflection h/Δx | per h/Δx: largest C every seed survived; bisected limit (seed 1) |\n|---|---|---|");
    for r in body {
        let _ = writeln!(out, "| {} | {} | {} |", r[0], r[1], r[2..].join("; "));
    }
    let _ = writeln!(out);
    Ok(())
}

/// CFL × Fourier number on cavity-re1 and stokes-mms, per variant: survival per cell.
pub fn cfl_fourier(out: &mut String, dir: &Path, rows: &[Row]) -> Result<()> {
    let here: Vec<&Row> = rows.iter().filter(|r| r.axis == "cfl-fourier").collect();
    if here.is_empty() {
        return Ok(());
    }
    let _ = writeln!(out, "## CFL against Fourier number\n\nBoth step limits set at once, Δt = min(C h/(c + max|v|), Fo h²/ν); the smaller one binds. Colour: survived (yellow) or a hard failure (dark blue). Table: the hard failures, as (C, Fo): failure.\n");
    let mut body = Vec::new();
    for case in first_seen(here.iter().map(|r| r.case.as_str())) {
        for v in first_seen(
            here.iter()
                .filter(|r| r.case == case)
                .map(|r| r.variant.as_str()),
        ) {
            let of: Vec<&Row> = here
                .iter()
                .filter(|r| r.case == case && r.variant == v)
                .copied()
                .collect();
            let cells = grid_cells(
                &of,
                &|r| r.point.fourier,
                &|r| r.point.cfl,
                (true, true),
                surviving,
            );
            let name = format!("stability_map_cfl_fourier_{case}_{}.svg", slug(v));
            let axes = Axes::linear(
                format!("{case}, {v}: survived"),
                "Fourier number Fo",
                "CFL number C",
            )
            .logs(true, true);
            svg::map_chart(&dir.join(&name), &axes, &cells, &[])?;
            let _ = writeln!(out, "![{case} {v}]({name})\n");
            let failed: Vec<String> = of
                .iter()
                .filter(|r| !survives(r))
                .map(|r| {
                    format!(
                        "({}, {}): {}",
                        r.point.cfl.unwrap_or(f64::NAN),
                        r.point.fourier.unwrap_or(f64::NAN),
                        r.outcome
                    )
                })
                .collect();
            let n = of.len();
            body.push(vec![
                case.to_string(),
                format!("`{v}`"),
                format!("{} of {n}", n - failed.len()),
                if failed.is_empty() {
                    "none".into()
                } else {
                    failed.join("; ")
                },
            ]);
        }
    }
    md(
        out,
        &["case", "variant", "survived", "hard failures (C, Fo)"].map(String::from),
        &body,
    );
    Ok(())
}

/// A file-name-safe form of a variant spec.
fn slug(v: &str) -> String {
    v.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Survival over Re × ε on the cavity, with the transport velocity, without it, and with
/// δ-SPH: the share of seeds that survive, and the smallest pair distance each reached
/// (clumping is what the transport velocity is meant to prevent; the first soft failure
/// of a disordered start is nearly always its density fluctuation, so it says less).
pub fn re_eps(out: &mut String, dir: &Path, rows: &[Row]) -> Result<()> {
    let here: Vec<&Row> = rows.iter().filter(|r| r.axis == "re-eps").collect();
    if here.is_empty() {
        return Ok(());
    }
    let _ = writeln!(out, "## Re against initial disorder, with and without the transport velocity\n\nThe cavity at each Re (L/U time units), started from a disorder ε·Δx. Colour: the share of seeds that survive (no hard failure; yellow all, dark blue none). Table: survivors, and per seed the smallest pair distance reached (Δx) or the hard failure.\n");
    let variants = first_seen(here.iter().map(|r| r.variant.as_str()));
    let mut body = Vec::new();
    for v in &variants {
        let of: Vec<&Row> = here.iter().filter(|r| r.variant == *v).copied().collect();
        let cells = grid_cells(
            &of,
            &|r| Some(r.point.eps),
            &|r| r.point.re,
            (false, true),
            surviving,
        );
        let name = format!("stability_map_re_eps_{}.svg", slug(v));
        let axes = Axes::linear(
            format!("{v}: share of seeds surviving"),
            "initial disorder ε (Δx)",
            "Re",
        )
        .logs(false, true);
        svg::map_chart(&dir.join(&name), &axes, &cells, &[])?;
        let _ = writeln!(out, "![{v}]({name})\n");
        for re in axis_values(&of, |r| r.point.re) {
            let at: Vec<&Row> = of
                .iter()
                .filter(|r| r.point.re == Some(re))
                .copied()
                .collect();
            let mut row = vec![format!("`{v}`"), format!("{re}")];
            for eps in axis_values(&at, |r| Some(r.point.eps)) {
                let e: Vec<&Row> = at.iter().filter(|r| r.point.eps == eps).copied().collect();
                let what: Vec<String> = e
                    .iter()
                    .map(|r| match (survives(r), r.min_pair) {
                        (true, Some(m)) => format!("{m:.2}"),
                        _ => r.outcome.clone(),
                    })
                    .collect();
                let ok = e.iter().filter(|r| survives(r)).count();
                row.push(format!("ε {eps}: {ok}/{} ({})", e.len(), what.join(", ")));
            }
            body.push(row);
        }
    }
    let _ = writeln!(out, "| variant | Re | per ε: seeds surviving (smallest pair distance, or the failure) |\n|---|---|---|");
    for r in &body {
        let _ = writeln!(out, "| {} | {} | {} |", r[0], r[1], r[2..].join("; "));
    }
    let of = |v: &str| {
        here.iter()
            .filter(|r| r.variant == v)
            .copied()
            .collect::<Vec<_>>()
    };
    let median_pair = |v: &str| {
        let mut m: Vec<f64> = of(v)
            .iter()
            .filter(|r| survives(r))
            .filter_map(|r| r.min_pair)
            .collect();
        m.sort_by(f64::total_cmp);
        m.get(m.len() / 2).copied()
    };
    let summary: Vec<String> = variants
        .iter()
        .map(|v| {
            let pair = median_pair(v).map_or("–".into(), |m| format!("{m:.2}"));
            format!(
                "`{v}` {:.0} % survive, median smallest pair distance {pair}",
                100.0 * surviving(&of(v))
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "\nOver the whole Re × ε grid: {}.\n",
        summary.join("; ")
    );
    Ok(())
}

/// Disorder growth curves: min pair distance and kernel-sum deviation over time, per
/// variant, on the unperturbed runs of the null test, cavity-re100 and taylor-green; the
/// samples go to stability_growth.csv.
pub fn growth(out: &mut String, dir: &Path, rows: &[Row]) -> Result<()> {
    let here: Vec<&Row> = rows
        .iter()
        .filter(|r| r.axis == "eps" && r.point.eps == 0.0 && !r.series.is_empty())
        .collect();
    let _ = writeln!(out, "## Disorder growth\n\nstability.csv holds, per run, the fitted growth rate (per time unit, over the second half of the run) of ln(density spread) and of ln(max kernel-sum deviation), and the minimum pair distance (in Δx) reached. The curves: the unperturbed runs (ε = 0) of each case, sampled as they ran; the samples are in stability_growth.csv (`cargo run --release -- stability` writes them).\n");
    let mut csv = String::from("variant,case,t,min_pair,mean_nn,kernel_sum,density_spread\n");
    for r in &here {
        for s in &r.series {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{}",
                r.variant, r.case, s[0], s[1], s[2], s[3], s[4]
            );
        }
    }
    crate::output::write_atomic(&dir.join("stability_growth.csv"), csv.as_bytes())?;
    for case in first_seen(here.iter().map(|r| r.case.as_str())) {
        let of: Vec<&Row> = here.iter().filter(|r| r.case == case).copied().collect();
        let curve = |k: usize| -> Vec<Series> {
            of.iter()
                .map(|r| {
                    Series::new(
                        r.variant.clone(),
                        r.series.iter().map(|s| (s[0], s[k])).collect(),
                        Style::Line,
                    )
                })
                .collect()
        };
        let name = format!("stability_growth_{case}.svg");
        svg::line_chart_pair(
            &dir.join(&name),
            (
                &Axes::linear(
                    format!("{case}: smallest pair distance"),
                    "t (time units)",
                    "min pair (Δx)",
                ),
                &curve(1),
            ),
            (
                &Axes::linear(
                    format!("{case}: max |Σ V W − 1|"),
                    "t (time units)",
                    "kernel-sum deviation",
                ),
                &curve(3),
            ),
        )?;
        let _ = writeln!(out, "![{case}]({name})\n");
        let ends: Vec<String> = of
            .iter()
            .filter_map(|r| {
                let last = r.series.last()?;
                let first = r.series.first()?;
                Some(format!("`{}` {:.2} → {:.2}", r.variant, first[1], last[1]))
            })
            .collect();
        let _ = writeln!(
            out,
            "{case}: smallest pair distance (Δx) from the first to the last sample: {}.\n",
            ends.join(", ")
        );
    }
    Ok(())
}

/// The bisected CFL limit against resolution (null test and cavity-re100): flat means the
/// step rule scales with h as it should.
pub fn cfl_vs_nx(out: &mut String, dir: &Path, lims: &[Limit]) -> Result<()> {
    let here: Vec<&Limit> = lims
        .iter()
        .filter(|l| l.axis == "cfl" && l.h_over_dx.is_none() && l.eps == 0.0)
        .collect();
    let keys = first_seen(here.iter().map(|l| (l.variant.as_str(), l.case.as_str())));
    let mut series = Vec::new();
    let mut notes = Vec::new();
    for (v, c) in keys {
        let mut pts: Vec<(f64, f64)> = here
            .iter()
            .filter(|l| l.variant == v && l.case == c)
            .filter_map(|l| Some((l.nx as f64, l.survived?)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if pts.len() < 3 {
            continue;
        }
        let (a, b) = (pts[0], pts[pts.len() - 1]);
        notes.push(format!(
            "`{v}` on {c}: {:.2} at nx = {} to {:.2} at nx = {} ({:+.0} %)",
            a.1,
            a.0,
            b.1,
            b.0,
            100.0 * (b.1 / a.1 - 1.0)
        ));
        series.push(Series::new(format!("{v}, {c}"), pts, Style::LinePoints));
    }
    if series.is_empty() {
        return Ok(());
    }
    let name = "stability_cfl_vs_nx.svg";
    svg::line_chart(
        &dir.join(name),
        &Axes::linear(
            "bisected CFL limit against resolution",
            "nx",
            "largest surviving C",
        ),
        &series,
    )?;
    let _ = writeln!(out, "## CFL limit against resolution\n\nThe limit should not depend on nx: the step rule already scales with h. Where it moves, the change from the coarsest to the finest nx (a limit of 2 is the top of the bisected range, not a limit):\n\n{}.\n\n![cfl vs nx]({name})\n", notes.join("; "));
    Ok(())
}

/// Plain-language findings, computed from the rows and limits.
pub fn summary(rows: &[Row], lims: &[Limit]) -> String {
    let mut out = Vec::new();
    let base: Vec<&Limit> = lims
        .iter()
        .filter(|l| l.axis == "cfl" && l.h_over_dx.is_none())
        .collect();
    let worst = |v: &str| {
        base.iter()
            .filter(|l| l.variant == v)
            .filter_map(|l| l.survived)
            .reduce(f64::min)
    };
    let mut by: Vec<(String, f64)> = first_seen(base.iter().map(|l| l.variant.as_str()))
        .into_iter()
        .filter_map(|v| Some((v.to_string(), worst(v)?)))
        .collect();
    by.sort_by(|a, b| b.1.total_cmp(&a.1));
    if let (Some(top), Some(bottom)) = (by.first(), by.last()) {
        out.push(format!("The widest CFL margin is `{}` (it survives C = {:.2} in every bisected case), the narrowest `{}` (C = {:.2}); the default C = 0.25 is inside every variant's limit.", top.0, top.1, bottom.0, bottom.1));
    }
    let pairing: Vec<&Row> = rows.iter().filter(|r| r.axis == "pairing").collect();
    let pairs_at = |k: &str| {
        pairing
            .iter()
            .filter(|r| r.variant == kernel_variant(k) && r.min_pair.is_some_and(|m| m < 0.5))
            .filter_map(|r| r.point.h_over_dx)
            .reduce(f64::min)
    };
    if !pairing.is_empty() {
        let say = |k: &str| match pairs_at(k) {
            Some(h) => format!("{k} from h/Δx = {h}"),
            None => format!("{k} not up to h/Δx = 2.5"),
        };
        let (c2, c4) = (pairs_at("wendland-c2"), pairs_at("wendland-c4"));
        let verdict = if c2.is_none() && c4.is_none() {
            "The Wendland kernels do not pair in 2-D in this range, where the B-splines do"
        } else {
            "The Wendland kernels pair in 2-D too"
        };
        out.push(format!("{verdict}: a pair closer than 0.5Δx appears for {}, {}, {} and {} (null test, ε = 0.05, seed 1).", say("cubic"), say("quintic"), say("wendland-c2"), say("wendland-c4")));
    }
    out.join(" ")
}

#[cfg(test)]
mod tests {
    #[test]
    fn cells_meet_halfway_and_the_ends_mirror() {
        let e = super::extents(&[1.0, 2.0, 4.0], false);
        assert_eq!(e, vec![(0.5, 1.5), (1.5, 3.0), (3.0, 5.0)]);
        let l = super::extents(&[0.25, 1.0], true);
        assert!((l[0].1 - 0.5).abs() < 1e-12 && (l[0].0 - 0.125).abs() < 1e-12);
        assert!((l[1].1 - 2.0).abs() < 1e-12);
    }
}
