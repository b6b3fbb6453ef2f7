use super::Kernel;

/// Cubic B-spline M4 (Monaghan & Lattanzio 1985), support 2h, σ₂ = 10/(7π).
///
/// The paper's eq. (6) prints the outer branch as (2 − s³)/4; the correct branch is (2 − s)³/4
/// (PHYSICS.md §12, erratum 4), and the normalisation σ₂/h² is missing from the print.
#[derive(Clone, Copy, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic";
    const SUPPORT: f64 = 2.0;
    const SIGMA_2D: f64 = 10.0 / (7.0 * std::f64::consts::PI);

    #[inline(always)]
    fn w(q: f64) -> f64 {
        if q < 1.0 {
            1.0 - 1.5 * q * q + 0.75 * q * q * q
        } else if q < 2.0 {
            let t = 2.0 - q;
            0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn dw(q: f64) -> f64 {
        if q < 1.0 {
            -3.0 * q + 2.25 * q * q
        } else if q < 2.0 {
            let t = 2.0 - q;
            -0.75 * t * t
        } else {
            0.0
        }
    }
}
