//! Smoothing-length sweep: one base variant with each kernel at several h/Δx, on one scene
//! at a few resolutions. Only the kernel and h/Δx change (the dummy-wall depth follows the
//! support), so the figure isolates what the kernel and its width do to the error.

use polars::prelude::*;

use crate::error::Result;
use crate::executor::Progress;
use crate::run::{run, RunRequest, RunResult};
use crate::variant::{check_h_over_dx, KernelKind, Variant};

#[derive(Clone, Debug)]
pub struct SweepSpec {
    pub scene: &'static str,
    pub base: Variant,
    pub kernels: Vec<KernelKind>,
    pub ratios: Vec<f64>,
    pub resolutions: Vec<usize>,
}

impl SweepSpec {
    /// Every kernel at h/Δx = 1.0, 1.3, 1.6, 2.0 on the manufactured solution (the cheapest
    /// scene: a run takes seconds), at nx = 20 and 40 (`--quick`) or 20, 40, 60.
    pub fn new(base: Variant, quick: bool) -> Self {
        Self {
            scene: "stokes-mms",
            base,
            kernels: KernelKind::ALL.to_vec(),
            ratios: vec![1.0, 1.3, 1.6, 2.0],
            resolutions: if quick {
                vec![20, 40]
            } else {
                vec![20, 40, 60]
            },
        }
    }

    /// The base variant with one kernel and one h/Δx, named `base[kernel, h/dx = r]`.
    pub fn variant(&self, kernel: KernelKind, ratio: f64) -> Result<Variant> {
        let mut v = self.base.clone();
        v.kernel = kernel;
        v.h_over_dx = Some(ratio);
        v.name = format!("{}[{}, h/dx = {ratio}]", self.base.name, kernel.name());
        check_h_over_dx(&v, ratio)?;
        Ok(v)
    }

    pub fn len(&self) -> usize {
        self.kernels.len() * self.ratios.len() * self.resolutions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One sweep run: its kernel and ratio beside the run itself.
#[derive(Clone, Debug)]
pub struct SweepRun {
    pub kernel: KernelKind,
    pub h_over_dx: f64,
    pub result: RunResult,
}

/// Runs the sweep (kernel, then ratio, then nx); callbacks as in `run_study`.
pub fn run_sweep(
    spec: &SweepSpec,
    on_run: &mut dyn FnMut(usize, usize, &str),
    on_progress: &mut dyn FnMut(Progress),
) -> Result<Vec<SweepRun>> {
    let mut out = Vec::with_capacity(spec.len());
    for &kernel in &spec.kernels {
        for &ratio in &spec.ratios {
            let v = spec.variant(kernel, ratio)?;
            for &nx in &spec.resolutions {
                on_run(out.len(), spec.len(), &format!("{} nx={nx}", v.name));
                let req = RunRequest::new(spec.scene, v.clone(), nx)?;
                let result = run(&req, on_progress)?;
                out.push(SweepRun {
                    kernel,
                    h_over_dx: ratio,
                    result,
                });
            }
        }
    }
    Ok(out)
}

/// One row per sweep run.
pub fn table(runs: &[SweepRun]) -> Result<DataFrame> {
    let s = |f: &dyn Fn(&SweepRun) -> String| runs.iter().map(f).collect::<Vec<String>>();
    let fl = |f: &dyn Fn(&SweepRun) -> f64| runs.iter().map(f).collect::<Vec<f64>>();
    let of = |f: &dyn Fn(&SweepRun) -> Option<f64>| runs.iter().map(f).collect::<Vec<_>>();
    let cols = vec![
        Column::new("scene".into(), s(&|r| r.result.scene.clone())),
        Column::new("variant".into(), s(&|r| r.result.variant.clone())),
        Column::new("kernel".into(), s(&|r| r.kernel.name().to_string())),
        Column::new("h_over_dx".into(), fl(&|r| r.h_over_dx)),
        Column::new(
            "nx".into(),
            runs.iter().map(|r| r.result.nx as u64).collect::<Vec<_>>(),
        ),
        Column::new("wall_seconds".into(), fl(&|r| r.result.wall_seconds)),
        Column::new(
            "status".into(),
            s(&|r| r.result.termination.label().to_string()),
        ),
        Column::new("reason".into(), s(&|r| r.result.termination.reason())),
        Column::new("err_field".into(), of(&|r| r.result.errors.field_rms)),
        Column::new("err_u".into(), of(&|r| r.result.errors.u_rms)),
        Column::new("err_v".into(), of(&|r| r.result.errors.v_rms)),
    ];
    Ok(DataFrame::new(runs.len(), cols)?)
}
