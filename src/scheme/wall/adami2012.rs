//! Adami, Hu & Adams 2012 generalised wall boundary condition (JCP 231:7057), docs/physics.md §6c.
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
//!
//! The sums are gathered by the pair loop (`solver::passes`); this file holds the model.

/// The sums a dummy particle w takes over the fluid f around it: Σ W, Σ W u, Σ W v, Σ W p,
/// Σ W ρ (x_w − x_f), Σ W ρ (y_w − y_f).
pub type Sums = [f64; 6];

/// The dummy particle's (u, v) for the viscous sum and its pressure, from its sums, its
/// prescribed velocity and the uniform body acceleration g. A particle that no fluid
/// reaches (Σ W below 1e-12 W(0)) keeps its prescribed velocity and the pressure `p0`.
#[inline]
pub fn dummy_state(s: &Sums, prescribed: [f64; 2], g: [f64; 2], w0: f64, p0: f64) -> [f64; 3] {
    let [sw, su, sv, sp, srx, sry] = *s;
    let [up, vp] = prescribed;
    if sw > 1e-12 * w0 {
        let pg = g[0] * srx + g[1] * sry;
        [2.0 * up - su / sw, 2.0 * vp - sv / sw, (sp + pg) / sw]
    } else {
        [up, vp, p0]
    }
}

#[cfg(test)]
mod tests {
    use crate::kernel::QuinticSpline;
    use crate::particles::{Fluid, Walls};
    use crate::problem::geometry::BoxGeometry;
    use crate::scheme::density::{Continuity, Summation};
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

    fn params(g: &BoxGeometry, c2: f64, eos: Eos, gravity: [f64; 2]) -> Params {
        Params {
            h: g.dx,
            rho0: RHO0,
            c2,
            nu: 1e-7,
            eos,
            delta_sph: 0.1,
            background_pressure: 0.0,
            gravity,
            lo: [0.0, 0.0],
            hi: g.hi(),
            periodic: [false, false],
            skin: 0.1 * g.dx,
        }
    }

    fn dummies(g: &BoxGeometry, p0: f64, prescribed: bool) -> Walls {
        g.walls_from(g.wall_lattice(3), RHO0, p0, prescribed)
    }

    fn ready(f: &mut Fluid) {
        f.rate = vec![[0.0; 5]; f.len()];
        f.p = vec![0.0; f.len()];
    }

    /// Fluid at rest with summation density and P = c²ρ, rates evaluated once (h = Δx).
    fn rates_once(g: &BoxGeometry, c2: f64, walls: Walls) -> (Fluid, Walls) {
        let mut pl = PairLoop::<QuinticSpline, Summation, Morris>::new(
            params(g, c2, Eos::Morris, [0.0, 0.0]),
            walls,
            WallModel::Adami,
        );
        let mut f = g.fluid(RHO0);
        ready(&mut f);
        pl.rates(&mut f, 1.0);
        (f, pl.walls().clone())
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
    /// without the (g − a_w) term it misses by ~ρ₀|g|Δx. The fluid carries the field through
    /// its density (continuity form, linear EOS, so ρ is not recomputed). With c² = 1e6 the
    /// density is uniform to 1e-8, as the hydrostatic field assumes, and the round-off of
    /// c²(ρ − ρ₀) is about 1e-7 of ρ₀|g|Δx: hence the tolerance.
    #[test]
    fn dummy_pressure_reproduces_a_linear_field() {
        let g = cavity(0.0);
        let c2 = 1e6;
        let grav = [0.3, -9.81];
        let field = |x: f64, y: f64| 5.0 + RHO0 * (grav[0] * x + grav[1] * y);
        let eos = Eos::Linear { background: 0.0 };
        let (l, support) = (g.hi()[0], 3.0 * g.dx);
        let worst = |gravity: [f64; 2]| {
            let mut pl = PairLoop::<QuinticSpline, Continuity, Morris>::new(
                params(&g, c2, eos, gravity),
                dummies(&g, 0.0, false),
                WallModel::Adami,
            );
            let mut f = g.fluid(RHO0);
            ready(&mut f);
            f.rho = (0..f.len())
                .map(|i| eos.density(field(f.x[i], f.y[i]), RHO0, c2))
                .collect();
            pl.rates(&mut f, 1.0);
            let w = pl.walls();
            let reached = |i: usize| {
                let (dx, dy) = (w.x[i] - w.x[i].clamp(0.0, l), w.y[i] - w.y[i].clamp(0.0, l));
                dx.hypot(dy) < support - g.dx
            };
            (0..w.len())
                .filter(|&i| reached(i))
                .map(|i| (w.p[i] - field(w.x[i], w.y[i])).abs())
                .fold(0.0f64, f64::max)
        };
        let scale = RHO0 * 9.81 * g.dx;
        assert!(
            worst(grav) < 1e-6 * scale,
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
