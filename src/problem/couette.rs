//! Start-up of plane Couette flow (Morris, Fox & Zhu 1997 §5.1; docs/physics.md §9): the plate
//! at y = 0 at rest, the plate at y = L moving in its own plane at V₀ from t = 0, periodic
//! along x. L = 1e-3 m and ν = 1e-6 m²/s as in Morris' test, V₀ set by Re = V₀L/ν (Morris:
//! V₀ = 1.25e-5 m/s, Re = 0.0125). The series solution
//!   u(y, t) = V₀ y/L + Σₙ (2V₀/(nπ)) (−1)ⁿ sin(nπy/L) e^{−n²π²νt/L²}
//! is scored at t = 0.01, 0.05, 0.1 and 0.2 L²/ν and at the steady state, errors divided by V₀.

use std::f64::consts::PI;
use std::sync::Arc;

use super::geometry::BoxGeometry;
use super::poiseuille::channel_lines;
use super::{BodyForce, Case, Energy, Exact, Problem, Reference, Start, SteadyRule, Termination};
use crate::error::Result;

pub struct Couette;

/// The series at height y and time t (SI units). 400 terms: at the first scored time
/// (0.01 L²/ν) the tail beyond n = 400 is below e^{−400²π²·0.01}; at t = 0 the partial sum
/// is the step (Gibbs), which is never scored.
pub fn series(y: f64, t: f64, v0: f64, nu: f64, l: f64) -> f64 {
    let mut u = v0 * y / l;
    for n in 1..=400 {
        let k = n as f64;
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        u += 2.0 * v0 / (k * PI)
            * sign
            * (k * PI * y / l).sin()
            * (-k * k * PI * PI * nu * t / (l * l)).exp();
    }
    u
}

impl Problem for Couette {
    fn name(&self) -> &'static str {
        "couette"
    }

    fn summary(&self) -> &'static str {
        "start-up of plane Couette flow, periodic along the flow, series solution (Morris, Fox & Zhu 1997)"
    }

    fn reynolds(&self) -> f64 {
        0.0125
    }

    fn reynolds_range(&self) -> (f64, f64) {
        (1e-3, 10.0)
    }

    fn case(&self, nx: usize, re: f64) -> Result<Case> {
        let (length, nu) = (1e-3, 1e-6);
        let v0 = re * nu / length;
        let td = length * length / nu;
        let exact = move |_x: f64, y: f64, t: f64| [series(y, t, v0, nu, length), 0.0];
        Ok(Case {
            problem: "couette",
            nx,
            length,
            rho0: 1000.0,
            nu,
            velocity_scale: v0,
            time_unit: td,
            reynolds: re,
            default_h_over_dx: 1.3,
            geometry: BoxGeometry::channel(nx, length / nx as f64, [v0, 0.0]),
            body_force: BodyForce::None,
            force_max: 0.0,
            // Impulsive, as in the series.
            wall_ramp: 0.0,
            // The slowest mode decays as e^{−π²t} (t in L²/ν): below 1e-4 V₀ by 1 L²/ν.
            termination: Termination::Checkpoints {
                times: [0.01, 0.05, 0.1, 0.2].map(|t| t * td).to_vec(),
                then: Some(SteadyRule {
                    window: 0.05 * td,
                    t_min: 0.5 * td,
                    tol: 1e-4,
                    t_max: 2.0 * td,
                    score: 0.05 * td,
                }),
            },
            reference: Reference {
                source: "Couette start-up series (Morris et al. 1997)".into(),
                label: "series".into(),
                lines: channel_lines(),
                secondary: None,
                dense: None,
                exact: Some(Exact {
                    velocity: Arc::new(exact),
                    scale: Arc::new(move |_| v0),
                    scale_name: "V0, the plate speed",
                    energy_decay_rate: None,
                }),
            },
            initial_velocity: None,
            initial_pressure: None,
            energy: Energy::Driven,
            corner_pressure: 0.0,
            sequenced: false,
            start: Start::Lattice,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/physics.md §9's reference values (V₀ = ν = L = 1), to the printed digits.
    #[test]
    fn series_matches_the_reference_table() {
        let table = [
            (0.05, [0.017629, 0.113844, 0.429195]),
            (0.1, [0.088344, 0.262756, 0.576059]),
            (0.2, [0.187587, 0.411566, 0.687349]),
        ];
        for (t, vals) in table {
            for (y, want) in [0.25, 0.5, 0.75].into_iter().zip(vals) {
                let u = series(y, t, 1.0, 1.0, 1.0);
                assert!((u - want).abs() < 6e-7, "t {t} y {y}: {u} vs {want}");
            }
        }
        assert!(
            (series(0.3, 10.0, 1.0, 1.0, 1.0) - 0.3).abs() < 1e-12,
            "linear when steady"
        );
    }
}
