//! The finite-difference reference study: grid convergence, comparison with Ghia, timing.

use crate::reference::fd_cavity::{self, cache::GridStudy, interp_cubic};
use crate::reference::ghia;

/// Deviation of an FD solution from Ghia at Ghia's interior points: (max, rms) for u and v,
/// and the point-by-point rows (line, s, ghia, fd).
#[derive(Clone, Debug)]
pub struct GhiaComparison {
    pub u_max: f64,
    pub u_rms: f64,
    pub v_max: f64,
    pub v_rms: f64,
    pub rows: Vec<(&'static str, f64, f64, f64)>,
}

pub fn compare_with_ghia(sol: &fd_cavity::FdSolution, re: u32) -> crate::Result<GhiaComparison> {
    let u: Vec<f64> = sol.u_centerline().iter().map(|p| p.1).collect();
    let v: Vec<f64> = sol.v_centerline().iter().map(|p| p.1).collect();
    let mut rows = Vec::new();
    let mut stats = [(0.0f64, 0.0f64, 0usize); 2];
    for (k, (tag, pts, line)) in [
        ("u", ghia::u_vertical(re)?, &u),
        ("v", ghia::v_horizontal(re)?, &v),
    ]
    .into_iter()
    .enumerate()
    {
        for p in pts.iter().filter(|p| p.in_norm) {
            let fd = interp_cubic(line, p.s);
            let d = (fd - p.value).abs();
            stats[k].0 = stats[k].0.max(d);
            stats[k].1 += d * d;
            stats[k].2 += 1;
            rows.push((tag, p.s, p.value, fd));
        }
    }
    let rms = |s: (f64, f64, usize)| (s.1 / s.2.max(1) as f64).sqrt();
    Ok(GhiaComparison {
        u_max: stats[0].0,
        u_rms: rms(stats[0]),
        v_max: stats[1].0,
        v_rms: rms(stats[1]),
        rows,
    })
}

/// One Reynolds number of the study.
pub struct ReferenceCase {
    pub re: f64,
    pub study: GridStudy,
    pub ghia: Option<GhiaComparison>,
}

pub fn run_case(re: f64, grids: &[usize]) -> crate::Result<ReferenceCase> {
    let study = fd_cavity::grid_study(re, grids)?;
    let ghia = if ghia::RE.contains(&(re as u32)) && re.fract() == 0.0 {
        Some(compare_with_ghia(
            &study.grids[study.grids.len() - 1].solution,
            re as u32,
        )?)
    } else {
        None
    };
    Ok(ReferenceCase { re, study, ghia })
}
