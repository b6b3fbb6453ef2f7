//! The executor: non-generic. It owns the fluid state and drives a boxed [`Physics`]:
//! time integration, the state checks after every step, the steady-state rule and the
//! observer calls, and it says why a run ended.

use serde::Serialize;

use crate::error::Instability;
use crate::particles::Fluid;
use crate::problem::{BodyForce, SteadyRule};
use crate::solver::Physics;

/// The explicit time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Integrator {
    /// Kick–drift–kick (velocity Verlet): v½ = v + ½Δt a(xⁿ); x ← x + Δt v½ (ρ likewise);
    /// a(xⁿ⁺¹, v½); v ← v½ + ½Δt a. One rate evaluation per step.
    KickDriftKick,
    /// Symplectic Euler: v ← v + Δt a(xⁿ, vⁿ), ρ ← ρ + Δt ρ̇; x ← x + Δt vⁿ⁺¹. First order.
    SymplecticEuler,
}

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

/// Everything the executor needs besides the physics and the state.
#[derive(Clone)]
pub struct Settings {
    pub dt: f64,
    pub integrator: Integrator,
    /// ρ comes from summation (else it is integrated from dρ/dt).
    pub summation: bool,
    /// Particles move with the transport velocity (Adami 2013).
    pub transport: bool,
    pub body_force: BodyForce,
    /// Moving walls ramp up over this time (see `Case::wall_ramp`).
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
}

pub struct Executor {
    pub physics: Box<dyn Physics>,
    pub fluid: Fluid,
    pub settings: Settings,
    pub step: u64,
    pub time: f64,
    rates_fresh: bool,
}

fn norm(a: &[[f64; 2]]) -> f64 {
    a.iter()
        .map(|p| p[0] * p[0] + p[1] * p[1])
        .sum::<f64>()
        .sqrt()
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
            rates_fresh: false,
        }
    }

    /// Factor on the prescribed wall velocities at time t: sin²(πt/2T) during the ramp.
    fn wall_factor(&self, t: f64) -> f64 {
        let ramp = self.settings.wall_ramp;
        if t >= ramp {
            1.0
        } else {
            (0.5 * std::f64::consts::PI * t / ramp).sin().powi(2)
        }
    }

    /// Rates at the current state, body force included.
    pub fn compute_rates(&mut self) {
        let factor = self.wall_factor(self.time);
        self.physics.rates(&mut self.fluid, factor);
        if let BodyForce::None = self.settings.body_force {
        } else {
            let f = &mut self.fluid;
            for i in 0..f.len() {
                if let Some(g) = self.settings.body_force.at(f.x[i], f.y[i]) {
                    f.rate[i][0] += g[0];
                    f.rate[i][1] += g[1];
                }
            }
        }
        self.rates_fresh = true;
    }

    fn kick(&mut self, dt: f64) {
        let summation = self.settings.summation;
        let f = &mut self.fluid;
        for i in 0..f.x.len() {
            let r = f.rate[i];
            f.u[i] += dt * r[0];
            f.v[i] += dt * r[1];
            if !summation {
                f.rho[i] += dt * r[2];
            }
        }
    }

    /// ṽ = v + τ â (TVF only), τ being the kick just applied (½Δt in kick–drift–kick, Δt in
    /// symplectic Euler), with â from the last rate evaluation.
    fn set_transport(&mut self, tau: f64) {
        if !self.settings.transport {
            return;
        }
        let f = &mut self.fluid;
        for i in 0..f.x.len() {
            f.ut[i] = f.u[i] + tau * f.rate[i][3];
            f.vt[i] = f.v[i] + tau * f.rate[i][4];
        }
    }

    /// x ← x + Δt v, or Δt ṽ with TVF.
    fn drift(&mut self, dt: f64) {
        let f = &mut self.fluid;
        let (u, v) = if self.settings.transport {
            (&f.ut, &f.vt)
        } else {
            (&f.u, &f.v)
        };
        for i in 0..f.x.len() {
            f.x[i] += dt * u[i];
            f.y[i] += dt * v[i];
        }
    }

    /// Advances one time step and checks the state.
    pub fn advance(&mut self) -> Result<(), Instability> {
        let dt = self.settings.dt;
        match self.settings.integrator {
            Integrator::KickDriftKick => {
                if !self.rates_fresh {
                    self.compute_rates();
                }
                self.kick(0.5 * dt);
                self.set_transport(0.5 * dt);
                self.drift(dt);
                self.compute_rates();
                self.kick(0.5 * dt);
            }
            Integrator::SymplecticEuler => {
                self.compute_rates();
                self.kick(dt);
                self.set_transport(dt);
                self.drift(dt);
                self.rates_fresh = false;
            }
        }
        self.step += 1;
        self.time += dt;
        self.check()
    }

    /// Non-finite values, particles through a wall, density beyond the bound.
    pub fn check(&self) -> Result<(), Instability> {
        let f = &self.fluid;
        let s = &self.settings;
        let (step, time) = (self.step, self.time);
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
                    return Err(Instability::NonFinite {
                        step,
                        time,
                        particle,
                        quantity: q,
                    });
                }
            }
            let (x, y) = (f.x[i], f.y[i]);
            let inside = |c: usize, v: f64| {
                s.periodic[c] || (s.lo[c] - s.slack..=s.hi[c] + s.slack).contains(&v)
            };
            if !inside(0, x) || !inside(1, y) {
                return Err(Instability::LeftDomain {
                    step,
                    time,
                    particle,
                    x,
                    y,
                });
            }
            let deviation = (f.rho[i] / s.rho0 - 1.0).abs();
            if deviation > s.density_bound {
                return Err(Instability::Density {
                    step,
                    time,
                    particle,
                    deviation,
                    bound: s.density_bound,
                });
            }
        }
        Ok(())
    }

    /// Runs until the steady rule is met, the cap is reached or the run fails. Returns how
    /// it ended, the last window's probe means and the last residual.
    pub fn run_steady(
        &mut self,
        rule: SteadyRule,
        probes: &[[f64; 2]],
        observer: &mut dyn FnMut(Progress),
    ) -> (Termination, Option<Vec<[f64; 2]>>, Option<f64>) {
        let dt = self.settings.dt;
        let steps_per_window = (rule.window / dt).ceil().max(1.0) as u64;
        // Each window's probe velocity is the mean of SAMPLES snapshots spread over it, so
        // that particle noise neither stalls the steady rule nor enters the reported profile.
        const SAMPLES: u64 = 10;
        let every = (steps_per_window / SAMPLES).max(1);
        let mut previous: Option<Vec<[f64; 2]>> = None;
        let mut residual = None;
        let termination = 'outer: loop {
            let mut acc = vec![[0.0f64; 2]; probes.len()];
            let mut count = 0usize;
            for s in 1..=steps_per_window {
                if let Err(reason) = self.advance() {
                    break 'outer Termination::Failed { reason };
                }
                if s % every == 0 {
                    let vals = self.physics.sample_velocity(&self.fluid, probes);
                    for (a, w) in acc.iter_mut().zip(vals) {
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
            observer(Progress {
                step: self.step,
                time: self.time,
                t_max: rule.t_max,
                residual,
            });
            if residual.is_some_and(|r| r < rule.tol) && self.time > self.settings.wall_ramp {
                break Termination::Steady;
            }
            if self.time >= rule.t_max {
                break Termination::MaxTime;
            }
        };
        (termination, previous, residual)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, Kernel, QuinticSpline};
    use crate::particles::Walls;
    use crate::scheme::density::{Continuity, DensityForm, SummationTvf};
    use crate::scheme::eos::Eos;
    use crate::scheme::viscosity::{MonaghanLaminar, Morris, Viscosity};
    use crate::scheme::wall::LennardJones;
    use crate::solver::{PairLoop, Params, WallModel};

    /// A jittered lattice with random velocities and densities, no walls, no body force.
    fn blob() -> Fluid {
        let (n, dx) = (12usize, 0.1);
        let mut s = 7u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut f = Fluid {
            mass: 1000.0 * dx * dx,
            ..Default::default()
        };
        for j in 0..n {
            for i in 0..n {
                f.x.push(0.3 + (i as f64 + 0.3 * r()) * dx);
                f.y.push(0.3 + (j as f64 + 0.3 * r()) * dx);
                f.u.push(0.01 * r());
                f.v.push(0.01 * r());
                f.rho.push(1000.0 * (1.0 + 0.01 * r()));
            }
        }
        f.id = (0..(n * n) as u32).collect();
        f
    }

    fn params(h: f64, background_pressure: f64) -> Params {
        Params {
            h,
            rho0: 1000.0,
            c2: 1.0,
            nu: 1e-3,
            eos: Eos::Morris,
            delta_sph: 0.1,
            background_pressure,
            gravity: [0.0, 0.0],
            lo: [0.0, 0.0],
            hi: [2.0, 2.0],
            periodic: [false, false],
            skin: 0.1 * h,
        }
    }

    /// An executor on a fluid without walls in [0, 2]².
    fn exec<K: Kernel, D: DensityForm, V: Viscosity>(
        fluid: Fluid,
        params: Params,
        density_bound: f64,
    ) -> Executor {
        let lj = WallModel::LennardJones(LennardJones::new(1.0, 0.05, 12, 6));
        let physics = Box::new(PairLoop::<K, D, V>::new(params, Walls::default(), lj));
        let settings = Settings {
            dt: 1e-3,
            integrator: Integrator::KickDriftKick,
            summation: D::SUMMATION,
            transport: D::TRANSPORT,
            body_force: BodyForce::None,
            wall_ramp: 0.0,
            lo: [0.0, 0.0],
            hi: [2.0, 2.0],
            periodic: [false, false],
            slack: 0.0,
            rho0: 1000.0,
            density_bound,
        };
        Executor::new(physics, fluid, settings, |r| r)
    }

    fn momentum(f: &Fluid) -> [f64; 2] {
        [
            f.u.iter().sum::<f64>() * f.mass,
            f.v.iter().sum::<f64>() * f.mass,
        ]
    }

    fn conserves<D: DensityForm, V: Viscosity>() {
        // Summation density halves at the blob's free edge, hence the loose density bound.
        let mut ex = exec::<CubicSpline, D, V>(blob(), params(0.13, 1000.0), 0.9);
        let p0 = momentum(&ex.fluid);
        for _ in 0..50 {
            ex.advance().unwrap();
        }
        let p1 = momentum(&ex.fluid);
        let scale = ex.fluid.mass * 0.01 * ex.fluid.len() as f64;
        for c in 0..2 {
            assert!(
                (p1[c] - p0[c]).abs() < 1e-12 * scale,
                "momentum {c}: {} -> {}",
                p0[c],
                p1[c]
            );
        }
    }

    #[test]
    fn pair_forces_conserve_momentum() {
        conserves::<Continuity, Morris>();
        conserves::<Continuity, MonaghanLaminar>();
        // The TVF stress term ½(A_a + A_b)·∇W is antisymmetric in the pair as well.
        conserves::<SummationTvf, Morris>();
    }

    /// The TVF background pressure pushes a displaced particle back towards its lattice site
    /// (a sign error would cluster the particles instead) and leaves an undisturbed interior
    /// lattice particle alone.
    #[test]
    fn transport_velocity_restores_a_displaced_particle() {
        let (n, dx) = (17usize, 0.1);
        let mut f = Fluid {
            mass: 1000.0 * dx * dx,
            ..Default::default()
        };
        for j in 0..n {
            for i in 0..n {
                f.x.push(0.3 + i as f64 * dx);
                f.y.push(0.3 + j as f64 * dx);
            }
        }
        let centre = n * n / 2;
        f.x[centre] += 0.2 * dx;
        f.u = vec![0.0; n * n];
        f.v = vec![0.0; n * n];
        f.rho = vec![1000.0; n * n];
        f.id = (0..(n * n) as u32).collect();
        let mut ex = exec::<QuinticSpline, SummationTvf, Morris>(f, params(dx, 1000.0), 0.5);
        ex.compute_rates();
        let f = &ex.fluid;
        let at = |id: u32| f.id.iter().position(|&k| k == id).unwrap();
        let r = f.rate[at(centre as u32)];
        assert!(
            r[3] < 0.0 && r[4].abs() < 1e-9 * r[3].abs(),
            "displaced: {r:?}"
        );
        // Four rows below the centre: beyond the quintic support (3h) of both the displaced
        // particle and the free edge, so nothing acts on it.
        let quiet = f.rate[at((centre - 4 * n) as u32)];
        assert!(
            quiet[3].hypot(quiet[4]) < 1e-3 * r[3].abs(),
            "quiet: {quiet:?}"
        );
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let go = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut ex =
                    exec::<CubicSpline, Continuity, Morris>(blob(), params(0.13, 0.0), 0.5);
                for _ in 0..20 {
                    ex.advance().unwrap();
                }
                ex.fluid.u.clone()
            })
        };
        assert_eq!(go(1), go(2));
    }
}
