//! The Stokes manufactured solution on the unit square (docs/physics.md §12):
//! u₁ = f(x) f'(y), u₂ = −f(y) f'(x), f(s) = s²(1 − s)², ψ = f(x) f(y).
//!
//! The paper's eq. (14) prints u₂ with (1 − x₁)², which is neither divergence-free nor zero on
//! y = 1 (erratum 1); its eq. (15) forcing has five wrong terms (erratum 2). Both are corrected
//! here and checked in the tests below.

#[inline(always)]
fn f(s: f64) -> f64 {
    s * s * (1.0 - s) * (1.0 - s)
}
#[inline(always)]
fn f1(s: f64) -> f64 {
    2.0 * s * (s - 1.0) * (2.0 * s - 1.0)
}
#[inline(always)]
fn f2(s: f64) -> f64 {
    2.0 * (6.0 * s * s - 6.0 * s + 1.0)
}
#[inline(always)]
fn f3(s: f64) -> f64 {
    12.0 * (2.0 * s - 1.0)
}

/// Unit-amplitude velocity at (x, y) ∈ [0, 1]².
#[inline(always)]
pub fn mms_velocity(x: f64, y: f64) -> [f64; 2] {
    [f(x) * f1(y), -f(y) * f1(x)]
}

/// ∇²u of the unit-amplitude field.
#[inline(always)]
pub fn mms_laplacian(x: f64, y: f64) -> [f64; 2] {
    [
        f2(x) * f1(y) + f(x) * f3(y),
        -(f2(y) * f1(x) + f(y) * f3(x)),
    ]
}

/// max |u| over the unit square (docs/physics.md §12: 0.012028), found by a fine scan once.
pub fn mms_max_speed() -> f64 {
    let n = 400;
    let mut m: f64 = 0.0;
    for i in 0..=n {
        for j in 0..=n {
            let u = mms_velocity(i as f64 / n as f64, j as f64 / n as f64);
            m = m.max(u[0].hypot(u[1]));
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forcing_is_minus_laplacian_by_finite_differences() {
        let e = 1e-4;
        for &(x, y) in &[(0.3, 0.7), (0.5, 0.5), (0.11, 0.93), (0.8, 0.2)] {
            let lap = |c: usize| {
                let g = |x, y| mms_velocity(x, y)[c];
                (g(x + e, y) + g(x - e, y) + g(x, y + e) + g(x, y - e) - 4.0 * g(x, y)) / (e * e)
            };
            let an = mms_laplacian(x, y);
            for c in 0..2 {
                assert!(
                    (lap(c) - an[c]).abs() < 1e-5,
                    "c={c} at ({x},{y}): {} vs {}",
                    lap(c),
                    an[c]
                );
            }
        }
    }

    #[test]
    fn divergence_free_and_no_slip() {
        let e = 1e-6;
        for &(x, y) in &[(0.3, 0.7), (0.6, 0.1)] {
            let du = (mms_velocity(x + e, y)[0] - mms_velocity(x - e, y)[0]) / (2.0 * e);
            let dv = (mms_velocity(x, y + e)[1] - mms_velocity(x, y - e)[1]) / (2.0 * e);
            assert!((du + dv).abs() < 1e-9);
        }
        for s in [0.0, 0.2, 0.5, 1.0] {
            for (x, y) in [(s, 0.0), (s, 1.0), (0.0, s), (1.0, s)] {
                let u = mms_velocity(x, y);
                assert!(u[0].abs() < 1e-15 && u[1].abs() < 1e-15);
            }
        }
    }

    #[test]
    fn corrected_expansion_matches_and_printed_forcing_does_not() {
        // −∇²u with ν = 1, expanded in x as docs/physics.md §12 gives it.
        let f1c = |x: f64, y: f64| {
            (-24.0 * y + 12.0) * x.powi(4)
                + (48.0 * y - 24.0) * x.powi(3)
                + (-48.0 * y.powi(3) + 72.0 * y * y - 48.0 * y + 12.0) * x * x
                + (48.0 * y.powi(3) - 72.0 * y * y + 24.0 * y) * x
                + (-8.0 * y.powi(3) + 12.0 * y * y - 4.0 * y)
        };
        // The paper's printed F1 (eq. 15).
        let f1p = |x: f64, y: f64| f1c(x, y) + 12.0 * x * x - 2.0 * x + 1.0;
        for &(x, y) in &[(0.3, 0.7), (0.5, 0.25)] {
            let exact = -mms_laplacian(x, y)[0];
            assert!((f1c(x, y) - exact).abs() < 1e-12);
            assert!((f1p(x, y) - exact).abs() > 0.1);
        }
        assert!((mms_max_speed() - 0.012028).abs() < 2e-6);
    }
}
