use super::Kernel;
use crate::simd::Real;

/// Wendland C4 (Wendland 1995; Dehnen & Aly 2012 with H = 2h), support 2h, σ₂ = 9/(4π):
/// w = t⁶(35q²/12 + 3q + 1), t = max(1 − q/2, 0), so w'(q)/q = −(14/3)(1 + 5q/2)t⁵.
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC4;

impl Kernel for WendlandC4 {
    const NAME: &'static str = "wendland-c4";
    const SUPPORT: f64 = 2.0;
    const INFLECTION: f64 = 0.471_14;
    const SUMMARY: &'static str = "Wendland C4, support 2h, sigma = 9/(4 pi)";
    const CITATION: &'static str = "Wendland 1995; Dehnen & Aly 2012";
    const SIGMA_2D: f64 = 9.0 / (4.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w<T: Real>(q: T) -> T {
        let t = (T::splat(1.0) - T::splat(0.5) * q).max(T::splat(0.0));
        let t3 = t * t * t;
        t3 * t3 * (T::splat(35.0 / 12.0) * q * q + T::splat(3.0) * q + T::splat(1.0))
    }

    #[inline(always)]
    fn dw_q<T: Real>(q: T) -> (T, T) {
        let t = (T::splat(1.0) - T::splat(0.5) * q).max(T::splat(0.0));
        let t2 = t * t;
        let t5 = t2 * t2 * t;
        (
            T::splat(-14.0 / 3.0) * (T::splat(1.0) + T::splat(2.5) * q) * t5,
            T::splat(1.0),
        )
    }
}
