//! The opening of convergence.md: the card's questions answered in a line each, then the
//! three-grid verdict per problem, each with a link to the page that holds its table.

use std::fmt::Write as _;

use super::convergence_md::pct;
use super::markdown::table as md;
use super::verification_md::verdict;
use crate::study::analysis::answers::{base_value, cells, Cell, QUESTIONS, SAME_WITHIN};
use crate::study::analysis::verdicts::SequenceRow;
use crate::study::store::Record;

/// The page of the families around `base`, and the anchor of one family's table there.
pub fn around_page(base: &str) -> String {
    format!("convergence-around-{}.md", base.replace(['+', '='], "-"))
}

fn anchor(family: &str, base: &str) -> String {
    format!("{family}-around-{base}")
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_')
        .collect()
}

/// One problem of one family: which choice is better, by how much and at what cost; `None`
/// where no member other than the base is clean (those are listed apart).
fn cell_text(c: &Cell, family: &str) -> Option<String> {
    let at = format!("{} nx = {}", c.scene, c.nx);
    let b = c.best?;
    Some(match (c.base, c.ratios(), c.better()) {
        (Some(base), Some((e, t)), Some(true)) => format!(
            "{at}: **`{}`** over the base's `{}`, {e:.2}× its error at {t:.2}× its time",
            b.member,
            base_value(base, family)
        ),
        (Some(base), Some((e, t)), Some(false)) => format!(
            "{at}: the base's **`{}`** (the next, `{}`, at {e:.2}× its error, {t:.2}× its time)",
            base_value(base, family),
            b.member
        ),
        (Some(base), Some((e, t)), None) => format!(
            "{at}: no difference beyond noise (`{}` at {e:.2}× the base's `{}` error, {t:.2}× its time)",
            b.member,
            base_value(base, family)
        ),
        _ => format!("{at}: only `{}` clean, {} (the base is not)", b.member, pct(b.error())),
    })
}

/// The card's questions, one line per family and base.
pub fn answers(out: &mut String, rows: &[Record], bases: &[&str]) {
    let _ = writeln!(
        out,
        "## Which choice is better, by how much, at what cost\n"
    );
    let _ = writeln!(out, "One factor at a time around each base, at the finest resolution each family ran on each problem, clean runs that finished as intended only (error: mean of the u and v centreline RMS against the FD reference or the exact solution; for transient problems the particle L2 at the last scored time). A choice is better only by more than two standard errors of the difference and more than {:.0} % of the base's error. `k of n clean`: the family's members there.\n", 100.0 * SAME_WITHIN);
    for &(family, words) in QUESTIONS {
        let mut lines = Vec::new();
        for base in bases {
            let of_base: Vec<&Record> = rows
                .iter()
                .filter(|r| r.base == *base && r.dt.is_none())
                .collect();
            let cs = cells(&of_base, family);
            if cs.is_empty() {
                continue;
            }
            let clean: usize = cs.iter().map(|c| c.clean).sum();
            let all: usize = cs.iter().map(|c| c.members).sum();
            let said: Vec<String> = cs.iter().filter_map(|c| cell_text(c, family)).collect();
            let none: Vec<&str> = cs
                .iter()
                .filter(|c| c.best.is_none())
                .map(|c| c.scene)
                .collect();
            let none = if none.is_empty() {
                String::new()
            } else {
                format!("; no clean alternative on {}", none.join(", "))
            };
            let said = [said.join("; "), none]
                .join("")
                .trim_start_matches("; ")
                .to_string();
            lines.push(format!(
                "- around [`{base}`]({}#{}) ({clean} of {all} clean): {said}.",
                around_page(base),
                anchor(family, base),
            ));
        }
        if !lines.is_empty() {
            let _ = writeln!(out, "**{words}.**\n\n{}\n", lines.join("\n"));
        }
    }
}

/// Per problem, the three-grid verdict of each base and scored variant named in `variants`,
/// and its error at the finest clean level.
pub fn verdicts(out: &mut String, seqs: &[SequenceRow], variants: &[&str]) {
    let _ = writeln!(
        out,
        "## Does it converge? The three-grid verdict per problem\n"
    );
    let _ = writeln!(out, "Clean levels only; a problem whose every level is flagged is `not clean`. Error as above. The statistics are in [Convergence over resolutions](#convergence-over-resolutions-three-grid-statistics).\n");
    let head = [
        "problem",
        "variant",
        "verdict",
        "finest clean level",
        "levels left out",
    ]
    .map(String::from);
    let body: Vec<Vec<String>> = seqs
        .iter()
        .filter(|s| s.family == "base" && variants.contains(&s.variant.as_str()))
        .map(|s| {
            let finest = s.seq.levels.last();
            vec![
                s.scene.clone(),
                format!("`{}`", s.variant),
                if finest.is_none() {
                    "not clean".into()
                } else {
                    verdict(&s.seq)
                },
                finest.map_or("–".into(), |l| {
                    format!("{}: {}", l.nx, pct(Some(l.error)))
                }),
                s.left_out.len().to_string(),
            ]
        })
        .collect();
    md(out, &head, &body);
}
