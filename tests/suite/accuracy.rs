//! Runs against their references: the CSVs agree with the summary, and each problem's error is within its stated tolerance.

use super::common::*;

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
    // The field norms over every particle, from field.csv (velocities in units of max |u|).
    let text = std::fs::read_to_string(out.join("field.csv")).unwrap();
    let (mut sq, mut max, mut n) = (0.0f64, 0.0f64, 0);
    for l in text.lines().skip(1) {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let e2 = (f[3] - f[5]).powi(2) + (f[4] - f[6]).powi(2);
        (sq, max, n) = (sq + e2, max.max(e2.sqrt()), n + 1);
    }
    assert_eq!(n, summary["n_fluid"].as_u64().unwrap() as usize);
    for (key, recomputed) in [("field_l2", (sq / n as f64).sqrt()), ("field_linf", max)] {
        let reported = summary["errors"][key].as_f64().unwrap();
        assert!(
            (recomputed - reported).abs() <= 1e-9 * reported,
            "{key}: {recomputed} vs {reported}"
        );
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
    // The field norms of the run are those of its last scored time.
    let last = cps.last().unwrap();
    for (key, cp) in [("field_l2", "l2"), ("field_linf", "linf")] {
        assert_eq!(summary["errors"][key], last[cp], "{key}");
    }
    summary
}

/// Poiseuille from rest at Morris' Re, 20 particles across, `recommended`: measured L2
/// 0.11 %, 0.19 %, 0.29 %, 0.52 % at t = 0.01-0.2 L²/ν and 0.82 % at the steady state
/// (L∞ at most 0.99 %).
#[test]
fn poiseuille_is_within_1_percent_of_the_series() {
    transient_csv_agrees_and_is_within("poiseuille", "recommended", "20", 0.01);
}

/// Couette start-up, 20 particles across, `recommended`: measured L2 0.47 %, 0.22 %,
/// 0.19 %, 0.13 % at t = 0.01-0.2 L²/ν and 0.02 % at the steady state (L∞ 1.28 % at
/// t = 0.01, the plate's impulsive start, and at most 0.38 % after).
#[test]
fn couette_is_within_1_percent_of_the_series() {
    transient_csv_agrees_and_is_within("couette", "recommended", "20", 0.01);
}

/// Taylor–Green at Re = 100, nx = 50, with `recommended` (the pressure integrated): measured
/// L2 0.75 % and 1.32 % of max|v_exact| at t = 1 and 2, kinetic-energy decay-rate errors
/// 1.13 % at both. `recommended-summation` (summed density) gives 32 % and 33 % here.
#[test]
fn recommended_taylor_green_is_within_2_percent_at_nx50() {
    let summary = transient_csv_agrees_and_is_within("taylor-green", "recommended", "50", 0.02);
    for cp in summary["checkpoints"].as_array().unwrap() {
        let e = cp["decay_rate_error"].as_f64().unwrap();
        assert!(e.abs() < 0.02, "t {}: decay-rate error {e}", cp["t"]);
    }
}

/// Every registered problem runs a short span at a small nx with `recommended`: the run
/// takes steps, ends with a status, and its state stays finite (no failure, or a typed one).
#[test]
fn every_registered_problem_runs_a_short_span() {
    for name in sphbench::problem::names() {
        let mut req = RunRequest::new(name, variant("recommended"), 10).unwrap();
        req.options.t_end = Some(0.05);
        let r = run(&req, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(r.steps > 0, "{name}: no step taken");
        assert!(
            r.simulated_time_scaled > 0.0 && r.simulated_time_scaled.is_finite(),
            "{name}: simulated {}",
            r.simulated_time_scaled
        );
        assert!(r.failure.is_none(), "{name}: {:?}", r.failure);
    }
}
