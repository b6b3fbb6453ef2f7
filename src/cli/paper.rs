//! `paper`: the paper's cases as its authors ran them, over the convergence study's store.

use anyhow::{Context, Result};
use clap::Args;

use super::study_args::PlanArgs;
use super::{progress_bar, Stdout};
use crate::output::claim_dir;
use crate::report::paper_md::{self, Figure};
use crate::study::convergence::{
    execute, resolve_with, reusable, run_resolved, shard, stored_or_missing, Execution,
};
use crate::study::matrix as paper_plan;
use crate::study::paper;
use crate::study::store::{self, Record};

#[derive(Args, Debug, Clone)]
pub struct PaperArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Concurrent runs (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run everything again, ignoring stored records.
    #[arg(long, conflicts_with = "stored")]
    pub fresh: bool,
    /// Run nothing of the search: render from the records stored so far, listing the runs
    /// the store lacks (the figures' runs are still made).
    #[arg(long)]
    pub stored: bool,
}

/// Runs what the store lacks of the search, reruns the figures' runs, writes paper.md.
pub fn run(a: PaperArgs) -> Result<()> {
    let dir = a.plan.dir_for("paper");
    let (cores, jobs) = super::cores_and_jobs(a.jobs)?;
    claim_dir(&dir, a.plan.force).with_context(|| format!("output folder {}", dir.display()))?;
    let st = store::in_folder(&dir);
    st.check_folder()
        .map_err(|m| anyhow::anyhow!("{}: {m}", st.dir.display()))?;
    let revision = store::revision();
    let earlier = st.equivalent(&revision);
    st.sweep();
    super::on_interrupt(
        st.dir.clone(),
        format!("cargo run --release -- paper{}", a.plan.flags()),
    );
    let how = Execution {
        plan_order: true,
        jobs,
        threads: cores,
        fresh: a.fresh,
        shard: None,
    };
    let pb = progress_bar("paper".into());
    let done = |k: usize, n: usize, r: &Record| super::run_done(&pb, k, n, r);
    // Runs what the store lacks of a plan (nothing with --stored); its records and the
    // planned runs without one.
    let phase =
        |plan: Vec<paper_plan::Planned>, what: &str| -> Result<(Vec<Record>, Vec<String>, usize)> {
            let all = resolve_with(&plan, &revision, &earlier)
                .with_context(|| format!("resolving {what}"))?;
            let runs = shard(&all, None);
            let holding = reusable(&runs, &st);
            let reused = if a.fresh { 0 } else { holding.held };
            let left = if a.stored {
                0
            } else {
                holding.distinct - reused
            };
            super::say(
                &pb,
                format!(
                    "{what}: {} distinct runs; {reused} reused from {}, {left} to run",
                    holding.distinct,
                    st.dir.display()
                ),
            );
            if !a.stored {
                execute(&runs, &st, how, &revision, &done)
                    .with_context(|| format!("running {what}"))?;
            }
            let (records, missing) = stored_or_missing(&runs, &st);
            Ok((records, missing, reused))
        };
    let (first, lacking, reused1) = phase(
        paper::plan(a.plan.quick),
        "the open choices on stokes-mms and cavity-re1, and the departures",
    )?;
    let (second, lacking2, reused2) =
        phase(paper::plan_re100(a.plan.quick, &first), "the Re = 100 runs")?;
    pb.finish_and_clear();
    let (records, missing) = ([first, second].concat(), [lacking, lacking2].concat());
    let reused = reused1 + reused2;
    let open = paper::rows(&records, "open-choice");
    let departures = paper::rows(&records, "departure");
    let findings = paper::findings(&open, &departures);
    let planned = [
        paper::plan(a.plan.quick),
        paper::plan_re100(a.plan.quick, &records),
    ]
    .concat();
    let mut figures = Vec::new();
    for choice in paper::figure_choices(&open, &departures) {
        let p = planned
            .iter()
            .find(|p| p.scene == choice.case && p.spec == choice.spec && p.nx == choice.nx)
            .context("a figure's run is not in the plan")?;
        let resolved = resolve_with(std::slice::from_ref(p), &revision, &earlier)
            .context("resolving a figure's run")?;
        let r = resolved.first().context("a figure's run did not resolve")?;
        Stdout.line(&format!(
            "figure: {} {} nx={}",
            choice.case, choice.spec, choice.nx
        ))?;
        let (record, result) = run_resolved(r, &revision);
        figures.push(Figure {
            choice,
            record,
            result,
        });
    }
    let ctx = paper_md::Context {
        command: &format!("cargo run --release -- paper{}", a.plan.flags()),
        revision: &revision,
        environment: crate::output::environment(),
        quick: a.plan.quick,
        missing: &missing,
    };
    crate::output::publish(&dir, |stage| {
        paper_md::write(stage, &open, &departures, &findings, &figures, &ctx)
    })
    .with_context(|| format!("writing the report in {}", dir.display()))?;
    Stdout.line(&format!(
        "{} runs ({reused} reused); report written to {}",
        records.len(),
        dir.join("paper.md").display()
    ))
}
