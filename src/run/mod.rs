//! One simulation of one variant on one problem: the case and the variant are resolved into
//! numbers (sound speed, step rule, walls; `setup`), the pair loop is picked, the driver runs
//! it and the result is scored against the case's reference (`result`).

mod request;
mod result;
mod setup;
mod warm;

use std::time::Instant;

use crate::driver::{self, Mode};
use crate::error::Result;
use crate::problem::{self, Case};
use crate::variant::Variant;

pub use request::{step_cap, RunOptions, RunRequest, MAX_STEPS, MAX_THREADS, MAX_WORK};
pub(crate) use result::reference_dense;
pub use result::{Level, Profiles, RunResult, Status, StepReport, VariantKey};
pub use setup::{executor, initial_balance, sound_speed2, wall_ramp, InitialBalance, ResolvedRun};
pub use warm::WarmState;

/// Checks the request and resolves the case (reference included), then runs it: directly,
/// or up its grid sequence ([`ladder`]).
pub fn run(req: &RunRequest, observer: &mut dyn driver::Observer) -> Result<RunResult> {
    let case = problem::case(req.problem, req.nx, req.options.reynolds)?;
    let levels = ladder(&case, &req.options);
    let Some((&last, below)) = levels.split_last() else {
        return run_case(&case, &req.variant, &req.options, observer);
    };
    let mut state = None;
    let mut climbed = Vec::new();
    for &nx in below {
        let lower = problem::case(req.problem, nx, req.options.reynolds)?;
        let options = RunOptions {
            warm: state.take(),
            ..req.options.clone()
        };
        let r = run_case(&lower, &req.variant, &options, &mut |_| {})?;
        climbed.push(Level::of(&r));
        match r.end_state {
            Some(s) => state = Some(std::sync::Arc::new(s)),
            // A level that did not reach a steady state gives nothing to start from.
            None => break,
        }
    }
    let options = RunOptions {
        warm: state,
        ..req.options.clone()
    };
    let case = problem::case(req.problem, last, req.options.reynolds)?;
    let mut r = run_case(&case, &req.variant, &options, observer)?;
    r.wall_seconds += climbed.iter().map(|l| l.wall_seconds).sum::<f64>();
    r.sequence = climbed;
    Ok(r)
}

/// A run warm-started from the same run at the coarser `from`, itself run from rest: one
/// rung of a grid sequence, for the comparison of warm and cold starts.
pub fn run_warm_from(
    req: &RunRequest,
    from: usize,
    observer: &mut dyn driver::Observer,
) -> Result<RunResult> {
    let lower = problem::case(req.problem, from, req.options.reynolds)?;
    let cold = RunOptions {
        cold: true,
        ..req.options.clone()
    };
    let first = run_case(&lower, &req.variant, &cold, &mut |_| {})?;
    let Some(state) = first.end_state.clone() else {
        return Err(crate::error::Error::InvalidValue {
            key: "warm start".into(),
            value: format!("nx = {from}"),
            reason: format!(
                "the run at nx = {from} ended {}: nothing to start from",
                first.status.label()
            ),
        });
    };
    let options = RunOptions {
        warm: Some(std::sync::Arc::new(state)),
        ..req.options.clone()
    };
    let case = problem::case(req.problem, req.nx, req.options.reynolds)?;
    let mut r = run_case(&case, &req.variant, &options, observer)?;
    r.wall_seconds += first.wall_seconds;
    r.sequence = vec![Level::of(&first)];
    Ok(r)
}

/// The levels a run climbs when its case is sequenced and the run is not asked otherwise
/// (a fixed end, a warm start, `--cold`): every nx/2ᵏ down to [`problem::LADDER_BASE`]
/// while each is an exact half of the next, each level starting from the end state of the
/// one below; empty for a run done directly. The spin-up is paid at the coarsest level,
/// where a step costs 1/8 of the next level's per unit time.
pub fn ladder(case: &Case, options: &RunOptions) -> Vec<usize> {
    let direct = !case.sequenced
        || options.cold
        || options.warm.is_some()
        || options.t_end.is_some()
        || options.dt.is_some();
    let mut levels = vec![case.nx];
    while !direct {
        let n = levels[0];
        if n % 2 != 0 || n / 2 < problem::LADDER_BASE {
            break;
        }
        levels.insert(0, n / 2);
    }
    if levels.len() == 1 {
        levels.clear();
    }
    levels
}

/// Probe points: the scored points on both centrelines, then 129 dense points per line.
pub(crate) fn probes(case: &Case) -> (Vec<[f64; 2]>, Vec<bool>, usize) {
    let (l, hi) = (case.length, case.geometry.hi());
    let lines = &case.reference.lines;
    let mut pts: Vec<[f64; 2]> = lines.u.iter().map(|p| [0.5 * hi[0], p.s * l]).collect();
    pts.extend(lines.v.iter().map(|p| [p.s * hi[0], 0.5 * l]));
    let mut scored: Vec<bool> = lines.u.iter().chain(&lines.v).map(|p| p.in_norm).collect();
    let n = pts.len();
    for k in 0..=128 {
        pts.push([0.5 * hi[0], k as f64 / 128.0 * l]);
    }
    for k in 0..=128 {
        pts.push([k as f64 / 128.0 * hi[0], 0.5 * l]);
    }
    scored.resize(pts.len(), false);
    (pts, scored, n)
}

/// Runs a case. Validation errors come before any work.
pub fn run_case(
    case: &Case,
    v: &Variant,
    options: &RunOptions,
    observer: &mut dyn driver::Observer,
) -> Result<RunResult> {
    let resolved = ResolvedRun::new(case, v, options)?;
    let mut ex = resolved.executor(case, v, options);
    resolved.check_cost(case, options, ex.fluid.len())?;
    let t0 = Instant::now();
    let (pts, scored, n_lines) = probes(case);
    let mode = match options.t_end {
        Some(t) => Mode::Until(t * case.time_unit),
        None => Mode::Case,
    };
    let probes = driver::Probes {
        points: &pts,
        scored: &scored,
        lines: n_lines,
    };
    let driven = driver::drive(&mut ex, case, &mode, probes, observer);
    observer.step(&ex, true);
    let wall_seconds = t0.elapsed().as_secs_f64();
    Ok(result::result(
        case,
        v,
        options,
        &ex,
        driven,
        n_lines,
        wall_seconds,
    ))
}
