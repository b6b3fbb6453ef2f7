//! Grid study (observed order, Richardson extrapolation) and the small CSV cache of the
//! references the harness uses, under reference_data/.

use std::path::{Path, PathBuf};

use super::{interp_cubic, solve, FdError, FdOptions, FdSolution};
use crate::error::{Error, Result};
use crate::reference::ghia::RefPoint;

/// Bump when the discretisation changes: caches written by another version are stale.
pub const SOLVER_VERSION: &str = "psi-omega-fd2-woods-newton-v1";

/// One grid of a study.
#[derive(Clone, Debug)]
pub struct GridResult {
    pub solution: FdSolution,
    /// Peak resident memory of the process after this solve, MiB (Linux VmHWM).
    pub peak_rss_mib: Option<f64>,
}

/// Solutions on successively doubled grids, compared at the coarsest grid's nodes.
#[derive(Clone, Debug)]
pub struct GridStudy {
    pub re: f64,
    pub grids: Vec<GridResult>,
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

pub fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let l = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = l.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Solves on each grid (each must double the previous one).
pub fn grid_study(re: f64, grids: &[usize]) -> std::result::Result<GridStudy, FdError> {
    for w in grids.windows(2) {
        if w[1] != 2 * w[0] {
            return Err(FdError::InvalidArgument {
                name: "grids",
                value: format!("{grids:?}"),
                reason: "each grid must double the previous one",
            });
        }
    }
    let grids = grids
        .iter()
        .map(|&n| {
            Ok(GridResult {
                solution: solve(n, re, FdOptions::default())?,
                peak_rss_mib: peak_rss_mib(),
            })
        })
        .collect::<std::result::Result<Vec<_>, FdError>>()?;
    Ok(GridStudy { re, grids })
}

impl GridStudy {
    /// The centreline profile `which` (0: u on x = 0.5, 1: v on y = 0.5) of grid g at the
    /// coarsest grid's nodes (every grid contains them).
    pub fn line_on_coarse(&self, g: usize, which: usize) -> Vec<f64> {
        let n0 = self.grids[0].solution.n;
        let s = &self.grids[g].solution;
        let stride = s.n / n0;
        let line = if which == 0 {
            s.u_centerline()
        } else {
            s.v_centerline()
        };
        (0..=n0).map(|k| line[k * stride].1).collect()
    }

    /// Observed order p = log₂(‖q₁ − q₂‖ / ‖q₂ − q₃‖) of each consecutive grid triple.
    pub fn observed_orders(&self, which: usize) -> Vec<f64> {
        (0..self.grids.len().saturating_sub(2))
            .map(|g| {
                let (a, b, c) = (
                    self.line_on_coarse(g, which),
                    self.line_on_coarse(g + 1, which),
                    self.line_on_coarse(g + 2, which),
                );
                (rms_diff(&a, &b) / rms_diff(&b, &c)).log2()
            })
            .collect()
    }

    /// Richardson extrapolation of the two finest grids with p = 2 at the coarsest nodes,
    /// and the estimated error of the finest grid, max |q_fine − q_R| = max |q_fine − q_coarse|/3.
    pub fn richardson(&self, which: usize) -> (Vec<f64>, f64) {
        let g = self.grids.len() - 1;
        let fine = self.line_on_coarse(g, which);
        let coarse = self.line_on_coarse(g.saturating_sub(1), which);
        let ext: Vec<f64> = fine
            .iter()
            .zip(&coarse)
            .map(|(f, c)| f + (f - c) / 3.0)
            .collect();
        let err = fine
            .iter()
            .zip(&ext)
            .fold(0.0f64, |m, (f, e)| m.max((f - e).abs()));
        (ext, err)
    }
}

/// A cached reference: Richardson-extrapolated centrelines at uniform nodes s_k = k/n.
#[derive(Clone, Debug)]
pub struct CachedReference {
    pub re: f64,
    pub grids: Vec<usize>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub est_error_u: f64,
    pub est_error_v: f64,
    pub revision: String,
}

impl CachedReference {
    pub fn describe(&self) -> String {
        format!(
            "sphbench finite-difference reference (Re = {}, grids {:?}, Richardson-extrapolated; est. error {:.1e} in u, {:.1e} in v)",
            self.re, self.grids, self.est_error_u, self.est_error_v
        )
    }

    fn points(vals: &[f64]) -> Vec<RefPoint> {
        let n = vals.len() - 1;
        vals.iter()
            .enumerate()
            .map(|(k, &value)| RefPoint {
                s: k as f64 / n as f64,
                value,
                in_norm: k != 0 && k != n,
            })
            .collect()
    }

    pub fn u_points(&self) -> Vec<RefPoint> {
        Self::points(&self.u)
    }

    pub fn v_points(&self) -> Vec<RefPoint> {
        Self::points(&self.v)
    }

    /// Cubic interpolation of u on x = 0.5 at height y.
    pub fn u_at(&self, y: f64) -> f64 {
        interp_cubic(&self.u, y)
    }

    pub fn v_at(&self, x: f64) -> f64 {
        interp_cubic(&self.v, x)
    }
}

/// The grids the cache is built from: Richardson on the two finest.
pub const CACHE_GRIDS: [usize; 3] = [64, 128, 256];

fn cache_dir() -> PathBuf {
    let local = Path::new("reference_data");
    if local.is_dir() {
        local.to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("reference_data")
    }
}

fn re_tag(re: f64) -> String {
    format!("{re}").replace('.', "p")
}

pub fn cache_path(re: f64) -> PathBuf {
    cache_dir().join(format!("fd_cavity_re{}.csv", re_tag(re)))
}

/// The largest cache file read (a real one is about 8 KB).
const CACHE_LIMIT: u64 = 1 << 20;

/// The checksum a cache carries: FNV-1a of its solver version, Re, grids and value lines.
fn checksum(re: f64, body: &str) -> String {
    crate::hash::fnv1a(&format!("{SOLVER_VERSION}|{re}|{CACHE_GRIDS:?}|{body}"))
}

/// Reads the cache for `re`; None when missing or written by another solver version or
/// grid set. A cache is verified, not trusted: its checksum must match its Re, grids and
/// values; it must have the middle grid's 129 nodes per line, the walls' values and
/// velocities of a cavity; and it must agree with an independent coarse solve
/// ([`check_against_coarse`]). One that fails is an error naming the file: its values are
/// never scored against.
pub fn read_cache(re: f64) -> Result<Option<CachedReference>> {
    read_cache_at(&cache_path(re), re)
}

/// [`read_cache`] of the file at `path`.
pub fn read_cache_at(path: &Path, re: f64) -> Result<Option<CachedReference>> {
    let path = path.to_path_buf();
    if std::fs::symlink_metadata(&path).is_err() {
        return Ok(None);
    }
    let bad = |m: &str| {
        Error::Reference {
        path: path.clone(),
        message: format!(
            "{m}; delete it to solve the reference in memory, or rebuild it with `sphbench reference --report`"
        ),
    }
    };
    let text = crate::output::read_text(&path, CACHE_LIMIT).map_err(|e| bad(&e.to_string()))?;
    let meta = |key: &str| {
        text.lines()
            .filter_map(|l| l.strip_prefix("# "))
            .find_map(|l| l.strip_prefix(&format!("{key} = ")).map(str::to_string))
    };
    let grids = format!("{CACHE_GRIDS:?}");
    if meta("solver").as_deref() != Some(SOLVER_VERSION)
        || meta("grids").as_deref() != Some(grids.as_str())
    {
        return Ok(None);
    }
    if meta("re").and_then(|r| r.parse::<f64>().ok()) != Some(re) {
        return Err(bad(&format!(
            "it says Re = {:?}, its name Re = {re}",
            meta("re")
        )));
    }
    let num = |k: &str| {
        meta(k)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|x| x.is_finite() && *x >= 0.0 && *x < 1.0)
            .ok_or_else(|| bad(&format!("missing or implausible {k}")))
    };
    let body: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    if meta("checksum").as_deref() != Some(checksum(re, &body).as_str()) {
        return Err(bad(
            "its checksum does not match its values (changed after it was written, or cut short)",
        ));
    }
    let n = CACHE_GRIDS[1];
    let (mut u, mut v) = (Vec::new(), Vec::new());
    for l in body.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        // A NaN or an infinity is a corrupt cache, not a reference value.
        let val = f
            .get(2)
            .and_then(|x| x.parse::<f64>().ok())
            .filter(|x| x.is_finite() && x.abs() <= 1.5)
            .ok_or_else(|| {
                bad(&format!(
                    "bad row '{l}' (a velocity of at most 1.5 U is required)"
                ))
            })?;
        let line = match f[0] {
            "u" => &mut u,
            "v" => &mut v,
            _ => return Err(bad(&format!("bad line tag in '{l}'"))),
        };
        let s = f.get(1).and_then(|x| x.parse::<f64>().ok());
        if s != Some(line.len() as f64 / n as f64) {
            return Err(bad(&format!(
                "row '{l}' is not at the next node of a {n}-cell line"
            )));
        }
        line.push(val);
    }
    if u.len() != n + 1 || v.len() != n + 1 {
        return Err(bad(&format!("u and v must each have {} nodes", n + 1)));
    }
    let walls = [u[0], u[n] - 1.0, v[0], v[n]];
    if walls.iter().any(|w| w.abs() > 1e-9) {
        return Err(bad(
            "the wall values are not a cavity's (u = 0, 1 at the walls, v = 0)",
        ));
    }
    let c = CachedReference {
        re,
        grids: CACHE_GRIDS.to_vec(),
        u,
        v,
        est_error_u: num("est_error_u")?,
        est_error_v: num("est_error_v")?,
        revision: meta("revision").unwrap_or_default(),
    };
    check_against_coarse(&c).map_err(|m| bad(&m))?;
    Ok(Some(c))
}

/// Cells of the independent solve a cache is checked against where Ghia has no table.
const CHECK_GRID: usize = 32;

/// An independent check of a cached reference, RMS on both centrelines: against Ghia et
/// al.'s table where they tabulate the Re (within 0.02 U in u and 0.05 U in v: the cache at
/// its own Re is within 0.0034 and 0.037, the latter Ghia's Re = 400 v table, and a cache of
/// a neighbouring tabulated Re at least 0.088 away), else against a solve on `CHECK_GRID`
/// cells (a few hundredths of a second), within twice that grid's own error (1.3e-3 at
/// Re = 1, where the Re = 100 profiles are 3.4e-2 away). Measured with the caches of Re = 1,
/// 100, 400 and 1000; a test checks that each cache passes and the others fail.
pub fn check_against_coarse(c: &CachedReference) -> std::result::Result<(), String> {
    let rms = |d: &[f64]| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    let tabulated = c.re.fract() == 0.0 && crate::reference::ghia::RE.contains(&(c.re as u32));
    let (du, dv, tol, against) = if tabulated {
        let re = c.re as u32;
        let (gu, gv) = (
            crate::reference::ghia::u_vertical(re).map_err(|e| e.to_string())?,
            crate::reference::ghia::v_horizontal(re).map_err(|e| e.to_string())?,
        );
        let du: Vec<f64> = gu.iter().map(|p| c.u_at(p.s) - p.value).collect();
        let dv: Vec<f64> = gv.iter().map(|p| c.v_at(p.s) - p.value).collect();
        (rms(&du), rms(&dv), [0.02, 0.05], "Ghia et al. 1982's table")
    } else {
        let coarse = solve(CHECK_GRID, c.re, FdOptions::default()).map_err(|e| e.to_string())?;
        let stride = (c.u.len() - 1) / CHECK_GRID;
        let diff = |cached: &[f64], line: Vec<(f64, f64)>| -> Vec<f64> {
            (0..=CHECK_GRID)
                .map(|k| cached[k * stride] - line[k].1)
                .collect()
        };
        let tol = 2.0 * (1e-3 + 9e-5 * c.re);
        (
            rms(&diff(&c.u, coarse.u_centerline())),
            rms(&diff(&c.v, coarse.v_centerline())),
            [tol, tol],
            "an independent 32-cell solve",
        )
    };
    if du > tol[0] || dv > tol[1] {
        return Err(format!(
            "its profiles differ from {against} at Re = {} by {du:.2e} (u) and {dv:.2e} (v) RMS, more than the {:.1e} and {:.1e} allowed: it is not the Re = {} cavity",
            c.re, tol[0], tol[1], c.re
        ));
    }
    Ok(())
}

/// Runs the grid study for the cache and writes it atomically.
pub fn write_cache(re: f64, revision: &str) -> Result<CachedReference> {
    write_cache_from(&grid_study(re, &CACHE_GRIDS)?, revision)
}

/// Writes the cache from a study already run on `CACHE_GRIDS`.
pub fn write_cache_from(study: &GridStudy, revision: &str) -> Result<CachedReference> {
    let re = study.re;
    let ns: Vec<usize> = study.grids.iter().map(|g| g.solution.n).collect();
    if ns != CACHE_GRIDS {
        return Err(Error::Reference {
            path: cache_path(re),
            message: format!("cache needs grids {CACHE_GRIDS:?}, got {ns:?}"),
        });
    }
    // The cache holds the two finest grids' extrapolation at the middle grid's nodes.
    let mid = GridStudy {
        re,
        grids: study.grids[1..].to_vec(),
    };
    let (u, est_error_u) = mid.richardson(0);
    let (v, est_error_v) = mid.richardson(1);
    let c = CachedReference {
        re,
        grids: CACHE_GRIDS.to_vec(),
        u,
        v,
        est_error_u,
        est_error_v,
        revision: revision.into(),
    };
    let n = c.u.len() - 1;
    let mut s = String::new();
    s.push_str(
        "# sphbench finite-difference lid-driven cavity reference (src/reference/fd_cavity)\n",
    );
    s.push_str(&format!(
        "# solver = {SOLVER_VERSION}\n# re = {re}\n# grids = {CACHE_GRIDS:?}\n"
    ));
    s.push_str("# profile = Richardson extrapolation (p = 2) of the two finest grids, at the middle grid's nodes\n");
    s.push_str(&format!("# est_error_u = {est_error_u:e}\n# est_error_v = {est_error_v:e}\n# revision = {revision}\n"));
    let mut body = String::from("line,s,value\n");
    for (tag, vals) in [("u", &c.u), ("v", &c.v)] {
        for (k, val) in vals.iter().enumerate() {
            body.push_str(&format!("{tag},{},{val}\n", k as f64 / n as f64));
        }
    }
    s.push_str(&format!("# checksum = {}\n", checksum(re, &body)));
    s.push_str(&body);
    crate::output::write_atomic(&cache_path(re), s.as_bytes())?;
    Ok(c)
}

/// The cached reference for `re`, computed and written first if missing or stale (used by
/// `reference --report`, never by a run).
pub fn cached_reference(re: f64) -> Result<Option<CachedReference>> {
    // A cache that fails its checks is rebuilt here.
    if let Ok(Some(c)) = read_cache(re) {
        return Ok(Some(c));
    }
    write_cache(re, &crate::output::git_revision()).map(Some)
}

/// The reference for `re`: the cache if there is one, else the same Richardson
/// extrapolation of n = 128 and 256 solved in memory (nothing is written).
pub fn reference(re: f64) -> Result<CachedReference> {
    if let Some(c) = read_cache(re)? {
        return Ok(c);
    }
    let fine = &CACHE_GRIDS[1..];
    let study = grid_study(re, fine)?;
    let (u, est_error_u) = study.richardson(0);
    let (v, est_error_v) = study.richardson(1);
    Ok(CachedReference {
        re,
        grids: fine.to_vec(),
        u,
        v,
        est_error_u,
        est_error_v,
        revision: "solved in memory".into(),
    })
}
