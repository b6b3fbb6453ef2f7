//! The particles at one instant as plain tables, for field output (VTK). Coordinates are
//! divided by the problem's length and velocities by its velocity scale, as in field.csv,
//! so the two files agree value for value; ρ and p are in the case's own units.

use crate::executor::Executor;
use crate::problem::Case;

/// One kind of particle (fluid or wall) as columns.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    /// The exact velocity at each particle, where the problem has one.
    pub exact: Option<(Vec<f64>, Vec<f64>)>,
}

/// The fluid and the wall at time `t` (in the problem's time unit) after `step` steps.
#[derive(Clone, Debug)]
pub struct Frame {
    pub t: f64,
    pub step: u64,
    pub fluid: Particles,
    pub wall: Particles,
}

/// The executor's particles now. Walls carry their current (extrapolated) velocity and
/// pressure, which is what the fluid sees.
pub fn frame(case: &Case, ex: &Executor) -> Frame {
    let (l, u0, t) = (case.length, case.velocity_scale, ex.time);
    let scale = |a: &[f64], s: f64| a.iter().map(|x| x / s).collect::<Vec<f64>>();
    let exact = |x: &[f64], y: &[f64]| {
        let e = case.reference.exact.as_ref()?;
        let vel: Vec<[f64; 2]> = x
            .iter()
            .zip(y)
            .map(|(&a, &b)| (e.velocity)(a, b, t))
            .collect();
        Some((
            vel.iter().map(|w| w[0] / u0).collect(),
            vel.iter().map(|w| w[1] / u0).collect(),
        ))
    };
    let (f, w) = (&ex.fluid, ex.physics.walls());
    Frame {
        t: t / case.time_unit,
        step: ex.step,
        fluid: Particles {
            x: scale(&f.x, l),
            y: scale(&f.y, l),
            u: scale(&f.u, u0),
            v: scale(&f.v, u0),
            rho: f.rho.clone(),
            p: f.p.clone(),
            exact: exact(&f.x, &f.y),
        },
        wall: Particles {
            x: scale(&w.x, l),
            y: scale(&w.y, l),
            u: scale(&w.u, u0),
            v: scale(&w.v, u0),
            rho: w.rho.clone(),
            p: w.p.clone(),
            exact: exact(&w.x, &w.y),
        },
    }
}
