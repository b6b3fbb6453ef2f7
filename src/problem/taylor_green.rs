//! Taylor–Green vortex (Taylor & Green 1937; docs/physics.md §10), the decaying periodic vortex
//! array of Adami, Hu & Adams 2013 and PySPH's `taylor_green` example: periodic [0, 1]²,
//! U = 1, Re = UL/ν, and the exact incompressible solution
//!   u = −U e^{bt} cos 2πx sin 2πy,  v = U e^{bt} sin 2πx cos 2πy,  b = −8π²/Re,
//! whose kinetic energy decays at 2b. Scored at t = 1 and 2 L/U: velocity errors over the
//! particles divided by max |v_exact(t)| = U e^{bt}, the centrelines, and the decay rate.
//! The run starts from the exact pressure too (through the density or, with summation
//! density, a displacement of the lattice of about 0.01Δx): started at p = 0, the vortex
//! has nothing to hold it in and the particles coast outwards until an acoustic pressure
//! builds up, which alone costs a 2 % velocity error by t = 0.01 (measured).
//!
//! The particles start on the lattice turned by atan(3/4). At the hyperbolic points the flow
//! strains along the box axes at rate 2πU/L, and it closes up the aligned lattice's
//! neighbours along them before any scheme can act: its exact flow map has 2.4 % of the
//! particles closer than 0.7Δx at t = 0.06 (`scripts/lattice_strain.py`, docs/physics.md,
//! failure rules). `taylor-green-aligned` keeps the aligned start, to measure what it costs.

use std::f64::consts::PI;
use std::sync::Arc;

use super::geometry::BoxGeometry;
use super::{
    BodyForce, Case, Energy, Exact, InitialPressure, Lines, Problem, Reference, Start, Termination,
};
use crate::error::Result;
use crate::reference::ghia::RefPoint;

pub struct TaylorGreen {
    name: &'static str,
    re: f64,
    start: Start,
}

impl TaylorGreen {
    pub const RE100: TaylorGreen = TaylorGreen {
        name: "taylor-green",
        re: 100.0,
        start: Start::Turned,
    };
    pub const RE1000: TaylorGreen = TaylorGreen {
        name: "taylor-green-re1000",
        re: 1000.0,
        start: Start::Turned,
    };
    pub const ALIGNED: TaylorGreen = TaylorGreen {
        name: "taylor-green-aligned",
        re: 100.0,
        start: Start::Lattice,
    };
}

/// The exact velocity at (x, y, t) for L = U = 1 and decay exponent b.
fn velocity(x: f64, y: f64, t: f64, b: f64) -> [f64; 2] {
    let e = (b * t).exp();
    let (sx, cx) = (2.0 * PI * x).sin_cos();
    let (sy, cy) = (2.0 * PI * y).sin_cos();
    [-e * cx * sy, e * sx * cy]
}

/// 41 points per centreline; s = 1 repeats s = 0 on the periodic line and is left out.
fn lines() -> Lines {
    let pts = (0..=40)
        .map(|k| RefPoint {
            s: k as f64 / 40.0,
            value: f64::NAN,
            in_norm: k != 40,
        })
        .collect::<Vec<_>>();
    Lines {
        u: pts.clone(),
        v: pts,
    }
}

impl Problem for TaylorGreen {
    fn name(&self) -> &'static str {
        self.name
    }

    fn summary(&self) -> &'static str {
        match self.start {
            Start::Turned => "decaying Taylor-Green vortex, periodic unit square, exact solution (Taylor & Green 1937; Adami et al. 2013); starts on the lattice turned by atan(3/4), so nx must be a multiple of 5",
            Start::Lattice => "taylor-green from the axis-aligned lattice, which the flow's strain closes up before any scheme acts (docs/physics.md, failure rules); any nx",
        }
    }

    fn reynolds(&self) -> f64 {
        self.re
    }

    fn reynolds_range(&self) -> (f64, f64) {
        (1.0, 1e4)
    }

    fn case(&self, nx: usize, re: f64) -> Result<Case> {
        let (length, u0) = (1.0, 1.0);
        let nu = u0 * length / re;
        let b = -8.0 * PI * PI / re;
        let exact = move |x: f64, y: f64, t: f64| velocity(x, y, t, b);
        Ok(Case {
            problem: self.name,
            nx,
            length,
            rho0: 1000.0,
            nu,
            velocity_scale: u0,
            time_unit: length / u0,
            reynolds: re,
            default_h_over_dx: 1.0,
            geometry: BoxGeometry {
                nx,
                ny: nx,
                dx: length / nx as f64,
                walls: [None; 4],
                periodic: [true, true],
            },
            body_force: BodyForce::None,
            force_max: 0.0,
            wall_ramp: 0.0,
            termination: Termination::Checkpoints {
                times: vec![1.0, 2.0],
                then: None,
            },
            reference: Reference {
                source: "exact Taylor-Green solution".into(),
                label: "exact".into(),
                lines: lines(),
                secondary: None,
                dense: None,
                exact: Some(Exact {
                    velocity: Arc::new(exact),
                    scale: Arc::new(move |t| u0 * (b * t).exp()),
                    scale_name: "max |v_exact(t)| = U exp(bt), b = -8 pi^2/Re",
                    energy_decay_rate: Some(2.0 * b),
                }),
            },
            initial_velocity: Some(Arc::new(move |x, y| velocity(x, y, 0.0, b))),
            // p = −ρ₀U²(cos 4πx + cos 4πy)/4: with δρ/ρ₀ = p/(ρ₀c²), the displacement
            // ξ = (U²/16π)(sin 4πx, sin 4πy)/c² has −∇·ξ = δρ/ρ₀.
            initial_pressure: Some(InitialPressure {
                pressure: Arc::new(move |x, y| {
                    -1000.0 * u0 * u0 * ((4.0 * PI * x).cos() + (4.0 * PI * y).cos()) / 4.0
                }),
                displacement: Arc::new(move |x, y| {
                    let a = u0 * u0 / (16.0 * PI);
                    [a * (4.0 * PI * x).sin(), a * (4.0 * PI * y).sin()]
                }),
            }),
            energy: Energy::Decays,
            corner_pressure: 0.0,
            sequenced: false,
            start: self.start,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The field is divergence free and satisfies u_t + u·∇u = −∇p/ρ + ν∇²u with the
    /// docs/physics.md §10 pressure, by central differences.
    #[test]
    fn exact_solution_solves_navier_stokes() {
        let (re, e) = (100.0, 1e-5);
        let b = -8.0 * PI * PI / re;
        let nu = 1.0 / re;
        let p = |x: f64, y: f64, t: f64| {
            -(2.0 * b * t).exp() * ((4.0 * PI * x).cos() + (4.0 * PI * y).cos()) / 4.0
        };
        for &(x, y, t) in &[(0.13, 0.71, 0.4), (0.5, 0.25, 1.3)] {
            let v = |x, y, t| velocity(x, y, t, b);
            let d = |c: usize, dx: f64, dy: f64, dt: f64| {
                (v(x + dx, y + dy, t + dt)[c] - v(x - dx, y - dy, t - dt)[c])
                    / (2.0 * (dx + dy + dt))
            };
            let div = d(0, e, 0.0, 0.0) + d(1, 0.0, e, 0.0);
            assert!(div.abs() < 1e-8, "{div}");
            for c in 0..2 {
                let lap =
                    (v(x + e, y, t)[c] + v(x - e, y, t)[c] + v(x, y + e, t)[c] + v(x, y - e, t)[c]
                        - 4.0 * v(x, y, t)[c])
                        / (e * e);
                let (gx, gy) = if c == 0 { (e, 0.0) } else { (0.0, e) };
                let grad_p = (p(x + gx, y + gy, t) - p(x - gx, y - gy, t)) / (2.0 * e);
                let u = v(x, y, t);
                let conv = u[0] * d(c, e, 0.0, 0.0) + u[1] * d(c, 0.0, e, 0.0);
                let resid = d(c, 0.0, 0.0, e) + conv + grad_p - nu * lap;
                assert!(resid.abs() < 1e-4, "component {c}: {resid}");
            }
        }
    }
}
