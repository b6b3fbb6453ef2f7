//! Viscous operators (PHYSICS.md §4). Both are written with the dynamic viscosity μ = ρν,
//! which is where public codes slip by a factor ρ₀ (1000 for water), and both in the form the
//! pair loop evaluates: the per-particle factors m ν/ρ of the two particles summed into one
//! pair coefficient, (μ_a + μ_b)/(ρ_a ρ_b) · m = m ν (1/ρ_a + 1/ρ_b).

use crate::simd::Real;

/// One pair's contribution to dv_a/dt (the pair loop negates it for b).
pub trait Viscosity: Copy + Send + Sync + 'static {
    const NAME: &'static str;
    /// `c` = m ν (1/ρ_a + 1/ρ_b); `v` = v_ab; `r` = r_ab; `fvis` = F r²/(r² + η²) and
    /// `d` = F/(r² + η²), with F = (1/r) dW/dr and η² = 0.01 h².
    fn accel<T: Real>(c: T, vx: T, vy: T, rx: T, ry: T, fvis: T, d: T) -> (T, T);
}

/// Morris, Fox & Zhu 1997 (the paper's eq. 8, second term):
/// Σ_b m_b (μ_a + μ_b) v_ab (r_ab·∇_a W_ab) / (ρ_a ρ_b (r² + η²)), μ = ρν; r·∇W = F r².
#[derive(Clone, Copy, Debug, Default)]
pub struct Morris;

impl Viscosity for Morris {
    const NAME: &'static str = "morris";
    #[inline(always)]
    fn accel<T: Real>(c: T, vx: T, vy: T, _rx: T, _ry: T, fvis: T, _d: T) -> (T, T) {
        let k = c * fvis;
        (k * vx, k * vy)
    }
}

/// Monaghan's laminar operator in its physical-viscosity form (Monaghan 2005; Sun et al. 2017):
/// Σ_b m_b (d+2)(μ_a+μ_b)(v_ab·r_ab) / (ρ_a ρ_b (r²+η²)) ∇_a W_ab, with d + 2 = 4 in 2D.
/// This is the α-form with ν = αhc/8 written in terms of ν directly.
#[derive(Clone, Copy, Debug, Default)]
pub struct MonaghanLaminar;

impl Viscosity for MonaghanLaminar {
    const NAME: &'static str = "monaghan";
    #[inline(always)]
    fn accel<T: Real>(c: T, vx: T, vy: T, rx: T, ry: T, _fvis: T, d: T) -> (T, T) {
        let k = T::splat(4.0) * c * (vx * rx + vy * ry) * d;
        (k * rx, k * ry)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, Kernel, QuinticSpline, Scaled};

    /// Σ over a lattice of the operator applied to the quadratic solenoidal field
    /// v = (y², x²) — ∇²v = (2, 2) — at an interior point; returns the ratio to ν∇²v.
    fn lattice_ratio<K: Kernel, V: Viscosity>(h_over_dx: f64) -> [f64; 2] {
        let dx = 0.01;
        let h = h_over_dx * dx;
        let k = Scaled::<K>::new(h);
        let rho = 1000.0;
        let m = rho * dx * dx;
        let nu = 1e-3;
        let (xa, ya) = (0.3, 0.2);
        let va = [ya * ya, xa * xa];
        let reach = (K::SUPPORT * h_over_dx).ceil() as i32 + 1;
        let mut acc = [0.0, 0.0];
        for i in -reach..=reach {
            for j in -reach..=reach {
                if i == 0 && j == 0 {
                    continue;
                }
                let (xb, yb) = (xa + i as f64 * dx, ya + j as f64 * dx);
                let rab = [xa - xb, ya - yb];
                let r2 = rab[0] * rab[0] + rab[1] * rab[1];
                if r2 >= k.support2 {
                    continue;
                }
                let vb = [yb * yb, xb * xb];
                let vab = [va[0] - vb[0], va[1] - vb[1]];
                let (f, eta2) = (k.f(r2.sqrt()), 0.01 * h * h);
                let c = m * nu * (1.0 / rho + 1.0 / rho);
                let (d, fvis) = (f / (r2 + eta2), f * r2 / (r2 + eta2));
                let p = V::accel(c, vab[0], vab[1], rab[0], rab[1], fvis, d);
                acc[0] += p.0;
                acc[1] += p.1;
            }
        }
        [acc[0] / (2.0 * nu), acc[1] / (2.0 * nu)]
    }

    #[test]
    fn morris_reproduces_laplacian_of_quadratic() {
        for hdx in [1.0, 1.3, 2.0] {
            for r in lattice_ratio::<CubicSpline, Morris>(hdx) {
                assert!((r - 1.0).abs() < 0.03, "cubic h/dx={hdx}: ratio {r}");
            }
            for r in lattice_ratio::<QuinticSpline, Morris>(hdx) {
                assert!((r - 1.0).abs() < 0.03, "quintic h/dx={hdx}: ratio {r}");
            }
        }
    }

    #[test]
    fn monaghan_reproduces_laplacian_of_solenoidal_quadratic() {
        // For a solenoidal field the projected operator tends to ν∇²v; lattice anisotropy
        // at small h/dx is larger than Morris' (PHYSICS.md §4), hence the looser bound.
        // Measured: 0.935 at h/dx = 1.3 with the quintic.
        for (hdx, tol) in [(1.3, 0.08), (2.0, 0.03)] {
            for r in lattice_ratio::<QuinticSpline, MonaghanLaminar>(hdx) {
                assert!((r - 1.0).abs() < tol, "quintic h/dx={hdx}: ratio {r}");
            }
        }
    }
}
