//! The sphbench command line.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use sphbench::registry::{self, Family};
use sphbench::run::{run, Progress, RunRequest};
use sphbench::scene::Scene;
use sphbench::variant;

#[derive(Parser)]
#[command(name = "sphbench", version, about = "Verification and benchmarking harness for weakly-compressible SPH")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one variant on one scene and write summary.json, centreline CSVs and SVG figures.
    Run {
        #[arg(long, value_enum)]
        scene: Scene,
        /// Variant name (a file in variants/) or path to a variant TOML file.
        #[arg(long, default_value = "paper")]
        variant: String,
        /// Fluid particles per side.
        #[arg(long, default_value_t = 40)]
        nx: usize,
        /// Override the scene's Reynolds number (U L / nu > 0).
        #[arg(long)]
        re: Option<f64>,
        /// Output folder (created or replaced whole).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List every component and variant with a one-line description and citation.
    List,
}

fn progress_bar(label: String) -> ProgressBar {
    let pb = ProgressBar::new(1000);
    pb.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% of t_max  {msg}  ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_prefix(label);
    pb
}

fn observer(pb: &ProgressBar) -> impl FnMut(Progress) + '_ {
    move |p: Progress| {
        pb.set_position((1000.0 * p.time / p.t_max).min(1000.0) as u64);
        let r = p.residual.map(|r| format!("steady residual {r:.2e}")).unwrap_or_default();
        pb.set_message(format!("step {} {r}", p.step));
    }
}

fn cmd_run(scene: Scene, variant_arg: &str, nx: usize, re: Option<f64>, out: Option<PathBuf>) -> Result<()> {
    let variant = variant::load(variant_arg).with_context(|| format!("loading variant '{variant_arg}'"))?;
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/{}-{}-nx{nx}", scene.name(), variant.name)));
    let req = RunRequest { scene, variant, nx, reynolds: re };
    let pb = progress_bar(format!("{} nx={nx}", scene.name()));
    let res = run(&req, &mut observer(&pb)).with_context(|| format!("running {} with variant '{variant_arg}'", scene.name()))?;
    pb.finish_and_clear();
    let dir = sphbench::report::run_output::write_run(&out, &res).with_context(|| format!("writing {}", out.display()))?;
    let e = &res.errors;
    let f = |x: Option<f64>| x.map(|v| format!("{v:.4e}")).unwrap_or_else(|| "n/a".into());
    println!(
        "{} {} nx={} : {} after {} steps (t = {:.4} time units, {:.1} s wall); errors: field {} u {} v {}; written to {}",
        res.scene.name(),
        res.variant,
        res.nx,
        res.termination.label(),
        res.steps,
        res.simulated_time_scaled,
        res.wall_seconds,
        f(e.field_rms),
        f(e.u_rms),
        f(e.v_rms),
        dir.display()
    );
    if let sphbench::run::Termination::Failed { reason } = &res.termination {
        anyhow::bail!("the run went unstable: {reason}");
    }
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
    for s in Scene::ALL {
        println!("  {}", s.name());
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
        Command::Run { scene, variant, nx, re, out } => cmd_run(scene, &variant, nx, re, out),
        Command::List => cmd_list(),
    };
    if let Err(e) = r {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
