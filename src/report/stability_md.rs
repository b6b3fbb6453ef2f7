//! reports/stability.md, stability.csv and the stability figures, from the study's rows.

use std::fmt::Write as _;
use std::path::Path;

use polars::prelude::{Column, DataFrame};

use super::markdown::{first_seen, table as md};
use super::stability_maps as maps;
use super::svg::{self, Axes, Series, Style};
use crate::error::Result;
use crate::study::stability::{survives, Limit, Row, INFLECTIONS};

/// The CSV table: one row per run.
pub fn table(rows: &[Row]) -> Result<DataFrame> {
    let s = |f: fn(&Row) -> String| rows.iter().map(f).collect::<Vec<_>>();
    let o = |f: fn(&Row) -> Option<f64>| rows.iter().map(f).collect::<Vec<_>>();
    let cols = vec![
        Column::new("variant".into(), s(|r| r.variant.clone())),
        Column::new("case".into(), s(|r| r.case.clone())),
        Column::new("axis".into(), s(|r| r.axis.clone())),
        Column::new("cfl".into(), o(|r| r.point.cfl)),
        Column::new("fourier".into(), o(|r| r.point.fourier)),
        Column::new("c_over_u".into(), o(|r| r.point.c_over_u)),
        Column::new("h_over_dx".into(), o(|r| r.point.h_over_dx)),
        Column::new(
            "perturbation".into(),
            rows.iter().map(|r| r.point.eps).collect::<Vec<_>>(),
        ),
        Column::new(
            "seed".into(),
            rows.iter().map(|r| r.point.seed).collect::<Vec<_>>(),
        ),
        Column::new("re".into(), o(|r| r.point.re)),
        Column::new(
            "nx".into(),
            rows.iter().map(|r| r.point.nx as u64).collect::<Vec<_>>(),
        ),
        Column::new("outcome".into(), s(|r| r.outcome.clone())),
        Column::new(
            "failure_step".into(),
            rows.iter().map(|r| r.step).collect::<Vec<_>>(),
        ),
        Column::new("failure_time".into(), o(|r| r.time)),
        Column::new(
            "particle".into(),
            rows.iter().map(|r| r.particle).collect::<Vec<_>>(),
        ),
        Column::new(
            "steps".into(),
            rows.iter().map(|r| r.steps).collect::<Vec<_>>(),
        ),
        Column::new(
            "wall_seconds".into(),
            rows.iter().map(|r| r.wall_seconds).collect::<Vec<_>>(),
        ),
        Column::new("binding".into(), s(|r| r.binding.clone())),
        Column::new("density_growth".into(), o(|r| r.density_growth)),
        Column::new("kernel_growth".into(), o(|r| r.kernel_growth)),
        Column::new("min_pair".into(), o(|r| r.min_pair)),
        Column::new("command".into(), s(|r| r.command.clone())),
    ];
    Ok(DataFrame::new(rows.len(), cols)?)
}

/// The limits of one axis: variants × (case, nx), "survives up to a, fails at b (why)".
fn limits(out: &mut String, lims: &[Limit], axis: &str) {
    let here: Vec<&Limit> = own(lims).filter(|l| l.axis == axis).collect();
    let variants = first_seen(here.iter().map(|l| l.variant.as_str()));
    let mut cells: Vec<(&str, usize)> = Vec::new();
    for l in &here {
        if !cells.contains(&(l.case.as_str(), l.nx)) {
            cells.push((&l.case, l.nx));
        }
    }
    let head: Vec<String> = std::iter::once("variant".to_string())
        .chain(cells.iter().map(|(c, n)| format!("{c} nx={n}")))
        .collect();
    let body: Vec<Vec<String>> = variants
        .iter()
        .map(|v| {
            std::iter::once(format!("`{v}`"))
                .chain(cells.iter().map(|(c, n)| {
                    match here
                        .iter()
                        .find(|l| l.variant == *v && l.case == *c && l.nx == *n)
                    {
                        Some(l) => match (l.survived, l.failed) {
                            (Some(a), None) => format!("≥ {a}"),
                            (None, Some(b)) => format!("< {b} ({})", l.failure),
                            (Some(a), Some(b)) => format!("{a:.3}–{b:.3} ({})", l.failure),
                            (None, None) => "–".into(),
                        },
                        None => "–".into(),
                    }
                }))
                .collect()
        })
        .collect();
    md(out, &head, &body);
}

/// The limits at each variant's own h/Δx from an unperturbed start (the maps' per-h/Δx
/// limits are drawn in their own section).
fn own(lims: &[Limit]) -> impl Iterator<Item = &Limit> {
    lims.iter()
        .filter(|l| l.h_over_dx.is_none() && l.eps == 0.0)
}

/// stability_limits.csv: variant, case, nx and the largest surviving CFL and Fourier number.
fn limits_table(lims: &[Limit]) -> Result<DataFrame> {
    let lims: Vec<Limit> = own(lims).cloned().collect();
    let lims = &lims[..];
    let mut keys: Vec<(&str, &str, usize)> = Vec::new();
    for l in lims {
        if !keys.contains(&(l.variant.as_str(), l.case.as_str(), l.nx)) {
            keys.push((&l.variant, &l.case, l.nx));
        }
    }
    let get = |k: &(&str, &str, usize), axis: &str| {
        lims.iter()
            .find(|l| l.variant == k.0 && l.case == k.1 && l.nx == k.2 && l.axis == axis)
            .and_then(|l| l.survived)
    };
    let cols = vec![
        Column::new(
            "variant".into(),
            keys.iter().map(|k| k.0).collect::<Vec<_>>(),
        ),
        Column::new("case".into(), keys.iter().map(|k| k.1).collect::<Vec<_>>()),
        Column::new(
            "nx".into(),
            keys.iter().map(|k| k.2 as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            "cfl_limit".into(),
            keys.iter().map(|k| get(k, "cfl")).collect::<Vec<_>>(),
        ),
        Column::new(
            "fourier_limit".into(),
            keys.iter().map(|k| get(k, "fourier")).collect::<Vec<_>>(),
        ),
    ];
    Ok(DataFrame::new(keys.len(), cols)?)
}

/// Outcomes along a point axis: variants × axis values, the outcomes of its seeds.
fn outcomes(out: &mut String, rows: &[Row], axis: &str, case: &str, value: fn(&Row) -> String) {
    let here: Vec<&Row> = rows
        .iter()
        .filter(|r| r.axis == axis && r.case == case)
        .collect();
    if here.is_empty() {
        return;
    }
    let variants = first_seen(here.iter().map(|r| r.variant.as_str()));
    let values: Vec<String> = {
        let mut v: Vec<String> = Vec::new();
        for r in &here {
            let x = value(r);
            if !v.contains(&x) {
                v.push(x);
            }
        }
        v
    };
    let _ = writeln!(out, "**{axis} on {case}** (each cell: the outcome of every seed; `stable` means no hard and no soft failure)\n");
    let head: Vec<String> = std::iter::once("variant".to_string())
        .chain(values.iter().map(|x| format!("{axis} = {x}")))
        .collect();
    let body: Vec<Vec<String>> = variants
        .iter()
        .map(|v| {
            std::iter::once(format!("`{v}`"))
                .chain(values.iter().map(|x| {
                    here.iter()
                        .filter(|r| r.variant == *v && value(r) == *x)
                        .map(|r| match r.time {
                            Some(t) if r.outcome != "stable" => format!("{} @ t={t:.2}", r.outcome),
                            _ => r.outcome.clone(),
                        })
                        .collect::<Vec<_>>()
                        .join(", ")
                }))
                .collect()
        })
        .collect();
    md(out, &head, &body);
}

/// Fraction of seeds that survive, against ε, per variant (on one case).
fn eps_figure(dir: &Path, rows: &[Row], case: &str) -> Result<String> {
    let here: Vec<&Row> = rows
        .iter()
        .filter(|r| r.axis == "eps" && r.case == case)
        .collect();
    let series: Vec<Series> = first_seen(here.iter().map(|r| r.variant.as_str()))
        .into_iter()
        .map(|v| {
            let mut pts: Vec<(f64, f64)> = Vec::new();
            for eps in first_seen(here.iter().filter(|r| r.variant == v).map(|r| r.point.eps)) {
                let of: Vec<&&Row> = here
                    .iter()
                    .filter(|r| r.variant == v && r.point.eps == eps)
                    .collect();
                let ok = of
                    .iter()
                    .filter(|r| survives(r) && r.outcome == "stable")
                    .count();
                pts.push((eps, ok as f64 / of.len().max(1) as f64));
            }
            Series::new(v, pts, Style::LinePoints)
        })
        .collect();
    let name = format!("stability_eps_{case}.svg");
    let axes = Axes::linear(
        format!("{case}: fraction of seeds with no failure"),
        "initial disorder ε (Δx)",
        "stable fraction",
    );
    svg::line_chart(&dir.join(&name), &axes, &series)?;
    Ok(name)
}

/// Variants ranked by their stability margin: the smallest surviving CFL number over every
/// bisected case (a limit at the top of the range counts as the top), and the same for Fo.
fn margins(out: &mut String, lims: &[Limit]) {
    let lims: Vec<Limit> = own(lims).cloned().collect();
    let lims = &lims[..];
    let variants = first_seen(lims.iter().map(|l| l.variant.as_str()));
    let worst = |v: &str, axis: &str| {
        lims.iter()
            .filter(|l| l.variant == v && l.axis == axis)
            .map(|l| (l.survived.unwrap_or(0.0), format!("{} nx={}", l.case, l.nx)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    };
    let mut rows: Vec<(f64, Vec<String>)> = variants
        .iter()
        .map(|v| {
            let c = worst(v, "cfl");
            let f = worst(v, "fourier");
            let cell = |x: &Option<(f64, String)>| {
                x.as_ref()
                    .map(|(a, w)| format!("{a:.3} ({w})"))
                    .unwrap_or_else(|| "–".into())
            };
            (
                c.as_ref().map(|x| x.0).unwrap_or(0.0),
                vec![format!("`{v}`"), cell(&c), cell(&f)],
            )
        })
        .collect();
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    let body: Vec<Vec<String>> = rows
        .into_iter()
        .enumerate()
        .map(|(i, (_, mut r))| {
            r.insert(0, (i + 1).to_string());
            r
        })
        .collect();
    let _ = writeln!(out, "## Ranking by stability margin\n\nThe smallest surviving CFL number and Fourier number of each variant over every bisected case, and where it occurs (largest margin first).\n");
    md(
        out,
        &[
            "rank",
            "variant",
            "smallest CFL limit",
            "smallest Fourier limit",
        ]
        .map(String::from),
        &body,
    );
    let fo = |v: &str| {
        lims.iter()
            .filter(|l| l.variant == v && l.axis == "fourier" && l.case == "stokes-mms")
            .filter_map(|l| l.survived)
            .next()
    };
    if let (Some(m), Some(g)) = (
        fo("recommended-summation"),
        lims.iter()
            .filter(|l| {
                l.variant.contains("viscosity=monaghan")
                    && l.axis == "fourier"
                    && l.case == "stokes-mms"
            })
            .filter_map(|l| l.survived)
            .next(),
    ) {
        let _ = writeln!(out, "On stokes-mms, where the viscous limit sets the step, Monaghan's operator survives up to Fo = {g:.3} against {m:.3} for Morris' ({:.2}× smaller). The lattice-mode estimate behind the default step rule (`scheme::viscosity::lattice_rate`) predicts 2.78×. The default rule therefore gives Monaghan Fo = 0.125/2.78 = 0.045, the same margin to its limit as Morris' 0.125.\n", m / g);
    }
}

/// The pairing map: minimum pair distance reached (in Δx) against h/Δx per kernel on the
/// null test, and where clumping first appears beside the inflection-point prediction.
fn pairing(out: &mut String, dir: &Path, rows: &[Row]) -> Result<()> {
    let here: Vec<&Row> = rows.iter().filter(|r| r.axis == "pairing").collect();
    if here.is_empty() {
        return Ok(());
    }
    let mut series = Vec::new();
    let mut body = Vec::new();
    for (kernel, inflection) in INFLECTIONS {
        let of: Vec<&&Row> = here
            .iter()
            .filter(|r| r.variant.ends_with(&format!("kernel={kernel}")))
            .collect();
        let pts: Vec<(f64, f64)> = of
            .iter()
            .filter_map(|r| Some((r.point.h_over_dx?, r.min_pair?)))
            .collect();
        series.push(Series::new(*kernel, pts, Style::LinePoints));
        // The pair distance itself, not the first soft failure: a density fluctuation is
        // usually recorded first and would hide the clumping that follows.
        let first = of
            .iter()
            .find(|r| r.min_pair.is_some_and(|m| m < 0.5))
            .and_then(|r| r.point.h_over_dx);
        let cells: Vec<String> = of
            .iter()
            .map(|r| {
                format!(
                    "{}: {} (min pair {:.2})",
                    r.point.h_over_dx.unwrap_or(f64::NAN),
                    r.outcome,
                    r.min_pair.unwrap_or(f64::NAN)
                )
            })
            .collect();
        body.push(vec![
            format!("`{kernel}`"),
            format!("{inflection}"),
            first
                .map(|h| format!("{h}"))
                .unwrap_or_else(|| "none in the range".into()),
            cells.join("; "),
        ]);
    }
    let name = "stability_pairing.svg";
    let axes = Axes::linear(
        "null test, ε = 0.05: smallest pair distance reached",
        "h/Δx",
        "min pair distance (Δx)",
    );
    svg::line_chart(&dir.join(name), &axes, &series)?;
    let _ = writeln!(out, "## Pairing: kernels over h/Δx on the null test\n");
    let _ = writeln!(out, "Each kernel on the closed box at rest, started from a disorder of ε = 0.05Δx (seed 1). The third column reads the smallest pair distance reached over the run (the first soft failure recorded is usually the density fluctuation of the disordered start, which would hide the clumping that follows). The inflection point is where the nearest neighbours enter the kernel's flat core.\n");
    md(
        out,
        &[
            "kernel",
            "inflection h/Δx",
            "first h/Δx with a pair closer than 0.5Δx",
            "first soft failure at each h/Δx (smallest pair distance reached)",
        ]
        .map(String::from),
        &body,
    );
    let _ = writeln!(out, "![pairing]({name})\n");
    Ok(())
}

/// Writes stability.md, stability.csv and the figures.
pub fn write(
    dir: &Path,
    rows: &[Row],
    lims: &[Limit],
    plan_name: &str,
    command: &str,
    env: &str,
) -> Result<()> {
    crate::table::write_csv(&table(rows)?, &dir.join("stability.csv"))?;
    crate::table::write_csv(&limits_table(lims)?, &dir.join("stability_limits.csv"))?;
    let mut out = String::new();
    let _ = writeln!(out, "# Stability\n");
    let _ = writeln!(out, "{} runs of the {plan_name} plan. Hard failures stop a run (docs/physics.md, \"Failure rules\"): a non-finite value, a particle out of the domain or more than Δx/2 past a wall face, |ρ/ρ₀ − 1| ≥ 1, a speed above the sound speed, a sustained exponential growth of the kinetic energy, a collapse of the step. Soft failures are recorded at their first occurrence: density fluctuation above max(1 %, 2 Ma², the cavities' corner pressure), a particle faster than 10 U, clumping (a pair closer than 0.5Δx, or more than 1 % of particles with a neighbour within 0.7Δx), kernel-consistency loss (max |Σ V_b W_ab − 1| > 0.05), kinetic-energy growth where the flow should decay or stay at rest. `null-box` is the closed cavity with the lid stopped; `taylor-green` runs the scene `taylor-green-aligned` (the vortex from the axis-aligned lattice, at any nx; the turned start of `taylor-green` needs nx a multiple of 5).\n", rows.len());
    let _ = writeln!(out, "## Limits in the acoustic CFL number C (Δt = C h/(c + max|v|)), bisected to ±2 % in [0.05, 2] (2 is the top of the key's range)\n");
    let _ = writeln!(out, "A run survives when no hard failure stopped it within its end time (soft failures do not count against it here; they are in stability.csv). Every row of stability.csv carries the `sphbench run` command that reproduces it; `stability_limits.csv` lists the largest surviving numbers.\n");
    let _ = writeln!(out, "Each cell: the largest C that survived and the smallest that failed (with the failure). Other step limits stay at their defaults, so where the viscous limit binds the acoustic number stops mattering (the `binding` column of stability.csv says which limit set most steps).\n");
    let _ = writeln!(out, "**In short.** {}\n", maps::summary(rows, lims));
    limits(&mut out, lims, "cfl");
    let _ = writeln!(
        out,
        "## Limits in the Fourier number Fo (Δt = Fo h²/ν), bisected to ±2 % in [0.01, 2]\n"
    );
    limits(&mut out, lims, "fourier");
    margins(&mut out, lims);
    maps::cfl_vs_nx(&mut out, dir, lims)?;
    let _ = writeln!(
        out,
        "## Initial disorder, sound speed, h/Δx, Re and resolution\n"
    );
    for case in ["cavity-re100", "null-box", "taylor-green"] {
        outcomes(&mut out, rows, "eps", case, |r| format!("{}", r.point.eps));
        if rows.iter().any(|r| r.axis == "eps" && r.case == case) {
            let f = eps_figure(dir, rows, case)?;
            let _ = writeln!(out, "![{case}]({f})\n");
        }
    }
    outcomes(&mut out, rows, "c_over_u", "cavity-re100", |r| {
        format!("{}", r.point.c_over_u.unwrap_or(f64::NAN))
    });
    outcomes(&mut out, rows, "h_over_dx", "null-box", |r| {
        format!("{}", r.point.h_over_dx.unwrap_or(f64::NAN))
    });
    outcomes(&mut out, rows, "re", "cavity-re100", |r| {
        format!("{}", r.point.re.unwrap_or(f64::NAN))
    });
    outcomes(&mut out, rows, "nx", "cavity-re100", |r| {
        format!("{}", r.point.nx)
    });
    for case in ["cavity-re1", "stokes-mms", "poiseuille"] {
        outcomes(&mut out, rows, "default", case, |_| "default".into());
    }
    pairing(&mut out, dir, rows)?;
    maps::h_cfl(&mut out, dir, rows, lims)?;
    maps::cfl_fourier(&mut out, dir, rows)?;
    maps::re_eps(&mut out, dir, rows)?;
    maps::growth(&mut out, dir, rows)?;
    let _ = writeln!(
        out,
        "## How to rerun\n\n```\n{command}\n```\n\nMachine: {env}."
    );
    crate::output::write_atomic(&dir.join("stability.md"), out.as_bytes())?;
    Ok(())
}
