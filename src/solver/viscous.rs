//! The viscous operator as a matrix over the neighbour lists, for the implicit viscous step
//! (docs/physics.md §8, "Implicit viscosity").
//!
//! The pair loop's viscous term is linear in the velocities: for particle a,
//!   L(v)_a = Σ_b B_ab (v_a − v_b) + Σ_w B_aw (v_a − v̂_w),
//! with B the 2 × 2 block of `Viscosity::accel` (Morris: a multiple of I; Monaghan's projected
//! form: a multiple of r rᵀ), symmetric in a and b. Adami's dummy velocity
//! v̂_w = 2v_w − Σ_f s_wf v_f (s_wf = W_wf / Σ W, Adami et al. 2012 eq. 22), or its linear
//! extrapolation (1 + β_w) v_w − β_w Σ_f s_wf v_f (`adami2012::extrapolation`), is affine in
//! the fluid's, so L(v) = J v + g₀ with a constant g₀ from the prescribed wall velocities.
//! A θ-step solves (I − θΔt J) v = b with faer's matrix-free Krylov solvers: conjugate
//! gradients where J is symmetric (no dummy coupling), BiCGSTAB where the dummy velocities
//! make it not, both with a block-Jacobi preconditioner.
//!
//! The least-squares Laplacian (`scheme::least_squares`) has weights of its own per row, so
//! its J is not symmetric: its transposed entries carry their own coefficients, and BiCGSTAB
//! solves it.
//!
//! Rows are full (each pair once per side, the same bits both ways: r_ba = −r_ab exactly),
//! so the product is a gather per row, in parallel over rows, the same bits on any number of
//! threads; faer's reductions run sequentially (`Par::Seq`).

use std::ops::Range;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::matrix_free::bicgstab::{bicgstab, bicgstab_scratch, BicgParams};
use faer::matrix_free::conjugate_gradient::{
    conjugate_gradient, conjugate_gradient_scratch, CgParams,
};
use faer::matrix_free::{InitialGuessStatus, LinOp, Precond};
use faer::{MatMut, MatRef, Par};
use rayon::prelude::*;

use super::lists::Lists;
use super::PAR_MIN;
use crate::kernel::{Kernel, Scaled};
use crate::particles::{Fluid, Walls};
use crate::scheme::viscosity::Viscosity;
use crate::scheme::wall::adami2012;

/// A symmetric 2 × 2 block [[xx, xy], [xy, yy]].
type Block = [f64; 3];

#[inline(always)]
fn mul(b: &Block, u: f64, v: f64) -> (f64, f64) {
    (b[0] * u + b[1] * v, b[1] * u + b[2] * v)
}

#[inline(always)]
fn add(a: &mut Block, b: &Block) {
    (a[0] += b[0], a[1] += b[1], a[2] += b[2]);
}

/// One θ-step's request: solve (I − s J) v = b, s = θΔt, to ‖r‖ ≤ tolerance ‖b‖.
#[derive(Clone, Copy, Debug)]
pub struct SolveRequest {
    pub s: f64,
    pub tolerance: f64,
    pub max_iterations: usize,
}

/// A finished solve.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolveInfo {
    pub iterations: usize,
    pub residual: f64,
}

/// A solve that stopped at its iteration cap above its tolerance.
#[derive(Clone, Copy, Debug)]
pub struct NoConvergence {
    pub iterations: usize,
    pub residual: f64,
}

/// How the walls enter the operator.
pub enum WallCoupling<'a> {
    /// v̂_w = the wall's own velocity (Lennard-Jones rows), scaled per pair by β (Morris'
    /// fictitious particles: v_ab = β (v_a − v_w)).
    Fixed(&'a (dyn Fn(f64, f64, usize) -> f64 + Sync)),
    /// Adami's dummy velocity, from the fluid around each wall particle.
    Adami,
}

/// Pair coefficients as three arrays: B = [[xx, xy], [xy, yy]]. An isotropic operator
/// (Morris: B = k I) keeps `xx` only, a third of the memory the products stream through.
#[derive(Default)]
struct Coefs {
    iso: bool,
    xx: Vec<f64>,
    xy: Vec<f64>,
    yy: Vec<f64>,
}

impl Coefs {
    #[inline(always)]
    fn get(&self, j: usize) -> Block {
        match self.iso {
            true => [self.xx[j], 0.0, self.xx[j]],
            false => [self.xx[j], self.xy[j], self.yy[j]],
        }
    }

    fn resize(&mut self, len: usize, iso: bool) {
        self.iso = iso;
        self.xx.resize(len, 0.0);
        let other = if iso { 0 } else { len };
        (self.xy.resize(other, 0.0), self.yy.resize(other, 0.0));
    }

    /// The arrays in pieces of `per` rows (`by_rows`), zipped; an unused array gives
    /// empty pieces.
    fn by_rows(&mut self, start: &[usize], per: usize) -> Vec<(Range<usize>, [&mut [f64]; 3])> {
        fn part<'a>(v: &'a mut [f64], start: &[usize], per: usize) -> Vec<&'a mut [f64]> {
            let count = (start.len() - 1).div_ceil(per.max(1));
            match v.is_empty() {
                true => (0..count).map(|_| &mut [][..]).collect(),
                false => by_rows(v, start, per).into_iter().map(|p| p.1).collect(),
            }
        }
        let (xy, yy) = (
            part(&mut self.xy, start, per),
            part(&mut self.yy, start, per),
        );
        let xx = by_rows(&mut self.xx, start, per);
        xx.into_iter()
            .zip(xy.into_iter().zip(yy))
            .map(|((rows, a), (b, c))| (rows, [a, b, c]))
            .collect()
    }
}

/// The block of a pair at offset r with c = m ν (1/ρ_a + 1/ρ_b): its columns are the
/// accelerations `Viscosity::accel` gives unit velocity differences along x and along y.
#[inline(always)]
fn pair_block<K: Kernel, V: Viscosity>(
    k: &Scaled<K>,
    eta2: f64,
    c: f64,
    rx: f64,
    ry: f64,
) -> Block {
    let r2 = rx * rx + ry * ry;
    if !(r2 < k.support2 && r2 > 0.0) {
        return [0.0; 3];
    }
    let fr = k.f(r2.sqrt());
    let (fvis, d) = (fr * r2 / (r2 + eta2), fr / (r2 + eta2));
    let (xx, yx) = V::accel(c, 1.0, 0.0, rx, ry, fvis, d);
    let (_, yy) = V::accel(c, 0.0, 1.0, rx, ry, fvis, d);
    [xx, yx, yy]
}

/// Sets entry j of every row a of `coefs` (rows by `start`) to `each(a, j)`, in parallel
/// over pieces of rows.
fn fill_rows(coefs: &mut Coefs, start: &[usize], each: impl Fn(usize, usize) -> Block + Sync) {
    let pieces = coefs.by_rows(start, PAR_MIN);
    pieces.into_par_iter().for_each(|(rows, mut out)| {
        let base = start[rows.start];
        for a in rows {
            for j in start[a]..start[a + 1] {
                put(&mut out, j - base, each(a, j));
            }
        }
    });
}

/// Writes block `b` at index `j` of a row piece (see [`Coefs::by_rows`]).
#[inline(always)]
fn put(piece: &mut [&mut [f64]; 3], j: usize, b: Block) {
    piece[0][j] = b[0];
    if !piece[1].is_empty() {
        (piece[1][j], piece[2][j]) = (b[1], b[2]);
    }
}

/// The operator at one state: the rows' pattern (kept from one rebuild of the lists to the
/// next) and its coefficients (recomputed at every state).
#[derive(Default)]
pub struct ViscousOp {
    /// The list rebuild the pattern belongs to (0: none yet).
    pattern_of: u64,
    n: usize,
    /// Each row's own pairs, as the lists give them (its half row, then its images): ext
    /// index (position) and real index (velocity) of the neighbour, and B.
    start: Vec<usize>,
    ext: Vec<u32>,
    col: Vec<u32>,
    coef: Coefs,
    /// Each row's pairs listed by earlier rows (the transposed half rows): the entry in
    /// those rows, and the neighbour.
    rstart: Vec<usize>,
    rpair: Vec<u32>,
    rcol: Vec<u32>,
    /// The transposed entries' own coefficients, where rows have weights of their own
    /// (else the pair's `coef`).
    tcoef: Option<Vec<f64>>,
    /// Wall rows: wall index of each neighbour, and B.
    wstart: Vec<usize>,
    wcol: Vec<u32>,
    wcoef: Coefs,
    /// Σ_b B_ab + Σ_w B_aw, and g₀.
    diag: Vec<Block>,
    g0: Vec<[f64; 2]>,
    /// Adami coupling: Shepard weights of each real wall particle over the fluid (ext and
    /// real indices), the source of every wall particle (itself, or an image's), and
    /// whether the walls are coupled at all.
    sstart: Vec<usize>,
    sext: Vec<u32>,
    scol: Vec<u32>,
    sw: Vec<f64>,
    /// β_w of each real wall particle with the linear dummy velocity (empty: the mirror).
    beta: Vec<f64>,
    wall_src: Vec<u32>,
    coupled: bool,
}

/// Splits `data`, indexed by rows through `start`, into pieces of `per` rows.
fn by_rows<'a, T>(
    mut data: &'a mut [T],
    start: &[usize],
    per: usize,
) -> Vec<(Range<usize>, &'a mut [T])> {
    let rows = start.len() - 1;
    let mut out = Vec::with_capacity(rows.div_ceil(per));
    for lo in (0..rows).step_by(per.max(1)) {
        let hi = (lo + per).min(rows);
        let (head, tail) = data.split_at_mut(start[hi] - start[lo]);
        out.push((lo..hi, head));
        data = tail;
    }
    out
}

impl ViscousOp {
    /// The rows' pattern from the lists (padding dropped): per fluid particle its own
    /// pairs and the transpose of the half rows; per real wall particle its fluid.
    fn pattern(&mut self, l: &Lists, n_walls: usize, n_real_walls: usize, wall_src: &[u32]) {
        let n = l.n;
        let (sentinel, wsentinel) = ((n + l.image_src.len()) as u32, n_walls as u32);
        let real = |b: u32| match (b as usize).checked_sub(n) {
            None => b,
            Some(k) => l.image_src[k],
        };
        (self.start.clear(), self.ext.clear());
        self.start.push(0);
        let mut rcount = vec![0usize; n + 1];
        for a in 0..n {
            let half = self.ext.len();
            self.ext
                .extend(l.half.row(a).iter().filter(|&&b| b != sentinel));
            self.ext[half..]
                .iter()
                .for_each(|&b| rcount[b as usize + 1] += 1);
            self.ext
                .extend(l.images.row(a).iter().filter(|&&b| b != sentinel));
            self.start.push(self.ext.len());
        }
        self.col = self.ext.iter().map(|&b| real(b)).collect();
        for a in 0..n {
            rcount[a + 1] += rcount[a];
        }
        let (mut fill, total) = (rcount.clone(), rcount[n]);
        (self.rpair.resize(total, 0), self.rcol.resize(total, 0));
        for a in 0..n {
            for j in self.start[a]..self.start[a + 1] {
                let b = self.ext[j] as usize;
                if b < n {
                    (self.rpair[fill[b]], self.rcol[fill[b]]) = (j as u32, a as u32);
                    fill[b] += 1;
                }
            }
        }
        self.rstart = rcount;
        (self.wstart.clear(), self.wcol.clear());
        self.wstart.push(0);
        for a in 0..n {
            let row = l.walls.row(a).iter().filter(|&&w| w != wsentinel);
            self.wcol.extend(row);
            self.wstart.push(self.wcol.len());
        }
        (self.sstart.clear(), self.sext.clear());
        self.sstart.push(0);
        for iw in 0..n_real_walls {
            let row = l.wall_fluid.row(iw).iter().filter(|&&b| b != sentinel);
            self.sext.extend(row);
            self.sstart.push(self.sext.len());
        }
        self.scol = self.sext.iter().map(|&b| real(b)).collect();
        self.wall_src = (0..n_real_walls as u32)
            .chain(wall_src.iter().copied())
            .collect();
        (self.n, self.pattern_of) = (n, l.rebuilds);
        self.sw.resize(self.sext.len(), 0.0);
    }

    /// The coefficients at the current state (positions, densities, wall state) of the
    /// fluid `f` and the walls `w`, whose lists `l` are current.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble<K: Kernel, V: Viscosity>(
        &mut self,
        l: &Lists,
        f: &Fluid,
        w: &Walls,
        n_real_walls: usize,
        wall_src: &[u32],
        coupling: &WallCoupling,
        k: &Scaled<K>,
        nu: f64,
        eta2: f64,
    ) {
        if self.pattern_of != l.rebuilds || self.n != l.n {
            self.pattern(l, w.len(), n_real_walls, wall_src);
        }
        let n = self.n;
        let pos = |b: usize| match b.checked_sub(n) {
            None => (f.x[b], f.y[b]),
            Some(i) => {
                let (s, sh) = (l.image_src[i] as usize, l.image_shift[i]);
                (f.x[s] + sh[0], f.y[s] + sh[1])
            }
        };
        let block = |c: f64, rx: f64, ry: f64| pair_block::<K, V>(k, eta2, c, rx, ry);
        let mn: Vec<f64> = f.rho.iter().map(|&r| f.mass * nu / r).collect();
        let mw = |iw: usize| w.mass * nu / w.rho[iw];
        let iso = !V::PROJECTED;
        self.coef.resize(self.ext.len(), iso);
        self.wcoef.resize(self.wcol.len(), iso);
        let scale = |xa: f64, ya: f64, iw: usize| match coupling {
            WallCoupling::Fixed(beta) => beta(xa, ya, iw),
            WallCoupling::Adami => 1.0,
        };
        if V::ROW_WEIGHTS {
            self.least_squares(f, w, &pos, k, nu, &|a, iw| scale(f.x[a], f.y[a], iw), eta2);
        } else {
            self.tcoef = None;
            let (ext, col, wcol) = (&self.ext, &self.col, &self.wcol);
            fill_rows(&mut self.coef, &self.start, |a, j| {
                let (xb, yb) = pos(ext[j] as usize);
                block(mn[a] + mn[col[j] as usize], f.x[a] - xb, f.y[a] - yb)
            });
            fill_rows(&mut self.wcoef, &self.wstart, |a, j| {
                let (iw, xa, ya) = (wcol[j] as usize, f.x[a], f.y[a]);
                let b = block(mn[a] + mw(iw), xa - w.x[iw], ya - w.y[iw]);
                b.map(|e| e * scale(xa, ya, iw))
            });
        }
        self.coupled = matches!(coupling, WallCoupling::Adami);
        if self.coupled {
            self.shepard(&pos, w, k);
        }
        self.diagonal_and_constant(w);
    }

    /// Row coefficients of ν∇² by `scheme::least_squares` over each row's fluid and wall
    /// neighbours (weights ω = V W): B = −ν w on every entry, the transposed ones included.
    /// A row whose support is near-singular keeps Morris' pair form.
    #[allow(clippy::too_many_arguments)]
    fn least_squares<K: Kernel>(
        &mut self,
        f: &Fluid,
        w: &Walls,
        pos: &(dyn Fn(usize) -> (f64, f64) + Sync),
        k: &Scaled<K>,
        nu: f64,
        scale: &(dyn Fn(usize, usize) -> f64 + Sync),
        eta2: f64,
    ) {
        let vol = |b: usize| f.mass / f.rho[b];
        let morris = |a: usize, vb: f64, rx: f64, ry: f64| {
            let c = f.mass * nu / f.rho[a] + vb * nu;
            pair_block::<K, crate::scheme::viscosity::Morris>(k, eta2, c, rx, ry)[0]
        };
        let mut earlier = self.tcoef.take().unwrap_or_default();
        earlier.resize(self.rpair.len(), 0.0);
        let (start, rstart, wstart) = (&self.start, &self.rstart, &self.wstart);
        let (ext, col, rcol, wcol) = (&self.ext, &self.col, &self.rcol, &self.wcol);
        let pieces: Vec<_> = by_rows(&mut self.coef.xx, start, PAR_MIN)
            .into_iter()
            .zip(by_rows(&mut earlier, rstart, PAR_MIN))
            .zip(by_rows(&mut self.wcoef.xx, wstart, PAR_MIN))
            .collect();
        pieces
            .into_par_iter()
            .for_each(|(((rows, own), (_, earl)), (_, wall))| {
                let (o0, e0, w0) = (start[rows.start], rstart[rows.start], wstart[rows.start]);
                let (mut r, mut vb, mut omega, mut b) =
                    (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                for a in rows {
                    let (xa, ya) = (f.x[a], f.y[a]);
                    (r.clear(), vb.clear());
                    for j in start[a]..start[a + 1] {
                        let (x, y) = pos(ext[j] as usize);
                        (r.push((x - xa, y - ya)), vb.push(vol(col[j] as usize)));
                    }
                    for &q in &rcol[rstart[a]..rstart[a + 1]] {
                        let q = q as usize;
                        (r.push((f.x[q] - xa, f.y[q] - ya)), vb.push(vol(q)));
                    }
                    for &iw in &wcol[wstart[a]..wstart[a + 1]] {
                        let iw = iw as usize;
                        (
                            r.push((w.x[iw] - xa, w.y[iw] - ya)),
                            vb.push(w.mass / w.rho[iw]),
                        );
                    }
                    omega.clear();
                    omega.extend(r.iter().zip(&vb).map(|(&(x, y), v)| v * k.w(x.hypot(y))));
                    b.resize(r.len(), 0.0);
                    if crate::scheme::least_squares::weights(&r, &omega, k.h, &mut b) {
                        b.iter_mut().for_each(|x| *x *= -nu);
                    } else {
                        for (o, (&(x, y), &v)) in b.iter_mut().zip(r.iter().zip(&vb)) {
                            *o = morris(a, v, -x, -y);
                        }
                    }
                    let (no, ne) = (start[a + 1] - start[a], rstart[a + 1] - rstart[a]);
                    own[start[a] - o0..start[a + 1] - o0].copy_from_slice(&b[..no]);
                    earl[rstart[a] - e0..rstart[a + 1] - e0].copy_from_slice(&b[no..no + ne]);
                    for (k, j) in (wstart[a]..wstart[a + 1]).enumerate() {
                        wall[j - w0] = b[no + ne + k] * scale(a, wcol[j] as usize);
                    }
                }
            });
        self.tcoef = Some(earlier);
    }

    /// Adami's Shepard weights s_wf = W_wf / Σ W per real wall particle (all zero where no
    /// fluid reaches it, which then keeps its prescribed velocity: `adami2012::dummy_state`),
    /// scaled by β_w where the walls carry planes (the linear velocity), with β_w in `beta`.
    fn shepard<K: Kernel>(
        &mut self,
        pos: &(dyn Fn(usize) -> (f64, f64) + Sync),
        w: &Walls,
        k: &Scaled<K>,
    ) {
        let w0 = k.w(0.0);
        let (sstart, sext) = (&self.sstart, &self.sext);
        let beta: Vec<f64> = by_rows(&mut self.sw, sstart, 64)
            .into_par_iter()
            .flat_map_iter(|(rows, out)| {
                let base = sstart[rows.start];
                let mut beta = Vec::with_capacity(rows.len());
                for iw in rows {
                    let (lo, hi) = (sstart[iw] - base, sstart[iw + 1] - base);
                    let mut offset = [0.0; 2];
                    for (o, &b) in out[lo..hi].iter_mut().zip(&sext[lo + base..hi + base]) {
                        let (x, y) = pos(b as usize);
                        let (rx, ry) = (w.x[iw] - x, w.y[iw] - y);
                        let r2 = rx * rx + ry * ry;
                        *o = if r2 < k.support2 { k.w(r2.sqrt()) } else { 0.0 };
                        (offset[0] += *o * rx, offset[1] += *o * ry);
                    }
                    let sum: f64 = out[lo..hi].iter().sum();
                    let inv = if sum > 1e-12 * w0 { 1.0 / sum } else { 0.0 };
                    let mean = offset.map(|o| o * inv);
                    let b = w.plane.get(iw).and_then(|&p| match inv > 0.0 {
                        true => adami2012::extrapolation(mean, p, k.h),
                        false => None,
                    });
                    let scale = b.map_or(inv, |b| b * inv);
                    out[lo..hi].iter_mut().for_each(|s| *s *= scale);
                    beta.push(b.unwrap_or(1.0));
                }
                beta
            })
            .collect();
        self.beta = if w.plane.is_empty() { Vec::new() } else { beta };
    }

    /// Σ_b B_ab + Σ_w B_aw per row, and g₀_a = −Σ_w B_aw v̂⁰_w.
    fn diagonal_and_constant(&mut self, w: &Walls) {
        let n = self.n;
        let reached: Vec<bool> = (0..self.sstart.len() - 1)
            .map(|iw| {
                self.sw[self.sstart[iw]..self.sstart[iw + 1]]
                    .iter()
                    .any(|&s| s > 0.0)
            })
            .collect();
        // v̂⁰_w: (1 + β_w) v_w for a coupled dummy particle that fluid reaches (β = 1: the
        // mirror), else v_w.
        let coupled = self.coupled;
        let constant = |iw: usize| {
            let src = self.wall_src[iw] as usize;
            let k = match (coupled && reached[src], self.beta.get(src)) {
                (true, Some(b)) => (1.0 + b) * w.factor,
                (true, None) => 2.0 * w.factor,
                (false, _) => w.factor,
            };
            [k * w.up[iw], k * w.vp[iw]]
        };
        let (start, coef, wstart, wcol, wcoef) = (
            &self.start,
            &self.coef,
            &self.wstart,
            &self.wcol,
            &self.wcoef,
        );
        let (rstart, rpair) = (&self.rstart, &self.rpair);
        let rows: Vec<(Block, [f64; 2])> = (0..n)
            .into_par_iter()
            .with_min_len(PAR_MIN)
            .map(|a| {
                let mut d = [0.0; 3];
                (start[a]..start[a + 1]).for_each(|j| add(&mut d, &coef.get(j)));
                for r in rstart[a]..rstart[a + 1] {
                    add(&mut d, &self.transposed(r, rpair));
                }
                let mut g = [0.0; 2];
                for j in wstart[a]..wstart[a + 1] {
                    let b = wcoef.get(j);
                    add(&mut d, &b);
                    let v = constant(wcol[j] as usize);
                    let (gx, gy) = mul(&b, v[0], v[1]);
                    (g[0] -= gx, g[1] -= gy);
                }
                (d, g)
            })
            .collect();
        (self.diag, self.g0) = rows.into_iter().unzip();
    }

    /// The block of transposed entry r (its row's own coefficient, or the pair's).
    #[inline(always)]
    fn transposed(&self, r: usize, rpair: &[u32]) -> Block {
        match &self.tcoef {
            Some(t) => [t[r], 0.0, t[r]],
            None => self.coef.get(rpair[r] as usize),
        }
    }

    /// out = J x, for x and out laid out as [u₀ … u_{n−1}, v₀ … v_{n−1}].
    pub fn apply(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        let (xu, xv) = x.split_at(n);
        // Σ_f s_wf v_f for every wall particle (zero where the walls are not coupled).
        let t: Vec<[f64; 2]> = if self.coupled {
            let real: Vec<[f64; 2]> = (0..self.sstart.len() - 1)
                .into_par_iter()
                .with_min_len(64)
                .map(|iw| {
                    let (mut su, mut sv) = (0.0, 0.0);
                    for j in self.sstart[iw]..self.sstart[iw + 1] {
                        let b = self.scol[j] as usize;
                        (su += self.sw[j] * xu[b], sv += self.sw[j] * xv[b]);
                    }
                    [su, sv]
                })
                .collect();
            self.wall_src.iter().map(|&s| real[s as usize]).collect()
        } else {
            Vec::new()
        };
        let (ou, ov) = out.split_at_mut(n);
        let c = &self.coef;
        let row = |a: usize| {
            let (mut su, mut sv) = mul(&self.diag[a], xu[a], xv[a]);
            let (own, earlier) = (
                self.start[a]..self.start[a + 1],
                self.rstart[a]..self.rstart[a + 1],
            );
            if c.iso {
                let (mut pu, mut pv) = (0.0, 0.0);
                for j in own {
                    let (k, b) = (c.xx[j], self.col[j] as usize);
                    (pu += k * xu[b], pv += k * xv[b]);
                }
                for r in earlier {
                    let (k, b) = (self.transposed(r, &self.rpair)[0], self.rcol[r] as usize);
                    (pu += k * xu[b], pv += k * xv[b]);
                }
                (su -= pu, sv -= pv);
            } else {
                let pairs = own.map(|j| (c.get(j), self.col[j]));
                let earlier = earlier.map(|r| (self.transposed(r, &self.rpair), self.rcol[r]));
                for (k, b) in pairs.chain(earlier) {
                    let (pu, pv) = mul(&k, xu[b as usize], xv[b as usize]);
                    (su -= pu, sv -= pv);
                }
            }
            if self.coupled {
                for j in self.wstart[a]..self.wstart[a + 1] {
                    let tw = t[self.wcol[j] as usize];
                    let (pu, pv) = mul(&self.wcoef.get(j), tw[0], tw[1]);
                    (su += pu, sv += pv);
                }
            }
            (su, sv)
        };
        ou.par_chunks_mut(PAR_MIN)
            .zip(ov.par_chunks_mut(PAR_MIN))
            .enumerate()
            .for_each(|(c, (cu, cv))| {
                for k in 0..cu.len() {
                    (cu[k], cv[k]) = row(c * PAR_MIN + k);
                }
            });
    }

    /// L(v) = J v + g₀ of the fluid's velocities, into `f.visc_u`, `f.visc_v`.
    pub fn evaluate(&self, f: &mut Fluid) {
        let n = self.n;
        let x: Vec<f64> = f.u.iter().chain(&f.v).copied().collect();
        let mut jx = vec![0.0; 2 * n];
        self.apply(&x, &mut jx);
        f.visc_u = (0..n).map(|a| jx[a] + self.g0[a][0]).collect();
        f.visc_v = (0..n).map(|a| jx[n + a] + self.g0[a][1]).collect();
    }

    /// Solves (I − s J) v = (u, v) + s g₀ in place, from the guess (u, v) + s L vⁿ with
    /// L vⁿ the fluid's `visc_u`, `visc_v` (the explicit step, where the executor built the
    /// right-hand side v_E − s L vⁿ).
    pub fn solve(&self, f: &mut Fluid, req: SolveRequest) -> Result<SolveInfo, NoConvergence> {
        let n = self.n;
        let s = req.s;
        let b: Vec<f64> = (0..2 * n)
            .map(|i| match i < n {
                true => f.u[i] + s * self.g0[i][0],
                false => f.v[i - n] + s * self.g0[i - n][1],
            })
            .collect();
        // The guess v_E = b + s L vⁿ − s g₀, the explicit step, is within O(Δt²) of v^{n+1}.
        let (vu, vv) = (&f.visc_u, &f.visc_v);
        let mut x: Vec<f64> = (0..2 * n)
            .map(|i| match i < n {
                true => f.u[i] + s * vu.get(i).copied().unwrap_or(0.0),
                false => f.v[i - n] + s * vv.get(i - n).copied().unwrap_or(0.0),
            })
            .collect();
        let system = System { op: self, s };
        let jacobi = Jacobi::new(&self.diag, s);
        let (rhs, out) = (
            MatRef::from_column_major_slice(&b, 2 * n, 1),
            MatMut::from_column_major_slice_mut(&mut x, 2 * n, 1),
        );
        let (tol, cap) = (req.tolerance, req.max_iterations);
        let result = if self.coupled || self.tcoef.is_some() {
            let params = BicgParams {
                initial_guess: InitialGuessStatus::MaybeNonZero,
                abs_tolerance: 0.0,
                rel_tolerance: tol,
                max_iters: cap,
                ..Default::default()
            };
            let ident = faer::matrix_free::IdentityPrecond { dim: 2 * n };
            let req = bicgstab_scratch(&jacobi, ident, &system, 1, Par::Seq);
            let mut mem = MemBuffer::new(req);
            let stack = MemStack::new(&mut mem);
            bicgstab(
                out,
                &jacobi,
                ident,
                &system,
                rhs,
                params,
                |_| {},
                Par::Seq,
                stack,
            )
            .map(|i| (i.iter_count, i.rel_residual))
            .map_err(
                |faer::matrix_free::bicgstab::BicgError::NoConvergence { rel_residual, .. }| {
                    rel_residual
                },
            )
        } else {
            let params = CgParams {
                initial_guess: InitialGuessStatus::MaybeNonZero,
                abs_tolerance: 0.0,
                rel_tolerance: tol,
                max_iters: cap,
                ..Default::default()
            };
            let req = conjugate_gradient_scratch(&jacobi, &system, 1, Par::Seq);
            let mut mem = MemBuffer::new(req);
            let stack = MemStack::new(&mut mem);
            conjugate_gradient(out, &jacobi, &system, rhs, params, |_| {}, Par::Seq, stack)
                .map(|i| (i.iter_count, i.rel_residual))
                .map_err(|e| match e {
                    faer::matrix_free::conjugate_gradient::CgError::NoConvergence {
                        rel_residual,
                        ..
                    } => rel_residual,
                    _ => f64::NAN,
                })
        };
        match result {
            Ok((iterations, residual)) => {
                (f.u, f.v) = (x[..n].to_vec(), x[n..].to_vec());
                Ok(SolveInfo {
                    iterations,
                    residual,
                })
            }
            Err(residual) => Err(NoConvergence {
                iterations: cap,
                residual,
            }),
        }
    }
}

/// I − s J as a faer operator.
#[derive(Debug)]
struct System<'a> {
    op: &'a ViscousOp,
    s: f64,
}

impl std::fmt::Debug for ViscousOp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ViscousOp({} rows, {} entries)", self.n, self.col.len())
    }
}

/// The column of a one-column faer matrix as a slice.
fn column<'a>(m: MatRef<'a, f64>) -> &'a [f64] {
    m.col(0)
        .try_as_col_major()
        .expect("the solvers pass contiguous columns")
        .as_slice()
}

impl LinOp<f64> for System<'_> {
    fn apply_scratch(&self, _: usize, _: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        2 * self.op.n
    }
    fn ncols(&self) -> usize {
        2 * self.op.n
    }
    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _: Par, _: &mut MemStack) {
        let x = column(rhs);
        let o = out
            .col_mut(0)
            .try_as_col_major_mut()
            .expect("the solvers pass contiguous columns")
            .as_slice_mut();
        self.op.apply(x, o);
        o.iter_mut().zip(x).for_each(|(o, &x)| *o = x - self.s * *o);
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, st: &mut MemStack) {
        self.apply(out, rhs, par, st)
    }
}

/// The inverse of the diagonal blocks of I − s J.
#[derive(Debug)]
struct Jacobi {
    inv: Vec<Block>,
}

impl Jacobi {
    fn new(diag: &[Block], s: f64) -> Self {
        let inv = diag
            .iter()
            .map(|d| {
                let (a, b, c) = (1.0 - s * d[0], -s * d[1], 1.0 - s * d[2]);
                let det = a * c - b * b;
                [c / det, -b / det, a / det]
            })
            .collect();
        Jacobi { inv }
    }
}

impl LinOp<f64> for Jacobi {
    fn apply_scratch(&self, _: usize, _: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        2 * self.inv.len()
    }
    fn ncols(&self) -> usize {
        2 * self.inv.len()
    }
    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _: Par, _: &mut MemStack) {
        let n = self.inv.len();
        let x = column(rhs);
        let o = out
            .col_mut(0)
            .try_as_col_major_mut()
            .expect("the solvers pass contiguous columns")
            .as_slice_mut();
        for a in 0..n {
            let (u, v) = mul(&self.inv[a], x[a], x[n + a]);
            (o[a], o[n + a]) = (u, v);
        }
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, st: &mut MemStack) {
        self.apply(out, rhs, par, st)
    }
}

impl Precond<f64> for Jacobi {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;
    use crate::problem::geometry::BoxGeometry;
    use crate::scheme::density::Summation;
    use crate::scheme::eos::Eos;
    use crate::scheme::viscosity::{LeastSquares, MonaghanLaminar, Morris};
    use crate::scheme::wall::LennardJones;
    use crate::solver::{PairLoop, Params, Physics, WallModel};

    const RHO0: f64 = 1000.0;

    /// A 12 × 10 box with a moving lid (or periodic in x, with a lid), the fluid jittered
    /// by up to 15 % of Δx and moving with a smooth field plus noise.
    fn setup(periodic: bool) -> (BoxGeometry, Fluid) {
        let z = Some([0.0, 0.0]);
        let g = BoxGeometry {
            nx: 12,
            ny: 10,
            dx: 0.1,
            walls: match periodic {
                false => [z, z, Some([1.0, 0.0]), z],
                true => [None, z, Some([1.0, 0.0]), None],
            },
            periodic: [periodic, false],
        };
        let mut f = g.fluid(RHO0);
        let mut s = 7u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..f.len() {
            f.x[i] += 0.3 * g.dx * r();
            f.y[i] += 0.3 * g.dx * r();
            f.u[i] = (3.0 * f.y[i]).sin() + 0.2 * r();
            f.v[i] = (2.0 * f.x[i]).cos() * f.y[i] + 0.2 * r();
        }
        f.rate = vec![[0.0; 5]; f.len()];
        f.p = vec![0.0; f.len()];
        (g, f)
    }

    fn params(g: &BoxGeometry, implicit: bool) -> Params {
        Params {
            h: 1.3 * g.dx,
            rho0: RHO0,
            c2: 1.0,
            nu: 1e-3,
            eta2: 0.01 * (1.3 * g.dx).powi(2),
            eos: Eos::Linear { background: 0.0 },
            delta_sph: 0.1,
            background_pressure: 0.0,
            gravity: [0.0, 0.0],
            lo: [0.0, 0.0],
            hi: g.hi(),
            periodic: g.periodic,
            skin: 0.05 * g.dx,
            implicit_viscosity: implicit,
        }
    }

    /// The wall particles and model of each kind.
    fn walls(g: &BoxGeometry, kind: usize) -> (Walls, WallModel) {
        match kind {
            0 => (
                g.walls_from(g.wall_lattice(3), RHO0, 0.0, false),
                WallModel::Adami,
            ),
            1 => (
                g.walls_from(g.wall_lattice(3), RHO0, 0.0, false),
                WallModel::MorrisGhost,
            ),
            3 => {
                let mut w = g.walls_from(g.wall_lattice(3), RHO0, 0.0, false);
                w.plane = adami2012::planes(&w.x, &w.y, [0.0, 0.0], g.hi(), g.periodic);
                (w, WallModel::Adami)
            }
            _ => (
                g.walls_with_mass(g.wall_row(0.5), RHO0, 1.0, 0.0, false),
                WallModel::LennardJones(LennardJones::new(1e-2, 0.5 * g.dx, 12, 4)),
            ),
        }
    }

    fn pair_loop<V: Viscosity>(g: &BoxGeometry, kind: usize, implicit: bool) -> Box<dyn Physics> {
        let (w, model) = walls(g, kind);
        Box::new(PairLoop::<CubicSpline, Summation, V>::new(
            params(g, implicit),
            w,
            model,
        ))
    }

    /// The operator's L(v) = J v + g₀ equals the pair loop's viscous term (its rates with ν
    /// less its rates without) to round-off, for every wall model, with periodic images,
    /// a moving lid at part of its speed, and both operators (walls 3: Adami's with the
    /// linear dummy velocity).
    fn action_equals_pair_sum<V: Viscosity>() {
        for periodic in [false, true] {
            for kind in 0..4 {
                let (g, f0) = setup(periodic);
                let (mut fe, mut fi) = (f0.clone(), f0);
                let (mut pe, mut pi) = (
                    pair_loop::<V>(&g, kind, false),
                    pair_loop::<V>(&g, kind, true),
                );
                pe.rates(&mut fe, 0.7);
                pi.rates(&mut fi, 0.7);
                pi.viscous(&mut fi, None).unwrap();
                assert_eq!(fe.id, fi.id);
                let scale = fi
                    .visc_u
                    .iter()
                    .chain(&fi.visc_v)
                    .fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(scale > 1e-3, "a viscous term to compare: {scale}");
                for a in 0..fe.len() {
                    let d = [fe.rate[a][0] - fi.rate[a][0], fe.rate[a][1] - fi.rate[a][1]];
                    let e = (d[0] - fi.visc_u[a]).abs().max((d[1] - fi.visc_v[a]).abs());
                    assert!(
                        e < 1e-11 * scale,
                        "{} periodic={periodic} walls {kind}, particle {a}: {d:?} against ({}, {})",
                        V::NAME,
                        fi.visc_u[a],
                        fi.visc_v[a]
                    );
                }
            }
        }
    }

    #[test]
    fn morris_action_equals_pair_sum() {
        action_equals_pair_sum::<Morris>();
    }

    #[test]
    fn monaghan_action_equals_pair_sum() {
        action_equals_pair_sum::<MonaghanLaminar>();
    }

    /// The least-squares rows, own and transposed entries alike, give ν∇²v exactly for a
    /// quadratic field on the jittered lattice, at every particle whose support holds fluid
    /// only.
    #[test]
    fn least_squares_rows_are_exact_for_a_quadratic_field() {
        let (g, mut f) = setup(false);
        for i in 0..f.len() {
            let (x, y) = (f.x[i], f.y[i]);
            (f.u[i], f.v[i]) = (x * x + 0.5 * y * y - x * y, 2.0 * x * y - y * y + x);
        }
        let mut pl = pair_loop::<LeastSquares>(&g, 2, true);
        pl.rates(&mut f, 1.0);
        pl.viscous(&mut f, None).unwrap();
        let (nu, reach) = (1e-3, 2.0 * 1.3 * g.dx + 0.5 * g.dx);
        let hi = g.hi();
        let inside = (0..f.len()).filter(|&a| {
            let (x, y) = (f.x[a], f.y[a]);
            x > reach && y > reach && hi[0] - x > reach && hi[1] - y > reach
        });
        let mut checked = 0;
        for a in inside {
            let (eu, ev) = (
                (f.visc_u[a] - 3.0 * nu).abs(),
                (f.visc_v[a] + 2.0 * nu).abs(),
            );
            assert!(
                eu.max(ev) < 1e-9 * nu,
                "particle {a}: ({}, {})",
                f.visc_u[a],
                f.visc_v[a]
            );
            checked += 1;
        }
        assert!(checked >= 8, "{checked} interior particles");
    }

    #[test]
    fn the_solve_reaches_its_tolerance() {
        solve_reaches_its_tolerance::<Morris>();
        solve_reaches_its_tolerance::<LeastSquares>();
    }

    /// A step of 40 explicit limits: the solve brings the true residual ‖b − (I − sJ) x‖
    /// below its tolerance ‖b‖, by CG (Morris with Lennard-Jones walls) and BiCGSTAB (Adami,
    /// or the least-squares rows, with either dummy velocity), and a solve held to one
    /// iteration at tolerance 0 reports that it did not converge.
    fn solve_reaches_its_tolerance<V: Viscosity>() {
        for kind in [0, 2, 3] {
            let (g, mut f) = setup(false);
            let mut pl = PairLoop::<CubicSpline, Summation, V>::new(
                params(&g, true),
                walls(&g, kind).0,
                walls(&g, kind).1,
            );
            pl.rates(&mut f, 1.0);
            pl.viscous(&mut f, None).unwrap();
            let s = 40.0 * 0.125 * (1.3 * g.dx).powi(2) / 1e-3;
            let n = f.len();
            let op = &pl.viscous;
            let b: Vec<f64> = (0..2 * n)
                .map(|i| match i < n {
                    true => f.u[i] + s * op.g0[i][0],
                    false => f.v[i - n] + s * op.g0[i - n][1],
                })
                .collect();
            let tolerance = 1e-10;
            let mut g2 = f.clone();
            let req = SolveRequest {
                s,
                tolerance,
                max_iterations: 500,
            };
            let info = op.solve(&mut g2, req).unwrap();
            assert!(info.iterations > 2, "{} iterations", info.iterations);
            let x: Vec<f64> = g2.u.iter().chain(&g2.v).copied().collect();
            let mut jx = vec![0.0; 2 * n];
            op.apply(&x, &mut jx);
            let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
            let r = norm(&mut (0..2 * n).map(|i| b[i] - (x[i] - s * jx[i])));
            let bn = norm(&mut b.iter().copied());
            assert!(
                r <= tolerance * bn,
                "walls {kind}: residual {} of ‖b‖",
                r / bn
            );
            let held = SolveRequest {
                s,
                tolerance: 0.0,
                max_iterations: 1,
            };
            let e = op.solve(&mut f.clone(), held).unwrap_err();
            assert!(e.iterations == 1 && e.residual > 0.0, "{e:?}");
        }
    }
}
