//! The sphbench command line.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use sphbench::executor::Progress;
use sphbench::registry::{self, Family};
use sphbench::run::{run, RunRequest};
use sphbench::variant;

#[derive(Parser)]
#[command(
    name = "sphbench",
    version,
    about = "Verification and benchmarking harness for weakly-compressible SPH"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one variant on one scene and write summary.json, centreline CSVs and SVG figures.
    Run {
        /// The problem (`sphbench list` shows them).
        #[arg(long)]
        scene: String,
        /// Variant name (a file in variants/) or path to a variant TOML file.
        #[arg(long, default_value = "paper")]
        variant: String,
        /// Fluid particles per side.
        #[arg(long, default_value_t = 40)]
        nx: usize,
        /// Override the scene's Reynolds number (U L / nu > 0).
        #[arg(long, allow_negative_numbers = true)]
        re: Option<f64>,
        /// Output folder: created, or replaced whole if sphbench wrote it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing output folder that sphbench did not write.
        #[arg(long)]
        force: bool,
    },
    /// Solve the cavity with the finite-difference reference solver.
    Reference {
        /// Reynolds number U L / nu (>= 0; 0 is Stokes flow).
        #[arg(long, allow_negative_numbers = true)]
        re: Option<f64>,
        /// Cells per side (even, >= 8).
        #[arg(long, default_value_t = 128)]
        n: usize,
        /// Output folder: created, or replaced whole if sphbench wrote it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing output folder that sphbench did not write.
        #[arg(long)]
        force: bool,
        /// Instead of one solve: the full study (Re = 0, 1, 100, 400, 1000 on n = 64, 128, 256),
        /// reports/reference.md and the caches in reference_data/.
        #[arg(long, conflicts_with_all = ["re", "out"])]
        report: bool,
    },
    /// Run the variants on the three scenes at several resolutions and the h/dx sweep; write
    /// reports/convergence.md, convergence.csv, hdx_sweep.csv and SVG figures.
    Convergence {
        /// The matrix at nx = 20, 40, 60 and the sweep at nx = 20, 40 only; without it the
        /// study adds nx = 80 on stokes-mms for every variant, nx = 80 and 100 on the cavities
        /// for `paper` and `recommended`, and nx = 60 to the sweep.
        #[arg(long)]
        quick: bool,
        /// Comma-separated variant names or paths (default: every file in variants/).
        #[arg(long, value_delimiter = ',')]
        variants: Option<Vec<String>>,
        /// Output folder (created, or one sphbench wrote before).
        #[arg(long, default_value = "reports")]
        out: PathBuf,
        /// Write into an existing folder that sphbench did not create.
        #[arg(long)]
        force: bool,
    },
    /// List every component and variant with a one-line description and citation.
    List,
}

/// Runs a study of `total` runs under one progress bar: the prefix names the current run,
/// the bar advances by each run's simulated time over its cap.
fn with_study_bar<T>(
    label: &str,
    total: usize,
    study: impl FnOnce(
        &mut dyn FnMut(usize, usize, &str),
        &mut dyn FnMut(Progress),
    ) -> sphbench::error::Result<T>,
) -> Result<T> {
    let bar = progress_bar(label.into());
    bar.set_length(total as u64 * 1000);
    let base = std::cell::Cell::new(0u64);
    let out = study(
        &mut |k, n, name| {
            base.set(k as u64 * 1000);
            bar.set_prefix(format!("[{}/{n}] {name}", k + 1));
        },
        &mut |p: Progress| {
            bar.set_position(base.get() + (1000.0 * p.time / p.t_max).min(1000.0) as u64);
        },
    )?;
    bar.finish_and_clear();
    Ok(out)
}

fn progress_bar(label: String) -> ProgressBar {
    let pb = ProgressBar::new(1000);
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {percent:>3}% of t_max  {msg}  ({elapsed})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_prefix(label);
    pb
}

fn observer(pb: &ProgressBar) -> impl FnMut(Progress) + '_ {
    move |p: Progress| {
        pb.set_position((1000.0 * p.time / p.t_max).min(1000.0) as u64);
        let r = p
            .residual
            .map(|r| format!("steady residual {r:.2e}"))
            .unwrap_or_default();
        pb.set_message(format!("step {} {r}", p.step));
    }
}

fn cmd_run(
    scene: &str,
    variant_arg: &str,
    nx: usize,
    re: Option<f64>,
    out: Option<PathBuf>,
    force: bool,
) -> Result<()> {
    let variant =
        variant::load(variant_arg).with_context(|| format!("loading variant '{variant_arg}'"))?;
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/{scene}-{}-nx{nx}", variant.name)));
    // Checked (and staged) before any work, so a bad --out costs nothing.
    let stage = sphbench::output::StagedDir::new(&out, force)?;
    let mut req = RunRequest::new(scene, variant, nx)?;
    req.reynolds = re;
    let pb = progress_bar(format!("{scene} nx={nx}"));
    let res = run(&req, &mut observer(&pb))
        .with_context(|| format!("running {scene} with variant '{variant_arg}'"))?;
    pb.finish_and_clear();
    sphbench::report::run_output::write_run(stage.path(), &res)
        .with_context(|| format!("writing {}", out.display()))?;
    let failed = matches!(
        res.termination,
        sphbench::executor::Termination::Failed { .. }
    );
    // A failed run never replaces a previous output.
    let dir = if failed && stage.target_exists() {
        drop(stage);
        format!(
            "nothing written: the previous output in {} was left untouched",
            out.display()
        )
    } else {
        let d = stage
            .commit()
            .with_context(|| format!("writing {}", out.display()))?;
        format!("written to {}", d.display())
    };
    let e = &res.errors;
    let f = |x: Option<f64>| {
        x.map(|v| format!("{v:.4e}"))
            .unwrap_or_else(|| "n/a".into())
    };
    println!(
        "{} {} nx={} : {} after {} steps (t = {:.4} time units, {:.1} s wall); errors: field {} u {} v {}; {}",
        res.scene,
        res.variant,
        res.nx,
        res.termination.label(),
        res.steps,
        res.simulated_time_scaled,
        res.wall_seconds,
        f(e.field_rms),
        f(e.u_rms),
        f(e.v_rms),
        dir
    );
    if let sphbench::executor::Termination::Failed { reason } = &res.termination {
        anyhow::bail!("the run went unstable: {reason}");
    }
    Ok(())
}

fn cmd_reference(re: f64, n: usize, out: Option<PathBuf>, force: bool) -> Result<()> {
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/reference-re{re}-n{n}")));
    let stage = sphbench::output::StagedDir::new(&out, force)?;
    use sphbench::reference::fd_cavity;
    use std::fmt::Write as _;
    let sol = fd_cavity::solve(n, re, Default::default())
        .with_context(|| format!("finite-difference solve at Re = {re}, n = {n}"))?;
    // Grid study n/4, n/2, n when those grids are valid (even, >= 8).
    let grids: Vec<usize> = [n / 4, n / 2]
        .into_iter()
        .filter(|&g| g >= 8 && g % 2 == 0 && g * (n / g) == n)
        .collect();
    let mut studies = Vec::new();
    for &g in &grids {
        studies.push(fd_cavity::solve(g, re, Default::default())?);
    }
    studies.push(sol.clone());
    let p = stage.path();
    let csv = |rows: Vec<(f64, f64)>, a: &str, b: &str| {
        let mut s = format!("{a},{b}\n");
        for (x, y) in rows {
            let _ = writeln!(s, "{x},{y}");
        }
        s
    };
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
    let study = fd_cavity::cache::GridStudy {
        re,
        grids: studies
            .into_iter()
            .map(|solution| fd_cavity::cache::GridResult {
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
                String::new()
            } else {
                let (a, b) = (study.line_on_coarse(k - 1, w), study.line_on_coarse(k, w));
                let d = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>()
                    / a.len() as f64)
                    .sqrt();
                format!("{d:e}")
            }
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
    let ghia = if re.fract() == 0.0 && sphbench::reference::ghia::RE.contains(&(re as u32)) {
        let c = sphbench::study::reference::compare_with_ghia(&sol, re as u32)?;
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
    let dir = stage.commit()?;
    println!("FD cavity Re = {re}, n = {n}: {:.2} s, {} Newton iterations, vortex ({x:.4}, {y:.4}) psi = {psi:.6}; deviation from Ghia: {ghia}; written to {}", sol.seconds, sol.residuals.len() - 1, dir.display());
    Ok(())
}

fn cmd_reference_report() -> Result<()> {
    sphbench::output::claim_dir(std::path::Path::new("reports"), false)?;
    let grids = sphbench::reference::fd_cavity::cache::CACHE_GRIDS;
    let mut cases = Vec::new();
    let pb = ProgressBar::new(5);
    for re in [0.0, 1.0, 100.0, 400.0, 1000.0] {
        pb.set_message(format!("Re = {re}"));
        cases.push(
            sphbench::study::reference::run_case(re, &grids)
                .with_context(|| format!("grid study at Re = {re}"))?,
        );
        pb.inc(1);
    }
    pb.finish_and_clear();
    let rev = sphbench::output::git_revision();
    sphbench::report::reference_md::write(
        std::path::Path::new("reports"),
        &cases,
        "cargo run --release -- reference --report",
        &rev,
        &sphbench::output::environment(),
    )?;
    println!("wrote reports/reference.md and the caches reference_data/fd_cavity_re1.csv, fd_cavity_re100.csv");
    Ok(())
}

fn cmd_convergence(
    quick: bool,
    names: Option<Vec<String>>,
    out: &std::path::Path,
    force: bool,
) -> Result<()> {
    sphbench::output::claim_dir(out, force)?;
    // Read the revision before anything is written (a rewritten tracked file reads as dirty).
    let env = sphbench::output::environment();
    use sphbench::study::convergence::{run_study, table, StudySpec};
    use sphbench::study::hdx_sweep::{self, SweepSpec};
    use sphbench::table::write_csv;
    let names: Vec<String> = match names {
        Some(n) => n,
        None => variant::all_paths()
            .iter()
            .map(|p| p.to_string_lossy().into_owned())
            .collect(),
    };
    anyhow::ensure!(
        !names.is_empty(),
        "no variants given and none found in variants/"
    );
    let variants = names
        .iter()
        .map(|n| variant::load(n).with_context(|| format!("loading variant '{n}'")))
        .collect::<Result<Vec<_>>>()?;
    // Resolve the FD references first, so a missing one fails before any SPH run.
    let fd100 = Some(
        sphbench::reference::fd_cavity::reference(100.0)
            .context("finite-difference reference at Re = 100")?,
    );
    sphbench::reference::fd_cavity::reference(1.0)
        .context("finite-difference reference at Re = 1")?;
    let scenes = sphbench::problem::names();
    let spec = if quick {
        StudySpec::quick(scenes, variants)
    } else {
        StudySpec::full(scenes, variants)
    };
    // The sweep's base: `recommended` if it is among the variants, else the first.
    let base = spec
        .variants
        .iter()
        .find(|v| v.name == "recommended")
        .unwrap_or(&spec.variants[0])
        .clone();
    let sweep_spec = SweepSpec::new(base, quick);
    let t0 = std::time::Instant::now();
    let runs = with_study_bar("run", spec.len(), |on_run, on_progress| {
        run_study(&spec, on_run, on_progress)
    })?;
    let sweep = with_study_bar("sweep", sweep_spec.len(), |on_run, on_progress| {
        hdx_sweep::run_sweep(&sweep_spec, on_run, on_progress)
    })?;
    let df = table(&runs)?;
    write_csv(&df, &out.join("convergence.csv")).context("writing convergence.csv")?;
    let sw = hdx_sweep::table(&sweep)?;
    write_csv(&sw, &out.join("hdx_sweep.csv")).context("writing hdx_sweep.csv")?;
    let fd_vs_ghia = fd100.map(|fd| {
        let rms = |pts: Vec<sphbench::reference::ghia::RefPoint>, f: &dyn Fn(f64) -> f64| {
            let d: Vec<f64> = pts
                .iter()
                .filter(|p| p.in_norm)
                .map(|p| f(p.s) - p.value)
                .collect();
            (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
        };
        (
            rms(
                sphbench::reference::ghia::u_vertical(100).unwrap_or_default(),
                &|y| fd.u_at(y),
            ),
            rms(
                sphbench::reference::ghia::v_horizontal(100).unwrap_or_default(),
                &|x| fd.v_at(x),
            ),
        )
    });
    let command = format!(
        "cargo run --release -- convergence{}",
        if quick { " --quick" } else { "" }
    );
    let paper = spec
        .variants
        .iter()
        .find(|v| v.name == "paper")
        .unwrap_or(&spec.variants[0]);
    let balances = ["cavity-re1", "cavity-re100"]
        .into_iter()
        .filter_map(|s| {
            sphbench::run::initial_balance(s, paper, 40)
                .transpose()
                .map(|b| b.map(|b| (s, b)))
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    sphbench::report::markdown::write(out, &runs, &sweep, &balances, fd_vs_ghia, &command, &env)
        .context("writing convergence.md")?;
    let failed = runs
        .iter()
        .filter(|r| r.termination.label() == "failed")
        .count();
    println!(
        "{} runs ({failed} failed) and {} sweep runs in {:.0} s; wrote {}/convergence.md, convergence.csv and hdx_sweep.csv",
        runs.len(),
        sweep.len(),
        t0.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

fn cmd_list() -> Result<()> {
    for fam in Family::ALL {
        println!("{}:", fam.key());
        for c in registry::COMPONENTS.iter().filter(|c| c.family == fam) {
            println!("  {:<18} {}  [{}]", c.name, c.summary, c.citation);
        }
    }
    println!("scenes:");
    for p in sphbench::problem::PROBLEMS {
        let (lo, hi) = p.reynolds_range();
        println!(
            "  {:<18} {} [Re = {}; --re in [{}, {}]]",
            p.name(),
            p.summary(),
            sphbench::error::short(p.reynolds()),
            sphbench::error::short(lo),
            sphbench::error::short(hi)
        );
    }
    println!("variants:");
    for p in variant::all_paths() {
        match variant::load(&p.to_string_lossy()) {
            Ok(v) => println!("  {:<18} {}", v.name, v.description),
            Err(e) => println!("  {:<18} INVALID: {e}", p.display()),
        }
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Run {
            scene,
            variant,
            nx,
            re,
            out,
            force,
        } => cmd_run(&scene, &variant, nx, re, out, force),
        Command::List => cmd_list(),
        Command::Convergence {
            quick,
            variants,
            out,
            force,
        } => cmd_convergence(quick, variants, &out, force),
        Command::Reference {
            re,
            n,
            out,
            force,
            report,
        } => {
            if report {
                cmd_reference_report()
            } else {
                match re {
                    Some(re) => cmd_reference(re, n, out, force),
                    None => Err(anyhow::anyhow!("--re is required (or use --report)")),
                }
            }
        }
    };
    if let Err(e) = r {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
