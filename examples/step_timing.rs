//! Times one rate evaluation and one full step of a variant at nx = 160, after 20 warm-up
//! steps, inside a rayon pool of `RAYON_NUM_THREADS` threads (as `sphbench run` steps), and
//! prints a hash of the rates, so that two builds can be timed side by side, alternating, and
//! shown to compute the same bits:
//!
//!     cargo run --release --example step_timing -- [variant] [scene] [evaluations]
//!     RAYON_NUM_THREADS=1 target/release/examples/step_timing paper-adami stokes-mms 400
//!
//! Each figure is the median (and the minimum) of 5 batches of evaluations/5 calls. The
//! criterion bench (`cargo bench --bench step`) is the tracked measurement; this is the quick
//! one for comparing builds.

use std::time::Instant;

use sphbench::executor::Executor;
use sphbench::problem;
use sphbench::run::executor;

/// Median and minimum per call, in ms, of 5 batches of `reps / 5` calls of `f`.
fn time(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let batch = (reps / 5).max(1);
    let mut ts: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            (0..batch).for_each(|_| f());
            t.elapsed().as_secs_f64() / batch as f64 * 1e3
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    (ts[2], ts[0])
}

/// FNV-1a over the bits of every rate.
fn rates_hash(ex: &Executor) -> u64 {
    let bits = ex.fluid.rate.iter().flatten().map(|v| v.to_bits());
    bits.fold(0xcbf29ce484222325, |h, b| {
        (h ^ b).wrapping_mul(0x100000001b3)
    })
}

fn main() -> anyhow::Result<()> {
    std::env::set_var(
        "SPHBENCH_VARIANTS",
        concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
    );
    let args: Vec<String> = std::env::args().collect();
    let variant = args.get(1).map_or("paper-adami", |s| s.as_str());
    let scene = args.get(2).map_or("stokes-mms", |s| s.as_str());
    let reps: usize = args.get(3).map_or(Ok(400), |s| s.parse())?;
    let v = sphbench::variant::load(variant)?;
    let case = problem::case(problem::lookup(scene)?, 160, None)?;
    let pool = rayon::ThreadPoolBuilder::new().build()?;
    pool.install(|| -> anyhow::Result<()> {
        let mut ex = executor(&case, &v, &Default::default())?;
        for _ in 0..20 {
            ex.advance()?;
        }
        let rates = time(reps, || ex.compute_rates());
        let hash = rates_hash(&ex);
        let mut failure = None;
        let step = time(reps, || {
            if let Err(e) = ex.advance() {
                failure.get_or_insert(e);
            }
        });
        if let Some(e) = failure {
            anyhow::bail!("{variant} on {scene} failed while timed: {e}");
        }
        let threads = rayon::current_num_threads();
        println!("{variant} on {scene}, nx 160, {threads} thread(s), {reps} calls each");
        println!(
            "rates ms: median {:.3} min {:.3}  hash {hash:016x}",
            rates.0, rates.1
        );
        println!("step ms: median {:.3} min {:.3}", step.0, step.1);
        Ok(())
    })
}
