//! Four f64 lanes. With AVX enabled at compile time (`.cargo/config.toml` builds for the
//! host CPU) this is one 256-bit register; otherwise two [`F2`], the same operations on the
//! same lanes. Either way lane k computes what [`F2`] and the scalar code compute, bit for
//! bit: the instructions are the 256-bit forms of the same correctly rounded IEEE ones
//! (no fused multiply–add), so which build runs never changes a result.

use super::{Lanes, Real, F2};

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
mod imp {
    use super::F2;
    use std::arch::x86_64::*;

    /// Four f64 lanes in an AVX register.
    #[derive(Clone, Copy, Debug)]
    pub struct F4(__m256d);

    // SAFETY (every block): AVX is enabled for this build (the cfg above).
    impl F4 {
        #[inline(always)]
        pub fn splat(x: f64) -> Self {
            unsafe { F4(_mm256_set1_pd(x)) }
        }
        /// Lanes 0, 1 from `lo` and 2, 3 from `hi`.
        #[inline(always)]
        pub fn from_halves(lo: F2, hi: F2) -> Self {
            unsafe {
                F4(_mm256_insertf128_pd::<1>(
                    _mm256_castpd128_pd256(lo.0),
                    hi.0,
                ))
            }
        }
        #[inline(always)]
        pub fn halves(self) -> (F2, F2) {
            unsafe {
                (
                    F2(_mm256_castpd256_pd128(self.0)),
                    F2(_mm256_extractf128_pd::<1>(self.0)),
                )
            }
        }
        #[inline(always)]
        pub fn from_array(v: &[f64; 4]) -> Self {
            unsafe { F4(_mm256_loadu_pd(v.as_ptr())) }
        }
        #[inline(always)]
        pub fn to_array(self, out: &mut [f64; 4]) {
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        pub fn sqrt(self) -> Self {
            unsafe { F4(_mm256_sqrt_pd(self.0)) }
        }
        /// `maxpd` semantics, as [`F2::max`].
        #[inline(always)]
        pub fn max(self, o: Self) -> Self {
            unsafe { F4(_mm256_max_pd(self.0, o.0)) }
        }
        #[inline(always)]
        pub fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
            unsafe {
                // The predicate of SSE2's `cmpltpd`.
                let m = _mm256_cmp_pd::<_CMP_LT_OS>(self.0, _mm256_set1_pd(bound));
                F4(_mm256_blendv_pd(no.0, yes.0, m))
            }
        }
    }

    macro_rules! op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl std::ops::$tr for F4 {
                type Output = F4;
                #[inline(always)]
                fn $f(self, o: F4) -> F4 {
                    unsafe { F4($intr(self.0, o.0)) }
                }
            }
        };
    }
    op!(Add, add, _mm256_add_pd);
    op!(Sub, sub, _mm256_sub_pd);
    op!(Mul, mul, _mm256_mul_pd);
    op!(Div, div, _mm256_div_pd);

    impl std::ops::Neg for F4 {
        type Output = F4;
        #[inline(always)]
        fn neg(self) -> F4 {
            unsafe { F4(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))) }
        }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
mod imp {
    use super::F2;

    /// Four f64 lanes as two [`F2`].
    #[derive(Clone, Copy, Debug)]
    pub struct F4(F2, F2);

    impl F4 {
        #[inline(always)]
        pub fn splat(x: f64) -> Self {
            F4(F2::splat(x), F2::splat(x))
        }
        #[inline(always)]
        pub fn from_halves(lo: F2, hi: F2) -> Self {
            F4(lo, hi)
        }
        #[inline(always)]
        pub fn halves(self) -> (F2, F2) {
            (self.0, self.1)
        }
        #[inline(always)]
        pub fn from_array(v: &[f64; 4]) -> Self {
            F4(F2::new(v[0], v[1]), F2::new(v[2], v[3]))
        }
        #[inline(always)]
        pub fn to_array(self, out: &mut [f64; 4]) {
            *out = [self.0.lo(), self.0.hi(), self.1.lo(), self.1.hi()];
        }
        #[inline(always)]
        pub fn sqrt(self) -> Self {
            F4(self.0.sqrt(), self.1.sqrt())
        }
        #[inline(always)]
        pub fn max(self, o: Self) -> Self {
            F4(self.0.max(o.0), self.1.max(o.1))
        }
        #[inline(always)]
        pub fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
            F4(
                self.0.select_lt(bound, yes.0, no.0),
                self.1.select_lt(bound, yes.1, no.1),
            )
        }
    }

    macro_rules! op {
        ($tr:ident, $f:ident) => {
            impl std::ops::$tr for F4 {
                type Output = F4;
                #[inline(always)]
                fn $f(self, o: F4) -> F4 {
                    F4(
                        std::ops::$tr::$f(self.0, o.0),
                        std::ops::$tr::$f(self.1, o.1),
                    )
                }
            }
        };
    }
    op!(Add, add);
    op!(Sub, sub);
    op!(Mul, mul);
    op!(Div, div);

    impl std::ops::Neg for F4 {
        type Output = F4;
        #[inline(always)]
        fn neg(self) -> F4 {
            F4(-self.0, -self.1)
        }
    }
}

pub use imp::F4;

impl Real for F4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F4::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F4::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        F4::max(self, other)
    }
    #[inline(always)]
    fn pow2_shifted(self) -> Self {
        let (lo, hi) = self.halves();
        F4::from_halves(lo.pow2_shifted(), hi.pow2_shifted())
    }
    #[inline(always)]
    fn select_lt(self, bound: f64, yes: Self, no: Self) -> Self {
        F4::select_lt(self, bound, yes, no)
    }
}

impl Lanes for F4 {
    const N: usize = 4;
    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        F4::from_array(v[..4].try_into().expect("four lanes"))
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        F4::to_array(self, (&mut out[..4]).try_into().expect("four lanes"))
    }
    #[inline(always)]
    unsafe fn gather(v: &[f64], idx: &[usize]) -> Self {
        let g = |k: usize| F2::gather(v, *idx.get_unchecked(k), *idx.get_unchecked(k + 1));
        F4::from_halves(g(0), g(2))
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        let (lo, hi) = self.halves();
        if k < 2 {
            lo.lane(k)
        } else {
            hi.lane(k - 2)
        }
    }
}
