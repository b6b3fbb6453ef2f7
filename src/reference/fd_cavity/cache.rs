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

/// Reads the cache for `re`; None when missing or written by another solver version or grid set.
pub fn read_cache(re: f64) -> Result<Option<CachedReference>> {
    let path = cache_path(re);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let bad = |m: &str| Error::Reference {
        path: path.clone(),
        message: m.to_string(),
    };
    let meta = |key: &str| {
        text.lines()
            .filter_map(|l| l.strip_prefix("# "))
            .find_map(|l| l.strip_prefix(&format!("{key} = ")).map(str::to_string))
    };
    let grids = format!("{CACHE_GRIDS:?}");
    if meta("solver").as_deref() != Some(SOLVER_VERSION)
        || meta("re").and_then(|r| r.parse::<f64>().ok()) != Some(re)
        || meta("grids").as_deref() != Some(grids.as_str())
    {
        return Ok(None);
    }
    let num = |k: &str| {
        meta(k)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(&format!("missing or non-finite {k}")))
    };
    let (mut u, mut v) = (Vec::new(), Vec::new());
    for l in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        // A NaN or an infinity is a corrupt cache, not a reference value.
        let val = f
            .get(2)
            .and_then(|x| x.parse::<f64>().ok())
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(&format!("bad row '{l}' (a finite number is required)")))?;
        match f[0] {
            "u" => u.push(val),
            "v" => v.push(val),
            _ => return Err(bad(&format!("bad line tag in '{l}'"))),
        }
    }
    if u.len() < 5 || u.len() != v.len() {
        return Err(bad(
            "u and v profiles must have the same number (>= 5) of points",
        ));
    }
    Ok(Some(CachedReference {
        re,
        grids: CACHE_GRIDS.to_vec(),
        u,
        v,
        est_error_u: num("est_error_u")?,
        est_error_v: num("est_error_v")?,
        revision: meta("revision").unwrap_or_default(),
    }))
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
    s.push_str("line,s,value\n");
    for (tag, vals) in [("u", &c.u), ("v", &c.v)] {
        for (k, val) in vals.iter().enumerate() {
            s.push_str(&format!("{tag},{},{val}\n", k as f64 / n as f64));
        }
    }
    crate::output::write_atomic(&cache_path(re), s.as_bytes())?;
    Ok(c)
}

/// The cached reference for `re`, computed and written first if missing or stale (used by
/// `reference --report`, never by a run).
pub fn cached_reference(re: f64) -> Result<Option<CachedReference>> {
    if let Some(c) = read_cache(re)? {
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
