//! Adami, Hu & Adams 2012 generalised wall boundary condition (JCP 231:7057), PHYSICS.md §6c.
//!
//! Several layers of dummy particles fill the wall to the kernel support. Every step, before
//! the rate pass, each dummy particle w takes from the fluid around it
//!   ṽ_w = Σ_f v_f W_wf / Σ_f W_wf                       (eq. 22),
//!   v̂_w = 2 v_w − ṽ_w  (no-slip dummy velocity)          (eq. 23),
//!   p_w = Σ_f p_f W_wf / Σ_f W_wf  (no body force, a_w = 0)  (eq. 27),
//!   ρ_w = EOS⁻¹(p_w),
//! then enters the pressure and viscous sums like a fluid particle. In the continuity sum the
//! dummy particles carry zero velocity (they do not move; `wall_continuity = "kinematic"`) or
//! the prescribed one (`"prescribed"`). PySPH's `ContinuitySolid` uses v̂_w instead; measured
//! here on cavity-re100 at nx = 20 with the paper's other components, v̂_w lets the top-left
//! corner particle rarefy past 10 % within the lid ramp, zero does not. Dummy particles with
//! no fluid within reach keep their prescribed velocity and the reference state.

use rayon::prelude::*;

use crate::kernel::{Kernel, Scaled};
use crate::neighbors::CellGrid;
use crate::particles::{Fluid, Walls};
use crate::scheme::eos::Eos;

/// Refreshes every dummy particle's velocity, pressure and density from the fluid.
#[allow(clippy::too_many_arguments)]
pub fn update<K: Kernel>(
    walls: &mut Walls,
    fluid: &Fluid,
    fgrid: &CellGrid,
    k: &Scaled<K>,
    eos: Eos,
    rho0: f64,
    c2: f64,
) {
    let f = fluid;
    let state: Vec<[f64; 4]> = (0..walls.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|w| {
            let (xw, yw) = (walls.x[w], walls.y[w]);
            let (mut sw, mut su, mut sv, mut sp) = (0.0, 0.0, 0.0, 0.0);
            for b in fgrid.block_ranges(xw, yw).into_iter().flatten() {
                let r2 = (xw - f.x[b]).powi(2) + (yw - f.y[b]).powi(2);
                if r2 < k.support2 {
                    let wk = k.w(r2.sqrt());
                    sw += wk;
                    su += wk * f.u[b];
                    sv += wk * f.v[b];
                    sp += wk * f.p[b];
                }
            }
            let (up, vp) = (walls.factor * walls.up[w], walls.factor * walls.vp[w]);
            if sw > 1e-12 * k.w(0.0) {
                [2.0 * up - su / sw, 2.0 * vp - sv / sw, sp / sw, 0.0]
            } else {
                [up, vp, eos.pressure(rho0, rho0, c2), 0.0]
            }
        })
        .collect();
    let c = if walls.continuity_prescribed {
        walls.factor
    } else {
        0.0
    };
    for (w, s) in state.into_iter().enumerate() {
        walls.u[w] = s[0];
        walls.v[w] = s[1];
        walls.uc[w] = c * walls.up[w];
        walls.vc[w] = c * walls.vp[w];
        walls.p[w] = s[2];
        walls.rho[w] = eos.density(s[2], rho0, c2);
    }
}
