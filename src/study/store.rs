//! The result store: one JSON record per finished run (whatever its status), written by
//! temp file + rename the moment the run ends, so a kill at any instant leaves either the
//! whole record or none. A directory of small files rather than an embedded database: it
//! needs no dependency, two machines' stores merge by copying files, and a record can be
//! read with any tool. The file name is the key: a hash of everything that decides the
//! result (resolved variant, problem, nx, options, code revision).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::matrix::Planned;
use crate::error::Result;
use crate::run::RunResult;

/// One stored run: what was planned, what the variant resolved to, and the result's
/// numbers (the table columns).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Record {
    pub key: String,
    pub revision: String,
    pub scene: String,
    pub spec: String,
    /// The variant's canonical name (overrides in key-table order).
    pub variant: String,
    pub nx: usize,
    pub base: String,
    pub family: String,
    pub member: String,
    pub kernel: String,
    pub density: String,
    pub viscosity: String,
    pub wall: String,
    pub eos: String,
    pub integrator: String,
    /// NaN when the variant leaves h/Δx to the run and the run never started.
    #[serde(deserialize_with = "nan_if_null")]
    pub h_over_dx: f64,
    pub dt: Option<f64>,
    pub t_end: Option<f64>,
    pub status: String,
    pub reason: String,
    pub soft_failure: Option<String>,
    pub steps: u64,
    #[serde(deserialize_with = "nan_if_null")]
    pub wall_seconds: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub simulated_time: f64,
    pub field_rms: Option<f64>,
    pub u_rms: Option<f64>,
    pub v_rms: Option<f64>,
    pub u_rms_ghia: Option<f64>,
    pub v_rms_ghia: Option<f64>,
    pub u_sem: Option<f64>,
    pub v_sem: Option<f64>,
    pub steady_resolution: Option<f64>,
    /// The last scored time of a transient problem: L2, L∞ and the decay-rate error.
    pub l2: Option<f64>,
    pub linf: Option<f64>,
    pub decay_rate_error: Option<f64>,
}

/// JSON has no NaN: serde_json writes it as null, which reads back as NaN here, so a record
/// with an undefined number is still a record and not a missing run rerun forever.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl Record {
    /// The record of a finished run.
    pub fn of(
        p: &Planned,
        key: &str,
        revision: &str,
        v: &crate::variant::Variant,
        r: &RunResult,
    ) -> Self {
        use crate::registry::Family;
        let last = r.checkpoints.last();
        Record {
            key: key.into(),
            revision: revision.into(),
            scene: p.scene.into(),
            spec: p.spec.clone(),
            variant: v.name.clone(),
            nx: p.nx,
            base: p.base.clone(),
            family: p.family.clone(),
            member: p.member.clone(),
            kernel: v.component(Family::Kernel).into(),
            density: v.component(Family::Density).into(),
            viscosity: v.component(Family::Viscosity).into(),
            wall: v.component(Family::Wall).into(),
            eos: v.component(Family::Eos).into(),
            integrator: v.component(Family::Integrator).into(),
            h_over_dx: r.h_over_dx,
            dt: p.dt,
            t_end: p.t_end,
            status: r.status.label().into(),
            reason: r.reason.clone(),
            soft_failure: r.soft_failure.map(|s| s.kind.name().to_string()),
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            simulated_time: r.simulated_time_scaled,
            field_rms: r.errors.field_rms,
            u_rms: r.errors.u_rms,
            v_rms: r.errors.v_rms,
            u_rms_ghia: r.errors.u_rms_ghia,
            v_rms_ghia: r.errors.v_rms_ghia,
            u_sem: r.errors.u_sem,
            v_sem: r.errors.v_sem,
            steady_resolution: r.steady_resolution,
            l2: last.map(|c| c.l2),
            linf: last.map(|c| c.linf),
            decay_rate_error: last.and_then(|c| c.decay_rate_error),
        }
    }

    /// The record of a run the harness refused before it started (its step cap, say).
    pub fn refused(
        p: &Planned,
        key: &str,
        revision: &str,
        v: &crate::variant::Variant,
        why: &str,
    ) -> Self {
        let mut r = Record::of(p, key, revision, v, &RunResult::default());
        r.status = "failed".into();
        r.reason = format!("refused: {why}");
        r.h_over_dx = v.h_over_dx.unwrap_or(f64::NAN);
        r
    }

    /// The figure of merit: for a problem scored in time (taylor-green, the channels) the
    /// particle L2 error at its last scored time (the steady state of a channel); otherwise
    /// the mean of the centreline RMS errors against the primary reference (the FD solution
    /// for the cavities, the exact one for stokes-mms).
    pub fn error(&self) -> Option<f64> {
        match (self.l2, self.u_rms, self.v_rms) {
            (Some(l2), _, _) => Some(l2),
            (None, Some(u), Some(v)) => Some(0.5 * (u + v)),
            _ => None,
        }
    }
}

/// FNV-1a, 64 bit: a stable hash (std's `DefaultHasher` may change between releases).
pub fn fnv1a(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The key of a planned run: everything that decides its numbers.
pub fn key(p: &Planned, v: &crate::variant::Variant, revision: &str) -> String {
    let settings: Vec<String> = v.settings.iter().map(|(k, x)| format!("{k}={x}")).collect();
    fnv1a(&format!(
        "{revision}|{}|{}|{:?}|{:?}|{}",
        p.scene,
        p.nx,
        p.dt,
        p.t_end,
        settings.join(";")
    ))
}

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

/// Source text without what a formatter may change: whitespace, commas (trailing ones come
/// and go), `use` and `mod x;` declarations (reordered) and the braces of match-arm and
/// closure bodies; and without the unit tests, which cannot change a result. A `cargo fmt`
/// or a test edit keeps the store valid; any change to a token that matters does not.
fn canonical(src: &str) -> String {
    let src = without_tests(src);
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

/// A store folder.
pub struct Store {
    pub dir: PathBuf,
}

impl Store {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{key}.json"))
    }

    /// The record of a key, if stored. A file that does not parse is not a result (it
    /// cannot be half-written; it may come from another version) and reads as missing.
    pub fn get(&self, key: &str) -> Option<Record> {
        let text = std::fs::read_to_string(self.path(key)).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Writes a record atomically.
    pub fn put(&self, r: &Record) -> Result<()> {
        let fail = |message: String| crate::error::Error::Store {
            path: self.path(&r.key),
            message,
        };
        let text = serde_json::to_string_pretty(r).map_err(|e| fail(e.to_string()))?;
        crate::output::write_atomic(&self.path(&r.key), text.as_bytes())
            .map_err(|e| fail(e.to_string()))
    }

    /// Removes the temporary files of writers that no longer run (a killed study leaves at
    /// most one per job: `.KEY.json.partial-PID`). They were never read as results.
    pub fn sweep(&self) {
        for e in std::fs::read_dir(&self.dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let Some((_, pid)) = name.rsplit_once(".partial-") else {
                continue;
            };
            let alive = pid
                .parse::<u32>()
                .is_ok_and(|p| Path::new(&format!("/proc/{p}")).exists());
            if name.starts_with('.') && !alive {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }

    /// The earlier revisions whose records stand for `revision`'s, newest first, from
    /// `equivalent.csv` (`revision,same_numbers_as,evidence` per line, written by
    /// `scripts/store_equivalence.py` only when every record it reran came out equal). A
    /// record keeps the revision it was computed at, so a report shows where it came from.
    pub fn equivalent(&self, revision: &str) -> Vec<String> {
        let text = std::fs::read_to_string(self.dir.join("equivalent.csv")).unwrap_or_default();
        let pairs: Vec<(&str, &str)> = text
            .lines()
            .skip(1)
            .filter_map(|l| {
                let mut f = l.split(',');
                Some((f.next()?.trim(), f.next()?.trim()))
            })
            .collect();
        let mut out: Vec<String> = Vec::new();
        let mut at = revision.to_string();
        while let Some(&(_, old)) = pairs.iter().find(|(new, _)| *new == at) {
            if old == revision || out.iter().any(|o| o == old) {
                break;
            }
            out.push(old.to_string());
            at = old.to_string();
        }
        out
    }

    /// Every record in the folder (for `merge` and `report`), sorted by key.
    pub fn all(&self) -> Vec<Record> {
        let mut out: Vec<Record> = std::fs::read_dir(&self.dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
            .filter_map(|e| serde_json::from_str(&std::fs::read_to_string(e.path()).ok()?).ok())
            .collect();
        out.sort_by(|a: &Record, b| a.key.cmp(&b.key));
        out
    }
}

/// The store folder of a study output folder.
pub fn in_folder(out: &Path) -> Store {
    Store::new(out.join("store"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(key: &str, status: &str) -> Record {
        let p = Planned {
            scene: "stokes-mms",
            spec: "recommended".into(),
            nx: 12,
            base: "recommended".into(),
            family: "base".into(),
            member: "base".into(),
            dt: None,
            t_end: None,
        };
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let v = crate::variant::load("recommended").unwrap();
        let mut r = Record::refused(&p, key, "rev", &v, "test");
        r.status = status.into();
        r
    }

    /// A stored record reads back equal; a half-written or foreign file reads as missing.
    #[test]
    fn sweep_removes_only_dead_writers_temporaries() {
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::new(tmp.path());
        st.put(&record("k1", "steady")).unwrap();
        let dead = tmp.path().join(".k2.json.partial-4294967295");
        let live = tmp
            .path()
            .join(format!(".k3.json.partial-{}", std::process::id()));
        std::fs::write(&dead, "{").unwrap();
        std::fs::write(&live, "{").unwrap();
        st.sweep();
        assert!(!dead.exists() && live.exists());
        assert_eq!(st.all().len(), 1, "a temporary is never a record");
    }

    /// Equivalences chain from the newest revision back, and a cycle ends the chain.
    #[test]
    fn equivalent_revisions_chain_newest_first() {
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::new(tmp.path());
        assert!(st.equivalent("c").is_empty(), "no file: no equivalents");
        let csv = "revision,same_numbers_as,evidence\nc,b,12 runs\nb,a,3 runs\na,c,loop\n";
        std::fs::write(tmp.path().join("equivalent.csv"), csv).unwrap();
        assert_eq!(st.equivalent("c"), ["b", "a"]);
        assert_eq!(st.equivalent("b"), ["a", "c"]);
        assert!(st.equivalent("z").is_empty());
    }

    #[test]
    fn records_round_trip_and_junk_is_not_a_result() {
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::new(tmp.path().join("store"));
        let r = record("abc", "steady");
        st.put(&r).unwrap();
        assert_eq!(st.get("abc"), Some(r));
        std::fs::write(st.dir.join("bad.json"), "{\"key\": \"bad\", \"scene\"").unwrap();
        assert_eq!(st.get("bad"), None);
        assert_eq!(st.all().len(), 1);
        assert_eq!(fnv1a("a"), "af63dc4c8601ec8c");
    }

    /// The key changes with the numerics revision and with the resolved variant, not with
    /// the family label.
    #[test]
    fn keys_follow_what_decides_the_numbers() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let v = crate::variant::load("recommended").unwrap();
        let w = crate::variant::load("recommended+cfl=0.2").unwrap();
        let mut p = Planned {
            scene: "stokes-mms",
            spec: "recommended".into(),
            nx: 12,
            base: "b".into(),
            family: "f".into(),
            member: "m".into(),
            dt: None,
            t_end: None,
        };
        let k = key(&p, &v, "r1");
        assert_ne!(k, key(&p, &v, "r2"));
        assert_ne!(k, key(&p, &w, "r1"));
        p.family = "other".into();
        assert_eq!(k, key(&p, &v, "r1"));
    }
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
