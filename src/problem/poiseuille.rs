//! Body-force-driven (Poiseuille) channel flow from rest (Morris, Fox & Zhu 1997 §5.1;
//! docs/physics.md §9): plates at y = 0 and y = L at rest, a body force F along x from t = 0,
//! periodic along x. L = 1e-3 m, ν = 1e-6 m²/s and F set by Re = u_max L/ν with
//! u_max = FL²/(8ν) (Morris' case: Re = 0.0125, F = 1e-4 m/s²). The series solution
//!   u(y, t) = F y(L − y)/(2ν) − Σₙ 4FL²/(νπ³(2n+1)³) sin((2n+1)πy/L) e^{−(2n+1)²π²νt/L²}
//! (Morris 1997 prints it with the opposite overall sign). Scored at t = 0.01, 0.05, 0.1 and
//! 0.2 L²/ν and at the steady state, errors divided by u_max.

use std::f64::consts::PI;
use std::sync::Arc;

use super::geometry::BoxGeometry;
use super::{
    BodyForce, Case, Energy, Exact, Lines, Problem, Reference, Start, SteadyRule, Termination,
};
use crate::error::Result;
use crate::reference::ghia::RefPoint;

pub struct Poiseuille {
    name: &'static str,
    re: f64,
}

impl Poiseuille {
    pub const MORRIS: Poiseuille = Poiseuille {
        name: "poiseuille",
        re: 0.0125,
    };
    pub const RE1: Poiseuille = Poiseuille {
        name: "poiseuille-re1",
        re: 1.0,
    };
}

/// The series at height y and time t (SI units), 200 odd terms: the neglected tail is
/// below 1e-5 u_max at t = 0 and decays at least as e^{−401²π²νt/L²} after it.
pub fn series(y: f64, t: f64, f: f64, nu: f64, l: f64) -> f64 {
    let mut u = f * y * (l - y) / (2.0 * nu);
    for n in 0..200 {
        let k = (2 * n + 1) as f64;
        u -= 4.0 * f * l * l / (nu * PI.powi(3) * k.powi(3))
            * (k * PI * y / l).sin()
            * (-k * k * PI * PI * nu * t / (l * l)).exp();
    }
    u
}

/// The probe lines: u across the channel at x = Lx/2 (walls excluded), v along y = L/2.
pub fn channel_lines() -> Lines {
    let pts = |wall_ends: bool| {
        (0..=40)
            .map(|k| RefPoint {
                s: k as f64 / 40.0,
                value: f64::NAN,
                in_norm: !wall_ends || (k != 0 && k != 40),
            })
            .collect::<Vec<_>>()
    };
    Lines {
        u: pts(true),
        v: pts(false),
    }
}

impl Problem for Poiseuille {
    fn name(&self) -> &'static str {
        self.name
    }

    fn summary(&self) -> &'static str {
        "body-force-driven channel from rest, periodic along the flow, series solution (Morris, Fox & Zhu 1997)"
    }

    fn reynolds(&self) -> f64 {
        self.re
    }

    fn reynolds_range(&self) -> (f64, f64) {
        (1e-3, 10.0)
    }

    fn case(&self, nx: usize, re: f64) -> Result<Case> {
        let (length, nu) = (1e-3, 1e-6);
        let umax = re * nu / length;
        let force = 8.0 * nu * umax / (length * length);
        let td = length * length / nu;
        let exact = move |_x: f64, y: f64, t: f64| [series(y, t, force, nu, length), 0.0];
        Ok(Case {
            problem: self.name,
            nx,
            length,
            rho0: 1000.0,
            nu,
            velocity_scale: umax,
            time_unit: td,
            reynolds: re,
            default_h_over_dx: 1.3,
            geometry: BoxGeometry::channel(nx, length / nx as f64, [0.0, 0.0]),
            body_force: BodyForce::Uniform([force, 0.0]),
            force_max: force,
            wall_ramp: 0.0,
            // The slowest mode decays as exp(-π²t) (t in L²/ν): below 1e-4 of u_max by 1 L²/ν.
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
                source: "transient Poiseuille series (Morris et al. 1997, sign corrected)".into(),
                label: "series".into(),
                lines: channel_lines(),
                secondary: None,
                dense: None,
                exact: Some(Exact {
                    velocity: Arc::new(exact),
                    scale: Arc::new(move |_| umax),
                    scale_name: "u_max = F L^2/(8 nu), the steady centreline speed",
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

    /// docs/physics.md §9's reference values (F = ν = L = 1), to the printed digits.
    #[test]
    fn series_matches_the_reference_table() {
        let table = [
            (0.01, [0.007201, 0.009776, 0.009999]),
            (0.05, [0.020617, 0.038020, 0.046298]),
            (0.1, [0.030141, 0.059751, 0.076919]),
            (0.2, [0.039462, 0.081078, 0.107080]),
            (1.0, [0.044998, 0.093745, 0.124993]),
        ];
        for (t, vals) in table {
            for (y, want) in [0.1, 0.25, 0.5].into_iter().zip(vals) {
                let u = series(y, t, 1.0, 1.0, 1.0);
                assert!((u - want).abs() < 6e-7, "t {t} y {y}: {u} vs {want}");
            }
        }
        assert!(
            series(0.3, 0.0, 1.0, 1.0, 1.0).abs() < 1e-6,
            "at rest at t = 0"
        );
    }
}
