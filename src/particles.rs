//! Struct-of-arrays particle state. Fluid particles move and are re-sorted by cell every step;
//! wall particles are fixed, carry their prescribed velocity, and are sorted once.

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
    /// For the Morris 1997 ghost velocity: the nearest point of the fluid box and the unit
    /// normal from the particle towards it (its distance is `depth`). Empty otherwise.
    pub contact: Vec<[f64; 2]>,
    pub normal: Vec<[f64; 2]>,
    pub depth: Vec<f64>,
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

    /// Fills `contact`, `normal` and `depth` against the fluid box [lo, hi]: the contact
    /// point is the particle clamped to the box along its non-periodic axes, so corner
    /// particles look along the diagonal to the corner.
    pub fn set_box_geometry(&mut self, lo: [f64; 2], hi: [f64; 2], periodic: [bool; 2]) {
        let n = self.len();
        (self.contact, self.normal, self.depth) = (vec![], vec![], vec![]);
        let clamp = |v: f64, c: usize| {
            if periodic[c] {
                v
            } else {
                v.clamp(lo[c], hi[c])
            }
        };
        for i in 0..n {
            let (x, y) = (self.x[i], self.y[i]);
            let c = [clamp(x, 0), clamp(y, 1)];
            let d = (c[0] - x).hypot(c[1] - y);
            let nrm = if d > 0.0 {
                [(c[0] - x) / d, (c[1] - y) / d]
            } else {
                [0.0, 0.0]
            };
            self.contact.push(c);
            self.normal.push(nrm);
            self.depth.push(d);
        }
    }

    /// Normal distance of point (x, y) from particle i's wall line, positive on the fluid
    /// side.
    #[inline(always)]
    pub fn fluid_distance(&self, i: usize, x: f64, y: f64) -> f64 {
        let (c, n) = (self.contact[i], self.normal[i]);
        (x - c[0]) * n[0] + (y - c[1]) * n[1]
    }

    pub fn sort_by(&mut self, grid: &CellGrid) {
        let o = grid.order();
        let mut s = Vec::new();
        for a in [
            &mut self.x,
            &mut self.y,
            &mut self.u,
            &mut self.v,
            &mut self.uc,
            &mut self.vc,
            &mut self.up,
            &mut self.vp,
            &mut self.rho,
            &mut self.p,
            &mut self.depth,
        ] {
            if !a.is_empty() {
                permute(a, o, &mut s);
            }
        }
        let mut s2 = Vec::new();
        for a in [&mut self.contact, &mut self.normal] {
            if !a.is_empty() {
                permute(a, o, &mut s2);
            }
        }
    }
}
