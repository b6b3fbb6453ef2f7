//! From a case and a variant to a ready executor: sound speed, step rule, walls, initial
//! fluid, and the refusal of a run that could not end within its cap.

use crate::error::{Error, Result};
use crate::executor::{Executor, Settings, StepRule};
use crate::particles::Walls;
use serde::Serialize;

use crate::problem::{self, BodyForce, Case, Start, Termination};
use crate::scheme::wall::{adami2012, LennardJones};
use crate::solver::{Params, WallModel};
use crate::variant::{Variant, WallKind};

use super::{step_cap, RunOptions};

/// A run resolved once: every number the executor and the checks read, from the case, the
/// variant and the options. Nothing downstream recomputes any of them.
pub struct ResolvedRun {
    /// h/Δx, h and the sound speed squared.
    pub hdx: f64,
    pub h: f64,
    pub c2: f64,
    /// The step rule, and its step at rest (the skin, the step collapse and the cost
    /// estimate are scaled by it).
    pub rule: StepRule,
    pub dt0: f64,
    /// ρ summed (else integrated), particles moved by the transport velocity.
    pub summation: bool,
    pub transport: bool,
    /// The moving walls' ramp (0: impulsive, or nothing moves).
    pub wall_ramp: f64,
    /// The implicit viscous step, where the variant takes it (`viscous_step`).
    pub viscous: Option<crate::executor::ImplicitViscosity>,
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

impl ResolvedRun {
    /// The numbers of a variant on a case: the step rule is Morris' (paper eq. 10 with the
    /// square root restored, erratum 7) with the viscous limit fitted to the operator:
    /// Fo = 0.125 Λ_Morris/Λ_op (`scheme::viscosity::lattice_rate`), so the Morris operator
    /// keeps the paper's 0.125 and every other operator the same margin to its explicit
    /// limit.
    pub fn new(case: &Case, v: &Variant, options: &RunOptions) -> Result<Self> {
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
        let mut rule = StepRule {
            cfl: v.cfl,
            fourier,
            force: v.force_cfl,
            fixed: options.dt.map(|d| d * case.time_unit),
            h,
            c: c2.sqrt(),
            nu: case.nu,
            implicit: false,
        };
        // `viscous_step = "auto"`: implicit only where the Fourier limit would bind at rest.
        let [acoustic, viscous, _] = rule.limits(case.velocity_scale, 0.0);
        let viscous = v
            .viscous
            .filter(|s| !s.only_where_binding || viscous < acoustic);
        rule.implicit = viscous.is_some();
        let (summation, transport) = crate::dispatch::density_flags(v);
        Ok(ResolvedRun {
            hdx,
            h,
            c2,
            dt0: rule.dt(case.velocity_scale, 0.0).0,
            rule,
            summation,
            transport,
            viscous,
            // A warm start begins from a flow that is already moving.
            wall_ramp: match options.warm {
                Some(_) => 0.0,
                None => wall_ramp(case, v),
            },
        })
    }
}

/// The wall particles of the variant's wall model for the case.
fn walls(case: &Case, v: &Variant, hdx: f64, c2: f64) -> (Walls, WallModel) {
    let g = &case.geometry;
    let p0 = v.eos.pressure(case.rho0, case.rho0, c2);
    let prescribed = v.wall_continuity == crate::variant::WallContinuity::Prescribed;
    let lattice = |layers| g.walls_from(g.wall_lattice(layers), case.rho0, p0, prescribed);
    match &v.wall {
        WallKind::LennardJones(lj) => {
            let u2 = case.velocity_scale * case.velocity_scale;
            let model = LennardJones::new(lj.d_over_umax2 * u2, lj.r0_over_dx * g.dx, lj.n1, lj.n2);
            let rho = lj.density * case.rho0;
            let p = if lj.zero_pressure {
                0.0
            } else {
                v.eos.pressure(rho, case.rho0, c2)
            };
            let mut w = g.walls_with_mass(g.wall_row(lj.spacing), rho, lj.mass, p, prescribed);
            // The mass is in units of ρ₀Δx², whatever the wall density.
            w.mass = lj.mass * case.rho0 * g.dx * g.dx;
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
    summation: bool,
) -> crate::particles::Fluid {
    let mut f = match case.start {
        Start::Lattice => case.geometry.fluid(case.rho0),
        Start::Turned => (case.geometry.turned_fluid(case.rho0))
            .expect("problem::case admits a turned start only where the lattice fits"),
    };
    if let Some(p0) = &case.initial_pressure {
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
    let run = ResolvedRun::new(case, v, options)?;
    Ok(run.executor(case, v, options))
}

impl ResolvedRun {
    /// The executor of the resolved run at t = 0.
    pub fn executor(&self, case: &Case, v: &Variant, options: &RunOptions) -> Executor {
        let (h, c2) = (self.h, self.c2);
        let hi = case.geometry.hi();
        let params = Params {
            h,
            rho0: case.rho0,
            c2,
            nu: case.nu,
            eta2: crate::scheme::viscosity::eta2(v.viscosity_eta, h),
            eos: v.eos,
            delta_sph: v.delta_sph,
            background_pressure: v.tvf_background * c2 * case.rho0,
            gravity: case.body_force.uniform(),
            lo: [0.0, 0.0],
            hi,
            periodic: case.geometry.periodic,
            skin: crate::solver::skin(h, case.velocity_scale, self.dt0),
            implicit_viscosity: self.viscous.is_some(),
        };
        let (mut walls, model) = walls(case, v, self.hdx, c2);
        if v.wall_velocity_linear {
            let (x, y) = (&walls.x, &walls.y);
            walls.plane = adami2012::planes(x, y, [0.0, 0.0], hi, case.geometry.periodic);
        }
        walls.in_continuity = v.wall_continuity != crate::variant::WallContinuity::Excluded;
        let mut fluid = initial_fluid(case, v, options, c2, self.summation);
        if let Some(w) = &options.warm {
            let (eos, rho0) = (v.eos, case.rho0);
            let density = |p: f64| eos.density(p, rho0, c2);
            w.apply(&mut fluid, [0.0, 0.0], hi, self.summation, density);
        }
        let settings = Settings {
            step: self.rule,
            integrator: v.integrator,
            summation: self.summation,
            transport: self.transport,
            body_force: BodyForce::clone(&case.body_force),
            wall_ramp: self.wall_ramp,
            lo: [0.0, 0.0],
            hi,
            periodic: case.geometry.periodic,
            slack: 0.5 * case.dx(),
            rho0: case.rho0,
            density_bound: v.density_bound,
            speed_bound: self.rule.c,
            min_dt: match self.rule.fixed {
                Some(_) => 0.0,
                None => crate::executor::MIN_DT_FRACTION * self.dt0,
            },
            velocity_scale: case.velocity_scale,
            max_steps: step_cap(options, fluid.len()),
            volume: v.volume_correction.then_some(hi[0] * hi[1]),
            warm: options.warm.is_some(),
            viscous: self.viscous,
        };
        let (eos, rho0) = (v.eos, case.rho0);
        let physics = crate::dispatch::physics(v, params, walls, model);
        Executor::new(physics, fluid, settings, move |r| eos.pressure(r, rho0, c2))
    }

    /// Refuses a run that cannot end within the step cap, before any work. The estimate
    /// takes every limit of the rule: the acoustic and viscous ones, and the force limit at
    /// the acceleration scale of the pressure, c²/h (a wall or a blow-up can make it larger).
    pub fn check_cost(&self, case: &Case, options: &RunOptions, particles: usize) -> Result<()> {
        let r = &self.rule;
        let (dt, _) = r.dt(case.velocity_scale, r.c * r.c / r.h);
        let t_end = end_time(case, options);
        let steps = (t_end / dt).ceil();
        let cap = step_cap(options, particles);
        if !(steps <= cap as f64) {
            return Err(Error::InvalidValue {
                key: "steps".into(),
                value: crate::error::short(steps),
                reason: format!(
                    "the run would take about {} steps (Δt = {} s to t = {} s), above the cap of {cap} for {particles} particles (--max-steps raises it)",
                    crate::error::short(steps),
                    crate::error::short(dt),
                    crate::error::short(t_end),
                ),
            });
        }
        Ok(())
    }
}

/// The ramp of the moving walls: the problem's, or none for an impulsive start or where no
/// wall moves (the null test).
pub fn wall_ramp(case: &Case, v: &Variant) -> f64 {
    let moving = case
        .geometry
        .walls
        .iter()
        .flatten()
        .any(|w| *w != [0.0, 0.0]);
    match v.lid_start {
        crate::variant::LidStart::Ramp if moving => case.wall_ramp,
        _ => 0.0,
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
    let c2 = ResolvedRun::new(&case, v, &options)?.c2;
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

    /// docs/physics.md §5: at Re = 1, 40×40, h = Δx, δ = 0.01: c = 0.1 m/s, the viscous limit
    /// 7.81e-6 s sets Δt; at Re = 100, h = 1.3Δx: Δt = 8.1e-5 s (acoustic, at rest).
    #[test]
    fn paper_time_steps() {
        let case = |name| problem::case(problem::lookup(name).unwrap(), 40, None).unwrap();
        let o = RunOptions::default();
        let c = case("cavity-re1");
        let n = ResolvedRun::new(&c, &paper(), &o).unwrap();
        assert!((n.c2.sqrt() - 0.1).abs() < 1e-12);
        assert!((n.rule.fourier * n.h * n.h / c.nu - 7.8125e-6).abs() < 1e-10);
        let c = case("cavity-re100");
        let n = ResolvedRun::new(&c, &paper(), &o).unwrap();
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
