//! `sphbench reference`: one finite-difference solve, or the whole reference study.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use indicatif::ProgressBar;

use super::{OutArgs, Stdout};
use crate::output::StagedDir;
use crate::reference::fd_cavity::{self, cache};

#[derive(Args, Clone, Debug)]
pub struct ReferenceArgs {
    /// Reynolds number U L / ν (0 ≤ Re ≤ 5000; 0 is Stokes flow).
    #[arg(long, allow_hyphen_values = true)]
    pub re: Option<f64>,
    /// Cells per side (even, 8 ≤ n ≤ 1024).
    #[arg(long, default_value_t = 128)]
    pub n: usize,
    #[command(flatten)]
    pub out: OutArgs,
    /// Instead of one solve: the full study (Re = 0, 1, 100, 400, 1000 on n = 64, 128, 256),
    /// reports/reference.md and the caches in reference_data/.
    #[arg(long, conflicts_with_all = ["re", "out"])]
    pub report: bool,
}

pub fn run(a: ReferenceArgs) -> Result<()> {
    if a.report {
        return report();
    }
    let re = a.re.context("--re is required (or use --report)")?;
    anyhow::ensure!(
        (0.0..=5000.0).contains(&re),
        "invalid value for re = {} (allowed: 0 ≤ Re ≤ 5000)",
        crate::error::short(re)
    );
    let n = a.n;
    anyhow::ensure!(
        n <= 1024,
        "invalid value for n = {n} (allowed: even, 8 ≤ n ≤ 1024)"
    );
    let out = a
        .out
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/reference-re{re}-n{n}")));
    let stage = StagedDir::new(&out, a.out.force)?;
    let sol = fd_cavity::solve(n, re, Default::default())
        .with_context(|| format!("finite-difference solve at Re = {re}, n = {n}"))?;
    // Grid study n/4, n/2, n when those grids are valid (even, >= 8).
    let mut grids: Vec<fd_cavity::FdSolution> = Vec::new();
    for g in [n / 4, n / 2]
        .into_iter()
        .filter(|&g| g >= 8 && g % 2 == 0 && g * (n / g) == n)
    {
        grids.push(fd_cavity::solve(g, re, Default::default())?);
    }
    grids.push(sol.clone());
    write_solution(stage.path(), &sol, grids, re, n)
        .with_context(|| format!("writing {}", out.display()))?;
    let dir = stage
        .commit()
        .with_context(|| format!("writing {}", out.display()))?;
    let (x, y, psi) = sol.primary_vortex();
    Stdout.line(&format!(
        "FD cavity Re = {re}, n = {n}: {:.2} s, {} Newton iterations, vortex ({x:.4}, {y:.4}) psi = {psi:.6}; written to {}",
        sol.seconds,
        sol.residuals.len() - 1,
        dir.display()
    ))
}

fn csv(rows: Vec<(f64, f64)>, a: &str, b: &str) -> String {
    let mut s = format!("{a},{b}\n");
    for (x, y) in rows {
        let _ = writeln!(s, "{x},{y}");
    }
    s
}

/// centerline_u.csv, centerline_v.csv, newton_residuals.csv, grid_convergence.csv and
/// summary.json of one solve and its coarser grids.
fn write_solution(
    p: &Path,
    sol: &fd_cavity::FdSolution,
    grids: Vec<fd_cavity::FdSolution>,
    re: f64,
    n: usize,
) -> Result<()> {
    std::fs::write(
        p.join("centerline_u.csv"),
        csv(sol.u_centerline(), "y", "u"),
    )?;
    std::fs::write(
        p.join("centerline_v.csv"),
        csv(sol.v_centerline(), "x", "v"),
    )?;
    let mut hist = String::from("iteration,re,residual\n");
    for (k, (r, res)) in sol.residuals.iter().enumerate() {
        let _ = writeln!(hist, "{k},{r},{res:e}");
    }
    std::fs::write(p.join("newton_residuals.csv"), hist)?;
    let study = cache::GridStudy {
        re,
        grids: grids
            .into_iter()
            .map(|solution| cache::GridResult {
                solution,
                peak_rss_mib: None,
            })
            .collect(),
    };
    let mut conv = String::from("n,u_rms_change,v_rms_change,order_u,order_v\n");
    let (ou, ov) = (study.observed_orders(0), study.observed_orders(1));
    for (k, g) in study.grids.iter().enumerate() {
        let ch = |w: usize| {
            if k == 0 {
                return String::new();
            }
            let (a, b) = (study.line_on_coarse(k - 1, w), study.line_on_coarse(k, w));
            let d = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64)
                .sqrt();
            format!("{d:e}")
        };
        let ord = |o: &Vec<f64>| {
            if k >= 2 {
                format!("{}", o[k - 2])
            } else {
                String::new()
            }
        };
        let _ = writeln!(
            conv,
            "{},{},{},{},{}",
            g.solution.n,
            ch(0),
            ch(1),
            ord(&ou),
            ord(&ov)
        );
    }
    std::fs::write(p.join("grid_convergence.csv"), conv)?;
    let (x, y, psi) = sol.primary_vortex();
    let ghia = if re.fract() == 0.0 && crate::reference::ghia::RE.contains(&(re as u32)) {
        let c = crate::study::reference::compare_with_ghia(sol, re as u32)?;
        serde_json::json!({"u_max": c.u_max, "u_rms": c.u_rms, "v_max": c.v_max, "v_rms": c.v_rms})
    } else {
        serde_json::Value::Null
    };
    let summary = serde_json::json!({
        "re": re, "n": n, "seconds": sol.seconds, "newton_iterations": sol.residuals.len() - 1,
        "vortex": {"x": x, "y": y, "psi": psi}, "deviation_from_ghia": ghia,
    });
    std::fs::write(
        p.join("summary.json"),
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    Ok(())
}

/// The Reynolds numbers the cavity problems run at, whose caches the report writes.
const CACHED_RE: [f64; 4] = [1.0, 100.0, 400.0, 1000.0];

fn report() -> Result<()> {
    let reports = Path::new("reports");
    crate::output::claim_dir(reports, false)?;
    let env = crate::output::environment();
    let grids = cache::CACHE_GRIDS;
    let mut cases = Vec::new();
    let pb = ProgressBar::new(5);
    for re in [0.0, 1.0, 100.0, 400.0, 1000.0] {
        pb.set_message(format!("Re = {re}"));
        cases.push(
            crate::study::reference::run_case(re, &grids)
                .with_context(|| format!("grid study at Re = {re}"))?,
        );
        pb.inc(1);
    }
    pb.finish_and_clear();
    let rev = crate::output::git_revision();
    let caches = cases
        .iter()
        .filter(|c| CACHED_RE.contains(&c.re))
        .map(|c| cache::write_cache_from(&c.study, &rev))
        .collect::<crate::Result<Vec<_>>>()?;
    crate::report::reference_md::write(
        reports,
        &cases,
        &caches,
        "cargo run --release -- reference --report",
        &env,
    )?;
    Stdout.line(
        "wrote reports/reference.md and the caches reference_data/fd_cavity_re{1,100,400,1000}.csv",
    )
}
