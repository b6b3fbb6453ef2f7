//! Warm starts (grid sequencing): a run at nx begins from the end state of a run of the
//! same problem and variant at a coarser resolution, interpolated onto its own lattice, so
//! that it spends its steps on the flow at its resolution and not on the spin-up.
//!
//! The velocity at each fine particle is the first-order moving-least-squares fit of the
//! coarse velocities (it reproduces linear fields, next to walls too); the pressure is
//! fitted the same way and turned into the fine particle's density by the fine run's own
//! equation of state (its sound speed may differ: ℓ = h in Morris' rule), so that density
//! and pressure agree from the first step. A summed density follows from the positions and
//! keeps the lattice's. docs/physics.md ("Warm starts") gives the measured equivalence of
//! warm and cold errors.

use std::path::Path;

use crate::error::{Error, Result};
use crate::kernel::{Kernel, Scaled, WendlandC2};
use crate::neighbors::CellGrid;
use crate::particles::Fluid;

/// The end state of a run (physical units).
#[derive(Clone, Debug, PartialEq)]
pub struct WarmState {
    /// The problem it is a state of (a warm start must be of the same one).
    pub scene: String,
    pub nx: usize,
    /// The particle spacing of that run.
    pub dx: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub p: Vec<f64>,
}

/// The largest state file read (nx = 1024 is about 100 MB).
const STATE_LIMIT: u64 = 256 << 20;

impl WarmState {
    /// The state of a fluid at spacing `dx`.
    pub fn of(f: &Fluid, scene: &str, nx: usize, dx: f64) -> Self {
        WarmState {
            scene: scene.to_string(),
            nx,
            dx,
            x: f.x.clone(),
            y: f.y.clone(),
            u: f.u.clone(),
            v: f.v.clone(),
            p: f.p.clone(),
        }
    }

    /// state.csv: the scene, nx and dx as `# key = value` lines, then `x,y,u,v,p` per
    /// particle, every number in shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let mut s = format!(
            "# scene = {}\n# nx = {}\n# dx = {:e}\nx,y,u,v,p\n",
            self.scene, self.nx, self.dx
        );
        for i in 0..self.x.len() {
            s.push_str(&format!(
                "{:e},{:e},{:e},{:e},{:e}\n",
                self.x[i], self.y[i], self.u[i], self.v[i], self.p[i]
            ));
        }
        s
    }

    /// Reads a state.csv written by [`WarmState::to_csv`]; every value must be finite.
    pub fn read(path: &Path) -> Result<Self> {
        let bad = |m: String| Error::Reference {
            path: path.to_path_buf(),
            message: m,
        };
        let text = crate::output::read_text(path, STATE_LIMIT).map_err(|e| bad(e.to_string()))?;
        let meta = |k: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(&format!("# {k} = ")))
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| bad(format!("no valid '# {k} = …' line")))
        };
        let (nx, dx) = (meta("nx")?, meta("dx")?);
        let scene = text
            .lines()
            .find_map(|l| l.strip_prefix("# scene = "))
            .map(|s| s.trim().to_string())
            .filter(|s| crate::problem::lookup(s).is_ok())
            .ok_or_else(|| bad("no valid '# scene = …' line".into()))?;
        let mut s = WarmState {
            scene,
            nx: nx as usize,
            dx,
            x: vec![],
            y: vec![],
            u: vec![],
            v: vec![],
            p: vec![],
        };
        for (k, l) in text
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .enumerate()
        {
            let f: Vec<f64> = l.split(',').filter_map(|v| v.parse().ok()).collect();
            if f.len() != 5 || f.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "row {}: five finite numbers x,y,u,v,p expected",
                    k + 2
                )));
            }
            s.x.push(f[0]);
            s.y.push(f[1]);
            s.u.push(f[2]);
            s.v.push(f[3]);
            s.p.push(f[4]);
        }
        if s.x.len() < 4 {
            return Err(bad("fewer than four particles".into()));
        }
        Ok(s)
    }

    /// Sets `f`'s velocity (and, unless `summation`, its density, through `density` of the
    /// interpolated pressure) from this state. `lo`, `hi` bound the fluid region.
    pub fn apply(
        &self,
        f: &mut Fluid,
        lo: [f64; 2],
        hi: [f64; 2],
        summation: bool,
        density: impl Fn(f64) -> f64,
    ) {
        // Wendland C2 at twice the coarse spacing: smooth, compact, 12 coarse neighbours.
        let k = Scaled::<WendlandC2>::new(2.0 * self.dx);
        let radius = WendlandC2::SUPPORT * 2.0 * self.dx;
        let mut grid = CellGrid::new(
            lo[0] - radius,
            lo[1] - radius,
            hi[0] + radius,
            hi[1] + radius,
            radius,
        );
        grid.build(&self.x, &self.y);
        for i in 0..f.len() {
            let [u, v, p] = self.fit(&grid, &k, f.x[i], f.y[i]);
            f.u[i] = u;
            f.v[i] = v;
            if !summation {
                f.rho[i] = density(p);
            }
        }
    }

    /// The MLS fit of (u, v, p) at (px, py), or the Shepard average where it is singular.
    fn fit(&self, grid: &CellGrid, k: &Scaled<WendlandC2>, px: f64, py: f64) -> [f64; 3] {
        use nalgebra::{Matrix3, Vector3};
        let h = k.h;
        let mut m = Matrix3::<f64>::zeros();
        let mut b = [Vector3::<f64>::zeros(); 3];
        for slot in grid.block_ranges(px, py).into_iter().flatten() {
            let j = grid.order()[slot] as usize;
            let r2 = (px - self.x[j]).powi(2) + (py - self.y[j]).powi(2);
            if r2 >= k.support2 {
                continue;
            }
            let w = k.w(r2.sqrt());
            let d = Vector3::new(1.0, (self.x[j] - px) / h, (self.y[j] - py) / h);
            m += w * d * d.transpose();
            for (bk, val) in b.iter_mut().zip([self.u[j], self.v[j], self.p[j]]) {
                *bk += w * val * d;
            }
        }
        let well_posed = m[(0, 0)] > 0.0 && m.determinant() > 1e-6 * m[(0, 0)].powi(3);
        match m.try_inverse().filter(|_| well_posed) {
            Some(inv) => b.map(|bk| (inv * bk)[0]),
            None if m[(0, 0)] > 0.0 => b.map(|bk| bk[0] / m[(0, 0)]),
            None => [0.0; 3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear field on a coarse lattice is reproduced exactly at the fine lattice's
    /// points, walls included, and survives a round trip through state.csv.
    #[test]
    fn a_linear_field_is_reproduced_and_round_trips() {
        let coarse = crate::problem::geometry::BoxGeometry {
            nx: 10,
            ny: 10,
            dx: 0.1,
            walls: [None; 4],
            periodic: [false, false],
        };
        let mut c = coarse.fluid(1.0);
        c.p = vec![0.0; c.len()];
        for i in 0..c.len() {
            (c.u[i], c.v[i], c.p[i]) = (1.0 + 2.0 * c.x[i], -3.0 * c.y[i], 5.0 - c.x[i] + c.y[i]);
        }
        let state = WarmState::of(&c, "cavity-re100", 10, 0.1);
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("s.csv"), state.to_csv()).unwrap();
        let back = WarmState::read(&dir.path().join("s.csv")).unwrap();
        assert_eq!(back, state);
        let fine = crate::problem::geometry::BoxGeometry {
            nx: 20,
            ny: 20,
            dx: 0.05,
            ..coarse
        };
        let mut f = fine.fluid(1.0);
        back.apply(&mut f, [0.0, 0.0], [1.0, 1.0], false, |p| 1000.0 + p);
        for i in 0..f.len() {
            let (x, y) = (f.x[i], f.y[i]);
            assert!((f.u[i] - (1.0 + 2.0 * x)).abs() < 1e-9, "u at ({x}, {y})");
            assert!((f.v[i] + 3.0 * y).abs() < 1e-9);
            assert!((f.rho[i] - (1005.0 - x + y)).abs() < 1e-9);
        }
    }
}
