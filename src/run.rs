//! One simulation of one variant on one problem: the case and the variant are combined into
//! numbers (sound speed, time step, walls), the pair loop is picked, the executor runs it
//! and the result is scored against the case's reference.

use std::time::Instant;

use serde::Serialize;

use crate::error::Result;
use crate::executor::{Executor, Progress, Settings, Termination};
use crate::metrics::{profile_rms, ProfileRow};
use crate::particles::Walls;
use crate::problem::{self, BodyForce, Case, Lines, Problem};
use crate::scheme::wall::LennardJones;
use crate::solver::{Params, WallModel};
use crate::variant::{Variant, WallKind};

/// Error norms of a run, each relative to the case's velocity scale.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Errors {
    /// RMS over all fluid particles of |u − u_exact| / U, where an exact field exists.
    pub field_rms: Option<f64>,
    /// RMS of (u − u_ref) on x = ½L and (v − v_ref) on y = ½L over the reference's interior
    /// points, against the primary reference.
    pub u_rms: Option<f64>,
    pub v_rms: Option<f64>,
    /// The same against Ghia et al. 1982 where they tabulate the case's Re.
    pub u_rms_ghia: Option<f64>,
    pub v_rms_ghia: Option<f64>,
}

/// Everything a run produces.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    pub scene: String,
    pub variant: String,
    pub nx: usize,
    pub n_fluid: usize,
    pub n_wall: usize,
    pub h_over_dx: f64,
    pub h: f64,
    pub dt: f64,
    pub sound_speed: f64,
    pub reynolds: f64,
    pub velocity_scale: f64,
    /// The time unit of `simulated_time_scaled`, in seconds (L/U or L²/ν).
    pub time_unit: f64,
    pub steps: u64,
    pub simulated_time: f64,
    pub simulated_time_scaled: f64,
    pub wall_seconds: f64,
    #[serde(flatten)]
    pub termination: Termination,
    pub steady_residual: Option<f64>,
    pub steady_tol: f64,
    pub reference: String,
    pub reference_label: String,
    pub errors: Errors,
    #[serde(skip)]
    pub u_line: Vec<ProfileRow>,
    #[serde(skip)]
    pub v_line: Vec<ProfileRow>,
    /// Final fluid positions and velocities, non-dimensional (x/L, y/L, u/U₀, v/U₀).
    #[serde(skip)]
    pub field: Vec<[f64; 4]>,
}

/// What to run.
#[derive(Clone)]
pub struct RunRequest {
    pub problem: &'static dyn Problem,
    pub variant: Variant,
    pub nx: usize,
    /// Overrides the problem's Reynolds number.
    pub reynolds: Option<f64>,
}

impl RunRequest {
    /// A request by problem name (checked against the registry).
    pub fn new(problem: &str, variant: Variant, nx: usize) -> Result<Self> {
        Ok(Self {
            problem: problem::lookup(problem)?,
            variant,
            nx,
            reynolds: None,
        })
    }
}

/// Checks the request and resolves the case (reference included), then runs it.
pub fn run(req: &RunRequest, observer: &mut dyn FnMut(Progress)) -> Result<RunResult> {
    let case = problem::case(req.problem, req.nx, req.reynolds)?;
    run_case(&case, &req.variant, observer)
}

/// Runs a resolved case. Validation errors come before any work.
pub fn run_case(case: &Case, v: &Variant, observer: &mut dyn FnMut(Progress)) -> Result<RunResult> {
    let hdx = v.h_over_dx.unwrap_or(case.default_h_over_dx);
    crate::variant::check_h_over_dx(v, hdx)?;
    let t0 = Instant::now();
    let mut ex = executor(case, v, hdx, BodyForce::clone(&case.body_force));
    let probes = case.probes();
    let (termination, mean, residual) = ex.run_steady(case.steady, &probes, observer);
    let wall_seconds = t0.elapsed().as_secs_f64();
    let failed = matches!(termination, Termination::Failed { .. });
    let (errors, u_line, v_line) = match &mean {
        Some(mean) if !failed => score(case, &ex, mean),
        _ => (Errors::default(), vec![], vec![]),
    };
    let (l, u0) = (case.length, case.velocity_scale);
    let f = &ex.fluid;
    let field = (0..f.len())
        .map(|i| [f.x[i] / l, f.y[i] / l, f.u[i] / u0, f.v[i] / u0])
        .collect();
    let c2 = sound_speed2(case, v, hdx);
    Ok(RunResult {
        scene: case.problem.to_string(),
        variant: v.name.clone(),
        nx: case.nx,
        n_fluid: ex.fluid.len(),
        n_wall: ex.physics.walls().len(),
        h_over_dx: hdx,
        h: hdx * case.dx(),
        dt: ex.settings.dt,
        sound_speed: c2.sqrt(),
        reynolds: case.reynolds,
        velocity_scale: u0,
        time_unit: case.time_unit,
        steps: ex.step,
        simulated_time: ex.time,
        simulated_time_scaled: ex.time / case.time_unit,
        wall_seconds,
        termination,
        steady_residual: residual,
        steady_tol: case.steady.tol,
        reference: case.reference.source.clone(),
        reference_label: case.reference.label.clone(),
        errors,
        u_line,
        v_line,
        field,
    })
}

/// c² by Morris' rule (paper eq. 4 with its missing squares restored, erratum 6):
/// c² = max(U₀²/δ, νU₀/(ℓδ), FL/δ), with ℓ = L, or ℓ = h for `sound_speed = "morris-local"`.
/// With ℓ = h it also bounds the viscous stress μU/h next to the lid corners, where the
/// Stokes pressure is singular (p ~ μU/r): with ℓ = L at Re = 1 and δ = 0.01 the corner
/// particle passes |ρ/ρ₀ − 1| = 0.1 within 240 steps at nx = 20 (measured).
pub fn sound_speed2(case: &Case, v: &Variant, hdx: f64) -> f64 {
    let ell = if v.local_sound_speed {
        hdx * case.dx()
    } else {
        case.length
    };
    let (u, d) = (case.velocity_scale, v.delta);
    (u * u / d)
        .max(case.nu * u / (ell * d))
        .max(case.force_max * case.length / d)
}

/// Morris' time step (paper eq. 10 with the square root restored, erratum 7):
/// Δt = min(0.25 h/c, 0.25 √(h/max|f|), 0.125 h²/ν).
pub fn time_step(case: &Case, h: f64, c2: f64) -> f64 {
    let mut dt = (0.25 * h / c2.sqrt()).min(0.125 * h * h / case.nu);
    if case.force_max > 0.0 {
        dt = dt.min(0.25 * (h / case.force_max).sqrt());
    }
    dt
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
            let w = g.walls_from(g.wall_row(), case.rho0, p0, prescribed);
            (w, WallModel::LennardJones(model))
        }
        WallKind::Adami { .. } => (lattice(v.wall.layers(v.kernel, hdx)), WallModel::Adami),
        WallKind::MorrisFictitious { .. } => (
            lattice(v.wall.layers(v.kernel, hdx)),
            WallModel::MorrisGhost,
        ),
    }
}

/// The executor of a variant on a case at h/Δx, at t = 0.
pub fn executor(case: &Case, v: &Variant, hdx: f64, body_force: BodyForce) -> Executor {
    let h = hdx * case.dx();
    let c2 = sound_speed2(case, v, hdx);
    let dt = time_step(case, h, c2);
    let params = Params {
        h,
        rho0: case.rho0,
        c2,
        nu: case.nu,
        eos: v.eos,
        delta_sph: v.delta_sph,
        background_pressure: c2 * case.rho0,
        gravity: [0.0, 0.0],
        lo: [0.0, 0.0],
        hi: case.geometry.hi(),
        periodic: case.geometry.periodic,
        skin: crate::solver::skin(h, case.velocity_scale, dt),
    };
    let p0 = v.eos.pressure(case.rho0, case.rho0, c2);
    let (walls, model) = walls(case, v, hdx, p0);
    let (summation, transport) = crate::dispatch::density_flags(v);
    let settings = Settings {
        dt,
        integrator: v.integrator,
        summation,
        transport,
        body_force,
        wall_ramp: case.wall_ramp,
        lo: [0.0, 0.0],
        hi: case.geometry.hi(),
        periodic: case.geometry.periodic,
        slack: if v.wall.is_lattice() {
            0.5 * case.dx()
        } else {
            0.0
        },
        rho0: case.rho0,
        density_bound: v.density_bound,
    };
    let eos = v.eos;
    let physics = crate::dispatch::physics(v, params, walls, model);
    Executor::new(
        physics,
        case.geometry.fluid(case.rho0),
        settings,
        move |r| eos.pressure(r, case.rho0, c2),
    )
}

/// Profile rows of one centreline: probe means against reference values.
fn rows(
    pts: &[crate::reference::ghia::RefPoint],
    vals: &[[f64; 2]],
    c: usize,
    u0: f64,
) -> Vec<ProfileRow> {
    pts.iter()
        .zip(vals)
        .map(|(p, w)| ProfileRow {
            s: p.s,
            value: w[c] / u0,
            reference: Some(p.value),
            in_norm: p.in_norm,
        })
        .collect()
}

/// Profiles (from the last window's probe means) and error norms of a finished run.
fn score(
    case: &Case,
    ex: &Executor,
    mean: &[[f64; 2]],
) -> (Errors, Vec<ProfileRow>, Vec<ProfileRow>) {
    let mut errors = Errors::default();
    let u0 = case.velocity_scale;
    if let Some(exact) = &case.reference.field {
        let f = &ex.fluid;
        let sq: f64 = (0..f.len())
            .map(|i| {
                let e = exact(f.x[i], f.y[i]);
                (f.u[i] - e[0]).powi(2) + (f.v[i] - e[1]).powi(2)
            })
            .sum();
        errors.field_rms = Some((sq / f.len() as f64).sqrt() / u0);
    }
    let Lines { u, v } = &case.reference.lines;
    let (mu, mv) = mean.split_at(u.len());
    let (u_line, v_line) = (rows(u, mu, 0, u0), rows(v, mv, 1, u0));
    errors.u_rms = profile_rms(&u_line);
    errors.v_rms = profile_rms(&v_line);
    if let Some(g) = &case.reference.secondary {
        errors.u_rms_ghia = profile_rms(&rows(&g.u, mu, 0, u0));
        errors.v_rms_ghia = profile_rms(&rows(&g.v, mv, 1, u0));
    }
    (errors, u_line, v_line)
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
    let hdx = v.h_over_dx.unwrap_or(case.default_h_over_dx);
    crate::variant::check_h_over_dx(v, hdx)?;
    let c2 = sound_speed2(&case, v, hdx);
    let (d, r0) = (
        lj.d_over_umax2 * case.velocity_scale * case.velocity_scale,
        lj.r0_over_dx * case.dx(),
    );
    let mut ex = executor(&case, v, hdx, BodyForce::None);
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
    /// 7.81e-6 s sets Δt; at Re = 100, h = 1.3Δx: Δt = 8.1e-5 s (acoustic).
    #[test]
    fn paper_time_steps() {
        let case = |name| problem::case(problem::lookup(name).unwrap(), 40, None).unwrap();
        let c = case("cavity-re1");
        let c2 = sound_speed2(&c, &paper(), 1.0);
        assert!((c2.sqrt() - 0.1).abs() < 1e-12);
        assert!((time_step(&c, c.dx(), c2) - 7.8125e-6).abs() < 1e-10);
        let c = case("cavity-re100");
        let dt = time_step(&c, 1.3 * c.dx(), sound_speed2(&c, &paper(), 1.3));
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
