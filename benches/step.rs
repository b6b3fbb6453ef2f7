//! Neighbour search and one full step of the paper scheme at nx = 40 and 160, on the
//! stokes-mms scene (the one the paper scheme runs stably). Throughput is particle-steps/s;
//! the pairs per step are printed so pairs/s = particle-steps/s × pairs/particle.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sphbench::kernel::CubicSpline;
use sphbench::scene::{Scene, SceneConfig, WallContinuity};
use sphbench::scheme::body_force::MmsForce;
use sphbench::scheme::density::Continuity;
use sphbench::scheme::eos::Eos;
use sphbench::scheme::viscosity::Morris;
use sphbench::scheme::wall::LennardJones;
use sphbench::solver::{Integrator, Params, Sim};

type PaperSim = Sim<CubicSpline, Continuity, Morris, LennardJones, MmsForce>;

fn paper_sim(nx: usize) -> PaperSim {
    let cfg = SceneConfig::new(Scene::StokesMms, nx).expect("valid nx");
    let h = 1.3 * cfg.dx;
    let c2 = cfg.sound_speed2(0.01);
    let params = Params {
        h,
        rho0: cfg.rho0,
        c2,
        nu: cfg.nu,
        dt: cfg.time_step(h, c2),
        eos: Eos::Morris,
        integrator: Integrator::KickDriftKick,
        length: cfg.length,
        density_bound: 0.1,
        dummy_walls: false,
        lid_ramp: 0.0,
        delta_sph: 0.1,
        wall_slack: 0.0,
        background_pressure: 0.0,
        gravity: [0.0, 0.0],
    };
    let lj = LennardJones::new(cfg.u_scale.powi(2), 0.5 * cfg.dx, 12, 6);
    let force = MmsForce {
        nu: cfg.nu,
        amplitude: cfg.mms_amplitude,
        length: cfg.length,
    };
    let walls = cfg.walls(c2 * cfg.rho0, WallContinuity::Kinematic);
    let mut sim = PaperSim::new(params, cfg.fluid(), walls, lj, force);
    // Leave the perfect lattice first.
    for _ in 0..20 {
        sim.advance().expect("stable");
    }
    sim
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper");
    for nx in [40usize, 160] {
        let mut sim = paper_sim(nx);
        let n = sim.fluid.len() as u64;
        let pairs = sim.count_pairs();
        eprintln!("nx = {nx}: {n} fluid particles, {pairs} pairs per rate evaluation ({:.1} per particle)", pairs as f64 / n as f64);
        g.throughput(Throughput::Elements(n));
        g.bench_with_input(BenchmarkId::new("neighbour_search", nx), &nx, |b, _| {
            b.iter(|| sim.sort())
        });
        g.bench_with_input(BenchmarkId::new("full_step", nx), &nx, |b, _| {
            b.iter(|| sim.advance().expect("stable"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
