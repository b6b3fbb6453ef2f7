//! Fictitious boundary particles of Morris, Fox & Zhu 1997 (J. Comput. Phys. 136:214, §3;
//! docs/physics.md §6b): lattice particles fill the wall to the kernel support; in the viscous
//! term each one takes, for fluid particle a, the velocity extrapolated linearly across the
//! wall so that the interpolant equals the wall velocity on the wall line:
//! v_b = v_w − (d_b/d_a)(v_a − v_w), i.e. v_ab = β (v_a − v_w) with
//! β = min(β_max, 1 + d_b/d_a), β_max = 1.5 (the cap keeps v_ab bounded as d_a → 0).
//! Density and pressure of the fictitious particles stay at ρ₀ and P(ρ₀) (implementations
//! differ; docs/physics.md leaves it open, and fixed values keep this wall a single-factor change
//! from the paper's).

/// Cap on the extrapolation factor (Morris et al. 1997).
pub const BETA_MAX: f64 = 1.5;

/// Where a fictitious particle at (x, y) meets the fluid box [lo, hi]: the contact point
/// (the particle clamped to the box along the non-periodic axes, so corner particles look
/// along the diagonal to the corner), the unit normal towards it and its distance d_b.
pub fn contact(
    x: f64,
    y: f64,
    lo: [f64; 2],
    hi: [f64; 2],
    periodic: [bool; 2],
) -> ([f64; 2], [f64; 2], f64) {
    let clamp = |v: f64, k: usize| {
        if periodic[k] {
            v
        } else {
            v.clamp(lo[k], hi[k])
        }
    };
    let c = [clamp(x, 0), clamp(y, 1)];
    let d = (c[0] - x).hypot(c[1] - y);
    let n = if d > 0.0 {
        [(c[0] - x) / d, (c[1] - y) / d]
    } else {
        [0.0, 0.0]
    };
    (c, n, d)
}

/// β = min(β_max, 1 + d_b/d_a); β_max when a is on or past the wall line.
#[inline(always)]
pub fn beta(d_a: f64, d_b: f64) -> f64 {
    if d_a <= 0.0 {
        BETA_MAX
    } else {
        (1.0 + d_b / d_a).min(BETA_MAX)
    }
}

/// Relative velocity v_a − v_b seen by the viscous term for fluid particle a (velocity
/// `va`, normal distance `d_a` from the wall line) and fictitious particle b (wall velocity
/// `vw`, distance `d_b` behind the line).
#[inline(always)]
pub fn relative_velocity(va: [f64; 2], vw: [f64; 2], d_a: f64, d_b: f64) -> [f64; 2] {
    let b = beta(d_a, d_b);
    [b * (va[0] - vw[0]), b * (va[1] - vw[1])]
}

/// The fictitious particle's own extrapolated velocity, v_b = v_a − v_ab.
pub fn ghost_velocity(va: [f64; 2], vw: [f64; 2], d_a: f64, d_b: f64) -> [f64; 2] {
    let r = relative_velocity(va, vw, d_a, d_b);
    [va[0] - r[0], va[1] - r[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Linear interpolation between a (at +d_a) and its ghost b (at −d_b) gives the wall
    /// velocity on the wall line whenever β is below its cap, for a moving lid as well.
    #[test]
    fn ghost_velocity_extrapolates_to_the_wall_value() {
        let vw = [1.0, 0.0];
        for (d_a, d_b) in [(1.5, 0.5), (2.0, 1.0), (2.5, 1.0), (3.0, 0.5)] {
            let va = [0.3, -0.2];
            let vb = ghost_velocity(va, vw, d_a, d_b);
            let t = d_a / (d_a + d_b);
            for c in 0..2 {
                let at_wall = va[c] + t * (vb[c] - va[c]);
                assert!((at_wall - vw[c]).abs() < 1e-14, "{d_a} {d_b}: {at_wall}");
            }
        }
        // Close to the wall the cap applies: v_ab = 1.5 (v_a − v_w).
        assert_eq!(
            relative_velocity([2.0, 0.0], [0.0, 0.0], 0.1, 1.0),
            [3.0, 0.0]
        );
        assert_eq!(beta(0.0, 1.0), BETA_MAX);
    }
}
