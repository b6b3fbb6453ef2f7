use super::Kernel;
use crate::simd::Real;

/// Cubic B-spline M4 (Monaghan & Lattanzio 1985), support 2h, σ₂ = 10/(7π).
///
/// The paper's eq. (6) prints the outer branch as (2 − s³)/4; the correct branch is (2 − s)³/4
/// (docs/physics.md §12, erratum 4), and the normalisation σ₂/h² is missing from the print.
///
/// Branch-free: with t₂ = max(2 − q, 0) and t₁ = max(1 − q, 0), w = t₂³/4 − t₁³, which
/// expands to 1 − 3q²/2 + 3q³/4 for q < 1 and to (2 − q)³/4 for 1 ≤ q < 2.
#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic";
    const SUPPORT: f64 = 2.0;
    const INFLECTION: f64 = 2.0 / 3.0;
    const SUMMARY: &'static str = "cubic B-spline M4, support 2h, sigma = 10/(7 pi)";
    const CITATION: &'static str = "Monaghan & Lattanzio 1985";
    const SIGMA_2D: f64 = 10.0 / (7.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w<T: Real>(q: T) -> T {
        let t2 = (T::splat(2.0) - q).max(T::splat(0.0));
        let t1 = (T::splat(1.0) - q).max(T::splat(0.0));
        T::splat(0.25) * t2 * t2 * t2 - t1 * t1 * t1
    }

    #[inline(always)]
    fn dw_q<T: Real>(q: T) -> (T, T) {
        let t2 = (T::splat(2.0) - q).max(T::splat(0.0));
        let t1 = (T::splat(1.0) - q).max(T::splat(0.0));
        (T::splat(-0.75) * t2 * t2 + T::splat(3.0) * t1 * t1, q)
    }
}
