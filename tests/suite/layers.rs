//! The layers of `src/` (docs/architecture.md): a module may name only modules of lower
//! layers, or of its own layer without a cycle. The test reads every `crate::` path in
//! the sources, unit tests included, and fails on the first one that climbs.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The layers, top first. docs/architecture.md says what each holds.
pub const LAYERS: &[&[&str]] = &[
    &["cli"],
    &["report"],
    &["study"],
    &["run"],
    &["dispatch"],
    &["score", "drift", "driver", "frame", "monitor"],
    &["variant"],
    &["registry"],
    &["executor"],
    &["solver"],
    &["scheme"],
    &["problem", "scattered"],
    &["kernel", "reference"],
    &["particles", "table", "particle_field"],
    &["neighbors", "output"],
    &["simd", "metrics", "hash", "suggest", "error"],
];

/// Top-level module → the top-level modules it names, with a file that names each.
pub type Graph = BTreeMap<String, BTreeMap<String, String>>;

/// The source without `//` comments (doc links name modules without using them).
fn without_comments(src: &str) -> String {
    src.lines()
        .map(|l| {
            // A `//` inside a string literal is rare in paths; an odd quote count keeps the line.
            match l.find("//") {
                Some(i) if l[..i].matches('"').count() % 2 == 0 => &l[..i],
                _ => l,
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The first identifier of each item of a `{…}` group, from just after its `{`, and
/// where the group closes.
fn group_heads(rest: &str) -> (Vec<String>, usize) {
    let head = |item: &str| item.trim().split("::").next().unwrap_or("").to_string();
    let (mut depth, mut item, mut heads) = (1, String::new(), Vec::new());
    for (i, ch) in rest.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 1 => {
                heads.push(head(&item));
                item.clear();
                continue;
            }
            _ => {}
        }
        if depth == 0 {
            heads.push(head(&item));
            return (heads, i);
        }
        item.push(ch);
    }
    (heads, rest.len())
}

/// The top-level modules `src` names through `crate::`.
pub fn named(src: &str) -> BTreeSet<String> {
    let text = without_comments(src);
    let mut out = BTreeSet::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + "crate::".len()..];
        if after.starts_with('{') {
            let (heads, end) = group_heads(&after[1..]);
            out.extend(heads);
            rest = &after[1 + end..];
        } else {
            let n = after
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            out.insert(after[..n].to_string());
            rest = &after[n..];
        }
    }
    out.retain(|m| !m.is_empty() && m != "self");
    out
}

/// The names lib.rs re-exports at the crate root (`pub use error::{Error, Result}`), with the
/// module each comes from: `crate::Error` is a use of `error`.
fn root_aliases(lib: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for line in without_comments(lib).lines() {
        let Some(rest) = line.trim().strip_prefix("pub use ") else {
            continue;
        };
        let (module, items) = rest
            .trim_end_matches(';')
            .split_once("::")
            .unwrap_or((rest, ""));
        for item in items.trim_matches(|c| c == '{' || c == '}').split(',') {
            out.insert(item.trim().to_string(), module.trim().to_string());
        }
    }
    out
}

/// The graph of `root` (a `src/` folder): every `.rs` file but lib.rs and main.rs.
pub fn graph(root: &Path) -> Graph {
    let aliases = root_aliases(&std::fs::read_to_string(root.join("lib.rs")).unwrap_or_default());
    let mut g = Graph::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let rel = p
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            if !rel.ends_with(".rs") || rel == "lib.rs" || rel == "main.rs" {
                continue;
            }
            let top = rel
                .split('/')
                .next()
                .unwrap()
                .trim_end_matches(".rs")
                .to_string();
            let src = std::fs::read_to_string(&p).unwrap();
            let modules = named(&src)
                .into_iter()
                .map(|m| aliases.get(&m).cloned().unwrap_or(m));
            for m in modules.filter(|m| *m != top) {
                g.entry(top.clone())
                    .or_default()
                    .entry(m)
                    .or_insert(rel.clone());
            }
        }
    }
    g
}

/// Every breach of the layers in `g`: an edge up, a module no layer holds, and a cycle
/// within a layer.
pub fn breaches(g: &Graph, layers: &[&[&str]]) -> Vec<String> {
    let level = |m: &str| layers.iter().position(|l| l.contains(&m));
    let mut out = Vec::new();
    for (a, uses) in g {
        for (b, file) in uses {
            match (level(a), level(b)) {
                (Some(la), Some(lb)) if lb < la => out.push(format!(
                    "{file}: `{a}` (layer {la}) names `{b}` (layer {lb}, above it)"
                )),
                (None, _) => out.push(format!("{file}: module `{a}` is in no layer")),
                (_, None) => out.push(format!("{file}: names `{b}`, which is in no layer")),
                _ => {}
            }
        }
    }
    // A cycle inside a layer: a module that reaches itself through modules of its layer.
    for layer in layers {
        for &start in *layer {
            let mut seen = BTreeSet::new();
            let mut todo = vec![start.to_string()];
            while let Some(m) = todo.pop() {
                for next in g.get(&m).into_iter().flat_map(|u| u.keys()) {
                    if next == start {
                        out.push(format!(
                            "cycle in layer {layer:?} through `{start}` and `{m}`"
                        ));
                    } else if layer.contains(&next.as_str()) && seen.insert(next.clone()) {
                        todo.push(next.clone());
                    }
                }
            }
        }
    }
    out
}

#[test]
fn no_module_names_a_higher_layer() {
    let g = graph(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert!(g.len() >= 20, "only {} modules read", g.len());
    let bad = breaches(&g, LAYERS);
    assert!(bad.is_empty(), "layering breaches:\n{}", bad.join("\n"));
}

/// The checker sees what it must: grouped and nested imports, inline paths; not comments.
#[test]
fn the_reader_finds_grouped_inline_and_not_commented_paths() {
    let src = "use crate::{a::b, c, d::{e, f}};\nfn x() { crate::g::h(); } // crate::z\n";
    let want: BTreeSet<String> = ["a", "c", "d", "g"].map(String::from).into();
    assert_eq!(named(src), want);
    let lib = "pub mod error;\npub use error::{Error, Result};\n";
    assert_eq!(
        root_aliases(lib).get("Result").map(String::as_str),
        Some("error")
    );
}

/// A lower module that names a higher one, and two modules of a layer that name each other,
/// are both caught (the check can fail).
#[test]
fn an_upward_edge_and_a_cycle_in_a_layer_are_caught() {
    let mut g = Graph::new();
    let edge = |g: &mut Graph, a: &str, b: &str| {
        g.entry(a.into())
            .or_default()
            .insert(b.into(), format!("{a}.rs"));
    };
    edge(&mut g, "error", "output");
    edge(&mut g, "driver", "monitor");
    edge(&mut g, "monitor", "driver");
    let bad = breaches(&g, LAYERS);
    assert!(
        bad.iter()
            .any(|b| b.contains("`error`") && b.contains("above it")),
        "{bad:?}"
    );
    assert!(bad.iter().any(|b| b.starts_with("cycle")), "{bad:?}");
    edge(&mut g, "newthing", "error");
    assert!(breaches(&g, LAYERS)
        .iter()
        .any(|b| b.contains("in no layer")));
}
