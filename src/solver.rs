//! The generic WCSPH step. Every scheme component that touches the pair loop is a type
//! parameter, so each variant compiles to its own loop with no per-pair branch on the variant.
//!
//! One step is at most two gather passes over the fluid particles (summation density, then
//! the fused rate pass: pressure, viscosity, continuity, wall force, body force). Each particle
//! sums its own neighbours in a fixed order, so the result has the same bits on any number of
//! threads.

use rayon::prelude::*;

use crate::error::Instability;
use crate::kernel::{Kernel, Scaled};
use crate::neighbors::CellGrid;
use crate::particles::{Fluid, Walls};
use crate::scheme::body_force::BodyForce;
use crate::scheme::density::DensityForm;
use crate::scheme::eos::Eos;
use crate::scheme::viscosity::Viscosity;
use crate::scheme::wall::{morris1997, WallForce};

/// The explicit time integrator (outside the pair loop, so a plain enum).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Integrator {
    /// Kick–drift–kick (velocity Verlet): v½ = v + ½Δt a(xⁿ); x ← x + Δt v½ (ρ likewise);
    /// a(xⁿ⁺¹, v½); v ← v½ + ½Δt a. One rate evaluation per step.
    KickDriftKick,
    /// Symplectic Euler: v ← v + Δt a(xⁿ, vⁿ), ρ ← ρ + Δt ρ̇; x ← x + Δt vⁿ⁺¹. First order.
    SymplecticEuler,
}

/// Numbers of one run (everything that is data, not type).
#[derive(Clone, Debug)]
pub struct Params {
    pub h: f64,
    pub rho0: f64,
    /// Squared sound speed.
    pub c2: f64,
    pub nu: f64,
    pub dt: f64,
    pub eos: Eos,
    pub integrator: Integrator,
    /// Side of the square box [0, L]².
    pub length: f64,
    /// A run stops once some |ρ/ρ₀ − 1| exceeds this.
    pub density_bound: f64,
    /// Adami 2012 dummy walls: refresh the wall particles from the fluid every step.
    pub dummy_walls: bool,
    /// Duration of the sin² lid ramp (0: impulsive start).
    pub lid_ramp: f64,
    /// δ of the δ-SPH density diffusion (used by `ContinuityDeltaSph` only).
    pub delta_sph: f64,
    /// How far past the wall line a fluid particle may be before it counts as through the
    /// wall: 0 for the paper's single row on the line, Δx/2 (the first dummy row) for Adami.
    pub wall_slack: f64,
    /// Background pressure p_b of the transport velocity (`SummationTvf` only).
    pub background_pressure: f64,
    /// Uniform body acceleration g seen by the Adami wall pressure (eq. 27); zero in the
    /// three scenes, whose only body force is the manufactured one.
    pub gravity: [f64; 2],
}

/// A simulation of one variant, monomorphised over its components.
pub struct Sim<K: Kernel, D: DensityForm, V: Viscosity, W: WallForce, F: BodyForce> {
    pub params: Params,
    pub kernel: Scaled<K>,
    pub fluid: Fluid,
    pub walls: Walls,
    pub wall_force: W,
    pub body: F,
    pub step: u64,
    pub time: f64,
    fgrid: CellGrid,
    wgrid: CellGrid,
    scratch: Vec<f64>,
    rates_fresh: bool,
    _p: std::marker::PhantomData<(D, V)>,
}

impl<K: Kernel, D: DensityForm, V: Viscosity, W: WallForce, F: BodyForce> Sim<K, D, V, W, F> {
    pub fn new(params: Params, mut fluid: Fluid, mut walls: Walls, wall_force: W, body: F) -> Self {
        let kernel = Scaled::<K>::new(params.h);
        let l = params.length;
        let pad = kernel.support();
        let fgrid = CellGrid::new(-pad, -pad, l + pad, l + pad, kernel.support());
        let mut wgrid = CellGrid::new(-pad, -pad, l + pad, l + pad, kernel.support());
        wgrid.build(&walls.x, &walls.y);
        walls.sort_by(&wgrid);
        let n = fluid.len();
        fluid.rate.resize(n, [0.0; 5]);
        if D::TRANSPORT {
            (fluid.ut, fluid.vt) = (fluid.u.clone(), fluid.v.clone());
        }
        fluid.p.resize(n, 0.0);
        for (p, &r) in fluid.p.iter_mut().zip(&fluid.rho) {
            *p = params.eos.pressure(r, params.rho0, params.c2);
        }
        Self {
            params,
            kernel,
            fluid,
            walls,
            wall_force,
            body,
            step: 0,
            time: 0.0,
            fgrid,
            wgrid,
            scratch: Vec::new(),
            rates_fresh: false,
            _p: std::marker::PhantomData,
        }
    }

    /// Number of neighbour pairs within the support (fluid–fluid counted per gather, plus
    /// fluid–wall), at the current positions. For the benchmark's pairs/s figure.
    pub fn count_pairs(&mut self) -> u64 {
        self.sort();
        let s2 = self.kernel.support2;
        let f = &self.fluid;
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

    /// Rebuilds the fluid cell list and re-sorts the fluid particles by cell.
    pub fn sort(&mut self) {
        self.fgrid.build(&self.fluid.x, &self.fluid.y);
        self.fluid.sort_by(&self.fgrid, &mut self.scratch);
    }

    /// Summation density ρ_a = Σ_b m_b W_ab over fluid, walls and a itself.
    fn sum_density(&mut self) {
        let k = self.kernel;
        let f = &self.fluid;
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
        self.scratch = std::mem::replace(&mut self.fluid.rho, rho);
    }

    /// Evaluates (a_x, a_y, dρ/dt) for every fluid particle at the current state.
    pub fn compute_rates(&mut self) {
        let lf = crate::scene::lid_factor(self.time, self.params.lid_ramp);
        if lf != self.walls.factor {
            self.walls.set_factor(lf);
        }
        self.sort();
        if D::SUMMATION {
            self.sum_density();
        }
        let prm = &self.params;
        for (p, &r) in self.fluid.p.iter_mut().zip(&self.fluid.rho) {
            *p = prm.eos.pressure(r, prm.rho0, prm.c2);
        }
        if prm.dummy_walls {
            crate::scheme::wall::adami2012::update(
                &mut self.walls,
                &self.fluid,
                &self.fgrid,
                &self.kernel,
                prm.eos,
                prm.rho0,
                prm.c2,
                prm.gravity,
            );
        }
        let prm = &self.params;
        let k = self.kernel;
        let eta2 = 0.01 * prm.h * prm.h;
        let diff = 2.0 * prm.delta_sph * prm.h * prm.c2.sqrt();
        let nu = prm.nu;
        let pb = prm.background_pressure;
        let mut rate = std::mem::take(&mut self.fluid.rate);
        let (f, w) = (&self.fluid, &self.walls);
        let (fgrid, wgrid) = (&self.fgrid, &self.wgrid);
        let (wf, body) = (self.wall_force, self.body);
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
                        if wall {
                            let fw = wf.accel(rab, r2);
                            acc[0] += fw[0];
                            acc[1] += fw[1];
                        }
                        if r2 == 0.0 {
                            continue;
                        }
                        let fab = k.f(r2.sqrt());
                        let rb = b_r[b];
                        let vab = if W::GHOST_VELOCITY && wall {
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
                if F::ACTIVE {
                    let g = body.at(xa, ya);
                    acc[0] += g[0];
                    acc[1] += g[1];
                }
                *out = [acc[0], acc[1], drho, acc_t[0], acc_t[1]];
            });
        self.fluid.rate = rate;
        self.rates_fresh = true;
    }

    fn kick(&mut self, dt: f64) {
        let f = &mut self.fluid;
        for i in 0..f.x.len() {
            let r = f.rate[i];
            f.u[i] += dt * r[0];
            f.v[i] += dt * r[1];
            if !D::SUMMATION {
                f.rho[i] += dt * r[2];
            }
        }
    }

    /// ṽ = v + τ â (TVF only), τ being the kick just applied (½Δt in kick–drift–kick, Δt in
    /// symplectic Euler), with â from the last rate evaluation.
    fn set_transport(&mut self, tau: f64) {
        if !D::TRANSPORT {
            return;
        }
        let f = &mut self.fluid;
        for i in 0..f.x.len() {
            f.ut[i] = f.u[i] + tau * f.rate[i][3];
            f.vt[i] = f.v[i] + tau * f.rate[i][4];
        }
    }

    /// x ← x + Δt v, or Δt ṽ with TVF.
    fn drift(&mut self, dt: f64) {
        let f = &mut self.fluid;
        let (u, v) = if D::TRANSPORT {
            (&f.ut, &f.vt)
        } else {
            (&f.u, &f.v)
        };
        for i in 0..f.x.len() {
            f.x[i] += dt * u[i];
            f.y[i] += dt * v[i];
        }
    }

    /// Advances one time step and checks the state.
    pub fn advance(&mut self) -> Result<(), Instability> {
        let dt = self.params.dt;
        match self.params.integrator {
            Integrator::KickDriftKick => {
                if !self.rates_fresh {
                    self.compute_rates();
                }
                self.kick(0.5 * dt);
                self.set_transport(0.5 * dt);
                self.drift(dt);
                self.compute_rates();
                self.kick(0.5 * dt);
            }
            Integrator::SymplecticEuler => {
                self.compute_rates();
                self.kick(dt);
                self.set_transport(dt);
                self.drift(dt);
                self.rates_fresh = false;
            }
        }
        self.step += 1;
        self.time += dt;
        self.check()
    }

    /// Non-finite values, particles outside the box, density beyond the bound.
    pub fn check(&self) -> Result<(), Instability> {
        let f = &self.fluid;
        let (l, rho0, bound) = (
            self.params.length,
            self.params.rho0,
            self.params.density_bound,
        );
        let (step, time) = (self.step, self.time);
        for i in 0..f.len() {
            let particle = f.id[i];
            for (q, val) in [
                ("x", f.x[i]),
                ("y", f.y[i]),
                ("u", f.u[i]),
                ("v", f.v[i]),
                ("rho", f.rho[i]),
            ] {
                if !val.is_finite() {
                    return Err(Instability::NonFinite {
                        step,
                        time,
                        particle,
                        quantity: q,
                    });
                }
            }
            let (x, y) = (f.x[i], f.y[i]);
            let (lo, hi) = (-self.params.wall_slack, l + self.params.wall_slack);
            if !(lo..=hi).contains(&x) || !(lo..=hi).contains(&y) {
                return Err(Instability::LeftDomain {
                    step,
                    time,
                    particle,
                    x,
                    y,
                });
            }
            let deviation = (f.rho[i] / rho0 - 1.0).abs();
            if deviation > bound {
                return Err(Instability::Density {
                    step,
                    time,
                    particle,
                    deviation,
                    bound,
                });
            }
        }
        Ok(())
    }

    /// Shepard-normalised SPH interpolation of the velocity at arbitrary points, fluid and
    /// wall particles included (walls carry the prescribed velocity, so the interpolant sees
    /// the no-slip value). The grid must be current, which it is after `advance`.
    pub fn sample_velocity(&self, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let k = self.kernel;
        let (f, w) = (&self.fluid, &self.walls);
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

    /// Total fluid momentum (for conservation tests).
    pub fn momentum(&self) -> [f64; 2] {
        let f = &self.fluid;
        [
            f.u.iter().sum::<f64>() * f.mass,
            f.v.iter().sum::<f64>() * f.mass,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;
    use crate::scheme::body_force::NoForce;
    use crate::scheme::density::{Continuity, SummationTvf};
    use crate::scheme::viscosity::{MonaghanLaminar, Morris};
    use crate::scheme::wall::LennardJones;

    /// A jittered lattice with random velocities and densities, no walls, no body force.
    fn blob() -> Fluid {
        let (n, dx) = (12usize, 0.1);
        let mut s = 7u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut f = Fluid {
            mass: 1000.0 * dx * dx,
            ..Default::default()
        };
        for j in 0..n {
            for i in 0..n {
                f.x.push(0.3 + (i as f64 + 0.3 * r()) * dx);
                f.y.push(0.3 + (j as f64 + 0.3 * r()) * dx);
                f.u.push(0.01 * r());
                f.v.push(0.01 * r());
                f.rho.push(1000.0 * (1.0 + 0.01 * r()));
            }
        }
        f.id = (0..(n * n) as u32).collect();
        f
    }

    fn params() -> Params {
        Params {
            h: 0.13,
            rho0: 1000.0,
            c2: 1.0,
            nu: 1e-3,
            dt: 1e-3,
            eos: Eos::Morris,
            integrator: Integrator::KickDriftKick,
            length: 2.0,
            density_bound: 0.5,
            dummy_walls: false,
            lid_ramp: 0.0,
            delta_sph: 0.1,
            wall_slack: 0.0,
            background_pressure: 0.0,
            gravity: [0.0, 0.0],
        }
    }

    fn conserves<D: DensityForm, V: Viscosity>() {
        // Summation density halves at the blob's free edge, hence the loose density bound.
        let params = Params {
            background_pressure: 1000.0,
            density_bound: 0.9,
            ..params()
        };
        let lj = LennardJones::new(1.0, 0.05, 12, 6);
        let mut sim = Sim::<CubicSpline, D, V, LennardJones, NoForce>::new(
            params,
            blob(),
            Walls::default(),
            lj,
            NoForce,
        );
        let p0 = sim.momentum();
        for _ in 0..50 {
            sim.advance().unwrap();
        }
        let p1 = sim.momentum();
        let scale = sim.fluid.mass * 0.01 * sim.fluid.len() as f64;
        for c in 0..2 {
            assert!(
                (p1[c] - p0[c]).abs() < 1e-12 * scale,
                "momentum {c}: {} -> {}",
                p0[c],
                p1[c]
            );
        }
    }

    #[test]
    fn pair_forces_conserve_momentum() {
        conserves::<Continuity, Morris>();
        conserves::<Continuity, MonaghanLaminar>();
        // The TVF stress term ½(A_a + A_b)·∇W is antisymmetric in the pair as well.
        conserves::<SummationTvf, Morris>();
    }

    /// The TVF background pressure pushes a displaced particle back towards its lattice site
    /// (a sign error would cluster the particles instead) and leaves an undisturbed interior
    /// lattice particle alone.
    #[test]
    fn transport_velocity_restores_a_displaced_particle() {
        let (n, dx) = (17usize, 0.1);
        let mut f = Fluid {
            mass: 1000.0 * dx * dx,
            ..Default::default()
        };
        for j in 0..n {
            for i in 0..n {
                f.x.push(0.3 + i as f64 * dx);
                f.y.push(0.3 + j as f64 * dx);
            }
        }
        let centre = n * n / 2;
        f.x[centre] += 0.2 * dx;
        f.u = vec![0.0; n * n];
        f.v = vec![0.0; n * n];
        f.rho = vec![1000.0; n * n];
        f.id = (0..(n * n) as u32).collect();
        let params = Params {
            h: dx,
            background_pressure: 1000.0,
            ..params()
        };
        let lj = LennardJones::new(1.0, 0.05, 12, 6);
        let mut sim = Sim::<
            crate::kernel::QuinticSpline,
            SummationTvf,
            Morris,
            LennardJones,
            NoForce,
        >::new(params, f, Walls::default(), lj, NoForce);
        sim.compute_rates();
        let at = |id: u32| sim.fluid.id.iter().position(|&k| k == id).unwrap();
        let r = sim.fluid.rate[at(centre as u32)];
        assert!(
            r[3] < 0.0 && r[4].abs() < 1e-9 * r[3].abs(),
            "displaced: {r:?}"
        );
        // Four rows below the centre: beyond the quintic support (3h) of both the displaced
        // particle and the free edge, so nothing acts on it.
        let quiet = sim.fluid.rate[at((centre - 4 * n) as u32)];
        assert!(
            quiet[3].hypot(quiet[4]) < 1e-3 * r[3].abs(),
            "quiet: {quiet:?}"
        );
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let go = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let params = params();
                let mut sim = Sim::<CubicSpline, Continuity, Morris, LennardJones, NoForce>::new(
                    params,
                    blob(),
                    Walls::default(),
                    LennardJones::new(1.0, 0.05, 12, 6),
                    NoForce,
                );
                for _ in 0..20 {
                    sim.advance().unwrap();
                }
                sim.fluid.u.clone()
            })
        };
        assert_eq!(go(1), go(2));
    }
}
