//! `sphbench list`: components, variant keys (with their ranges), problems and variants.

use anyhow::Result;

use super::Stdout;
use crate::registry::{self, Family};
use crate::variant::keys;

pub fn run() -> Result<()> {
    let out = Stdout;
    for fam in Family::ALL {
        out.line(&format!("{}:", fam.key()))?;
        for c in registry::of(fam) {
            out.line(&format!("  {:<20} {}  [{}]", c.name, c.summary, c.citation))?;
        }
    }
    out.line("variant keys (file keys, or overrides: NAME+key=value):")?;
    for k in keys::KEYS {
        let default = k
            .default
            .map(|d| format!("; default {d}"))
            .unwrap_or_default();
        out.line(&format!(
            "  {:<28} {} ({}{default})",
            k.name,
            k.doc,
            k.kind.allowed()
        ))?;
    }
    out.line("scenes:")?;
    for p in crate::problem::PROBLEMS {
        let (lo, hi) = p.reynolds_range();
        out.line(&format!(
            "  {:<20} {} [Re = {}; --re in [{}, {}]]",
            p.name(),
            p.summary(),
            crate::error::short(p.reynolds()),
            crate::error::short(lo),
            crate::error::short(hi)
        ))?;
    }
    out.line("variants:")?;
    for p in crate::variant::all_paths() {
        match crate::variant::load(&p.to_string_lossy()) {
            Ok(v) => out.line(&format!("  {:<24} {}", v.name, v.description))?,
            Err(e) => out.line(&format!("  {:<24} INVALID: {e}", p.display()))?,
        }
    }
    out.line(&format!(
        "numerics revision: {} (part of every result-store key)",
        crate::study::store::revision()
    ))
}
