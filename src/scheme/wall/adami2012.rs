//! Adami, Hu & Adams 2012 generalised wall boundary condition (JCP 231:7057), PHYSICS.md §6c.
//!
//! Several layers of dummy particles fill the wall to the kernel support. Every step, before
//! the rate pass, each dummy particle w takes from the fluid around it
//!   ṽ_w = Σ_f v_f W_wf / Σ_f W_wf                       (eq. 22),
//!   v̂_w = 2 v_w − ṽ_w  (no-slip dummy velocity)          (eq. 23),
//!   p_w = [Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf] / Σ_f W_wf   (eq. 27),
//!   ρ_w = EOS⁻¹(p_w),
//! then enters the pressure and viscous sums like a fluid particle. In the continuity sum the
//! dummy particles carry zero velocity (they do not move; `wall_continuity = "kinematic"`) or
//! the prescribed one (`"prescribed"`). PySPH's `ContinuitySolid` uses v̂_w instead; measured
//! here on cavity-re100 at nx = 20 with the paper's other components, v̂_w lets the top-left
//! corner particle rarefy past 10 % within the lid ramp, zero does not. Dummy particles with
//! no fluid within reach keep their prescribed velocity and the reference state.
//!
//! g is the uniform body acceleration of `Params::gravity` (zero in the three scenes) and
//! a_w = 0 (walls at rest, or a lid moving steadily). The manufactured Stokes forcing is not
//! a g: viscosity, not a pressure gradient, balances it, so it does not enter eq. 27.

use rayon::prelude::*;

use crate::kernel::{Kernel, Scaled};
use crate::neighbors::CellGrid;
use crate::particles::{Fluid, Walls};
use crate::scheme::eos::Eos;

/// Refreshes every dummy particle's velocity, pressure and density from the fluid.
#[allow(clippy::too_many_arguments)]
pub fn update<K: Kernel>(
    walls: &mut Walls,
    fluid: &Fluid,
    fgrid: &CellGrid,
    k: &Scaled<K>,
    eos: Eos,
    rho0: f64,
    c2: f64,
    g: [f64; 2],
) {
    let f = fluid;
    let state: Vec<[f64; 4]> = (0..walls.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|w| {
            let (xw, yw) = (walls.x[w], walls.y[w]);
            let (mut sw, mut su, mut sv, mut sp) = (0.0, 0.0, 0.0, 0.0);
            let mut sr = [0.0f64; 2];
            for b in fgrid.block_ranges(xw, yw).into_iter().flatten() {
                let r2 = (xw - f.x[b]).powi(2) + (yw - f.y[b]).powi(2);
                if r2 < k.support2 {
                    let wk = k.w(r2.sqrt());
                    sw += wk;
                    su += wk * f.u[b];
                    sv += wk * f.v[b];
                    sp += wk * f.p[b];
                    let rw = wk * f.rho[b];
                    sr[0] += rw * (xw - f.x[b]);
                    sr[1] += rw * (yw - f.y[b]);
                }
            }
            let (up, vp) = (walls.factor * walls.up[w], walls.factor * walls.vp[w]);
            if sw > 1e-12 * k.w(0.0) {
                let pg = g[0] * sr[0] + g[1] * sr[1];
                [2.0 * up - su / sw, 2.0 * vp - sv / sw, (sp + pg) / sw, 0.0]
            } else {
                [up, vp, eos.pressure(rho0, rho0, c2), 0.0]
            }
        })
        .collect();
    let c = if walls.continuity_prescribed {
        walls.factor
    } else {
        0.0
    };
    for (w, s) in state.into_iter().enumerate() {
        walls.u[w] = s[0];
        walls.v[w] = s[1];
        walls.uc[w] = c * walls.up[w];
        walls.vc[w] = c * walls.vp[w];
        walls.p[w] = s[2];
        walls.rho[w] = eos.density(s[2], rho0, c2);
    }
}

#[cfg(test)]
mod tests {
    use crate::kernel::QuinticSpline;
    use crate::particles::{Fluid, Walls};
    use crate::problem::geometry::BoxGeometry;
    use crate::scheme::density::Summation;
    use crate::scheme::eos::Eos;
    use crate::scheme::viscosity::Morris;
    use crate::solver::{PairLoop, Params, Physics, WallModel};

    const RHO0: f64 = 1000.0;

    /// The cavity box at nx = 16 with every wall at rest, or with the lid moving.
    fn cavity(lid: f64) -> BoxGeometry {
        let z = Some([0.0, 0.0]);
        BoxGeometry {
            nx: 16,
            ny: 16,
            dx: 1e-3 / 16.0,
            walls: [z, z, Some([lid, 0.0]), z],
            periodic: [false, false],
        }
    }

    fn params(g: &BoxGeometry, c2: f64, eos: Eos) -> Params {
        Params {
            h: g.dx,
            rho0: RHO0,
            c2,
            nu: 1e-7,
            eos,
            delta_sph: 0.1,
            background_pressure: 0.0,
            gravity: [0.0, 0.0],
            lo: [0.0, 0.0],
            hi: g.hi(),
        }
    }

    fn dummies(g: &BoxGeometry, p0: f64, prescribed: bool) -> Walls {
        g.walls_from(g.wall_lattice(3), RHO0, p0, prescribed)
    }

    /// Fluid at rest with the pressures of the EOS, its rates evaluated once (h = Δx).
    fn rates_once(g: &BoxGeometry, c2: f64, walls: Walls) -> (Fluid, Walls) {
        let mut pl = PairLoop::<QuinticSpline, Summation, Morris>::new(
            params(g, c2, Eos::Morris),
            walls,
            WallModel::Adami,
        );
        let mut f = g.fluid(RHO0);
        f.rate = vec![[0.0; 5]; f.len()];
        f.p = vec![0.0; f.len()];
        pl.rates(&mut f, 1.0);
        let w = pl.walls().clone();
        (f, w)
    }

    /// Fluid at rest on the lattice with dummy layers: the extrapolated wall pressure balances
    /// the background exactly, so no particle accelerates (the paper's single LJ row leaves
    /// 1.7 c²/Δx, see `run::initial_balance`), even with P = c²ρ.
    #[test]
    fn lattice_at_rest_feels_no_wall_force() {
        let g = cavity(0.0);
        let c2 = 0.01;
        let (f, w) = rates_once(&g, c2, dummies(&g, c2 * RHO0, false));
        let unit = c2 / g.dx;
        let worst = f
            .rate
            .iter()
            .map(|r| r[0].hypot(r[1]))
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-9 * unit, "max |a| = {} c²/Δx", worst / unit);
        // Dummy pressure equals the fluid's for the dummies next to the fluid.
        let p = Eos::Morris.pressure(f.rho[0], RHO0, c2);
        let l = g.hi()[0];
        let near = |s: f64| (-1.5 * g.dx..l + 1.5 * g.dx).contains(&s);
        let mut n = 0;
        for i in (0..w.len()).filter(|&i| near(w.x[i]) && near(w.y[i])) {
            assert!(
                (w.p[i] - p).abs() < 1e-9 * p,
                "dummy {i}: {} vs {p}",
                w.p[i]
            );
            n += 1;
        }
        assert!(n > 100);
    }

    /// Eq. 27 reproduces a hydrostatic field p = p₀ + ρ₀ g·x exactly at every dummy particle
    /// closer than 2Δx to the box (the depth-2.5Δx layer sits on the quintic support edge);
    /// without the (g − a_w) term it misses by ~ρ₀|g|Δx.
    #[test]
    fn dummy_pressure_reproduces_a_linear_field() {
        let g = cavity(0.0);
        let c2 = 0.01;
        let k = crate::kernel::Scaled::<QuinticSpline>::new(g.dx);
        let grav = [0.3, -9.81];
        let field = |x: f64, y: f64| 5.0 + RHO0 * (grav[0] * x + grav[1] * y);
        let mut fluid = g.fluid(RHO0);
        fluid.p = fluid
            .x
            .iter()
            .zip(&fluid.y)
            .map(|(&x, &y)| field(x, y))
            .collect();
        let (l, pad) = (g.hi()[0], k.support());
        let mut grid = crate::neighbors::CellGrid::new(-pad, -pad, l + pad, l + pad, pad);
        grid.build(&fluid.x, &fluid.y);
        let mut scratch = Vec::new();
        fluid.sort_by(&grid, &mut scratch);
        let worst = |gravity: [f64; 2]| {
            let mut w = dummies(&g, 0.0, false);
            super::update(
                &mut w,
                &fluid,
                &grid,
                &k,
                Eos::Linear { background: 0.0 },
                RHO0,
                c2,
                gravity,
            );
            let reached = |i: usize| {
                let (dx, dy) = (w.x[i] - w.x[i].clamp(0.0, l), w.y[i] - w.y[i].clamp(0.0, l));
                dx.hypot(dy) < k.support() - g.dx
            };
            (0..w.len())
                .filter(|&i| reached(i))
                .map(|i| (w.p[i] - field(w.x[i], w.y[i])).abs())
                .fold(0.0f64, f64::max)
        };
        let scale = RHO0 * 9.81 * g.dx;
        assert!(
            worst(grav) < 1e-10 * scale,
            "with g: {}",
            worst(grav) / scale
        );
        assert!(
            worst([0.0, 0.0]) > 0.5 * scale,
            "without g: {}",
            worst([0.0, 0.0]) / scale
        );
    }

    /// The variant's `wall_continuity` reaches the dummy update: "kinematic" keeps the
    /// continuity velocity of every dummy at zero while the lid drives the viscous one.
    #[test]
    fn continuity_velocity_follows_the_variant() {
        let lid = 1e-2;
        let g = cavity(lid);
        for prescribed in [false, true] {
            let (_, w) = rates_once(&g, 0.01, dummies(&g, 0.01 * RHO0, prescribed));
            assert_eq!(w.uc.iter().any(|&u| u != 0.0), prescribed);
            assert!(
                w.u.iter().any(|&u| u > lid),
                "lid dummies carry 2U - u_fluid"
            );
        }
    }
}
