//! `sphbench run`: one variant on one problem.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::{progress_bar, OutArgs, Stdout};
use crate::driver::Progress;
use crate::output::StagedDir;
use crate::run::{run as run_one, RunOptions, RunRequest, Status};

#[derive(Args, Clone, Debug)]
pub struct RunArgs {
    /// The problem (`sphbench list` shows them).
    #[arg(long)]
    pub scene: String,
    /// Variant name or path to a variant file, optionally with overrides:
    /// recommended+viscosity=monaghan+h_over_dx=1.6.
    #[arg(long, default_value = "paper")]
    pub variant: String,
    /// Fluid particles per side (across the channel for channels).
    #[arg(long, default_value_t = 40)]
    pub nx: usize,
    /// The problem's Reynolds number, within its range.
    #[arg(long, allow_hyphen_values = true)]
    pub re: Option<f64>,
    /// A fixed end time, in the problem's time unit (L/U, or L²/ν for the Stokes and channel
    /// problems).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Acoustic CFL number cΔt/h (the variant key `cfl`).
    #[arg(long, allow_hyphen_values = true)]
    pub cfl: Option<f64>,
    /// Fourier number νΔt/h² (the variant key `fourier`).
    #[arg(long, allow_hyphen_values = true)]
    pub fourier: Option<f64>,
    /// Sound speed as c/U (the variant key `c_over_u`).
    #[arg(long, allow_hyphen_values = true)]
    pub c_over_u: Option<f64>,
    /// h/Δx (the variant key `h_over_dx`).
    #[arg(long, allow_hyphen_values = true)]
    pub h_over_dx: Option<f64>,
    /// Random initial displacement of ε·Δx along each axis (0 ≤ ε ≤ 0.5).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub perturb: f64,
    /// Seed of the perturbation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A fixed time step in the problem's time unit, overriding the step rule.
    #[arg(long, allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// The null test: stop every moving wall (the fluid must stay at rest).
    #[arg(long)]
    pub at_rest: bool,
    /// The most steps the run may take.
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Threads for this run (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub out: OutArgs,
}

fn finite(key: &str, x: f64, lo: f64, hi: f64) -> Result<f64> {
    anyhow::ensure!(
        x.is_finite() && (lo..=hi).contains(&x),
        "invalid value for {key}: {} (allowed: [{}, {}])",
        crate::error::short(x),
        crate::error::short(lo),
        crate::error::short(hi)
    );
    Ok(x)
}

impl RunArgs {
    /// The variant spec with the stress flags as overrides.
    pub fn variant_spec(&self) -> String {
        let mut s = self.variant.clone();
        for (key, v) in [
            ("h_over_dx", self.h_over_dx),
            ("c_over_u", self.c_over_u),
            ("cfl", self.cfl),
            ("fourier", self.fourier),
        ] {
            if let Some(v) = v {
                s.push_str(&format!("+{key}={v:e}"));
            }
        }
        s
    }

    pub fn options(&self) -> Result<RunOptions> {
        Ok(RunOptions {
            reynolds: self.re,
            t_end: self
                .t_end
                .map(|t| finite("t-end", t, 1e-9, 1e6))
                .transpose()?,
            perturbation: finite("perturb", self.perturb, 0.0, 0.5)?,
            seed: self.seed,
            dt: self.dt.map(|d| finite("dt", d, 1e-12, 1e3)).transpose()?,
            max_steps: self.max_steps,
        })
    }
}

pub fn run(a: RunArgs) -> Result<()> {
    let spec = a.variant_spec();
    let variant =
        crate::variant::load(&spec).with_context(|| format!("loading variant '{spec}'"))?;
    let nx = a.nx;
    let out = a
        .out
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/{}-{}-nx{nx}", a.scene, variant.name)));
    let mut req = RunRequest::new(&a.scene, variant, nx)?;
    req.options = a.options()?;
    // Checked (and staged) before any work, so a bad --out costs nothing.
    let stage = StagedDir::new(&out, a.out.force)?;
    let pb = progress_bar(format!("{} nx={nx}", a.scene));
    let mut observer = |p: Progress| {
        pb.set_position((1000.0 * p.time / p.t_max).min(1000.0) as u64);
        let r = p
            .residual
            .map(|r| format!("window change {r:.2e} U"))
            .unwrap_or_default();
        pb.set_message(format!("step {} {r}", p.step));
    };
    let threads = a.threads.unwrap_or(0);
    anyhow::ensure!(
        threads <= 1024,
        "invalid value for threads: {threads} (allowed: 1..=1024)"
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the thread pool")?;
    let res = pool
        .install(|| -> crate::Result<crate::run::RunResult> {
            if !a.at_rest {
                return run_one(&req, &mut observer);
            }
            let mut case = crate::problem::case(req.problem, req.nx, req.options.reynolds)?;
            crate::study::stability::make_null(&mut case);
            crate::run::run_case(&case, &req.variant, &req.options, &mut observer)
        })
        .with_context(|| format!("running {} with variant '{spec}'", a.scene))?;
    pb.finish_and_clear();
    crate::report::run_output::write_run(stage.path(), &res)
        .with_context(|| format!("writing {}", out.display()))?;
    let failed = res.status == Status::Failed;
    // A failed run never replaces a previous output.
    let place = if failed && stage.target_exists() {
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
    let transient = res
        .checkpoints
        .last()
        .map(|c| format!("; at t = {:.3}: L2 {:.4e}, Linf {:.4e}", c.t, c.l2, c.linf))
        .unwrap_or_default();
    Stdout.line(&format!(
        "{} {} nx={} : {} after {} steps (t = {:.4} time units, {:.1} s wall); errors: field {} u {} v {}{transient}; {place}",
        res.scene,
        res.variant,
        res.nx,
        res.status.label(),
        res.steps,
        res.simulated_time_scaled,
        res.wall_seconds,
        f(e.field_rms),
        f(e.u_rms),
        f(e.v_rms),
    ))?;
    if failed {
        anyhow::bail!("the run went unstable: {}", res.reason);
    }
    Ok(())
}
