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
//! With `wall_velocity = "linear"` the dummy velocity is extrapolated linearly in the
//! distance to the wall instead of mirrored:
//!   v̂_w = v_w + β_w (v_w − ṽ_w),  β_w = d_w / d̄_w,
//! with d_w the dummy particle's depth behind the wall and d̄_w the Shepard mean distance of
//! the fluid in front of it (ṽ_w is the Shepard value at that mean point). This is Morris,
//! Fox & Zhu's (1997) distance ratio applied to Adami's average: v̂ is exact for a velocity
//! linear in the wall distance, where the mirror (β = 1) is exact only if d̄_w = d_w. On the
//! lattice (quintic, h = Δx) the first layer, 0.5Δx behind the wall, sees the fluid's mean
//! 0.53Δx in front (β = 0.94), but the second, 1.5Δx behind, reaches only the first fluid row
//! (β = 3): the mirror gives the deeper layers the first layer's velocity. That error acts
//! like a slip of a fraction of Δx: on Poiseuille with the least-squares Laplacian it is the
//! floor of the field error (docs/physics.md §6c).
//!
//! g is the uniform body acceleration of `Params::gravity` (zero in the three scenes) and
//! a_w = 0 (walls at rest, or a lid moving steadily). The manufactured Stokes forcing is not
//! a g: viscosity, not a pressure gradient, balances it, so it does not enter eq. 27.
//!
//! The sums are gathered by the pair loop (`solver::passes`); this file holds the model.

/// The sums a dummy particle w takes over the fluid f around it: Σ W, Σ W u, Σ W v, Σ W p,
/// Σ W ρ (x_w − x_f), Σ W ρ (y_w − y_f), Σ W (x_w − x_f), Σ W (y_w − y_f).
pub type Sums = [f64; 8];

/// Where a dummy particle faces the fluid: the unit normal from it towards the wall line
/// and its depth behind it, [n_x, n_y, d_w].
pub type Plane = [f64; 3];

/// The plane of every wall particle of a box [lo, hi] with the given periodic axes (corner
/// particles look along the diagonal to the corner: `morris1997::contact`).
pub fn planes(x: &[f64], y: &[f64], lo: [f64; 2], hi: [f64; 2], periodic: [bool; 2]) -> Vec<Plane> {
    let plane = |(&x, &y)| {
        let (_, n, d) = super::morris1997::contact(x, y, lo, hi, periodic);
        [n[0], n[1], d]
    };
    x.iter().zip(y).map(plane).collect()
}

/// β_w = d_w / d̄_w from the Shepard mean offset r̄ = Σ s_f (x_w − x_f) of the fluid
/// around the dummy particle: d̄_w = −r̄·n − d_w. None (the mirror) where the mean fluid
/// point is not at least 0.1h in front of the wall, or the particle is on it.
#[inline]
pub fn extrapolation(mean_offset: [f64; 2], plane: Plane, h: f64) -> Option<f64> {
    let [nx, ny, depth] = plane;
    let front = -(mean_offset[0] * nx + mean_offset[1] * ny) - depth;
    (front > 0.1 * h && depth > 0.0).then(|| depth / front)
}

/// The dummy particle's (u, v) for the viscous sum and its pressure, from its sums, its
/// prescribed velocity, the uniform body acceleration g and, for the linear velocity, its
/// plane and h. A particle that no fluid reaches (Σ W below 1e-12 W(0)) keeps its
/// prescribed velocity and the pressure `p0`.
#[inline]
pub fn dummy_state(
    s: &Sums,
    prescribed: [f64; 2],
    g: [f64; 2],
    (w0, p0): (f64, f64),
    linear: Option<(Plane, f64)>,
) -> [f64; 3] {
    let [sw, su, sv, sp, srx, sry, ox, oy] = *s;
    let [up, vp] = prescribed;
    if sw <= 1e-12 * w0 {
        return [up, vp, p0];
    }
    let p = (sp + (g[0] * srx + g[1] * sry)) / sw;
    match linear.and_then(|(plane, h)| extrapolation([ox / sw, oy / sw], plane, h)) {
        Some(b) => [up + b * (up - su / sw), vp + b * (vp - sv / sw), p],
        None => [2.0 * up - su / sw, 2.0 * vp - sv / sw, p],
    }
}
