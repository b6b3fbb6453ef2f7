//! Property-based fuzz test of the command line and the variant files: seeded
//! random mutations of valid argument lists and of the shipped variant files, run
//! in-process through `sphbench::cli::main` with a step cap. Every case must end in an exit
//! code (a one-line error or a run); none may panic, and nothing may be written outside the
//! case's own temporary folder.
//!
//! Length: four fuzz tests (arguments, stored records, FD caches, output paths) sharing the
//! seeded generator, the panic guard and the folder snapshots at the top.

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

thread_local!(static QUIET: Cell<bool> = const { Cell::new(false) });

/// `f`, with a panic on this thread caught and not printed (a fuzz case's panic is counted,
/// not printed thousands of times); the other tests' panics print as usual.
fn quietly<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(Cell::get) {
                default(info)
            }
        }));
    });
    QUIET.with(|q| q.set(true));
    let r = catch_unwind(AssertUnwindSafe(f));
    QUIET.with(|q| q.set(false));
    r
}

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len())]
    }
}

const NASTY: &[&str] = &[
    "-1",
    "0",
    "1",
    "3",
    "8",
    "12",
    "1e308",
    "-1e308",
    "inf",
    "-inf",
    "nan",
    "NaN",
    "1e-300",
    "5e-324",
    "abc",
    "",
    " ",
    "18446744073709551616",
    "9223372036854775807",
    "-0",
    "0.5",
    "1.3",
    "2",
    "100",
    "1e9",
    "../x",
    "/proc/xyz",
    "\"q\"",
    "[",
    "{}",
    "true",
    "ü",
    "cubic",
    "quintic",
    "adami",
    "paper",
    "recommended-summation",
    "monaghan",
    "summation-tvf",
];

const FLAGS: &[&str] = &[
    "--scene",
    "--variant",
    "--nx",
    "--re",
    "--t-end",
    "--cfl",
    "--fourier",
    "--c-over-u",
    "--h-over-dx",
    "--perturb",
    "--seed",
    "--dt",
    "--max-steps",
    "--threads",
    "--force",
    "--n",
    "--bogus",
];

fn base_args(rng: &mut Rng, variants: &[String]) -> Vec<String> {
    let scenes = [
        "stokes-mms",
        "cavity-re1",
        "cavity-re100",
        "taylor-green",
        "poiseuille",
        "couette",
    ];
    let mut a: Vec<String> = vec![
        "run".into(),
        "--scene".into(),
        rng.pick(&scenes).into(),
        "--variant".into(),
        variants[rng.below(variants.len())].clone(),
        "--nx".into(),
        rng.pick(&["8", "10", "12"]).into(),
        // Short enough to run within the step cap, so that cases reach the solver.
        "--t-end".into(),
        rng.pick(&["0.001", "0.002", "0.01"]).into(),
    ];
    if rng.below(4) == 0 {
        a = vec![
            "reference".into(),
            "--re".into(),
            rng.pick(NASTY).into(),
            "--n".into(),
            rng.pick(&["4", "5", "-2", "abc"]).into(),
        ];
    }
    a
}

fn mutate_args(rng: &mut Rng, a: &mut Vec<String>) {
    for _ in 0..1 + rng.below(3) {
        match rng.below(5) {
            0 if a.len() > 1 => {
                let i = 1 + rng.below(a.len() - 1);
                a[i] = rng.pick(NASTY).into();
            }
            1 if a.len() > 1 => {
                let i = 1 + rng.below(a.len() - 1);
                a.remove(i);
            }
            2 => {
                a.push(rng.pick(FLAGS).into());
                a.push(rng.pick(NASTY).into());
            }
            3 if a.len() > 2 => {
                let (i, j) = (1 + rng.below(a.len() - 1), 1 + rng.below(a.len() - 1));
                a.swap(i, j);
            }
            _ => {
                let i = 1 + rng.below(a.len().max(2) - 1);
                a.insert(i.min(a.len()), rng.pick(FLAGS).into());
            }
        }
    }
}

fn mutate_file(rng: &mut Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for _ in 0..1 + rng.below(3) {
        let i = rng.below(lines.len().max(1));
        match rng.below(5) {
            0 => {
                if let Some((k, _)) = lines.get(i).and_then(|l| l.split_once('=')) {
                    lines[i] = format!("{k}= {}", rng.pick(NASTY));
                }
            }
            1 if !lines.is_empty() => {
                lines.remove(i);
            }
            2 if !lines.is_empty() => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            3 => {
                let key = rng.pick(&[
                    "h_over_dx",
                    "wall_layers",
                    "delta",
                    "base",
                    "name",
                    "cfl",
                    "bogus",
                ]);
                let line = format!("{key} = {}", rng.pick(NASTY));
                lines.insert(i.min(lines.len()), line);
            }
            _ => {
                let line = rng.pick(&[
                    "[",
                    "[lennard_jones]",
                    "x = [1,",
                    "= 3",
                    "\"",
                    "name = \"../../evil\"",
                ]);
                lines.insert(i.min(lines.len()), line.into());
            }
        }
    }
    lines.join("\n")
}

fn snapshot(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn ten_thousand_mutations_never_panic_or_write_outside_their_folder() {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::env::set_var("SPHBENCH_VARIANTS", manifest.join("variants"));
    let before = (
        snapshot(manifest),
        snapshot(&manifest.join("variants")),
        snapshot(&manifest.join("reference_data")),
    );
    let tmp = tempfile::tempdir().unwrap();
    let texts: Vec<String> = std::fs::read_dir(manifest.join("variants"))
        .unwrap()
        .flatten()
        .map(|e| std::fs::read_to_string(e.path()).unwrap())
        .collect();
    let mut rng = Rng(20261213);
    let (mut panics, mut ran) = (Vec::new(), 0usize);
    for case in 0..10_000 {
        let dir = tmp.path().join(format!("c{case}"));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("v.toml");
        let pick = rng.below(texts.len());
        std::fs::write(&file, mutate_file(&mut rng, &texts[pick])).unwrap();
        let variants = vec![
            file.to_string_lossy().into_owned(),
            "recommended-summation".into(),
            "paper+h_over_dx=1.6".into(),
        ];
        let mut args = base_args(&mut rng, &variants);
        mutate_args(&mut rng, &mut args);
        let mut full = vec!["sphbench".to_string()];
        full.extend(args.iter().cloned());
        full.extend([
            "--max-steps".into(),
            "40".into(),
            "--out".into(),
            dir.join("o").to_string_lossy().into_owned(),
        ]);
        match quietly(|| sphbench::cli::main(full.clone())) {
            Ok(0) => ran += 1,
            Ok(_) => {}
            Err(_) => panics.push(full),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        panics.is_empty(),
        "{} panics, first: {:?}",
        panics.len(),
        panics.first()
    );
    assert!(
        ran > 0,
        "no case ran: the fuzz test would not see a panic inside a run"
    );
    let after = (
        snapshot(manifest),
        snapshot(&manifest.join("variants")),
        snapshot(&manifest.join("reference_data")),
    );
    assert_eq!(before, after, "a case wrote outside its folder");
}

// ---------------------------------------------------------------------------------------
// Untrusted files: store records, merge inputs, FD caches and output paths. Each test
// mutates real inputs (records of runs made here, the shipped caches) with a seeded
// generator and checks the invariants of its class, never the code's own verdicts:
// no panic; nothing outside the case's folder changes; a row is rendered only from an
// unharmed record, with that record's numbers; a cache that is accepted holds exactly the
// shipped values.

use std::collections::{BTreeMap, BTreeSet};

use sphbench::study::convergence::{execute, resolve, shard, Execution, Resolved};
use sphbench::study::matrix::{plan, QUICK};
use sphbench::study::store::{self, Store};

/// Every file under `dir` with its bytes, symlinks as their targets.
fn contents(dir: &Path) -> BTreeMap<std::path::PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        let Ok(meta) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        if meta.file_type().is_symlink() {
            out.insert(
                p.clone(),
                std::fs::read_link(&p)
                    .unwrap()
                    .into_os_string()
                    .into_encoded_bytes(),
            );
        } else if meta.is_dir() {
            out.insert(p.clone(), b"<dir>".to_vec());
            out.extend(contents(&p));
        } else {
            out.insert(p.clone(), std::fs::read(&p).unwrap_or_default());
        }
    }
    out
}

/// Real records: the first distinct stokes-mms runs of the quick plan, run here into a
/// store at this revision. Returns the plan, the store folder and key → (json, plan specs).
fn real_records(
    dir: &Path,
) -> (
    Vec<Resolved>,
    BTreeMap<String, (serde_json::Value, BTreeSet<String>)>,
) {
    std::env::set_var(
        "SPHBENCH_VARIANTS",
        Path::new(env!("CARGO_MANIFEST_DIR")).join("variants"),
    );
    let revision = store::revision();
    let all = resolve(&plan(&QUICK), &revision).unwrap();
    let mut picked = BTreeSet::new();
    let runs: Vec<&Resolved> = shard(&all, None)
        .into_iter()
        .filter(|r| r.planned.scene == "stokes-mms" && r.planned.nx == 16)
        .filter(|r| picked.len() < 6 && picked.insert(r.key.clone()) || picked.contains(&r.key))
        .collect();
    let st = Store::new(dir.join("store"));
    let how = Execution {
        plan_order: false,
        jobs: 1,
        threads: 2,
        fresh: true,
        shard: None,
    };
    execute(&runs, &st, how, &revision, &|_, _, _| {}).unwrap();
    let mut out = BTreeMap::new();
    for r in &all {
        if picked.contains(&r.key) {
            let text = std::fs::read_to_string(st.dir.join(format!("{}.json", r.key))).unwrap();
            let e = out
                .entry(r.key.clone())
                .or_insert_with(|| (serde_json::from_str(&text).unwrap(), BTreeSet::new()));
            e.1.insert(r.planned.spec.clone());
        }
    }
    (all, out)
}

/// One mutation of a record file: the new bytes (None: remove the file, or make it a
/// symlink to `/dev/zero`, by `link`) and whether the record is harmed by it.
enum Mutated {
    Bytes(Vec<u8>, bool),
    Link(&'static str),
}

fn mutate_record(rng: &mut Rng, r: &serde_json::Value, other: &serde_json::Value) -> Mutated {
    let mut r = r.clone();
    let set = |r: &mut serde_json::Value, k: &str, v: serde_json::Value| r[k] = v;
    let harmed = match rng.below(16) {
        0 => {
            let f = rng.pick(&[
                "u_rms",
                "v_rms",
                "field_rms",
                "u_sem",
                "l2",
                "linf",
                "steady_resolution",
            ]);
            set(
                &mut r,
                f,
                serde_json::json!(-(rng.below(1000) as f64 + 0.5) * 1e-3),
            );
            true
        }
        1 => {
            set(
                &mut r,
                "status",
                rng.pick(&["wonderful", "", "STEADY", "steady\n", "drifting?"])
                    .into(),
            );
            true
        }
        2 => {
            set(
                &mut r,
                "scene",
                rng.pick(&["bogus", "../x", "cavity-re100", "taylor-green"])
                    .into(),
            );
            true
        }
        3 => {
            let was = r["kernel"].clone();
            set(
                &mut r,
                "kernel",
                rng.pick(&["bogus", "cubic", "gaussian"]).into(),
            );
            r["kernel"] != was
        }
        4 => {
            let v = [
                serde_json::json!(0),
                serde_json::json!(3),
                serde_json::json!(100000),
                serde_json::json!(-1),
                serde_json::json!(1.5),
                serde_json::json!("20"),
                serde_json::json!(17),
            ];
            set(&mut r, "nx", v[rng.below(v.len())].clone());
            true
        }
        5 => {
            set(
                &mut r,
                "key",
                rng.pick(&[
                    "../../victim",
                    "/tmp/victim",
                    "0000000000000000",
                    "",
                    "ABCDEF0123456789",
                ])
                .into(),
            );
            true
        }
        6 => {
            set(
                &mut r,
                "revision",
                rng.pick(&["src-0000000000000000", "other", "x\ny"]).into(),
            );
            true
        }
        7 => {
            set(
                &mut r,
                "h_over_dx",
                rng.pick(&["100", "-1", "0.1"])
                    .parse::<f64>()
                    .unwrap()
                    .into(),
            );
            true
        }
        8 => {
            r.as_object_mut().unwrap().insert("evil".into(), 1.into());
            true
        }
        9 => {
            let k = rng.pick(&["status", "key", "scene", "nx", "u_rms"]);
            r.as_object_mut().unwrap().remove(k);
            true
        }
        10 => {
            let t = r.to_string();
            let cut = rng.below(t.len() - 1);
            return Mutated::Bytes(t.as_bytes()[..cut].to_vec(), true);
        }
        11 => return Mutated::Bytes(vec![0xff, 0x00, b'{', 0x9f], true),
        12 => return Mutated::Bytes(other.to_string().into_bytes(), true),
        13 => return Mutated::Link(rng.pick(&["/dev/zero", "/etc/passwd", "/nonexistent"])),
        14 => {
            set(&mut r, "wall_seconds", serde_json::json!(-1.0));
            true
        }
        _ => {
            // Benign: another machine's wall time, compact formatting.
            set(
                &mut r,
                "wall_seconds",
                serde_json::json!(1.0 + rng.below(100) as f64),
            );
            false
        }
    };
    Mutated::Bytes(r.to_string().into_bytes(), harmed)
}

/// Writes the pristine records into `store`, mutated by `rng`; returns what each key's own
/// file holds now (None: harmed).
fn planted(
    rng: &mut Rng,
    store: &Path,
    real: &BTreeMap<String, (serde_json::Value, BTreeSet<String>)>,
) -> BTreeMap<String, Option<serde_json::Value>> {
    std::fs::create_dir_all(store).unwrap();
    let keys: Vec<&String> = real.keys().collect();
    let mut now = BTreeMap::new();
    for (k, (r, _)) in real {
        std::fs::write(
            store.join(format!("{k}.json")),
            serde_json::to_string_pretty(r).unwrap(),
        )
        .unwrap();
        now.insert(k.clone(), Some(r.clone()));
    }
    for _ in 0..1 + rng.below(3) {
        let k = keys[rng.below(keys.len())];
        let other = &real[keys[rng.below(keys.len())]].0;
        let path = store.join(format!("{k}.json"));
        let _ = std::fs::remove_file(&path);
        match mutate_record(rng, &real[k].0, other) {
            Mutated::Bytes(b, harmed) => {
                std::fs::write(&path, &b).unwrap();
                let same_as_other = other == &real[k].0;
                now.insert(
                    k.clone(),
                    (!harmed || (same_as_other && b == other.to_string().into_bytes()))
                        .then(|| serde_json::from_slice(&b).ok())
                        .flatten(),
                );
            }
            Mutated::Link(to) => {
                std::os::unix::fs::symlink(to, &path).unwrap();
                now.insert(k.clone(), None);
            }
        }
    }
    // A file under a name that is not a key.
    if rng.below(3) == 0 {
        let r = &real[keys[0]].0;
        std::fs::write(
            store.join(rng.pick(&["x.json", ".json", "..json", "0123.json"])),
            r.to_string(),
        )
        .unwrap();
    }
    now
}

/// The rows of a convergence.csv: (key, spec, u_rms, wall_seconds) as text.
fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut lines = text.lines();
    let Some(head) = lines.next() else {
        return Vec::new();
    };
    let head: Vec<&str> = head.split(',').collect();
    lines
        .map(|l| {
            // Specs hold no commas; quoted fields do not occur in these columns.
            head.iter()
                .zip(l.split(','))
                .map(|(h, v)| (h.to_string(), v.trim_matches('"').to_string()))
                .collect()
        })
        .collect()
}

/// The rendered rows come only from records unharmed under their own key, and carry
/// their numbers.
fn check_rows(
    rows: &[BTreeMap<String, String>],
    now: &BTreeMap<String, Option<serde_json::Value>>,
    real: &BTreeMap<String, (serde_json::Value, BTreeSet<String>)>,
    case: &str,
) {
    for row in rows {
        let key = &row["key"];
        let Some(Some(held)) = now.get(key) else {
            panic!("{case}: a row for key {key} from a harmed or foreign record: {row:?}");
        };
        assert!(
            real[key].1.contains(&row["spec"]),
            "{case}: key {key} rendered for {}",
            row["spec"]
        );
        for f in ["u_rms", "v_rms", "field_rms", "status", "nx", "scene"] {
            let want = match &held[f] {
                serde_json::Value::String(s) => s.clone(),
                serde_json::Value::Null => String::new(),
                v => v.to_string(),
            };
            let got = &row[f];
            let same = got == &want
                || got
                    .parse::<f64>()
                    .ok()
                    .zip(want.parse::<f64>().ok())
                    .is_some_and(|(a, b)| a == b);
            assert!(same, "{case}: {key} {f}: rendered {got}, record {want}");
        }
    }
}

#[test]
fn mutated_records_never_render_and_merges_never_escape() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let (_all, real) = real_records(&root.join("pristine"));
    assert!(real.len() >= 4, "only {} real records", real.len());
    let mut rng = Rng(20261222);
    let mut panics = Vec::new();
    let (mut rendered, mut merged) = (0, 0);
    for case in 0..600 {
        let dir = root.join(format!("r{case}"));
        let victim = dir.join("victim");
        std::fs::create_dir_all(&victim).unwrap();
        std::fs::write(victim.join("data.json"), "user data").unwrap();
        let protected = contents(&victim);
        if case % 2 == 0 {
            // `report` over a mutated store.
            let study = dir.join("study");
            let now = planted(&mut rng, &study.join("store"), &real);
            std::fs::write(study.join("plan.txt"), "quick\n").unwrap();
            std::fs::write(study.join(".sphbench-output"), "").unwrap();
            let args = ["sphbench", "report", "--out", study.to_str().unwrap()];
            match quietly(|| sphbench::cli::main(args)) {
                Ok(0) => {
                    rendered += 1;
                    check_rows(
                        &csv_rows(&study.join("convergence.csv")),
                        &now,
                        &real,
                        &format!("report case {case}"),
                    );
                }
                Ok(code) => panic!("report case {case} failed with {code}"),
                Err(_) => panics.push(format!("report case {case}")),
            }
        } else {
            // `merge` of two mutated shards into a fresh, foreign, other-plan or own folder.
            let mut now = BTreeMap::new();
            let mut shards = Vec::new();
            for s in 0..2 {
                let sh = dir.join(format!("s{s}"));
                let n = planted(&mut rng, &sh.join("store"), &real);
                std::fs::write(sh.join("plan.txt"), "quick\n").unwrap();
                for (k, v) in n {
                    let e = now.entry(k).or_insert(v.clone());
                    if e.is_none() {
                        *e = v;
                    }
                }
                shards.push(sh.to_string_lossy().into_owned());
            }
            let out = dir.join("out");
            let foreign = rng.below(4);
            match foreign {
                1 => {
                    std::fs::create_dir_all(&out).unwrap();
                    std::fs::write(out.join("thesis.tex"), "mine").unwrap();
                }
                2 => {
                    std::fs::create_dir_all(out.join("store")).unwrap();
                    std::fs::write(out.join(".sphbench-output"), "").unwrap();
                    std::fs::write(out.join("plan.txt"), "full\n").unwrap();
                    std::fs::write(out.join("convergence.md"), "the full study").unwrap();
                }
                3 => {
                    std::fs::create_dir_all(&dir.join("elsewhere")).unwrap();
                    std::fs::create_dir_all(&out).unwrap();
                    std::fs::write(out.join(".sphbench-output"), "").unwrap();
                    std::os::unix::fs::symlink(dir.join("elsewhere"), out.join("store")).unwrap();
                }
                _ => {}
            }
            let before_out = contents(&out);
            let mut args = vec!["sphbench".to_string(), "merge".into()];
            args.extend(shards.iter().cloned());
            args.extend(["--out".into(), out.to_string_lossy().into_owned()]);
            let code = quietly(|| sphbench::cli::main(args.clone()));
            match code {
                Err(_) => panics.push(format!("merge case {case}")),
                Ok(c) => {
                    if foreign != 0 {
                        assert_ne!(
                            c, 0,
                            "merge case {case}: into a folder it may not write ({foreign})"
                        );
                        assert_eq!(
                            contents(&out),
                            before_out,
                            "merge case {case} changed {foreign}"
                        );
                    } else if c == 0 {
                        merged += 1;
                        for (p, bytes) in contents(&out.join("store")) {
                            let name = p.file_name().unwrap().to_string_lossy().into_owned();
                            let key = name.trim_end_matches(".json");
                            let v: serde_json::Value = serde_json::from_slice(&bytes)
                                .unwrap_or_else(|_| {
                                    panic!("merge case {case}: {name} is not JSON")
                                });
                            // A record that fits the schema is merged even where it does not
                            // fit the plan (the report then leaves it out); its file name is
                            // its key.
                            assert_eq!(v["key"], key, "merge case {case}: {name}");
                            assert!(
                                real.contains_key(key),
                                "merge case {case}: unknown key {key}"
                            );
                        }
                        check_rows(
                            &csv_rows(&out.join("convergence.csv")),
                            &now,
                            &real,
                            &format!("merge case {case}"),
                        );
                    }
                    assert!(
                        contents(&dir.join("elsewhere")).is_empty(),
                        "merge case {case} wrote through a symlink"
                    );
                }
            }
        }
        assert_eq!(
            contents(&victim),
            protected,
            "case {case} changed a file outside its output"
        );
        assert!(!root.join("victim").exists() && !Path::new("/tmp/victim").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        panics.is_empty(),
        "{} panics, first: {:?}",
        panics.len(),
        panics.first()
    );
    assert!(
        rendered > 100 && merged > 50,
        "{rendered} reports, {merged} merges ran"
    );
}

#[test]
fn mutated_fd_caches_are_refused_or_read_exactly() {
    use sphbench::reference::fd_cavity::cache::read_cache_at;
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let mut rng = Rng(77);
    let mut accepted = 0;
    for re in [1.0, 100.0, 400.0, 1000.0] {
        let path = manifest.join(format!("reference_data/fd_cavity_re{re}.csv"));
        let text = std::fs::read_to_string(&path).unwrap();
        let pristine = read_cache_at(&path, re)
            .unwrap()
            .expect("the shipped cache reads");
        let values: Vec<&str> = [
            "1e300", "NaN", "inf", "-0.5", "0", "1", "0.2", "x", "", "1e-300",
        ]
        .to_vec();
        for case in 0..750 {
            let mut lines: Vec<String> = text.lines().map(String::from).collect();
            for _ in 0..1 + rng.below(3) {
                if lines.is_empty() {
                    break;
                }
                let i = rng.below(lines.len());
                match rng.below(8) {
                    0 => {
                        let f: Vec<String> = lines[i].split(',').map(String::from).collect();
                        if f.len() == 3 {
                            lines[i] = format!("{},{},{}", f[0], f[1], rng.pick(&values));
                        }
                    }
                    1 => {
                        lines.remove(i);
                    }
                    2 => {
                        let l = lines[i].clone();
                        lines.insert(i, l);
                    }
                    3 => {
                        let j = rng.below(lines.len());
                        lines.swap(i, j);
                    }
                    4 => lines[i] = lines[i].replace("100", "400").replace("= 1\n", "= 2"),
                    5 => lines.insert(
                        i,
                        rng.pick(&[
                            "# checksum = 0000000000000000",
                            "# re = 400",
                            "garbage",
                            "u,0.5,0.1",
                        ])
                        .into(),
                    ),
                    6 => lines.truncate(i),
                    _ => lines[i] = format!("# note {case}"),
                }
            }
            let file = tmp.path().join(format!("c{re}-{case}.csv"));
            std::fs::write(&file, lines.join("\n") + "\n").unwrap();
            match quietly(|| read_cache_at(&file, re)) {
                Err(_) => panic!("Re {re} case {case} panicked"),
                Ok(Err(_)) | Ok(Ok(None)) => {}
                Ok(Ok(Some(c))) => {
                    accepted += 1;
                    assert!(
                        c.u == pristine.u && c.v == pristine.v,
                        "Re {re} case {case}: a changed cache was read as a reference:\n{}",
                        lines.join("\n")
                    );
                }
            }
        }
    }
    assert!(
        accepted > 0,
        "no mutation left a cache readable (comment-only edits should)"
    );
}

#[test]
fn hostile_output_paths_never_destroy_or_escape() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let mut rng = Rng(4242);
    let mut panics = Vec::new();
    let parts = [
        "precious",
        "precious/sub",
        "oldrun",
        "study",
        "afile",
        "link",
        "new",
        "new/deeper",
        "a/../new2",
        ".",
        "precious/..",
        "x\ny",
        "tab\there",
        "esc\u{1b}[0m",
        "ü-ñ",
        "sp ace",
        "'quote",
        "$(touch pwned)",
        "`touch pwned2`",
        "semi;colon",
        "very-long-name-very-long-name-very-long-name",
    ];
    for case in 0..1500 {
        let dir = root.join(format!("p{case}"));
        let precious = dir.join("precious");
        std::fs::create_dir_all(precious.join("sub")).unwrap();
        std::fs::write(precious.join("thesis.tex"), "mine").unwrap();
        std::fs::write(precious.join("sub/data"), "mine too").unwrap();
        std::fs::create_dir_all(dir.join("oldrun")).unwrap();
        std::fs::write(
            dir.join("oldrun/.sphbench-output"),
            "This folder was written by sphbench (run output)",
        )
        .unwrap();
        std::fs::create_dir_all(dir.join("study/store")).unwrap();
        std::fs::write(dir.join("study/.sphbench-output"), "").unwrap();
        std::fs::write(dir.join("study/store/0123456789abcdef.json"), "{}").unwrap();
        std::fs::write(dir.join("afile"), "a file").unwrap();
        std::os::unix::fs::symlink(&precious, dir.join("link")).unwrap();
        let before = contents(&dir);
        let rel = rng.pick(&parts);
        let out = dir.join(rel);
        let force = rng.below(2) == 0;
        let mut args: Vec<String> = match rng.below(4) {
            // The tiny run, its `--out` given below.
            0 | 1 => crate::common::TINY_RUN[..crate::common::TINY_RUN.len() - 1]
                .iter()
                .chain(&["--max-steps", "40"])
                .map(|a| a.to_string())
                .collect(),
            2 => ["report", "--quick"].map(String::from).to_vec(),
            _ => ["convergence", "--quick", "--emit-slurm", "1"]
                .map(String::from)
                .to_vec(),
        };
        let study = args[0] != "run";
        args.insert(0, "sphbench".into());
        args.extend(["--out".into(), out.to_string_lossy().into_owned()]);
        if force {
            args.push("--force".into());
        }
        let r = quietly(|| sphbench::cli::main(args.clone()));
        if r.is_err() {
            panics.push(args.clone());
        }
        let after = contents(&dir);
        // The user's files: a run may replace the folder it was pointed at with --force; a
        // study may add files to it with --force; nothing else may touch them.
        let pointed = rel == "precious" || rel == "precious/sub";
        for (p, bytes) in &before {
            if !p.starts_with(&precious) {
                continue;
            }
            let replaced = force && !study && pointed && p.starts_with(&out);
            if !replaced {
                assert_eq!(
                    after.get(p),
                    Some(bytes),
                    "case {case} {args:?} changed {}",
                    p.display()
                );
            }
        }
        assert!(
            !precious.join(".sphbench-output").exists() || (force && !study && rel == "precious"),
            "case {case} {args:?} marked the user's folder"
        );
        assert_eq!(
            after.get(&dir.join("study/store/0123456789abcdef.json")),
            Some(&b"{}".to_vec()),
            "case {case} {args:?}"
        );
        assert_eq!(
            after.get(&dir.join("afile")),
            Some(&b"a file".to_vec()),
            "case {case} {args:?}"
        );
        for p in after.keys() {
            let name = p.to_string_lossy();
            assert!(
                !name.ends_with("pwned") && !name.ends_with("pwned2"),
                "case {case}: {name}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        panics.is_empty(),
        "{} panics, first: {:?}",
        panics.len(),
        panics.first()
    );
    let top: Vec<_> = std::fs::read_dir(root).unwrap().flatten().collect();
    assert!(top.is_empty(), "written beside the cases: {top:?}");
}
