//! `stability`: the stress maps.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::{Context, Result};
use clap::Args;

use super::{progress_bar, Stdout};
use crate::study::stability::{run_task, tasks, Limit, Row, FULL, QUICK};

#[derive(Args, Debug, Clone)]
pub struct StabilityArgs {
    /// The small plan (minutes).
    #[arg(long)]
    pub quick: bool,
    /// Report folder (default: reports).
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Write into an existing folder that sphbench did not create.
    #[arg(long)]
    pub force: bool,
    /// Concurrent tasks (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

pub fn run(a: StabilityArgs) -> Result<()> {
    crate::output::claim_dir(&a.out, a.force)
        .with_context(|| format!("output folder {}", a.out.display()))?;
    let plan = if a.quick { &QUICK } else { &FULL };
    let all = tasks(plan);
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let jobs = a.jobs.unwrap_or(cores);
    anyhow::ensure!(
        (1..=256).contains(&jobs),
        "invalid value for jobs: {jobs} (allowed: 1..=256)"
    );
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<(Vec<Row>, Option<Limit>)>>> =
        Mutex::new((0..all.len()).map(|_| None).collect());
    let first_error: Mutex<Option<crate::Error>> = Mutex::new(None);
    let pb = progress_bar("stability".into());
    pb.set_length(all.len() as u64);
    std::thread::scope(|s| {
        for _ in 0..jobs.min(all.len().max(1)) {
            s.spawn(|| {
                let Ok(pool) = rayon::ThreadPoolBuilder::new()
                    .num_threads((cores / jobs).max(1))
                    .build()
                else {
                    return;
                };
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(t) = all.get(k) else { return };
                    match pool.install(|| run_task(t)) {
                        Ok(r) => {
                            if let Ok(mut g) = results.lock() {
                                g[k] = Some(r);
                            }
                        }
                        Err(e) => {
                            if let Ok(mut g) = first_error.lock() {
                                g.get_or_insert(e);
                            }
                            return;
                        }
                    }
                    pb.set_position(done.fetch_add(1, Ordering::SeqCst) as u64 + 1);
                }
            });
        }
    });
    pb.finish_and_clear();
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e).context("running the stability study");
    }
    let (mut rows, mut lims) = (Vec::new(), Vec::new());
    for (r, l) in results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
    {
        rows.extend(r);
        lims.extend(l);
    }
    let command = format!(
        "cargo run --release -- stability{}",
        if a.quick { " --quick" } else { "" }
    );
    let name = if a.quick { "quick" } else { "full" };
    crate::report::stability_md::write(
        &a.out,
        &rows,
        &lims,
        name,
        &command,
        &crate::output::environment(),
    )
    .with_context(|| format!("writing the report in {}", a.out.display()))?;
    Stdout.line(&format!(
        "{} runs; report written to {}",
        rows.len(),
        a.out.join("stability.md").display()
    ))
}
