use super::Kernel;

/// Wendland C4 (Wendland 1995; Dehnen & Aly 2012 with H = 2h), support 2h, σ₂ = 9/(4π).
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC4;

impl Kernel for WendlandC4 {
    const NAME: &'static str = "wendland-c4";
    const SUPPORT: f64 = 2.0;
    const SIGMA_2D: f64 = 9.0 / (4.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w(q: f64) -> f64 {
        let t = (1.0 - 0.5 * q).max(0.0);
        t.powi(6) * (35.0 / 12.0 * q * q + 3.0 * q + 1.0)
    }

    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let t = (1.0 - 0.5 * q).max(0.0);
        -(14.0 / 3.0) * q * (1.0 + 2.5 * q) * t.powi(5)
    }
}
