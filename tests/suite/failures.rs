//! Failure rules: every hard failure typed, every soft failure recorded, and an acoustic transient not taken for an instability.

use super::common::*;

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

/// An implicit viscous solve held to one iteration at tolerance 0 cannot converge: the run
/// ends `failed` in summary.json with the solver's reason and outcome, and the command
/// says why and exits 1, as for any unstable run; never a panic. The
/// same run with the default tolerance and cap finishes (the failure is the solve's).
#[test]
fn an_implicit_solve_that_does_not_converge_is_a_typed_failure() {
    let dir = tempfile::tempdir().unwrap();
    let spec = "recommended+viscous_step=implicit+viscous_tolerance=0+viscous_max_iterations=1";
    let out = dir.path().join("held");
    let o = sphbench(
        &[
            "run",
            "--scene",
            "poiseuille",
            "--nx",
            "10",
            "--variant",
            spec,
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("implicit viscous solve did not converge"),
        "{err}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "failed");
    assert_eq!(s["outcome"], "viscous-solve");
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.contains("implicit viscous solve did not converge at step 1"),
        "{reason}"
    );
    let r = go("poiseuille", "recommended+viscous_step=implicit", 10);
    assert_eq!(r.status, Status::Steady, "{}", r.reason);
    assert!(r.step_report.viscous_iterations > 0);
}
