//! Independent reference for the lid-driven cavity: steady incompressible Navier–Stokes in
//! stream function–vorticity form on a uniform n × n-cell grid, second-order central
//! differences, solved by Newton's method with faer's sparse LU (symbolic analysis once per
//! grid, numeric factorisation per Newton step), with continuation in Re.
//!
//! Unit square, lid y = 1 moving at unit speed in +x, u = ∂ψ/∂y, v = −∂ψ/∂x, ω = −∇²ψ:
//!   −∇²ψ = ω,   Re (u ω_x + v ω_y) − ∇²ω = 0        at interior nodes,
//!   ψ = 0 on the walls, and the second-order wall vorticity (Woods 1954)
//!   ω_w = −(8ψ₁ − ψ₂ + 6h U_w)/(2h²)                 at non-corner wall nodes,
//! where ψ₁, ψ₂ are the first two nodes inward and U_w the wall's tangential speed measured
//! along the inward normal rotated clockwise (U for the lid, 0 elsewhere). The corner
//! vorticity never enters a five-point stencil, so it is not an unknown. Re = 0 is Stokes.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;

pub use crate::error::FdError;

/// Solver settings.
#[derive(Clone, Copy, Debug)]
pub struct FdOptions {
    pub max_newton: usize,
    /// Stop when the max-norm of the (h²-scaled) residual falls below this.
    pub tol: f64,
}

impl Default for FdOptions {
    fn default() -> Self {
        Self {
            max_newton: 25,
            tol: 1e-11,
        }
    }
}

/// A converged solution on one grid.
#[derive(Clone, Debug)]
pub struct FdSolution {
    pub n: usize,
    pub re: f64,
    /// ψ and ω at all (n+1)² nodes, row-major by j (y), corners' ω set to 0.
    pub psi: Vec<f64>,
    pub omega: Vec<f64>,
    /// Max-norm residual after each Newton iteration, over the whole continuation path.
    pub residuals: Vec<(f64, f64)>,
    pub seconds: f64,
}

/// Source term in the vorticity equation, for manufactured-solution tests.
pub type Source<'a> = &'a (dyn Fn(f64, f64) -> f64 + Sync);

struct Layout {
    n: usize,
    psi_id: Vec<usize>,
    om_id: Vec<usize>,
    unknowns: usize,
}

const NONE: usize = usize::MAX;

impl Layout {
    fn new(n: usize) -> Self {
        let m = n + 1;
        let (mut psi_id, mut om_id) = (vec![NONE; m * m], vec![NONE; m * m]);
        let mut k = 0;
        for j in 1..n {
            for i in 1..n {
                psi_id[j * m + i] = k;
                om_id[j * m + i] = k + 1;
                k += 2;
            }
        }
        for j in 0..=n {
            for i in 0..=n {
                let wall = i == 0 || j == 0 || i == n || j == n;
                let corner = (i == 0 || i == n) && (j == 0 || j == n);
                if wall && !corner {
                    om_id[j * m + i] = k;
                    k += 1;
                }
            }
        }
        Self {
            n,
            psi_id,
            om_id,
            unknowns: k,
        }
    }

    fn node(&self, i: usize, j: usize) -> usize {
        j * (self.n + 1) + i
    }
}

/// Assembles the residual R(z) and Jacobian triplets (same pattern for every call).
fn assemble(
    lay: &Layout,
    z: &[f64],
    re: f64,
    lid: f64,
    source: Option<Source>,
    trip: &mut Vec<Triplet<usize, usize, f64>>,
    res: &mut [f64],
) {
    let n = lay.n;
    let h = 1.0 / n as f64;
    trip.clear();
    let psi = |i: usize, j: usize| {
        let id = lay.psi_id[lay.node(i, j)];
        if id == NONE {
            0.0
        } else {
            z[id]
        }
    };
    let om = |i: usize, j: usize| z[lay.om_id[lay.node(i, j)]];
    for j in 1..n {
        for i in 1..n {
            let p = lay.node(i, j);
            let (rp, ro) = (lay.psi_id[p], lay.om_id[p]);
            // h²(−∇²ψ − ω) = 4ψ_P − Σψ_nb − h² ω_P
            res[rp] = 4.0 * psi(i, j)
                - psi(i + 1, j)
                - psi(i - 1, j)
                - psi(i, j + 1)
                - psi(i, j - 1)
                - h * h * om(i, j);
            trip.push(Triplet::new(rp, rp, 4.0));
            trip.push(Triplet::new(rp, ro, -h * h));
            for (a, b) in [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)] {
                let id = lay.psi_id[lay.node(a, b)];
                if id != NONE {
                    trip.push(Triplet::new(rp, id, -1.0));
                }
            }
            // h²[Re(u ω_x + v ω_y) − ∇²ω − S]
            let u = (psi(i, j + 1) - psi(i, j - 1)) / (2.0 * h);
            let v = -(psi(i + 1, j) - psi(i - 1, j)) / (2.0 * h);
            let ox = (om(i + 1, j) - om(i - 1, j)) / (2.0 * h);
            let oy = (om(i, j + 1) - om(i, j - 1)) / (2.0 * h);
            let lap = om(i + 1, j) + om(i - 1, j) + om(i, j + 1) + om(i, j - 1) - 4.0 * om(i, j);
            let s = source.map_or(0.0, |f| f(i as f64 * h, j as f64 * h));
            res[ro] = h * h * re * (u * ox + v * oy) - lap - h * h * s;
            let c = h * h * re / (2.0 * h);
            trip.push(Triplet::new(ro, ro, 4.0));
            for (a, b, coef) in [
                (i + 1, j, c * u - 1.0),
                (i - 1, j, -c * u - 1.0),
                (i, j + 1, c * v - 1.0),
                (i, j - 1, -c * v - 1.0),
            ] {
                trip.push(Triplet::new(ro, lay.om_id[lay.node(a, b)], coef));
            }
            for (a, b, coef) in [
                (i, j + 1, c * ox),
                (i, j - 1, -c * ox),
                (i + 1, j, -c * oy),
                (i - 1, j, c * oy),
            ] {
                let id = lay.psi_id[lay.node(a, b)];
                if id != NONE {
                    trip.push(Triplet::new(ro, id, coef));
                }
            }
        }
    }
    // Wall vorticity: 2h² ω_w + 8ψ₁ − ψ₂ + 6h U_w = 0.
    for j in 0..=n {
        for i in 0..=n {
            let id = lay.om_id[lay.node(i, j)];
            if id == NONE || lay.psi_id[lay.node(i, j)] != NONE {
                continue;
            }
            let (p1, p2, uw) = if j == 0 {
                ((i, 1), (i, 2), 0.0)
            } else if j == n {
                ((i, n - 1), (i, n - 2), lid)
            } else if i == 0 {
                ((1, j), (2, j), 0.0)
            } else {
                ((n - 1, j), (n - 2, j), 0.0)
            };
            res[id] =
                2.0 * h * h * om(i, j) + 8.0 * psi(p1.0, p1.1) - psi(p2.0, p2.1) + 6.0 * h * uw;
            trip.push(Triplet::new(id, id, 2.0 * h * h));
            for (q, coef) in [(p1, 8.0), (p2, -1.0)] {
                let pid = lay.psi_id[lay.node(q.0, q.1)];
                if pid != NONE {
                    trip.push(Triplet::new(id, pid, coef));
                }
            }
        }
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Solves at `re` on n cells from `z` (updated in place), Newton with the given symbolic LU.
#[allow(clippy::too_many_arguments)]
fn newton(
    lay: &Layout,
    z: &mut [f64],
    re: f64,
    lid: f64,
    source: Option<Source>,
    symbolic: &mut Option<SymbolicLu<usize>>,
    opts: FdOptions,
    history: &mut Vec<(f64, f64)>,
) -> Result<(), FdError> {
    let nu = lay.unknowns;
    let mut trip = Vec::new();
    let mut res = vec![0.0; nu];
    for it in 0..=opts.max_newton {
        assemble(lay, z, re, lid, source, &mut trip, &mut res);
        let r = max_abs(&res);
        history.push((re, r));
        if r < opts.tol {
            return Ok(());
        }
        if it == opts.max_newton || !r.is_finite() {
            return Err(FdError::NotConverged {
                re,
                n: lay.n,
                iterations: it,
                residual: r,
            });
        }
        let jac = SparseColMat::<usize, f64>::try_new_from_triplets(nu, nu, &trip)
            .map_err(|e| FdError::Assembly(format!("{e:?}")))?;
        if symbolic.is_none() {
            *symbolic = Some(
                SymbolicLu::try_new(jac.symbolic())
                    .map_err(|e| FdError::Assembly(format!("{e:?}")))?,
            );
        }
        let sym = symbolic
            .clone()
            .ok_or_else(|| FdError::Assembly("no symbolic LU".into()))?;
        let lu = Lu::try_new_with_symbolic(sym, jac.as_ref()).map_err(|_| FdError::Singular {
            re,
            n: lay.n,
            iteration: it,
        })?;
        let rhs = Mat::from_fn(nu, 1, |i, _| -res[i]);
        let dz = lu.solve(&rhs);
        let mut finite = true;
        for (k, zk) in z.iter_mut().enumerate() {
            let d = dz[(k, 0)];
            finite &= d.is_finite();
            *zk += d;
        }
        if !finite {
            return Err(FdError::Singular {
                re,
                n: lay.n,
                iteration: it,
            });
        }
    }
    unreachable!("the loop returns on its last iteration")
}

/// Continuation path 0 → … → re: Ghia's Reynolds numbers, then the target.
fn path(re: f64) -> Vec<f64> {
    let mut p: Vec<f64> = [0.0, 100.0, 400.0, 1000.0, 2000.0, 3200.0]
        .into_iter()
        .filter(|&r| r < re)
        .collect();
    p.push(re);
    p
}

/// Solves the cavity (lid speed 1) at `re` on n × n cells.
pub fn solve(n: usize, re: f64, opts: FdOptions) -> Result<FdSolution, FdError> {
    solve_general(n, re, 1.0, None, opts)
}

/// As `solve`, with a lid speed and an optional vorticity source (manufactured solutions).
pub fn solve_general(
    n: usize,
    re: f64,
    lid: f64,
    source: Option<Source>,
    opts: FdOptions,
) -> Result<FdSolution, FdError> {
    if n < 8 || n % 2 != 0 {
        return Err(FdError::InvalidArgument {
            name: "n",
            value: n.to_string(),
            reason: "need an even number of cells >= 8 (x = 0.5 must be a grid line)",
        });
    }
    if n > 2048 {
        return Err(FdError::InvalidArgument {
            name: "n",
            value: n.to_string(),
            reason: "at most 2048 cells per side",
        });
    }
    if !(re.is_finite() && re >= 0.0) {
        return Err(FdError::InvalidArgument {
            name: "re",
            value: re.to_string(),
            reason: "need a finite Re >= 0",
        });
    }
    let t0 = std::time::Instant::now();
    let lay = Layout::new(n);
    let mut z = vec![0.0; lay.unknowns];
    let mut symbolic = None;
    let mut residuals = Vec::new();
    for r in path(re) {
        newton(
            &lay,
            &mut z,
            r,
            lid,
            source,
            &mut symbolic,
            opts,
            &mut residuals,
        )?;
    }
    let m = n + 1;
    let (mut psi, mut omega) = (vec![0.0; m * m], vec![0.0; m * m]);
    for k in 0..m * m {
        if lay.psi_id[k] != NONE {
            psi[k] = z[lay.psi_id[k]];
        }
        if lay.om_id[k] != NONE {
            omega[k] = z[lay.om_id[k]];
        }
    }
    Ok(FdSolution {
        n,
        re,
        psi,
        omega,
        residuals,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

impl FdSolution {
    fn h(&self) -> f64 {
        1.0 / self.n as f64
    }

    pub fn psi_at(&self, i: usize, j: usize) -> f64 {
        self.psi[j * (self.n + 1) + i]
    }

    /// u = ∂ψ/∂y at node (i, j), central differences; prescribed on walls.
    pub fn u_node(&self, i: usize, j: usize) -> f64 {
        let n = self.n;
        if j == n {
            return if i == 0 || i == n { 0.0 } else { 1.0 };
        }
        if j == 0 || i == 0 || i == n {
            return 0.0;
        }
        (self.psi_at(i, j + 1) - self.psi_at(i, j - 1)) / (2.0 * self.h())
    }

    /// v = −∂ψ/∂x at node (i, j); zero on walls.
    pub fn v_node(&self, i: usize, j: usize) -> f64 {
        let n = self.n;
        if i == 0 || j == 0 || i == n || j == n {
            return 0.0;
        }
        -(self.psi_at(i + 1, j) - self.psi_at(i - 1, j)) / (2.0 * self.h())
    }

    /// u on x = 0.5 at the nodes y_j = j/n.
    pub fn u_centerline(&self) -> Vec<(f64, f64)> {
        (0..=self.n)
            .map(|j| (j as f64 * self.h(), self.u_node(self.n / 2, j)))
            .collect()
    }

    /// v on y = 0.5 at the nodes x_i = i/n.
    pub fn v_centerline(&self) -> Vec<(f64, f64)> {
        (0..=self.n)
            .map(|i| (i as f64 * self.h(), self.v_node(i, self.n / 2)))
            .collect()
    }

    /// Primary vortex: the minimum of ψ, refined by one Newton step on the local quadratic
    /// (central first and second differences): (x, y, ψ).
    pub fn primary_vortex(&self) -> (f64, f64, f64) {
        let n = self.n;
        let (mut bi, mut bj) = (1, 1);
        for j in 1..n {
            for i in 1..n {
                if self.psi_at(i, j) < self.psi_at(bi, bj) {
                    (bi, bj) = (i, j);
                }
            }
        }
        let h = self.h();
        let p = |di: isize, dj: isize| {
            self.psi_at((bi as isize + di) as usize, (bj as isize + dj) as usize)
        };
        let (gx, gy) = (
            (p(1, 0) - p(-1, 0)) / (2.0 * h),
            (p(0, 1) - p(0, -1)) / (2.0 * h),
        );
        let hxx = (p(1, 0) - 2.0 * p(0, 0) + p(-1, 0)) / (h * h);
        let hyy = (p(0, 1) - 2.0 * p(0, 0) + p(0, -1)) / (h * h);
        let hxy = (p(1, 1) - p(1, -1) - p(-1, 1) + p(-1, -1)) / (4.0 * h * h);
        let det = hxx * hyy - hxy * hxy;
        let (x0, y0) = (bi as f64 * h, bj as f64 * h);
        if det <= 0.0 {
            return (x0, y0, p(0, 0));
        }
        let dx = -(hyy * gx - hxy * gy) / det;
        let dy = -(hxx * gy - hxy * gx) / det;
        let (dx, dy) = (dx.clamp(-h, h), dy.clamp(-h, h));
        let psi = p(0, 0)
            + gx * dx
            + gy * dy
            + 0.5 * (hxx * dx * dx + 2.0 * hxy * dx * dy + hyy * dy * dy);
        (x0 + dx, y0 + dy, psi)
    }
}

/// Cubic (four-point Lagrange) interpolation of samples on the uniform nodes s_k = k/n.
pub fn interp_cubic(values: &[f64], s: f64) -> f64 {
    let n = values.len() - 1;
    let t = (s * n as f64).clamp(0.0, n as f64);
    // Four nodes k..k+3 around t, shifted inwards at the ends.
    let k = (t.floor() as isize - 1).clamp(0, n as isize - 3) as usize;
    let mut acc = 0.0;
    for a in 0..4 {
        let mut l = 1.0;
        for b in 0..4 {
            if a != b {
                l *= (t - (k + b) as f64) / (a as f64 - b as f64);
            }
        }
        acc += l * values[k + a];
    }
    acc
}

pub mod cache;
pub use cache::{cached_reference, grid_study, reference, write_cache, CachedReference, GridStudy};

#[cfg(test)]
mod tests;
