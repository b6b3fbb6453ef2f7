//! The particle state over a run: every so often one [`Sample`] of the disorder, the density
//! and the kinetic energy; the soft failures it shows (each kind with its first and last
//! sample, and apart from those the samples after the wall ramp, which are the ones a
//! verdict counts); and the one hard failure only a series can show, a sustained
//! exponential growth of the kinetic energy. The rules and their reasons are in
//! docs/physics.md ("Failure rules").

use serde::{Deserialize, Serialize};

use crate::error::{Failure, SoftFailure, SoftKind};
use crate::executor::Executor;
use crate::problem::Energy;

/// One point of the diagnostics series.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Sample {
    pub t: f64,
    pub step: u64,
    /// Kinetic energy per unit mass.
    pub ke: f64,
    pub min_pair: f64,
    pub mean_nn: f64,
    pub close: f64,
    pub kernel_sum: f64,
    /// max |ρ/ρ₀ − 1|, its RMS over the particles, and max − min of ρ/ρ₀.
    pub density_dev: f64,
    pub density_rms: f64,
    pub density_spread: f64,
    /// The largest particle speed, in units of the velocity scale.
    pub max_speed: f64,
    /// Krylov iterations of the implicit viscous step so far (0 with the explicit step).
    #[serde(default)]
    pub viscous_iterations: u64,
}

/// The soft-failure bounds of a run.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    /// max |ρ/ρ₀ − 1| the flow's own pressure explains (see [`density_bound`]).
    pub density: f64,
    pub energy: Energy,
    /// Kinetic energy per unit mass above which a fluid at rest counts as moving:
    /// ½(0.01 U)², an RMS speed of 1 % of U.
    pub rest_floor: f64,
    /// Samples before this time (seconds, the wall ramp) do not count against the run.
    pub grace: f64,
}

/// The density deviation a weakly-compressible flow at Mach number Ma = U/c shows without
/// anything wrong, as a soft bound: twice the larger of the dynamic pressure's ρ₀U² and a
/// singular corner's K μU/Δx (`Case::corner_pressure`), over ρ₀c², and at least 1 %. The
/// exact flow has these pressures; a scheme that samples them is not at fault.
pub fn density_bound(ma2: f64, corner: f64, nu: f64, u: f64, dx: f64, c: f64) -> f64 {
    let viscous = corner * nu * u / (dx * c * c);
    (2.0 * ma2.max(viscous)).max(0.01)
}

/// A kinetic-energy blow-up: [`BLOWUP_SAMPLES`] consecutive samples each larger than the
/// last by 10 % (exponential growth, sustained), ending above an RMS speed of the larger of
/// 10 U and c/10. No flow of this harness moves that fast on average; an acoustic transient
/// of a scheme whose c is thousands of times U (the paper's Stokes case) stays far below
/// c/10 and decays.
const BLOWUP_SAMPLES: usize = 8;

/// Speeds above this many U are a soft failure (the sound speed is the hard one).
pub const FAST: f64 = 10.0;

/// The diagnostics sampler: every `every` seconds, one [`Sample`] and the checks.
pub struct Monitor {
    pub every: f64,
    next: f64,
    dx: f64,
    rho0: f64,
    u0: f64,
    /// The sound speed (the blow-up level scales with it).
    c: f64,
    bounds: Bounds,
    pub series: Vec<Sample>,
    /// Each kind seen, with its first and last sample.
    pub flags: Vec<SoftFailure>,
    /// The same, over the samples after the grace time only.
    pub counted: Vec<SoftFailure>,
    ke_min: f64,
}

impl Monitor {
    pub fn new(every: f64, dx: f64, rho0: f64, u0: f64, c: f64, bounds: Bounds) -> Self {
        Monitor {
            every,
            next: 0.0,
            dx,
            rho0,
            u0,
            c,
            bounds,
            series: Vec::new(),
            flags: Vec::new(),
            counted: Vec::new(),
            ke_min: f64::INFINITY,
        }
    }

    /// A sample if one is due (or `force`), its soft checks, and the blow-up check.
    pub fn observe(&mut self, ex: &Executor, force: bool) -> Result<(), Failure> {
        if !force && ex.time < self.next {
            return Ok(());
        }
        self.next = ex.time + self.every;
        let s = self.sample(ex);
        for (kind, value, bound) in self.soft_checks(&s) {
            note(&mut self.flags, kind, &s, value, bound);
            if s.t > self.bounds.grace {
                note(&mut self.counted, kind, &s, value, bound);
            }
        }
        self.ke_min = self.ke_min.min(s.ke);
        self.series.push(s);
        self.blowup()
    }

    fn sample(&self, ex: &Executor) -> Sample {
        let d = ex.physics.diagnostics(&ex.fluid, self.dx);
        let f = &ex.fluid;
        let (mut lo, mut hi, mut dev, mut sq) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0);
        for &r in &f.rho {
            let q = r / self.rho0;
            (lo, hi, dev) = (lo.min(q), hi.max(q), dev.max((q - 1.0).abs()));
            sq += (q - 1.0) * (q - 1.0);
        }
        let v2 = (0..f.len())
            .map(|i| f.u[i] * f.u[i] + f.v[i] * f.v[i])
            .fold(0.0, f64::max);
        Sample {
            t: ex.time,
            step: ex.step,
            ke: ex.kinetic_energy(),
            min_pair: d.min_pair,
            mean_nn: d.mean_nn,
            close: d.close,
            kernel_sum: d.kernel_sum,
            density_dev: dev,
            density_rms: (sq / f.len().max(1) as f64).sqrt(),
            density_spread: hi - lo,
            max_speed: v2.sqrt() / self.u0,
            viscous_iterations: ex.stats.viscous_iterations,
        }
    }

    /// Every soft failure this sample shows, with its value and bound.
    fn soft_checks(&self, s: &Sample) -> Vec<(SoftKind, f64, f64)> {
        let mut out = Vec::new();
        if s.density_dev > self.bounds.density {
            out.push((
                SoftKind::DensityFluctuation,
                s.density_dev,
                self.bounds.density,
            ));
        }
        if s.min_pair < 0.5 {
            out.push((SoftKind::Clumping, s.min_pair, 0.5));
        } else if s.close > 0.01 {
            out.push((SoftKind::Clumping, s.close, 0.01));
        }
        if s.kernel_sum > 0.05 {
            out.push((SoftKind::KernelConsistency, s.kernel_sum, 0.05));
        }
        if s.max_speed > FAST {
            out.push((SoftKind::FastParticle, s.max_speed, FAST));
        }
        if let Some(prev) = self.series.last() {
            let grows = match self.bounds.energy {
                Energy::Driven => false,
                // Growth beyond round-off between two samples of a decaying flow.
                Energy::Decays => s.ke > prev.ke * (1.0 + 1e-6) && s.ke > 1e-300,
                // Ten times the quietest state seen, and above the floor.
                Energy::AtRest => s.ke > 10.0 * self.ke_min && s.ke > self.bounds.rest_floor,
            };
            if grows {
                out.push((SoftKind::EnergyGrowth, s.ke, prev.ke));
            }
        }
        out
    }

    /// A sustained exponential growth of the kinetic energy far above the flow's scale
    /// ([`BLOWUP_LEVEL`], [`BLOWUP_SAMPLES`]).
    fn blowup(&self) -> Result<(), Failure> {
        let n = self.series.len();
        if n <= BLOWUP_SAMPLES {
            return Ok(());
        }
        let last = &self.series[n - BLOWUP_SAMPLES - 1..];
        let speed = (10.0 * self.u0).max(0.1 * self.c);
        let level = 0.5 * speed * speed;
        let growing = last.windows(2).all(|w| w[1].ke > 1.1 * w[0].ke);
        let (a, b) = (last[0], last[BLOWUP_SAMPLES]);
        if growing && b.ke > level {
            return Err(Failure::EnergyBlowup {
                step: b.step,
                time: b.t,
                ke: b.ke / (self.u0 * self.u0),
                rate: (b.ke / a.ke).ln() / (b.t - a.t),
                samples: BLOWUP_SAMPLES,
            });
        }
        Ok(())
    }
}

/// Records that `kind` showed at sample `s`: a new entry the first time, else its last
/// sample moves on.
fn note(list: &mut Vec<SoftFailure>, kind: SoftKind, s: &Sample, value: f64, bound: f64) {
    match list.iter_mut().find(|f| f.kind == kind) {
        Some(f) => {
            f.last_time = s.t;
            f.samples += 1;
        }
        None => list.push(SoftFailure {
            kind,
            step: s.step,
            time: s.t,
            value,
            bound,
            last_time: s.t,
            samples: 1,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, ke: f64) -> Sample {
        Sample {
            t,
            step: t as u64,
            ke,
            min_pair: 1.0,
            mean_nn: 1.0,
            close: 0.0,
            kernel_sum: 0.0,
            density_dev: 0.0,
            density_rms: 0.0,
            density_spread: 0.0,
            max_speed: 1.0,
            viscous_iterations: 0,
        }
    }

    fn monitor(series: Vec<Sample>) -> Monitor {
        let bounds = Bounds {
            density: 0.01,
            energy: Energy::Driven,
            rest_floor: 0.0,
            grace: 1.0,
        };
        let mut m = Monitor::new(1.0, 1.0, 1.0, 1.0, 10.0, bounds);
        m.series = series;
        m
    }

    /// Growth by 50 % per sample for eight samples above 50 U² (RMS 10 U, with c = 10 U) is a
    /// blow-up; the same growth below that level (a flow spinning up) or a single jump is
    /// not.
    #[test]
    fn only_sustained_growth_far_above_the_flow_is_a_blowup() {
        let grow = |from: f64| {
            (0..12)
                .map(|k| sample(k as f64, from * 1.5f64.powi(k)))
                .collect()
        };
        assert!(matches!(
            monitor(grow(100.0)).blowup(),
            Err(Failure::EnergyBlowup { .. })
        ));
        assert!(monitor(grow(1e-3)).blowup().is_ok(), "spin-up");
        let mut jump: Vec<Sample> = (0..12).map(|k| sample(k as f64, 100.0)).collect();
        jump[11].ke = 1e6;
        assert!(monitor(jump).blowup().is_ok(), "one jump is not sustained");
    }

    /// A flag before the grace time is listed but not counted; after it, both.
    #[test]
    fn flags_during_the_ramp_are_listed_not_counted() {
        let mut m = monitor(vec![]);
        let mut s = sample(0.5, 1.0);
        s.min_pair = 0.3;
        for (kind, v, b) in m.soft_checks(&s) {
            note(&mut m.flags, kind, &s, v, b);
            if s.t > m.bounds.grace {
                note(&mut m.counted, kind, &s, v, b);
            }
        }
        assert_eq!(m.flags.len(), 1);
        assert!(m.counted.is_empty());
        assert_eq!(m.flags[0].kind, SoftKind::Clumping);
    }

    #[test]
    fn the_density_bound_follows_the_flows_pressure() {
        // Ma = 0.1: 2 %; the corner pressure of cavity-re100 at nx = 80 sets 6.4 %; never
        // below 1 %.
        assert!((density_bound(0.01, 0.0, 0.0, 1.0, 1.0, 10.0) - 0.02).abs() < 1e-15);
        let b = density_bound(0.01, 4.0, 1e-7, 1e-2, 1.25e-5, 0.1);
        assert!((b - 0.064).abs() < 1e-12, "{b}");
        assert_eq!(density_bound(1e-6, 0.0, 0.0, 1.0, 1.0, 1e3), 0.01);
    }
}
