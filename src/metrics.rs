//! Error norms and observed orders.

use serde::{Deserialize, Serialize};

/// One row of a centreline CSV: coordinate, SPH value, reference value, whether it counts.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct ProfileRow {
    pub s: f64,
    pub value: f64,
    pub reference: Option<f64>,
    /// False on walls (prescribed velocity) and at known misprints of the reference.
    pub in_norm: bool,
}

/// Root mean square of (value − reference) over the rows that count; None without reference.
pub fn profile_rms(rows: &[ProfileRow]) -> Option<f64> {
    let d: Vec<f64> = rows
        .iter()
        .filter(|r| r.in_norm)
        .map(|r| Some(r.value - r.reference?))
        .collect::<Option<_>>()?;
    (!d.is_empty()).then(|| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt())
}

/// Max |value − reference| over the rows that count.
pub fn profile_max(rows: &[ProfileRow]) -> Option<f64> {
    rows.iter()
        .filter(|r| r.in_norm)
        .map(|r| Some((r.value - r.reference?).abs()))
        .try_fold(0.0f64, |m, d| Some(m.max(d?)))
}

/// Observed order between two resolutions: log(e₁/e₂)/log(n₂/n₁).
pub fn observed_order(n1: usize, e1: f64, n2: usize, e2: f64) -> Option<f64> {
    let p = (e1 / e2).ln() / (n2 as f64 / n1 as f64).ln();
    p.is_finite().then_some(p)
}

/// Least-squares slope of y against x (observed orders, growth and decay rates), solved as
/// the 2 × 2 normal equations with nalgebra; `None` with fewer than two distinct x.
pub fn slope(points: &[(f64, f64)]) -> Option<f64> {
    fit_line(points).map(|(_, b)| b)
}

/// Least-squares line y = a + b x.
pub fn fit_line(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    use nalgebra::{Matrix2, Vector2};
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    // Centre x for conditioning (t can be large next to its spread).
    let xm = points.iter().map(|p| p.0).sum::<f64>() / n;
    let (mut sxx, mut sx, mut sy, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for &(x, y) in points {
        let x = x - xm;
        (sxx, sx, sy, sxy) = (sxx + x * x, sx + x, sy + y, sxy + x * y);
    }
    let a = Matrix2::new(n, sx, sx, sxx);
    let sol = a.lu().solve(&Vector2::new(sy, sxy))?;
    let (a0, b) = (sol[0], sol[1]);
    (a0.is_finite() && b.is_finite() && sxx > 0.0).then_some((a0 - b * xm, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norms_skip_walls_and_orders_are_exact_for_power_laws() {
        let rows = [
            ProfileRow {
                s: 0.0,
                value: 5.0,
                reference: Some(0.0),
                in_norm: false,
            },
            ProfileRow {
                s: 0.5,
                value: 1.0,
                reference: Some(0.0),
                in_norm: true,
            },
            ProfileRow {
                s: 0.7,
                value: -1.0,
                reference: Some(0.0),
                in_norm: true,
            },
        ];
        assert_eq!(profile_rms(&rows), Some(1.0));
        assert_eq!(profile_max(&rows), Some(1.0));
        let p = observed_order(20, 4.0 * 0.01, 40, 0.01).unwrap();
        assert!((p - 2.0).abs() < 1e-12);
    }

    #[test]
    fn fits_a_line_and_refuses_a_point() {
        let pts: Vec<(f64, f64)> = (0..5)
            .map(|i| (1e3 + i as f64, 2.0 - 0.5 * (1e3 + i as f64)))
            .collect();
        let (a, b) = fit_line(&pts).unwrap();
        assert!((b + 0.5).abs() < 1e-12 && (a - 2.0).abs() < 1e-9, "{a} {b}");
        assert_eq!(slope(&[(1.0, 2.0)]), None);
        assert_eq!(slope(&[(1.0, 2.0), (1.0, 3.0)]), None);
    }
}
