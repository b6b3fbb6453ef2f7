use super::Kernel;
use crate::simd::Real;

/// Quintic B-spline M6 (Morris, Fox & Zhu 1997), support 3h, σ₂ = 7/(478π).
#[derive(Clone, Copy, Debug, Default)]
pub struct QuinticSpline;

/// (max(3 − q, 0), max(2 − q, 0), max(1 − q, 0)).
#[inline(always)]
fn shells<T: Real>(q: T) -> (T, T, T) {
    let z = T::splat(0.0);
    (
        (T::splat(3.0) - q).max(z),
        (T::splat(2.0) - q).max(z),
        (T::splat(1.0) - q).max(z),
    )
}

impl Kernel for QuinticSpline {
    const NAME: &'static str = "quintic";
    const SUPPORT: f64 = 3.0;
    const INFLECTION: f64 = 0.759_30;
    const SUMMARY: &'static str = "quintic B-spline M6, support 3h, sigma = 7/(478 pi)";
    const CITATION: &'static str = "Morris, Fox & Zhu 1997";
    const SIGMA_2D: f64 = 7.0 / (478.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w<T: Real>(q: T) -> T {
        let (t3, t2, t1) = shells(q);
        let p5 = |t: T| {
            let t2 = t * t;
            t2 * t2 * t
        };
        p5(t3) - T::splat(6.0) * p5(t2) + T::splat(15.0) * p5(t1)
    }

    #[inline(always)]
    fn dw_q<T: Real>(q: T) -> (T, T) {
        let (t3, t2, t1) = shells(q);
        let p4 = |t: T| {
            let t2 = t * t;
            t2 * t2
        };
        (
            T::splat(-5.0) * p4(t3) + T::splat(30.0) * p4(t2) - T::splat(75.0) * p4(t1),
            q,
        )
    }
}
