//! Scenes: geometry, physical parameters, steady-state rule and reference of each case.

mod cavity;
mod stokes_mms;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::particles::{Fluid, Walls};

pub use cavity::{cavity_reference, CavityReference};

/// The cases the harness knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
pub enum Scene {
    /// Stokes manufactured solution on the unit square (paper §III, corrected).
    #[value(name = "stokes-mms")]
    StokesMms,
    /// Shear-driven cavity at Re = 1 (paper Figs. 3–5).
    #[value(name = "cavity-re1")]
    CavityRe1,
    /// Shear-driven cavity at Re = 100 against Ghia et al. 1982 (paper Figs. 6–7).
    #[value(name = "cavity-re100")]
    CavityRe100,
}

impl Scene {
    pub const ALL: [Scene; 3] = [Scene::StokesMms, Scene::CavityRe1, Scene::CavityRe100];

    pub fn name(self) -> &'static str {
        match self {
            Scene::StokesMms => "stokes-mms",
            Scene::CavityRe1 => "cavity-re1",
            Scene::CavityRe100 => "cavity-re100",
        }
    }
}

/// When a run counts as steady: the relative change r = ‖s̄ₖ − s̄ₖ₋₁‖ / ‖s̄ₖ‖ between the
/// means s̄ₖ of the probe velocities over consecutive windows of length τ (10 snapshots each;
/// the probes are the reference points on both centrelines) falls below `tol`; `t_max` caps
/// it. The reported profiles are the last window's means.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SteadyRule {
    pub window: f64,
    pub tol: f64,
    pub t_max: f64,
    /// The lid speed rises as sin²(πt/2T) over this time T (0: impulsive start). An impulsive
    /// start sends a pressure wave of Δρ/ρ ≈ U/c = 0.1 into the lid corners, which alone
    /// crosses the density bound; the steady state does not depend on the ramp. The steady
    /// rule is only checked once the ramp is over.
    pub lid_ramp: f64,
}

/// Lid-speed factor at time t for a sin² ramp of duration `ramp`.
pub fn lid_factor(t: f64, ramp: f64) -> f64 {
    if t >= ramp {
        1.0
    } else {
        (0.5 * std::f64::consts::PI * t / ramp).sin().powi(2)
    }
}

/// Physical set-up of a scene at one resolution.
#[derive(Clone, Debug, Serialize)]
pub struct SceneConfig {
    pub scene: Scene,
    pub nx: usize,
    pub length: f64,
    pub dx: f64,
    pub rho0: f64,
    pub nu: f64,
    /// Velocity scale U₀: the lid speed, or max|u| of the manufactured solution.
    pub u_scale: f64,
    /// Lid speed (0 when no wall moves).
    pub lid_speed: f64,
    /// max |F| of the body force (for c² and the force time-step limit).
    pub force_max: f64,
    /// Amplitude A of the manufactured field u = A (f f', −f f').
    pub mms_amplitude: f64,
    /// The paper's h/Δx for this case.
    pub default_h_over_dx: f64,
    pub steady: SteadyRule,
}

/// Which wall velocity enters the continuity sum (the paper does not say).
///
/// `Prescribed` uses the lid speed on lid particles. Because those particles do not move,
/// the sum Σ m_b v_ab·∇W over the lid row does not cancel where the row ends, and the two
/// fluid particles in the top corners are compressed (or expanded) at a rate ~ ρU/h from the
/// first step: measured, a 10 % density deviation in under 20 steps at nx = 20.
/// `Kinematic` uses the wall particles' actual velocity, zero, so the lid adds no spurious
/// divergence; the prescribed velocity still drives the viscous sum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WallContinuity {
    #[default]
    Kinematic,
    Prescribed,
}

/// Smallest resolution accepted: below it the kernel support spans the box.
pub const MIN_NX: usize = 8;
/// Largest accepted (memory and time stay sane on a 2-core machine).
pub const MAX_NX: usize = 1024;

impl SceneConfig {
    pub fn new(scene: Scene, nx: usize) -> Result<Self> {
        if !(MIN_NX..=MAX_NX).contains(&nx) {
            return Err(Error::InvalidValue {
                key: "nx".into(),
                value: nx.to_string(),
                reason: format!("allowed range is {MIN_NX}..={MAX_NX}"),
            });
        }
        Ok(match scene {
            Scene::StokesMms => stokes_mms::config(nx),
            Scene::CavityRe1 => cavity::config(scene, nx, 1.0),
            Scene::CavityRe100 => cavity::config(scene, nx, 100.0),
        })
    }

    /// Reynolds number U₀L/ν.
    pub fn reynolds(&self) -> f64 {
        self.u_scale * self.length / self.nu
    }

    /// Replaces ν so that U₀L/ν = `re` (used by `run --re`).
    pub fn with_reynolds(mut self, re: f64) -> Result<Self> {
        if !(re.is_finite() && re > 0.0) {
            return Err(Error::InvalidValue {
                key: "re".into(),
                value: re.to_string(),
                reason: "must be a finite number > 0 (the viscosity must be positive)".into(),
            });
        }
        self.nu = self.u_scale * self.length / re;
        if self.scene == Scene::StokesMms {
            self.force_max = stokes_mms::force_max(self.nu, self.mms_amplitude, self.length);
        }
        Ok(self)
    }

    /// Fluid on the lattice ((i + ½)Δx, (j + ½)Δx) at rest with ρ = ρ₀.
    pub fn fluid(&self) -> Fluid {
        let n = self.nx * self.nx;
        let mut f = Fluid {
            mass: self.rho0 * self.dx * self.dx,
            ..Default::default()
        };
        for j in 0..self.nx {
            for i in 0..self.nx {
                f.x.push((i as f64 + 0.5) * self.dx);
                f.y.push((j as f64 + 0.5) * self.dx);
            }
        }
        f.u = vec![0.0; n];
        f.v = vec![0.0; n];
        f.rho = vec![self.rho0; n];
        f.id = (0..n as u32).collect();
        f
    }

    /// One row of wall particles on the box at spacing Δx/2 (8·nx of them: 320 for 40×40,
    /// as in the paper), each of mass ρ₀Δx² and fixed density ρ₀ as in Liu & Liu's
    /// `virt_part`. Lid particles (y = L, 0 < x < L) move at the lid speed; the two top
    /// corners stay at rest.
    pub fn walls(&self, pressure_of_rho0: f64, continuity: WallContinuity) -> Walls {
        let per_side = 2 * self.nx;
        let s = 0.5 * self.dx;
        let l = self.length;
        let mut w = Walls {
            mass: self.rho0 * self.dx * self.dx,
            ..Default::default()
        };
        for k in 0..per_side {
            let t = k as f64 * s;
            for (x, y) in [(t, 0.0), (l, t), (l - t, l), (0.0, l - t)] {
                w.x.push(x);
                w.y.push(y);
                let lid = y == l && x > 0.0 && x < l;
                w.up.push(if lid { self.lid_speed } else { 0.0 });
                w.vp.push(0.0);
            }
        }
        self.finish_walls(w, pressure_of_rho0, continuity)
    }

    /// `layers` rows of dummy particles on the fluid lattice outside each wall, corners
    /// filled (Adami, Hu & Adams 2012). The particles above the lid (y > L, 0 < x < L) carry
    /// the lid speed; the corner blocks stay at rest (PySPH's cavity moves them too; at rest
    /// they reached the steady state sooner in a measured nx = 20 run, 8 against 14 L/U).
    pub fn dummy_walls(
        &self,
        layers: usize,
        pressure_of_rho0: f64,
        continuity: WallContinuity,
    ) -> Walls {
        let (nx, dx, l) = (self.nx as i64, self.dx, self.length);
        let nl = layers as i64;
        let mut w = Walls {
            mass: self.rho0 * dx * dx,
            ..Default::default()
        };
        for j in -nl..nx + nl {
            for i in -nl..nx + nl {
                if (0..nx).contains(&i) && (0..nx).contains(&j) {
                    continue;
                }
                let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                w.x.push(x);
                w.y.push(y);
                let lid = y > l && x > 0.0 && x < l;
                w.up.push(if lid { self.lid_speed } else { 0.0 });
                w.vp.push(0.0);
            }
        }
        self.finish_walls(w, pressure_of_rho0, continuity)
    }

    /// Fills the derived wall arrays once positions and prescribed velocities are set: the
    /// reference state ρ₀, P(ρ₀), and the velocities the sums see.
    fn finish_walls(
        &self,
        mut w: Walls,
        pressure_of_rho0: f64,
        continuity: WallContinuity,
    ) -> Walls {
        let n = w.x.len();
        w.continuity_prescribed = continuity == WallContinuity::Prescribed;
        (w.u, w.v, w.uc, w.vc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        w.set_factor(1.0);
        w.rho = vec![self.rho0; n];
        w.p = vec![pressure_of_rho0; n];
        w
    }

    /// Sound speed² by Morris' rule (paper eq. 4 with its missing squares restored,
    /// erratum 6): c² = max(U₀²/δ, νU₀/(Lδ), FL/δ).
    pub fn sound_speed2(&self, delta: f64) -> f64 {
        self.sound_speed2_with(delta, self.length)
    }

    /// The same rule with the viscous term's length ℓ given: c² = max(U₀²/δ, νU₀/(ℓδ), FL/δ).
    /// With ℓ = h (`sound_speed = "morris-local"`) it also bounds the viscous stress μU/h next
    /// to the lid corners, where the Stokes pressure is singular (p ~ μU/r): with ℓ = L at
    /// Re = 1 and δ = 0.01 the corner particle passes |ρ/ρ₀ − 1| = 0.1 within 240 steps at
    /// nx = 20 (measured).
    pub fn sound_speed2_with(&self, delta: f64, viscous_length: f64) -> f64 {
        let u = self.u_scale;
        (u * u / delta)
            .max(self.nu * u / (viscous_length * delta))
            .max(self.force_max * self.length / delta)
    }

    /// Morris' time step (paper eq. 10 with the square root restored, erratum 7):
    /// Δt = min(0.25 h/c, 0.25 √(h/max|f|), 0.125 h²/ν).
    pub fn time_step(&self, h: f64, c2: f64) -> f64 {
        let mut dt = (0.25 * h / c2.sqrt()).min(0.125 * h * h / self.nu);
        if self.force_max > 0.0 {
            dt = dt.min(0.25 * (h / self.force_max).sqrt());
        }
        dt
    }

    /// Probe points for the steady-state rule: the two centrelines.
    pub fn probes(&self) -> Vec<[f64; 2]> {
        let l = self.length;
        let n = 20;
        (1..n)
            .flat_map(|i| {
                let s = i as f64 / n as f64 * l;
                [[0.5 * l, s], [s, 0.5 * l]]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_particle_counts() {
        let c = SceneConfig::new(Scene::CavityRe1, 40).unwrap();
        assert_eq!(c.fluid().len(), 1600);
        let w = c.walls(0.0, WallContinuity::Kinematic);
        assert_eq!(w.len(), 320);
        let moving = w.u.iter().filter(|&&u| u > 0.0).count();
        assert_eq!(moving, 79);
    }

    #[test]
    fn paper_time_steps() {
        // PHYSICS.md §5: at Re = 1, 40×40, h = Δx, δ = 0.01: c = 0.1 m/s, the viscous limit
        // 7.81e-6 s sets Δt; at Re = 100, h = 1.3Δx: Δt = 8.1e-5 s (acoustic).
        let c = SceneConfig::new(Scene::CavityRe1, 40).unwrap();
        let c2 = c.sound_speed2(0.01);
        assert!((c2.sqrt() - 0.1).abs() < 1e-12);
        assert!((c.time_step(c.dx, c2) - 7.8125e-6).abs() < 1e-10);
        let c = SceneConfig::new(Scene::CavityRe100, 40).unwrap();
        let dt = c.time_step(1.3 * c.dx, c.sound_speed2(0.01));
        assert!((dt - 8.125e-5).abs() < 1e-9, "{dt}");
    }

    #[test]
    fn rejects_bad_resolution_and_reynolds() {
        assert!(SceneConfig::new(Scene::StokesMms, 3).is_err());
        let c = SceneConfig::new(Scene::CavityRe100, 20).unwrap();
        assert!(c.clone().with_reynolds(0.0).is_err());
        assert!(c.with_reynolds(-1.0).is_err());
    }
}
