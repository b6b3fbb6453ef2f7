//! Velocity at points from scattered particles that carry nothing but positions and
//! velocities (another code's field): the linear moving-least-squares fit our probes use
//! (`Physics::sample_velocity`), with equal particle volumes, the quintic spline at h = Δx
//! (the kernel of `recommended`), periodic axes by the minimum image. A linear field is
//! reproduced exactly wherever the neighbours span two directions.

use nalgebra::{Matrix3, Vector3};

use crate::kernel::{Kernel, QuinticSpline, Scaled};

/// The velocity at each of `points`: NaN where no particle is within the support. `period`
/// is the box length of each periodic axis.
pub fn sample(
    points: &[[f64; 2]],
    particles: [&[f64]; 4],
    dx: f64,
    period: [Option<f64>; 2],
) -> Vec<[f64; 2]> {
    let [x, y, u, v] = particles;
    let k = Scaled::<QuinticSpline>::new(dx);
    let image = |d: f64, axis: usize| match period[axis] {
        Some(p) => d - p * (d / p).round(),
        None => d,
    };
    points
        .iter()
        .map(|&[px, py]| {
            let mut m = Matrix3::<f64>::zeros();
            let (mut bu, mut bv) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros());
            for i in 0..x.len() {
                let (dx_, dy_) = (image(x[i] - px, 0), image(y[i] - py, 1));
                let r2 = dx_ * dx_ + dy_ * dy_;
                if r2 < k.support2 {
                    let w = k.w(r2.sqrt());
                    // Offsets in units of h keep the matrix well scaled.
                    let d = Vector3::new(1.0, dx_ / dx, dy_ / dx);
                    m += w * d * d.transpose();
                    bu += w * u[i] * d;
                    bv += w * v[i] * d;
                }
            }
            if m[(0, 0)] <= 0.0 {
                return [f64::NAN, f64::NAN];
            }
            // A fit needs the moments to span two directions around p (as the probes ask).
            let well_posed = m.determinant() > 1e-6 * m[(0, 0)].powi(3);
            match m.try_inverse().filter(|_| well_posed) {
                Some(inv) => [(inv * bu)[0], (inv * bv)[0]],
                None => [bu[0] / m[(0, 0)], bv[0] / m[(0, 0)]],
            }
        })
        .collect()
}

/// The support of the fit, in units of Δx.
pub const SUPPORT: f64 = QuinticSpline::SUPPORT;

#[cfg(test)]
mod tests {
    use super::*;

    /// A jittered lattice of the unit square, periodic in x.
    fn lattice(n: usize) -> (Vec<f64>, Vec<f64>) {
        let dx = 1.0 / n as f64;
        let mut seed = 7u64;
        let mut jitter = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.3 * dx
        };
        let (mut x, mut y) = (vec![], vec![]);
        for i in 0..n {
            for j in 0..n {
                x.push(((i as f64 + 0.5) * dx + jitter()).rem_euclid(1.0));
                y.push((j as f64 + 0.5) * dx + jitter());
            }
        }
        (x, y)
    }

    /// A linear field comes back exactly, inside and at a wall (a one-sided fit).
    #[test]
    fn a_linear_field_is_reproduced() {
        let (x, y) = lattice(20);
        let u: Vec<f64> = x.iter().zip(&y).map(|(&x, &y)| 2.0 + x - 3.0 * y).collect();
        let v: Vec<f64> = x.iter().zip(&y).map(|(&x, &y)| 0.5 * x + y).collect();
        let pts = [[0.5, 0.5], [0.31, 0.0], [0.7, 1.0]];
        let got = sample(&pts, [&x, &y, &u, &v], 0.05, [None, None]);
        for (p, g) in pts.iter().zip(&got) {
            let exact = [2.0 + p[0] - 3.0 * p[1], 0.5 * p[0] + p[1]];
            assert!(
                (g[0] - exact[0]).abs() < 1e-12 && (g[1] - exact[1]).abs() < 1e-12,
                "{p:?}: {g:?}"
            );
        }
    }

    /// On a periodic axis the fit at the seam sees the particles on its far side: u = 1 on
    /// the right half and 0 on the left averages to about ½ at x = 0, but is 0 without the
    /// image.
    #[test]
    fn a_periodic_axis_reaches_across_the_seam() {
        let (x, y) = lattice(20);
        let u: Vec<f64> = x
            .iter()
            .map(|&x| if x >= 0.5 { 1.0 } else { 0.0 })
            .collect();
        let seam = [[0.0, 0.5]];
        let wrapped = sample(&seam, [&x, &y, &u, &u], 0.05, [Some(1.0), None])[0][0];
        let cut = sample(&seam, [&x, &y, &u, &u], 0.05, [None, None])[0][0];
        assert!((0.3..0.7).contains(&wrapped), "with the image: {wrapped}");
        assert!(cut.abs() < 1e-12, "without it: {cut}");
    }
}
