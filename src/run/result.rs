//! What a run produces: its status, scores, profiles and fields, made from the driven run.

use serde::{Deserialize, Serialize};

use super::RunOptions;
use crate::driver::{Driven, Sample, Snapshot};
use crate::error::{Failure, SoftFailure};
use crate::executor::{Executor, StepRule, StepStats};
use crate::metrics::ProfileRow;
use crate::problem::{Case, Termination};
use crate::score::{self, Checkpoint, Errors};
use crate::variant::Variant;

/// How a run ended, in one word.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// The steady rule was met, and the particle state is steady too.
    Steady,
    /// The steady rule was met, but a monitored quantity of the particle state trends over
    /// the scored span (the reason names it): listed, never ranked.
    Drifting,
    /// The cap was reached first: listed, never ranked or quoted as a result.
    NotSteady,
    /// A fixed-time or transient run reached its end.
    Completed,
    /// A meaningless flow (a fluid at rest): listed with its reason, never ranked.
    Degenerate,
    /// A hard failure stopped it.
    #[default]
    Failed,
}

impl Status {
    pub fn label(self) -> &'static str {
        match self {
            Status::Steady => "steady",
            Status::Drifting => "drifting",
            Status::NotSteady => "not-steady",
            Status::Completed => "completed",
            Status::Degenerate => "degenerate",
            Status::Failed => "failed",
        }
    }

    /// Runs that finished as intended: the only ones ranked and quoted.
    pub fn counts(self) -> bool {
        matches!(self, Status::Steady | Status::Completed)
    }
}

/// The step sizes of a run and the rule's constants.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct StepReport {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub acoustic_steps: u64,
    pub viscous_steps: u64,
    pub force_steps: u64,
    pub cfl: f64,
    pub fourier: f64,
    pub force_cfl: f64,
    pub fixed: Option<f64>,
    /// The limit that set most steps: acoustic, viscous, force, or fixed.
    #[serde(default)]
    pub binding: String,
    /// "explicit" or "implicit" (`viscous_step`), the implicit step's θ, and its Krylov
    /// iterations: in all, per step, and at most in one step.
    #[serde(default)]
    pub viscous_step: String,
    #[serde(default)]
    pub viscous_theta: Option<f64>,
    #[serde(default)]
    pub viscous_iterations: u64,
    #[serde(default)]
    pub viscous_iterations_per_step: f64,
    #[serde(default)]
    pub viscous_max_iterations: u64,
}

/// Centreline profiles: at the scored points (with the reference) and densely (for figures).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Profiles {
    pub u_line: Vec<ProfileRow>,
    pub v_line: Vec<ProfileRow>,
    /// (s, value) at 129 points per line.
    pub u_dense: Vec<(f64, f64)>,
    pub v_dense: Vec<(f64, f64)>,
    /// The reference at the same 129 points (FD, or the exact field at the end).
    pub u_ref_dense: Vec<(f64, f64)>,
    pub v_ref_dense: Vec<(f64, f64)>,
    /// The secondary reference's tabulated points (Ghia's table), empty without one.
    pub u_marks: Vec<(f64, f64)>,
    pub v_marks: Vec<(f64, f64)>,
}

/// One level of a grid sequence below the run's own (`run::ladder`).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Level {
    pub nx: usize,
    pub steps: u64,
    pub simulated_time: f64,
    pub wall_seconds: f64,
    pub status: Status,
}

impl Level {
    pub fn of(r: &RunResult) -> Self {
        Level {
            nx: r.nx,
            steps: r.steps,
            simulated_time: r.simulated_time_scaled,
            wall_seconds: r.wall_seconds,
            status: r.status,
        }
    }
}

/// One resolved variant key of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VariantKey {
    pub key: String,
    pub value: String,
    /// "FILE line N", "default" or "override 'k=v'".
    pub from: String,
}

/// Everything a run produces (summary.json is this without the profiles and fields).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RunResult {
    pub scene: String,
    pub variant: String,
    /// The variant as resolved: every scheme key, its value and where it came from.
    #[serde(default)]
    pub variant_keys: Vec<VariantKey>,
    /// The variant files read, the named one first, then its bases.
    #[serde(default)]
    pub variant_files: Vec<String>,
    pub nx: usize,
    pub n_fluid: usize,
    pub n_wall: usize,
    pub h_over_dx: f64,
    pub h: f64,
    /// Mean step (seconds); the distribution is in `steps_report`.
    pub dt: f64,
    pub sound_speed: f64,
    pub c_over_u: f64,
    pub reynolds: f64,
    pub velocity_scale: f64,
    /// The time unit of `simulated_time_scaled`, in seconds (L/U or L²/ν).
    pub time_unit: f64,
    pub steps: u64,
    pub rebuilds: u64,
    pub simulated_time: f64,
    pub simulated_time_scaled: f64,
    pub wall_seconds: f64,
    pub status: Status,
    /// The failure, or why the flow is degenerate, or why it is not steady; empty otherwise.
    pub reason: String,
    pub failure: Option<Failure>,
    /// The soft failure that counts against the run: the first seen after the wall ramp
    /// (times in the time unit).
    pub soft_failure: Option<SoftFailure>,
    /// Every soft failure seen, with its first and last sample, the ramp included.
    pub soft_failures: Vec<SoftFailure>,
    /// The trends of the particle state over the scored span (steady runs).
    pub drift: Vec<crate::drift::Trend>,
    /// The coarser levels this run climbed before its own (grid sequencing), their wall time
    /// included in `wall_seconds`; empty for a run from rest.
    pub sequence: Vec<Level>,
    /// Finished as intended (steady or completed), not drifting, and no soft failure after
    /// the wall ramp: the only runs ranked, recommended or raced.
    pub clean: bool,
    /// max |ρ/ρ₀ − 1| over the scored span.
    pub scored_density_dev: Option<f64>,
    /// `stable`, or the name of the hard failure, or of the first soft failure.
    pub outcome: String,
    pub failure_step: Option<u64>,
    pub failure_time: Option<f64>,
    pub steady_residual: Option<f64>,
    pub steady_tol: Option<f64>,
    /// The change the steady rule could resolve at its last window: max(tol, 2 × the
    /// batch-means noise of the change), units of U.
    pub steady_resolution: Option<f64>,
    pub window: Option<[f64; 2]>,
    pub step_report: StepReport,
    pub reference: String,
    pub reference_label: String,
    pub errors: Errors,
    pub checkpoints: Vec<Checkpoint>,
    pub options: RunOptions,
    #[serde(skip_serializing, default)]
    pub profiles: Profiles,
    /// The diagnostics series (soft failures, disorder growth).
    #[serde(skip_serializing, default)]
    pub series: Vec<Sample>,
    /// The particles at the end of a run that reached a steady state (state.csv), for a
    /// warm start of a finer run.
    #[serde(skip)]
    pub end_state: Option<super::WarmState>,
    /// Particle fields at the scored times (transient) or at the end: t (time units) and
    /// (x/L, y/L, u/U, v/U, u_ref/U, v_ref/U) rows, refs NaN without an exact field.
    #[serde(skip)]
    pub fields: Vec<(f64, Vec<[f64; 6]>)>,
}

/// A snapshot as non-dimensional field rows with the exact field beside it.
fn field_rows(case: &Case, s: &Snapshot) -> (f64, Vec<[f64; 6]>) {
    let (l, u0) = (case.length, case.velocity_scale);
    let rows = (0..s.x.len())
        .map(|i| {
            let e = case
                .reference
                .exact
                .as_ref()
                .map_or([f64::NAN; 2], |ex| (ex.velocity)(s.x[i], s.y[i], s.t));
            [
                s.x[i] / l,
                s.y[i] / l,
                s.u[i] / u0,
                s.v[i] / u0,
                e[0] / u0,
                e[1] / u0,
            ]
        })
        .collect();
    (s.t / case.time_unit, rows)
}

pub(super) fn result(
    case: &Case,
    v: &Variant,
    options: &RunOptions,
    ex: &Executor,
    d: Driven,
    n_lines: usize,
    wall_seconds: f64,
) -> RunResult {
    let u0 = case.velocity_scale;
    let last = snapshot(ex, vec![]);
    let mut checkpoints: Vec<Checkpoint> = d
        .snapshots
        .iter()
        .map(|s| score::checkpoint(case, s, n_lines, &d.series))
        .collect();
    let mut fields: Vec<(f64, Vec<[f64; 6]>)> =
        d.snapshots.iter().map(|s| field_rows(case, s)).collect();
    let (mut errors, mut profiles) = (Errors::default(), Profiles::default());
    let failed = d
        .failure
        .as_ref()
        .is_some_and(|f| !matches!(f, Failure::StepCap { .. }));
    if let (Some(w), false) = (&d.window, failed) {
        if d.steady.is_some() {
            let (e, ul, vl) = score::steady(case, w, &last, n_lines);
            errors = e;
            let dense = |k0: usize, c: usize| -> Vec<(f64, f64)> {
                (0..=128)
                    .map(|k| (k as f64 / 128.0, w.mean[k0 + k][c] / u0))
                    .collect()
            };
            let (u_ref_dense, v_ref_dense) = reference_dense(case, ex.time);
            let marks =
                |l: &[crate::reference::ghia::RefPoint]| l.iter().map(|p| (p.s, p.value)).collect();
            let second = case.reference.secondary.as_ref();
            profiles = Profiles {
                u_line: ul,
                v_line: vl,
                u_dense: dense(n_lines, 0),
                v_dense: dense(n_lines + 129, 1),
                u_ref_dense,
                v_ref_dense,
                u_marks: second.map(|g| marks(&g.u)).unwrap_or_default(),
                v_marks: second.map(|g| marks(&g.v)).unwrap_or_default(),
            };
            if checkpoints.is_empty() || case.reference.exact.is_some() {
                fields.push(field_rows(case, &last));
            }
            if case.reference.exact.is_some() && !d.snapshots.is_empty() {
                // The steady state of a transient case, scored like its checkpoints.
                let mut s = last.clone();
                s.probes = w.mean.clone();
                checkpoints.push(score::checkpoint(case, &s, n_lines, &d.series));
            }
        }
    }
    if let (Some(c), Some(_)) = (checkpoints.last(), &case.reference.exact) {
        (errors.field_l2, errors.field_linf) = (Some(c.l2), Some(c.linf));
    }
    let tu = case.time_unit;
    let in_units = |f: &SoftFailure| SoftFailure {
        time: f.time / tu,
        last_time: f.last_time / tu,
        ..*f
    };
    // The soft failure that counts: the first seen after the wall ramp.
    let soft = d
        .counted
        .iter()
        .min_by(|a, b| a.time.total_cmp(&b.time))
        .map(in_units);
    let drift = match (&d.window, d.steady) {
        (Some(w), Some(true)) => {
            crate::drift::trends(&d.series, w.start, ex.time, tu, d.density_bound)
        }
        _ => Vec::new(),
    };
    let scored_density_dev = d.window.as_ref().and_then(|w| {
        d.series
            .iter()
            .filter(|s| s.t >= w.start)
            .map(|s| s.density_dev)
            .reduce(f64::max)
    });
    let (status, reason) = status(&d, &profiles, &drift, case);
    let outcome = match (&d.failure, &soft) {
        (Some(f), _) if !matches!(f, Failure::StepCap { .. }) => f.name().to_string(),
        (_, Some(s)) => s.kind.name().to_string(),
        _ => "stable".to_string(),
    };
    let (failure_step, failure_time) = match (&d.failure, &soft) {
        (Some(f), _) if !matches!(f, Failure::StepCap { .. }) => {
            let (s, t) = f.at();
            (Some(s), Some(t / tu))
        }
        (_, Some(s)) => (Some(s.step), Some(s.time)),
        _ => (None, None),
    };
    let clean = status.counts() && soft.is_none();
    let st = ex.stats;
    let r = ex.settings.step;
    let num_hdx = r.h / case.dx();
    let c = r.c;
    RunResult {
        scene: case.problem.to_string(),
        variant: v.name.clone(),
        variant_keys: v
            .settings
            .iter()
            .zip(v.origins.iter().chain(std::iter::repeat(&String::new())))
            .map(|((key, value), from)| VariantKey {
                key: key.clone(),
                value: value.clone(),
                from: from.clone(),
            })
            .collect(),
        variant_files: v.files.iter().map(|f| f.display().to_string()).collect(),
        nx: case.nx,
        n_fluid: ex.fluid.len(),
        n_wall: ex.physics.walls().len(),
        h_over_dx: num_hdx,
        h: r.h,
        dt: st.sum / ex.step.max(1) as f64,
        sound_speed: c,
        c_over_u: c / u0,
        reynolds: case.reynolds,
        velocity_scale: u0,
        time_unit: case.time_unit,
        steps: ex.step,
        rebuilds: ex.physics.rebuilds(),
        simulated_time: ex.time,
        simulated_time_scaled: ex.time / case.time_unit,
        wall_seconds,
        status,
        reason,
        failure: d.failure.clone(),
        soft_failure: soft,
        soft_failures: d.flags.iter().map(in_units).collect(),
        drift,
        clean,
        sequence: Vec::new(),
        scored_density_dev,
        outcome,
        failure_step,
        failure_time,
        steady_residual: d.residual,
        steady_tol: steady_tol(case),
        steady_resolution: d.resolution,
        window: d
            .window
            .as_ref()
            .map(|w| [w.start / case.time_unit, ex.time / case.time_unit]),
        step_report: step_report(&st, ex.step, &r, ex.settings.viscous),
        reference: case.reference.source.clone(),
        reference_label: case.reference.label.clone(),
        errors,
        checkpoints,
        options: options.clone(),
        profiles,
        end_state: (status == Status::Steady || status == Status::Drifting)
            .then(|| super::WarmState::of(&ex.fluid, case.problem, case.nx, case.dx())),
        series: d.series,
        fields,
    }
}

/// The reference on both centrelines at 129 points each (u by y, v by x), in units of the
/// velocity scale: the case's dense table, else its exact field at time `t`.
pub(crate) fn reference_dense(case: &Case, t: f64) -> (Vec<(f64, f64)>, Vec<(f64, f64)>) {
    let r = &case.reference;
    if let Some(d) = &r.dense {
        let pts =
            |l: &[crate::reference::ghia::RefPoint]| l.iter().map(|p| (p.s, p.value)).collect();
        return (pts(&d.u), pts(&d.v));
    }
    let Some(e) = &r.exact else {
        return (vec![], vec![]);
    };
    let (l, hi, u0) = (case.length, case.geometry.hi(), case.velocity_scale);
    let s = |k: usize| k as f64 / 128.0;
    let u = (0..=128)
        .map(|k| (s(k), (e.velocity)(0.5 * hi[0], s(k) * l, t)[0] / u0))
        .collect();
    let v = (0..=128)
        .map(|k| (s(k), (e.velocity)(s(k) * hi[0], 0.5 * l, t)[1] / u0))
        .collect();
    (u, v)
}

fn steady_tol(case: &Case) -> Option<f64> {
    match &case.termination {
        Termination::Steady(r) => Some(r.tol),
        Termination::Checkpoints { then, .. } => then.map(|r| r.tol),
    }
}

fn step_report(
    st: &StepStats,
    steps: u64,
    r: &StepRule,
    viscous: Option<crate::executor::ImplicitViscosity>,
) -> StepReport {
    let counts = [st.acoustic, st.viscous, st.force];
    let most = (0..3).max_by_key(|&k| (counts[k], 3 - k)).unwrap_or(0);
    StepReport {
        min: st.min,
        max: st.max,
        mean: st.sum / steps.max(1) as f64,
        acoustic_steps: st.acoustic,
        viscous_steps: st.viscous,
        force_steps: st.force,
        cfl: r.cfl,
        fourier: r.fourier,
        force_cfl: r.force,
        fixed: r.fixed,
        binding: match r.fixed {
            Some(_) => "fixed".into(),
            None => ["acoustic", "viscous", "force"][most].into(),
        },
        viscous_step: if viscous.is_some() {
            "implicit"
        } else {
            "explicit"
        }
        .into(),
        viscous_theta: viscous.map(|v| v.theta),
        viscous_iterations: st.viscous_iterations,
        viscous_iterations_per_step: st.viscous_iterations as f64 / steps.max(1) as f64,
        viscous_max_iterations: st.viscous_max_iterations,
    }
}

/// The status of a driven run and its reason.
fn status(
    d: &Driven,
    p: &Profiles,
    drift: &[crate::drift::Trend],
    case: &Case,
) -> (Status, String) {
    match &d.failure {
        Some(f @ Failure::StepCap { .. }) => return (Status::NotSteady, f.to_string()),
        Some(f) => return (Status::Failed, f.to_string()),
        None => {}
    }
    match d.steady {
        Some(false) => {
            let r = d.residual.unwrap_or(f64::NAN);
            (
                Status::NotSteady,
                format!("reached the time cap with a window change of {r:.4} U"),
            )
        }
        Some(true) => {
            if let Some(why) = score::degenerate(&p.u_line, &p.v_line) {
                return (Status::Degenerate, why);
            }
            match crate::drift::describe(drift, case.time_unit_name()) {
                Some(why) => (Status::Drifting, why),
                None => (Status::Steady, String::new()),
            }
        }
        None => (Status::Completed, String::new()),
    }
}

/// The particles now, as a snapshot.
fn snapshot(ex: &Executor, pts: Vec<[f64; 2]>) -> Snapshot {
    let f = &ex.fluid;
    Snapshot {
        t: ex.time,
        x: f.x.clone(),
        y: f.y.clone(),
        u: f.u.clone(),
        v: f.v.clone(),
        probes: pts,
    }
}
