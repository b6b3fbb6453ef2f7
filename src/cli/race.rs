//! `race`: the cheapest configuration reaching the peer's accuracy, on 1 and 2 threads, on
//! each problem the race has a peer for.

use anyhow::{Context, Result};
use clap::Args;

use super::{progress_bar, Stdout};
use crate::study::race::{
    choose, finalists, long_check, peer_target, retime, run_config, scenes, Entry, Target, FULL,
    QUICK, TIMINGS,
};

#[derive(Args, Debug, Clone)]
pub struct RaceArgs {
    #[command(flatten)]
    pub plan: super::study_args::PlanArgs,
    /// Target u error, RMS in units of U (default: the race peer's, from reference_data/peers/).
    #[arg(long, allow_hyphen_values = true)]
    pub target_u: Option<f64>,
    /// Target v error, RMS in units of U (default: the race peer's).
    #[arg(long, allow_hyphen_values = true)]
    pub target_v: Option<f64>,
    /// Target taylor-green L2 at t = 2, in units of max|v_exact| (default: the race peer's).
    #[arg(long, allow_hyphen_values = true)]
    pub target_l2: Option<f64>,
}

/// A row's wall time and command for the progress lines.
fn timed(e: &Entry) -> String {
    format!("{:>7.1} s  {}", e.result.wall_seconds, e.command())
}

/// Times the finalists on `threads` threads until each has [`TIMINGS`] timings, one run of
/// each in turn, so that a slow spell of the machine falls on all of them alike.
fn retime_finalists(
    entries: &mut [Entry],
    scene: &str,
    threads: usize,
    target: Target,
    pb: &indicatif::ProgressBar,
) -> Result<()> {
    let fin = finalists(entries, scene, threads);
    pb.inc_length(((TIMINGS - 1) * fin.len()) as u64);
    for _ in 1..TIMINGS {
        for &i in &fin {
            let e = &mut entries[i];
            pb.set_message(format!(
                "timing again: {} nx={} threads={threads}",
                e.config.spec, e.config.nx
            ));
            retime(e, target).with_context(|| {
                format!("timing {} at nx = {} again", e.config.spec, e.config.nx)
            })?;
            pb.inc(1);
        }
    }
    for &i in &fin {
        let e = &entries[i];
        let all: Vec<String> = e.timings.iter().map(|t| format!("{t:.1}")).collect();
        super::say(
            pb,
            format!("{}  (median of {} s)", timed(e), all.join(", ")),
        );
    }
    Ok(())
}

pub fn run(a: RaceArgs) -> Result<()> {
    let dir = a.plan.dir_for("race");
    let peers = crate::study::peers::load(&crate::study::peers::default_dir())
        .context("reading the peers' measured points")?;
    // A target given on the command line stands; the others are the stored peers' errors.
    let stored = peer_target(&peers);
    let target = |key: &str, given: Option<f64>, of: fn(&Target) -> f64| -> Result<f64> {
        let x = match (given, &stored) {
            (Some(x), _) => x,
            (None, Ok(t)) => of(t),
            (None, Err(m)) => anyhow::bail!("the race's target {key}: {m}"),
        };
        anyhow::ensure!(
            x.is_finite() && x > 0.0 && x < 1.0,
            "invalid value for {key}: {} (allowed: (0, 1), in units of the velocity scale)",
            crate::error::short(x)
        );
        Ok(x)
    };
    let target = Target {
        u: target("target-u", a.target_u, |t| t.u)?,
        v: target("target-v", a.target_v, |t| t.v)?,
        l2: target("target-l2", a.target_l2, |t| t.l2)?,
    };
    crate::output::claim_dir(&dir, a.plan.force)
        .with_context(|| format!("output folder {}", dir.display()))?;
    let configs = if a.plan.quick { QUICK } else { FULL };
    let pb = progress_bar("race".into());
    pb.set_length(2 * configs.len() as u64);
    let mut entries = Vec::new();
    // One at a time: the wall time is the result.
    for (scene, threads) in scenes(configs.iter().copied())
        .into_iter()
        .flat_map(|s| [(s, 1), (s, 2)])
    {
        for &c in configs.iter().filter(|c| c.scene == scene) {
            pb.set_message(format!("{scene} {} nx={} threads={threads}", c.spec, c.nx));
            let e = run_config(c, threads, target)
                .with_context(|| format!("running {} on {scene} at nx = {}", c.spec, c.nx))?;
            pb.inc(1);
            let verdict = if e.reached {
                "reached"
            } else {
                "short of the target"
            };
            super::say(&pb, format!("{}  ({verdict})", timed(&e)));
            entries.push(e);
        }
        retime_finalists(&mut entries, scene, threads, target, &pb)?;
    }
    choose(&mut entries, |e| {
        pb.set_message(format!("long-time check of {}", e.command()));
        let long = long_check(e)?;
        let verdict = match (long.passed, long.change) {
            (true, Some(c)) => format!("passed, change {:.3} % of U", 100.0 * c),
            (false, Some(c)) => format!("failed, change {:.3} % of U", 100.0 * c),
            (_, None) => format!("failed, the rerun ended {}", long.status.label()),
        };
        super::say(
            &pb,
            format!("to t = {:.0}: {}  ({verdict})", long.t_end, e.command()),
        );
        Ok(long)
    })
    .context("the long-time check of the race's fastest rows")?;
    pb.finish_and_clear();
    let command = format!("cargo run --release -- race{}", a.plan.flags());
    let ctx = crate::report::race_md::Context {
        target,
        peers: &peers,
        command: &command,
        environment: crate::output::environment(),
    };
    crate::output::publish(&dir, |stage| {
        crate::report::race_md::write(stage, &entries, &ctx)
    })
    .with_context(|| format!("writing the race report in {}", dir.display()))?;
    let chosen = entries.iter().filter(|e| e.chosen).count();
    Stdout.line(&format!(
        "{} runs, {chosen} chosen; report written to {}",
        entries.len(),
        dir.join("race.md").display()
    ))
}
