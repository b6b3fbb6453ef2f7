//! Lanes of f64 for the pair loop: [`F2`] (one SSE2 vector) and [`F4`] (one AVX vector, or
//! two [`F2`] without AVX). Every operation is a correctly rounded IEEE one, or built of them
//! (`exp`, in exp.rs), so a lane computes exactly what the scalar code computes: [`Real`] is
//! implemented for f64 and both vectors, and the kernels are written once for any of them.
//!
//! Measured on the 2-core EPYC (scratch benchmark of the paper scheme's pair terms, nx = 160,
//! one thread): 1.2e8 pair interactions/s for a scalar half-list loop, 1.8e8 with two [`F2`]
//! per iteration. The compiler's own vectorisation of the same loop written on `[f64; 4]`
//! ranged from 1.1e8 to 1.95e8 depending on target features, so the lanes are explicit.

mod exp;
mod f2;
mod f4;

pub use f2::F2;
pub use f4::F4;

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The arithmetic the kernels and operators use, for f64, [`F2`] and [`F4`].
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn max(self, other: Self) -> Self;
    /// e^self, lane by lane (`exp::exp`: the same bits in every width, not libm's).
    fn exp(self) -> Self {
        exp::exp(self)
    }
    /// 2ⁿ, lane by lane, for self = n + 1.5·2⁵² with an integer n in [−1022, 1023] (the
    /// exponent step of `exp::exp`).
    fn pow2_shifted(self) -> Self;
    /// `yes` where self < bound, else `no`, lane by lane.
    fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // maxsd semantics (the second operand when either is NaN), as the lanes do.
        if self > other {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn pow2_shifted(self) -> Self {
        f64::from_bits(self.to_bits().wrapping_add(1023) << 52)
    }
    #[inline(always)]
    fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
        if self < bound {
            yes
        } else {
            no
        }
    }
}

/// A vector of [`Lanes::N`] lanes the pair loop gathers into and reads lane by lane.
pub trait Lanes: Real {
    const N: usize;
    /// `[v[idx[0]], …, v[idx[N − 1]]]` without bounds checks.
    ///
    /// # Safety
    /// `idx` has at least N entries, each below `v.len()`.
    unsafe fn gather(v: &[f64], idx: &[usize]) -> Self;
    /// `v[..N]`; panics if `v` is shorter.
    fn load(v: &[f64]) -> Self;
    /// Writes the lanes to `out[..N]`; panics if `out` is shorter.
    fn store(self, out: &mut [f64]);
    /// Lane `k` (below N).
    fn lane(self, k: usize) -> f64;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lanes compute what the scalar code computes, bit for bit (the kernels rely on it).
    #[test]
    fn lanes_equal_scalars() {
        let xs = [0.3, 1.7, 2.2, -0.0, 1e-300, 3.0];
        for w in xs.windows(2) {
            let (a, b) = (w[0], w[1]);
            let v = F2::new(a, b);
            let f = |x: f64| ((x * 1.3 + 0.2).max(0.1) / (x + 2.0)).sqrt() - Real::exp(-x * x);
            let g = |x: F2| {
                ((x * F2::splat(1.3) + F2::splat(0.2)).max(F2::splat(0.1)) / (x + F2::splat(2.0)))
                    .sqrt()
                    - Real::exp(-x * x)
            };
            let r = g(v);
            assert_eq!(
                (r.lo().to_bits(), r.hi().to_bits()),
                (f(a).to_bits(), f(b).to_bits())
            );
            let s = v.select_lt(1.0, F2::splat(5.0), F2::splat(7.0));
            assert_eq!(
                [s.lo(), s.hi()],
                [a.select_lt(1.0, 5.0, 7.0), b.select_lt(1.0, 5.0, 7.0)]
            );
        }
        let data = [1.0, 2.0, 3.0];
        let g = unsafe { F2::gather(&data, 2, 0) };
        assert_eq!([g.lo(), g.hi()], [3.0, 1.0]);
    }

    /// Four lanes compute what two pairs of lanes compute, bit for bit (the pair loop's
    /// groups rely on it).
    #[test]
    fn four_lanes_equal_two_pairs() {
        let xs = [0.3, 1.7, 2.2, -0.0, 1e-300, 3.0, f64::NAN, 0.999];
        let f = |x: F2| {
            ((x * F2::splat(1.3) + F2::splat(0.2)).max(F2::splat(0.1)) / (x + F2::splat(2.0)))
                .sqrt()
                - Real::exp(-x * x)
        };
        let g = |x: F4| {
            let s = F4::splat;
            ((x * s(1.3) + s(0.2)).max(s(0.1)) / (x + s(2.0))).sqrt() - Real::exp(-x * x)
        };
        for w in xs.windows(4) {
            let (lo, hi) = (F2::new(w[0], w[1]), F2::new(w[2], w[3]));
            let v = F4::from_halves(lo, hi);
            let bits = |a: F2, b: F2| [a.lo(), a.hi(), b.lo(), b.hi()].map(f64::to_bits);
            let (r, (rlo, rhi)) = (g(v), (f(lo), f(hi)));
            assert_eq!(
                (0..4).map(|k| r.lane(k).to_bits()).collect::<Vec<_>>(),
                bits(rlo, rhi)
            );
            let s = v.select_lt(1.0, F4::splat(5.0), F4::splat(7.0));
            let (slo, shi) = (
                lo.select_lt(1.0, F2::splat(5.0), F2::splat(7.0)),
                hi.select_lt(1.0, F2::splat(5.0), F2::splat(7.0)),
            );
            let sh = s.halves();
            assert_eq!(bits(sh.0, sh.1), bits(slo, shi));
        }
        let data = [1.0, 2.0, 3.0, 4.0];
        let mut out = [0.0; 5];
        F4::load(&data).store(&mut out[1..]);
        F2::load(&data[2..]).store(&mut out[..2]);
        assert_eq!(out, [3.0, 4.0, 2.0, 3.0, 4.0]);
        let g = unsafe { F4::gather(&data, &[2, 0, 3, 3]) };
        assert_eq!(
            (0..4).map(|k| g.lane(k)).collect::<Vec<_>>(),
            [3.0, 1.0, 4.0, 4.0]
        );
    }
}
