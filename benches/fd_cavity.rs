//! One finite-difference cavity solve at Re = 100 on n = 128 (Newton + sparse LU).
use criterion::{criterion_group, criterion_main, Criterion};
use sphbench::reference::fd_cavity::{solve, FdOptions};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("fd_cavity");
    g.sample_size(10);
    g.bench_function("re100_n128", |b| {
        b.iter(|| solve(128, 100.0, FdOptions::default()).map(|s| s.psi[0]))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
