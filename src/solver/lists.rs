//! Verlet neighbour lists with a skin, periodic images and the fixed chunks of the
//! deterministic symmetric accumulation.
//!
//! * Lists hold every candidate within `reach` = support + skin at the last rebuild. They stay
//!   valid until some particle has moved skin/2, so most steps need no neighbour search;
//!   candidates outside the support contribute exact zeros (the kernels vanish there).
//! * Each rebuild wraps positions into the periodic box and re-sorts the fluid by cell, so
//!   neighbours stay close in memory.
//! * Fluid–fluid pairs are listed once (b > a) and evaluated once for both particles. A
//!   periodic image is a copy of a fluid particle shifted by one period; pairs with images
//!   are gather-only (they act on the real particle only), so a pair across the boundary is
//!   counted once from each side, as it should be.
//! * Rows are padded to whole SSE2 vectors ([`TAIL`] lanes) with a sentinel index whose
//!   particle lies far away, so the pair loop runs whole vectors and the padding adds exact
//!   zeros.
//! * The particles are cut into chunks that depend on the particle count only. A chunk adds
//!   its rows' contributions into its own buffer (its particles and the ones after them that
//!   its pairs reach); the buffers are then summed per particle in chunk order. The result is
//!   the same bits on any number of threads.

use rayon::prelude::*;

use crate::neighbors::CellGrid;
use crate::solver::PAR_MIN;

/// Pair lanes per group of the pair loop (one `F4`); a row may end with one half
/// group of [`TAIL`] lanes.
pub const LANES: usize = 4;
/// Rows are padded to a multiple of this (one SSE2 vector).
pub const TAIL: usize = 2;

/// A sentinel position: far enough that every kernel is exactly zero, near enough that
/// r² and r²(r² + η²) stay finite.
pub const FAR: f64 = 1e30;

/// Compressed rows: row `a` is `idx[start[a]..start[a + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct Rows {
    pub start: Vec<u32>,
    pub idx: Vec<u32>,
}

impl Rows {
    fn begin(&mut self) {
        self.start.clear();
        self.idx.clear();
        self.start.push(0);
    }

    /// Empty rows, ready for [`Rows::end_row`].
    fn new() -> Self {
        let mut r = Self::default();
        r.begin();
        r
    }

    /// Ends the current row, padding it to whole vectors with `sentinel`.
    fn end_row(&mut self, sentinel: u32) {
        let s = *self.start.last().unwrap_or(&0) as usize;
        while (self.idx.len() - s) % TAIL != 0 {
            self.idx.push(sentinel);
        }
        self.start.push(self.idx.len() as u32);
    }

    /// Appends the rows of `other` after these.
    fn append(&mut self, other: &Rows) {
        let off = self.idx.len() as u32;
        self.idx.extend_from_slice(&other.idx);
        self.start.extend(other.start[1..].iter().map(|&s| s + off));
    }

    #[inline(always)]
    pub fn row(&self, a: usize) -> &[u32] {
        &self.idx[self.start[a] as usize..self.start[a + 1] as usize]
    }
}

/// Appends to `out`, in slot order, the points of `cells` within √rr of `p` that `keep`
/// accepts. `pts` is the grid's [`CellGrid::sorted`] view, so the distances read contiguous
/// slots. Without a branch per candidate: each one is written and the length advances only
/// when it is kept (a coin flip for the branch predictor, which cost more than the distance
/// itself: the list rebuild was a quarter of a cavity run).
#[inline(always)]
fn push_within<const C: usize>(
    out: &mut Vec<u32>,
    cells: [std::ops::Range<usize>; C],
    pts: (&[f64], &[f64], &[u32]),
    (xa, ya): (f64, f64),
    rr: f64,
    keep: std::ops::Range<u32>,
) {
    let span = keep.end.wrapping_sub(keep.start);
    for range in cells {
        let (xs, ys, ids) = (&pts.0[range.clone()], &pts.1[range.clone()], &pts.2[range]);
        debug_assert!(xs.len() == ids.len() && ys.len() == ids.len());
        out.reserve(ids.len());
        let k0 = out.len();
        let mut k = 0;
        // SAFETY: the three slices have the same length (the grid's), and k, the number of
        // candidates kept before candidate i, is at most i, so every write lands in the
        // capacity reserved above, and the first k0 + k entries are written before set_len.
        unsafe {
            let dst = out.as_mut_ptr().add(k0);
            for i in 0..ids.len() {
                let (x, y) = (*xs.get_unchecked(i), *ys.get_unchecked(i));
                let b = *ids.get_unchecked(i);
                let near = (xa - x).powi(2) + (ya - y).powi(2) < rr;
                *dst.add(k) = b;
                // b in `keep` as one unsigned comparison, and both tests as integers. With
                // `keep` a closure, `near & keep(b)`, the half rows of the race's cavity run
                // took 2.0 s instead of 1.7 s (timed; the assembly was not inspected).
                k += usize::from(near) & usize::from(b.wrapping_sub(keep.start) < span);
            }
            out.set_len(k0 + k);
        }
    }
}

/// Rows are built in pieces of this many particles, in parallel, and joined in order: the
/// same lists on any number of threads.
const PIECE: usize = 256;

/// Builds `rows(range)` for consecutive pieces of 0..n in parallel and joins them in order.
fn in_pieces<const K: usize>(
    n: usize,
    rows: impl Fn(std::ops::Range<usize>) -> [Rows; K] + Sync,
) -> [Rows; K] {
    let parts: Vec<[Rows; K]> = (0..n.div_ceil(PIECE))
        .into_par_iter()
        .map(|p| rows(p * PIECE..((p + 1) * PIECE).min(n)))
        .collect();
    let mut out: [Rows; K] = std::array::from_fn(|_| Rows::new());
    for part in &parts {
        for (o, r) in out.iter_mut().zip(part) {
            o.append(r);
        }
    }
    out
}

/// One chunk of fluid particles and the range its buffer covers.
#[derive(Clone, Copy, Debug)]
pub struct Chunk {
    pub lo: usize,
    pub hi: usize,
    /// The buffer covers [lo, end): its own particles and those its pairs reach beyond.
    pub end: usize,
}

/// The particles a rebuild produced and the lists between them.
#[derive(Clone, Debug, Default)]
pub struct Lists {
    /// Number of real fluid particles; ext index n.. are images, the last one the sentinel.
    pub n: usize,
    /// Source particle and shift of each image (ext index n + k).
    pub image_src: Vec<u32>,
    pub image_shift: Vec<[f64; 2]>,
    /// Fluid–fluid pairs b > a (real particles only).
    pub half: Rows,
    /// Fluid–image pairs (ext indices ≥ n), gather only.
    pub images: Rows,
    /// Fluid–wall pairs (wall indices), gather only; the wall sentinel pads.
    pub walls: Rows,
    /// Wall–fluid pairs (ext indices) for every wall particle, for the Adami update.
    pub wall_fluid: Rows,
    pub chunks: Vec<Chunk>,
    /// For each chunk t, the earlier chunks whose buffers reach into it.
    pub sources: Vec<Vec<usize>>,
    /// Ext positions at the rebuild, and the grid over them (for point queries).
    pub grid: CellGrid,
    /// Real positions at the rebuild (for the displacement test).
    pub x_ref: Vec<f64>,
    pub y_ref: Vec<f64>,
    pub rebuilds: u64,
}

/// Geometry of the lists.
#[derive(Clone, Copy, Debug)]
pub struct Reach {
    pub support: f64,
    pub skin: f64,
    pub lo: [f64; 2],
    pub hi: [f64; 2],
    pub periodic: [bool; 2],
}

impl Reach {
    pub fn radius(&self) -> f64 {
        self.support + self.skin
    }

    /// A cell grid over the fluid region padded by the reach (and by a period's worth of
    /// images along periodic axes).
    pub fn grid(&self) -> CellGrid {
        let pad = self.radius();
        CellGrid::new(
            self.lo[0] - pad,
            self.lo[1] - pad,
            self.hi[0] + pad,
            self.hi[1] + pad,
            pad,
        )
    }
}

/// Chunk size: a function of n only (never of the thread count), large enough that a
/// buffer's reach beyond its chunk is a small fraction of it.
fn chunk_size(n: usize) -> usize {
    (n / 32).clamp(64, 4096)
}

impl Lists {
    /// Whether some particle has moved more than skin/2 since the last rebuild.
    pub fn stale(&self, x: &[f64], y: &[f64], skin: f64) -> bool {
        if self.x_ref.len() != x.len() {
            return true;
        }
        let lim = 0.25 * skin * skin;
        let moved = |(x, y, x0, y0): (&[f64], &[f64], &[f64], &[f64])| {
            let mut xy = x.iter().zip(y).zip(x0.iter().zip(y0));
            xy.any(|((&x, &y), (&x0, &y0))| (x - x0).powi(2) + (y - y0).powi(2) > lim)
        };
        let (x0, y0) = (&self.x_ref[..], &self.y_ref[..]);
        if x.len() <= PAR_MIN {
            return moved((x, y, x0, y0));
        }
        fn c(v: &[f64]) -> rayon::slice::Chunks<'_, f64> {
            v.par_chunks(PAR_MIN)
        }
        let parts = c(x).zip(c(y)).zip(c(x0).zip(c(y0)));
        parts.any(|((x, y), (x0, y0))| moved((x, y, x0, y0)))
    }

    /// The images of sorted real particles: every shifted copy within reach of the box.
    fn make_images(&mut self, x: &[f64], y: &[f64], r: &Reach) {
        self.image_src.clear();
        self.image_shift.clear();
        let period = [r.hi[0] - r.lo[0], r.hi[1] - r.lo[1]];
        let shifts = |c: usize| -> &'static [f64] {
            if r.periodic[c] {
                &[0.0, -1.0, 1.0]
            } else {
                &[0.0]
            }
        };
        let near = |v: f64, c: usize| v > r.lo[c] - r.radius() && v < r.hi[c] + r.radius();
        for a in 0..x.len() {
            for &sx in shifts(0) {
                for &sy in shifts(1) {
                    if sx == 0.0 && sy == 0.0 {
                        continue;
                    }
                    let s = [sx * period[0], sy * period[1]];
                    if near(x[a] + s[0], 0) && near(y[a] + s[1], 1) {
                        self.image_src.push(a as u32);
                        self.image_shift.push(s);
                    }
                }
            }
        }
    }

    /// Rebuilds everything from sorted, wrapped real positions `x, y` and fixed walls.
    /// Returns the ext positions (real, images, sentinel).
    pub fn rebuild(
        &mut self,
        x: &[f64],
        y: &[f64],
        walls: (&[f64], &[f64], &CellGrid),
        n_real_walls: usize,
        r: &Reach,
    ) -> (Vec<f64>, Vec<f64>) {
        let n = x.len();
        self.n = n;
        self.make_images(x, y, r);
        let mut ex: Vec<f64> = x.to_vec();
        let mut ey: Vec<f64> = y.to_vec();
        for (k, &s) in self.image_src.iter().enumerate() {
            ex.push(x[s as usize] + self.image_shift[k][0]);
            ey.push(y[s as usize] + self.image_shift[k][1]);
        }
        let mut grid = r.grid();
        grid.build(&ex, &ey);
        let rr = r.radius() * r.radius();
        let (wx, wy, wgrid) = walls;
        let (wall_sentinel, fluid_sentinel) = (wx.len() as u32, ex.len() as u32);
        let (pts, wpts) = (grid.sorted(), wgrid.sorted());
        let images_exist = !self.image_src.is_empty();
        let [half, images, wall_rows] = in_pieces(n, |range| {
            let mut out = [Rows::new(), Rows::new(), Rows::new()];
            for a in range {
                let p = (x[a], y[a]);
                let [h, i, w] = &mut out;
                // Real particles are in cell order, so the block row below holds only real
                // b < a, whose pair is in b's row, and images.
                let [below, own, above] = grid.block_ranges(p.0, p.1);
                let real_after = a as u32 + 1..n as u32;
                let cells = [own.clone(), above.clone()];
                push_within(&mut h.idx, cells, pts, p, rr, real_after);
                h.end_row(fluid_sentinel);
                if images_exist {
                    let cells = [below, own, above];
                    push_within(&mut i.idx, cells, pts, p, rr, n as u32..u32::MAX);
                }
                i.end_row(fluid_sentinel);
                let cells = wgrid.block_ranges(p.0, p.1);
                push_within(&mut w.idx, cells, wpts, p, rr, 0..u32::MAX);
                w.end_row(wall_sentinel);
            }
            out
        });
        let [wall_fluid] = in_pieces(n_real_walls, |range| {
            let mut out = Rows::new();
            for w in range {
                let p = (wx[w], wy[w]);
                let cells = grid.block_ranges(p.0, p.1);
                push_within(&mut out.idx, cells, pts, p, rr, 0..u32::MAX);
                out.end_row(fluid_sentinel);
            }
            [out]
        });
        (self.half, self.images, self.walls, self.wall_fluid) =
            (half, images, wall_rows, wall_fluid);
        self.make_chunks();
        self.grid = grid;
        self.x_ref = x.to_vec();
        self.y_ref = y.to_vec();
        self.rebuilds += 1;
        ex.push(FAR);
        ey.push(FAR);
        (ex, ey)
    }

    fn make_chunks(&mut self) {
        let n = self.n;
        let c = chunk_size(n);
        self.chunks.clear();
        let mut lo = 0;
        while lo < n {
            let hi = (lo + c).min(n);
            let end = (lo..hi)
                .flat_map(|a| self.half.row(a).iter())
                .map(|&b| b as usize + 1)
                .filter(|&b| b <= n)
                .max()
                .unwrap_or(hi)
                .max(hi);
            self.chunks.push(Chunk { lo, hi, end });
            lo = hi;
        }
        self.sources = self
            .chunks
            .iter()
            .enumerate()
            .map(|(t, ct)| {
                (0..t)
                    .filter(|&s| self.chunks[s].end > ct.lo)
                    .collect::<Vec<_>>()
            })
            .collect();
    }
}
