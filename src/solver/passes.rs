//! The three passes of a rate evaluation, four pairs per iteration in one [`F4`] vector
//! (a row's last two, and the gather-only image and wall rows, in an [`F2`]). The rate pass
//! takes its rows in blocks: the geometry of a block's pairs first ([`block_geometry`]),
//! then their terms ([`block_terms`]).
//!
//! Per pair (docs/physics.md §3–7), with r = r_ab, v = v_ab, F = (1/r) dW/dr, η² = 0.01h²:
//!   pressure      −m (P_a/ρ_a² + P_b/ρ_b²) F r
//!   viscosity     `Viscosity::accel` with m ν (1/ρ_a + 1/ρ_b), F r²/(r² + η²), F/(r² + η²)
//!   continuity    m F v·r                                        (both particles)
//!   δ-SPH         2δhc (m/ρ_b)(ρ_a − ρ_b) F r²/(r² + η²)        (a; b mirrored)
//!   TVF           −p_b m (1/ρ_a² + 1/ρ_b²) F r into â, and ½ m (1/ρ_a² + 1/ρ_b²) F
//!                 (ρ_a v_a (ṽ_a − v_a)·r + ρ_b v_b (ṽ_b − v_b)·r) into a (fluid pairs only)
//! F and F/(r² + η²) come from one division: d = σ/h⁴ · num/(den (r² + η²)) with
//! w'(q)/q = num/den, F = d (r² + η²).
//!
//! Safety of the unchecked loads: every index in a row is below the length of the array
//! it indexes (the lists are built from those arrays, and the sentinel is their last entry),
//! which `debug_check` asserts in debug builds.
//!
//! Length: the three passes share the vector helpers and the block layout above them, and
//! are read against one another (the same pair terms in scalar and vector form).

use std::ops::Range;

use rayon::prelude::*;

use super::lists::{Lists, Rows, LANES, TAIL};
use super::{Ext, PairLoop, WallExt, WallModel};
use crate::kernel::{Kernel, Scaled};
use crate::particles::Fluid;
use crate::scheme::density::DensityForm;
use crate::scheme::viscosity::Viscosity;
use crate::scheme::wall::{adami2012, morris1997};
use crate::simd::{Lanes, Real, F2, F4};

/// Below any real q (particles at one point give F = 0, as if the pair were skipped).
const TINY: f64 = 1e-300;

/// Constants of a rate pass.
#[derive(Clone, Copy)]
struct C {
    inv_h: f64,
    f_scale: f64,
    eta2: f64,
    m: f64,
    /// The wall mass in the continuity sum (0 where the walls are left out of it).
    m_wall: f64,
    diff: f64,
    pb: f64,
}

/// The geometric factors of a pair: r, r², F, F r²/(r² + η²), F/(r² + η²).
#[derive(Clone, Copy)]
struct Geo<T> {
    rx: T,
    ry: T,
    r2: T,
    f: T,
    fvis: T,
    d: T,
}

#[inline(always)]
fn geometry<K: Kernel, T: Real>(c: &C, rx: T, ry: T) -> Geo<T> {
    let r2 = rx * rx + ry * ry;
    let q = r2.sqrt() * T::splat(c.inv_h);
    let (num, den) = K::dw_q(q);
    let e = r2 + T::splat(c.eta2);
    let d = T::splat(c.f_scale) * num / (den.max(T::splat(TINY)) * e);
    Geo {
        rx,
        ry,
        r2,
        f: d * e,
        fvis: d * r2,
        d,
    }
}

/// What one pair gives particle a (the same pair gives b `mirror`).
#[derive(Clone, Copy)]
struct Contrib<T> {
    ax: T,
    ay: T,
    dr: T,
    tx: T,
    ty: T,
}

/// The a-side values, broadcast.
#[derive(Clone, Copy)]
struct ASide<T> {
    x: T,
    y: T,
    u: T,
    v: T,
    rho: T,
    mp: T,
    mn: T,
    mi: T,
    mi2: T,
    du: T,
    dv: T,
    ru: T,
    rv: T,
}

#[inline(always)]
fn a_side<D: DensityForm, T: Real>(e: &Ext, a: usize) -> ASide<T> {
    let s = T::splat;
    let opt = |v: &[f64], on: bool| if on { s(v[a]) } else { s(0.0) };
    ASide {
        x: s(e.x[a]),
        y: s(e.y[a]),
        u: s(e.u[a]),
        v: s(e.v[a]),
        rho: s(e.rho[a]),
        mp: s(e.mp[a]),
        mn: s(e.mn[a]),
        mi: opt(&e.mi, D::DIFFUSION),
        mi2: opt(&e.mi2, D::TRANSPORT),
        du: opt(&e.du, D::TRANSPORT),
        dv: opt(&e.dv, D::TRANSPORT),
        ru: opt(&e.ru, D::TRANSPORT),
        rv: opt(&e.rv, D::TRANSPORT),
    }
}

/// A fluid pair (a, b) for each lane, b = `idx[k]`, of geometry `geo`: what a gets, and
/// what b gets.
///
/// # Safety
/// `idx` has `T::N` entries, each below the ext length.
#[inline(always)]
unsafe fn fluid_pair<D: DensityForm, V: Viscosity, T: Lanes>(
    c: &C,
    a: &ASide<T>,
    e: &Ext,
    idx: &[usize],
    geo: &Geo<T>,
) -> (Contrib<T>, Contrib<T>) {
    let g = |v: &[f64]| T::gather(v, idx);
    let (vx, vy) = (a.u - g(&e.u), a.v - g(&e.v));
    let pk = -(a.mp + g(&e.mp)) * geo.f;
    let (visx, visy) = V::accel(a.mn + g(&e.mn), vx, vy, geo.rx, geo.ry, geo.fvis, geo.d);
    let mut ax = pk * geo.rx + visx;
    let mut ay = pk * geo.ry + visy;
    let zero = T::splat(0.0);
    let (mut dra, mut drb) = (zero, zero);
    if !D::SUMMATION {
        let dr = T::splat(c.m) * geo.f * (vx * geo.rx + vy * geo.ry);
        dra = dr;
        drb = dr;
    }
    if D::DIFFUSION {
        let k = T::splat(c.diff) * (a.rho - g(&e.rho)) * geo.fvis;
        dra = dra + k * g(&e.mi);
        drb = drb - k * a.mi;
    }
    let (mut tx, mut ty) = (zero, zero);
    if D::TRANSPORT {
        let s = a.mi2 + g(&e.mi2);
        let sf = s * geo.f;
        tx = -(T::splat(c.pb) * sf * geo.rx);
        ty = -(T::splat(c.pb) * sf * geo.ry);
        let da = a.du * geo.rx + a.dv * geo.ry;
        let db = g(&e.du) * geo.rx + g(&e.dv) * geo.ry;
        let k2 = T::splat(0.5) * sf;
        ax = ax + k2 * (a.ru * da + g(&e.ru) * db);
        ay = ay + k2 * (a.rv * da + g(&e.rv) * db);
    }
    let to_a = Contrib {
        ax,
        ay,
        dr: dra,
        tx,
        ty,
    };
    let to_b = Contrib {
        ax: -ax,
        ay: -ay,
        dr: drb,
        tx: -tx,
        ty: -ty,
    };
    (to_a, to_b)
}

/// A fluid–wall pair for lanes (i, j) of the wall arrays, of geometry `geo`: what a gets.
///
/// # Safety
/// `i`, `j` below the wall ext length.
#[inline(always)]
unsafe fn wall_pair<D: DensityForm, V: Viscosity>(
    c: &C,
    a: &ASide<F2>,
    w: &WallExt,
    geom: &WallGeom,
    [i, j]: [usize; 2],
    geo: &Geo<F2>,
) -> Contrib<F2> {
    let g = |v: &[f64]| F2::gather(v, i, j);
    let (mut vx, mut vy) = (a.u - g(&w.u), a.v - g(&w.v));
    if let WallGeom::Morris {
        cx,
        cy,
        nx,
        ny,
        depth,
    } = geom
    {
        // v_ab = β (v_a − v_w), β from a's and b's distances to b's wall line.
        let (xa, ya) = (a.x.lo(), a.y.lo());
        let beta = |k: usize| {
            let da = (xa - cx[k]) * nx[k] + (ya - cy[k]) * ny[k];
            morris1997::beta(da, depth[k])
        };
        let b = F2::new(beta(i), beta(j));
        vx = b * vx;
        vy = b * vy;
    }
    let pk = -(a.mp + g(&w.mp)) * geo.f;
    let (visx, visy) = V::accel(a.mn + g(&w.mn), vx, vy, geo.rx, geo.ry, geo.fvis, geo.d);
    let mut ax = pk * geo.rx + visx;
    let mut ay = pk * geo.ry + visy;
    if let WallGeom::LennardJones(lj) = geom {
        let f0 = lj.accel([geo.rx.lo(), geo.ry.lo()], geo.r2.lo());
        let f1 = lj.accel([geo.rx.hi(), geo.ry.hi()], geo.r2.hi());
        ax = ax + F2::new(f0[0], f1[0]);
        ay = ay + F2::new(f0[1], f1[1]);
    }
    let zero = F2::splat(0.0);
    let mut dr = zero;
    if !D::SUMMATION {
        let (cx, cy) = (a.u - g(&w.uc), a.v - g(&w.vc));
        dr = F2::splat(c.m_wall) * geo.f * (cx * geo.rx + cy * geo.ry);
    }
    if D::DIFFUSION {
        dr = dr + F2::splat(c.diff) * g(&w.mi) * (a.rho - g(&w.rho)) * geo.fvis;
    }
    let (mut tx, mut ty) = (zero, zero);
    if D::TRANSPORT {
        let sf = (a.mi2 + g(&w.mi2)) * geo.f;
        tx = -(F2::splat(c.pb) * sf * geo.rx);
        ty = -(F2::splat(c.pb) * sf * geo.ry);
    }
    Contrib { ax, ay, dr, tx, ty }
}

/// What the wall pairs need of the wall model.
enum WallGeom<'a> {
    Plain,
    LennardJones(crate::scheme::wall::LennardJones),
    Morris {
        cx: &'a [f64],
        cy: &'a [f64],
        nx: &'a [f64],
        ny: &'a [f64],
        depth: &'a [f64],
    },
}

/// The rate fields a density form produces: (a_x, a_y) always, dρ/dt unless ρ is summed,
/// â only with the transport velocity. The others are compile-time zeros and are skipped.
#[inline(always)]
fn active<D: DensityForm>(field: usize) -> bool {
    match field {
        2 => !D::SUMMATION,
        3 | 4 => D::TRANSPORT,
        _ => true,
    }
}

/// Lane-wise accumulation of a row total.
#[derive(Clone, Copy)]
struct Acc<T>([T; 5]);

impl<T: Real> Acc<T> {
    fn zero() -> Self {
        Acc([T::splat(0.0); 5])
    }
    #[inline(always)]
    fn add<D: DensityForm>(&mut self, c: &Contrib<T>) {
        for (f, v) in [c.ax, c.ay, c.dr, c.tx, c.ty].into_iter().enumerate() {
            if active::<D>(f) {
                self.0[f] = self.0[f] + v;
            }
        }
    }
}

impl Acc<F4> {
    /// Lanes 0, 1 and lanes 2, 3.
    #[inline(always)]
    fn halves(&self) -> (Acc<F2>, Acc<F2>) {
        let h = self.0.map(F4::halves);
        (Acc(h.map(|x| x.0)), Acc(h.map(|x| x.1)))
    }
}

impl Acc<F2> {
    /// ((l₀ + l₁) + (l₂ + l₃)) per field, from the two halves of the groups.
    fn total(lo: &Self, hi: &Self) -> [f64; 5] {
        std::array::from_fn(|f| {
            let (a, b) = (lo.0[f], hi.0[f]);
            (a.lo() + a.hi()) + (b.lo() + b.hi())
        })
    }
}

/// Adds lane k's contributions into buffer entry `slots[k]`, lane after lane, active fields
/// only.
///
/// # Safety
/// `slots` has `T::N` entries, each below `buf.len()` (they come from [`slot`]).
#[inline(always)]
unsafe fn scatter<D: DensityForm, T: Lanes>(buf: &mut [[f64; 5]], slots: &[usize], c: &Contrib<T>) {
    let v = [c.ax, c.ay, c.dr, c.tx, c.ty];
    for (k, &at) in slots.iter().enumerate().take(T::N) {
        let b = buf.as_mut_ptr().add(at) as *mut f64;
        for f in (0..5).filter(|&f| active::<D>(f)) {
            *b.add(f) += v[f].lane(k);
        }
    }
}

/// A row as whole groups of [`LANES`] and an optional tail of [`TAIL`] lanes.
#[inline(always)]
fn groups(row: &[u32]) -> (std::slice::ChunksExact<'_, u32>, Option<[usize; TAIL]>) {
    let it = row.chunks_exact(LANES);
    let tail = match it.remainder() {
        [i, j] => Some([*i as usize, *j as usize]),
        _ => None,
    };
    (it, tail)
}

/// Runs `each(rows, buffer, lo, scratch)` over every chunk's particles in blocks of up to
/// `block` rows, in parallel over chunks, with the chunk's buffer and scratch.
fn per_chunk<S: Send>(
    lists: &Lists,
    bufs: &mut [Vec<[f64; 5]>],
    scratch: &mut [S],
    block: usize,
    each: impl Fn(Range<usize>, &mut [[f64; 5]], usize, &mut S) + Sync,
) {
    let work = bufs.par_iter_mut().zip(scratch).enumerate();
    work.for_each(|(t, (buf, scratch))| {
        buf.iter_mut().for_each(|b| *b = [0.0; 5]);
        let ch = lists.chunks[t];
        for b in (ch.lo..ch.hi).step_by(block) {
            each(b..(b + block).min(ch.hi), buf, ch.lo, scratch);
        }
    });
}

/// Rows per block of the rate pass. The block's geometry is computed before its pair terms,
/// so that the square roots and divisions of many rows are in flight together: a row holds
/// only about three groups, and its terms waited on them. Timed on paper-adami at nx = 160,
/// one thread, one rate evaluation: 2.64 ms with the terms computed row by row, 2.39 ms
/// with this split, the same from 8 to 64 rows. 32 rows of about 11 lanes keep the block's
/// geometry (five arrays) within 16 KiB, in L1.
const BLOCK: usize = 32;

/// The geometry of a block's pairs, lane by lane in the order the pair terms take them:
/// per row its half-row lanes, then its image lanes, then its wall lanes. One per chunk,
/// kept from one evaluation to the next.
#[derive(Default)]
pub(super) struct Shapes {
    rx: Vec<f64>,
    ry: Vec<f64>,
    f: Vec<f64>,
    fvis: Vec<f64>,
    d: Vec<f64>,
}

impl Shapes {
    /// The geometry of lanes k..k + N (from [`block_geometry`]).
    ///
    /// # Safety
    /// k + N is at most the block's lane count, which the arrays cover.
    #[inline(always)]
    unsafe fn at<T: Lanes>(&self, k: usize) -> Geo<T> {
        let at = |v: &[f64]| T::load(v.get_unchecked(k..k + T::N));
        let (rx, ry) = (at(&self.rx), at(&self.ry));
        Geo {
            rx,
            ry,
            // As `geometry` computes it; only the Lennard-Jones wall force reads it.
            r2: rx * rx + ry * ry,
            f: at(&self.f),
            fvis: at(&self.fvis),
            d: at(&self.d),
        }
    }
}

/// Writes `x` to `v[k..k + N]`.
///
/// # Safety
/// k + N is at most `v.len()`.
#[inline(always)]
unsafe fn put<T: Lanes>(v: &mut [f64], k: usize, x: T) {
    x.store(v.get_unchecked_mut(k..k + T::N));
}

/// Fills `s` with the geometry of the pairs of `rows`: first r_a − r_b lane by lane, then
/// the rest four lanes at a time across rows. The two-lane tails, image and wall pairs then
/// share vectors: on the EPYC a square root or a division of two lanes takes as long as one
/// of four (2.8 and 1.4 ns per instruction either way, measured back to back).
fn block_geometry<K: Kernel>(
    c: &C,
    e: &Ext,
    we: &WallExt,
    l: &Lists,
    rows: Range<usize>,
    s: &mut Shapes,
) {
    let lanes = |r: &Rows| (r.start[rows.end] - r.start[rows.start]) as usize;
    let n = (lanes(&l.half) + lanes(&l.images) + lanes(&l.walls)).next_multiple_of(LANES);
    for v in [&mut s.rx, &mut s.ry, &mut s.f, &mut s.fvis, &mut s.d] {
        if v.len() < n {
            v.resize(n, 0.0);
        }
    }
    let mut k = 0;
    for a in rows {
        let (x4, y4) = (F4::splat(e.x[a]), F4::splat(e.y[a]));
        let (full, tail) = groups(l.half.row(a));
        for grp in full {
            let idx = [0, 1, 2, 3].map(|k| grp[k] as usize);
            // SAFETY: list indices are below the ext length (`debug_check`).
            let g = |v: &[f64]| unsafe { F4::gather(v, &idx) };
            // SAFETY: k + 4 lanes so far, at most the block's lane count, at most n.
            unsafe { put(&mut s.rx, k, x4 - g(&e.x)) };
            unsafe { put(&mut s.ry, k, y4 - g(&e.y)) };
            k += LANES;
        }
        let (x2, y2) = (F2::splat(e.x[a]), F2::splat(e.y[a]));
        let mut pair = |[i, j]: [usize; 2], xs: &[f64], ys: &[f64]| {
            // SAFETY: list indices are below the lengths of the arrays they index.
            let g = |v: &[f64]| unsafe { F2::gather(v, i, j) };
            unsafe { put(&mut s.rx, k, x2 - g(xs)) };
            unsafe { put(&mut s.ry, k, y2 - g(ys)) };
            k += TAIL;
        };
        let two = |p: &[u32]| [p[0] as usize, p[1] as usize];
        if let Some(idx) = tail {
            pair(idx, &e.x, &e.y);
        }
        for p in l.images.row(a).chunks_exact(TAIL) {
            pair(two(p), &e.x, &e.y);
        }
        for p in l.walls.row(a).chunks_exact(TAIL) {
            pair(two(p), &we.x, &we.y);
        }
    }
    // The last vector's spare lanes hold zeros or earlier values; nothing reads their
    // geometry.
    let (rx, ry) = (s.rx[..n].chunks_exact(LANES), s.ry[..n].chunks_exact(LANES));
    let [f, fvis, d] = [&mut s.f, &mut s.fvis, &mut s.d].map(|v| v[..n].chunks_exact_mut(LANES));
    for ((((rx, ry), f), fvis), d) in rx.zip(ry).zip(f).zip(fvis).zip(d) {
        let g = geometry::<K, F4>(c, F4::load(rx), F4::load(ry));
        (g.f.store(f), g.fvis.store(fvis), g.d.store(d));
    }
}

/// The pair terms of `rows`, of geometry `s` (from [`block_geometry`]): each row's own total
/// into its buffer entry, and the mirrored half-row terms into their particles' entries.
#[allow(clippy::too_many_arguments)]
fn block_terms<D: DensityForm, V: Viscosity>(
    c: &C,
    e: &Ext,
    we: &WallExt,
    geom: &WallGeom,
    l: &Lists,
    rows: Range<usize>,
    s: &Shapes,
    buf: &mut [[f64; 5]],
    lo: usize,
) {
    let len = buf.len();
    let two = |p: &[u32]| [p[0] as usize, p[1] as usize];
    let mut k = 0;
    // SAFETY (every block below): list indices are below the lengths of the arrays they
    // index (`debug_check`), `slot` keeps buffer indices below `len`, and the lanes are
    // taken in the order `block_geometry` wrote them, so k + N stays within the block's.
    for a in rows {
        let (sa, sa4) = (a_side::<D, F2>(e, a), a_side::<D, F4>(e, a));
        let mut acc = Acc::<F4>::zero();
        let (full, tail) = groups(l.half.row(a));
        for grp in full {
            let idx = [0, 1, 2, 3].map(|k| grp[k] as usize);
            let geo = unsafe { s.at::<F4>(k) };
            let (to_a, to_b) = unsafe { fluid_pair::<D, V, F4>(c, &sa4, e, &idx, &geo) };
            acc.add::<D>(&to_a);
            unsafe { scatter::<D, F4>(buf, &idx.map(|b| slot(b, lo, len)), &to_b) };
            k += LANES;
        }
        let (mut s0, s1) = acc.halves();
        if let Some(idx) = tail {
            let geo = unsafe { s.at::<F2>(k) };
            let (to_a, to_b) = unsafe { fluid_pair::<D, V, F2>(c, &sa, e, &idx, &geo) };
            s0.add::<D>(&to_a);
            unsafe { scatter::<D, F2>(buf, &idx.map(|b| slot(b, lo, len)), &to_b) };
            k += TAIL;
        }
        let row = Acc::total(&s0, &s1);
        let mut g = Acc::zero();
        for p in l.images.row(a).chunks_exact(TAIL) {
            let geo = unsafe { s.at::<F2>(k) };
            g.add::<D>(&unsafe { fluid_pair::<D, V, F2>(c, &sa, e, &two(p), &geo) }.0);
            k += TAIL;
        }
        let images = Acc::total(&g, &Acc::zero());
        let mut wa = Acc::zero();
        for p in l.walls.row(a).chunks_exact(TAIL) {
            let geo = unsafe { s.at::<F2>(k) };
            wa.add::<D>(&unsafe { wall_pair::<D, V>(c, &sa, we, geom, two(p), &geo) });
            k += TAIL;
        }
        let walls = Acc::total(&wa, &Acc::zero());
        for f in 0..5 {
            buf[a - lo][f] += (row[f] + images[f]) + walls[f];
        }
    }
}

/// m W(|r_a − r_b|) per lane, b = `idx[k]`, r_a = (x, y).
///
/// # Safety
/// `idx` has `T::N` entries, each below the lengths of `xs` and `ys`.
#[inline(always)]
unsafe fn mass_w<K: Kernel, T: Lanes>(
    k: &Scaled<K>,
    m: f64,
    x: f64,
    y: f64,
    xs: &[f64],
    ys: &[f64],
    idx: &[usize],
) -> T {
    let (rx, ry) = (
        T::splat(x) - T::gather(xs, idx),
        T::splat(y) - T::gather(ys, idx),
    );
    T::splat(m) * k.w((rx * rx + ry * ry).sqrt())
}

/// Index in a chunk buffer, or the spare slot for the sentinel (ext index n and beyond).
#[inline(always)]
fn slot(b: usize, lo: usize, len: usize) -> usize {
    (b.wrapping_sub(lo)).min(len - 1)
}

impl<K: Kernel, D: DensityForm, V: Viscosity> PairLoop<K, D, V> {
    fn debug_check(&self) {
        if cfg!(debug_assertions) {
            let (ne, nw) = (self.ext.x.len(), self.wext.x.len());
            let l = &self.lists;
            assert!(l
                .half
                .idx
                .iter()
                .chain(&l.images.idx)
                .all(|&b| (b as usize) < ne));
            assert!(l.wall_fluid.idx.iter().all(|&b| (b as usize) < ne));
            assert!(l.walls.idx.iter().all(|&b| (b as usize) < nw));
        }
    }

    /// ρ_a = m W(0) + Σ_b m W_ab over fluid (symmetric), images and walls.
    pub(super) fn density_pass(&mut self, fluid: &mut Fluid) {
        self.debug_check();
        let k = self.kernel;
        let (m, mw) = (fluid.mass, self.walls.mass);
        let (e, we, l) = (&self.ext, &self.wext, &self.lists);
        let mut none = vec![(); self.bufs.len()];
        per_chunk(l, &mut self.bufs, &mut none, 1, |rows, buf, lo, _| {
            let a = rows.start;
            let (x, y) = (e.x[a], e.y[a]);
            let len = buf.len();
            // SAFETY (every block below): list indices are below the array lengths
            // (`debug_check`), and `slot` keeps buffer indices below `len`.
            let put = |buf: &mut [[f64; 5]], b: usize, mw: f64| buf[slot(b, lo, len)][0] += mw;
            let mut s = F4::splat(0.0);
            let (full, tail) = groups(l.half.row(a));
            for grp in full {
                let idx = [0, 1, 2, 3].map(|k| grp[k] as usize);
                let w4: F4 = unsafe { mass_w(&k, m, x, y, &e.x, &e.y, &idx) };
                s = s + w4;
                (0..4).for_each(|k| put(buf, idx[k], w4.lane(k)));
            }
            let (mut s0, mut s1) = s.halves();
            if let Some(idx) = tail {
                let w2: F2 = unsafe { mass_w(&k, m, x, y, &e.x, &e.y, &idx) };
                s0 = s0 + w2;
                (0..2).for_each(|k| put(buf, idx[k], w2.lane(k)));
            }
            let mut gather = |rows: &Rows, xs: &[f64], ys: &[f64], mass: f64| {
                for pair in rows.row(a).chunks_exact(TAIL) {
                    let idx = [pair[0] as usize, pair[1] as usize];
                    s1 = s1 + unsafe { mass_w::<K, F2>(&k, mass, x, y, xs, ys, &idx) };
                }
            };
            gather(&l.images, &e.x, &e.y, m);
            gather(&l.walls, &we.x, &we.y, mw);
            buf[a - lo][0] += (s0.lo() + s0.hi()) + (s1.lo() + s1.hi());
        });
        let mut out = std::mem::take(&mut fluid.rate);
        self.merge(&mut out);
        let self_term = m * k.w(0.0);
        for (r, o) in fluid.rho.iter_mut().zip(&out) {
            *r = self_term + o[0];
        }
        fluid.rate = out;
    }

    /// Adami 2012 eqs. 22, 23, 27: every wall particle takes ṽ_w, v̂_w = 2v_w − ṽ_w (or
    /// its linear extrapolation, where the walls carry planes), p_w and ρ_w = EOS⁻¹(p_w)
    /// from the fluid around it (see `scheme::wall::adami2012`).
    pub(super) fn adami_update(&mut self) {
        let k = self.kernel;
        let prm = &self.params;
        let (e, l) = (&self.ext, &self.lists);
        let w = &self.walls;
        let g = prm.gravity;
        let p0 = prm.eos.pressure(prm.rho0, prm.rho0, prm.c2);
        let state: Vec<[f64; 3]> = (0..self.n_real_walls)
            .into_par_iter()
            .with_min_len(64)
            .map(|iw| {
                let (x, y) = (F2::splat(w.x[iw]), F2::splat(w.y[iw]));
                let z = F2::splat(0.0);
                let mut s = [[z; 8]; 2];
                for (g, pair) in l.wall_fluid.row(iw).chunks_exact(TAIL).enumerate() {
                    let h = g % 2;
                    {
                        let (i, j) = (pair[0] as usize, pair[1] as usize);
                        // SAFETY: list indices are below the ext length (`debug_check`).
                        let gt = |v: &[f64]| unsafe { F2::gather(v, i, j) };
                        let (rx, ry) = (x - gt(&e.x), y - gt(&e.y));
                        let wk = k.w((rx * rx + ry * ry).sqrt());
                        let rw = wk * gt(&e.rho);
                        let terms = [
                            wk,
                            wk * gt(&e.u),
                            wk * gt(&e.v),
                            wk * gt(&e.p),
                            rw * rx,
                            rw * ry,
                            wk * rx,
                            wk * ry,
                        ];
                        for (acc, t) in s[h].iter_mut().zip(terms) {
                            *acc = *acc + t;
                        }
                    }
                }
                let t: adami2012::Sums = std::array::from_fn(|f| {
                    (s[0][f].lo() + s[0][f].hi()) + (s[1][f].lo() + s[1][f].hi())
                });
                let prescribed = [w.factor * w.up[iw], w.factor * w.vp[iw]];
                let linear = w.plane.get(iw).map(|&pl| (pl, prm.h));
                adami2012::dummy_state(&t, prescribed, g, (k.w(0.0), p0), linear)
            })
            .collect();
        let c = if w.continuity_prescribed {
            w.factor
        } else {
            0.0
        };
        let (eos, rho0, c2) = (prm.eos, prm.rho0, prm.c2);
        let w = &mut self.walls;
        for (iw, s) in state.into_iter().enumerate() {
            w.u[iw] = s[0];
            w.v[iw] = s[1];
            w.uc[iw] = c * w.up[iw];
            w.vc[iw] = c * w.vp[iw];
            w.p[iw] = s[2];
            w.rho[iw] = eos.density(s[2], rho0, c2);
        }
        for (k, &src) in self.wall_src.iter().enumerate() {
            let (d, s) = (self.n_real_walls + k, src as usize);
            (w.u[d], w.v[d], w.uc[d], w.vc[d]) = (w.u[s], w.v[s], w.uc[s], w.vc[s]);
            (w.p[d], w.rho[d]) = (w.p[s], w.rho[s]);
        }
    }

    /// The fused rate pass into `fluid.rate`.
    pub(super) fn rate_pass(&mut self, fluid: &mut Fluid) {
        self.debug_check();
        let prm = &self.params;
        let c = C {
            inv_h: self.kernel.inv_h(),
            f_scale: self.kernel.f_scale(),
            eta2: prm.eta2,
            m: fluid.mass,
            m_wall: if self.walls.in_continuity {
                self.walls.mass
            } else {
                0.0
            },
            diff: 2.0 * prm.delta_sph * prm.h * prm.c2.sqrt(),
            pb: prm.background_pressure,
        };
        let geom = match self.wall {
            WallModel::LennardJones(lj) => WallGeom::LennardJones(lj),
            WallModel::Adami => WallGeom::Plain,
            WallModel::MorrisGhost => WallGeom::Morris {
                cx: &self.wext.cx,
                cy: &self.wext.cy,
                nx: &self.wext.nx,
                ny: &self.wext.ny,
                depth: &self.wext.depth,
            },
        };
        let (e, we, l) = (&self.ext, &self.wext, &self.lists);
        per_chunk(
            l,
            &mut self.bufs,
            &mut self.shapes,
            BLOCK,
            |rows, buf, lo, shapes| {
                block_geometry::<K>(&c, e, we, l, rows.clone(), shapes);
                block_terms::<D, V>(&c, e, we, &geom, l, rows, shapes, buf, lo);
            },
        );
        let mut out = std::mem::take(&mut fluid.rate);
        self.merge(&mut out);
        fluid.rate = out;
    }
}
