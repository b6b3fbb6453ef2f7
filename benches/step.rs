//! Neighbour search and one full step of the paper scheme at nx = 40 and 160, on the
//! stokes-mms case (the one the paper scheme runs stably). Throughput is particle-steps/s;
//! the pairs per step are printed so pairs/s = particle-steps/s × pairs/particle.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sphbench::problem;
use sphbench::run::{executor, RunRequest};

fn paper_executor(nx: usize) -> sphbench::executor::Executor {
    let v = sphbench::variant::load(concat!(env!("CARGO_MANIFEST_DIR"), "/variants/paper.toml"))
        .expect("paper variant");
    let req = RunRequest::new("stokes-mms", v, nx).expect("request");
    let case = problem::case(req.problem, nx, None).expect("case");
    let mut ex = executor(
        &case,
        &req.variant,
        case.default_h_over_dx,
        case.body_force.clone(),
    );
    // Leave the perfect lattice first.
    for _ in 0..20 {
        ex.advance().expect("stable");
    }
    ex
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper");
    for nx in [40usize, 160] {
        let mut ex = paper_executor(nx);
        let n = ex.fluid.len() as u64;
        let pairs = ex.physics.count_pairs(&mut ex.fluid);
        eprintln!("nx = {nx}: {n} fluid particles, {pairs} pairs per rate evaluation ({:.1} per particle)", pairs as f64 / n as f64);
        g.throughput(Throughput::Elements(n));
        g.bench_with_input(BenchmarkId::new("full_step", nx), &nx, |b, _| {
            b.iter(|| ex.advance().expect("stable"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
