//! reports/paper.md: the paper's three cases with figures and numbers, the closing table,
//! the open-choice search and the departure search, from `study::paper`'s tables.

use std::fmt::Write as _;
use std::path::Path;

use super::markdown::table;
use crate::error::Result;
use crate::run::RunResult;
use crate::study::analysis::verdicts::status_of;
use crate::study::paper::{failure_mode, FigureChoice, Findings, SetRow, CASES, OPEN_CHOICES};
use crate::study::store::Record;

/// A case's figure: the choice, the run's record and its whole result (the profiles).
pub struct Figure {
    pub choice: FigureChoice,
    pub record: Record,
    pub result: Option<RunResult>,
}

impl Figure {
    pub fn file(&self) -> String {
        format!("paper_{}.svg", self.choice.case)
    }
}

pub struct Context<'a> {
    pub command: &'a str,
    pub revision: &'a str,
    pub environment: String,
    pub quick: bool,
    pub missing: &'a [String],
}

/// What the paper says of each case, and what our figure draws against.
struct Claim {
    case: &'static str,
    figures: &'static str,
    /// What the paper compared with.
    against: &'static str,
    words: &'static str,
    /// The reference lines in our figure, and what to read beside them.
    drawn_against: &'static str,
    note: &'static str,
}

const CLAIMS: [Claim; 3] = [
    Claim {
        case: "stokes-mms",
        figures: "Fig. 1",
        against: "the analytic solution (eq. 14, corrected)",
        words: "the horizontal centreline against the analytic profile, Re = 10⁻⁶, h = 1.3Δx",
        drawn_against: "the exact solution (eq. 14, corrected)",
        note: "The field error is the RMS of |v − v_exact| over every particle. With P = c²ρ and the paper's sound-speed rule, c is some 8·10⁴ U here, and the particles keep an acoustic motion of tens of U (the `fast-particle` flag) that the centreline interpolation averages out.",
    },
    Claim {
        case: "cavity-re1",
        figures: "Figs. 4–5",
        against: "Liu & Liu (2003)",
        words: "\"satisfactory\" against Liu & Liu's results, Re = 1, h = Δx",
        drawn_against: "our FD solution",
        note: "Liu & Liu's Re = 1 profiles are not available to us as data, so the figure has the FD solution only.",
    },
    Claim {
        case: "cavity-re100",
        figures: "Figs. 6–7",
        against: "Ghia et al. (1982)",
        words: "\"satisfactory\" against Ghia, Re = 100, h = 1.3Δx, 64 000 fluid particles",
        drawn_against: "our FD solution and Ghia et al. (1982)",
        note: "",
    },
];

fn pct(x: Option<f64>) -> String {
    x.map(|v| format!("{:.2} %", 100.0 * v))
        .unwrap_or_else(|| "–".into())
}

/// A table cell: the status and the error when the run finished, else the short reason.
/// A run in one cell: a failure's mode and step, or the error, status and first flag.
fn cell(r: Option<&Record>) -> String {
    let Some(r) = r else {
        return "not run".into();
    };
    match r.status.as_str() {
        "failed" => match failure_mode(r) {
            "other" => format!("failed: {}", r.reason.chars().take(50).collect::<String>()),
            mode => format!("failed: {mode} (step {})", r.steps),
        },
        "degenerate" => "degenerate (no flow)".into(),
        status => {
            let flag = match (&r.drift, &r.soft_failure) {
                (Some(d), _) => d.split(" (").next().unwrap_or(d).to_string(),
                (None, Some(f)) => f.clone(),
                (None, None) => "clean".into(),
            };
            format!("{} ({status}; {flag})", pct(r.centreline_error()))
        }
    }
}

fn run_command(c: &FigureChoice) -> String {
    format!(
        "sphbench run --scene {} --variant '{}' --nx {}",
        c.case, c.spec, c.nx
    )
}

/// The errors of a record in words: u and v against the primary reference, Ghia's where
/// there are Ghia's points, the field error where there is an exact field.
fn errors(r: &Record) -> String {
    let mut parts = vec![format!("u {}, v {}", pct(r.u_rms), pct(r.v_rms))];
    if r.u_rms_ghia.is_some() {
        parts.push(format!(
            "against Ghia u {}, v {}",
            pct(r.u_rms_ghia),
            pct(r.v_rms_ghia)
        ));
    }
    if r.field_rms.is_some() {
        parts.push(format!("field {}", pct(r.field_rms)));
    }
    parts.join("; ")
}

fn figures(out: &mut String, figs: &[Figure], dir: &Path) -> Result<()> {
    for claim in &CLAIMS {
        let case = claim.case;
        let _ = writeln!(out, "## {}: {case}\n", claim.figures);
        let _ = writeln!(out, "The paper: {}.\n", claim.words);
        let Some(f) = figs.iter().find(|f| f.choice.case == case) else {
            let _ = writeln!(
                out,
                "No set tried ran this case, so there is no figure (the search tables below give each failure).\n"
            );
            continue;
        };
        let c = &f.choice;
        let what = match (c.family.as_str(), c.member.as_str()) {
            ("open-choice", "as printed") => "the printed scheme".to_string(),
            ("open-choice", m) => format!("the printed scheme with the open choices `{m}`"),
            (_, m) => format!("the printed scheme with the departures `{m}`"),
        };
        if let Some(res) = &f.result {
            let (title, sph) = (
                super::run_output::run_title(res),
                "SPH, window mean (129 points)",
            );
            let (pr, label) = (&res.profiles, &res.reference_label);
            super::run_output::centerlines_svg(&dir.join(f.file()), &title, pr, label, sph)?;
            let _ = writeln!(out, "![{case}]({})\n", f.file());
        }
        let _ = writeln!(
            out,
            "Drawn: {what}, nx = {}, against {}. {}\n",
            c.nx, claim.drawn_against, claim.note
        );
        let _ = writeln!(
            out,
            "- status: {}\n- errors (RMS over the centrelines, % of U): {}\n- command: `{}`\n",
            status_of(&f.record),
            errors(&f.record),
            run_command(c)
        );
    }
    Ok(())
}

/// The closing table: per case, the claim, the printed scheme, the run drawn and what it needed.
fn closing(out: &mut String, open: &[SetRow], figs: &[Figure]) {
    let _ = writeln!(out, "## What the paper claims and what we measure\n");
    let printed = open.iter().find(|s| s.size == 0);
    let head = [
        "case".to_string(),
        "the paper".into(),
        "printed scheme".into(),
        "the run drawn (mean of the u and v errors)".into(),
        "choices it needed".into(),
    ];
    let body: Vec<Vec<String>> = CLAIMS
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let drawn = figs.iter().find(|f| f.choice.case == c.case);
            vec![
                c.case.to_string(),
                format!("{}: satisfactory against {}", c.figures, c.against),
                cell(printed.and_then(|s| s.cases[i].as_ref())),
                drawn.map_or("none".into(), |f| {
                    format!(
                        "{} ({}, nx = {})",
                        pct(f.record.centreline_error()),
                        f.record.status,
                        f.choice.nx
                    )
                }),
                drawn.map_or("–".into(), |f| match f.choice.member.as_str() {
                    "as printed" => "none".into(),
                    m if f.choice.family == "open-choice" => format!("open choices only: `{m}`"),
                    m => format!("departures: `{m}`"),
                }),
            ]
        })
        .collect();
    table(out, &head, &body);
}

pub(super) fn set_line(what: &str, s: Option<&SetRow>) -> String {
    match s {
        None => format!("- No set {what}.\n"),
        Some(s) => {
            let cases: Vec<String> = CASES
                .iter()
                .zip(&s.cases)
                .map(|(c, r)| format!("{c} {}", cell(r.as_ref())))
                .collect();
            format!(
                "- Smallest set that {what}: **`{}`** ({} changed): {}.\n",
                s.member,
                s.size,
                cases.join("; ")
            )
        }
    }
}

fn search_table(out: &mut String, rows: &[SetRow], first: &str) {
    let head: Vec<String> = std::iter::once(first.to_string())
        .chain(CASES.iter().map(|c| c.to_string()))
        .collect();
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|s| {
            std::iter::once(format!("`{}`", s.member))
                .chain(s.cases.iter().map(|r| cell(r.as_ref())))
                .collect()
        })
        .collect();
    table(out, &head, &body);
}

fn open_search(out: &mut String, rows: &[SetRow], f: &Findings, quick: bool) {
    let _ = writeln!(out, "## The open-choice search\n");
    let _ = writeln!(
        out,
        "The printed scheme (`variants/paper.toml`) under every combination of the choices the paper leaves open, {} sets on the three cases at {}. Without a moving wall the lid choices do nothing, so on stokes-mms they are left out and those sets share one run. Re = 100 is run for the printed scheme, every single choice and every set that ran cavity-re1 (neither failed nor degenerate): a set that fails at Re = 1 cannot run all three, and at nx = 80 a run that does not fail takes minutes, so those cells read `not run`. A set *runs* a case when it neither fails nor freezes (degenerate), *finishes* it when the run ends steady or completed, and is *clean* without a soft failure after the lid ramp or a drift.\n",
        rows.len(),
        if quick {
            "nx = 20 (the quick plan)"
        } else {
            "the paper's nx = 40 (1600 fluid particles), except Re = 100 at nx = 80: the paper used 64 000 fluid particles (nx ≈ 253), some 250 times the cost of nx = 40, and nx = 80 stands in"
        }
    );
    let head = ["choice", "paper.toml", "alternatives", "why"].map(String::from);
    let body: Vec<Vec<String>> = OPEN_CHOICES
        .iter()
        .map(|c| {
            vec![
                c.name.to_string(),
                c.printed.to_string(),
                c.levels
                    .iter()
                    .map(|l| format!("`{l}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                c.why.to_string(),
            ]
        })
        .collect();
    table(out, &head, &body);
    out.push_str(&set_line("runs all three", f.open_ran));
    out.push_str(&set_line("finishes all three", f.open_finished));
    out.push_str(&set_line("is clean on all three", f.open_clean));
    if let Some(b) = f.open_best {
        let cases: Vec<String> = CASES
            .iter()
            .zip(&b.cases)
            .map(|(c, r)| format!("{c} {}", cell(r.as_ref())))
            .collect();
        let _ = writeln!(
            out,
            "- Best set (most cases finished, then clean, then the lowest mean error): **`{}`**: {}.",
            b.member,
            cases.join("; ")
        );
    }
    out.push('\n');
    let head = [
        "case",
        "clean",
        "flagged",
        "ran, not finished",
        "failed or degenerate",
        "failure modes",
    ]
    .map(String::from);
    let modes = crate::study::paper::failure_modes(rows);
    let body: Vec<Vec<String>> = crate::study::paper::tally(rows)
        .iter()
        .zip(&modes)
        .map(|((c, n), (_, m))| {
            let m: Vec<String> = m.iter().map(|(k, x)| format!("{k} {x}")).collect();
            vec![
                c.to_string(),
                n[0].to_string(),
                n[1].to_string(),
                n[2].to_string(),
                n[3].to_string(),
                m.join(", "),
            ]
        })
        .collect();
    table(out, &head, &body);
}

fn departure_search(out: &mut String, rows: &[SetRow], f: &Findings) {
    let _ = writeln!(out, "## Departures from what the paper prints\n");
    if rows.is_empty() {
        let _ = writeln!(out, "Not in this plan.\n");
        return;
    }
    let _ = writeln!(
        out,
        "After the open choices: single component changes (wall model, EOS, density form, sound-speed length) alone and combined, with the open choices one at a time, {} sets at nx = 20 (the convergence study's departure search; `variants/paper-nearest.toml` is its pick).\n",
        rows.len()
    );
    out.push_str(&set_line("runs all three", f.departure_ran));
    out.push_str(&set_line("finishes all three", f.departure_finished));
    out.push('\n');
}

/// The sets a page lists at most, so that every page stays short enough to read.
const SETS_PER_PAGE: usize = 150;

/// Every set of a search, `SETS_PER_PAGE` to a page named `stem-N.md`, with links from `out`.
fn set_pages(
    out: &mut String,
    dir: &Path,
    stem: &str,
    rows: &[SetRow],
    first: &str,
    footer: &str,
) -> Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    let _ = writeln!(out, "Every set tried, {SETS_PER_PAGE} to a page (error: mean of the u and v centreline RMS, % of U; the field RMS on stokes-mms is in the figure's section):\n");
    for (i, chunk) in rows.chunks(SETS_PER_PAGE).enumerate() {
        let name = format!("{stem}-{}.md", i + 1);
        let (from, to) = (i * SETS_PER_PAGE + 1, i * SETS_PER_PAGE + chunk.len());
        let _ = writeln!(out, "- [sets {from}–{to}]({name})");
        let mut page = format!(
            "# The paper: {first}, sets {from}–{to} of {}\n\nPart of [paper.md](paper.md).\n\n",
            rows.len()
        );
        search_table(&mut page, chunk, first);
        page.push_str(footer);
        crate::output::write_atomic(&dir.join(&name), page.as_bytes())?;
    }
    out.push('\n');
    Ok(())
}

/// Writes paper.md and its figures into `dir` (a staging folder).
pub fn write(
    dir: &Path,
    open: &[SetRow],
    departures: &[SetRow],
    f: &Findings,
    figs: &[Figure],
    ctx: &Context,
) -> Result<()> {
    let mut out = String::from("# The paper, reproduced\n\n");
    let _ = writeln!(
        out,
        "Coelho & Bertoldi, *Confined Flow Study using Smoothed Particle Hydrodynamics*, solve three cases with one SPH scheme and call the results satisfactory from plots. This report runs their scheme as printed (with the misprints corrected, docs/physics.md), searches the choices they leave open, and puts numbers on each comparison. Code revision `{}`.\n",
        ctx.revision
    );
    figures(&mut out, figs, dir)?;
    closing(&mut out, open, figs);
    let footer = format!(
        "\n## How to rerun\n\n```\n{}\n```\n\nCode revision `{}`.\n",
        ctx.command, ctx.revision
    );
    open_search(&mut out, open, f, ctx.quick);
    set_pages(
        &mut out,
        dir,
        "paper-open-sets",
        open,
        "open choices",
        &footer,
    )?;
    departure_search(&mut out, departures, f);
    set_pages(
        &mut out,
        dir,
        "paper-departure-sets",
        departures,
        "departures",
        &footer,
    )?;
    if !ctx.missing.is_empty() {
        let _ = writeln!(out, "## Planned runs not in the store\n");
        for m in ctx.missing {
            let _ = writeln!(out, "- {m}");
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "## How to rerun\n\n```\n{}\n```\n\nThe runs are kept in the study's store (`store/`), so the same command resumes and reruns only the figures' runs. Machine: {}.",
        ctx.command, ctx.environment
    );
    crate::output::write_atomic(&dir.join("paper.md"), out.as_bytes())?;
    Ok(())
}
