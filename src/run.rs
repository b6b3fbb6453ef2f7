//! One simulation of one variant on one scene: the executor (steady-state rule, observer,
//! termination reason) and the single `match` that picks the monomorphised solver.

use std::time::Instant;

use serde::Serialize;

use crate::error::{Instability, Result};
use crate::kernel::{CubicSpline, Gaussian, Kernel, QuinticSpline, WendlandC2, WendlandC4};
use crate::metrics::{profile_rms, ProfileRow};
use crate::reference::{analytic, fd_cavity, ghia::RefPoint};
use crate::scene::{cavity_reference, Scene, SceneConfig};
use crate::scheme::body_force::{BodyForce, MmsForce, NoForce};
use crate::scheme::density::{
    Continuity, ContinuityDeltaSph, DensityForm, Summation, SummationTvf,
};
use crate::scheme::viscosity::{MonaghanLaminar, Morris, Viscosity};
use crate::scheme::wall::morris1997::MorrisFictitious;
use crate::scheme::wall::{LennardJones, NoWallForce, WallForce};
use crate::solver::{Params, Sim};
use crate::variant::{DensityKind, KernelKind, Variant, ViscosityKind, WallKind};

/// How a run ended.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum Termination {
    /// The steady-state rule was met.
    Steady,
    /// The time cap was reached first.
    MaxTime,
    /// The run went unstable.
    Failed { reason: Instability },
}

impl Termination {
    pub fn label(&self) -> &'static str {
        match self {
            Termination::Steady => "steady",
            Termination::MaxTime => "max-time",
            Termination::Failed { .. } => "failed",
        }
    }

    pub fn reason(&self) -> String {
        match self {
            Termination::Failed { reason } => reason.to_string(),
            _ => String::new(),
        }
    }
}

/// Progress report passed to the observer every steady-state window.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub step: u64,
    pub time: f64,
    pub t_max: f64,
    pub residual: Option<f64>,
}

/// Error norms of a run, each relative to the scene's velocity scale.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Errors {
    /// stokes-mms: RMS over all fluid particles of |u − u_exact| / max|u_exact|.
    pub field_rms: Option<f64>,
    /// RMS of (u − u_ref) on x = 0.5 and (v − v_ref) on y = 0.5 over the CSV rows that count.
    pub u_rms: Option<f64>,
    pub v_rms: Option<f64>,
    /// cavity-re100: the same against the finite-difference reference, at Ghia's points.
    pub u_rms_fd: Option<f64>,
    pub v_rms_fd: Option<f64>,
}

/// Everything a run produces.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    pub scene: Scene,
    pub variant: String,
    pub nx: usize,
    pub n_fluid: usize,
    pub n_wall: usize,
    pub h_over_dx: f64,
    pub h: f64,
    pub dt: f64,
    pub sound_speed: f64,
    pub reynolds: f64,
    pub steps: u64,
    pub simulated_time: f64,
    /// Simulated time in the scene's time unit (L/U for cavities, L²/ν for the MMS).
    pub simulated_time_scaled: f64,
    pub wall_seconds: f64,
    #[serde(flatten)]
    pub termination: Termination,
    pub steady_residual: Option<f64>,
    pub steady_tol: f64,
    pub reference: String,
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
#[derive(Clone, Debug)]
pub struct RunRequest {
    pub scene: Scene,
    pub variant: Variant,
    pub nx: usize,
    /// Overrides the scene's Reynolds number.
    pub reynolds: Option<f64>,
}

/// Checks the request, then runs it. Validation errors come before any work.
pub fn run(req: &RunRequest, observer: &mut dyn FnMut(Progress)) -> Result<RunResult> {
    let mut cfg = SceneConfig::new(req.scene, req.nx)?;
    if let Some(re) = req.reynolds {
        cfg = cfg.with_reynolds(re)?;
    }
    let h_over_dx = req.variant.h_over_dx.unwrap_or(cfg.default_h_over_dx);
    crate::variant::check_h_over_dx(&req.variant, h_over_dx)?;
    dispatch(&cfg, &req.variant, h_over_dx, observer)
}

/// The one match over the variant's families.
fn dispatch(
    cfg: &SceneConfig,
    v: &Variant,
    hdx: f64,
    obs: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    match v.kernel {
        KernelKind::Cubic => with_kernel::<CubicSpline>(cfg, v, hdx, obs),
        KernelKind::Quintic => with_kernel::<QuinticSpline>(cfg, v, hdx, obs),
        KernelKind::WendlandC2 => with_kernel::<WendlandC2>(cfg, v, hdx, obs),
        KernelKind::WendlandC4 => with_kernel::<WendlandC4>(cfg, v, hdx, obs),
        KernelKind::Gaussian => with_kernel::<Gaussian>(cfg, v, hdx, obs),
    }
}

fn with_kernel<K: Kernel>(
    cfg: &SceneConfig,
    v: &Variant,
    hdx: f64,
    obs: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    match v.density {
        DensityKind::Continuity => with_density::<K, Continuity>(cfg, v, hdx, obs),
        DensityKind::Summation => with_density::<K, Summation>(cfg, v, hdx, obs),
        DensityKind::ContinuityDeltaSph => with_density::<K, ContinuityDeltaSph>(cfg, v, hdx, obs),
        DensityKind::SummationTvf => with_density::<K, SummationTvf>(cfg, v, hdx, obs),
    }
}

fn with_density<K: Kernel, D: DensityForm>(
    cfg: &SceneConfig,
    v: &Variant,
    hdx: f64,
    obs: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    match v.viscosity {
        ViscosityKind::Morris => with_viscosity::<K, D, Morris>(cfg, v, hdx, obs),
        ViscosityKind::Monaghan => with_viscosity::<K, D, MonaghanLaminar>(cfg, v, hdx, obs),
    }
}

fn with_viscosity<K: Kernel, D: DensityForm, V: Viscosity>(
    cfg: &SceneConfig,
    v: &Variant,
    hdx: f64,
    obs: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    match &v.wall {
        WallKind::LennardJones(lj) => {
            let u2 = cfg.u_scale * cfg.u_scale;
            let wall =
                LennardJones::new(lj.d_over_umax2 * u2, lj.r0_over_dx * cfg.dx, lj.n1, lj.n2);
            with_wall::<K, D, V, LennardJones>(cfg, v, hdx, wall, obs)
        }
        WallKind::Adami { .. } => with_wall::<K, D, V, NoWallForce>(cfg, v, hdx, NoWallForce, obs),
        WallKind::MorrisFictitious { .. } => {
            with_wall::<K, D, V, MorrisFictitious>(cfg, v, hdx, MorrisFictitious, obs)
        }
    }
}

fn with_wall<K: Kernel, D: DensityForm, V: Viscosity, W: WallForce>(
    cfg: &SceneConfig,
    v: &Variant,
    hdx: f64,
    wall: W,
    obs: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    if cfg.scene == Scene::StokesMms {
        let force = MmsForce {
            nu: cfg.nu,
            amplitude: cfg.mms_amplitude,
            length: cfg.length,
        };
        simulate::<K, D, V, W, MmsForce>(cfg, v, hdx, wall, force, obs)
    } else {
        simulate::<K, D, V, W, NoForce>(cfg, v, hdx, wall, NoForce, obs)
    }
}

fn norm(a: &[[f64; 2]]) -> f64 {
    a.iter()
        .map(|p| p[0] * p[0] + p[1] * p[1])
        .sum::<f64>()
        .sqrt()
}

fn simulate<K: Kernel, D: DensityForm, V: Viscosity, W: WallForce, F: BodyForce>(
    cfg: &SceneConfig,
    v: &Variant,
    hdx: f64,
    wall: W,
    body: F,
    obs: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    let t0 = Instant::now();
    let h = hdx * cfg.dx;
    let c2 = sound_speed2(cfg, v, hdx);
    let dt = cfg.time_step(h, c2);
    let dummy_walls = matches!(v.wall, WallKind::Adami { .. });
    let params = Params {
        h,
        rho0: cfg.rho0,
        c2,
        nu: cfg.nu,
        dt,
        eos: v.eos,
        integrator: v.integrator,
        length: cfg.length,
        density_bound: v.density_bound,
        dummy_walls,
        lid_ramp: cfg.steady.lid_ramp,
        delta_sph: v.delta_sph,
        wall_slack: if v.wall.is_lattice() {
            0.5 * cfg.dx
        } else {
            0.0
        },
        background_pressure: c2 * cfg.rho0,
        gravity: [0.0, 0.0],
    };
    let p0 = v.eos.pressure(cfg.rho0, cfg.rho0, c2);
    let walls = if v.wall.is_lattice() {
        let mut w = cfg.dummy_walls(v.wall.layers(v.kernel, hdx), p0, v.wall_continuity);
        if W::GHOST_VELOCITY {
            w.set_box_geometry(cfg.length);
        }
        w
    } else {
        cfg.walls(p0, v.wall_continuity)
    };
    let mut sim = Sim::<K, D, V, W, F>::new(params, cfg.fluid(), walls, wall, body);
    let rule = cfg.steady;
    let steps_per_window = (rule.window / dt).ceil().max(1.0) as u64;
    // The probes are the reference's own points on both centrelines (41 uniform points per
    // line for the manufactured solution), so the final profiles are the probe averages.
    let lines = reference_lines(cfg)?;
    let l = cfg.length;
    let probes: Vec<[f64; 2]> = match &lines {
        Some((u, v, _)) => u
            .iter()
            .map(|p| [0.5 * l, p.s * l])
            .chain(v.iter().map(|p| [p.s * l, 0.5 * l]))
            .collect(),
        None => cfg.probes(),
    };
    // Each window's probe velocity is the mean of SAMPLES snapshots spread over it, so that
    // particle noise neither stalls the steady rule nor enters the reported profile.
    const SAMPLES: u64 = 10;
    let every = (steps_per_window / SAMPLES).max(1);
    let mut previous: Option<Vec<[f64; 2]>> = None;
    let mut residual = None;
    let termination = 'outer: loop {
        let mut acc = vec![[0.0f64; 2]; probes.len()];
        let mut count = 0usize;
        for s in 1..=steps_per_window {
            if let Err(reason) = sim.advance() {
                break 'outer Termination::Failed { reason };
            }
            if s % every == 0 {
                for (a, w) in acc.iter_mut().zip(sim.sample_velocity(&probes)) {
                    a[0] += w[0];
                    a[1] += w[1];
                }
                count += 1;
            }
        }
        let now: Vec<[f64; 2]> = acc
            .iter()
            .map(|a| [a[0] / count as f64, a[1] / count as f64])
            .collect();
        if let Some(prev) = &previous {
            let diff: Vec<[f64; 2]> = now
                .iter()
                .zip(prev)
                .map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
                .collect();
            residual = Some(norm(&diff) / norm(&now).max(f64::MIN_POSITIVE));
        }
        previous = Some(now);
        obs(Progress {
            step: sim.step,
            time: sim.time,
            t_max: rule.t_max,
            residual,
        });
        if residual.is_some_and(|r| r < rule.tol) && sim.time > rule.lid_ramp {
            break Termination::Steady;
        }
        if sim.time >= rule.t_max {
            break Termination::MaxTime;
        }
    };
    let wall_seconds = t0.elapsed().as_secs_f64();
    let failed = matches!(termination, Termination::Failed { .. });
    let (reference, errors, u_line, v_line) = match (&lines, &previous) {
        (Some(lines), Some(mean)) if !failed => score(cfg, &sim, lines, mean)?,
        _ => (String::new(), Errors::default(), vec![], vec![]),
    };
    let (l, u0) = (cfg.length, cfg.u_scale);
    let f = &sim.fluid;
    let field = (0..f.len())
        .map(|i| [f.x[i] / l, f.y[i] / l, f.u[i] / u0, f.v[i] / u0])
        .collect();
    let time_unit = if cfg.scene == Scene::StokesMms {
        l * l / cfg.nu
    } else {
        l / u0
    };
    Ok(RunResult {
        scene: cfg.scene,
        variant: v.name.clone(),
        nx: cfg.nx,
        n_fluid: sim.fluid.len(),
        n_wall: sim.walls.len(),
        h_over_dx: hdx,
        h,
        dt,
        sound_speed: c2.sqrt(),
        reynolds: cfg.reynolds(),
        steps: sim.step,
        simulated_time: sim.time,
        simulated_time_scaled: sim.time / time_unit,
        wall_seconds,
        termination,
        steady_residual: residual,
        steady_tol: rule.tol,
        reference,
        errors,
        u_line,
        v_line,
        field,
    })
}

/// The wall-force balance at t = 0 of a variant on a scene at rest: the largest fluid
/// acceleration (which, at rest, is the pressure-gradient error of the wall model, plus the
/// body force), in units of c²/Δx, and where it acts; beside it the Lennard-Jones scale D/r₀
/// in the same unit. Used by the report to say what limits a failing scheme.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct InitialBalance {
    pub max_accel: f64,
    pub at: [f64; 2],
    pub lj_scale: f64,
}

/// c² of a variant on a scene: Morris' rule with L, or with h (`sound_speed = "morris-local"`).
fn sound_speed2(cfg: &SceneConfig, v: &Variant, hdx: f64) -> f64 {
    let viscous_length = if v.local_sound_speed {
        hdx * cfg.dx
    } else {
        cfg.length
    };
    cfg.sound_speed2_with(v.delta, viscous_length)
}

/// None for walls without a Lennard-Jones force.
pub fn initial_balance(scene: Scene, v: &Variant, nx: usize) -> Result<Option<InitialBalance>> {
    let mut cfg = SceneConfig::new(scene, nx)?;
    // Lid at rest too, so that the only non-zero force is the pressure term.
    cfg.lid_speed = 0.0;
    let hdx = v.h_over_dx.unwrap_or(cfg.default_h_over_dx);
    crate::variant::check_h_over_dx(v, hdx)?;
    let h = hdx * cfg.dx;
    let c2 = sound_speed2(&cfg, v, hdx);
    let WallKind::LennardJones(lj) = &v.wall else {
        return Ok(None);
    };
    let (d, r0) = (
        lj.d_over_umax2 * cfg.u_scale * cfg.u_scale,
        lj.r0_over_dx * cfg.dx,
    );
    let params = Params {
        h,
        rho0: cfg.rho0,
        c2,
        nu: cfg.nu,
        dt: 1.0,
        eos: v.eos,
        integrator: v.integrator,
        length: cfg.length,
        density_bound: 1.0,
        dummy_walls: false,
        lid_ramp: 0.0,
        delta_sph: v.delta_sph,
        wall_slack: 0.0,
        background_pressure: c2 * cfg.rho0,
        gravity: [0.0, 0.0],
    };
    // At rest the viscous and continuity terms vanish, so only the kernel and the density
    // form (summation changes ρ next to the walls) shape the balance: dispatch on those.
    let lj = LennardJones::new(d, r0, lj.n1, lj.n2);
    let (a, at) = match (v.kernel, v.density) {
        (KernelKind::Cubic, DensityKind::Summation | DensityKind::SummationTvf) => {
            rest_accel::<CubicSpline, Summation>(&cfg, v, params, lj)
        }
        (KernelKind::Cubic, _) => rest_accel::<CubicSpline, Continuity>(&cfg, v, params, lj),
        (KernelKind::Quintic, DensityKind::Summation | DensityKind::SummationTvf) => {
            rest_accel::<QuinticSpline, Summation>(&cfg, v, params, lj)
        }
        (KernelKind::Quintic, _) => rest_accel::<QuinticSpline, Continuity>(&cfg, v, params, lj),
        (KernelKind::WendlandC2, DensityKind::Summation | DensityKind::SummationTvf) => {
            rest_accel::<WendlandC2, Summation>(&cfg, v, params, lj)
        }
        (KernelKind::WendlandC2, _) => rest_accel::<WendlandC2, Continuity>(&cfg, v, params, lj),
        (KernelKind::WendlandC4, DensityKind::Summation | DensityKind::SummationTvf) => {
            rest_accel::<WendlandC4, Summation>(&cfg, v, params, lj)
        }
        (KernelKind::WendlandC4, _) => rest_accel::<WendlandC4, Continuity>(&cfg, v, params, lj),
        (KernelKind::Gaussian, DensityKind::Summation | DensityKind::SummationTvf) => {
            rest_accel::<Gaussian, Summation>(&cfg, v, params, lj)
        }
        (KernelKind::Gaussian, _) => rest_accel::<Gaussian, Continuity>(&cfg, v, params, lj),
    };
    let unit = c2 / cfg.dx;
    Ok(Some(InitialBalance {
        max_accel: a / unit,
        at,
        lj_scale: d / r0 / unit,
    }))
}

/// Largest fluid acceleration at t = 0 (fluid and walls at rest) and where it acts (x/L, y/L).
fn rest_accel<K: Kernel, D: DensityForm>(
    cfg: &SceneConfig,
    v: &Variant,
    params: Params,
    lj: LennardJones,
) -> (f64, [f64; 2]) {
    let p0 = v.eos.pressure(cfg.rho0, cfg.rho0, params.c2);
    let walls = cfg.walls(p0, v.wall_continuity);
    let mut sim =
        Sim::<K, D, Morris, LennardJones, NoForce>::new(params, cfg.fluid(), walls, lj, NoForce);
    sim.compute_rates();
    let f = &sim.fluid;
    let (k, a) = (0..f.len())
        .map(|i| (i, f.rate[i][0].hypot(f.rate[i][1])))
        .fold((0, 0.0), |m, x| if x.1 > m.1 { x } else { m });
    (a, [f.x[k] / cfg.length, f.y[k] / cfg.length])
}

type Evaluated = (String, Errors, Vec<ProfileRow>, Vec<ProfileRow>);

type Lines = (Vec<RefPoint>, Vec<RefPoint>, String);

/// The reference points of a scene on x = 0.5 (u) and y = 0.5 (v), and their source; None
/// when the reference is missing (never a finer SPH run in its place).
fn reference_lines(cfg: &SceneConfig) -> Result<Option<Lines>> {
    Ok(match cfg.scene {
        Scene::StokesMms => {
            let n = 40;
            let a = analytic::mms_max_speed();
            let pts = |vertical: bool| -> Vec<RefPoint> {
                (0..=n)
                    .map(|k| {
                        let s = k as f64 / n as f64;
                        let e = if vertical {
                            analytic::mms_velocity(0.5, s)[0]
                        } else {
                            analytic::mms_velocity(s, 0.5)[1]
                        };
                        RefPoint {
                            s,
                            value: e / a,
                            in_norm: k != 0 && k != n,
                        }
                    })
                    .collect()
            };
            Some((
                pts(true),
                pts(false),
                "exact manufactured solution".to_string(),
            ))
        }
        scene => cavity_reference(scene)?.map(|r| (r.u, r.v, r.source)),
    })
}

/// Profiles (from the last window's probe means) and error norms of a finished run.
fn score<K: Kernel, D: DensityForm, V: Viscosity, W: WallForce, F: BodyForce>(
    cfg: &SceneConfig,
    sim: &Sim<K, D, V, W, F>,
    lines: &Lines,
    mean: &[[f64; 2]],
) -> Result<Evaluated> {
    let mut errors = Errors::default();
    let (u_pts, v_pts, source) = lines;
    if cfg.scene == Scene::StokesMms {
        let f = &sim.fluid;
        let l = cfg.length;
        let sq: f64 = (0..f.len())
            .map(|i| {
                let e = analytic::mms_velocity(f.x[i] / l, f.y[i] / l);
                let s = cfg.mms_amplitude;
                (f.u[i] - s * e[0]).powi(2) + (f.v[i] - s * e[1]).powi(2)
            })
            .sum();
        errors.field_rms = Some((sq / f.len() as f64).sqrt() / cfg.u_scale);
    }
    let rows = |pts: &[RefPoint], vals: &[[f64; 2]], c: usize| -> Vec<ProfileRow> {
        pts.iter()
            .zip(vals)
            .map(|(p, w)| ProfileRow {
                s: p.s,
                value: w[c] / cfg.u_scale,
                reference: Some(p.value),
                in_norm: p.in_norm,
            })
            .collect()
    };
    let u_line = rows(u_pts, &mean[..u_pts.len()], 0);
    let v_line = rows(v_pts, &mean[u_pts.len()..], 1);
    let source = source.clone();
    errors.u_rms = profile_rms(&u_line);
    errors.v_rms = profile_rms(&v_line);
    if cfg.scene == Scene::CavityRe100 {
        if let Some(fd) = fd_cavity::cached_reference(100.0)? {
            let swap = |rows: &[ProfileRow], f: &dyn Fn(f64) -> f64| -> Vec<ProfileRow> {
                rows.iter()
                    .map(|r| ProfileRow {
                        reference: Some(f(r.s)),
                        ..*r
                    })
                    .collect()
            };
            errors.u_rms_fd = profile_rms(&swap(&u_line, &|y| fd.u_at(y)));
            errors.v_rms_fd = profile_rms(&swap(&v_line, &|x| fd.v_at(x)));
        }
    }
    Ok((source, errors, u_line, v_line))
}
