//! End-to-end tests: CLI errors, runs and their CSVs, statuses, failures, output safety, pins.

use std::path::{Path, PathBuf};
use std::process::Command;

use sphbench::error::Failure;
use sphbench::run::{run, RunRequest, RunResult, Status};

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sphbench"))
}

fn sphbench(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("spawn sphbench")
}

fn variant(spec: &str) -> sphbench::variant::Variant {
    std::env::set_var(
        "SPHBENCH_VARIANTS",
        concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
    );
    sphbench::variant::load(spec).expect("variant")
}

/// `sphbench run ARGS --out DIR` from the crate root, which must succeed: the temporary
/// folder (kept alive by the caller), the output folder in it and its summary.json.
fn run_ok(args: &[&str]) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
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

fn go(scene: &str, spec: &str, nx: usize) -> RunResult {
    run(
        &RunRequest::new(scene, variant(spec), nx).unwrap(),
        &mut |_| {},
    )
    .unwrap()
}

/// Runs `args` in a fresh folder holding variant files derived from paper.toml and a
/// corrupt FD cache; the command must fail with one line containing `needle`, without a
/// panic, and leave no output folder.
fn refuses(args: &[&str], needle: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let paper =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/variants/paper.toml"))
            .unwrap();
    let adami = "wall = \"adami\"";
    for (file, text) in [
        (
            "typo.toml",
            paper.replace("kernel = \"cubic\"", "kernel = \"cubik\""),
        ),
        ("extra.toml", paper.clone() + "\nbogus = 1\n"),
        (
            "hdx.toml",
            paper.replace("delta = 0.01", "delta = 0.01\nh_over_dx = -1.3"),
        ),
        (
            "dup.toml",
            paper.replace("delta = 0.01", "delta = 0.01\ndelta = 0.02"),
        ),
        (
            "type.toml",
            paper.replace("delta = 0.01", "delta = \"small\""),
        ),
        (
            "escape.toml",
            paper.replace("name = \"paper\"", "name = \"../../evil\""),
        ),
        (
            "layers.toml",
            paper.replace(
                "wall = \"lennard-jones\"",
                &format!("{adami}\nwall_layers = 100000"),
            ),
        ),
        (
            "layers63.toml",
            paper.replace(
                "wall = \"lennard-jones\"",
                &format!("{adami}\nwall_layers = 9223372036854775808"),
            ),
        ),
        (
            "layers1.toml",
            paper.replace(
                "wall = \"lennard-jones\"",
                &format!("{adami}\nwall_layers = 1"),
            ),
        ),
        ("broken.toml", "name = \"x\"\nkernel = [".to_string()),
    ] {
        // Each file under its own name (a file may not pass for variants/paper.toml).
        let own = format!("name = \"{}\"", file.trim_end_matches(".toml"));
        std::fs::write(d.join(file), text.replace("name = \"paper\"", &own)).unwrap();
    }
    std::fs::create_dir(d.join("reference_data")).unwrap();
    let cache = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reference_data/fd_cavity_re100.csv"
    ))
    .unwrap();
    let mut lines: Vec<String> = cache.lines().map(String::from).collect();
    let k = lines.iter().position(|l| l.starts_with("u,")).unwrap() + 3;
    let f: Vec<&str> = lines[k].split(',').collect();
    lines[k] = format!("{},{},NaN", f[0], f[1]);
    std::fs::write(
        d.join("reference_data/fd_cavity_re100.csv"),
        lines.join("\n") + "\n",
    )
    .unwrap();
    let o = sphbench(args, d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} should fail");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: expected '{needle}' in: {err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    assert!(!d.join("o").exists(), "{args:?} left an output folder");
}

/// One named test per case of the bad-input issue: `name: [args] => "what the error says"`.
macro_rules! refusals {
    ($($name:ident: [$($a:expr),*] => $needle:expr;)*) => {
        $(#[test] fn $name() { refuses(&[$($a),*], $needle); })*
    };
}

refusals! {
    unknown_scene_suggests_the_nearest: ["run", "--scene", "cavity-re10", "--out", "o"] => "did you mean 'cavity-re1'";
    unknown_variant_suggests_the_nearest: ["run", "--scene", "stokes-mms", "--variant", "papr", "--out", "o"] => "did you mean 'paper'";
    unknown_component_lists_the_allowed: ["run", "--scene", "stokes-mms", "--variant", "typo.toml", "--out", "o"] => "allowed: cubic, quintic, wendland-c2, wendland-c4, gaussian (did you mean 'cubic'?)";
    unknown_key_is_named: ["run", "--scene", "stokes-mms", "--variant", "extra.toml", "--out", "o"] => "bogus";
    negative_h_over_dx_is_refused: ["run", "--scene", "stokes-mms", "--variant", "hdx.toml", "--out", "o"] => "h_over_dx";
    malformed_file_names_the_file: ["run", "--scene", "stokes-mms", "--variant", "broken.toml", "--out", "o"] => "broken.toml";
    duplicate_key_names_key_and_line: ["run", "--scene", "stokes-mms", "--variant", "dup.toml", "--out", "o"] => "line 10: duplicate key 'delta'";
    type_error_names_key_and_line: ["run", "--scene", "stokes-mms", "--variant", "type.toml", "--out", "o"] => "delta (type.toml line 9)";
    name_with_a_path_is_refused: ["run", "--scene", "stokes-mms", "--variant", "escape.toml", "--out", "o"] => "name";
    huge_wall_layers_is_refused_before_allocating: ["run", "--scene", "stokes-mms", "--variant", "layers.toml", "--out", "o"] => "wall_layers";
    wall_layers_2_pow_63_does_not_wrap: ["run", "--scene", "stokes-mms", "--variant", "layers63.toml", "--out", "o"] => "wall_layers";
    wall_layers_short_of_the_support_is_refused: ["run", "--scene", "stokes-mms", "--variant", "layers1.toml", "--out", "o"] => "wall_layers";
    h_over_dx_100_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=100", "--out", "o"] => "[0.8, 3]";
    h_over_dx_0_05_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=0.05", "--out", "o"] => "[0.8, 3]";
    h_over_dx_1e_minus_9_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=1e-9", "--out", "o"] => "[0.8, 3]";
    h_over_dx_denormal_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+h_over_dx=5e-324", "--out", "o"] => "5e-324";
    delta_1e308_is_refused: ["run", "--scene", "stokes-mms", "--variant", "paper+delta=1e308", "--out", "o"] => "delta";
    extreme_floats_print_short: ["run", "--scene", "stokes-mms", "--variant", "paper+delta=1e300", "--out", "o"] => "1e300";
    nx_below_the_minimum_is_refused: ["run", "--scene", "stokes-mms", "--nx", "3", "--out", "o"] => "nx";
    negative_re_is_refused: ["run", "--scene", "cavity-re100", "--re", "-5", "--out", "o"] => "invalid value for re: -5";
    minus_inf_re_is_a_value_not_a_flag: ["run", "--scene", "cavity-re100", "--re", "-inf", "--out", "o"] => "re: -inf";
    tiny_re_is_refused_not_hung: ["run", "--scene", "cavity-re1", "--re", "1e-300", "--out", "o"] => "re: 1e-300";
    huge_re_is_refused: ["run", "--scene", "cavity-re1", "--re", "1e300", "--out", "o"] => "re: 1e300";
    step_cap_is_said_before_work: ["run", "--scene", "cavity-re1", "--max-steps", "10", "--out", "o"] => "cap of 10";
    out_in_proc_fails_before_work: ["run", "--scene", "stokes-mms", "--out", "/proc/xyz"] => "/proc/xyz";
    nan_in_a_cache_row_rejects_the_cache: ["run", "--scene", "cavity-re100", "--nx", "8", "--out", "o"] => "fd_cavity_re100.csv: its checksum does not match";
    reference_negative_re_is_refused: ["reference", "--re", "-1", "--out", "o"] => "re = -1";
    reference_odd_grid_is_refused: ["reference", "--re", "100", "--n", "5", "--out", "o"] => "n = 5";
    missing_variant_file_prints_its_cause_once: ["run", "--scene", "stokes-mms", "--variant", "nothere.toml", "--out", "o"] => "nothere.toml";
    shard_zero_is_refused: ["convergence", "--quick", "--shard", "0/2", "--out", "o"] => "1 <= I <= N";
    shard_past_its_count_is_refused: ["convergence", "--quick", "--shard", "3/2", "--out", "o"] => "1 <= I <= N";
    merge_of_a_folder_without_a_store_is_refused: ["merge", "reference_data", "--quick", "--out", "o"] => "holds no result store";
    jobs_zero_is_refused_before_claiming_the_output: ["stability", "--quick", "--jobs", "0", "--out", "o"] => "jobs: 0";
    jobs_300_is_refused_before_claiming_the_output: ["convergence", "--quick", "--jobs", "300", "--out", "o"] => "jobs: 300";
    emit_slurm_zero_is_refused_before_claiming_the_output: ["convergence", "--quick", "--emit-slurm", "0", "--out", "o"] => "emit-slurm: 0";
    vtk_every_zero_is_refused: ["run", "--scene", "stokes-mms", "--vtk", "--every", "0", "--out", "o"] => "every";
}

/// `--re` on a cavity is scored against the reference for the Re actually run.
#[test]
fn reynolds_override_changes_the_reference() {
    let case = |re| {
        let p = sphbench::problem::lookup("cavity-re100").unwrap();
        sphbench::problem::case(p, 16, re).unwrap()
    };
    let (own, one) = (case(None), case(Some(1.0)));
    assert!(
        own.reference.source.contains("Re = 100"),
        "{}",
        own.reference.source
    );
    assert!(
        one.reference.source.contains("Re = 1"),
        "{}",
        one.reference.source
    );
    assert!(
        !one.reference.source.contains("Re = 100"),
        "{}",
        one.reference.source
    );
    assert!((one.nu / own.nu - 100.0).abs() < 1e-9);
}

/// Writing to a closed pipe or a full device is not a panic.
#[test]
fn closed_stdout_is_quiet() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    if let Ok(f) = full {
        let o = Command::new(bin()).arg("list").stdout(f).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{err}");
    }
    let mut child = Command::new(bin())
        .arg("list")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
}

/// The CSVs agree with the summary: recomputing the RMS from centerline_u.csv /
/// centerline_v.csv over the interior points gives the summary's numbers.
#[test]
fn stokes_run_csvs_reproduce_the_reported_error() {
    let (_tmp, out, summary) = run_ok(&[
        "--scene",
        "stokes-mms",
        "--variant",
        "paper-adami",
        "--nx",
        "20",
    ]);
    assert_eq!(summary["status"], "steady");
    for (file, key, header) in [
        ("centerline_u.csv", "u_rms", "y,u,u_ref"),
        ("centerline_v.csv", "v_rms", "x,v,v_ref"),
    ] {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(header));
        let (mut sq, mut n) = (0.0, 0);
        for l in lines {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            if f[0] > 0.0 && f[0] < 1.0 {
                sq += (f[1] - f[2]).powi(2);
                n += 1;
            }
        }
        let recomputed = (sq / n as f64).sqrt();
        let reported = summary["errors"][key].as_f64().unwrap();
        assert!(
            (recomputed - reported).abs() <= 1e-12 * reported,
            "{key}: {recomputed} vs {reported}"
        );
    }
    for f in [
        "centerlines.svg",
        "velocity_field.svg",
        "field.csv",
        "series.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

/// The paper variant's stokes-mms error falls with resolution (measured order ≈ 1).
#[test]
fn stokes_error_falls_with_resolution() {
    let mut prev = f64::INFINITY;
    for nx in [12, 24] {
        let r = go("stokes-mms", "paper-adami", nx);
        assert_eq!(r.status, Status::Steady);
        let e = r.errors.u_rms.unwrap();
        assert!(
            e < 0.8 * prev,
            "nx = {nx}: centreline error {e} did not fall from {prev}"
        );
        prev = e;
    }
}

/// An unstable run ends with a typed failure naming step, time and particle. A density bound
/// of 1e-9 is crossed on the first step by construction.
#[test]
fn unstable_run_is_a_typed_failure_not_a_crash() {
    let r = go("cavity-re100", "paper+density_bound=1e-6", 16);
    assert_eq!(r.status, Status::Failed);
    match &r.failure {
        Some(Failure::Density { step, particle, .. }) => {
            assert_eq!(*step, 1);
            assert!((*particle as usize) < 256);
            assert!(r.errors.u_rms.is_none());
        }
        other => panic!("expected a density failure, got {other:?}"),
    }
}

/// `recommended-summation` on a coarse cavity at Re = 100 against Ghia's interior points and
/// the FD reference: within 3 % of U, and the two references agree to Ghia's own error.
#[test]
fn recommended_summation_cavity_re100_is_within_3_percent_of_ghia_at_nx20() {
    let r = go("cavity-re100", "recommended-summation", 20);
    assert_ne!(r.status, Status::Failed, "{}", r.reason);
    let (u, v) = (r.errors.u_rms_ghia.unwrap(), r.errors.v_rms_ghia.unwrap());
    assert!(u < 0.03 && v < 0.03, "u {u} v {v}");
    let (uf, vf) = (r.errors.u_rms.unwrap(), r.errors.v_rms.unwrap());
    assert!(
        (uf - u).abs() < 0.01 && (vf - v).abs() < 0.01,
        "fd {uf} {vf} vs ghia {u} {v}"
    );
}

/// Every variant file runs the coarse manufactured solution to a steady state with a finite
/// centreline error below a loose bound, or stops with a typed failure that names the step.
/// The bases the studies rely on must finish.
#[test]
fn every_variant_runs_the_coarse_mms_or_fails_with_a_reason() {
    let names = sphbench::variant::known_names();
    assert!(names.len() >= 12, "{names:?}");
    for name in &names {
        let r = go("stokes-mms", name, 12);
        match &r.failure {
            Some(f) => {
                assert!(
                    ![
                        "paper-adami",
                        "recommended",
                        "recommended-summation",
                        "recommended-no-tvf"
                    ]
                    .contains(&name.as_str()),
                    "{name} failed: {f}"
                );
                assert!(f.to_string().contains("step"), "{name}: {f}");
            }
            None => {
                let e = r.errors.u_rms.unwrap();
                assert!(e.is_finite() && e < 0.5, "{name}: centreline error {e}");
            }
        }
    }
}

fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(tree(&p));
        } else {
            out.push((p.clone(), std::fs::read(&p).unwrap()));
        }
    }
    out.sort();
    out
}

/// `--out` at a folder sphbench did not write, at a regular file, or at the working folder:
/// refused before any work with one line that names `--force`, and left byte for byte as it
/// was. A failed run never replaces a previous good output.
#[test]
fn out_never_destroys_what_sphbench_did_not_write() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let user = d.join("thesis");
    std::fs::create_dir_all(user.join("chapters")).unwrap();
    std::fs::write(user.join("chapters/one.tex"), "precious").unwrap();
    std::fs::write(d.join("notes.txt"), "also precious").unwrap();
    let before = tree(d);
    let manifest = env!("CARGO_MANIFEST_DIR");
    let variant = format!("{manifest}/variants/paper-adami.toml");
    for out in ["thesis", "notes.txt", "."] {
        let o = Command::new(bin())
            .args([
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                &variant,
                "--nx",
                "12",
                "--out",
                out,
            ])
            .current_dir(d)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{out}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{out}: {err}");
        if out == "thesis" {
            assert!(err.contains("--force"), "{err}");
        }
        assert_eq!(tree(d), before, "{out} changed the folder");
    }
    // A good run, then a failing one (the paper scheme cannot hold the cavity) into it.
    let ok = Command::new(bin())
        .args([
            "run",
            "--scene",
            "stokes-mms",
            "--variant",
            &variant,
            "--nx",
            "12",
            "--out",
            "r",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let good = tree(&d.join("r"));
    let bad = Command::new(bin())
        .args([
            "run",
            "--scene",
            "cavity-re100",
            "--variant",
            &format!("{manifest}/variants/paper.toml"),
            "--nx",
            "20",
            "--out",
            "r",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert_eq!(
        tree(&d.join("r")),
        good,
        "a failed run replaced a good output"
    );
    let names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.starts_with(".r.")),
        "left {names:?}"
    );
}

/// Runs a transient problem through the CLI and recomputes, from field.csv alone, the RMS
/// and max of |v − v_ref| at every scored time over the error scale; they must equal
/// summary.json's checkpoints (to 1e-9) and the RMS must stay below `bound`. Returns
/// summary.json.
fn transient_csv_agrees_and_is_within(
    scene: &str,
    spec: &str,
    nx: &str,
    bound: f64,
) -> serde_json::Value {
    let (_tmp, out, summary) = run_ok(&["--scene", scene, "--variant", spec, "--nx", nx]);
    let text = std::fs::read_to_string(out.join("field.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x,y,u,v,u_ref,v_ref"));
    let mut by_t: Vec<(f64, f64, f64, usize)> = Vec::new();
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let e2 = (f[3] - f[5]).powi(2) + (f[4] - f[6]).powi(2);
        match by_t.last_mut() {
            Some(last) if last.0 == f[0] => {
                last.1 += e2;
                last.2 = last.2.max(e2.sqrt());
                last.3 += 1;
            }
            _ => by_t.push((f[0], e2, e2.sqrt(), 1)),
        }
    }
    let cps = summary["checkpoints"].as_array().unwrap();
    assert_eq!(
        cps.len(),
        by_t.len(),
        "one block of field.csv per scored time"
    );
    // Taylor–Green's errors are relative to max|v_exact(t)| = U exp(−8π²t/Re); the
    // channels' scale, u_max(∞) or the plate speed, is 1 in field.csv's units. (By name:
    // summary.json does not write the error scale per checkpoint.)
    let re = summary["reynolds"].as_f64().unwrap();
    let scale = |t: f64| match scene {
        s if s.starts_with("taylor-green") => (-8.0 * std::f64::consts::PI.powi(2) * t / re).exp(),
        _ => 1.0,
    };
    for (cp, (t, sq, max, n)) in cps.iter().zip(&by_t) {
        let (l2, max) = ((sq / *n as f64).sqrt() / scale(*t), max / scale(*t));
        let (want, want_max) = (cp["l2"].as_f64().unwrap(), cp["linf"].as_f64().unwrap());
        assert!(
            (l2 - want).abs() <= 1e-9 * want.max(1e-12),
            "t {t}: {l2} vs {want}"
        );
        assert!(
            (max - want_max).abs() <= 1e-9 * want_max.max(1e-12),
            "t {t}: {max} vs {want_max}"
        );
        assert!(l2 < bound, "{scene} t {t}: L2 {l2} above {bound}");
    }
    summary
}

/// Poiseuille from rest at Morris' Re, 20 particles across, `recommended`: measured L2
/// 0.17 %, 0.27 %, 0.37 %, 0.61 % at t = 0.01-0.2 L²/ν and 0.95 % at the steady state
/// (L∞ 1.14 %).
#[test]
fn poiseuille_is_within_1_percent_of_the_series() {
    transient_csv_agrees_and_is_within("poiseuille", "recommended", "20", 0.01);
}

/// Couette start-up, 20 particles across, `recommended`: measured L2 0.68 %, 0.26 %,
/// 0.21 %, 0.15 % at t = 0.01-0.2 L²/ν and 0.03 % at the steady state (L∞ 1.81 % at
/// t = 0.01, the plate's impulsive start, and at most 0.47 % after).
#[test]
fn couette_is_within_1_percent_of_the_series() {
    transient_csv_agrees_and_is_within("couette", "recommended", "20", 0.01);
}

/// Taylor–Green at Re = 100, nx = 50, with `recommended` (the pressure integrated): measured
/// L2 0.82 % and 1.45 % of max|v_exact| at t = 1 and 2, kinetic-energy decay-rate errors
/// 0.49 % and 0.79 %. `recommended-summation` (summed density) gives 32 % and 33 % here.
#[test]
fn recommended_taylor_green_is_within_2_percent_at_nx50() {
    let summary = transient_csv_agrees_and_is_within("taylor-green", "recommended", "50", 0.02);
    for cp in summary["checkpoints"].as_array().unwrap() {
        let e = cp["decay_rate_error"].as_f64().unwrap();
        assert!(e.abs() < 0.02, "t {}: decay-rate error {e}", cp["t"]);
    }
}

fn executor_of(scene: &str, spec: &str, nx: usize) -> sphbench::executor::Executor {
    let p = sphbench::problem::lookup(scene).unwrap();
    let case = sphbench::problem::case(p, nx, None).unwrap();
    sphbench::run::executor(&case, &variant(spec), &Default::default()).unwrap()
}

/// Fluid pairs act once on both particles with opposite signs, so on a periodic box with
/// no walls and no body force the total momentum stays at round-off, for every integrator.
#[test]
fn periodic_flow_conserves_momentum() {
    for integrator in ["kdk-lagged", "symplectic-euler", "predictor-corrector"] {
        let spec = format!("recommended-summation+integrator={integrator}+density=continuity");
        let mut ex = executor_of("taylor-green", &spec, 16);
        let mom = |ex: &sphbench::executor::Executor| {
            let f = &ex.fluid;
            let px: f64 = f.u.iter().sum();
            let py: f64 = f.v.iter().sum();
            (px, py)
        };
        let scale: f64 = ex.fluid.u.iter().map(|u| u.abs()).sum();
        for _ in 0..200 {
            ex.advance().unwrap();
        }
        let (px, py) = mom(&ex);
        assert!(
            px.abs() < 1e-10 * scale && py.abs() < 1e-10 * scale,
            "{integrator}: {px} {py}"
        );
    }
}

/// The pair loop accumulates in fixed chunks, so the particles are bit-identical on one and
/// on two threads.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let on = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut ex = executor_of("cavity-re100", "recommended-summation", 24);
            for _ in 0..300 {
                ex.advance().unwrap();
            }
            (ex.fluid.x.clone(), ex.fluid.u.clone(), ex.fluid.rho.clone())
        })
    };
    assert!(on(1) == on(2), "one and two threads differ");
}

/// The transport velocity leaves the lattice at rest in a closed box: the null test of the
/// stability issue, briefly, for the summation and the continuity forms.
#[test]
fn fluid_at_rest_stays_at_rest() {
    for spec in ["recommended-summation+lid_start=impulsive", "paper-adami"] {
        let p = sphbench::problem::lookup("cavity-re100").unwrap();
        let mut case = sphbench::problem::case(p, 16, None).unwrap();
        sphbench::study::stability::make_null(&mut case).unwrap();
        let mut ex = sphbench::run::executor(&case, &variant(spec), &Default::default()).unwrap();
        for _ in 0..300 {
            ex.advance().unwrap();
        }
        let vmax = ex
            .fluid
            .u
            .iter()
            .chain(&ex.fluid.v)
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(vmax < 1e-6 * case.velocity_scale, "{spec}: {vmax}");
    }
}

/// Each hard failure type, triggered by a constructed state: a NaN velocity, a particle
/// outside the box, a speed of 100 U, a step cap; typed, with the particle, never a panic.
#[test]
fn every_hard_failure_type_is_typed() {
    let fresh = || executor_of("cavity-re100", "recommended-summation", 12);
    let mut ex = fresh();
    ex.fluid.u[5] = f64::NAN;
    // The NaN spreads to the neighbours within the step; any of them may be found first.
    assert!(
        matches!(ex.advance(), Err(Failure::NonFinite { .. })),
        "non-finite"
    );
    let mut ex = fresh();
    let id = ex.fluid.id[7];
    ex.fluid.x[7] = -0.5 * ex.settings.hi[0];
    assert!(
        matches!(ex.advance(), Err(Failure::LeftDomain { particle, .. }) if particle == id),
        "left-domain"
    );
    let mut ex = fresh();
    let id = ex.fluid.id[9];
    ex.fluid.v[9] = 100.0 * ex.settings.velocity_scale;
    assert!(
        matches!(ex.advance(), Err(Failure::Velocity { particle, .. }) if particle == id),
        "velocity"
    );
    let mut ex = fresh();
    ex.settings.max_steps = 3;
    assert!(
        matches!(
            ex.advance_until(1e9, &mut |_| Ok(())),
            Err(Failure::StepCap { cap: 3, .. })
        ),
        "step cap"
    );
    // The density bound: crossed on the first step by construction.
    let r = go(
        "cavity-re100",
        "recommended-summation+density_bound=1e-6",
        12,
    );
    assert!(
        matches!(r.failure, Some(Failure::Density { step: 1, .. })),
        "{:?}",
        r.failure
    );
}

/// The outcome and failure step `run` writes into summary.json.
fn outcome(args: &[&str]) -> (String, Option<u64>) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = Command::new(bin())
        .args(["run", "--nx", "12", "--out"])
        .arg(&out)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect(&err))
            .unwrap();
    (
        s["outcome"].as_str().unwrap().to_string(),
        s["failure_step"].as_u64(),
    )
}

/// Each soft failure type, triggered by a constructed case: a disordered start under
/// summation density (density fluctuation), the same start under continuity density (no
/// density change at t = 0, so the pair distances trip first: clumping), too few
/// neighbours for the kernel (kernel consistency), and a slightly disordered box at rest
/// that sets itself moving (energy growth). The run goes on after each.
#[test]
fn every_soft_failure_type_is_recorded() {
    let rest = ["--scene", "cavity-re100", "--at-rest", "--t-end", "1"];
    let cases: [(&[&str], &[&str], &str); 4] = [
        (
            &rest,
            &[
                "--variant",
                "recommended-summation",
                "--perturb",
                "0.2",
                "--seed",
                "1",
            ],
            "density-fluctuation",
        ),
        (
            &rest,
            &[
                "--variant",
                "recommended-summation+density=continuity",
                "--perturb",
                "0.3",
                "--seed",
                "1",
            ],
            "clumping",
        ),
        (
            &rest,
            &[
                "--variant",
                "recommended-summation+density=continuity+kernel=wendland-c2+h_over_dx=0.8",
            ],
            "kernel-consistency",
        ),
        (
            &rest,
            &[
                "--variant",
                "recommended-summation",
                "--perturb",
                "0.02",
                "--seed",
                "1",
            ],
            "energy-growth",
        ),
    ];
    for (a, b, want) in cases {
        let args: Vec<&str> = a.iter().chain(b).copied().collect();
        let (got, step) = outcome(&args);
        assert_eq!(got, want, "{args:?}");
        assert!(step.is_some(), "{args:?}: no failure step");
    }
}

/// The printed scheme's first steps on stokes-mms: with P = c²ρ and the paper's sound speed
/// (c is thousands of times U at Re = 1e-6), the first acoustic response to the unbalanced
/// wall pressure moves particles far faster than U without any instability. That is a soft
/// `fast-particle` flag, never a hard failure, and the speed stays below c.
#[test]
fn an_acoustic_transient_is_not_a_hard_failure() {
    let mut req = RunRequest::new("stokes-mms", variant("paper"), 20).unwrap();
    req.options.t_end = Some(0.02);
    let r = run(&req, &mut |_| {}).unwrap();
    assert_ne!(r.status.label(), "failed", "{}", r.reason);
    assert!(r.c_over_u > 100.0, "c/U = {}", r.c_over_u);
    let fast = r
        .soft_failures
        .iter()
        .find(|s| s.kind.name() == "fast-particle")
        .expect("the transient exceeds 10 U");
    assert!(
        fast.value > 10.0 && fast.value < r.c_over_u,
        "{} U",
        fast.value
    );
}

/// Five problems at nx = 20, with the paper's scheme and with `recommended-summation`,
/// pinned to every printed digit: any change of any bit fails, and a deliberate change of
/// the numerics updates the pins in the same commit, which says what moved and why.
#[test]
fn paper_cases_are_pinned() {
    let pins: &[(&str, &str, u64, &str, [Option<f64>; 3])] = PINS;
    let mut got = Vec::new();
    for &(scene, name, ..) in pins {
        let r = go(scene, name, 20);
        if (scene, name) == ("cavity-re100", "recommended-summation") {
            // Scored over the 24 L/U that end with the run, after the verdict.
            let [a, b] = r.window.unwrap();
            assert!((b - a - 24.0).abs() < 0.05 && b > 24.0, "window {a}-{b}");
        }
        let e = &r.errors;
        let first = e.field_rms.or(r.checkpoints.first().map(|c| c.l2));
        got.push((
            scene,
            name,
            r.steps,
            r.status.label(),
            [first, e.u_rms, e.v_rms],
        ));
    }
    assert_eq!(got.as_slice(), pins, "got {got:#?}");
}

type Pin = (
    &'static str,
    &'static str,
    u64,
    &'static str,
    [Option<f64>; 3],
);
const PINS: &[Pin] = &[
    (
        "stokes-mms",
        "paper",
        3800,
        "not-steady",
        [
            Some(130.0975697319111),
            Some(0.1419084293816846),
            Some(0.14190842938167184),
        ],
    ),
    (
        "stokes-mms",
        "recommended-summation",
        512,
        "steady",
        [
            Some(0.01947337811252009),
            Some(0.008379035949888609),
            Some(0.008379035949888659),
        ],
    ),
    ("cavity-re1", "paper", 60, "failed", [None, None, None]),
    (
        "cavity-re1",
        "recommended-summation",
        5477,
        "drifting",
        [None, Some(0.007844808391896092), Some(0.006669000046446445)],
    ),
    ("cavity-re100", "paper", 13, "failed", [None, None, None]),
    (
        "cavity-re100",
        "recommended-summation",
        40219,
        "steady",
        [None, Some(0.020807232028488255), Some(0.014041467902413918)],
    ),
    (
        "taylor-green",
        "paper",
        1675,
        "completed",
        [Some(0.6898136977472749), None, None],
    ),
    (
        "taylor-green",
        "recommended-summation",
        1658,
        "completed",
        [Some(0.30142453027219246), None, None],
    ),
    (
        "poiseuille",
        "paper",
        438,
        "failed",
        [Some(9.457998394094673), None, None],
    ),
    (
        "poiseuille",
        "recommended-summation",
        3040,
        "steady",
        [
            Some(0.00821136108525897),
            Some(0.0038464073021480193),
            Some(1.5150149087510212e-13),
        ],
    ),
];

/// Point fields of a `.vtu` file, read back with vtkio: (point count, points, name → values).
fn vtu(path: &Path) -> (usize, Vec<f64>, std::collections::HashMap<String, Vec<f64>>) {
    use vtkio::model::{Attribute, DataSet};
    let vtk = vtkio::Vtk::import(path).expect("a VTK XML file");
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{}: not an unstructured grid", path.display())
    };
    let piece = pieces[0].load_piece_data(None).expect("inline piece");
    let n = piece.num_points();
    let points: Vec<f64> = piece.points.cast_into().expect("f64 points");
    let mut fields = std::collections::HashMap::new();
    for a in piece.data.point {
        if let Attribute::DataArray(d) = a {
            fields.insert(d.name.clone(), d.data.cast_into::<f64>().expect("numbers"));
        }
    }
    (n, points, fields)
}

/// `run --vtk`: every file of particles.pvd parses as VTK XML; the fluid part has one
/// point per fluid particle, the wall part one per wall particle, each tagged by `kind`;
/// the last fluid frame is field.csv's last time, value for value.
#[test]
fn vtk_output_parses_and_matches_field_csv() {
    let (_tmp, out, summary) = run_ok(&[
        "--scene",
        "cavity-re100",
        "--variant",
        "recommended-summation",
        "--nx",
        "12",
        "--t-end",
        "1",
        "--vtk",
        "--every",
        "250",
    ]);
    let counts = [
        summary["n_fluid"].as_u64().unwrap(),
        summary["n_wall"].as_u64().unwrap(),
    ];
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    let mut last_fluid = None;
    let mut sets = 0;
    for line in pvd.lines().filter(|l| l.contains("<DataSet")) {
        let attr = |k: &str| {
            line.split(&format!("{k}=\""))
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .to_string()
        };
        let part: usize = attr("part").parse().unwrap();
        let (n, points, fields) = vtu(&out.join(attr("file")));
        assert_eq!(n as u64, counts[part], "{line}");
        assert_eq!(points.len(), 3 * n);
        assert!(fields["kind"].iter().all(|&k| k == part as f64));
        for name in ["u", "v", "rho", "p"] {
            assert_eq!(fields[name].len(), n, "{name}");
        }
        if part == 0 {
            last_fluid = Some((attr("timestep").parse::<f64>().unwrap(), points, fields));
        }
        sets += 1;
    }
    assert!(
        sets >= 6,
        "frames at steps 0, 250, 500, … and the end: {sets} data sets"
    );
    let (t, points, fields) = last_fluid.unwrap();
    let text = std::fs::read_to_string(out.join("field.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let t_csv = rows.iter().map(|r| r[0]).fold(f64::MIN, f64::max);
    let rows: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == t_csv).collect();
    assert_eq!(t, t_csv);
    assert_eq!(rows.len(), fields["u"].len());
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            [points[3 * i], points[3 * i + 1]],
            [r[1], r[2]],
            "x, y of row {i}"
        );
        assert_eq!(
            [fields["u"][i], fields["v"][i]],
            [r[3], r[4]],
            "u, v of row {i}"
        );
        assert_eq!(fields["velocity"][3 * i], r[3]);
    }
}

/// `--emit-slurm N` writes a job array of N tasks whose task i runs shard i/N, and a merge
/// that depends on the whole array with afterok; it runs nothing.
#[test]
fn emit_slurm_writes_an_array_and_a_dependent_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let o = sphbench(
        &["convergence", "--quick", "--out", "s", "--emit-slurm", "3"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |f: &str| std::fs::read_to_string(tmp.path().join("s/slurm").join(f)).unwrap();
    let shards = read("shards.sbatch");
    assert!(shards.contains("#SBATCH --array=1-3"));
    assert!(shards.contains("--shard \"$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\""));
    assert!(shards.contains("convergence --quick"));
    let merge = read("merge.sbatch");
    assert!(merge.contains(" merge --quick --out "));
    for i in 1..=3 {
        assert!(merge.contains(&format!("/shards/{i}")), "shard {i} merged");
    }
    assert!(read("submit.sh").contains("--dependency=afterok:"));
    assert!(!tmp.path().join("s/store").exists(), "nothing ran");
}
