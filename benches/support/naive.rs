//! The speed issue's yardstick: a naive fused pair loop, measured in the same run as the
//! real one (it is a group of the `step` bench). Cubic spline, a cell list rebuilt every evaluation (one
//! `Vec` per cell), and a gather over the 3 × 3 cells around each particle with bounds-
//! checked indexing: each particle sums its own pressure, Morris viscosity and continuity
//! terms over fluid and wall neighbours, so every pair is evaluated twice. It reads the
//! state of paper-adami on stokes-mms after 20 steps, like `step`'s paper-adami group, and
//! reports throughput in the same unit (directed pairs within the support per second).

use criterion::{BenchmarkId, Criterion, Throughput};
use sphbench::problem;
use sphbench::run::executor;

/// Positions, velocities, m P/ρ², m ν/ρ of every particle (fluid first, then walls).
struct State {
    x: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    mp: Vec<f64>,
    mn: Vec<f64>,
    n_fluid: usize,
    h: f64,
    mass: f64,
}

fn state(nx: usize) -> State {
    std::env::set_var(
        "SPHBENCH_VARIANTS",
        concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
    );
    let v = sphbench::variant::load("paper-adami").expect("variant");
    let case =
        problem::case(problem::lookup("stokes-mms").expect("scene"), nx, None).expect("case");
    let mut ex = executor(&case, &v, &Default::default()).expect("executor");
    for _ in 0..20 {
        ex.advance().expect("stable");
    }
    let (f, w) = (&ex.fluid, ex.physics.walls());
    let nu = ex.settings.step.nu;
    let cat = |a: &[f64], b: &[f64]| a.iter().chain(b).copied().collect::<Vec<f64>>();
    let mp = |m: f64, p: &[f64], r: &[f64]| {
        p.iter()
            .zip(r)
            .map(|(p, r)| m * p / (r * r))
            .collect::<Vec<_>>()
    };
    let mn = |m: f64, r: &[f64]| r.iter().map(|r| m * nu / r).collect::<Vec<_>>();
    State {
        x: cat(&f.x, &w.x),
        y: cat(&f.y, &w.y),
        u: cat(&f.u, &w.u),
        v: cat(&f.v, &w.v),
        mp: cat(&mp(f.mass, &f.p, &f.rho), &mp(w.mass, &w.p, &w.rho)),
        mn: cat(&mn(f.mass, &f.rho), &mn(w.mass, &w.rho)),
        n_fluid: f.len(),
        h: ex.settings.step.h,
        mass: f.mass,
    }
}

/// (1/r) dW/dr of the cubic spline at r² (support 2h).
fn cubic_f(r2: f64, h: f64) -> f64 {
    let r = r2.sqrt();
    let q = r / h;
    let sigma = 10.0 / (7.0 * std::f64::consts::PI * h * h);
    let dw = if q < 1.0 {
        -3.0 * q + 2.25 * q * q
    } else {
        -0.75 * (2.0 - q) * (2.0 - q)
    };
    sigma * dw / (h * r)
}

/// One naive evaluation: (a_x, a_y, dρ/dt) per fluid particle; returns the pairs met.
fn naive(s: &State, out: &mut [[f64; 3]]) -> u64 {
    let support = 2.0 * s.h;
    let (x0, y0) = (
        s.x.iter().copied().fold(f64::INFINITY, f64::min),
        s.y.iter().copied().fold(f64::INFINITY, f64::min),
    );
    let cell = |x: f64, y: f64| (((x - x0) / support) as usize, ((y - y0) / support) as usize);
    let (mut cx, mut cy) = (0, 0);
    for i in 0..s.x.len() {
        let (a, b) = cell(s.x[i], s.y[i]);
        cx = cx.max(a + 1);
        cy = cy.max(b + 1);
    }
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); cx * cy];
    for i in 0..s.x.len() {
        let (a, b) = cell(s.x[i], s.y[i]);
        cells[b * cx + a].push(i);
    }
    let (s2, eta2) = (support * support, 0.01 * s.h * s.h);
    let mut pairs = 0;
    for a in 0..s.n_fluid {
        let (ia, ja) = cell(s.x[a], s.y[a]);
        let mut acc = [0.0; 3];
        for j in ja.saturating_sub(1)..(ja + 2).min(cy) {
            for i in ia.saturating_sub(1)..(ia + 2).min(cx) {
                for &b in &cells[j * cx + i] {
                    let (rx, ry) = (s.x[a] - s.x[b], s.y[a] - s.y[b]);
                    let r2 = rx * rx + ry * ry;
                    if b == a || r2 >= s2 {
                        continue;
                    }
                    pairs += 1;
                    let f = cubic_f(r2, s.h);
                    let (vx, vy) = (s.u[a] - s.u[b], s.v[a] - s.v[b]);
                    let pk = -(s.mp[a] + s.mp[b]) * f;
                    let vis = (s.mn[a] + s.mn[b]) * f * r2 / (r2 + eta2);
                    acc[0] += pk * rx + vis * vx;
                    acc[1] += pk * ry + vis * vy;
                    acc[2] += s.mass * f * (vx * rx + vy * ry);
                }
            }
        }
        out[a] = acc;
    }
    pairs
}

pub fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("naive");
    for nx in [40usize, 160] {
        let s = state(nx);
        let mut out = vec![[0.0; 3]; s.n_fluid];
        let pairs = naive(&s, &mut out);
        eprintln!(
            "naive nx = {nx}: {} fluid particles, {pairs} pairs",
            s.n_fluid
        );
        g.throughput(Throughput::Elements(pairs));
        g.bench_with_input(BenchmarkId::new("fused_gather", nx), &nx, |b, _| {
            b.iter(|| naive(&s, &mut out))
        });
    }
    g.finish();
}
