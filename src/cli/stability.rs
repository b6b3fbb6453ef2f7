//! `stability`: the stress maps.

use std::path::PathBuf;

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
    // Checked before the output folder is claimed: bad input leaves nothing behind.
    let (cores, jobs) = super::cores_and_jobs(a.jobs)?;
    crate::output::claim_dir(&a.out, a.force)
        .with_context(|| format!("output folder {}", a.out.display()))?;
    let plan = if a.quick { &QUICK } else { &FULL };
    let all = tasks(plan);
    let pb = progress_bar("stability".into());
    pb.set_length(all.len() as u64);
    let work = |k: usize| run_task(&all[k]);
    // A line per finished task (a bisection or a list of points), with its last outcome.
    let done = |k: usize, n: usize, r: &(Vec<Row>, Option<Limit>)| {
        pb.set_position(k as u64);
        if let Some(last) = r.0.last() {
            let secs: f64 = r.0.iter().map(|x| x.wall_seconds).sum();
            super::say(
                &pb,
                format!(
                    "[{k}/{n}] {} {} {}: {} runs, last {} ({secs:.1} s)",
                    last.case,
                    last.variant,
                    last.axis,
                    r.0.len(),
                    last.outcome
                ),
            );
        }
    };
    let results = crate::study::pool::run_all(all.len(), jobs, cores, &work, &done)
        .context("running the stability study")?;
    pb.finish_and_clear();
    let (mut rows, mut lims) = (Vec::new(), Vec::new());
    for (r, l) in results {
        rows.extend(r);
        lims.extend(l);
    }
    let command = format!(
        "cargo run --release -- stability{}",
        if a.quick { " --quick" } else { "" }
    );
    let name = if a.quick { "quick" } else { "full" };
    let env = crate::output::environment();
    crate::output::publish(&a.out, |stage| {
        crate::report::stability_md::write(stage, &rows, &lims, name, &command, &env)
    })
    .with_context(|| format!("writing the report in {}", a.out.display()))?;
    Stdout.line(&format!(
        "{} runs; report written to {}",
        rows.len(),
        a.out.join("stability.md").display()
    ))
}
