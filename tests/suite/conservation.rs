//! Conservation and determinism: momentum on a periodic box, thread-count independence, a fluid at rest.

use super::common::*;

/// Fluid pairs act once on both particles with opposite signs, so on a periodic box with
/// no walls and no body force the total momentum stays at round-off, for every integrator.
#[test]
fn periodic_flow_conserves_momentum() {
    for integrator in ["kdk-lagged", "symplectic-euler", "predictor-corrector"] {
        let spec = format!("recommended-summation+integrator={integrator}+density=continuity");
        let mut ex = executor_of("taylor-green", &spec, 15);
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
            // The implicit viscous step: its operator's rows and faer's sequential
            // reductions.
            let mut im = executor_of("cavity-re1", "recommended+viscous_step=implicit", 24);
            for _ in 0..300 {
                ex.advance().unwrap();
                im.advance().unwrap();
            }
            let state = |e: &sphbench::executor::Executor| {
                (e.fluid.x.clone(), e.fluid.u.clone(), e.fluid.rho.clone())
            };
            (state(&ex), state(&im))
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
