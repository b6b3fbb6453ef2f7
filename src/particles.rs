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
    /// The viscous acceleration L(v) at the last implicit viscous step (`solver::viscous`);
    /// empty with the explicit step, whose rates hold it.
    pub visc_u: Vec<f64>,
    pub visc_v: Vec<f64>,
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
            &mut self.visc_u,
            &mut self.visc_v,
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

/// The moving arrays of a range of fluid particles, for elementwise passes that take
/// ranges in parallel. `ut`, `vt` are empty without TVF, and `rate` before the first rate
/// evaluation.
pub struct Span<'a> {
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub u: &'a mut [f64],
    pub v: &'a mut [f64],
    pub rho: &'a mut [f64],
    pub ut: &'a mut [f64],
    pub vt: &'a mut [f64],
    pub rate: &'a mut [[f64; 5]],
    pub visc_u: &'a mut [f64],
    pub visc_v: &'a mut [f64],
}

impl Fluid {
    /// The particles in consecutive spans of at most `size` (at least one span).
    pub fn spans(&mut self, size: usize) -> Vec<Span<'_>> {
        let mut rest = Span {
            x: &mut self.x,
            y: &mut self.y,
            u: &mut self.u,
            v: &mut self.v,
            rho: &mut self.rho,
            ut: &mut self.ut,
            vt: &mut self.vt,
            rate: &mut self.rate,
            visc_u: &mut self.visc_u,
            visc_v: &mut self.visc_v,
        };
        let mut out = Vec::with_capacity(rest.x.len().div_ceil(size.max(1)));
        while rest.x.len() > size {
            let (head, tail) = rest.split_at(size);
            out.push(head);
            rest = tail;
        }
        out.push(rest);
        out
    }
}

impl<'a> Span<'a> {
    /// The first `k` particles and the rest (an empty optional array stays empty in both).
    fn split_at(self, k: usize) -> (Self, Self) {
        fn cut<T>(s: &mut [T], k: usize) -> (&mut [T], &mut [T]) {
            let k = k.min(s.len());
            s.split_at_mut(k)
        }
        let (x, x2) = cut(self.x, k);
        let (y, y2) = cut(self.y, k);
        let (u, u2) = cut(self.u, k);
        let (v, v2) = cut(self.v, k);
        let (rho, rho2) = cut(self.rho, k);
        let (ut, ut2) = cut(self.ut, k);
        let (vt, vt2) = cut(self.vt, k);
        let (rate, rate2) = cut(self.rate, k);
        let (visc_u, visc_u2) = cut(self.visc_u, k);
        let (visc_v, visc_v2) = cut(self.visc_v, k);
        let head = Span {
            x,
            y,
            u,
            v,
            rho,
            ut,
            vt,
            rate,
            visc_u,
            visc_v,
        };
        let tail = Span {
            x: x2,
            y: y2,
            u: u2,
            v: v2,
            rho: rho2,
            ut: ut2,
            vt: vt2,
            rate: rate2,
            visc_u: visc_u2,
            visc_v: visc_v2,
        };
        (head, tail)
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
    /// The walls enter the continuity sum (`wall_continuity = "excluded"`: not).
    pub in_continuity: bool,
    /// Adami dummy particles with the linear velocity: each one's plane
    /// (`scheme::wall::adami2012::Plane`); empty: the mirror.
    pub plane: Vec<[f64; 3]>,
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
        if !self.plane.is_empty() {
            self.plane.push(self.plane[w]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_cover_the_particles_in_order() {
        let n = 10;
        let mut f = Fluid {
            x: (0..n).map(|i| i as f64).collect(),
            y: vec![0.0; n],
            u: vec![0.0; n],
            v: vec![0.0; n],
            rho: vec![1.0; n],
            rate: vec![[0.0; 5]; n],
            ..Default::default()
        };
        let spans = f.spans(4);
        let lens: Vec<_> = spans
            .iter()
            .map(|s| (s.x.len(), s.rate.len(), s.ut.len()))
            .collect();
        assert_eq!(lens, [(4, 4, 0), (4, 4, 0), (2, 2, 0)]);
        let firsts: Vec<_> = spans.iter().map(|s| s.x[0]).collect();
        assert_eq!(firsts, [0.0, 4.0, 8.0]);
        assert_eq!(f.spans(n).len(), 1);
        let mut empty = Fluid::default();
        assert_eq!(empty.spans(4).len(), 1);
    }
}
