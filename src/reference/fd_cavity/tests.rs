use super::*;

/// ψ = f(x) f(y), f = s²(1−s)²: ψ = ∂ψ/∂n = 0 on every wall (lid at rest).
fn f(s: f64) -> [f64; 5] {
    // f, f', f'', f''', f''''
    [
        s * s * (1.0 - s) * (1.0 - s),
        2.0 * s * (s - 1.0) * (2.0 * s - 1.0),
        2.0 * (6.0 * s * s - 6.0 * s + 1.0),
        12.0 * (2.0 * s - 1.0),
        24.0,
    ]
}

const RE_MMS: f64 = 50.0;

fn source(x: f64, y: f64) -> f64 {
    let (a, b) = (f(x), f(y));
    let u = a[0] * b[1];
    let v = -a[1] * b[0];
    let ox = -(a[3] * b[0] + a[1] * b[2]);
    let oy = -(a[2] * b[1] + a[0] * b[3]);
    let lap_om = -(a[4] * b[0] + 2.0 * a[2] * b[2] + a[0] * b[4]);
    RE_MMS * (u * ox + v * oy) - lap_om
}

fn mms_error(n: usize) -> f64 {
    let s = solve_general(n, RE_MMS, 0.0, Some(&source), FdOptions::default()).unwrap();
    let h = 1.0 / n as f64;
    let mut e: f64 = 0.0;
    for j in 0..=n {
        for i in 0..=n {
            e = e.max((s.psi_at(i, j) - f(i as f64 * h)[0] * f(j as f64 * h)[0]).abs());
        }
    }
    e
}

#[test]
fn manufactured_solution_converges_at_second_order() {
    let (e1, e2) = (mms_error(16), mms_error(32));
    let p = (e1 / e2).log2();
    assert!(
        (p - 2.0).abs() < 0.2,
        "observed order {p} (errors {e1:.3e}, {e2:.3e})"
    );
}

#[test]
fn re100_matches_ghia_on_a_modest_grid() {
    let s = solve(64, 100.0, FdOptions::default()).unwrap();
    let u: Vec<f64> = s.u_centerline().iter().map(|p| p.1).collect();
    let v: Vec<f64> = s.v_centerline().iter().map(|p| p.1).collect();
    let mut worst: f64 = 0.0;
    for p in crate::reference::ghia::u_vertical(100)
        .unwrap()
        .iter()
        .filter(|p| p.in_norm)
    {
        worst = worst.max((interp_cubic(&u, p.s) - p.value).abs());
    }
    for p in crate::reference::ghia::v_horizontal(100)
        .unwrap()
        .iter()
        .filter(|p| p.in_norm)
    {
        worst = worst.max((interp_cubic(&v, p.s) - p.value).abs());
    }
    // n = 64 is coarse; the 0.015 bound of the issue is for n = 128 (checked by the report).
    assert!(worst < 0.02, "max deviation from Ghia {worst}");
    let (x, y, psi) = s.primary_vortex();
    assert!(
        (x - 0.6172).abs() < 0.02 && (y - 0.7344).abs() < 0.02 && (psi + 0.1034).abs() < 0.003,
        "{x} {y} {psi}"
    );
}

#[test]
fn newton_failure_is_a_typed_error() {
    let opts = FdOptions {
        max_newton: 1,
        tol: 1e-11,
    };
    match solve(16, 1000.0, opts) {
        Err(FdError::NotConverged {
            iterations,
            residual,
            ..
        }) => assert!(iterations == 1 && residual > 1e-11),
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn invalid_arguments_are_rejected() {
    assert!(matches!(
        solve(4, 100.0, FdOptions::default()),
        Err(FdError::InvalidArgument { name: "n", .. })
    ));
    assert!(matches!(
        solve(33, 100.0, FdOptions::default()),
        Err(FdError::InvalidArgument { name: "n", .. })
    ));
    assert!(matches!(
        solve(16, -1.0, FdOptions::default()),
        Err(FdError::InvalidArgument { name: "re", .. })
    ));
}

#[test]
fn cubic_interpolation_is_exact_for_cubics() {
    let n = 10;
    let g = |s: f64| 1.0 - 2.0 * s + 3.0 * s * s * s;
    let vals: Vec<f64> = (0..=n).map(|k| g(k as f64 / n as f64)).collect();
    for s in [0.0, 0.03, 0.47, 0.95, 1.0] {
        assert!((interp_cubic(&vals, s) - g(s)).abs() < 1e-12);
    }
}

/// Each shipped cache passes its independent check, and the values of any other Re put
/// under its Re fail it (the check the cache reader applies after the checksum).
#[test]
fn a_cache_passes_its_own_check_and_another_re_fails_it() {
    let res = [1.0, 100.0, 400.0, 1000.0];
    let caches: Vec<CachedReference> = res
        .iter()
        .map(|&re| cache::read_cache(re).unwrap().expect("shipped cache"))
        .collect();
    for (i, a) in caches.iter().enumerate() {
        for (j, b) in caches.iter().enumerate() {
            let swapped = CachedReference {
                re: a.re,
                u: b.u.clone(),
                v: b.v.clone(),
                ..a.clone()
            };
            let r = cache::check_against_coarse(&swapped);
            assert_eq!(
                r.is_ok(),
                i == j,
                "Re {} with Re {}'s values: {r:?}",
                a.re,
                b.re
            );
        }
    }
}
