//! Stokes manufactured solution (Coelho & Bertoldi §III, with docs/physics.md §12's corrections):
//! unit square, ν = 1, velocity amplitude chosen so that Re = max|u| L/ν = 1e-6, walls at
//! rest, F = −ν∇²u. The forcing omits (u·∇)u, which is O(Re) relative to it (erratum 3), so
//! `--re` is limited to Re ≤ 1e-2, where that term is below 0.1 % of the forcing.

use std::sync::Arc;

use super::geometry::BoxGeometry;
use super::{
    BodyForce, Case, Energy, Exact, FieldFn, Lines, Problem, Reference, Start, SteadyRule,
    Termination,
};
use crate::error::Result;
use crate::reference::analytic::{mms_laplacian, mms_max_speed, mms_velocity};
use crate::reference::ghia::RefPoint;

pub struct StokesMms;

/// max|F| = ν A max|∇²u| / L² (max|∇²u| = 0.76072 on the unit square).
fn force_max(nu: f64, amplitude: f64, length: f64) -> f64 {
    nu * amplitude * 0.760_72 / (length * length)
}

/// 41 points per centreline (walls excluded from norms), in units of max |u|.
fn lines() -> Lines {
    let n = 40;
    let a = mms_max_speed();
    let pts = |vertical: bool| -> Vec<RefPoint> {
        (0..=n)
            .map(|k| {
                let s = k as f64 / n as f64;
                let e = if vertical {
                    mms_velocity(0.5, s)[0]
                } else {
                    mms_velocity(s, 0.5)[1]
                };
                RefPoint {
                    s,
                    value: e / a,
                    in_norm: k != 0 && k != n,
                }
            })
            .collect()
    };
    Lines {
        u: pts(true),
        v: pts(false),
    }
}

impl Problem for StokesMms {
    fn name(&self) -> &'static str {
        "stokes-mms"
    }

    fn summary(&self) -> &'static str {
        "Stokes manufactured solution on the unit square, Re = 1e-6 (Coelho & Bertoldi §III, corrected)"
    }

    fn reynolds(&self) -> f64 {
        1e-6
    }

    fn reynolds_range(&self) -> (f64, f64) {
        (1e-9, 1e-2)
    }

    fn case(&self, nx: usize, re: f64) -> Result<Case> {
        let length = 1.0;
        // The amplitude is set for Re = 1e-6 at ν = 1; `--re` changes ν, as for the cavity.
        let umax = self.reynolds() * 1.0 / length;
        let nu = umax * length / re;
        let amplitude = umax / mms_max_speed();
        let k = -nu * amplitude / (length * length);
        let force = move |x: f64, y: f64| {
            // ∇² in physical units carries 1/L², and u carries the amplitude A.
            let lap = mms_laplacian(x / length, y / length);
            [k * lap[0], k * lap[1]]
        };
        let exact = move |x: f64, y: f64, _t: f64| {
            let e = mms_velocity(x / length, y / length);
            [amplitude * e[0], amplitude * e[1]]
        };
        let td = length * length / nu;
        let dx = length / nx as f64;
        Ok(Case {
            problem: self.name(),
            nx,
            length,
            rho0: 1000.0,
            nu,
            velocity_scale: umax,
            time_unit: td,
            reynolds: umax * length / nu,
            default_h_over_dx: 1.3,
            geometry: BoxGeometry {
                nx,
                ny: nx,
                dx,
                walls: [Some([0.0, 0.0]); 4],
                periodic: [false, false],
            },
            body_force: BodyForce::Field(Arc::new(FieldFn(force))),
            force_max: force_max(nu, amplitude, length),
            wall_ramp: 0.0,
            // Transients decay on L²/ν; a window of 0.02 L²/ν and tol 1e-3 stop once the
            // remaining drift is far below the discretisation error.
            termination: Termination::Steady(SteadyRule {
                window: 0.02 * td,
                t_min: 0.1 * td,
                tol: 1e-3,
                t_max: 2.0 * td,
                score: 0.02 * td,
            }),
            reference: Reference {
                source: "exact manufactured solution".into(),
                label: "exact".into(),
                lines: lines(),
                secondary: None,
                dense: None,
                exact: Some(Exact {
                    velocity: Arc::new(exact),
                    scale: Arc::new(move |_| umax),
                    scale_name: "max |u| of the manufactured solution",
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
