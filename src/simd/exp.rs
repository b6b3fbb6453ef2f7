//! e^x in the lanes' own arithmetic: Cody & Waite's reduction x = n ln 2 + r, |r| ≤ ½ ln 2
//! (Cody & Waite 1980, "Software Manual for the Elementary Functions", ch. 6), the Taylor
//! polynomial of e^r to degree 13 (its remainder r¹⁴/14! < 5e-18 is below half an ulp) in
//! Estrin's form (depth 8 instead of Horner's 26 dependent operations: a pair loop's exp
//! waits on latency, not throughput), and 2ⁿ built in the exponent bits. Written once over
//! [`Real`], so f64, [`super::F2`] and [`super::F4`] compute the same bits, and a vector
//! takes one polynomial per group of lanes instead of one libm call per lane (docs/performance.md
//! has what that saves the Gaussian kernel).

use super::Real;

/// 1.5·2⁵²: for |y| < 2⁵¹, y + SHIFT rounds y to the nearest integer n and holds n in the low
/// mantissa bits (its ulp is 1), which [`Real::pow2_shifted`] reads.
const SHIFT: f64 = 6_755_399_441_055_744.0;
/// ln 2 = LN2_HI + LN2_LO; LN2_HI ends in 21 zero bits, so n·LN2_HI is exact (fdlibm).
const LN2_HI: f64 = 6.931_471_803_691_238_164_9e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
/// Below LO, e^x < 3.3e-308 is returned as 0; above HI, as infinity.
const LO: f64 = -708.0;
const HI: f64 = 709.0;

/// 1/k! for k = 0..13, the Taylor coefficients of e^r.
const TAYLOR: [f64; 14] = {
    let mut c = [1.0; 14];
    let mut k = 1;
    while k < 14 {
        c[k] = c[k - 1] / k as f64;
        k += 1;
    }
    c
};

/// Σ TAYLOR[k] rᵏ by Estrin: pairs in r, then in r², r⁴ and r⁸.
#[inline(always)]
fn taylor<T: Real>(r: T) -> T {
    let c = |k: usize| T::splat(TAYLOR[k]);
    let a = |k: usize| c(k) + c(k + 1) * r;
    let (r2, r4) = (r * r, r * r * (r * r));
    let b0 = a(0) + a(2) * r2;
    let b1 = a(4) + a(6) * r2;
    let b2 = a(8) + a(10) * r2;
    let lo = b0 + b1 * r4;
    let hi = b2 + a(12) * r4;
    lo + hi * (r4 * r4)
}

/// e^x, lane by lane; NaN gives NaN.
#[inline(always)]
pub fn exp<T: Real>(x: T) -> T {
    let s = T::splat;
    // min(max(x, LO), HI), with the one `max` the lanes have.
    let xc = -(-(x.max(s(LO)))).max(s(-HI));
    let t = xc * s(std::f64::consts::LOG2_E) + s(SHIFT);
    let n = t - s(SHIFT);
    let r = (xc - n * s(LN2_HI)) - n * s(LN2_LO);
    let p = taylor(r);
    // x − x is 0, or NaN where x is not finite; the infinities are set just below.
    let e = p * t.pow2_shifted() + (x - x);
    let e = x.select_lt(LO, s(0.0), e);
    (-x).select_lt(-HI, s(f64::INFINITY), e)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within 2ε (relative) of libm's e^x from −708 to 709 (the worst on this grid is 1.93ε,
    /// on [−9, 0] too), and the edges.
    #[test]
    fn agrees_with_libm() {
        let mut worst = 0.0f64;
        for k in 0..=200_000 {
            let x = LO + (HI - LO) * k as f64 / 200_000.0;
            let (ours, libm) = (exp(x), x.exp());
            worst = worst.max((ours - libm).abs() / libm);
        }
        for x in [-9.0, -1.0, -1e-300, 0.0, 1e-10, 0.5] {
            worst = worst.max((exp(x) - x.exp()).abs() / x.exp());
        }
        assert!(
            worst <= 2.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-1e30), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(1e3), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
    }
}
