//! `stability`: the stress maps, over the stability store (resumable and shardable).

use anyhow::{Context, Result};
use clap::Args;

use super::study_args::PlanArgs;
use super::{progress_bar, Stdout};
use crate::study::convergence::Execution;
use crate::study::stability::{tasks, FULL, QUICK};
use crate::study::stability_store::{self, TaskRecord};
use crate::study::store::Store;

#[derive(Args, Debug, Clone)]
pub struct StabilityArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    #[command(flatten)]
    pub exec: super::study_args::ExecArgs,
}

/// The file in an output folder that names the stability plan it holds.
pub const PLAN_FILE: &str = "stability-plan.txt";

pub fn run(a: StabilityArgs) -> Result<()> {
    // Checked before the output folder is claimed: bad input leaves nothing behind.
    let (cores, jobs) = super::cores_and_jobs(a.exec.jobs)?;
    let dir = a.plan.dir_for("stability");
    crate::output::claim_dir(&dir, a.plan.force)
        .with_context(|| format!("output folder {}", dir.display()))?;
    let st = stability_store::in_folder(&dir);
    st.check_folder()
        .map_err(|m| anyhow::anyhow!("{}: {m}", st.dir.display()))?;
    st.sweep();
    super::study_args::write_plan(&dir, PLAN_FILE, a.plan.quick)?;
    let revision = crate::study::store::revision();
    let all = tasks(if a.plan.quick { &QUICK } else { &FULL });
    let which = stability_store::shard(&all, a.exec.shard);
    super::on_interrupt(st.dir.clone(), a.exec.command("stability", &a.plan));
    let pb = progress_bar("stability".into());
    // A line per finished task (a bisection or a list of points), with its last outcome.
    let done = |k: usize, n: usize, r: &TaskRecord| {
        pb.set_length(n as u64);
        pb.set_position(k as u64);
        if let Some(last) = r.rows.last() {
            let secs: f64 = r.rows.iter().map(|x| x.wall_seconds).sum();
            super::say(
                &pb,
                format!(
                    "[{k}/{n}] {} {} {}: {} runs, last {} ({secs:.1} s)",
                    last.case,
                    last.variant,
                    last.axis,
                    r.rows.len(),
                    last.outcome
                ),
            );
        }
    };
    let how = Execution {
        plan_order: true,
        jobs,
        threads: cores,
        fresh: a.exec.fresh,
        shard: a.exec.shard,
    };
    let (records, reused) = stability_store::execute(&all, &which, &st, how, &revision, &done)
        .context("running the stability study")?;
    pb.finish_and_clear();
    if a.exec.shard.is_some() {
        return Stdout.line(&format!(
            "{} tasks of this shard ({reused} reused) stored in {}; combine the shards with `sphbench merge`",
            records.len(),
            st.dir.display()
        ));
    }
    render(&dir, a.plan.quick, &records)?;
    Stdout.line(&format!(
        "{} tasks ({reused} reused); report written to {}",
        records.len(),
        dir.join("stability.md").display()
    ))
}

/// Renders stability.md from the records of every task of the plan, in plan order.
pub fn render(dir: &std::path::Path, quick: bool, records: &[TaskRecord]) -> Result<()> {
    let (mut rows, mut lims) = (Vec::new(), Vec::new());
    for r in records {
        rows.extend(r.rows.iter().cloned());
        lims.extend(r.limit.clone());
    }
    let command = format!(
        "cargo run --release -- stability{}",
        if quick { " --quick" } else { "" }
    );
    let name = if quick { "quick" } else { "full" };
    let env = crate::output::environment();
    crate::output::publish(dir, |stage| {
        crate::report::stability_md::write(stage, &rows, &lims, name, &command, &env)
    })
    .with_context(|| format!("writing the report in {}", dir.display()))?;
    Ok(())
}

/// The stored records of a whole plan, or the number of tasks the store lacks.
pub fn stored_plan(
    st: &Store<TaskRecord>,
    quick: bool,
) -> std::result::Result<Vec<TaskRecord>, usize> {
    let revision = crate::study::store::revision();
    let all = tasks(if quick { &QUICK } else { &FULL });
    let found: Vec<TaskRecord> = all
        .iter()
        .filter_map(|t| stability_store::stored(st, t, &revision))
        .collect();
    if found.len() == all.len() {
        Ok(found)
    } else {
        Err(all.len() - found.len())
    }
}
