//! The pair loop: the only code monomorphised over the scheme (kernel × density form ×
//! viscous operator). It sees particles, walls with velocities and a fluid region; it knows
//! nothing of problems. The executor drives it through the object-safe [`Physics`] trait.
//!
//! One rate evaluation is at most two gather passes over the fluid particles (summation
//! density, then the fused rate pass: pressure, viscosity, continuity, wall force). Each
//! particle sums its own neighbours in a fixed order, so the result has the same bits on any
//! number of threads.

use rayon::prelude::*;

use crate::kernel::{Kernel, Scaled};
use crate::neighbors::CellGrid;
use crate::particles::{Fluid, Walls};
use crate::scheme::density::DensityForm;
use crate::scheme::eos::Eos;
use crate::scheme::viscosity::Viscosity;
use crate::scheme::wall::{morris1997, LennardJones};

/// Numbers of one run that the pair loop needs (everything that is data, not type).
#[derive(Clone, Debug)]
pub struct Params {
    pub h: f64,
    pub rho0: f64,
    /// Squared sound speed.
    pub c2: f64,
    pub nu: f64,
    pub eos: Eos,
    /// δ of the δ-SPH density diffusion (used by `ContinuityDeltaSph` only).
    pub delta_sph: f64,
    /// Background pressure p_b of the transport velocity (`SummationTvf` only).
    pub background_pressure: f64,
    /// Uniform body acceleration g seen by the Adami wall pressure (eq. 27).
    pub gravity: [f64; 2],
    /// The fluid region [lo, hi] the cell grids cover (padded by the kernel support).
    pub lo: [f64; 2],
    pub hi: [f64; 2],
}

/// How the walls act on the fluid besides entering the sums.
#[derive(Clone, Copy, Debug)]
pub enum WallModel {
    /// The paper's row with a Lennard-Jones repulsion.
    LennardJones(LennardJones),
    /// Adami 2012 dummy particles, refreshed from the fluid before every rate pass.
    Adami,
    /// Morris 1997 fictitious particles: the viscous term sees the extrapolated velocity.
    MorrisGhost,
}

/// What the executor needs from a scheme, without knowing its types.
pub trait Physics: Send {
    /// Evaluates (a_x, a_y, dρ/dt, â_x, â_y) into `fluid.rate` at the current state, with
    /// the prescribed wall velocities scaled by `wall_factor`. Re-sorts the fluid by cell.
    fn rates(&mut self, fluid: &mut Fluid, wall_factor: f64);
    /// Shepard-normalised velocity at points (the grid of the last `rates` is used).
    fn sample_velocity(&self, fluid: &Fluid, points: &[[f64; 2]]) -> Vec<[f64; 2]>;
    /// Neighbour pairs within the support (fluid–fluid counted per gather, plus fluid–wall).
    fn count_pairs(&mut self, fluid: &mut Fluid) -> u64;
    fn walls(&self) -> &Walls;
}

/// The pair loop of one scheme.
pub struct PairLoop<K: Kernel, D: DensityForm, V: Viscosity> {
    params: Params,
    kernel: Scaled<K>,
    walls: Walls,
    wall: WallModel,
    fgrid: CellGrid,
    wgrid: CellGrid,
    scratch: Vec<f64>,
    _p: std::marker::PhantomData<(D, V)>,
}

impl<K: Kernel, D: DensityForm, V: Viscosity> PairLoop<K, D, V> {
    pub fn new(params: Params, mut walls: Walls, wall: WallModel) -> Self {
        let kernel = Scaled::<K>::new(params.h);
        let pad = kernel.support();
        let grid = || {
            let (lo, hi) = (params.lo, params.hi);
            CellGrid::new(lo[0] - pad, lo[1] - pad, hi[0] + pad, hi[1] + pad, pad)
        };
        let fgrid = grid();
        let mut wgrid = grid();
        wgrid.build(&walls.x, &walls.y);
        walls.sort_by(&wgrid);
        Self {
            params,
            kernel,
            walls,
            wall,
            fgrid,
            wgrid,
            scratch: Vec::new(),
            _p: std::marker::PhantomData,
        }
    }

    /// Rebuilds the fluid cell list and re-sorts the fluid particles by cell.
    fn sort(&mut self, fluid: &mut Fluid) {
        self.fgrid.build(&fluid.x, &fluid.y);
        fluid.sort_by(&self.fgrid, &mut self.scratch);
    }

    /// Summation density ρ_a = Σ_b m_b W_ab over fluid, walls and a itself.
    fn sum_density(&mut self, fluid: &mut Fluid) {
        let k = self.kernel;
        let f = &*fluid;
        let w = &self.walls;
        let (fgrid, wgrid) = (&self.fgrid, &self.wgrid);
        let mut rho = std::mem::take(&mut self.scratch);
        rho.resize(f.len(), 0.0);
        rho.par_iter_mut()
            .enumerate()
            .with_min_len(64)
            .for_each(|(a, out)| {
                let (xa, ya) = (f.x[a], f.y[a]);
                let mut s = f.mass * k.w(0.0);
                for (grid, xs, ys, m, skip) in [
                    (fgrid, &f.x, &f.y, f.mass, a),
                    (wgrid, &w.x, &w.y, w.mass, usize::MAX),
                ] {
                    for b in grid.block_ranges(xa, ya).into_iter().flatten() {
                        if b == skip {
                            continue;
                        }
                        let r2 = (xa - xs[b]).powi(2) + (ya - ys[b]).powi(2);
                        if r2 < k.support2 {
                            s += m * k.w(r2.sqrt());
                        }
                    }
                }
                *out = s;
            });
        self.scratch = std::mem::replace(&mut fluid.rho, rho);
    }

    /// The fused rate pass over fluid and wall neighbours.
    fn rate_pass(&self, fluid: &mut Fluid) {
        let prm = &self.params;
        let k = self.kernel;
        let eta2 = 0.01 * prm.h * prm.h;
        let diff = 2.0 * prm.delta_sph * prm.h * prm.c2.sqrt();
        let nu = prm.nu;
        let pb = prm.background_pressure;
        let mut rate = std::mem::take(&mut fluid.rate);
        let (f, w) = (&*fluid, &self.walls);
        let (fgrid, wgrid) = (&self.fgrid, &self.wgrid);
        let (lj, ghost) = match self.wall {
            WallModel::LennardJones(lj) => (Some(lj), false),
            WallModel::Adami => (None, false),
            WallModel::MorrisGhost => (None, true),
        };
        rate.par_iter_mut()
            .enumerate()
            .with_min_len(64)
            .for_each(|(a, out)| {
                let (xa, ya, ua, va, ra) = (f.x[a], f.y[a], f.u[a], f.v[a], f.rho[a]);
                let pa = f.p[a] / (ra * ra);
                let mut acc = [0.0f64; 2];
                let mut drho = 0.0f64;
                let mut acc_t = [0.0f64; 2];
                let vol_a = f.mass / ra;
                // One closure body for fluid and wall neighbours: the loop is the same, only the
                // arrays differ (and the wall force, added below for walls only).
                // (b_uc, b_vc): the velocity b contributes to the continuity sum.
                let mut gather = |grid: &CellGrid,
                                  b_x: &[f64],
                                  b_y: &[f64],
                                  b_u: &[f64],
                                  b_v: &[f64],
                                  b_uc: &[f64],
                                  b_vc: &[f64],
                                  b_r: &[f64],
                                  b_p: &[f64],
                                  mb: f64,
                                  skip: usize,
                                  wall: bool| {
                    for b in grid.block_ranges(xa, ya).into_iter().flatten() {
                        let rab = [xa - b_x[b], ya - b_y[b]];
                        let r2 = rab[0] * rab[0] + rab[1] * rab[1];
                        if r2 >= k.support2 || b == skip {
                            continue;
                        }
                        if let (true, Some(lj)) = (wall, lj) {
                            let fw = lj.accel(rab, r2);
                            acc[0] += fw[0];
                            acc[1] += fw[1];
                        }
                        if r2 == 0.0 {
                            continue;
                        }
                        let fab = k.f(r2.sqrt());
                        let rb = b_r[b];
                        let vab = if ghost && wall {
                            morris1997::relative_velocity(
                                [ua, va],
                                [b_u[b], b_v[b]],
                                w.fluid_distance(b, xa, ya),
                                w.depth[b],
                            )
                        } else {
                            [ua - b_u[b], va - b_v[b]]
                        };
                        // −m_b (P_a/ρ_a² + P_b/ρ_b²) ∇_a W_ab, with ∇_a W_ab = F_ab r_ab.
                        let pk = -mb * (pa + b_p[b] / (rb * rb)) * fab;
                        let vis = V::pair(mb, nu, ra, rb, vab, rab, fab, r2, eta2);
                        acc[0] += pk * rab[0] + vis[0];
                        acc[1] += pk * rab[1] + vis[1];
                        if !D::SUMMATION {
                            let vc = [ua - b_uc[b], va - b_vc[b]];
                            drho += mb * fab * (vc[0] * rab[0] + vc[1] * rab[1]);
                        }
                        if D::DIFFUSION {
                            drho += diff * mb / rb * (ra - rb) * fab * r2 / (r2 + eta2);
                        }
                        if D::TRANSPORT {
                            let vol_b = mb / rb;
                            let s = (vol_a * vol_a + vol_b * vol_b) / f.mass;
                            // −(p_b/m_a)(V_a² + V_b²) ∇_a W_ab.
                            acc_t[0] -= pb * s * fab * rab[0];
                            acc_t[1] -= pb * s * fab * rab[1];
                            if !wall {
                                // ½(A_a + A_b)·∇W with A·∇W = ρ v ((ṽ − v)·∇W).
                                let da = (f.ut[a] - ua) * rab[0] + (f.vt[a] - va) * rab[1];
                                let db = (f.ut[b] - b_u[b]) * rab[0] + (f.vt[b] - b_v[b]) * rab[1];
                                let k2 = 0.5 * s * fab;
                                acc[0] += k2 * (ra * ua * da + rb * b_u[b] * db);
                                acc[1] += k2 * (ra * va * da + rb * b_v[b] * db);
                            }
                        }
                    }
                };
                gather(
                    fgrid, &f.x, &f.y, &f.u, &f.v, &f.u, &f.v, &f.rho, &f.p, f.mass, a, false,
                );
                gather(
                    wgrid,
                    &w.x,
                    &w.y,
                    &w.u,
                    &w.v,
                    &w.uc,
                    &w.vc,
                    &w.rho,
                    &w.p,
                    w.mass,
                    usize::MAX,
                    true,
                );
                *out = [acc[0], acc[1], drho, acc_t[0], acc_t[1]];
            });
        fluid.rate = rate;
    }
}

impl<K: Kernel, D: DensityForm, V: Viscosity> Physics for PairLoop<K, D, V> {
    fn rates(&mut self, fluid: &mut Fluid, wall_factor: f64) {
        if wall_factor != self.walls.factor {
            self.walls.set_factor(wall_factor);
        }
        self.sort(fluid);
        if D::SUMMATION {
            self.sum_density(fluid);
        }
        let prm = &self.params;
        for (p, &r) in fluid.p.iter_mut().zip(&fluid.rho) {
            *p = prm.eos.pressure(r, prm.rho0, prm.c2);
        }
        if let WallModel::Adami = self.wall {
            crate::scheme::wall::adami2012::update(
                &mut self.walls,
                fluid,
                &self.fgrid,
                &self.kernel,
                prm.eos,
                prm.rho0,
                prm.c2,
                prm.gravity,
            );
        }
        self.rate_pass(fluid);
    }

    fn count_pairs(&mut self, fluid: &mut Fluid) -> u64 {
        self.sort(fluid);
        let s2 = self.kernel.support2;
        let f = &*fluid;
        let w = &self.walls;
        (0..f.len())
            .into_par_iter()
            .map(|a| {
                let (xa, ya) = (f.x[a], f.y[a]);
                let mut n = 0u64;
                for (grid, xs, ys) in [(&self.fgrid, &f.x, &f.y), (&self.wgrid, &w.x, &w.y)] {
                    for b in grid.block_ranges(xa, ya).into_iter().flatten() {
                        let r2 = (xa - xs[b]).powi(2) + (ya - ys[b]).powi(2);
                        n += u64::from(r2 < s2 && r2 > 0.0);
                    }
                }
                n
            })
            .sum()
    }

    /// Fluid and wall particles included (walls carry their sum velocity, so the
    /// interpolant sees the no-slip value).
    fn sample_velocity(&self, fluid: &Fluid, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let k = self.kernel;
        let (f, w) = (fluid, &self.walls);
        points
            .par_iter()
            .map(|&[px, py]| {
                let (mut su, mut sv, mut sw) = (0.0, 0.0, 0.0);
                for (grid, xs, ys, us, vs, rs, m) in [
                    (&self.fgrid, &f.x, &f.y, &f.u, &f.v, &f.rho, f.mass),
                    (&self.wgrid, &w.x, &w.y, &w.u, &w.v, &w.rho, w.mass),
                ] {
                    for b in grid.block_ranges(px, py).into_iter().flatten() {
                        let r2 = (px - xs[b]).powi(2) + (py - ys[b]).powi(2);
                        if r2 < k.support2 {
                            let wv = m / rs[b] * k.w(r2.sqrt());
                            su += wv * us[b];
                            sv += wv * vs[b];
                            sw += wv;
                        }
                    }
                }
                if sw > 0.0 {
                    [su / sw, sv / sw]
                } else {
                    [f64::NAN, f64::NAN]
                }
            })
            .collect()
    }

    fn walls(&self) -> &Walls {
        &self.walls
    }
}
