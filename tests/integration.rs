//! End-to-end tests: CLI errors, the MMS run and its CSVs, conservation.

use std::path::{Path, PathBuf};
use std::process::Command;

use sphbench::executor::Termination;
use sphbench::run::{run, RunRequest};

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

fn paper() -> sphbench::variant::Variant {
    sphbench::variant::load(concat!(env!("CARGO_MANIFEST_DIR"), "/variants/paper.toml"))
        .expect("paper variant")
}

/// Bad input: one-line error naming the bad value (and the allowed ones), non-zero exit, no
/// panic, and no output folder left behind.
#[test]
fn bad_input_gives_one_line_errors_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let paper =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/variants/paper.toml"))
            .unwrap();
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
    ] {
        std::fs::write(d.join(file), text).unwrap();
    }
    std::fs::write(d.join("broken.toml"), "name = \"x\"\nkernel = [").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["run", "--scene", "cavity-re1000", "--out", "o"],
            "cavity-re1",
        ),
        (
            &[
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                "papr",
                "--out",
                "o",
            ],
            "did you mean 'paper'",
        ),
        (
            &[
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                "typo.toml",
                "--out",
                "o",
            ],
            "did you mean 'cubic'",
        ),
        (
            &[
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                "extra.toml",
                "--out",
                "o",
            ],
            "bogus",
        ),
        (
            &[
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                "hdx.toml",
                "--out",
                "o",
            ],
            "h_over_dx",
        ),
        (
            &[
                "run",
                "--scene",
                "stokes-mms",
                "--variant",
                "broken.toml",
                "--out",
                "o",
            ],
            "broken.toml",
        ),
        (
            &["run", "--scene", "stokes-mms", "--nx", "3", "--out", "o"],
            "nx",
        ),
        (
            &["run", "--scene", "cavity-re100", "--re", "-5", "--out", "o"],
            "invalid value for re: -5",
        ),
        (&["reference", "--re", "-1", "--out", "o"], "re = -1"),
        (
            &["reference", "--re", "100", "--n", "5", "--out", "o"],
            "n = 5",
        ),
    ];
    for (args, needle) in cases {
        let o = sphbench(args, d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected '{needle}' in: {err}"
        );
        assert!(!d.join("o").exists(), "{args:?} left an output folder");
    }
    // Component errors list the allowed names.
    let o = sphbench(
        &[
            "run",
            "--scene",
            "stokes-mms",
            "--variant",
            "typo.toml",
            "--out",
            "o",
        ],
        d,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("allowed: cubic, quintic, wendland-c2, wendland-c4, gaussian"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
}

/// The CSVs agree with the exact solution to the error the summary reports: recomputing the
/// RMS from centerline_u.csv / centerline_v.csv gives the summary's numbers.
#[test]
fn stokes_run_csvs_reproduce_the_reported_error() {
    let tmp = tempfile::tempdir().unwrap();
    // Run from the crate folder so that the variant name resolves; write into tmp.
    let out = tmp.path().join("r");
    let o = Command::new(bin())
        .args([
            "run",
            "--scene",
            "stokes-mms",
            "--variant",
            "paper",
            "--nx",
            "20",
            "--out",
        ])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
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
    for f in ["centerlines.svg", "velocity_field.svg", "field.csv"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

/// The paper variant's stokes-mms error falls with resolution (measured order ≈ 1).
#[test]
fn stokes_error_falls_with_resolution() {
    let mut prev = f64::INFINITY;
    for nx in [12, 24] {
        let r = run(
            &RunRequest::new("stokes-mms", paper(), nx).unwrap(),
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(r.termination, Termination::Steady);
        let e = r.errors.u_rms.unwrap();
        assert!(
            e < 0.8 * prev,
            "nx = {nx}: centreline error {e} did not fall from {prev}"
        );
        prev = e;
    }
}

/// An unstable run ends with a typed reason naming step, time and particle. A density bound
/// of 1e-9 is crossed on the first step by construction.
#[test]
fn unstable_run_is_a_typed_failure_not_a_crash() {
    let mut v = paper();
    v.density_bound = 1e-9;
    let r = run(
        &RunRequest::new("cavity-re100", v, 16).unwrap(),
        &mut |_| {},
    )
    .unwrap();
    match &r.termination {
        Termination::Failed {
            reason: sphbench::error::Instability::Density { step, particle, .. },
        } => {
            assert_eq!(*step, 1);
            assert!((*particle as usize) < 256);
            assert!(r.errors.u_rms.is_none());
        }
        other => panic!("expected a density failure, got {other:?}"),
    }
}

fn variant(name: &str) -> sphbench::variant::Variant {
    sphbench::variant::load(&format!(
        "{}/variants/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("variant")
}

/// The recommended variant on a coarse cavity at Re = 100 against Ghia's interior points.
/// Measured at this revision: u 0.011, v 0.019 (RMS, units of U) at nx = 20 (0.021 and
/// 0.025 without the transport velocity); the bound is loose enough for the spread of the
/// steady window, tight enough to catch a broken wall drive (the paper's P = c²ρ with dummy
/// walls stays at 0.1-0.3).
#[test]
fn recommended_cavity_re100_is_within_3_percent_of_ghia_at_nx20() {
    let r = run(
        &RunRequest::new("cavity-re100", variant("recommended"), 20).unwrap(),
        &mut |_| {},
    )
    .unwrap();
    assert!(
        !matches!(r.termination, Termination::Failed { .. }),
        "{:?}",
        r.termination
    );
    let (u, v) = (r.errors.u_rms_ghia.unwrap(), r.errors.v_rms_ghia.unwrap());
    assert!(u < 0.03 && v < 0.03, "u {u} v {v}");
    // Scored against the FD reference too, and the two agree to within Ghia's own error.
    let (uf, vf) = (r.errors.u_rms.unwrap(), r.errors.v_rms.unwrap());
    assert!(
        (uf - u).abs() < 0.01 && (vf - v).abs() < 0.01,
        "fd {uf} {vf} vs ghia {u} {v}"
    );
}

/// The shared driver: every variant file runs the coarse manufactured solution to a steady
/// state with a finite centreline error below a loose bound, or stops with a typed
/// instability that names the step (the report lists which). The ones this revision's report
/// relies on must finish.
#[test]
fn every_variant_runs_the_coarse_mms_or_fails_with_a_reason() {
    let names = sphbench::variant::known_names();
    assert!(names.len() >= 12, "{names:?}");
    for name in &names {
        let r = run(
            &RunRequest::new("stokes-mms", variant(name), 12).unwrap(),
            &mut |_| {},
        )
        .unwrap();
        match &r.termination {
            Termination::Failed { reason } => {
                assert!(
                    ![
                        "paper",
                        "paper-adami",
                        "paper-morris-wall",
                        "recommended",
                        "recommended-no-tvf"
                    ]
                    .contains(&name.as_str()),
                    "{name} failed: {reason}"
                );
                assert!(reason.to_string().contains("step"), "{name}: {reason}");
            }
            _ => {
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
    let variant = format!("{manifest}/variants/paper.toml");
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
            &variant,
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

/// The paper's three cases at nx = 20, with the paper's scheme and with `recommended`,
/// pinned to every printed digit (any change of any bit fails). The refactor of 5a861fa left
/// them bit-for-bit at the values of f0b4ef3. Deliberate changes of the numerics update them
/// in the same commit and say so:
/// - the Verlet-list pair loop (symmetric pairs, lanes, branch-free kernels, a skin fitted to
///   the flow): summation order only; the stokes and Re = 1 numbers agree with f0b4ef3 to
///   12-16 digits, the unsteady Re = 100 run at its 30 L/U cap moves within its own spread
///   (a 1e-12 Δx nudge of one particle moves its u error from 1.55 % to 1.11 %).
#[test]
fn paper_cases_are_pinned() {
    // (scene, variant, steps, status, residual or failure step, field, u, v, u_ghia, v_ghia)
    type Pin = (
        &'static str,
        &'static str,
        u64,
        &'static str,
        Option<f64>,
        [Option<f64>; 5],
    );
    let pins: [Pin; 6] = [
        (
            "stokes-mms",
            "paper",
            304,
            "steady",
            Some(0.0003935181092281035),
            [
                Some(130.33194558357238),
                Some(0.15295095395183553),
                Some(0.15295095395183717),
                None,
                None,
            ],
        ),
        (
            "stokes-mms",
            "recommended",
            576,
            "steady",
            Some(0.0003805382973101972),
            [
                Some(0.019606952880440218),
                Some(0.006110514300836023),
                Some(0.006110514300836338),
                None,
                None,
            ],
        ),
        ("cavity-re1", "paper", 10, "failed", None, [None; 5]),
        (
            "cavity-re1",
            "recommended",
            3580,
            "max-time",
            Some(0.06406525798202985),
            [
                None,
                Some(0.016906581857763413),
                Some(0.006466594284674886),
                None,
                None,
            ],
        ),
        ("cavity-re100", "paper", 3, "failed", None, [None; 5]),
        (
            "cavity-re100",
            "recommended",
            24000,
            "max-time",
            Some(0.0399325516755412),
            [
                None,
                Some(0.016925196104580393),
                Some(0.009911529230709433),
                Some(0.016347467056594265),
                Some(0.0072285878769322385),
            ],
        ),
    ];
    for (scene, name, steps, status, residual, errs) in pins {
        let r = run(
            &RunRequest::new(scene, variant(name), 20).unwrap(),
            &mut |_| {},
        )
        .unwrap();
        let e = &r.errors;
        let got = [e.field_rms, e.u_rms, e.v_rms, e.u_rms_ghia, e.v_rms_ghia];
        assert_eq!(
            (r.steps, r.termination.label(), r.steady_residual, got),
            (steps, status, residual, errs),
            "{scene} {name}"
        );
    }
    // The failures, to the step and the printed deviation.
    for (scene, step, particle, deviation) in [
        ("cavity-re1", 10, 3, 0.10381166187182578),
        ("cavity-re100", 3, 0, 0.14546769802584725),
    ] {
        let r = run(&RunRequest::new(scene, paper(), 20).unwrap(), &mut |_| {}).unwrap();
        match r.termination {
            Termination::Failed {
                reason:
                    sphbench::error::Instability::Density {
                        step: s,
                        particle: p,
                        deviation: d,
                        ..
                    },
            } => assert_eq!((s, p, d), (step, particle, deviation), "{scene}"),
            other => panic!("{scene}: {other:?}"),
        }
    }
}
