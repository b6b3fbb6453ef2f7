//! One full step and one rate evaluation of paper-adami at nx = 40 and 160, on the
//! stokes-mms case, and of recommended and recommended-least-squares (the implicit step
//! with the least-squares Laplacian, assembled and solved in every step) on cavity-re100. Throughput is in pair
//! interactions per second: `Throughput::Elements(pairs)`, pairs being the directed
//! neighbour pairs within the support (each fluid pair counted for both particles, plus
//! fluid–wall pairs), the count the speed issue's 20.3 pairs per particle refer to.

#[path = "support/naive.rs"]
mod naive;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sphbench::problem;
use sphbench::run::executor;

/// The executor of a variant on a problem after `warm` steps (off the perfect lattice).
fn warm_executor(
    variant: &str,
    scene: &str,
    nx: usize,
    warm: usize,
) -> sphbench::executor::Executor {
    std::env::set_var(
        "SPHBENCH_VARIANTS",
        concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
    );
    let v = sphbench::variant::load(variant).expect("variant");
    let case = problem::case(problem::lookup(scene).expect("scene"), nx, None).expect("case");
    let mut ex = executor(&case, &v, &Default::default()).expect("executor");
    for _ in 0..warm {
        ex.advance().expect("stable");
    }
    ex
}

fn bench(c: &mut Criterion) {
    // A run steps inside its own pool (`pool.install` in cli/run.rs), so each parallel pass
    // starts on a worker. Stepping from criterion's thread would hand every pass across to the
    // pool and wait for it, a cost no run pays. RAYON_NUM_THREADS sets the size, as before.
    let pool = rayon::ThreadPoolBuilder::new()
        .build()
        .expect("thread pool");
    // The closest working relative of the paper scheme on the manufactured solution, and the
    // recommended scheme on the cavity at Re = 100 after 2000 steps (the flow is under way).
    for (variant, scene, warm) in [
        ("paper-adami", "stokes-mms", 20),
        ("recommended", "cavity-re100", 2000),
        ("recommended-least-squares", "cavity-re100", 2000),
    ] {
        let mut g = c.benchmark_group(variant);
        for nx in [40usize, 160] {
            let mut ex = warm_executor(variant, scene, nx, warm);
            let n = ex.fluid.len() as u64;
            let pairs = ex.physics.count_pairs(&mut ex.fluid);
            let lanes = ex.physics.lanes();
            eprintln!(
            "nx = {nx}: {n} fluid particles, {pairs} pairs per rate evaluation ({:.1} per particle), {lanes} lanes evaluated ({:.2} directed pairs per lane)",
            pairs as f64 / n as f64,
            pairs as f64 / lanes as f64
        );
            g.throughput(Throughput::Elements(pairs));
            g.bench_with_input(BenchmarkId::new("full_step", nx), &nx, |b, _| {
                pool.install(|| b.iter(|| ex.advance().expect("stable")))
            });
            g.bench_with_input(BenchmarkId::new("rates", nx), &nx, |b, _| {
                pool.install(|| b.iter(|| ex.compute_rates()))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench, naive::bench);
criterion_main!(benches);
