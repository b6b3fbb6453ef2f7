use super::Kernel;
use crate::simd::Real;

/// Wendland C2 ("quintic Wendland", Wendland 1995; Dehnen & Aly 2012 with H = 2h),
/// support 2h, σ₂ = 7/(4π): w = t⁴(2q + 1), t = max(1 − q/2, 0), so w'(q)/q = −5t³ needs
/// no division.
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland-c2";
    const SUPPORT: f64 = 2.0;
    const INFLECTION: f64 = 0.5;
    const SUMMARY: &'static str = "Wendland C2, support 2h, sigma = 7/(4 pi)";
    const CITATION: &'static str = "Wendland 1995; Dehnen & Aly 2012";
    const SIGMA_2D: f64 = 7.0 / (4.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w<T: Real>(q: T) -> T {
        let t = (T::splat(1.0) - T::splat(0.5) * q).max(T::splat(0.0));
        let t2 = t * t;
        t2 * t2 * (T::splat(2.0) * q + T::splat(1.0))
    }

    #[inline(always)]
    fn dw_q<T: Real>(q: T) -> (T, T) {
        let t = (T::splat(1.0) - T::splat(0.5) * q).max(T::splat(0.0));
        (T::splat(-5.0) * t * t * t, T::splat(1.0))
    }
}
