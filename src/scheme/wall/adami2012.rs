//! Adami, Hu & Adams 2012 generalised wall boundary condition (JCP 231:7057), docs/physics.md §6c.
//!
//! Several layers of dummy particles fill the wall to the kernel support. Every step, before
//! the rate pass, each dummy particle w takes from the fluid around it
//!   ṽ_w = Σ_f v_f W_wf / Σ_f W_wf                       (eq. 22),
//!   v̂_w = 2 v_w − ṽ_w  (no-slip dummy velocity)          (eq. 23),
//!   p_w = [Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf] / Σ_f W_wf   (eq. 27),
//!   ρ_w = EOS⁻¹(p_w),
//! then enters the pressure and viscous sums like a fluid particle. In the continuity sum the
//! dummy particles carry zero velocity (they do not move; `wall_continuity = "kinematic"`) or
//! the prescribed one (`"prescribed"`). PySPH's `ContinuitySolid` uses v̂_w instead; measured
//! here on cavity-re100 at nx = 20 with the paper's other components, v̂_w lets the top-left
//! corner particle rarefy past 10 % within the lid ramp, zero does not. Dummy particles with
//! no fluid within reach keep their prescribed velocity and the reference state.
//!
//! g is the uniform body acceleration of `Params::gravity` (zero in the three scenes) and
//! a_w = 0 (walls at rest, or a lid moving steadily). The manufactured Stokes forcing is not
//! a g: viscosity, not a pressure gradient, balances it, so it does not enter eq. 27.
//!
//! The sums are gathered by the pair loop (`solver::passes`); this file holds the model.

/// The sums a dummy particle w takes over the fluid f around it: Σ W, Σ W u, Σ W v, Σ W p,
/// Σ W ρ (x_w − x_f), Σ W ρ (y_w − y_f).
pub type Sums = [f64; 6];

/// The dummy particle's (u, v) for the viscous sum and its pressure, from its sums, its
/// prescribed velocity and the uniform body acceleration g. A particle that no fluid
/// reaches (Σ W below 1e-12 W(0)) keeps its prescribed velocity and the pressure `p0`.
#[inline]
pub fn dummy_state(s: &Sums, prescribed: [f64; 2], g: [f64; 2], w0: f64, p0: f64) -> [f64; 3] {
    let [sw, su, sv, sp, srx, sry] = *s;
    let [up, vp] = prescribed;
    if sw > 1e-12 * w0 {
        let pg = g[0] * srx + g[1] * sry;
        [2.0 * up - su / sw, 2.0 * vp - sv / sw, (sp + pg) / sw]
    } else {
        [up, vp, p0]
    }
}
