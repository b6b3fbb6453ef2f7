//! Struct-of-arrays particle state. Fluid particles move and are re-sorted by cell whenever
//! the neighbour lists are rebuilt; wall particles are fixed and carry their prescribed
//! velocity.

use crate::neighbors::{permute, CellGrid};

/// Moving fluid particles (all of the same mass).
#[derive(Clone, Debug, Default)]
pub struct Fluid {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    /// (a_x, a_y, dρ/dt, â_x, â_y) from the last rate evaluation; â is the background-
    /// pressure acceleration of the transport velocity (zero without TVF).
    pub rate: Vec<[f64; 5]>,
    /// Transport (advection) velocity ṽ of Adami 2013; empty without TVF.
    pub ut: Vec<f64>,
    pub vt: Vec<f64>,
    /// Stable identity of each particle, permuted with it (for failure reports).
    pub id: Vec<u32>,
    pub mass: f64,
}

impl Fluid {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Re-sorts every array by the grid's cell order (the grid must be built on x, y).
    pub fn sort_by(&mut self, grid: &CellGrid, f64_scratch: &mut Vec<f64>) {
        let o = grid.order();
        for a in [
            &mut self.x,
            &mut self.y,
            &mut self.u,
            &mut self.v,
            &mut self.rho,
            &mut self.p,
            &mut self.ut,
            &mut self.vt,
        ] {
            // Optional arrays (TVF's ṽ, or p and rates before the first step) may be empty.
            if !a.is_empty() {
                permute(a, o, f64_scratch);
            }
        }
        if !self.rate.is_empty() {
            let mut s5 = Vec::with_capacity(o.len());
            permute(&mut self.rate, o, &mut s5);
        }
        let mut si = Vec::with_capacity(o.len());
        permute(&mut self.id, o, &mut si);
    }
}

/// Fixed wall particles with a prescribed velocity, density and pressure.
#[derive(Clone, Debug, Default)]
pub struct Walls {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    /// Prescribed wall velocity (zero, or the lid speed).
    pub up: Vec<f64>,
    pub vp: Vec<f64>,
    /// Velocity used in the continuity sum: the prescribed one, or zero ("kinematic": wall
    /// particles do not move, so they add no divergence). See `WallContinuity`.
    pub uc: Vec<f64>,
    pub vc: Vec<f64>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    pub mass: f64,
    /// Factor on the prescribed velocity (the lid ramp), applied by `set_factor`.
    pub factor: f64,
    /// Continuity uses the prescribed velocity (else zero), for walls without dummy update.
    pub continuity_prescribed: bool,
}

impl Walls {
    /// Scales the prescribed velocities (lid ramp) into the velocities the sums see.
    pub fn set_factor(&mut self, f: f64) {
        self.factor = f;
        for i in 0..self.len() {
            self.u[i] = f * self.up[i];
            self.v[i] = f * self.vp[i];
            let c = if self.continuity_prescribed { f } else { 0.0 };
            self.uc[i] = c * self.up[i];
            self.vc[i] = c * self.vp[i];
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a copy of particle `w` at (x, y) (a periodic image).
    pub fn push_copy(&mut self, w: usize, x: f64, y: f64) {
        self.x.push(x);
        self.y.push(y);
        for a in [
            &mut self.u,
            &mut self.v,
            &mut self.up,
            &mut self.vp,
            &mut self.uc,
            &mut self.vc,
            &mut self.rho,
            &mut self.p,
        ] {
            a.push(a[w]);
        }
    }
}
