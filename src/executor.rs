//! The executor: non-generic. It owns the fluid state and drives a boxed [`Physics`]: the
//! step size, the time integration and the hard checks after every step. What a run does
//! with it (steady windows, a fixed end, scored checkpoints) is in `driver`.
//!
//! Length: one type and its step, whose parts (step size, integration, the hard checks)
//! share the executor's state; apart they would pass that state back and forth.

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::Failure;
use crate::particles::{Fluid, Span};
use crate::problem::BodyForce;
use crate::solver::viscous::SolveRequest;
use crate::solver::{Physics, PAR_MIN};

/// The explicit time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Integrator {
    /// Kick–drift–kick with lagged rates: v½ = vⁿ + ½Δt aⁿ, x ← x + Δt v½ (ρ likewise),
    /// then a(xⁿ⁺¹, v½, ρ½), vⁿ⁺¹ = v½ + ½Δt a. One rate evaluation per step. The rates
    /// see the half-step velocity and density, not vⁿ⁺¹ and ρⁿ⁺¹, so for the viscous and
    /// continuity terms (which depend on v and ρ) the scheme is first order, not velocity
    /// Verlet (which it is only for forces that depend on x alone). PySPH's
    /// `TransportVelocityStep` is this scheme.
    KdkLagged,
    /// Symplectic Euler: v ← v + Δt a(xⁿ, vⁿ), ρ ← ρ + Δt ρ̇; x ← x + Δt vⁿ⁺¹. First order.
    SymplecticEuler,
    /// Monaghan's predictor–corrector (midpoint): y½ = yⁿ + ½Δt f(yⁿ), yⁿ⁺¹ = yⁿ + Δt f(y½)
    /// for y = (x, v, ρ). Two rate evaluations per step; second order in every term
    /// (docs/physics.md §8; PySPH's two-stage `WCSPHStep` is the same scheme).
    PredictorCorrector,
}

impl Integrator {
    /// Rate evaluations per step (the cost of a step relative to the others).
    pub fn evaluations(self) -> u32 {
        match self {
            Integrator::PredictorCorrector => 2,
            _ => 1,
        }
    }
}

/// How the step size is chosen, every step, from the current state:
/// Δt = min(C_a h/(c + max|v|), Fo h²/ν, C_f min_a √(h/|a_a|)), with |a_a| each particle's
/// total acceleration from the last rate evaluation; or a fixed Δt.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StepRule {
    /// Acoustic CFL number C_a = cΔt/h.
    pub cfl: f64,
    /// Fourier number Fo = νΔt/h² of the viscous limit (already fitted to the operator).
    pub fourier: f64,
    /// Coefficient C_f of the force limit.
    pub force: f64,
    /// A fixed step (seconds), overriding the rule.
    pub fixed: Option<f64>,
    pub h: f64,
    pub c: f64,
    pub nu: f64,
    /// The viscous term is stepped implicitly: no viscous limit.
    pub implicit: bool,
}

impl StepRule {
    /// The three limits at a largest speed `vmax` and acceleration `amax`: acoustic,
    /// viscous (infinite with the implicit step), force (infinite without an acceleration).
    pub fn limits(&self, vmax: f64, amax: f64) -> [f64; 3] {
        [
            self.cfl * self.h / (self.c + vmax),
            match self.implicit {
                true => f64::INFINITY,
                false => self.fourier * self.h * self.h / self.nu,
            },
            if amax > 0.0 {
                self.force * (self.h / amax).sqrt()
            } else {
                f64::INFINITY
            },
        ]
    }

    /// The step and the limit that set it (0 acoustic, 1 viscous, 2 force), or the fixed
    /// step: the one formula of the step size.
    pub fn dt(&self, vmax: f64, amax: f64) -> (f64, usize) {
        if let Some(dt) = self.fixed {
            return (dt, 0);
        }
        self.limits(vmax, amax)
            .into_iter()
            .enumerate()
            .fold(
                (f64::INFINITY, 0),
                |m, (k, d)| if d < m.0 { (d, k) } else { m },
            )
    }
}

/// Step sizes taken so far.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct StepStats {
    pub min: f64,
    pub max: f64,
    pub sum: f64,
    /// Steps whose size the acoustic, viscous or force limit set.
    pub acoustic: u64,
    pub viscous: u64,
    pub force: u64,
    /// Krylov iterations of the implicit viscous step: in all, and at most in one step.
    pub viscous_iterations: u64,
    pub viscous_max_iterations: u64,
}

/// The implicit viscous step: v^{n+1} = v_E + θΔt (L v^{n+1} − L vⁿ), where v_E is the
/// explicit step with the viscous acceleration held at L vⁿ, i.e. the θ-method on the viscous
/// term beside the explicit integrator (an IMEX step; Ascher, Ruuth & Wetton 1995). θ = 1 is
/// backward Euler, θ = ½ Crank–Nicolson. A steady state satisfies a + L v = 0 for any θ and
/// Δt, so steady results do not depend on the step.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct ImplicitViscosity {
    pub theta: f64,
    /// Relative residual ‖r‖/‖b‖ at which the solve stops, and its iteration cap.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Only where the Fourier limit would bind at rest (`viscous_step = "auto"`).
    #[serde(default)]
    pub only_where_binding: bool,
}

/// Everything the executor needs besides the physics and the state.
#[derive(Clone)]
pub struct Settings {
    pub step: StepRule,
    pub integrator: Integrator,
    /// ρ comes from summation (else it is integrated from dρ/dt).
    pub summation: bool,
    /// Particles move with the transport velocity (Adami 2013).
    pub transport: bool,
    pub body_force: BodyForce,
    /// Factor on the prescribed wall velocities: sin²(πt/2T) during a ramp of this T.
    pub wall_ramp: f64,
    /// The fluid region; a particle further than `slack` outside it along a non-periodic
    /// axis has crossed a wall.
    pub lo: [f64; 2],
    pub hi: [f64; 2],
    pub periodic: [bool; 2],
    pub slack: f64,
    pub rho0: f64,
    /// A run stops once some |ρ/ρ₀ − 1| exceeds this.
    pub density_bound: f64,
    /// ... or some speed exceeds this (in m/s; the sound speed).
    pub speed_bound: f64,
    /// ... or the step falls below this (seconds): the force limit at an acceleration no
    /// flow here reaches, 10⁻⁴ of the acoustic and viscous limits at rest.
    pub min_dt: f64,
    /// Velocity scale U, to report speeds in units of it.
    pub velocity_scale: f64,
    /// No run takes more steps than this.
    pub max_steps: u64,
    /// With an integrated density: the fluid's area, to which the particle volumes m/ρ are
    /// scaled back after every step (`density_correction = "volume"`), or None.
    pub volume: Option<f64>,
    /// The run began from a coarser run's end state (`run::WarmState`).
    pub warm: bool,
    /// The implicit viscous step (None: the viscous term is in the explicit rates).
    pub viscous: Option<ImplicitViscosity>,
}

/// The smallest step, as a fraction of the acoustic and viscous limits at rest.
pub const MIN_DT_FRACTION: f64 = 1e-4;

pub struct Executor {
    pub physics: Box<dyn Physics>,
    pub fluid: Fluid,
    pub settings: Settings,
    pub step: u64,
    pub time: f64,
    pub stats: StepStats,
    rates_fresh: bool,
}

impl Executor {
    /// `fluid` at its initial state; the rate and pressure arrays are set up here.
    pub fn new(
        physics: Box<dyn Physics>,
        mut fluid: Fluid,
        settings: Settings,
        pressure: impl Fn(f64) -> f64,
    ) -> Self {
        let n = fluid.len();
        fluid.rate.resize(n, [0.0; 5]);
        if settings.transport {
            (fluid.ut, fluid.vt) = (fluid.u.clone(), fluid.v.clone());
        }
        fluid.p = fluid.rho.iter().map(|&r| pressure(r)).collect();
        Self {
            physics,
            fluid,
            settings,
            step: 0,
            time: 0.0,
            stats: StepStats {
                min: f64::INFINITY,
                ..Default::default()
            },
            rates_fresh: false,
        }
    }

    fn wall_factor(&self, t: f64) -> f64 {
        let ramp = self.settings.wall_ramp;
        if t >= ramp {
            1.0
        } else {
            (0.5 * std::f64::consts::PI * t / ramp).sin().powi(2)
        }
    }

    /// Rates at the current state and time `t` (for the wall velocities), body force
    /// included.
    fn rates_at(&mut self, t: f64) {
        let factor = self.wall_factor(t);
        self.physics.rates(&mut self.fluid, factor);
        match &self.settings.body_force {
            BodyForce::None => {}
            BodyForce::Uniform(g) => over_spans(&mut self.fluid, |s| {
                for r in s.rate.iter_mut() {
                    r[0] += g[0];
                    r[1] += g[1];
                }
            }),
            BodyForce::Field(field) => over_spans(&mut self.fluid, |s| field.add(s.x, s.y, s.rate)),
        }
        self.rates_fresh = true;
    }

    /// Rates at the current state.
    pub fn compute_rates(&mut self) {
        self.rates_at(self.time);
    }

    /// The next step size by the rule, and which limit set it (0 acoustic, 1 viscous, 2 force).
    pub fn step_size(&mut self) -> (f64, usize) {
        let r = self.settings.step;
        if r.fixed.is_some() {
            return r.dt(0.0, 0.0);
        }
        if !self.rates_fresh {
            self.compute_rates();
        }
        let (vmax, amax) = speed_and_acceleration(&self.fluid);
        r.dt(vmax, amax)
    }

    /// The kick `k`, if any (see [`kick`]), then whether every particle passes every check
    /// of [`Executor::first_failure`], in one pass.
    fn kick_check(&mut self, k: Option<f64>) -> bool {
        let (summation, s) = (self.settings.summation, &self.settings);
        all_spans(&mut self.fluid, |mut span| {
            if let Some(k) = k {
                kick(&mut span, k, summation);
            }
            passes(&span, s)
        })
    }

    /// The kick `k`, then the drift `(tau, d)` (see [`drift`]), in one pass: each
    /// particle's drift reads only its own kicked velocity.
    fn kick_drift(&mut self, k: f64, tau: f64, d: f64) {
        let (summation, transport) = (self.settings.summation, self.settings.transport);
        over_spans(&mut self.fluid, |mut s| {
            kick(&mut s, k, summation);
            drift(&mut s, tau, d, transport);
        });
    }

    /// The drift `(tau, d)`, then the kick `k`, in one pass.
    fn drift_kick(&mut self, tau: f64, d: f64, k: f64) {
        let (summation, transport) = (self.settings.summation, self.settings.transport);
        over_spans(&mut self.fluid, |mut s| {
            drift(&mut s, tau, d, transport);
            kick(&mut s, k, summation);
        });
    }

    /// One predictor–corrector step (see [`Integrator::PredictorCorrector`]). With the
    /// transport velocity the particles move with ṽ = v + ½Δt â at each stage.
    fn midpoint(&mut self, dt: f64) {
        if !self.rates_fresh {
            self.compute_rates();
        }
        // yⁿ by particle id: the predictor's rate evaluation may re-sort the fluid.
        let f = &self.fluid;
        let by_id = |a: &[f64]| {
            let mut out = vec![0.0; a.len()];
            for (k, &id) in f.id.iter().enumerate() {
                out[id as usize] = a[k];
            }
            out
        };
        let y0 = [
            by_id(&f.x),
            by_id(&f.y),
            by_id(&f.u),
            by_id(&f.v),
            by_id(&f.rho),
        ];
        // Predictor: y½ = yⁿ + ½Δt f(yⁿ).
        self.drift_kick(0.5 * dt, 0.5 * dt, 0.5 * dt);
        self.rates_at(self.time + 0.5 * dt);
        // Corrector: yⁿ⁺¹ = yⁿ + Δt f(y½). A rebuild of the lists in the predictor's rate
        // evaluation may have wrapped y½ by a period; yⁿ⁺¹ keeps that wrap, so that the
        // lists (built at the wrapped y½) still hold each particle's neighbours.
        let (tvf, summation) = (self.settings.transport, self.settings.summation);
        let implicit = self.settings.viscous.is_some();
        let s = &self.settings;
        let period = |c: usize| s.periodic[c].then(|| s.hi[c] - s.lo[c]);
        let wrap = |now: f64, before: f64, c: usize| {
            period(c).map_or(0.0, |l| ((now - before) / l).round() * l)
        };
        let f = &mut self.fluid;
        for k in 0..f.len() {
            let (id, r) = (f.id[k] as usize, f.rate[k]);
            let (tu, tv) = if tvf {
                (f.u[k] + 0.5 * dt * r[3], f.v[k] + 0.5 * dt * r[4])
            } else {
                (f.u[k], f.v[k])
            };
            let (sx, sy) = (wrap(f.x[k], y0[0][id], 0), wrap(f.y[k], y0[1][id], 1));
            f.x[k] = y0[0][id] + dt * tu + sx;
            f.y[k] = y0[1][id] + dt * tv + sy;
            if implicit {
                f.u[k] = y0[2][id] + dt * (r[0] + f.visc_u[k]);
                f.v[k] = y0[3][id] + dt * (r[1] + f.visc_v[k]);
            } else {
                f.u[k] = y0[2][id] + dt * r[0];
                f.v[k] = y0[3][id] + dt * r[1];
            }
            if !summation {
                f.rho[k] = y0[4][id] + dt * r[2];
            }
        }
        self.rates_fresh = false;
    }

    /// Advances one step of size `dt` and checks the state.
    pub fn advance_by(&mut self, dt: f64) -> Result<(), Failure> {
        if self.settings.viscous.is_some() && self.fluid.visc_u.len() != self.fluid.len() {
            // L v⁰, held through the first step.
            let _ = self.physics.viscous(&mut self.fluid, None);
        }
        match self.settings.integrator {
            Integrator::KdkLagged => {
                if !self.rates_fresh {
                    self.compute_rates();
                }
                self.kick_drift(0.5 * dt, 0.5 * dt, dt);
                self.rates_at(self.time + dt);
            }
            Integrator::SymplecticEuler => {
                if !self.rates_fresh {
                    self.compute_rates();
                }
                self.kick_drift(dt, dt, dt);
                self.rates_fresh = false;
            }
            Integrator::PredictorCorrector => self.midpoint(dt),
        }
        if let Some(area) = self.settings.volume.filter(|_| !self.settings.summation) {
            self.conserve_volume(area);
        }
        // The last kick of KDK and the state check in one pass.
        let last_kick = match self.settings.integrator {
            Integrator::KdkLagged => Some(0.5 * dt),
            _ => None,
        };
        let pass = match self.settings.viscous {
            None => self.kick_check(last_kick),
            Some(step) => {
                self.implicit_viscous(dt, last_kick, step)?;
                self.kick_check(None)
            }
        };
        self.step += 1;
        self.time += dt;
        let s = &mut self.stats;
        (s.min, s.max, s.sum) = (s.min.min(dt), s.max.max(dt), s.sum + dt);
        if pass {
            Ok(())
        } else {
            self.first_failure()
        }
    }

    /// The implicit viscous step at the end of a step of size `dt` (see
    /// [`ImplicitViscosity`]): the explicit step's last kick `k`, if any, then v_E − θΔt L vⁿ
    /// as the right-hand side (the solve starts from v_E).
    fn implicit_viscous(
        &mut self,
        dt: f64,
        k: Option<f64>,
        step: ImplicitViscosity,
    ) -> Result<(), Failure> {
        let (summation, s) = (self.settings.summation, step.theta * dt);
        over_spans(&mut self.fluid, |mut span| {
            if let Some(k) = k {
                kick(&mut span, k, summation);
            }
            for i in 0..span.u.len() {
                span.u[i] -= s * span.visc_u[i];
                span.v[i] -= s * span.visc_v[i];
            }
        });
        let request = SolveRequest {
            s,
            tolerance: step.tolerance,
            max_iterations: step.max_iterations,
        };
        match self.physics.viscous(&mut self.fluid, Some(request)) {
            Ok(info) => {
                let st = &mut self.stats;
                st.viscous_iterations += info.iterations as u64;
                st.viscous_max_iterations = st.viscous_max_iterations.max(info.iterations as u64);
                Ok(())
            }
            Err(e) => Err(Failure::ViscousSolve {
                step: self.step + 1,
                time: self.time + dt,
                iterations: e.iterations,
                residual: e.residual,
                tolerance: step.tolerance,
            }),
        }
    }

    /// Scales every density by one factor so that the particle volumes fill `area`:
    /// Σ m/ρ_a = A. The box holds its mass and its area, so the mean density is M/A exactly;
    /// the integrated continuity equation lets it drift (its wall sums and the transport
    /// velocity do not cancel over the fluid), and the drift reaches every pressure.
    fn conserve_volume(&mut self, area: f64) {
        let f = &mut self.fluid;
        let volume: f64 = f.rho.iter().map(|&r| f.mass / r).sum();
        let k = volume / area;
        if k.is_finite() && k > 0.0 {
            f.rho.iter_mut().for_each(|r| *r *= k);
        }
    }

    /// Advances one step by the step rule.
    pub fn advance(&mut self) -> Result<(), Failure> {
        let (dt, k) = self.step_size();
        self.count_limit(k);
        self.advance_by(dt)
    }

    fn count_limit(&mut self, k: usize) {
        let s = &mut self.stats;
        match k {
            0 => s.acoustic += 1,
            1 => s.viscous += 1,
            _ => s.force += 1,
        }
    }

    /// Steps until `t_end` (the last step shortened to land on it), calling `each` after
    /// every step (which may stop the run with a failure it sees). Stops with a failure, or
    /// when the step cap is reached.
    pub fn advance_until(
        &mut self,
        t_end: f64,
        each: &mut dyn FnMut(&mut Executor) -> Result<(), Failure>,
    ) -> Result<(), Failure> {
        // Below this, t_end counts as reached (round-off of the sum of steps).
        let eps = 1e-12 * t_end.abs().max(f64::MIN_POSITIVE);
        while self.time < t_end - eps {
            if self.step >= self.settings.max_steps {
                return Err(Failure::StepCap {
                    cap: self.settings.max_steps,
                    time: self.time,
                });
            }
            let (dt, k) = self.step_size();
            if dt < self.settings.min_dt {
                return Err(Failure::StepCollapse {
                    step: self.step,
                    time: self.time,
                    dt,
                    ratio: dt / (self.settings.min_dt / MIN_DT_FRACTION),
                });
            }
            self.count_limit(k);
            let dt = dt.min(t_end - self.time);
            self.advance_by(dt)?;
            each(self)?;
        }
        Ok(())
    }

    /// The first particle that fails a check, in particle order, as a failure: non-finite
    /// values, particles through a wall, density or speed beyond the bounds. A branch-free
    /// pass over the particles ([`passes`], after every step) finds whether any fails; only
    /// then does this look for the first one in order, and say why.
    fn first_failure(&self) -> Result<(), Failure> {
        let f = &self.fluid;
        let s = &self.settings;
        let (step, time) = (self.step, self.time);
        let vb2 = s.speed_bound * s.speed_bound;
        for i in 0..f.len() {
            let particle = f.id[i];
            for (q, val) in [
                ("x", f.x[i]),
                ("y", f.y[i]),
                ("u", f.u[i]),
                ("v", f.v[i]),
                ("rho", f.rho[i]),
            ] {
                if !val.is_finite() {
                    return Err(Failure::NonFinite {
                        step,
                        time,
                        particle,
                        quantity: q.into(),
                    });
                }
            }
            let (x, y) = (f.x[i], f.y[i]);
            let inside = |c: usize, v: f64| {
                s.periodic[c] || (s.lo[c] - s.slack..=s.hi[c] + s.slack).contains(&v)
            };
            if !inside(0, x) || !inside(1, y) {
                return Err(Failure::LeftDomain {
                    step,
                    time,
                    particle,
                    x,
                    y,
                });
            }
            let deviation = (f.rho[i] / s.rho0 - 1.0).abs();
            if deviation > s.density_bound {
                return Err(Failure::Density {
                    step,
                    time,
                    particle,
                    deviation,
                    bound: s.density_bound,
                });
            }
            let v2 = f.u[i] * f.u[i] + f.v[i] * f.v[i];
            if v2 > vb2 {
                return Err(Failure::Velocity {
                    step,
                    time,
                    particle,
                    speed: v2.sqrt() / s.velocity_scale,
                    bound: s.speed_bound / s.velocity_scale,
                });
            }
        }
        Ok(())
    }

    /// Velocities at points (fluid interpolation, see `Physics::sample_velocity`).
    pub fn sample(&self, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        self.physics.sample_velocity(&self.fluid, points)
    }

    /// Kinetic energy per unit mass, ½ Σ|v|²/N.
    pub fn kinetic_energy(&self) -> f64 {
        let f = &self.fluid;
        0.5 * (0..f.len())
            .map(|i| f.u[i] * f.u[i] + f.v[i] * f.v[i])
            .sum::<f64>()
            / f.len().max(1) as f64
    }
}

/// `each` over the fluid in spans of `PAR_MIN` particles: in parallel when there are
/// several, serially (no hand-off to the pool) when there is one.
fn over_spans(f: &mut Fluid, each: impl Fn(Span) + Sync + Send) {
    let spans = f.spans(PAR_MIN);
    if spans.len() == 1 {
        spans.into_iter().for_each(each);
    } else {
        spans.into_par_iter().for_each(each);
    }
}

/// Whether `each` holds on every span of the fluid (see [`over_spans`]). Every span is
/// visited, however many fail, as `each` may also update it.
fn all_spans(f: &mut Fluid, each: impl Fn(Span) -> bool + Sync + Send) -> bool {
    let spans = f.spans(PAR_MIN);
    if spans.len() == 1 {
        spans.into_iter().map(each).fold(true, |a, b| a & b)
    } else {
        spans
            .into_par_iter()
            .map(each)
            .reduce(|| true, |a, b| a & b)
    }
}

/// v += k a, and ρ += k ρ̇ without summation; a includes the implicit step's L v where
/// the rates leave the viscous term out.
fn kick(s: &mut Span, k: f64, summation: bool) {
    if s.visc_u.is_empty() {
        for ((u, v), r) in s.u.iter_mut().zip(s.v.iter_mut()).zip(s.rate.iter()) {
            *u += k * r[0];
            *v += k * r[1];
        }
    } else {
        for i in 0..s.u.len() {
            s.u[i] += k * (s.rate[i][0] + s.visc_u[i]);
            s.v[i] += k * (s.rate[i][1] + s.visc_v[i]);
        }
    }
    if !summation {
        for (rho, r) in s.rho.iter_mut().zip(s.rate.iter()) {
            *rho += k * r[2];
        }
    }
}

/// ṽ = v + τ â (TVF only, â from the last rate evaluation), then x += d ṽ (or d v).
fn drift(s: &mut Span, tau: f64, d: f64, transport: bool) {
    let xy = s.x.iter_mut().zip(s.y.iter_mut());
    let uv = s.u.iter().zip(s.v.iter());
    if transport {
        let t = s.ut.iter_mut().zip(s.vt.iter_mut());
        for (((x, y), (ut, vt)), ((u, v), r)) in xy.zip(t).zip(uv.zip(s.rate.iter())) {
            *ut = u + tau * r[3];
            *vt = v + tau * r[4];
            *x += d * *ut;
            *y += d * *vt;
        }
    } else {
        for ((x, y), (u, v)) in xy.zip(uv) {
            *x += d * u;
            *y += d * v;
        }
    }
}

/// max |v| and max |a| (a from the last rate evaluation), in parallel above `PAR_MIN`.
/// A maximum is exact in any order, and `>` skips a NaN as `f64::max` did.
fn speed_and_acceleration(f: &Fluid) -> (f64, f64) {
    let part = |r: Range<usize>| {
        let (mut v2, mut a2) = (0.0f64, 0.0f64);
        for i in r {
            let s = f.u[i] * f.u[i] + f.v[i] * f.v[i];
            let a = &f.rate[i];
            let q = a[0] * a[0] + a[1] * a[1];
            v2 = if s > v2 { s } else { v2 };
            a2 = if q > a2 { q } else { a2 };
        }
        (v2, a2)
    };
    let max2 = |p: (f64, f64), q: (f64, f64)| (p.0.max(q.0), p.1.max(q.1));
    let (v2, a2) = over_ranges(f.len(), part, max2, (0.0, 0.0));
    (v2.sqrt(), a2.sqrt())
}

/// `part` over ranges of at most `PAR_MIN` particles, combined by `join`: in parallel when
/// there are several, serially (no hand-off to the pool) when there is one.
fn over_ranges<T: Send>(
    n: usize,
    part: impl Fn(Range<usize>) -> T + Sync + Send,
    join: impl Fn(T, T) -> T + Sync + Send,
    id: T,
) -> T
where
    T: Copy + Sync,
{
    if n <= PAR_MIN {
        return part(0..n);
    }
    (0..n.div_ceil(PAR_MIN))
        .into_par_iter()
        .map(|c| part(c * PAR_MIN..((c + 1) * PAR_MIN).min(n)))
        .reduce(|| id, &join)
}

/// Whether every particle of a span passes every check of `Executor::first_failure`. Each
/// comparison is written so that a NaN fails it, so `true` here means no failure there.
fn passes(f: &Span, s: &Settings) -> bool {
    let vb2 = s.speed_bound * s.speed_bound;
    let bound = |c: usize| {
        if s.periodic[c] {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (s.lo[c] - s.slack, s.hi[c] + s.slack)
        }
    };
    let (bx, by) = (bound(0), bound(1));
    let mut ok = true;
    for i in 0..f.x.len() {
        let (x, y, u, v, rho) = (f.x[i], f.y[i], f.u[i], f.v[i], f.rho[i]);
        let finite = x.is_finite() & y.is_finite() & u.is_finite() & v.is_finite();
        let inside = (bx.0 <= x) & (x <= bx.1) & (by.0 <= y) & (y <= by.1);
        let dense = (rho / s.rho0 - 1.0).abs() <= s.density_bound;
        ok &= finite & rho.is_finite() & inside & dense & (u * u + v * v <= vb2);
    }
    ok
}
