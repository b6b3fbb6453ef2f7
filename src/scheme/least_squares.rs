//! A Laplacian exact for quadratic fields on any particle arrangement: weighted least
//! squares over the kernel support (the LSMPS operator of Tamai & Koshizuka 2014, with the
//! kernel as weight; docs/physics.md §4).
//!
//! Around particle a, with s_b = (x_b − x_a)/h and p(s) = (s_x, s_y, s_x²/2, s_x s_y, s_y²/2),
//! the fit of φ_b − φ_a by g·s + ½ sᵀHs minimises Σ_b ω_b (φ_b − φ_a − cᵀp(s_b))², ω_b = V_b W_ab:
//!   M c = Σ_b ω_b p_b (φ_b − φ_a),   M = Σ_b ω_b p_b p_bᵀ.
//! The Laplacian is (c₃ + c₅)/h², so with λ = M⁻¹ e, e = (0, 0, 1, 0, 1),
//!   ∇²φ_a = Σ_b w_ab (φ_b − φ_a),   w_ab = ω_b λ·p_b / h².
//! For a quadratic φ the residual is zero, so the sum is exact to round-off wherever M is
//! regular; where it is near-singular (too few or collinear neighbours) there is no
//! consistent stencil and the caller falls back to its pair operator.

use nalgebra::{Matrix5, Vector5};

/// The monomials of the fit at the scaled offset (sx, sy).
#[inline(always)]
fn monomials(sx: f64, sy: f64) -> Vector5<f64> {
    Vector5::new(sx, sy, 0.5 * sx * sx, sx * sy, 0.5 * sy * sy)
}

/// The smallest pivot, relative to the largest diagonal entry, accepted in the Cholesky
/// factor of M: below it the stencil does not resolve a quadratic.
const MIN_PIVOT: f64 = 1e-8;

/// Weights w_b with ∇²φ_a ≈ Σ_b w_b (φ_b − φ_a) into `out`, for neighbours at offsets
/// `r[b]` = x_b − x_a with weights `omega[b]` = V_b W_ab, at smoothing length h; false (and
/// `out` untouched) where M is near-singular.
pub fn weights(r: &[(f64, f64)], omega: &[f64], h: f64, out: &mut [f64]) -> bool {
    let inv_h = 1.0 / h;
    let p = |&(x, y): &(f64, f64)| monomials(x * inv_h, y * inv_h);
    let mut m = Matrix5::zeros();
    for (rb, &w) in r.iter().zip(omega) {
        let pb = p(rb);
        m.ger(w, &pb, &pb, 1.0);
    }
    let scale = m.diagonal().max();
    if !(scale > 0.0) {
        return false;
    }
    let Some(chol) = m.cholesky() else {
        return false;
    };
    let l = chol.l_dirty();
    let pivot = (0..5)
        .map(|i| l[(i, i)] * l[(i, i)])
        .fold(f64::MAX, f64::min);
    if pivot < MIN_PIVOT * scale {
        return false;
    }
    let lambda = chol.solve(&Vector5::new(0.0, 0.0, 1.0, 0.0, 1.0));
    let k = inv_h * inv_h;
    for ((o, rb), &w) in out.iter_mut().zip(r).zip(omega) {
        *o = w * lambda.dot(&p(rb)) * k;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, QuinticSpline, Scaled};

    /// A lattice of spacing dx around the origin, every point moved by up to `jitter`·dx
    /// (a fixed pseudo-random sequence), inside the quintic's support at h = 1.2 dx.
    fn perturbed(jitter: f64) -> (Vec<(f64, f64)>, Vec<f64>, f64) {
        let (dx, h) = (0.01, 0.012);
        let k = Scaled::<QuinticSpline>::new(h);
        let mut seed = 12345u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let (mut r, mut omega) = (Vec::new(), Vec::new());
        for i in -5i32..=5 {
            for j in -5i32..=5 {
                if (i, j) == (0, 0) {
                    continue;
                }
                let x = (i as f64 + 2.0 * jitter * rand()) * dx;
                let y = (j as f64 + 2.0 * jitter * rand()) * dx;
                let d = x.hypot(y);
                if d < QuinticSpline::SUPPORT * h {
                    r.push((x, y));
                    omega.push(dx * dx * k.w(d));
                }
            }
        }
        (r, omega, h)
    }

    /// Σ_b w_b (φ(x_a + r_b) − φ(x_a)) at x_a = (0.3, −0.2).
    fn apply(w: &[f64], r: &[(f64, f64)], phi: impl Fn(f64, f64) -> f64) -> f64 {
        let (xa, ya) = (0.3, -0.2);
        let pa = phi(xa, ya);
        w.iter()
            .zip(r)
            .map(|(w, &(x, y))| w * (phi(xa + x, ya + y) - pa))
            .sum()
    }

    /// Exact, to round-off, for every polynomial of degree two on a lattice perturbed by 15 %
    /// of Δx, where the Morris form is off by the lattice sum (and is not exact for a
    /// linear field once the lattice is not symmetric).
    #[test]
    fn exact_for_quadratics_on_a_perturbed_lattice() {
        let (r, omega, h) = perturbed(0.15);
        let mut w = vec![0.0; r.len()];
        assert!(weights(&r, &omega, h, &mut w), "a full support is regular");
        let cases: [(&dyn Fn(f64, f64) -> f64, f64); 6] = [
            (&|_, _| 1.0, 0.0),
            (&|x, _| 3.0 * x, 0.0),
            (&|_, y| -2.0 * y, 0.0),
            (&|x, y| x * x + 0.5 * y * y, 3.0),
            (&|x, y| 4.0 * x * y, 0.0),
            (
                &|x, y| 2.0 * x * x - 7.0 * x * y + 0.5 * y - 3.0 * y * y,
                -2.0,
            ),
        ];
        for (k, (phi, want)) in cases.iter().enumerate() {
            let got = apply(&w, &r, phi);
            assert!((got - want).abs() < 1e-8, "field {k}: {got} vs {want}");
        }
        // A cubic is not exact: the operator is second-order consistent, not more.
        let cubic = apply(&w, &r, |x, _| x * x * x);
        assert!((cubic - 6.0 * 0.3).abs() > 1e-6, "{cubic}");
    }

    /// Collinear neighbours cannot resolve a quadratic in two dimensions: no stencil.
    #[test]
    fn a_degenerate_support_has_no_weights() {
        let r: Vec<(f64, f64)> = (1..6).map(|i| (0.01 * i as f64, 0.0)).collect();
        assert!(!weights(&r, &[1.0; 5], 0.012, &mut [0.0; 5]));
        assert!(!weights(&[], &[], 0.012, &mut []));
    }
}
