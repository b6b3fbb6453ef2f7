use super::Kernel;
use crate::simd::Real;

/// Gaussian truncated at 3h (Gingold & Monaghan 1977), renormalised for the lost tail:
/// σ₂ = 1/(π(1 − e⁻⁹)) (docs/physics.md §2). The kernel jumps by e⁻⁹σ₂/h² at r = 3h. The one
/// kernel that is a function of r² alone: w'(q)/q = −2e^{−q²}, no division.
#[derive(Clone, Copy, Debug, Default)]
pub struct Gaussian;

impl Kernel for Gaussian {
    const NAME: &'static str = "gaussian";
    const SUPPORT: f64 = 3.0;
    const INFLECTION: f64 = std::f64::consts::FRAC_1_SQRT_2;
    const SUMMARY: &'static str = "Gaussian truncated at 3h, renormalised";
    const CITATION: &'static str = "Gingold & Monaghan 1977";
    // e⁻⁹ = 1.2340980408667956e-4
    const SIGMA_2D: f64 = 1.0 / (std::f64::consts::PI * (1.0 - 1.234_098_040_866_795_6e-4));

    #[inline(always)]
    fn w<T: Real>(q: T) -> T {
        q.select_lt(3.0, (-(q * q)).exp(), T::splat(0.0))
    }

    #[inline(always)]
    fn dw_q<T: Real>(q: T) -> (T, T) {
        (
            q.select_lt(3.0, T::splat(-2.0) * (-(q * q)).exp(), T::splat(0.0)),
            T::splat(1.0),
        )
    }
}
