//! `sphbench run`: one variant on one problem.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::{progress_bar, OutArgs, Stdout};
use crate::driver::{Observer, Progress};
use crate::executor::Executor;
use crate::output::StagedDir;
use crate::problem::Case;
use crate::report::vtk;
use crate::run::{RunOptions, RunRequest, RunResult, Status};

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
    #[arg(long, allow_hyphen_values = true, default_value_t = 40)]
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
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub seed: u64,
    /// A fixed time step in the problem's time unit, overriding the step rule.
    #[arg(long, allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// The null test: stop every moving wall (the fluid must stay at rest).
    #[arg(long)]
    pub at_rest: bool,
    /// The most steps the run may take.
    #[arg(long, allow_hyphen_values = true)]
    pub max_steps: Option<u64>,
    /// Write the particle fields for ParaView: vtk/*.vtu and particles.pvd in the output.
    #[arg(long)]
    pub vtk: bool,
    /// With --vtk: a frame every K steps (besides the checkpoints and the end).
    #[arg(
        long,
        allow_hyphen_values = true,
        requires = "vtk",
        default_value_t = 100
    )]
    pub every: u64,
    /// Start from the end state (state.csv) of an earlier run of the same problem in this
    /// folder, usually at half the resolution: a warm start.
    #[arg(long, conflicts_with = "cold")]
    pub warm_from: Option<PathBuf>,
    /// Run from rest even where the case is reached by grid sequencing (the cavities at
    /// Re > 10 from nx = 80 on: nx/4 or nx/2 first, each level starting from the one below).
    #[arg(long)]
    pub cold: bool,
    /// Threads for this run (default: all cores).
    #[arg(long, allow_hyphen_values = true)]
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
            warm: None,
            cold: self.cold,
        })
    }
}

pub fn run(a: RunArgs) -> Result<()> {
    let spec = a.variant_spec();
    let variant =
        crate::variant::load(&spec).with_context(|| format!("loading variant '{spec}'"))?;
    let nx = a.nx;
    let mut req = RunRequest::new(&a.scene, variant, nx)?;
    req.options = a.options()?;
    if let Some(dir) = &a.warm_from {
        let state = crate::run::WarmState::read(&dir.join("state.csv"))
            .with_context(|| format!("reading the warm start in {}", dir.display()))?;
        anyhow::ensure!(
            state.scene == req.problem.name(),
            "{} holds a state of {}, not of {}",
            dir.display(),
            state.scene,
            req.problem.name()
        );
        req.options.warm = Some(std::sync::Arc::new(state));
    }
    anyhow::ensure!(
        a.every >= 1,
        "invalid value for every: 0 (a frame every K ≥ 1 steps)"
    );
    let threads = a.threads.unwrap_or(0);
    anyhow::ensure!(
        threads <= super::MAX_THREADS,
        "invalid value for threads: {threads} (allowed: 1..={})",
        super::MAX_THREADS
    );
    // The default folder is made of checked names only (a description or a path never
    // reaches it).
    let out = a.out.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(crate::output::sanitized(&format!(
            "{}-{}-nx{nx}",
            req.problem.name(),
            req.variant.name
        )))
    });
    let mut case = crate::problem::case(req.problem, req.nx, req.options.reynolds)?;
    if a.at_rest {
        crate::study::stability::make_null(&mut case)?;
    }
    // Checked (and staged) before any work, so a bad --out costs nothing.
    let stage = StagedDir::new(&out, a.out.force)?;
    let pb = progress_bar(format!("{} nx={nx}", a.scene));
    let progress = |p: Progress| {
        pb.set_position((1000.0 * p.time / p.t_max).min(1000.0) as u64);
        let r = p
            .residual
            .map(|r| format!("window change {r:.2e} U"))
            .unwrap_or_default();
        pb.set_message(format!("step {} {r}", p.step));
    };
    let res = solve(&a, &req, case, stage.path(), progress)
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

/// Runs the request on its own thread pool, writing VTK frames into `dir` if asked.
fn solve(
    a: &RunArgs,
    req: &RunRequest,
    case: Case,
    dir: &std::path::Path,
    progress: impl FnMut(Progress) + Send,
) -> Result<RunResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("starting the thread pool")?;
    let series = a.vtk.then(|| vtk::Series::new(dir)).transpose()?;
    let mut o = Watch {
        progress,
        case: &case,
        every: a.every,
        series,
        error: None,
    };
    // The null test is its own case; every other run may climb its grid sequence.
    let res = pool.install(|| match a.at_rest {
        true => crate::run::run_case(&case, &req.variant, &req.options, &mut o),
        false => crate::run::run(req, &mut o),
    })?;
    if let Some(e) = o.error {
        return Err(e).context("writing the VTK frames");
    }
    if let Some(s) = o.series {
        s.finish().context("writing particles.pvd")?;
    }
    Ok(res)
}

/// The run's observer: the progress bar, and a VTK frame every `every` steps and at every
/// forced point (checkpoints, the end). The first write error stops further writes.
struct Watch<'a, P> {
    progress: P,
    case: &'a Case,
    every: u64,
    series: Option<vtk::Series>,
    error: Option<crate::Error>,
}

impl<P: FnMut(Progress)> Observer for Watch<'_, P> {
    fn progress(&mut self, p: Progress) {
        (self.progress)(p)
    }

    fn step(&mut self, ex: &Executor, forced: bool) {
        let Some(s) = self.series.as_mut() else {
            return;
        };
        if self.error.is_none() && (forced || ex.step % self.every == 0) {
            if let Err(e) = s.write(&crate::frame::frame(self.case, ex)) {
                self.error = Some(e);
            }
        }
    }
}
