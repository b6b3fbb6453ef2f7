//! `convergence`, `report` and `merge`: the study over the result store.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;

use super::{progress_bar, Stdout};
use crate::output::claim_dir;
use crate::study::convergence::{
    execute, resolve_with, reusable, shard, stored_or_missing, Execution,
};
use crate::study::matrix::plan;

use super::study_args::{check_plan, plan_of, write_plan, PLAN_FILE};
pub use super::study_args::{PlanArgs, StudyArgs};
use crate::study::stability_store;
use crate::study::store::{self, Record, Store, Stored};
use std::collections::BTreeMap;

fn render(
    p: &PlanArgs,
    command: &str,
    dir: &Path,
    records: &[Record],
    missing: &[String],
    revision: &str,
) -> Result<()> {
    let mut records = records.to_vec();
    let followups = crate::study::followups::plan(p.size(), &records);
    crate::study::analysis::verdicts::mark_drifting(&mut records);
    crate::study::analysis::verdicts::mark_pending(&mut records, &followups);
    let long_time = crate::study::analysis::verdicts::long_time(&records);
    let sequences = crate::study::analysis::verdicts::sequences(&records);
    let cost = crate::study::analysis::cost::levels(&records);
    let growth = (
        "recommended",
        crate::study::analysis::cost::growth(&records, "recommended"),
    );
    let peers = crate::study::peers::load(&crate::study::peers::default_dir())
        .context("reading the peers' measured points")?;
    let ctx = crate::report::convergence_md::Context {
        command,
        revision,
        missing,
        environment: crate::output::environment(),
        peers: &peers,
        long_time: &long_time,
        sequences: &sequences,
        cost: &cost,
        cost_growth: &growth,
        pace_spread: crate::study::analysis::cost::pace_spread(&records),
    };
    crate::output::publish(dir, |stage| {
        crate::report::convergence_md::write(
            stage,
            &records,
            &p.size().family_bases(),
            p.size().scored,
            &ctx,
        )
    })
    .with_context(|| format!("writing the report in {}", dir.display()))?;
    Ok(())
}

/// Runs what the store lacks, then renders the report (unless sharded).
pub fn convergence(a: StudyArgs) -> Result<()> {
    let dir = a.plan.dir();
    // Checked before the output folder is claimed: bad input leaves nothing behind.
    let (cores, jobs) = super::cores_and_jobs(a.exec.jobs)?;
    if let Some(n) = a.emit_slurm {
        anyhow::ensure!(
            (1..=10_000).contains(&n),
            "invalid value for emit-slurm: {n} (allowed: 1..=10000 shards)"
        );
    }
    check_plan(&dir, a.plan.quick, false)?;
    claim_dir(&dir, a.plan.force).with_context(|| format!("output folder {}", dir.display()))?;
    if let Some(n) = a.emit_slurm {
        return super::slurm::emit(&a, &dir, n);
    }
    let st = store::in_folder(&dir);
    st.check_folder()
        .map_err(|m| anyhow::anyhow!("{}: {m}", st.dir.display()))?;
    write_plan(&dir, PLAN_FILE, a.plan.quick)?;
    let revision = store::revision();
    let earlier = st.equivalent(&revision);
    let all = resolve_with(&plan(a.plan.size()), &revision, &earlier)
        .context("resolving the study plan")?;
    let runs = shard(&all, a.exec.shard);
    st.sweep();
    let holding = reusable(&runs, &st);
    let reused = if a.exec.fresh { 0 } else { holding.held };
    for why in holding.rejected.iter().take(5) {
        super::warn(&format!("rejected, to be rerun: {why}"));
    }
    Stdout.line(&format!(
        "{} distinct runs planned; {reused} reused from {}, {} to run{}",
        holding.distinct,
        st.dir.display(),
        holding.distinct - reused,
        if holding.rejected.is_empty() {
            String::new()
        } else {
            format!(
                " ({} stored files rejected: not the planned run's record)",
                holding.rejected.len()
            )
        }
    ))?;
    super::on_interrupt(st.dir.clone(), a.command());
    let how = Execution {
        plan_order: false,
        jobs,
        threads: cores,
        fresh: a.exec.fresh,
        shard: a.exec.shard,
    };
    let pb = progress_bar("convergence".into());
    let done = |k: usize, n: usize, r: &Record| super::run_done(&pb, k, n, r);
    let mut records = execute(&runs, &st, how, &revision, &done).context("running the study")?;
    if a.exec.shard.is_some() {
        pb.finish_and_clear();
        return Stdout.line(&format!(
            "{} runs of this shard ({reused} reused) stored in {}; `sphbench merge` combines the shards and runs the follow-ups (long-time checks, finer levels) that the whole matrix plans",
            records.len(),
            st.dir.display()
        ));
    }
    records.extend(follow_ups(
        a.plan.size(),
        &records,
        &st,
        how,
        &revision,
        &done,
    )?);
    pb.finish_and_clear();
    render(&a.plan, &a.command(), &dir, &records, &[], &revision)?;
    Stdout.line(&format!(
        "{} runs ({reused} reused, {} run now); report written to {}",
        records.len(),
        holding.distinct - reused,
        dir.join("convergence.md").display()
    ))
}

/// The follow-ups (long-time checks, finer levels), planned from the matrix's `records`
/// and run after it: their records, reused or run now.
fn follow_ups(
    size: &crate::study::matrix::Size,
    records: &[Record],
    st: &Store,
    how: Execution,
    revision: &str,
    done: &(dyn Fn(usize, usize, &Record) + Sync),
) -> Result<Vec<Record>> {
    let next = crate::study::followups::plan(size, records);
    let next = resolve_with(&next, revision, &st.equivalent(revision))
        .context("resolving the follow-ups")?;
    let next = shard(&next, None);
    if next.is_empty() {
        return Ok(Vec::new());
    }
    let h = reusable(&next, st);
    let held = if how.fresh { 0 } else { h.held };
    Stdout.line(&format!(
        "{} follow-up runs (long-time check, finer levels); {held} reused, {} to run",
        h.distinct,
        h.distinct - held
    ))?;
    execute(&next, st, how, revision, done).context("running the follow-ups")
}

/// Re-renders the report from the store alone (with the plan the folder recorded).
pub fn report(mut a: PlanArgs) -> Result<()> {
    a.quick = plan_of(&[a.dir()], PLAN_FILE, a.quick)?;
    let dir = a.dir();
    claim_dir(&dir, a.force).with_context(|| format!("output folder {}", dir.display()))?;
    let revision = store::revision();
    let st = store::in_folder(&dir);
    let all = resolve_with(&plan(a.size()), &revision, &st.equivalent(&revision))
        .context("resolving the study plan")?;
    let (mut records, mut missing) = stored_or_missing(&shard(&all, None), &st);
    let next = crate::study::followups::plan(a.size(), &records);
    let next = resolve_with(&next, &revision, &st.equivalent(&revision))
        .context("resolving the follow-ups")?;
    let (more, lacking) = stored_or_missing(&shard(&next, None), &st);
    (records, missing) = ([records, more].concat(), [missing, lacking].concat());
    let command = format!("cargo run --release -- convergence{}", a.flags());
    render(&a, &command, &dir, &records, &missing, &revision)?;
    let missing = missing.len();
    Stdout.line(&format!(
        "{} records rendered ({missing} planned runs not in the store) to {}",
        records.len(),
        dir.join("convergence.md").display()
    ))
}

#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// Output folders of shards (of the convergence study, the stability study or both).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    #[command(flatten)]
    pub plan: PlanArgs,
}

/// The valid records of the stores `of` finds in `dirs`, by key. Every input is read and
/// checked before anything is written; a record that fails its checks is left out (and
/// named), and two different records under one key stop the merge.
fn incoming<R: Stored>(
    dirs: &[PathBuf],
    of: fn(&Path) -> Store<R>,
) -> Result<BTreeMap<String, (R, PathBuf)>> {
    let mut out: BTreeMap<String, (R, PathBuf)> = BTreeMap::new();
    for d in dirs {
        let from = of(d);
        let (records, rejected) = from.all();
        for (path, why) in &rejected {
            super::warn(&format!("left out {}: {why}", path.display()));
        }
        for r in records {
            if let Some((other, at)) = out.get(r.key()) {
                anyhow::ensure!(
                    other.same_result(&r),
                    "two different records under key {}: in {} and in {}; nothing was changed",
                    r.key(),
                    at.display(),
                    d.display()
                );
                continue;
            }
            out.insert(r.key().to_string(), (r, d.clone()));
        }
    }
    Ok(out)
}

/// The records of `incoming` that `target` lacks; a different record under a key held
/// there is an error (found before anything is written).
fn new_records<'a, R: Stored>(
    target: &Store<R>,
    incoming: &'a BTreeMap<String, (R, PathBuf)>,
) -> Result<Vec<(&'a R, &'a PathBuf)>> {
    target
        .check_folder()
        .map_err(|m| anyhow::anyhow!("{}: {m}", target.dir.display()))?;
    let mut new = Vec::new();
    for (r, from) in incoming.values() {
        match target.read(r.key()) {
            Ok(held) if held.same_result(r) => {}
            Ok(_) => anyhow::bail!(
                "{} already holds a different record under key {} (from {}): merge into a fresh folder",
                target.dir.display(),
                r.key(),
                from.display()
            ),
            Err(_) => new.push((r, from)),
        }
    }
    Ok(new)
}

fn put_all<R: Stored>(target: &Store<R>, new: &[(&R, &PathBuf)]) -> Result<()> {
    for (r, from) in new {
        target
            .put(r)
            .with_context(|| format!("merging {}", from.display()))?;
    }
    Ok(())
}

/// Copies the valid records of several shard folders into one and renders the reports
/// there: convergence.md when they hold convergence records, stability.md when they hold
/// a whole stability plan.
pub fn merge(mut a: MergeArgs) -> Result<()> {
    for d in &a.dirs {
        anyhow::ensure!(
            store::in_folder(d).dir.is_dir() || stability_store::in_folder(d).dir.is_dir(),
            "{} holds no result store (no store or stability-store folder): not a study output",
            d.display()
        );
    }
    let has = |of: fn(&Path) -> PathBuf| a.dirs.iter().any(|d| of(d).is_dir());
    let convergence = has(|d| store::in_folder(d).dir);
    let stability = has(|d| stability_store::in_folder(d).dir);
    // The shards say which plan they ran, so `merge` without --quick renders that plan;
    // each study's plan is its own (a folder may hold the full convergence study and the
    // quick stability plan).
    let stab_quick = plan_of(&a.dirs, super::stability::PLAN_FILE, a.plan.quick)?;
    a.plan.quick = if convergence {
        plan_of(&a.dirs, PLAN_FILE, a.plan.quick)?
    } else {
        stab_quick
    };
    let conv_in = incoming(&a.dirs, store::in_folder)?;
    let stab_in = incoming(&a.dirs, stability_store::in_folder)?;
    let dir = a.plan.dir_for(if convergence {
        "convergence"
    } else {
        "stability"
    });
    if convergence {
        check_plan(&dir, a.plan.quick, a.plan.force)?;
    }
    let (conv_to, stab_to) = (store::in_folder(&dir), stability_store::in_folder(&dir));
    let (conv_new, stab_new) = (
        new_records(&conv_to, &conv_in)?,
        new_records(&stab_to, &stab_in)?,
    );
    claim_dir(&dir, a.plan.force).with_context(|| format!("output folder {}", dir.display()))?;
    if stability {
        put_all(&stab_to, &stab_new)?;
        Stdout.line(&format!(
            "{} stability records merged into {}",
            stab_new.len(),
            stab_to.dir.display()
        ))?;
        write_plan(&dir, super::stability::PLAN_FILE, stab_quick)?;
        match super::stability::stored_plan(&stab_to, stab_quick) {
            Ok(records) => super::stability::render(&dir, stab_quick, &records)?,
            Err(lacking) => super::warn(&format!(
                "stability.md not written: {lacking} tasks of the plan are in no shard yet"
            )),
        }
    }
    if !convergence {
        return Ok(());
    }
    put_all(&conv_to, &conv_new)?;
    Stdout.line(&format!(
        "{} records merged into {}",
        conv_new.len(),
        conv_to.dir.display()
    ))?;
    write_plan(&dir, PLAN_FILE, a.plan.quick)?;
    run_follow_ups(&a.plan, &dir)?;
    report(a.plan)
}

/// After a merge: the follow-ups that the merged matrix plans, which no shard could plan
/// from its part alone, so that the merged folder ends as the unsharded study does. With
/// part of the matrix still missing, nothing runs (the report marks what is pending).
fn run_follow_ups(p: &PlanArgs, dir: &Path) -> Result<()> {
    let revision = store::revision();
    let st = store::in_folder(dir);
    let all = resolve_with(&plan(p.size()), &revision, &st.equivalent(&revision))
        .context("resolving the study plan")?;
    let (records, missing) = stored_or_missing(&shard(&all, None), &st);
    if !missing.is_empty() {
        super::warn(&format!(
            "{} planned runs are in no shard yet: the follow-ups wait for them",
            missing.len()
        ));
        return Ok(());
    }
    let (cores, jobs) = super::cores_and_jobs(None)?;
    let how = Execution {
        plan_order: false,
        jobs,
        threads: cores,
        fresh: false,
        shard: None,
    };
    let pb = progress_bar("follow-ups".into());
    let done = |k: usize, n: usize, r: &Record| super::run_done(&pb, k, n, r);
    follow_ups(p.size(), &records, &st, how, &revision, &done)?;
    pb.finish_and_clear();
    Ok(())
}
