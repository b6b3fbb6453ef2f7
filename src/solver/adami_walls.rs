//! The Adami, Hu & Adams 2012 wall model (`scheme::wall::adami2012`) through the pair loop
//! that gathers its sums: the tests live here, above both.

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
        eta2: 0.01 * g.dx * g.dx,
        eos,
        delta_sph: 0.1,
        background_pressure: 0.0,
        gravity,
        lo: [0.0, 0.0],
        hi: g.hi(),
        periodic: [false, false],
        skin: 0.1 * g.dx,
        implicit_viscosity: false,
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

/// `wall_velocity = "linear"`: on a lattice jittered by 15 % of Δx, with a shear flow that
/// vanishes on the bottom wall, every bottom dummy particle that the fluid reaches takes
/// the field's own value v(x_w) to round-off. The mirror 2v_w − ṽ misses it by a fraction
/// of γΔx, since the fluid's Shepard mean point is not the dummy's mirror image.
#[test]
fn linear_dummy_velocity_is_exact_for_a_linear_shear() {
    let g = cavity(0.0);
    let (gu, gv) = (2.0, -0.5);
    let worst = |linear: bool| {
        let mut w = dummies(&g, 0.0, false);
        if linear {
            let planes = crate::scheme::wall::adami2012::planes;
            w.plane = planes(&w.x, &w.y, [0.0, 0.0], g.hi(), [false, false]);
        }
        let prm = params(&g, 0.01, Eos::Morris, [0.0, 0.0]);
        let mut pl = PairLoop::<QuinticSpline, Summation, Morris>::new(prm, w, WallModel::Adami);
        let mut f = g.fluid(RHO0);
        ready(&mut f);
        let mut s = 11u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..f.len() {
            f.x[i] += 0.3 * g.dx * r();
            f.y[i] += 0.3 * g.dx * r();
            (f.u[i], f.v[i]) = (gu * f.y[i], gv * f.y[i]);
        }
        pl.rates(&mut f, 1.0);
        let w = pl.walls();
        let l = g.hi()[0];
        let bottom = (0..w.len())
            .filter(|&i| (0.0..=l).contains(&w.x[i]) && w.y[i] < 0.0 && w.y[i] > -2.0 * g.dx);
        let miss = bottom.map(|i| {
            (w.u[i] - gu * w.y[i])
                .abs()
                .max((w.v[i] - gv * w.y[i]).abs())
        });
        miss.fold(0.0f64, f64::max) / (gu * g.dx)
    };
    assert!(worst(true) < 1e-10, "linear: {} γΔx", worst(true));
    assert!(worst(false) > 0.05, "mirror: {} γΔx", worst(false));
}
