//! The pair loop: the only code monomorphised over the scheme (kernel × density form ×
//! viscous operator). It sees particles, walls with velocities, a fluid region and its
//! periodic axes; it knows nothing of problems. The executor drives it through the
//! object-safe [`Physics`] trait.
//!
//! One rate evaluation is at most three passes: summation density (symmetric), the Adami
//! wall update (a gather per wall particle) and the fused rate pass (pressure, viscosity,
//! continuity, δ-SPH, transport velocity, wall force), over the Verlet lists of [`lists`].
//! Each unordered fluid pair is evaluated once, four pairs at a time in one AVX vector
//! ([`crate::simd`]). Sums run in an order fixed by the lists and the particle count, so
//! the result has the same bits on any number of threads.
//!
//! Length: some 600 lines of code and the unit tests of the pair loop, which check the
//! passes against one another and so sit beside them.

#[cfg(test)]
mod adami_walls;
pub mod lists;
mod passes;
pub mod viscous;

use rayon::prelude::*;

use crate::kernel::{Kernel, Scaled};
use crate::neighbors::CellGrid;
use crate::particles::{Fluid, Walls};
use crate::scheme::density::DensityForm;
use crate::scheme::eos::Eos;
use crate::scheme::viscosity::Viscosity;
use crate::scheme::wall::LennardJones;
use lists::{Lists, Reach, FAR};

/// Numbers of one run that the pair loop needs (everything that is data, not type).
#[derive(Clone, Debug)]
pub struct Params {
    pub h: f64,
    pub rho0: f64,
    /// Squared sound speed.
    pub c2: f64,
    pub nu: f64,
    /// η² of the viscous operators' r² + η².
    pub eta2: f64,
    pub eos: Eos,
    /// δ of the δ-SPH density diffusion (`ContinuityDeltaSph` and `ContinuityTvf`).
    pub delta_sph: f64,
    /// Background pressure p_b of the transport velocity (`SummationTvf` and `ContinuityTvf`).
    pub background_pressure: f64,
    /// Uniform body acceleration g seen by the Adami wall pressure (eq. 27).
    pub gravity: [f64; 2],
    /// The fluid region [lo, hi] and its periodic axes (period hi − lo).
    pub lo: [f64; 2],
    pub hi: [f64; 2],
    pub periodic: [bool; 2],
    /// Verlet skin (see [`skin`]).
    pub skin: f64,
    /// The viscous term is left out of the rates, for the implicit step ([`viscous`]).
    pub implicit_viscosity: bool,
}

impl Params {
    /// The ν the rate pass sees: none where the viscous term is stepped implicitly.
    fn rate_nu(&self) -> f64 {
        if self.implicit_viscosity {
            0.0
        } else {
            self.nu
        }
    }
}

/// The Verlet skin for a flow of velocity scale `u` stepped at `dt`: wide enough that the
/// lists last about eight steps of a particle at that speed, within [0.02h, 0.3h]. A wider
/// skin adds candidates that contribute nothing (a whole lattice shell at 0.3h with the
/// cubic at h = 1.3Δx, 17 % more lanes); a narrower one rebuilds more often.
pub fn skin(h: f64, u: f64, dt: f64) -> f64 {
    (16.0 * u * dt).clamp(0.02 * h, 0.3 * h)
}

/// Below this many particles an elementwise loop stays serial, out of rayon: entering it
/// for a few microseconds of work cost more than it saved on the 900-particle cavity.
pub(crate) const PAR_MIN: usize = 4096;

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
    /// the prescribed wall velocities scaled by `wall_factor`. Summation density is written
    /// into `fluid.rho` and the pressure into `fluid.p`. When the neighbour lists are stale,
    /// first wraps periodic positions and re-sorts the fluid by cell.
    fn rates(&mut self, fluid: &mut Fluid, wall_factor: f64);
    /// Shepard-normalised velocity at points, from fluid particles (with periodic images).
    fn sample_velocity(&self, fluid: &Fluid, points: &[[f64; 2]]) -> Vec<[f64; 2]>;
    /// Neighbour pairs within the support at the current positions: each fluid pair counted
    /// for both particles, plus fluid–image and fluid–wall pairs.
    fn count_pairs(&mut self, fluid: &mut Fluid) -> u64;
    fn walls(&self) -> &Walls;
    /// Neighbour-list rebuilds so far.
    fn rebuilds(&self) -> u64;
    /// Lanes the pair loop evaluates per rate pass (list candidates and padding included),
    /// for the waste measurement beside `count_pairs`.
    fn lanes(&self) -> u64;
    /// Disorder and kernel consistency of the fluid at the current state.
    fn diagnostics(&self, fluid: &Fluid, dx: f64) -> Diagnostics;
    /// The implicit viscous step ([`viscous`]) at the current positions: with `solve`,
    /// solves (I − θΔt J) v = v + θΔt g₀ in place from the fluid's velocities; then, with or
    /// without it, writes L(v) into `fluid.visc_u`, `fluid.visc_v`.
    fn viscous(
        &mut self,
        fluid: &mut Fluid,
        solve: Option<viscous::SolveRequest>,
    ) -> Result<viscous::SolveInfo, viscous::NoConvergence>;
}

/// Disorder and consistency of the particle distribution.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Diagnostics {
    /// Smallest fluid–fluid distance, and mean nearest-neighbour distance, over Δx.
    pub min_pair: f64,
    pub mean_nn: f64,
    /// Share of fluid particles whose nearest fluid neighbour is closer than 0.7Δx.
    pub close: f64,
    /// max |Σ_b V_b W_ab − 1| over fluid particles (self, fluid, images and walls).
    pub kernel_sum: f64,
}

/// Per-evaluation copies of the fields the passes read, for real fluid particles, their
/// images and the sentinel (ext index), so that the passes need no branch on the kind.
#[derive(Clone, Debug, Default)]
pub(crate) struct Ext {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    /// m P/ρ², m ν/ρ.
    pub mp: Vec<f64>,
    pub mn: Vec<f64>,
    /// m/ρ (δ-SPH), m/ρ² (transport velocity).
    pub mi: Vec<f64>,
    pub mi2: Vec<f64>,
    /// ṽ − v and ρv (transport velocity).
    pub du: Vec<f64>,
    pub dv: Vec<f64>,
    pub ru: Vec<f64>,
    pub rv: Vec<f64>,
}

/// The same for the walls (with their images and a sentinel).
#[derive(Clone, Debug, Default)]
pub(crate) struct WallExt {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub uc: Vec<f64>,
    pub vc: Vec<f64>,
    pub rho: Vec<f64>,
    pub mp: Vec<f64>,
    pub mn: Vec<f64>,
    pub mi: Vec<f64>,
    pub mi2: Vec<f64>,
    /// Morris 1997 walls: contact point, unit normal towards it and depth of each particle.
    pub cx: Vec<f64>,
    pub cy: Vec<f64>,
    pub nx: Vec<f64>,
    pub ny: Vec<f64>,
    pub depth: Vec<f64>,
}

/// The pair loop of one scheme.
pub struct PairLoop<K: Kernel, D: DensityForm, V: Viscosity> {
    params: Params,
    kernel: Scaled<K>,
    reach: Reach,
    /// Real walls first, then their periodic images (`wall_src`).
    walls: Walls,
    n_real_walls: usize,
    wall_src: Vec<u32>,
    wgrid: CellGrid,
    wall: WallModel,
    lists: Lists,
    ext: Ext,
    wext: WallExt,
    /// One accumulation buffer per chunk (reused).
    bufs: Vec<Vec<[f64; 5]>>,
    /// The rate pass's geometry scratch, one per chunk (reused).
    shapes: Vec<passes::Shapes>,
    scratch: Vec<f64>,
    /// The implicit viscous operator (unused with the explicit step).
    viscous: viscous::ViscousOp,
    _p: std::marker::PhantomData<(D, V)>,
}

/// Appends the periodic images of static wall particles (every shifted copy within reach of
/// the fluid region) and returns their sources.
fn wall_images(walls: &mut Walls, r: &Reach) -> Vec<u32> {
    let n = walls.len();
    let period = [r.hi[0] - r.lo[0], r.hi[1] - r.lo[1]];
    let near = |v: f64, c: usize| v > r.lo[c] - r.radius() && v < r.hi[c] + r.radius();
    let mut src = Vec::new();
    for w in 0..n {
        for sx in [0.0, -1.0, 1.0] {
            for sy in [0.0, -1.0, 1.0] {
                let skip = (sx == 0.0 && sy == 0.0)
                    || (sx != 0.0 && !r.periodic[0])
                    || (sy != 0.0 && !r.periodic[1]);
                let (x, y) = (walls.x[w] + sx * period[0], walls.y[w] + sy * period[1]);
                if skip || !near(x, 0) || !near(y, 1) {
                    continue;
                }
                walls.push_copy(w, x, y);
                src.push(w as u32);
            }
        }
    }
    src
}

impl<K: Kernel, D: DensityForm, V: Viscosity> PairLoop<K, D, V> {
    pub fn new(params: Params, mut walls: Walls, wall: WallModel) -> Self {
        let kernel = Scaled::<K>::new(params.h);
        let reach = Reach {
            support: kernel.support(),
            skin: params.skin,
            lo: params.lo,
            hi: params.hi,
            periodic: params.periodic,
        };
        let n_real_walls = walls.len();
        let wall_src = wall_images(&mut walls, &reach);
        let mut wgrid = reach.grid();
        wgrid.build(&walls.x, &walls.y);
        let mut wext = WallExt {
            x: walls.x.iter().copied().chain([FAR]).collect(),
            y: walls.y.iter().copied().chain([FAR]).collect(),
            ..Default::default()
        };
        if let WallModel::MorrisGhost = wall {
            for i in 0..=walls.len() {
                let (c, n, d) = match i < walls.len() {
                    true => crate::scheme::wall::morris1997::contact(
                        walls.x[i],
                        walls.y[i],
                        params.lo,
                        params.hi,
                        params.periodic,
                    ),
                    false => ([FAR, FAR], [0.0, 0.0], 0.0),
                };
                (
                    wext.cx.push(c[0]),
                    wext.cy.push(c[1]),
                    wext.nx.push(n[0]),
                    wext.ny.push(n[1]),
                );
                wext.depth.push(d);
            }
        }
        Self {
            params,
            kernel,
            reach,
            walls,
            n_real_walls,
            wall_src,
            wgrid,
            wall,
            lists: Lists::default(),
            ext: Ext::default(),
            wext,
            bufs: Vec::new(),
            shapes: Vec::new(),
            scratch: Vec::new(),
            viscous: Default::default(),
            _p: std::marker::PhantomData,
        }
    }

    /// Wraps periodic positions, re-sorts the fluid by cell and rebuilds the lists.
    fn rebuild(&mut self, fluid: &mut Fluid) {
        let r = self.reach;
        for c in 0..2 {
            if !r.periodic[c] {
                continue;
            }
            let (lo, len) = (r.lo[c], r.hi[c] - r.lo[c]);
            let xs = if c == 0 { &mut fluid.x } else { &mut fluid.y };
            for x in xs.iter_mut() {
                *x = lo + (*x - lo).rem_euclid(len);
            }
        }
        let mut grid = r.grid();
        grid.build(&fluid.x, &fluid.y);
        fluid.sort_by(&grid, &mut self.scratch);
        let (ex, ey) = self.lists.rebuild(
            &fluid.x,
            &fluid.y,
            (&self.walls.x, &self.walls.y, &self.wgrid),
            self.n_real_walls,
            &r,
        );
        self.ext.x = ex;
        self.ext.y = ey;
        self.bufs = self
            .lists
            .chunks
            .iter()
            .map(|c| vec![[0.0; 5]; c.end - c.lo])
            .collect();
        let chunks = self.lists.chunks.len();
        self.shapes.resize_with(chunks, Default::default);
    }

    /// Fills N ext fields in one pass: real values, then the images' copies, then the
    /// sentinels. The arrays keep their length from one evaluation to the next (it changes
    /// only at a rebuild), so they are overwritten in place, not cleared and regrown.
    fn fill<const N: usize>(
        mut outs: [&mut Vec<f64>; N],
        lists: &Lists,
        real: impl Fn(usize) -> [f64; N] + Sync,
        sentinel: [f64; N],
    ) {
        let (n, src) = (lists.n, &lists.image_src);
        for o in outs.iter_mut() {
            o.resize(n + src.len() + 1, 0.0);
        }
        let write = |lo: usize, mut parts: [&mut [f64]; N]| {
            for k in 0..parts[0].len() {
                let v = real(lo + k);
                (0..N).for_each(|f| parts[f][k] = v[f]);
            }
        };
        if n < PAR_MIN {
            write(0, outs.each_mut().map(|o| &mut o[..n]));
        } else {
            let mut chunks = outs.each_mut().map(|o| o[..n].chunks_mut(PAR_MIN));
            let parts: Vec<_> = (0..n.div_ceil(PAR_MIN))
                .map(|c| {
                    (
                        c * PAR_MIN,
                        // Each field has n.div_ceil(PAR_MIN) chunks of its first n entries.
                        chunks
                            .each_mut()
                            .map(|it| it.next().expect("one chunk per field")),
                    )
                })
                .collect();
            parts.into_par_iter().for_each(|(lo, p)| write(lo, p));
        }
        for (k, &s) in src.iter().enumerate() {
            let v = real(s as usize);
            (0..N).for_each(|f| outs[f][n + k] = v[f]);
        }
        (0..N).for_each(|f| outs[f][n + src.len()] = sentinel[f]);
    }

    /// Positions and velocities of the ext arrays at the current state: copied in one
    /// pass, then each image's position shifted from its source's.
    fn refresh_kinematics(&mut self, f: &Fluid) {
        let l = &self.lists;
        let e = &mut self.ext;
        let real = |a: usize| [f.x[a], f.y[a], f.u[a], f.v[a]];
        let outs = [&mut e.x, &mut e.y, &mut e.u, &mut e.v];
        Self::fill(outs, l, real, [FAR, FAR, 0.0, 0.0]);
        let n = l.n;
        for (k, sh) in l.image_shift.iter().enumerate() {
            e.x[n + k] += sh[0];
            e.y[n + k] += sh[1];
        }
    }

    /// The density-dependent ext fields, from `f.rho` and `f.p`.
    fn refresh_state(&mut self, f: &Fluid) {
        let (l, m, nu) = (&self.lists, f.mass, self.params.rate_nu());
        let e = &mut self.ext;
        let state = |a: usize| {
            let (r, p) = (f.rho[a], f.p[a]);
            [r, p, m * (p / (r * r)), m * (nu / r)]
        };
        Self::fill(
            [&mut e.rho, &mut e.p, &mut e.mp, &mut e.mn],
            l,
            state,
            [1.0, 0.0, 0.0, 0.0],
        );
        if D::DIFFUSION {
            Self::fill([&mut e.mi], l, |a| [m / f.rho[a]], [0.0]);
        }
        if D::TRANSPORT {
            let tvf = |a: usize| {
                let (r, u, v) = (f.rho[a], f.u[a], f.v[a]);
                [m / (r * r), f.ut[a] - u, f.vt[a] - v, r * u, r * v]
            };
            let outs = [&mut e.mi2, &mut e.du, &mut e.dv, &mut e.ru, &mut e.rv];
            Self::fill(outs, l, tvf, [0.0; 5]);
        }
    }

    /// The wall ext fields, from the wall state.
    fn refresh_walls(&mut self) {
        let (w, nu, m) = (&self.walls, self.params.rate_nu(), self.walls.mass);
        let e = &mut self.wext;
        let col = |out: &mut Vec<f64>, f: &dyn Fn(usize) -> f64, s: f64| {
            out.clear();
            out.extend((0..w.len()).map(f));
            out.push(s);
        };
        col(&mut e.u, &|i| w.u[i], 0.0);
        col(&mut e.v, &|i| w.v[i], 0.0);
        col(&mut e.uc, &|i| w.uc[i], 0.0);
        col(&mut e.vc, &|i| w.vc[i], 0.0);
        col(&mut e.rho, &|i| w.rho[i], 1.0);
        col(&mut e.mp, &|i| m * (w.p[i] / (w.rho[i] * w.rho[i])), 0.0);
        col(&mut e.mn, &|i| m * (nu / w.rho[i]), 0.0);
        if D::DIFFUSION {
            col(&mut e.mi, &|i| m / w.rho[i], 0.0);
        }
        if D::TRANSPORT {
            col(&mut e.mi2, &|i| m / (w.rho[i] * w.rho[i]), 0.0);
        }
    }

    /// Position of ext index b (a real particle or an image) and its real source.
    fn fluid_at(&self, fluid: &Fluid, b: usize) -> (f64, f64, usize) {
        let (l, n) = (&self.lists, self.lists.n);
        if b < n {
            (fluid.x[b], fluid.y[b], b)
        } else {
            let s = l.image_src[b - n] as usize;
            let sh = l.image_shift[b - n];
            (fluid.x[s] + sh[0], fluid.y[s] + sh[1], s)
        }
    }

    /// Sums the chunk buffers per particle in chunk order into `out` (one of 5 fields, or
    /// all of them).
    fn merge(&self, out: &mut [[f64; 5]]) {
        let (chunks, sources, bufs) = (&self.lists.chunks, &self.lists.sources, &self.bufs);
        let mut rest = out;
        let mut parts = Vec::with_capacity(chunks.len());
        for c in chunks {
            let (head, tail) = rest.split_at_mut(c.hi - c.lo);
            parts.push(head);
            rest = tail;
        }
        parts.into_par_iter().enumerate().for_each(|(t, part)| {
            let ct = chunks[t];
            for (k, o) in part.iter_mut().enumerate() {
                let x = ct.lo + k;
                let mut s = [0.0f64; 5];
                for &src in &sources[t] {
                    let cs = chunks[src];
                    if x < cs.end {
                        let b = bufs[src][x - cs.lo];
                        for f in 0..5 {
                            s[f] += b[f];
                        }
                    }
                }
                let b = bufs[t][k];
                for f in 0..5 {
                    s[f] += b[f];
                }
                *o = s;
            }
        });
    }
}

impl<K: Kernel, D: DensityForm, V: Viscosity> Physics for PairLoop<K, D, V> {
    fn rates(&mut self, fluid: &mut Fluid, wall_factor: f64) {
        if wall_factor != self.walls.factor {
            self.walls.set_factor(wall_factor);
        }
        if self.lists.stale(&fluid.x, &fluid.y, self.reach.skin) {
            self.rebuild(fluid);
        }
        self.refresh_kinematics(fluid);
        if D::SUMMATION {
            self.density_pass(fluid);
        }
        let prm = &self.params;
        let eos = |(p, &r): (&mut f64, &f64)| *p = prm.eos.pressure(r, prm.rho0, prm.c2);
        if fluid.len() < PAR_MIN {
            fluid.p.iter_mut().zip(&fluid.rho).for_each(eos);
        } else {
            fluid.p.par_iter_mut().zip(&fluid.rho).for_each(eos);
        }
        self.refresh_state(fluid);
        if let WallModel::Adami = self.wall {
            self.adami_update();
        }
        self.refresh_walls();
        self.rate_pass(fluid);
    }

    fn count_pairs(&mut self, fluid: &mut Fluid) -> u64 {
        if self.lists.stale(&fluid.x, &fluid.y, self.reach.skin) {
            self.rebuild(fluid);
        }
        self.refresh_kinematics(fluid);
        let s2 = self.kernel.support2;
        let (e, we, l) = (&self.ext, &self.wext, &self.lists);
        let within = |xa: f64, ya: f64, x: &[f64], y: &[f64], b: u32| {
            let r2 = (xa - x[b as usize]).powi(2) + (ya - y[b as usize]).powi(2);
            u64::from(r2 < s2 && r2 > 0.0)
        };
        (0..l.n)
            .into_par_iter()
            .map(|a| {
                let (xa, ya) = (e.x[a], e.y[a]);
                let c = |rows: &lists::Rows, x: &[f64], y: &[f64]| -> u64 {
                    rows.row(a).iter().map(|&b| within(xa, ya, x, y, b)).sum()
                };
                2 * c(&l.half, &e.x, &e.y) + c(&l.images, &e.x, &e.y) + c(&l.walls, &we.x, &we.y)
            })
            .sum()
    }

    /// From the fluid particles (and their periodic images) only, for every wall model the
    /// same way: the walls' own velocities differ by model (Adami's dummy velocity
    /// 2v_w − ṽ, Morris' prescribed v_w, the Lennard-Jones row), and none is the flow.
    ///
    /// First-order moving least squares: at point p, u ≈ a + g·(x − p) fitted with weights
    /// V_b W(|x_b − p|), and a is the value. It reproduces linear fields exactly, next to a
    /// wall too, where a Shepard average (zeroth order) is one-sided: measured on the cavity
    /// at nx = 20, Shepard put Ghia's near-lid points 5 % of U low. Where the fit is singular
    /// (fewer than three non-collinear neighbours) the Shepard average is used.
    fn sample_velocity(&self, fluid: &Fluid, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        use nalgebra::{Matrix3, Vector3};
        let k = self.kernel;
        let h = self.params.h;
        points
            .par_iter()
            .map(|&[px, py]| {
                let mut m = Matrix3::<f64>::zeros();
                let (mut bu, mut bv) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros());
                for slot in self.lists.grid.block_ranges(px, py).into_iter().flatten() {
                    let (x, y, s) = self.fluid_at(fluid, self.lists.grid.order()[slot] as usize);
                    let r2 = (px - x).powi(2) + (py - y).powi(2);
                    if r2 < k.support2 {
                        let wv = fluid.mass / fluid.rho[s] * k.w(r2.sqrt());
                        // Offsets in units of h keep the matrix well scaled.
                        let d = Vector3::new(1.0, (x - px) / h, (y - py) / h);
                        m += wv * d * d.transpose();
                        bu += wv * fluid.u[s] * d;
                        bv += wv * fluid.v[s] * d;
                    }
                }
                if m[(0, 0)] <= 0.0 {
                    return [f64::NAN, f64::NAN];
                }
                // A fit needs the moments to span two directions around p.
                let well_posed = m.determinant() > 1e-6 * m[(0, 0)].powi(3);
                match m.try_inverse().filter(|_| well_posed) {
                    Some(inv) => [(inv * bu)[0], (inv * bv)[0]],
                    None => [bu[0] / m[(0, 0)], bv[0] / m[(0, 0)]],
                }
            })
            .collect()
    }

    fn diagnostics(&self, fluid: &Fluid, dx: f64) -> Diagnostics {
        let k = self.kernel;
        let (l, w) = (&self.lists, &self.walls);
        let per: Vec<(f64, f64)> = (0..l.n)
            .into_par_iter()
            .map(|a| {
                let (xa, ya) = (fluid.x[a], fluid.y[a]);
                let mut nn2 = f64::INFINITY;
                let mut sum = fluid.mass / fluid.rho[a] * k.w(0.0);
                for slot in l.grid.block_ranges(xa, ya).into_iter().flatten() {
                    let b = l.grid.order()[slot] as usize;
                    if b == a {
                        continue;
                    }
                    let (x, y, s) = self.fluid_at(fluid, b);
                    let r2 = (xa - x).powi(2) + (ya - y).powi(2);
                    nn2 = nn2.min(r2);
                    if r2 < k.support2 {
                        sum += fluid.mass / fluid.rho[s] * k.w(r2.sqrt());
                    }
                }
                for slot in self.wgrid.block_ranges(xa, ya).into_iter().flatten() {
                    let b = self.wgrid.order()[slot] as usize;
                    let r2 = (xa - w.x[b]).powi(2) + (ya - w.y[b]).powi(2);
                    if r2 < k.support2 {
                        sum += w.mass / w.rho[b] * k.w(r2.sqrt());
                    }
                }
                (nn2.sqrt() / dx, (sum - 1.0).abs())
            })
            .collect();
        let nn: Vec<f64> = per.iter().map(|p| p.0).filter(|d| d.is_finite()).collect();
        Diagnostics {
            min_pair: nn.iter().copied().fold(f64::INFINITY, f64::min),
            mean_nn: nn.iter().sum::<f64>() / nn.len().max(1) as f64,
            close: nn.iter().filter(|&&d| d < 0.7).count() as f64 / l.n.max(1) as f64,
            kernel_sum: per.iter().map(|p| p.1).fold(0.0, f64::max),
        }
    }

    fn walls(&self) -> &Walls {
        &self.walls
    }

    fn rebuilds(&self) -> u64 {
        self.lists.rebuilds
    }

    fn lanes(&self) -> u64 {
        let l = &self.lists;
        (l.half.idx.len() + l.images.idx.len() + l.walls.idx.len()) as u64
    }

    fn viscous(
        &mut self,
        fluid: &mut Fluid,
        solve: Option<viscous::SolveRequest>,
    ) -> Result<viscous::SolveInfo, viscous::NoConvergence> {
        if self.lists.stale(&fluid.x, &fluid.y, self.reach.skin) {
            self.rebuild(fluid);
        }
        let we = &self.wext;
        // Morris 1997: v_ab = β (v_a − v_w), β from a's distance to the wall line.
        let beta = |xa: f64, ya: f64, k: usize| {
            let da = (xa - we.cx[k]) * we.nx[k] + (ya - we.cy[k]) * we.ny[k];
            crate::scheme::wall::morris1997::beta(da, we.depth[k])
        };
        let one = |_: f64, _: f64, _: usize| 1.0;
        let coupling = match self.wall {
            WallModel::Adami => viscous::WallCoupling::Adami,
            WallModel::MorrisGhost => viscous::WallCoupling::Fixed(&beta),
            WallModel::LennardJones(_) => viscous::WallCoupling::Fixed(&one),
        };
        let op = &mut self.viscous;
        let (l, w) = (&self.lists, &self.walls);
        let (k, nu, eta2) = (&self.kernel, self.params.nu, self.params.eta2);
        op.assemble::<K, V>(
            l,
            fluid,
            w,
            self.n_real_walls,
            &self.wall_src,
            &coupling,
            k,
            nu,
            eta2,
        );
        let info = match solve {
            Some(r) => op.solve(fluid, r)?,
            None => Default::default(),
        };
        op.evaluate(fluid);
        Ok(info)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{CubicSpline, QuinticSpline};
    use crate::problem::geometry::BoxGeometry;
    use crate::scheme::density::{Continuity, Summation};
    use crate::scheme::viscosity::Morris;

    fn params(h: f64, hi: [f64; 2], periodic: [bool; 2], skin: f64) -> Params {
        Params {
            h,
            rho0: 1000.0,
            c2: 1.0,
            nu: 1e-3,
            eta2: 0.01 * h * h,
            eos: Eos::Linear { background: 0.0 },
            delta_sph: 0.1,
            background_pressure: 0.0,
            gravity: [0.0, 0.0],
            lo: [0.0, 0.0],
            hi,
            periodic,
            skin,
            implicit_viscosity: false,
        }
    }

    fn ready(f: &mut Fluid) {
        f.rate = vec![[0.0; 5]; f.len()];
        f.p = vec![0.0; f.len()];
    }

    /// Pairs found through the lists equal a brute-force count on a jittered cloud with
    /// walls, right after a rebuild and after moving every particle by up to skin/2.
    #[test]
    fn lists_find_every_pair_within_the_support() {
        let g = BoxGeometry {
            nx: 14,
            ny: 11,
            dx: 0.1,
            walls: [Some([0.0, 0.0]); 4],
            periodic: [false, false],
        };
        let walls = g.walls_from(g.wall_lattice(3), 1000.0, 0.0, false);
        let h = 0.13;
        let skin = 0.3 * h;
        let (wx, wy) = (walls.x.clone(), walls.y.clone());
        let mut pl = PairLoop::<CubicSpline, Continuity, Morris>::new(
            params(h, g.hi(), [false, false], skin),
            walls,
            WallModel::Adami,
        );
        let mut f = g.fluid(1000.0);
        let mut s = 11u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..f.len() {
            f.x[i] += 0.4 * g.dx * r();
            f.y[i] += 0.4 * g.dx * r();
        }
        ready(&mut f);
        let brute = |f: &Fluid| {
            let s2 = (2.0 * h) * (2.0 * h);
            let within = |x: f64, y: f64, bx: f64, by: f64| {
                let r2 = (x - bx).powi(2) + (y - by).powi(2);
                u64::from(r2 < s2 && r2 > 0.0)
            };
            (0..f.len())
                .map(|a| {
                    let ff: u64 = (0..f.len())
                        .map(|b| within(f.x[a], f.y[a], f.x[b], f.y[b]))
                        .sum();
                    let fw: u64 = (0..wx.len())
                        .map(|w| within(f.x[a], f.y[a], wx[w], wy[w]))
                        .sum();
                    ff + fw
                })
                .sum::<u64>()
        };
        assert_eq!(pl.count_pairs(&mut f), brute(&f));
        let rebuilds = pl.rebuilds();
        for i in 0..f.len() {
            // |(a, a/2)| ≤ 0.44 √1.25 skin = 0.49 skin.
            let a = 0.44 * skin * (i as f64).sin();
            f.x[i] += a;
            f.y[i] -= a * 0.5;
        }
        assert_eq!(pl.count_pairs(&mut f), brute(&f));
        assert_eq!(
            pl.rebuilds(),
            rebuilds,
            "moved less than skin/2: no rebuild"
        );
    }

    /// On a periodic lattice every particle has the same neighbours and the same summation
    /// density, to round-off, periodic in x, y or both.
    #[test]
    fn periodic_lattice_is_uniform() {
        for periodic in [[true, true], [true, false], [false, true]] {
            let g = BoxGeometry {
                nx: 12,
                ny: 10,
                dx: 0.1,
                walls: [None; 4],
                periodic,
            };
            // h = 1.02Δx keeps every lattice distance off the support edge 3h.
            let h = 1.02 * g.dx;
            let mut pl = PairLoop::<QuinticSpline, Summation, Morris>::new(
                params(h, g.hi(), periodic, 0.1 * h),
                Walls::default(),
                WallModel::Adami,
            );
            let mut f = g.fluid(1000.0);
            ready(&mut f);
            pl.rates(&mut f, 1.0);
            // Interior rows (3h from a non-periodic edge) see a full periodic neighbourhood.
            let inside = |i: usize| {
                (0..2).all(|c| {
                    let v = if c == 0 { f.x[i] } else { f.y[i] };
                    periodic[c] || (v > 3.0 * h && v < g.hi()[c] - 3.0 * h)
                })
            };
            let rho: Vec<f64> = (0..f.len())
                .filter(|&i| inside(i))
                .map(|i| f.rho[i])
                .collect();
            assert!(rho.len() >= 40);
            let (lo, hi) = rho
                .iter()
                .fold((f64::MAX, f64::MIN), |m, &r| (m.0.min(r), m.1.max(r)));
            assert!(
                (hi - lo) / lo < 1e-12,
                "{periodic:?}: density spread {lo} .. {hi}"
            );
            if periodic == [true, true] {
                assert!(
                    (rho[0] / 1000.0 - 1.0).abs() < 5e-3,
                    "lattice sum {}",
                    rho[0]
                );
                let n = pl.count_pairs(&mut f);
                assert_eq!(
                    n % f.len() as u64,
                    0,
                    "every particle the same neighbour count"
                );
                assert_eq!(n / f.len() as u64, 28, "28 lattice points within 3.06Δx");
                // At rest on a uniform lattice nothing accelerates.
                let worst = f.rate.iter().map(|r| r[0].hypot(r[1])).fold(0.0, f64::max);
                assert!(worst < 1e-9, "{worst}");
            }
        }
    }
}
