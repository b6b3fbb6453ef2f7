//! Markdown pieces shared by the report renderers.

use std::fmt::Write as _;

/// A markdown table (line breaks inside a cell become spaces).
pub fn table(out: &mut String, head: &[String], rows: &[Vec<String>]) {
    let _ = writeln!(out, "| {} |", head.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(head.len()));
    for r in rows {
        let _ = writeln!(out, "| {} |", r.join(" | ").replace('\n', " "));
    }
    out.push('\n');
}

/// The distinct items in order of first appearance (table rows and columns keep the
/// study's plan order).
pub fn first_seen<T: PartialEq>(xs: impl IntoIterator<Item = T>) -> Vec<T> {
    let mut v = Vec::new();
    for x in xs {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}
