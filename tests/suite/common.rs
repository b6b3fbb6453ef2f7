//! Helpers shared by the suite's modules: the binary, variants from the repository, runs.

pub use std::path::{Path, PathBuf};
pub use std::process::Command;

pub use sphbench::error::Failure;
pub use sphbench::run::{run, RunRequest, RunResult, Status};

pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sphbench"))
}

pub fn sphbench(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("spawn sphbench")
}

/// The smallest run that starts and ends at once: what a test runs to see whether a run may
/// write where it is pointed (`--out` follows).
pub const TINY_RUN: [&str; 10] = [
    "run",
    "--scene",
    "stokes-mms",
    "--variant",
    "paper-adami",
    "--nx",
    "8",
    "--t-end",
    "0.001",
    "--out",
];

/// [`TINY_RUN`] into `out`.
pub fn tiny_run(out: &str) -> Vec<&str> {
    let mut a = TINY_RUN.to_vec();
    a.push(out);
    a
}

pub fn variant(spec: &str) -> sphbench::variant::Variant {
    std::env::set_var(
        "SPHBENCH_VARIANTS",
        concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
    );
    sphbench::variant::load(spec).expect("variant")
}

/// `sphbench run ARGS --out DIR` from the crate root, which must succeed: the temporary
/// folder (kept alive by the caller), the output folder in it and its summary.json.
pub fn run_ok(args: &[&str]) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = Command::new(bin())
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (tmp, out, summary)
}

pub fn go(scene: &str, spec: &str, nx: usize) -> RunResult {
    run(
        &RunRequest::new(scene, variant(spec), nx).unwrap(),
        &mut |_| {},
    )
    .unwrap()
}

pub fn executor_of(scene: &str, spec: &str, nx: usize) -> sphbench::executor::Executor {
    let p = sphbench::problem::lookup(scene).unwrap();
    let case = sphbench::problem::case(p, nx, None).unwrap();
    sphbench::run::executor(&case, &variant(spec), &Default::default()).unwrap()
}
