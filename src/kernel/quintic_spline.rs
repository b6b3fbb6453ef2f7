use super::Kernel;

/// Quintic B-spline M6 (Morris, Fox & Zhu 1997), support 3h, σ₂ = 7/(478π).
#[derive(Clone, Copy, Debug, Default)]
pub struct QuinticSpline;

impl Kernel for QuinticSpline {
    const NAME: &'static str = "quintic";
    const SUPPORT: f64 = 3.0;
    const SIGMA_2D: f64 = 7.0 / (478.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w(q: f64) -> f64 {
        let t3 = (3.0 - q).max(0.0);
        let t2 = (2.0 - q).max(0.0);
        let t1 = (1.0 - q).max(0.0);
        t3.powi(5) - 6.0 * t2.powi(5) + 15.0 * t1.powi(5)
    }

    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let t3 = (3.0 - q).max(0.0);
        let t2 = (2.0 - q).max(0.0);
        let t1 = (1.0 - q).max(0.0);
        -5.0 * t3.powi(4) + 30.0 * t2.powi(4) - 75.0 * t1.powi(4)
    }
}
