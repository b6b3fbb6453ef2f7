//! Untrusted input: stores, merges, caches, `--force`, scripts and the environment. Each
//! test is one mishandled case of the last audit, run as a user would (the binary, in a
//! temporary folder); the class each belongs to is fuzzed in `fuzz.rs`.
//!
//! Length: one test per mishandled case, each short, sharing the helpers at the top.

use crate::common::tiny_run;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sphbench"))
}

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn sphbench(args: &[&str], cwd: &Path) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .env("SPHBENCH_VARIANTS", manifest().join("variants"))
        .output()
        .expect("spawn sphbench")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file under `dir` with its bytes (symlinks as their target text).
fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        let meta = std::fs::symlink_metadata(&p).unwrap();
        if meta.is_dir() {
            out.extend(tree(&p));
        } else if meta.file_type().is_symlink() {
            out.push((
                p.clone(),
                std::fs::read_link(&p)
                    .unwrap()
                    .into_os_string()
                    .into_encoded_bytes(),
            ));
        } else {
            out.push((p.clone(), std::fs::read(&p).unwrap()));
        }
    }
    out.sort();
    out
}

/// A user's folder: a thesis and a subfolder.
fn user_folder(at: &Path) -> PathBuf {
    std::fs::create_dir_all(at.join("sub")).unwrap();
    std::fs::write(at.join("thesis.tex"), "precious").unwrap();
    std::fs::write(at.join("sub/data.json"), "{\"mine\": 1}").unwrap();
    at.to_path_buf()
}

/// A real record (the template every mutation starts from): the first stokes-mms run of
/// the quick plan, run once into a temporary store at this revision.
fn real_record() -> serde_json::Value {
    use sphbench::study::convergence::{execute, resolve, Execution};
    use sphbench::study::matrix::{plan, QUICK};
    use sphbench::study::store::{revision, Store};
    static RECORD: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    RECORD
        .get_or_init(|| {
            std::env::set_var("SPHBENCH_VARIANTS", manifest().join("variants"));
            let revision = revision();
            let all = resolve(&plan(&QUICK), &revision).unwrap();
            let first = all
                .iter()
                .find(|r| r.planned.scene == "stokes-mms" && r.planned.nx == 16)
                .expect("the quick plan runs stokes-mms at nx = 16");
            let tmp = tempfile::tempdir().unwrap();
            let st = Store::new(tmp.path().join("store"));
            let how = Execution {
                plan_order: false,
                jobs: 1,
                threads: 1,
                fresh: true,
                shard: None,
            };
            execute(&[first], &st, how, &revision, &|_, _, _| {}).unwrap();
            let text = std::fs::read_to_string(st.dir.join(format!("{}.json", first.key)));
            serde_json::from_str(&text.unwrap()).unwrap()
        })
        .clone()
}

/// A shard folder whose store holds `records` under the given file names.
fn shard(at: &Path, plan: &str, records: &[(&str, serde_json::Value)]) -> PathBuf {
    std::fs::create_dir_all(at.join("store")).unwrap();
    std::fs::write(at.join("plan.txt"), plan).unwrap();
    for (name, r) in records {
        std::fs::write(at.join("store").join(name), r.to_string()).unwrap();
    }
    at.to_path_buf()
}

#[test]
fn merge_never_writes_outside_its_store() {
    let tmp = tempfile::tempdir().unwrap();
    let victim = tmp.path().join("data.json");
    std::fs::write(&victim, "user data").unwrap();
    let mut abs = real_record();
    abs["key"] = victim.to_string_lossy().into_owned().into();
    let mut up = real_record();
    up["key"] = "../../data".into();
    let s = shard(
        &tmp.path().join("s1"),
        "quick\n",
        &[
            ("0000000000000001.json", abs),
            ("0000000000000002.json", up.clone()),
            ("../x.json", up),
        ],
    );
    let o = sphbench(
        &["merge", s.to_str().unwrap(), "--out", "merged"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("left out"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&victim).unwrap(), b"user data");
    assert!(tree(&tmp.path().join("merged/store")).is_empty());
    assert!(tmp.path().join("merged/convergence.md").is_file());
}

#[test]
fn merge_refuses_a_folder_of_another_plan() {
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("reports");
    let o = sphbench(&["report", "--out", "reports"], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(full.join("plan.txt"), "full\n").unwrap();
    std::fs::write(full.join("convergence.md"), "804 runs").unwrap();
    let before = tree(&full);
    let s = shard(&tmp.path().join("quick-shard"), "quick\n", &[]);
    let o = sphbench(
        &["merge", s.to_str().unwrap(), "--out", "reports"],
        tmp.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("full plan"), "{}", stderr(&o));
    assert_eq!(tree(&full), before, "nothing changed");
}

#[test]
fn force_leaves_no_marker_in_a_user_folder() {
    let tmp = tempfile::tempdir().unwrap();
    for (i, first) in [
        vec![
            "convergence",
            "--quick",
            "--emit-slurm",
            "1",
            "--force",
            "--out",
        ],
        vec!["report", "--quick", "--force", "--out"],
    ]
    .into_iter()
    .enumerate()
    {
        let u = user_folder(&tmp.path().join(format!("u{i}")));
        let mut args = first.clone();
        args.push(u.to_str().unwrap());
        let o = sphbench(&args, tmp.path());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(!u.join(".sphbench-output").exists(), "{args:?} marked it");
        let later = sphbench(&tiny_run(u.to_str().unwrap()), tmp.path());
        assert!(!later.status.success(), "a later run replaced it");
        assert!(stderr(&later).contains("--force"), "{}", stderr(&later));
        assert_eq!(std::fs::read(u.join("thesis.tex")).unwrap(), b"precious");
        assert!(u.join("sub/data.json").is_file());
    }
    // `--out . --force` from inside a user folder, then a run into it from its parent.
    let u = user_folder(&tmp.path().join("here"));
    let o = sphbench(&["report", "--quick", "--force", "--out", "."], &u);
    assert!(o.status.success(), "{}", stderr(&o));
    let later = sphbench(&tiny_run("here"), tmp.path());
    assert!(!later.status.success());
    assert_eq!(std::fs::read(u.join("thesis.tex")).unwrap(), b"precious");
}

#[test]
fn a_run_never_replaces_a_study_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let o = sphbench(&["report", "--quick", "--out", "study"], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    for force in [false, true] {
        let mut args = tiny_run("study");
        if force {
            args.push("--force");
        }
        let o = sphbench(&args, tmp.path());
        assert!(!o.status.success());
        assert!(
            stderr(&o).contains("holds a sphbench study"),
            "{}",
            stderr(&o)
        );
    }
    assert!(tmp.path().join("study/convergence.md").is_file());
}

#[test]
fn an_override_never_steers_the_output_path() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("a/b/c")).unwrap();
    let victim = user_folder(&tmp.path().join("victim"));
    let before = tree(&victim);
    let o = sphbench(
        &[
            "run",
            "--scene",
            "stokes-mms",
            "--variant",
            "paper-adami+description=/../../../victim",
            "--nx",
            "8",
            "--t-end",
            "0.001",
        ],
        &tmp.path().join("a/b/c"),
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("cannot be overridden"),
        "{}",
        stderr(&o)
    );
    assert_eq!(tree(&victim), before);
    assert_eq!(
        tree(&tmp.path().join("a")).len(),
        0,
        "nothing written in the working folder"
    );
}

#[test]
fn a_variant_file_without_name_is_named_after_its_file() {
    let tmp = tempfile::tempdir().unwrap();
    let args = |variant: &str| -> Vec<String> {
        [
            "run",
            "--scene",
            "stokes-mms",
            "--variant",
            variant,
            "--nx",
            "8",
            "--t-end",
            "0.001",
        ]
        .map(String::from)
        .to_vec()
    };
    let run = |v: &str| {
        let a = args(v);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        sphbench(&a, tmp.path())
    };
    let o = run("paper-adami");
    assert!(o.status.success(), "{}", stderr(&o));
    let real = tmp.path().join("out/stokes-mms-paper-adami-nx8");
    let before = tree(&real);
    std::fs::write(
        tmp.path().join("mine.toml"),
        "base = \"paper-adami\"\ncfl = 0.2\n",
    )
    .unwrap();
    let o = run("mine.toml");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(tmp
        .path()
        .join("out/stokes-mms-mine-nx8/summary.json")
        .is_file());
    let summary =
        std::fs::read_to_string(tmp.path().join("out/stokes-mms-mine-nx8/summary.json")).unwrap();
    assert!(summary.contains("\"variant\": \"mine\""), "{summary}");
    assert_eq!(
        tree(&real),
        before,
        "the real variant's output is untouched"
    );
    // A file may not take a shipped variant's name either.
    std::fs::write(
        tmp.path().join("fake.toml"),
        "name = \"paper-adami\"\nbase = \"paper\"\n",
    )
    .unwrap();
    let o = run("fake.toml");
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("give it a name of its own"),
        "{}",
        stderr(&o)
    );
    assert_eq!(tree(&real), before);
}

#[test]
fn inline_base_name_and_description_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for spec in [
        "recommended+base=paper",
        "recommended+name=other",
        "recommended+description=x",
    ] {
        let o = sphbench(
            &[
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                spec,
                "--nx",
                "8",
                "--t-end",
                "0.001",
            ],
            tmp.path(),
        );
        assert!(!o.status.success(), "{spec}");
        assert!(
            stderr(&o).contains("cannot be overridden inline"),
            "{spec}: {}",
            stderr(&o)
        );
    }
}

/// A stub binary that records its arguments, one per line, into `log`.
fn stub(dir: &Path, log: &Path) -> PathBuf {
    let p = dir.join("stub-sphbench");
    std::fs::write(
        &p,
        format!(
            "#!/bin/sh\nfor a in \"$@\"; do printf '%s\\n' \"$a\"; done >> '{}'\n",
            log.display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

#[test]
fn emitted_slurm_scripts_quote_hostile_paths() {
    let tmp = tempfile::tempdir().unwrap();
    // A newline is refused before anything is written.
    let o = sphbench(
        &[
            "convergence",
            "--quick",
            "--emit-slurm",
            "2",
            "--out",
            "x\ntouch pwned",
        ],
        tmp.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("control character"), "{}", stderr(&o));
    assert!(tree(tmp.path()).is_empty(), "{:?}", tree(tmp.path()));
    // Quotes, $( ), backticks, ; and spaces are quoted: running the scripts runs the binary
    // with exactly the folder given, and nothing else.
    let hostile = "it's $(touch pwned1) `touch pwned2`; touch pwned3 %a";
    let out = tmp.path().join(hostile);
    let log = tmp.path().join("args.log");
    let bin = stub(tmp.path(), &log);
    let slurm = sphbench::cli::slurm_scripts(&["--quick", "--fresh", "--jobs", "2"], &out, 2, &bin)
        .unwrap();
    let run = |script: &str, envs: &[(&str, &str)]| {
        let o = Command::new("sh")
            .arg(slurm.join(script))
            .envs(envs.iter().copied())
            .current_dir(tmp.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{script}: {}", stderr(&o));
    };
    run(
        "shards.sbatch",
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_CPUS_PER_TASK", "2"),
        ],
    );
    run("merge.sbatch", &[]);
    let o = out.to_string_lossy().into_owned();
    let logged = std::fs::read_to_string(&log).unwrap();
    let expected = [
        "convergence",
        "--quick",
        "--fresh",
        "--shard",
        "2/2",
        "--jobs",
        "2",
        "--out",
        &format!("{o}/shards/2"),
        "merge",
        "--quick",
        "--out",
        &o,
        &format!("{o}/shards/1"),
        &format!("{o}/shards/2"),
    ]
    .join("\n")
        + "\n";
    assert_eq!(logged, expected);
    // submit.sh with a fake sbatch that records its arguments.
    let fake = tmp.path().join("fakebin");
    std::fs::create_dir_all(&fake).unwrap();
    let sb_log = tmp.path().join("sbatch.log");
    std::fs::write(
        fake.join("sbatch"),
        format!(
            "#!/bin/sh\nfor a in \"$@\"; do printf '%s\\n' \"$a\"; done >> '{}'\necho 42\n",
            sb_log.display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(fake.join("sbatch"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", fake.display(), std::env::var("PATH").unwrap());
    run("submit.sh", &[("PATH", &path)]);
    let sb = std::fs::read_to_string(&sb_log).unwrap();
    let here = slurm.canonicalize().unwrap().to_string_lossy().into_owned();
    assert!(sb.contains(&format!("--chdir={here}\n")), "{sb}");
    assert!(
        sb.contains(&format!(
            "--output={}/shard-%a.log\n",
            here.replace('%', "%%")
        )),
        "{sb}"
    );
    for f in ["pwned", "pwned1", "pwned2", "pwned3"] {
        assert!(
            !tmp.path().join(f).exists() && !slurm.join(f).exists(),
            "{f} was created"
        );
    }
}

#[test]
fn a_bad_thread_count_in_the_environment_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    for (var, val) in [
        ("RAYON_NUM_THREADS", "100000"),
        ("RAYON_NUM_THREADS", "abc"),
        ("POLARS_MAX_THREADS", "100000"),
    ] {
        for args in [
            vec!["report", "--quick", "--out", "r"],
            vec!["merge", "nothing", "--out", "m"],
        ] {
            let o = Command::new(bin())
                .args(&args)
                .current_dir(tmp.path())
                .env(var, val)
                .output()
                .unwrap();
            assert_eq!(
                o.status.code(),
                Some(1),
                "{var}={val} {args:?}: {}",
                stderr(&o)
            );
            assert!(stderr(&o).contains(var), "{}", stderr(&o));
            assert!(!stderr(&o).contains("panicked"));
        }
    }
    assert!(tree(tmp.path()).is_empty());
}

/// Runs `args` with its stdout or stderr on /dev/full; the exit code.
fn to_full(args: &[&str], stdout: bool) -> Option<i32> {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let mut c = Command::new(bin());
    c.args(args).stdin(std::process::Stdio::null());
    if stdout {
        c.stdout(full);
    } else {
        c.stderr(full);
    }
    c.status().unwrap().code()
}

#[test]
fn a_full_stderr_does_not_panic() {
    // A panic exits with 101; a refused scene with 1.
    assert_eq!(to_full(&["run", "--scene", "bogus"], false), Some(1));
    assert_eq!(to_full(&["run"], false), Some(2));
}

#[test]
fn help_and_version_to_a_full_device_exit_non_zero() {
    for args in [["--help"], ["--version"]] {
        assert_eq!(to_full(&args, true), Some(1), "{args:?}");
    }
    assert_eq!(to_full(&["list"], true), Some(1));
}

#[test]
fn a_tiny_force_limit_is_refused_before_it_starts() {
    let tmp = tempfile::tempdir().unwrap();
    let t0 = std::time::Instant::now();
    let o = sphbench(
        &[
            "run",
            "--scene",
            "cavity-re100",
            "--variant",
            "paper-adami+force_cfl=1e-320",
            "--nx",
            "8",
        ],
        tmp.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("steps"), "{}", stderr(&o));
    assert!(t0.elapsed().as_secs() < 60, "took {:?}", t0.elapsed());
}

/// A copy of the shipped FD cache for Re = 100, with its values replaced.
fn hostile_cache(dir: &Path, values: impl Fn(&str, usize, f64) -> Option<String>) {
    let text =
        std::fs::read_to_string(manifest().join("reference_data/fd_cavity_re100.csv")).unwrap();
    let mut out = String::new();
    let mut k = 0;
    for l in text.lines() {
        let f: Vec<&str> = l.split(',').collect();
        match (
            l.starts_with('#'),
            f.get(2).and_then(|v| v.parse::<f64>().ok()),
        ) {
            (false, Some(v)) => {
                if let Some(new) = values(f[0], k, v) {
                    out.push_str(&format!("{},{},{new}\n", f[0], f[1]));
                }
                k += 1;
            }
            _ => out.push_str(&format!("{l}\n")),
        }
    }
    std::fs::create_dir_all(dir.join("reference_data")).unwrap();
    std::fs::write(dir.join("reference_data/fd_cavity_re100.csv"), out).unwrap();
}

#[test]
fn fd_cache_values_are_verified() {
    let re400 =
        std::fs::read_to_string(manifest().join("reference_data/fd_cavity_re400.csv")).unwrap();
    let v400: Vec<f64> = re400
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    let cases: Vec<(&str, Box<dyn Fn(&str, usize, f64) -> Option<String>>)> = vec![
        (
            "Re = 400 values",
            Box::new(move |_, k, _| Some(v400[k].to_string())),
        ),
        (
            "5 points",
            Box::new(|_, k, v| (k % 129 < 5).then(|| v.to_string())),
        ),
        ("all zeros", Box::new(|_, _, _| Some("0".into()))),
        ("1e300", Box::new(|_, _, _| Some("1e300".into()))),
    ];
    for (what, values) in cases {
        let tmp = tempfile::tempdir().unwrap();
        hostile_cache(tmp.path(), values);
        let o = sphbench(
            &[
                "run",
                "--scene",
                "cavity-re100",
                "--variant",
                "paper-adami",
                "--nx",
                "8",
                "--t-end",
                "0.01",
                "--out",
                "o",
            ],
            tmp.path(),
        );
        assert!(!o.status.success(), "{what}: scored against a bad cache");
        assert!(
            stderr(&o).contains("fd_cavity_re100.csv"),
            "{what}: {}",
            stderr(&o)
        );
        assert!(!tmp.path().join("o").exists(), "{what}");
    }
}

#[test]
fn flags_that_do_nothing_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for args in [
        vec!["report", "--shard", "1/2"],
        vec!["report", "--emit-slurm", "2"],
        vec!["merge", "x", "--shard", "1/2"],
        vec!["merge", "x", "--emit-slurm", "2"],
        vec!["report", "--fresh"],
        vec!["merge", "x", "--jobs", "2"],
    ] {
        let o = sphbench(&args, tmp.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("unexpected argument"), "{}", stderr(&o));
    }
    let o = sphbench(
        &[
            "convergence",
            "--quick",
            "--emit-slurm",
            "2",
            "--fresh",
            "--out",
            "cq",
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = std::fs::read_to_string(tmp.path().join("cq/slurm/shards.sbatch")).unwrap();
    assert!(s.contains("--quick --fresh --shard"), "{s}");
}

#[test]
fn at_rest_needs_a_moving_wall_and_is_scored_against_rest() {
    let tmp = tempfile::tempdir().unwrap();
    for scene in ["taylor-green", "poiseuille", "stokes-mms"] {
        let o = sphbench(
            &[
                "run",
                "--scene",
                scene,
                "--at-rest",
                "--variant",
                "paper-adami",
                "--nx",
                "10",
                "--t-end",
                "0.001",
            ],
            tmp.path(),
        );
        assert!(!o.status.success(), "{scene}");
        assert!(stderr(&o).contains("null test"), "{scene}: {}", stderr(&o));
    }
    let o = sphbench(
        &[
            "run",
            "--scene",
            "cavity-re100",
            "--at-rest",
            "--variant",
            "recommended-summation",
            "--nx",
            "12",
            "--t-end",
            "0.5",
            "--out",
            "null",
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("null/summary.json")).unwrap(),
    )
    .unwrap();
    assert!(
        s["reference"].as_str().unwrap().contains("at rest"),
        "{}",
        s["reference"]
    );
    let u = s["errors"]["u_rms"].as_f64().unwrap();
    assert!(u < 1e-3, "spurious currents {u} U against a fluid at rest");
}

#[test]
fn clap_errors_name_the_missing_argument() {
    let tmp = tempfile::tempdir().unwrap();
    let o = sphbench(&["run", "--variant", "paper"], tmp.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--scene"), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    let o = sphbench(&["merge"], tmp.path());
    assert!(stderr(&o).contains("<DIRS>"), "{}", stderr(&o));
}

#[test]
fn negative_race_targets_get_our_message() {
    let tmp = tempfile::tempdir().unwrap();
    let o = sphbench(&["race", "--target-u", "-0.5"], tmp.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("invalid value for target-u: -0.5"),
        "{}",
        stderr(&o)
    );
    let o = sphbench(&["race", "--target-l2", "2"], tmp.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("invalid value for target-l2: 2"),
        "{}",
        stderr(&o)
    );
    let o = sphbench(&["run", "--scene", "stokes-mms", "--nx", "-1"], tmp.path());
    assert!(
        stderr(&o).contains("'-1'") && stderr(&o).contains("--nx"),
        "{}",
        stderr(&o)
    );
}
