//! The code revision of the numbers, part of every store key: a hash of the numerics
//! sources as tokens (comments, formatting, `use` lines and unit tests left out), so an edit
//! that cannot change a number keeps every stored record valid.

use std::path::{Path, PathBuf};

pub use crate::hash::fnv1a;

/// The code revision of the numbers: a hash of the source files that can change a result
/// (everything under `src/` but the renderers, the command line and the study drivers) and
/// of Cargo.lock, read from the build tree. A commit that touches only reports, tables or
/// flags keeps the store valid; any change to the numerics invalidates it. Without the
/// build tree (an installed binary), the package version. Compiler flags are not part of it:
/// the target CPU (`.cargo/config.toml`) picks the vector width, and every width computes the
/// same bits (`simd` tests; `scripts/store_equivalence.py` checks it on the stored runs).
pub fn revision() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    collect(&root.join("src"), &mut files);
    if files.is_empty() {
        return format!("v{}", env!("CARGO_PKG_VERSION"));
    }
    files.push(root.join("Cargo.lock"));
    files.sort();
    let mut text = String::new();
    for f in &files {
        let rel = f.strip_prefix(root).unwrap_or(f);
        text.push_str(&format!(
            "{}\n{}\n",
            rel.display(),
            canonical(&std::fs::read_to_string(f).unwrap_or_default())
        ));
    }
    format!("src-{}", fnv1a(&text))
}

/// Source text without what cannot change a number: comments, whitespace, commas (trailing
/// ones come and go), `use` and `mod x;` declarations (reordered), the braces of match-arm
/// and closure bodies, and the unit tests. A comment, a `cargo fmt` or a test edit keeps the
/// store valid; any change to a token that matters does not.
pub(crate) fn canonical(src: &str) -> String {
    let src = without_tests(&without_comments(src));
    let mut out = String::with_capacity(src.len());
    let mut rest = src.as_str();
    while let Some(i) = find_use(rest) {
        out.push_str(&rest[..i]);
        rest = rest[i..].find(';').map_or("", |j| &rest[i + j + 1..]);
    }
    out.push_str(rest);
    let flat: Vec<char> = out
        .chars()
        .filter(|c| !c.is_whitespace() && *c != ',')
        .collect();
    drop_arm_braces(&flat)
}

/// The text without its comments (`//` to the end of the line, `/* … */` nested, doc
/// comments included); string, raw-string and character literals are kept whole, so a `//`
/// inside one stays.
fn without_comments(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let (mut i, mut kept) = (0, 0);
    let cut = |out: &mut String, from: usize, to: usize, kept: &mut usize| {
        out.push_str(&src[*kept..from]);
        *kept = to;
    };
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                let end = src[i..].find('\n').map_or(b.len(), |n| i + n);
                cut(&mut out, i, end, &mut kept);
                i = end;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let (mut depth, mut j) = (0usize, i);
                while j < b.len() {
                    if b[j] == b'/' && b.get(j + 1) == Some(&b'*') {
                        (depth, j) = (depth + 1, j + 2);
                    } else if b[j] == b'*' && b.get(j + 1) == Some(&b'/') {
                        (depth, j) = (depth - 1, j + 2);
                        if depth == 0 {
                            break;
                        }
                    } else {
                        j += 1;
                    }
                }
                cut(&mut out, i, j.min(b.len()), &mut kept);
                i = j;
            }
            b'r' if matches!(b.get(i + 1), Some(b'"') | Some(b'#'))
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) =>
            {
                let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
                if b.get(i + 1 + hashes) != Some(&b'"') {
                    i += 1;
                    continue;
                }
                let close = format!("\"{}", "#".repeat(hashes));
                let body = i + 2 + hashes;
                i = src[body..]
                    .find(&close)
                    .map_or(b.len(), |n| body + n + close.len());
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            // A character literal ('x', '\n', '\u{..}'); a lifetime ('a) has no closing quote.
            b'\'' => {
                let close = if b.get(i + 1) == Some(&b'\\') {
                    src[i + 2..].find('\'').map(|n| i + 2 + n)
                } else {
                    let ch = src[i + 1..].chars().next().map_or(1, char::len_utf8);
                    (b.get(i + 1 + ch) == Some(&b'\'')).then_some(i + 1 + ch)
                };
                i = close.map_or(i + 1, |c| c + 1);
            }
            _ => i += 1,
        }
    }
    out.push_str(&src[kept.min(src.len())..]);
    out
}

/// The text without its `#[cfg(test)] mod tests { … }` blocks (braces counted outside
/// string and character literals).
fn without_tests(src: &str) -> String {
    const OPEN: &str = "#[cfg(test)]\nmod tests {";
    let mut out = String::with_capacity(src.len());
    let mut rest = src;
    while let Some(i) = rest.find(OPEN) {
        out.push_str(&rest[..i]);
        let body = &rest[i + OPEN.len() - 1..];
        rest = &body[block_len(body)..];
    }
    out.push_str(rest);
    out
}

/// The length in bytes of the `{ … }` block `s` starts with (all of `s` if it never closes).
fn block_len(s: &str) -> usize {
    let b = s.as_bytes();
    let (mut depth, mut i) = (0usize, 0);
    while i < b.len() {
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
            }
            // '{' and '}' as character literals.
            b'\'' if i + 2 < b.len() && b[i + 2] == b'\'' => i += 2,
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
        i += 1;
    }
    b.len()
}

/// `=>{…}` becomes `=>…` and `|x|{…}` becomes `|x|…`: a formatter adds and removes the
/// block around a match arm's or a closure's single expression.
fn drop_arm_braces(s: &[char]) -> String {
    let mut drop = vec![false; s.len()];
    for i in 2..s.len() {
        let after_arm = s[i - 1] == '>' && s[i - 2] == '=';
        if s[i] == '{' && (after_arm || s[i - 1] == '|') {
            let mut depth = 0usize;
            for (j, &c) in s.iter().enumerate().skip(i) {
                match c {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            drop[i] = true;
                            drop[j] = true;
                            break;
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    s.iter()
        .zip(&drop)
        .filter(|(_, d)| !**d)
        .map(|(c, _)| c)
        .collect()
}

/// The start of the next `use` declaration (at a line start, optionally `pub`).
fn find_use(s: &str) -> Option<usize> {
    let mut at = 0;
    for line in s.split_inclusive('\n') {
        let t = line.trim_start();
        let module = t.starts_with("mod ") || t.starts_with("pub mod ");
        // `mod x;` lines too (a formatter sorts them), but not inline `mod x { … }`.
        let decl =
            t.starts_with("use ") || t.starts_with("pub use ") || t.starts_with("pub(crate) use ");
        if decl || (module && t.trim_end().ends_with(';')) {
            return Some(at + (line.len() - t.len()));
        }
        at += line.len();
    }
    None
}

/// The numerics sources under `dir` (skipping the folders that cannot change a number).
fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        let name = e.file_name();
        if p.is_dir() {
            if !["report", "cli", "study"].contains(&name.to_string_lossy().as_ref()) {
                collect(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") && name != "tests.rs" {
            // `tests.rs` holds a `#[cfg(test)] mod tests;` (the test guards it).
            out.push(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A test edit keeps the revision, code after a test module still counts, and every
    /// `tests.rs` the revision skips is a test module.
    #[test]
    fn revision_ignores_unit_tests() {
        let code = "fn f() -> u8 { 1 }\n";
        let tests = "#[cfg(test)]\nmod tests {\n    #[test]\n    fn t() { let s = \"}\"; let c = '{'; assert!(s.len() == 1 && c != '}'); }\n}\n";
        let a = format!("{code}{tests}fn g() {{}}\n");
        let b = format!("{code}{}fn g() {{}}\n", tests.replace("== 1", "== 2"));
        assert_eq!(canonical(&a), canonical(&b));
        assert_ne!(
            canonical(&a),
            canonical(&a.replace("fn g() {}", "fn g() { h() }"))
        );
        let mut files = Vec::new();
        collect(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
            &mut files,
        );
        let mut all = Vec::new();
        collect_all(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut all);
        for t in all.iter().filter(|p| p.ends_with("tests.rs")) {
            let parent = std::fs::read_to_string(t.with_file_name("mod.rs")).unwrap();
            assert!(
                parent.contains("#[cfg(test)]\nmod tests;"),
                "{}",
                t.display()
            );
            assert!(!files.contains(t));
        }
    }

    fn collect_all(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            if e.path().is_dir() {
                collect_all(&e.path(), out);
            } else {
                out.push(e.path());
            }
        }
    }

    /// A comment-only change keeps the revision (and so every store key), whatever the
    /// comment holds; a `//` inside a string or a character stays code.
    #[test]
    fn comments_do_not_change_the_revision() {
        let code = "/// Doc with a { brace.\nfn f(x: f64) -> f64 { x * 2.0 } // note\n/* block /* nested */ } */\nconst U: &str = \"http://x\";\nconst C: char = '/';\nfn g<'a>(s: &'a str) -> &'a str { s }\nconst R: &str = r#\"a // b\"#;\n";
        let edited = code
            .replace(
                "Doc with a { brace.",
                "Other words entirely, and a } brace.",
            )
            .replace("// note", "// a different note")
            .replace("nested", "changed");
        assert_eq!(canonical(code), canonical(&edited));
        assert_ne!(
            canonical(code),
            canonical(&code.replace("x * 2.0", "x * 3.0"))
        );
        assert_ne!(
            canonical(code),
            canonical(&code.replace("http://x", "http://y"))
        );
        assert_ne!(
            canonical(code),
            canonical(&code.replace("a // b", "a // c"))
        );
        assert!(canonical(code).contains("http://x") && canonical(code).contains("'/'"));
        // Every numerics file of this crate: removing all its comments keeps the revision.
        let mut files = Vec::new();
        collect(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
            &mut files,
        );
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let stripped: String = text
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .collect::<Vec<_>>()
                .join("\n");
            assert_eq!(canonical(&text), canonical(&stripped), "{}", f.display());
        }
    }

    /// A reformat keeps the revision; a changed token does not.
    #[test]
    fn revision_ignores_formatting_only() {
        let a = "use a::b;\nuse c::d;\nmod m;\nfn f(x: u8) -> u8 { match x { 1 => { 2 } _ => 3, } }\nlet g = move |r| { r + 1 };";
        let b = "use c::d;\nuse a::b;\nmod m;\n\nfn f(x: u8) -> u8 {\n    match x {\n        1 => 2,\n        _ => 3,\n    }\n}\nlet g = move |r| r + 1;";
        assert_eq!(canonical(a), canonical(b));
        assert_ne!(canonical(a), canonical(&b.replace("=> 3", "=> 4")));
        assert_ne!(canonical(a), canonical(&b.replace("r + 1", "r - 1")));
    }
}
