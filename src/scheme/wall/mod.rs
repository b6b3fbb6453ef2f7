//! Wall treatments (docs/physics.md §6): the Lennard-Jones force of the paper with one row of
//! wall particles, the Adami 2012 dummy-particle wall (`adami2012`) and the Morris 1997
//! fictitious particles (`morris1997`).

pub mod adami2012;
pub mod morris1997;

/// Lennard-Jones-type repulsion (Monaghan 1994; Liu & Liu 2003), the paper's eq. (11):
/// f = D[(r₀/r)^n1 − (r₀/r)^n2] r_ab/r² for r < r₀ and 0 otherwise.
///
/// The paper prints the condition as r₀/r ≤ 1, which switches the force on *outside* r₀ where
/// the bracket is attractive; Liu & Liu's own code uses `rr < rr0` (erratum 5).
#[derive(Clone, Copy, Debug)]
pub struct LennardJones {
    pub d: f64,
    pub r0: f64,
    pub n1: i32,
    pub n2: i32,
    r0_2: f64,
}

impl LennardJones {
    pub fn new(d: f64, r0: f64, n1: i32, n2: i32) -> Self {
        Self {
            d,
            r0,
            n1,
            n2,
            r0_2: r0 * r0,
        }
    }
}

impl LennardJones {
    /// Acceleration of fluid particle a due to wall particle b, given r_ab and r² = |r_ab|².
    #[inline(always)]
    pub fn accel(&self, rab: [f64; 2], r2: f64) -> [f64; 2] {
        if r2 >= self.r0_2 || r2 == 0.0 {
            return [0.0, 0.0];
        }
        let s = self.r0 / r2.sqrt();
        let k = self.d * (s.powi(self.n1) - s.powi(self.n2)) / r2;
        [k * rab[0], k * rab[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repulsive_inside_and_zero_outside() {
        let lj = LennardJones::new(1.0, 1.0, 12, 6);
        // docs/physics.md §6a: |f| = 1.84 D/r0 at r = 0.9 r0 for (12, 6), pointing away from b.
        let f = lj.accel([0.9, 0.0], 0.81);
        assert!((f[0] - 1.84).abs() < 0.01 && f[1] == 0.0, "{f:?}");
        assert_eq!(lj.accel([1.1, 0.0], 1.21), [0.0, 0.0]);
    }
}
