//! Two f64 lanes. On x86-64 this is SSE2 (part of the baseline target, so no feature
//! detection); elsewhere a plain pair.

#[cfg(target_arch = "x86_64")]
mod imp {
    use std::arch::x86_64::*;

    /// Two f64 lanes in an SSE2 register.
    #[derive(Clone, Copy, Debug)]
    pub struct F2(pub(crate) __m128d);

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
        pub fn from_array(v: &[f64; 2]) -> Self {
            unsafe { F2(_mm_loadu_pd(v.as_ptr())) }
        }
        #[inline(always)]
        pub fn to_array(self, out: &mut [f64; 2]) {
            unsafe { _mm_storeu_pd(out.as_mut_ptr(), self.0) }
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
        /// 2ⁿ from the low bits of n + 1.5·2⁵² (`Real::pow2_shifted`), in the integer lanes.
        #[inline(always)]
        pub fn pow2_shifted(self) -> Self {
            unsafe {
                let bits = _mm_add_epi64(_mm_castpd_si128(self.0), _mm_set1_epi64x(1023));
                F2(_mm_castsi128_pd(_mm_slli_epi64::<52>(bits)))
            }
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
    pub struct F2(pub(crate) [f64; 2]);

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
        pub fn from_array(v: &[f64; 2]) -> Self {
            F2(*v)
        }
        #[inline(always)]
        pub fn to_array(self, out: &mut [f64; 2]) {
            *out = self.0;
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
            use crate::simd::Real;
            F2([Real::max(self.0[0], o.0[0]), Real::max(self.0[1], o.0[1])])
        }
        #[inline(always)]
        pub fn pow2_shifted(self) -> Self {
            use crate::simd::Real;
            F2([self.0[0].pow2_shifted(), self.0[1].pow2_shifted()])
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

use super::{Lanes, Real};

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
    fn pow2_shifted(self) -> Self {
        F2::pow2_shifted(self)
    }
    #[inline(always)]
    fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
        F2::select_lt(self, bound, yes, no)
    }
}

impl Lanes for F2 {
    const N: usize = 2;
    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        F2::from_array(v[..2].try_into().expect("two lanes"))
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        F2::to_array(self, (&mut out[..2]).try_into().expect("two lanes"))
    }
    #[inline(always)]
    unsafe fn gather(v: &[f64], idx: &[usize]) -> Self {
        F2::gather(v, *idx.get_unchecked(0), *idx.get_unchecked(1))
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        if k == 0 {
            self.lo()
        } else {
            self.hi()
        }
    }
}
