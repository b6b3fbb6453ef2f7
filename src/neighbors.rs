//! Cell-linked list built by counting sort (O(N)), rebuilt every step.
//!
//! Cells are squares of side ≥ the kernel support, stored row-major, so the three cells
//! (cx−1..=cx+1, cy') of one row are one contiguous range of the sorted order: a gather over
//! the 3×3 block is three slices. Points outside the grid are clamped into the border cells;
//! the solver's domain check rejects such particles anyway.

/// A uniform cell grid over a rectangle, with points sorted by cell.
#[derive(Clone, Debug)]
pub struct CellGrid {
    x0: f64,
    y0: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// `start[c]..start[c + 1]` is the range of sorted slots in cell `c`.
    start: Vec<u32>,
    /// `order[slot]` is the original index of the point in sorted slot `slot`.
    order: Vec<u32>,
    /// The points' coordinates in slot order, so that a scan over a block reads them
    /// contiguously instead of through `order`.
    sx: Vec<f64>,
    sy: Vec<f64>,
    cell_of: Vec<u32>,
}

impl Default for CellGrid {
    fn default() -> Self {
        Self::new(0.0, 0.0, 1.0, 1.0, 1.0)
    }
}

impl CellGrid {
    /// An empty grid covering [x0, x1] × [y0, y1] with cells of side ≥ `cell`.
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64, cell: f64) -> Self {
        let nx = (((x1 - x0) / cell).floor() as usize).max(1);
        let ny = (((y1 - y0) / cell).floor() as usize).max(1);
        // Cells slightly larger than `cell` so that nx·side spans the box exactly.
        let side = ((x1 - x0) / nx as f64).max((y1 - y0) / ny as f64);
        Self {
            x0,
            y0,
            inv_cell: 1.0 / side,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            order: Vec::new(),
            sx: Vec::new(),
            sy: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    #[inline(always)]
    fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x - self.x0) * self.inv_cell).floor();
        let cy = ((y - self.y0) * self.inv_cell).floor();
        // `as usize` saturates negatives and NaN to 0.
        (
            (cx as usize).min(self.nx - 1),
            (cy as usize).min(self.ny - 1),
        )
    }

    /// Sorts the points into cells (counting sort; stable, so equal cells keep input order).
    pub fn build(&mut self, x: &[f64], y: &[f64]) {
        let n = x.len();
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.extend(x.iter().zip(y).map(|(&xi, &yi)| {
            let (cx, cy) = self.coords(xi, yi);
            (cy * self.nx + cx) as u32
        }));
        self.cell_of = cell_of;
        self.start.iter_mut().for_each(|s| *s = 0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..self.nx * self.ny {
            self.start[c + 1] += self.start[c];
        }
        self.order.resize(n, 0);
        let mut fill = self.start.clone();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.order[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        self.sx.clear();
        self.sx.extend(self.order.iter().map(|&i| x[i as usize]));
        self.sy.clear();
        self.sy.extend(self.order.iter().map(|&i| y[i as usize]));
    }

    /// The permutation that sorts the input by cell: `order()[slot]` = original index.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The points as built, in slot order: x, y and original index of each slot.
    pub fn sorted(&self) -> (&[f64], &[f64], &[u32]) {
        (&self.sx, &self.sy, &self.order)
    }

    /// After the caller has permuted its arrays by `order()`, point `slot` lies in the cell
    /// recorded for it; this returns the up-to-three slot ranges of its 3×3 block.
    #[inline(always)]
    pub fn block_ranges(&self, x: f64, y: f64) -> [std::ops::Range<usize>; 3] {
        let (cx, cy) = self.coords(x, y);
        let lo = cx.saturating_sub(1);
        let hi = (cx + 1).min(self.nx - 1);
        let row = |r: Option<usize>| match r {
            Some(r) if r < self.ny => {
                self.start[r * self.nx + lo] as usize..self.start[r * self.nx + hi + 1] as usize
            }
            _ => 0..0,
        };
        [row(cy.checked_sub(1)), row(Some(cy)), row(Some(cy + 1))]
    }
}

/// Reorders `v` so that `v_new[slot] = v_old[order[slot]]`, using `scratch` as buffer.
pub fn permute<T: Copy>(v: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&i| v[i as usize]));
    std::mem::swap(v, scratch);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small deterministic generator (SplitMix64) so the test needs no extra crate.
    fn rand01(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn equals_brute_force_on_random_points() {
        let mut s = 42;
        let n = 2000;
        let mut x: Vec<f64> = (0..n).map(|_| rand01(&mut s) * 1.3 - 0.1).collect();
        let mut y: Vec<f64> = (0..n).map(|_| rand01(&mut s) * 0.9).collect();
        let radius = 0.061;
        let mut grid = CellGrid::new(-0.1, 0.0, 1.2, 0.9, radius);
        grid.build(&x, &y);
        let order = grid.order().to_vec();
        let mut scratch = Vec::new();
        permute(&mut x, &order, &mut scratch);
        permute(&mut y, &order, &mut scratch);
        for a in 0..n {
            let mut found: Vec<usize> = grid
                .block_ranges(x[a], y[a])
                .into_iter()
                .flatten()
                .filter(|&b| (x[a] - x[b]).powi(2) + (y[a] - y[b]).powi(2) < radius * radius)
                .collect();
            let mut brute: Vec<usize> = (0..n)
                .filter(|&b| (x[a] - x[b]).powi(2) + (y[a] - y[b]).powi(2) < radius * radius)
                .collect();
            found.sort_unstable();
            brute.sort_unstable();
            assert_eq!(found, brute, "point {a}");
        }
    }
}
