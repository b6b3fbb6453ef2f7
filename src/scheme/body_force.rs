//! Body forces per unit mass. A scene without one uses the zero-sized `NoForce`, so its step
//! does not even evaluate a zero.

/// A steady body force field f(x, y).
pub trait BodyForce: Copy + Send + Sync + 'static {
    const ACTIVE: bool;
    fn at(&self, x: f64, y: f64) -> [f64; 2];
}

#[derive(Clone, Copy, Debug, Default)]
pub struct NoForce;

impl BodyForce for NoForce {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn at(&self, _x: f64, _y: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
}

/// The Stokes manufactured-solution forcing F = −ν∇²u (PHYSICS.md §12, erratum 2), for
/// u = A (f(x)f'(y), −f(y)f'(x)) on the square [0, L]², f(s) = s²(1 − s)².
#[derive(Clone, Copy, Debug)]
pub struct MmsForce {
    pub nu: f64,
    pub amplitude: f64,
    pub length: f64,
}

impl BodyForce for MmsForce {
    const ACTIVE: bool = true;
    #[inline(always)]
    fn at(&self, x: f64, y: f64) -> [f64; 2] {
        let l = self.length;
        let lap = crate::reference::analytic::mms_laplacian(x / l, y / l);
        // ∇² in physical units carries 1/L², and u carries the amplitude A.
        let k = -self.nu * self.amplitude / (l * l);
        [k * lap[0], k * lap[1]]
    }
}
