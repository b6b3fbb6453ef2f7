//! Convergence study: every (scene, variant, resolution) run once, one table row per run.
//! A failed run is a row with its reason, never a crash or a missing row.

use polars::prelude::*;

use crate::error::Result;
use crate::run::{run, Progress, RunRequest, RunResult};
use crate::scene::Scene;
use crate::variant::Variant;

/// What to run.
#[derive(Clone, Debug)]
pub struct StudySpec {
    pub scenes: Vec<Scene>,
    pub variants: Vec<Variant>,
    pub resolutions: Vec<usize>,
}

impl StudySpec {
    /// nx = 60, not 80, at the top: a cavity-re100 run costs ~nx³ (70 s at nx = 40 to
    /// t = 30 L/U on two cores), and `--quick` must finish in minutes.
    pub fn quick_resolutions() -> Vec<usize> {
        vec![20, 40, 60]
    }

    /// Up to nx = 80: cavity-re1 costs ~nx⁴ (viscous time step), 76 s at nx = 60, so nx = 160
    /// would take about an hour per working variant on two cores.
    pub fn full_resolutions() -> Vec<usize> {
        vec![20, 40, 60, 80]
    }

    pub fn len(&self) -> usize {
        self.scenes.len() * self.variants.len() * self.resolutions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Runs the study; `on_run` is told before each run (index, total, label) and `on_progress`
/// during it.
pub fn run_study(
    spec: &StudySpec,
    on_run: &mut dyn FnMut(usize, usize, &str),
    on_progress: &mut dyn FnMut(Progress),
) -> Result<Vec<RunResult>> {
    let mut out = Vec::with_capacity(spec.len());
    let mut k = 0;
    for &scene in &spec.scenes {
        for v in &spec.variants {
            for &nx in &spec.resolutions {
                on_run(
                    k,
                    spec.len(),
                    &format!("{} {} nx={nx}", scene.name(), v.name),
                );
                k += 1;
                let req = RunRequest {
                    scene,
                    variant: v.clone(),
                    nx,
                    reynolds: None,
                };
                out.push(run(&req, on_progress)?);
            }
        }
    }
    Ok(out)
}

/// The table of a study: one row per run.
pub fn table(runs: &[RunResult]) -> Result<DataFrame> {
    let s = |f: &dyn Fn(&RunResult) -> String| runs.iter().map(f).collect::<Vec<String>>();
    let fl = |f: &dyn Fn(&RunResult) -> f64| runs.iter().map(f).collect::<Vec<f64>>();
    let of =
        |f: &dyn Fn(&RunResult) -> Option<f64>| runs.iter().map(f).collect::<Vec<Option<f64>>>();
    let u = |f: &dyn Fn(&RunResult) -> u64| runs.iter().map(f).collect::<Vec<u64>>();
    let cols = vec![
        Column::new("scene".into(), s(&|r| r.scene.name().to_string())),
        Column::new("variant".into(), s(&|r| r.variant.clone())),
        Column::new("nx".into(), u(&|r| r.nx as u64)),
        Column::new("n_fluid".into(), u(&|r| r.n_fluid as u64)),
        Column::new("n_wall".into(), u(&|r| r.n_wall as u64)),
        Column::new("h_over_dx".into(), fl(&|r| r.h_over_dx)),
        Column::new("dt".into(), fl(&|r| r.dt)),
        Column::new("steps".into(), u(&|r| r.steps)),
        Column::new("t_end".into(), fl(&|r| r.simulated_time_scaled)),
        Column::new("wall_seconds".into(), fl(&|r| r.wall_seconds)),
        Column::new("status".into(), s(&|r| r.termination.label().to_string())),
        Column::new("reason".into(), s(&|r| r.termination.reason())),
        Column::new("steady_residual".into(), of(&|r| r.steady_residual)),
        Column::new("err_field".into(), of(&|r| r.errors.field_rms)),
        Column::new("err_u".into(), of(&|r| r.errors.u_rms)),
        Column::new("err_v".into(), of(&|r| r.errors.v_rms)),
        Column::new("err_u_fd".into(), of(&|r| r.errors.u_rms_fd)),
        Column::new("err_v_fd".into(), of(&|r| r.errors.v_rms_fd)),
    ];
    Ok(DataFrame::new(runs.len(), cols)?)
}

/// Writes the table as CSV (atomically).
pub fn write_csv(df: &mut DataFrame, path: &std::path::Path) -> Result<()> {
    let mut buf = Vec::new();
    CsvWriter::new(&mut buf).include_header(true).finish(df)?;
    crate::output::write_atomic(path, &buf)?;
    Ok(())
}
