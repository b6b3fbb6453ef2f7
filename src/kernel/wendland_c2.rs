use super::Kernel;

/// Wendland C2 ("quintic Wendland", Wendland 1995; Dehnen & Aly 2012 with H = 2h),
/// support 2h, σ₂ = 7/(4π).
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland-c2";
    const SUPPORT: f64 = 2.0;
    const SIGMA_2D: f64 = 7.0 / (4.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w(q: f64) -> f64 {
        let t = (1.0 - 0.5 * q).max(0.0);
        t.powi(4) * (2.0 * q + 1.0)
    }

    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let t = (1.0 - 0.5 * q).max(0.0);
        -5.0 * q * t.powi(3)
    }
}
