//! Two f64 lanes, for the pair loop. On x86-64 this is SSE2 (part of the baseline target,
//! so no feature detection); elsewhere a plain pair. Every operation is a correctly rounded
//! IEEE one, so a lane computes exactly what the scalar code computes: [`Real`] is
//! implemented for both, and the kernels are written once for either.
//!
//! Measured on the 2-core EPYC (scratch benchmark of the paper scheme's pair terms, nx = 160,
//! one thread): 1.2e8 pair interactions/s for a scalar half-list loop, 1.8e8 with two of
//! these per iteration. The compiler's own vectorisation of the same loop written on
//! `[f64; 4]` ranged from 1.1e8 to 1.95e8 depending on target features, so the lanes are
//! explicit.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The arithmetic the kernels and operators use, for f64 and for [`F2`].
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
    /// e^self, lane by lane.
    fn exp(self) -> Self;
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
    fn exp(self) -> Self {
        f64::exp(self)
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

#[cfg(target_arch = "x86_64")]
mod imp {
    use std::arch::x86_64::*;

    /// Two f64 lanes in an SSE2 register.
    #[derive(Clone, Copy, Debug)]
    pub struct F2(pub(super) __m128d);

    impl F2 {
        #[inline(always)]
        pub fn splat(x: f64) -> Self {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            unsafe { F2(_mm_set1_pd(x)) }
        }
        #[inline(always)]
        pub fn new(a: f64, b: f64) -> Self {
            unsafe { F2(_mm_set_pd(b, a)) }
        }
        /// `[v[i], v[j]]` without bounds checks.
        ///
        /// # Safety
        /// `i` and `j` must be below `v.len()`.
        #[inline(always)]
        pub unsafe fn gather(v: &[f64], i: usize, j: usize) -> Self {
            F2(_mm_loadh_pd(
                _mm_load_sd(v.as_ptr().add(i)),
                v.as_ptr().add(j),
            ))
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            unsafe { _mm_cvtsd_f64(self.0) }
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
        }
        #[inline(always)]
        pub fn sqrt(self) -> Self {
            unsafe { F2(_mm_sqrt_pd(self.0)) }
        }
        #[inline(always)]
        pub fn max(self, o: Self) -> Self {
            unsafe { F2(_mm_max_pd(self.0, o.0)) }
        }
        #[inline(always)]
        pub fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
            unsafe {
                let m = _mm_cmplt_pd(self.0, _mm_set1_pd(bound));
                F2(_mm_or_pd(_mm_and_pd(m, yes.0), _mm_andnot_pd(m, no.0)))
            }
        }
    }

    macro_rules! op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl std::ops::$tr for F2 {
                type Output = F2;
                #[inline(always)]
                fn $f(self, o: F2) -> F2 {
                    unsafe { F2($intr(self.0, o.0)) }
                }
            }
        };
    }
    op!(Add, add, _mm_add_pd);
    op!(Sub, sub, _mm_sub_pd);
    op!(Mul, mul, _mm_mul_pd);
    op!(Div, div, _mm_div_pd);

    impl std::ops::Neg for F2 {
        type Output = F2;
        #[inline(always)]
        fn neg(self) -> F2 {
            unsafe { F2(_mm_xor_pd(self.0, _mm_set1_pd(-0.0))) }
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod imp {
    /// Two f64 lanes (portable fallback).
    #[derive(Clone, Copy, Debug)]
    pub struct F2(pub(super) [f64; 2]);

    impl F2 {
        #[inline(always)]
        pub fn splat(x: f64) -> Self {
            F2([x, x])
        }
        #[inline(always)]
        pub fn new(a: f64, b: f64) -> Self {
            F2([a, b])
        }
        /// # Safety
        /// `i` and `j` must be below `v.len()`.
        #[inline(always)]
        pub unsafe fn gather(v: &[f64], i: usize, j: usize) -> Self {
            F2([*v.get_unchecked(i), *v.get_unchecked(j)])
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            self.0[0]
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            self.0[1]
        }
        #[inline(always)]
        pub fn sqrt(self) -> Self {
            F2([self.0[0].sqrt(), self.0[1].sqrt()])
        }
        #[inline(always)]
        pub fn max(self, o: Self) -> Self {
            use super::Real;
            F2([self.0[0].max(o.0[0]), Real::max(self.0[1], o.0[1])])
        }
        #[inline(always)]
        pub fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
            let s = |k: usize| if self.0[k] < bound { yes.0[k] } else { no.0[k] };
            F2([s(0), s(1)])
        }
    }

    macro_rules! op {
        ($tr:ident, $f:ident, $o:tt) => {
            impl std::ops::$tr for F2 {
                type Output = F2;
                #[inline(always)]
                fn $f(self, o: F2) -> F2 {
                    F2([self.0[0] $o o.0[0], self.0[1] $o o.0[1]])
                }
            }
        };
    }
    op!(Add, add, +);
    op!(Sub, sub, -);
    op!(Mul, mul, *);
    op!(Div, div, /);

    impl std::ops::Neg for F2 {
        type Output = F2;
        #[inline(always)]
        fn neg(self) -> F2 {
            F2([-self.0[0], -self.0[1]])
        }
    }
}

pub use imp::F2;

impl Real for F2 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F2::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F2::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        F2::max(self, other)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        F2::new(self.lo().exp(), self.hi().exp())
    }
    #[inline(always)]
    fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
        F2::select_lt(self, bound, yes, no)
    }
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
            let f = |x: f64| ((x * 1.3 + 0.2).max(0.1) / (x + 2.0)).sqrt() - (-x * x).exp();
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
}
