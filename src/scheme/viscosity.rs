//! Viscous operators (docs/physics.md §4). Both are written with the dynamic viscosity μ = ρν,
//! which is where public codes slip by a factor ρ₀ (1000 for water), and both in the form the
//! pair loop evaluates: the per-particle factors m ν/ρ of the two particles summed into one
//! pair coefficient, (μ_a + μ_b)/(ρ_a ρ_b) · m = m ν (1/ρ_a + 1/ρ_b).

use crate::kernel::{Kernel, Scaled};
use crate::simd::Real;

/// One pair's contribution to dv_a/dt (the pair loop negates it for b).
pub trait Viscosity: Copy + Send + Sync + 'static {
    const NAME: &'static str;
    /// The force lies along r_ab (v_ab·r_ab r_ab) rather than along v_ab.
    const PROJECTED: bool;
    /// The operator's weights belong to each particle's row, not to the pair: it has no
    /// pair form and is assembled as a matrix only (`solver::viscous`).
    const ROW_WEIGHTS: bool = false;
    /// `c` = m ν (1/ρ_a + 1/ρ_b); `v` = v_ab; `r` = r_ab; `fvis` = F r²/(r² + η²) and
    /// `d` = F/(r² + η²), with F = (1/r) dW/dr and η the variant's regularisation (0.1h).
    fn accel<T: Real>(c: T, vx: T, vy: T, rx: T, ry: T, fvis: T, d: T) -> (T, T);
}

/// Morris, Fox & Zhu 1997 (the paper's eq. 8, second term):
/// Σ_b m_b (μ_a + μ_b) v_ab (r_ab·∇_a W_ab) / (ρ_a ρ_b (r² + η²)), μ = ρν; r·∇W = F r².
#[derive(Clone, Copy, Debug, Default)]
pub struct Morris;

impl Viscosity for Morris {
    const NAME: &'static str = "morris";
    const PROJECTED: bool = false;
    #[inline(always)]
    fn accel<T: Real>(c: T, vx: T, vy: T, _rx: T, _ry: T, fvis: T, _d: T) -> (T, T) {
        let k = c * fvis;
        (k * vx, k * vy)
    }
}

/// The least-squares Laplacian ν∇²v (`scheme::least_squares`; Tamai & Koshizuka 2014),
/// exact for quadratic velocity fields on any arrangement. Its weights are per row, so it
/// runs with the implicit viscous step, which assembles it; the pair loop, which then
/// leaves the viscous term out, sees Morris' form.
#[derive(Clone, Copy, Debug, Default)]
pub struct LeastSquares;

impl Viscosity for LeastSquares {
    const NAME: &'static str = "least-squares";
    const PROJECTED: bool = false;
    const ROW_WEIGHTS: bool = true;
    #[inline(always)]
    fn accel<T: Real>(c: T, vx: T, vy: T, rx: T, ry: T, fvis: T, d: T) -> (T, T) {
        Morris::accel(c, vx, vy, rx, ry, fvis, d)
    }
}

/// Monaghan's laminar operator in its physical-viscosity form (Monaghan 2005; Sun et al. 2017):
/// Σ_b m_b (d+2)(μ_a+μ_b)(v_ab·r_ab) / (ρ_a ρ_b (r²+η²)) ∇_a W_ab, with d + 2 = 4 in 2D.
/// This is the α-form with ν = αhc/8 written in terms of ν directly.
#[derive(Clone, Copy, Debug, Default)]
pub struct MonaghanLaminar;

impl Viscosity for MonaghanLaminar {
    const NAME: &'static str = "monaghan";
    const PROJECTED: bool = true;
    #[inline(always)]
    fn accel<T: Real>(c: T, vx: T, vy: T, rx: T, ry: T, _fvis: T, d: T) -> (T, T) {
        let k = T::splat(4.0) * c * (vx * rx + vy * ry) * d;
        (k * rx, k * ry)
    }
}

/// η² at smoothing length h for the variant's η/h: Morris' 0.01h² when it sets none
/// (written as the pair loop always wrote it, so the default keeps its bits).
pub fn eta2(eta_over_h: Option<f64>, h: f64) -> f64 {
    match eta_over_h {
        None => 0.01 * h * h,
        Some(e) => (e * h).powi(2),
    }
}

/// Λ = λ_max h²/ν: the fastest decay rate of an operator's lattice modes, on the square
/// lattice at h/Δx with η = `eta_over_h`·h (None: 0.1h), in units of ν/h².
///
/// Derivation. For a velocity mode v_b = v̂ e^{ik·x_b} on a lattice of spacing Δx (V_b = Δx²)
/// both operators are linear in v, and with F_ab ≤ 0
///   Morris:   dv_a/dt = −λ(k) v̂ e^{ik·x_a},  λ(k) = 2ν Σ_b V_b |F_ab| r²/(r² + η²) (1 − cos k·r_ab);
///   Monaghan: dv_a/dt = −M(k) v̂ e^{ik·x_a},  M(k) = 8ν Σ_b V_b |F_ab| (r ⊗ r)/(r² + η²) (1 − cos k·r_ab),
/// with the largest eigenvalue of M(k) as its rate. An explicit step of a decay at rate λ is
/// stable for λΔt ≤ 2. Λ is the maximum over k of the Brillouin zone (a 33 × 33 grid of
/// k ∈ [0, π/Δx]², the maximum sits at its corner or edges).
///
/// Measured with this function: Morris 5.67 and Monaghan 15.8 for the cubic at h = 1.3Δx, so
/// Morris' Δt = 0.125h²/ν puts the Morris operator at λΔt = 0.71 and the Monaghan one at
/// 1.97, at the stability edge; for the quintic at h = Δx, 3.81 and 10.4.
pub fn lattice_rate<K: Kernel, V: Viscosity>(h_over_dx: f64, eta_over_h: Option<f64>) -> f64 {
    let (dx, h) = (1.0, h_over_dx);
    let k = Scaled::<K>::new(h);
    let reach = (K::SUPPORT * h).ceil() as i32 + 1;
    let eta2 = eta2(eta_over_h, h);
    let mut offsets = Vec::new();
    for i in -reach..=reach {
        for j in -reach..=reach {
            let r2 = (i * i + j * j) as f64 * dx * dx;
            if (i, j) != (0, 0) && r2 < k.support2 {
                offsets.push((i as f64 * dx, j as f64 * dx, r2, -k.f(r2.sqrt())));
            }
        }
    }
    let n = 33;
    let mut best = 0.0f64;
    for a in 0..n {
        for b in 0..n {
            let kx = std::f64::consts::PI * a as f64 / (n - 1) as f64;
            let ky = std::f64::consts::PI * b as f64 / (n - 1) as f64;
            let (mut s, mut mxx, mut mxy, mut myy) = (0.0, 0.0, 0.0, 0.0);
            for &(x, y, r2, f) in &offsets {
                let c = 1.0 - (kx * x + ky * y).cos();
                s += 2.0 * f * r2 / (r2 + eta2) * c;
                let g = 8.0 * f / (r2 + eta2) * c;
                (mxx, mxy, myy) = (mxx + g * x * x, mxy + g * x * y, myy + g * y * y);
            }
            let rate = if V::PROJECTED {
                // Largest eigenvalue of [[mxx, mxy], [mxy, myy]].
                0.5 * (mxx + myy) + (0.25 * (mxx - myy).powi(2) + mxy * mxy).sqrt()
            } else {
                s
            };
            best = best.max(rate);
        }
    }
    best * h * h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, Kernel, QuinticSpline, Scaled};

    /// Σ over a lattice of the operator applied to the quadratic solenoidal field
    /// v = (y², x²) — ∇²v = (2, 2) — at an interior point, with η = 0.1h; returns the ratio
    /// to ν∇²v.
    fn lattice_ratio<K: Kernel, V: Viscosity>(h_over_dx: f64) -> [f64; 2] {
        lattice_ratio_eta::<K, V>(h_over_dx, None)
    }

    fn lattice_ratio_eta<K: Kernel, V: Viscosity>(h_over_dx: f64, eta: Option<f64>) -> [f64; 2] {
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
                let (f, eta2) = (k.f(r2.sqrt()), eta2(eta, h));
                let c = m * nu * (1.0 / rho + 1.0 / rho);
                let (d, fvis) = (f / (r2 + eta2), f * r2 / (r2 + eta2));
                let p = V::accel(c, vab[0], vab[1], rab[0], rab[1], fvis, d);
                acc[0] += p.0;
                acc[1] += p.1;
            }
        }
        [acc[0] / (2.0 * nu), acc[1] / (2.0 * nu)]
    }

    /// The rates this module's doc quotes, and Morris' step keeping the Morris operator well
    /// inside the explicit limit λΔt ≤ 2 but not the projected one.
    #[test]
    fn lattice_rates_of_the_operators() {
        let (m, p) = (
            lattice_rate::<CubicSpline, Morris>(1.3, None),
            lattice_rate::<CubicSpline, MonaghanLaminar>(1.3, None),
        );
        assert!(
            (m - 5.67).abs() < 0.01 && (p - 15.76).abs() < 0.02,
            "{m} {p}"
        );
        assert!(0.125 * m < 1.0 && 0.125 * p > 1.9);
        let q = lattice_rate::<QuinticSpline, Morris>(1.0, None);
        assert!((q - 3.81).abs() < 0.01, "{q}");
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

    /// η biases the Laplacian by about −(η/r)² on the nearest neighbours at every
    /// resolution: the quintic at h = Δx is 0.6 % weak with η = 0.1h and within 0.1 % with
    /// η = 0.001h, where only the lattice sum's own error is left.
    #[test]
    fn the_regularisation_sets_a_resolution_free_bias() {
        let [r, _] = lattice_ratio_eta::<QuinticSpline, Morris>(1.0, None);
        assert!((r - 0.99396).abs() < 1e-4, "{r}");
        let [r, _] = lattice_ratio_eta::<QuinticSpline, Morris>(1.0, Some(1e-3));
        assert!((r - 1.0008).abs() < 1e-4, "{r}");
        let [r, _] = lattice_ratio_eta::<QuinticSpline, Morris>(2.0, Some(1e-3));
        assert!((r - 1.0).abs() < 1e-4, "{r}");
    }

    #[test]
    fn monaghan_reproduces_laplacian_of_solenoidal_quadratic() {
        // For a solenoidal field the projected operator tends to ν∇²v; lattice anisotropy
        // at small h/dx is larger than Morris' (docs/physics.md §4), hence the looser bound.
        // Measured: 0.935 at h/dx = 1.3 with the quintic.
        for (hdx, tol) in [(1.3, 0.08), (2.0, 0.03)] {
            for r in lattice_ratio::<QuinticSpline, MonaghanLaminar>(hdx) {
                assert!((r - 1.0).abs() < tol, "quintic h/dx={hdx}: ratio {r}");
            }
        }
    }
}
