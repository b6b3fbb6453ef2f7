//! One simulation of one variant on one problem: the case and the variant are combined into
//! numbers (sound speed, step rule, walls), the pair loop is picked, the driver runs it and
//! the result is scored against the case's reference.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::driver::{self, Driven, Mode, Sample, Snapshot};
use crate::error::{Error, Failure, Result, SoftFailure};
use crate::executor::{Executor, Settings, StepRule, StepStats};
use crate::metrics::ProfileRow;
use crate::particles::Walls;
use crate::problem::{self, BodyForce, Case, Problem, Termination};
use crate::scheme::wall::LennardJones;
use crate::score::{self, Checkpoint, Errors};
use crate::solver::{Params, WallModel};
use crate::variant::{Variant, WallKind};

/// Settings of a run beyond the variant (issue 10's stress parameters among them).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RunOptions {
    /// Overrides the problem's Reynolds number.
    pub reynolds: Option<f64>,
    /// A fixed end time, in the case's time unit.
    pub t_end: Option<f64>,
    /// Random initial displacement of every fluid particle, uniform in [−ε, ε]Δx along each
    /// axis, from `seed`.
    pub perturbation: f64,
    pub seed: u64,
    /// A fixed step, in the case's time unit, overriding the step rule.
    pub dt: Option<f64>,
    /// The step cap (default [`MAX_STEPS`]).
    pub max_steps: Option<u64>,
}

/// No run takes more steps than this unless `--max-steps` says so: a run that would is
/// refused before it starts (Δt shrinks with ν, so an extreme Re would never end).
pub const MAX_STEPS: u64 = 20_000_000;

/// Nor more particle-steps than this (about a day on two cores at the measured
/// 1.6e6 particle-steps per second of `recommended`), unless `--max-steps` says so: at
/// nx = 1024 a million particles would otherwise be allowed twenty million steps.
pub const MAX_WORK: f64 = 1e11;

/// The step cap of a run of `particles` fluid particles: `--max-steps`, else the smaller of
/// [`MAX_STEPS`] and [`MAX_WORK`] per particle.
pub fn step_cap(options: &RunOptions, particles: usize) -> u64 {
    options
        .max_steps
        .unwrap_or_else(|| MAX_STEPS.min((MAX_WORK / particles.max(1) as f64) as u64))
}

/// How a run ended, in one word.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// The steady rule was met.
    Steady,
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

/// Everything a run produces (summary.json is this without the profiles and fields).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RunResult {
    pub scene: String,
    pub variant: String,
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
    pub soft_failure: Option<SoftFailure>,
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
    /// Particle fields at the scored times (transient) or at the end: t (time units) and
    /// (x/L, y/L, u/U, v/U, u_ref/U, v_ref/U) rows, refs NaN without an exact field.
    #[serde(skip)]
    pub fields: Vec<(f64, Vec<[f64; 6]>)>,
}

/// What to run.
#[derive(Clone)]
pub struct RunRequest {
    pub problem: &'static dyn Problem,
    pub variant: Variant,
    pub nx: usize,
    pub options: RunOptions,
}

impl RunRequest {
    /// A request by problem name (checked against the registry).
    pub fn new(problem: &str, variant: Variant, nx: usize) -> Result<Self> {
        Ok(Self {
            problem: problem::lookup(problem)?,
            variant,
            nx,
            options: RunOptions::default(),
        })
    }
}

/// Checks the request and resolves the case (reference included), then runs it.
pub fn run(req: &RunRequest, observer: &mut dyn driver::Observer) -> Result<RunResult> {
    let case = problem::case(req.problem, req.nx, req.options.reynolds)?;
    run_case(&case, &req.variant, &req.options, observer)
}

/// The numbers a variant gives a case at h/Δx: sound speed², the step rule.
pub struct Numbers {
    pub hdx: f64,
    pub h: f64,
    pub c2: f64,
    pub rule: StepRule,
}

/// c² by Morris' rule (paper eq. 4 with its missing squares restored, erratum 6):
/// c² = max(U₀²/δ, νU₀/(ℓδ), FL/δ), with ℓ = L, or ℓ = h for `sound_speed = "morris-local"`,
/// or (c/U)² U² when the variant fixes c/U. With ℓ = h the rule also bounds the viscous
/// stress μU/h next to the lid corners, where the Stokes pressure is singular (p ~ μU/r):
/// with ℓ = L at Re = 1 and δ = 0.01 the corner particle passes |ρ/ρ₀ − 1| = 0.1 within 240
/// steps at nx = 20 (measured).
pub fn sound_speed2(case: &Case, v: &Variant, hdx: f64) -> f64 {
    let u = case.velocity_scale;
    if let Some(m) = v.c_over_u {
        return (m * u).powi(2);
    }
    let ell = if v.local_sound_speed {
        hdx * case.dx()
    } else {
        case.length
    };
    let d = v.delta;
    (u * u / d)
        .max(case.nu * u / (ell * d))
        .max(case.force_max * case.length / d)
}

/// The numbers of a variant on a case: the step rule is Morris' (paper eq. 10 with the
/// square root restored, erratum 7) with the viscous limit fitted to the operator:
/// Fo = 0.125 Λ_Morris/Λ_op (`scheme::viscosity::lattice_rate`), so the Morris operator keeps
/// the paper's 0.125 and every other operator the same margin to its explicit limit.
pub fn numbers(case: &Case, v: &Variant, options: &RunOptions) -> Result<Numbers> {
    let hdx = v.h_over_dx.unwrap_or(case.default_h_over_dx);
    crate::variant::check_h_over_dx(v, hdx)?;
    let h = hdx * case.dx();
    let c2 = sound_speed2(case, v, hdx);
    let fourier = match v.fourier {
        Some(f) => f,
        None => {
            let (own, morris) = crate::dispatch::lattice_rates(v, hdx);
            0.125 * morris / own
        }
    };
    let rule = StepRule {
        cfl: v.cfl,
        fourier,
        force: v.force_cfl,
        fixed: options.dt.map(|d| d * case.time_unit),
        h,
        c: c2.sqrt(),
        nu: case.nu,
    };
    Ok(Numbers { hdx, h, c2, rule })
}

/// The wall particles of the variant's wall model for the case.
fn walls(case: &Case, v: &Variant, hdx: f64, p0: f64) -> (Walls, WallModel) {
    let g = &case.geometry;
    let prescribed = v.wall_continuity == crate::variant::WallContinuity::Prescribed;
    let lattice = |layers| g.walls_from(g.wall_lattice(layers), case.rho0, p0, prescribed);
    match &v.wall {
        WallKind::LennardJones(lj) => {
            let u2 = case.velocity_scale * case.velocity_scale;
            let model = LennardJones::new(lj.d_over_umax2 * u2, lj.r0_over_dx * g.dx, lj.n1, lj.n2);
            let w = g.walls_with_mass(g.wall_row(lj.spacing), case.rho0, lj.mass, p0, prescribed);
            (w, WallModel::LennardJones(model))
        }
        WallKind::Adami { .. } => (lattice(v.wall.layers(v.kernel, hdx)), WallModel::Adami),
        WallKind::MorrisFictitious { .. } => (
            lattice(v.wall.layers(v.kernel, hdx)),
            WallModel::MorrisGhost,
        ),
    }
}

/// SplitMix64: a small seeded generator for the initial perturbation.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The initial fluid: the lattice, displaced by the perturbation and by the case's initial
/// pressure (summation density) or with its density (continuity), with the case's velocity.
fn initial_fluid(
    case: &Case,
    v: &Variant,
    options: &RunOptions,
    c2: f64,
) -> crate::particles::Fluid {
    let mut f = case.geometry.fluid(case.rho0);
    if let Some(p0) = &case.initial_pressure {
        let (summation, _) = crate::dispatch::density_flags(v);
        for i in 0..f.len() {
            let (x, y) = (f.x[i], f.y[i]);
            if summation {
                let d = (p0.displacement)(x, y);
                f.x[i] += d[0] / c2;
                f.y[i] += d[1] / c2;
            } else {
                let p = v.eos.pressure(case.rho0, case.rho0, c2) + (p0.pressure)(x, y);
                f.rho[i] = v.eos.density(p, case.rho0, c2);
            }
        }
    }
    if options.perturbation > 0.0 {
        let (mut s, a) = (options.seed, options.perturbation * case.dx());
        for i in 0..f.len() {
            f.x[i] += a * (2.0 * splitmix(&mut s) - 1.0);
            f.y[i] += a * (2.0 * splitmix(&mut s) - 1.0);
        }
    }
    if let Some(v0) = &case.initial_velocity {
        for i in 0..f.len() {
            [f.u[i], f.v[i]] = v0(f.x[i], f.y[i]);
        }
    }
    f
}

/// The executor of a variant on a case, at t = 0.
pub fn executor(case: &Case, v: &Variant, options: &RunOptions) -> Result<Executor> {
    let num = numbers(case, v, options)?;
    let (h, c2) = (num.h, num.c2);
    let dt0 = num.rule.fixed.unwrap_or(
        (num.rule.cfl * h / (num.rule.c + case.velocity_scale))
            .min(num.rule.fourier * h * h / case.nu),
    );
    let params = Params {
        h,
        rho0: case.rho0,
        c2,
        nu: case.nu,
        eos: v.eos,
        delta_sph: v.delta_sph,
        background_pressure: v.tvf_background * c2 * case.rho0,
        gravity: case.body_force.uniform(),
        lo: [0.0, 0.0],
        hi: case.geometry.hi(),
        periodic: case.geometry.periodic,
        skin: crate::solver::skin(h, case.velocity_scale, dt0),
    };
    let p0 = v.eos.pressure(case.rho0, case.rho0, c2);
    let (walls, model) = walls(case, v, num.hdx, p0);
    let (summation, transport) = crate::dispatch::density_flags(v);
    let settings = Settings {
        step: num.rule,
        integrator: v.integrator,
        summation,
        transport,
        body_force: BodyForce::clone(&case.body_force),
        wall_ramp: wall_ramp(case, v),
        lo: [0.0, 0.0],
        hi: case.geometry.hi(),
        periodic: case.geometry.periodic,
        slack: 0.5 * case.dx(),
        rho0: case.rho0,
        density_bound: v.density_bound,
        speed_bound: 10.0 * case.velocity_scale,
        velocity_scale: case.velocity_scale,
        max_steps: MAX_STEPS,
    };
    let eos = v.eos;
    let physics = crate::dispatch::physics(v, params, walls, model);
    let rho0 = case.rho0;
    let fluid = initial_fluid(case, v, options, c2);
    let settings = Settings {
        max_steps: step_cap(options, fluid.len()),
        ..settings
    };
    Ok(Executor::new(physics, fluid, settings, move |r| {
        eos.pressure(r, rho0, c2)
    }))
}

/// The ramp of the moving walls: the problem's, or none for an impulsive start.
pub fn wall_ramp(case: &Case, v: &Variant) -> f64 {
    match v.lid_start {
        crate::variant::LidStart::Ramp => case.wall_ramp,
        crate::variant::LidStart::Impulsive => 0.0,
    }
}

/// The latest end time of a run (seconds).
fn end_time(case: &Case, options: &RunOptions) -> f64 {
    match (options.t_end, &case.termination) {
        (Some(t), _) => t * case.time_unit,
        (None, Termination::Steady(r)) => r.t_max,
        (None, Termination::Checkpoints { times, then }) => then
            .map(|r| r.t_max)
            .unwrap_or(*times.last().unwrap_or(&0.0)),
    }
}

/// Refuses a run that cannot end within the step cap, before any work. The estimate takes
/// every limit of the rule: the acoustic and viscous ones, and the force limit at the
/// acceleration scale of the pressure, c²/h (a wall or a blow-up can make it larger).
fn check_cost(case: &Case, ex: &Executor, options: &RunOptions) -> Result<()> {
    let r = ex.settings.step;
    let dt = r.fixed.unwrap_or(
        (r.cfl * r.h / (r.c + case.velocity_scale))
            .min(r.fourier * r.h * r.h / r.nu)
            .min(r.force * r.h / r.c),
    );
    let steps = (end_time(case, options) / dt).ceil();
    let cap = ex.settings.max_steps;
    if !(steps <= cap as f64) {
        return Err(Error::InvalidValue {
            key: "steps".into(),
            value: crate::error::short(steps),
            reason: format!(
                "the run would take about {} steps (Δt = {} s to t = {} s), above the cap of {cap} for {} particles (--max-steps raises it)",
                crate::error::short(steps),
                crate::error::short(dt),
                crate::error::short(end_time(case, options)),
                ex.fluid.len()
            ),
        });
    }
    Ok(())
}

/// Probe points: the scored points on both centrelines, then 129 dense points per line.
fn probes(case: &Case) -> (Vec<[f64; 2]>, Vec<bool>, usize) {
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

/// Runs a resolved case. Validation errors come before any work.
pub fn run_case(
    case: &Case,
    v: &Variant,
    options: &RunOptions,
    observer: &mut dyn driver::Observer,
) -> Result<RunResult> {
    let mut ex = executor(case, v, options)?;
    check_cost(case, &ex, options)?;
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
    Ok(result(case, v, options, &ex, driven, n_lines, wall_seconds))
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

fn result(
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
    let (status, reason) = status(&d, &profiles);
    let outcome = match (&d.failure, &d.soft) {
        (Some(f), _) if !matches!(f, Failure::StepCap { .. }) => f.name().to_string(),
        (_, Some(s)) => s.kind.name().to_string(),
        _ => "stable".to_string(),
    };
    let (failure_step, failure_time) = match (&d.failure, &d.soft) {
        (Some(f), _) if !matches!(f, Failure::StepCap { .. }) => {
            let (s, t) = f.at();
            (Some(s), Some(t / case.time_unit))
        }
        (_, Some(s)) => (Some(s.step), Some(s.time / case.time_unit)),
        _ => (None, None),
    };
    let st = ex.stats;
    let r = ex.settings.step;
    let num_hdx = r.h / case.dx();
    let c = r.c;
    RunResult {
        scene: case.problem.to_string(),
        variant: v.name.clone(),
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
        soft_failure: d.soft,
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
        step_report: step_report(&st, ex.step, &r),
        reference: case.reference.source.clone(),
        reference_label: case.reference.label.clone(),
        errors,
        checkpoints,
        options: options.clone(),
        profiles,
        series: d.series,
        fields,
    }
}

/// The reference on both centrelines at 129 points each (u by y, v by x), in units of the
/// velocity scale: the case's dense table, else its exact field at time `t`.
fn reference_dense(case: &Case, t: f64) -> (Vec<(f64, f64)>, Vec<(f64, f64)>) {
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

fn step_report(st: &StepStats, steps: u64, r: &StepRule) -> StepReport {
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
    }
}

/// The status of a driven run and its reason.
fn status(d: &Driven, p: &Profiles) -> (Status, String) {
    match &d.failure {
        Some(f @ Failure::StepCap { .. }) => return (Status::NotSteady, f.to_string()),
        Some(f) => return (Status::Failed, f.to_string()),
        None => {}
    }
    match d.steady {
        Some(false) => {
            let r = d.residual.unwrap_or(f64::NAN);
            return (
                Status::NotSteady,
                format!("reached the time cap with a window change of {r:.4} U"),
            );
        }
        Some(true) => {
            if let Some(why) = score::degenerate(&p.u_line, &p.v_line) {
                return (Status::Degenerate, why);
            }
            return (Status::Steady, String::new());
        }
        None => {}
    }
    (Status::Completed, String::new())
}

/// The wall-force balance at t = 0 of a variant on a case at rest: the largest fluid
/// acceleration (which, at rest, is the pressure-gradient error of the wall model), in
/// units of c²/Δx, and where it acts; beside it the Lennard-Jones scale D/r₀ in the same
/// unit. Used by the report to say what limits a failing scheme.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct InitialBalance {
    pub max_accel: f64,
    pub at: [f64; 2],
    pub lj_scale: f64,
}

/// None for walls without a Lennard-Jones force.
pub fn initial_balance(problem: &str, v: &Variant, nx: usize) -> Result<Option<InitialBalance>> {
    let WallKind::LennardJones(lj) = &v.wall else {
        return Ok(None);
    };
    let mut case = problem::case(problem::lookup(problem)?, nx, None)?;
    // Walls at rest too, so that the only non-zero force is the pressure term.
    for w in case.geometry.walls.iter_mut().flatten() {
        *w = [0.0, 0.0];
    }
    case.body_force = BodyForce::None;
    let options = RunOptions::default();
    let c2 = numbers(&case, v, &options)?.c2;
    let (d, r0) = (
        lj.d_over_umax2 * case.velocity_scale * case.velocity_scale,
        lj.r0_over_dx * case.dx(),
    );
    let mut ex = executor(&case, v, &options)?;
    ex.compute_rates();
    let f = &ex.fluid;
    let (k, a) = (0..f.len())
        .map(|i| (i, f.rate[i][0].hypot(f.rate[i][1])))
        .fold((0, 0.0), |m, x| if x.1 > m.1 { x } else { m });
    let unit = c2 / case.dx();
    Ok(Some(InitialBalance {
        max_accel: a / unit,
        at: [f.x[k] / case.length, f.y[k] / case.length],
        lj_scale: d / r0 / unit,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Variant {
        crate::variant::load(concat!(env!("CARGO_MANIFEST_DIR"), "/variants/paper.toml")).unwrap()
    }

    /// PHYSICS.md §5: at Re = 1, 40×40, h = Δx, δ = 0.01: c = 0.1 m/s, the viscous limit
    /// 7.81e-6 s sets Δt; at Re = 100, h = 1.3Δx: Δt = 8.1e-5 s (acoustic, at rest).
    #[test]
    fn paper_time_steps() {
        let case = |name| problem::case(problem::lookup(name).unwrap(), 40, None).unwrap();
        let o = RunOptions::default();
        let c = case("cavity-re1");
        let n = numbers(&c, &paper(), &o).unwrap();
        assert!((n.c2.sqrt() - 0.1).abs() < 1e-12);
        assert!((n.rule.fourier * n.h * n.h / c.nu - 7.8125e-6).abs() < 1e-10);
        let c = case("cavity-re100");
        let n = numbers(&c, &paper(), &o).unwrap();
        let dt = (n.rule.cfl * n.h / n.rule.c).min(n.rule.fourier * n.h * n.h / c.nu);
        assert!((dt - 8.125e-5).abs() < 1e-9, "{dt}");
    }

    #[test]
    fn rejects_bad_resolution_and_reynolds() {
        let p = problem::lookup("cavity-re100").unwrap();
        assert!(problem::case(problem::lookup("stokes-mms").unwrap(), 3, None).is_err());
        for re in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e300, 1e-300] {
            let e = problem::case(p, 20, Some(re)).err().unwrap().to_string();
            assert!(e.contains("Re in [0.01, 1000]"), "{e}");
        }
    }
}
