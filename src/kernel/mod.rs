//! Smoothing kernels as zero-sized types (the salva pattern): each kernel is a type with
//! associated constants and functions, and the solver is generic over it, so every kernel
//! compiles to its own branch-free pair loop.
//!
//! Convention (docs/physics.md §1–2): W(r, h) = σ₂/h² · w(q), q = r/h, and
//! ∇_a W_ab = F_ab r_ab with F_ab = (1/r) dW/dr = σ₂/h⁴ · w'(q)/q ≤ 0.
//!
//! Each kernel is written once over [`Real`], branch-free, and is exactly zero at and beyond
//! its support, so the pair loop can evaluate neighbour-list candidates outside the support
//! (and the padding sentinel) without a test: they add exact zeros.

/// Every kernel: its file, its type and its registry variant, one line each. The line
/// declares the module, names the kernel in [`KernelKind`] (the registry lists
/// [`KernelKind::ALL`] for parsing, `list` and the study plans) and gives
/// [`KernelKind::visit`] its branch, so that a new kernel is its file plus
/// its line here (docs/extending.md).
macro_rules! kernels {
    ($($file:ident :: $ty:ident => $kind:ident,)*) => {
        $(mod $file; pub use $file::$ty;)*

        /// The kernels, as the registry names them.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
        pub enum KernelKind {
            $($kind,)*
        }

        impl KernelKind {
            pub const ALL: &'static [KernelKind] = &[$(KernelKind::$kind,)*];

            /// Calls the visitor with this kernel's type.
            pub fn visit<V: KernelVisitor>(self, v: V) -> V::Out {
                match self {
                    $(KernelKind::$kind => v.visit::<$ty>(),)*
                }
            }
        }
    };
}

kernels! {
    cubic_spline::CubicSpline => Cubic,
    quintic_spline::QuinticSpline => Quintic,
    wendland_c2::WendlandC2 => WendlandC2,
    wendland_c4::WendlandC4 => WendlandC4,
    gaussian::Gaussian => Gaussian,
}

/// Code generic over a kernel, called with the type behind a [`KernelKind`].
pub trait KernelVisitor {
    type Out;
    fn visit<K: Kernel>(self) -> Self::Out;
}

/// A kernel's constants, read through its type.
struct Constants;

impl KernelVisitor for Constants {
    type Out = (&'static str, f64, f64);
    fn visit<K: Kernel>(self) -> Self::Out {
        (K::NAME, K::SUPPORT, K::INFLECTION)
    }
}

impl KernelKind {
    /// Registry name.
    pub fn name(self) -> &'static str {
        self.visit(Constants).0
    }

    /// Support radius in units of h.
    pub fn support(self) -> f64 {
        self.visit(Constants).1
    }

    /// Inflection point q* (maximum of |w'|), in units of h: with h/Δx above 1/q* the
    /// nearest neighbours sit inside it (the pairing instability's onset argument).
    pub fn inflection(self) -> f64 {
        self.visit(Constants).2
    }
}

use crate::simd::Real;

/// A radially symmetric 2D smoothing kernel with compact support `SUPPORT · h`.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// Registry name, as written in variant files.
    const NAME: &'static str;
    /// Support radius in units of h.
    const SUPPORT: f64;
    /// Inflection point q* of w (the maximum of |w'|), in units of h.
    const INFLECTION: f64;
    /// One line on the kernel, and where it comes from (`sphbench list`).
    const SUMMARY: &'static str;
    const CITATION: &'static str;
    /// 2D normalisation σ₂ so that ∫ W dA = 1.
    const SIGMA_2D: f64;
    /// Dimensionless shape w(q), zero for q ≥ `SUPPORT`.
    fn w<T: Real>(q: T) -> T;
    /// w'(q)/q as a quotient (numerator, denominator), so that the pair loop folds the
    /// division into the one it needs anyway (kernels polynomial in q have denominator q,
    /// the others 1).
    fn dw_q<T: Real>(q: T) -> (T, T);
}

/// A kernel at a fixed smoothing length, with the factors of W and F precomputed.
#[derive(Clone, Copy, Debug)]
pub struct Scaled<K: Kernel> {
    pub h: f64,
    inv_h: f64,
    w_factor: f64,
    f_factor: f64,
    /// Squared support radius (2h or 3h, squared).
    pub support2: f64,
    _k: std::marker::PhantomData<K>,
}

impl<K: Kernel> Scaled<K> {
    pub fn new(h: f64) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            w_factor: K::SIGMA_2D / (h * h),
            f_factor: K::SIGMA_2D / (h * h * h),
            support2: (K::SUPPORT * h).powi(2),
            _k: std::marker::PhantomData,
        }
    }

    /// Support radius.
    pub fn support(&self) -> f64 {
        K::SUPPORT * self.h
    }

    /// W(r).
    #[inline(always)]
    pub fn w<T: Real>(&self, r: T) -> T {
        T::splat(self.w_factor) * K::w(r * T::splat(self.inv_h))
    }

    /// dW/dr.
    pub fn dw_dr(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let (num, den) = K::dw_q(q);
        self.f_factor * (num / den) * q
    }

    /// F = (1/r) dW/dr, for r > 0.
    pub fn f(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let (num, den) = K::dw_q(q);
        self.f_factor * self.inv_h * num / den
    }

    /// 1/h (the pair loop forms q = r/h itself).
    pub fn inv_h(&self) -> f64 {
        self.inv_h
    }

    /// σ₂/h⁴, the factor of w'(q)/q in F.
    pub fn f_scale(&self) -> f64 {
        self.f_factor * self.inv_h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dA = 2π ∫₀^R W(r) r dr by composite Simpson.
    fn integral<K: Kernel>() -> f64 {
        let k = Scaled::<K>::new(0.7);
        let n = 20_000;
        let r_max = k.support();
        let dr = r_max / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let r = i as f64 * dr;
            let wgt = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            s += wgt * k.w(r) * r;
        }
        2.0 * std::f64::consts::PI * s * dr / 3.0
    }

    fn gradient_matches_fd<K: Kernel>() {
        let k = Scaled::<K>::new(1.3);
        let eps = 1e-6;
        for i in 1..200 {
            let r = i as f64 * k.support() / 200.0;
            let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
            let an = k.dw_dr(r);
            assert!(
                (fd - an).abs() < 1e-6 * (1.0 + an.abs()),
                "{} r={r}: fd {fd} vs {an}",
                K::NAME
            );
            assert!(
                an <= 1e-15,
                "{}: dW/dr must be ≤ 0, got {an} at r={r}",
                K::NAME
            );
        }
    }

    macro_rules! kernel_tests {
        ($($name:ident: $k:ty, $tol:expr;)*) => {$(
            mod $name {
                use super::*;
                #[test]
                fn normalised() {
                    let i = integral::<$k>();
                    assert!((i - 1.0).abs() < $tol, "∫W dA = {i}");
                }
                #[test]
                fn gradient() { gradient_matches_fd::<$k>(); }
                #[test]
                fn vanishes_at_support() {
                    let k = Scaled::<$k>::new(1.0);
                    assert!(k.w(k.support()).abs() < 2e-4 * k.w(0.0));
                    // Exactly zero beyond it, gradient included (the pair loop relies on it).
                    for q in [<$k>::SUPPORT, <$k>::SUPPORT + 0.1, 7.0, 1e30] {
                        assert_eq!(<$k>::w(q), 0.0);
                        assert_eq!(<$k>::dw_q(q).0, 0.0);
                    }
                }
            }
        )*};
    }

    kernel_tests! {
        cubic: CubicSpline, 1e-9;
        quintic: QuinticSpline, 1e-9;
        wendland2: WendlandC2, 1e-9;
        wendland4: WendlandC4, 1e-9;
        gauss: Gaussian, 1e-9;
    }

    #[test]
    fn cubic_self_contribution() {
        // docs/physics.md §2: W(0) = 0.45473/h² for the 2D cubic spline.
        let k = Scaled::<CubicSpline>::new(1.0);
        assert!((k.w(0.0) - 0.454_73).abs() < 1e-5);
    }
}
