//! Convergence study: every (problem, variant, resolution) run once, one table row per run.
//! A failed run is a row with its reason, never a crash or a missing row.

use polars::prelude::*;

use crate::error::Result;
use crate::executor::Progress;
use crate::run::{run, RunRequest, RunResult};
use crate::variant::Variant;

/// What to run: every scene × variant × matrix resolution, plus `extra` resolutions for
/// named variants (the headline runs at nx = 80 and 100, too costly for the whole matrix).
#[derive(Clone, Debug)]
pub struct StudySpec {
    pub scenes: Vec<&'static str>,
    pub variants: Vec<Variant>,
    pub resolutions: Vec<usize>,
    pub extra: Vec<ExtraRuns>,
}

/// Further resolutions of one scene for some variants (`None`: every variant).
#[derive(Clone, Debug)]
pub struct ExtraRuns {
    pub scene: &'static str,
    pub resolutions: Vec<usize>,
    pub variants: Option<Vec<String>>,
}

impl StudySpec {
    /// nx = 20, 40, 60 for every variant on every scene: a cavity-re100 run costs ~nx³
    /// (about 2 minutes at nx = 60 on two cores), and `--quick` must finish in minutes.
    pub fn quick(scenes: Vec<&'static str>, variants: Vec<Variant>) -> Self {
        Self {
            scenes,
            variants,
            resolutions: vec![20, 40, 60],
            extra: vec![],
        }
    }

    /// The quick matrix, plus nx = 80 on stokes-mms for every variant (for the observed
    /// order between 40 and 80) and nx = 80, 100 on the cavities for `paper` and
    /// `recommended` (the headline comparison; nx = 100 at Re = 100 takes about 20 minutes).
    pub fn full(scenes: Vec<&'static str>, variants: Vec<Variant>) -> Self {
        let headline = Some(vec!["paper".to_string(), "recommended".to_string()]);
        let extra = vec![
            ExtraRuns {
                scene: "stokes-mms",
                resolutions: vec![80],
                variants: None,
            },
            ExtraRuns {
                scene: "cavity-re1",
                resolutions: vec![80, 100],
                variants: headline.clone(),
            },
            ExtraRuns {
                scene: "cavity-re100",
                resolutions: vec![80, 100],
                variants: headline,
            },
        ];
        Self {
            extra,
            ..Self::quick(scenes, variants)
        }
    }

    /// The runs in order (scene, then variant, then ascending nx), so that successive rows
    /// of a variant give its observed orders.
    pub fn plan(&self) -> Vec<(&'static str, &Variant, usize)> {
        let mut out = Vec::new();
        for &scene in &self.scenes {
            for v in &self.variants {
                let mut nx = self.resolutions.clone();
                for e in self.extra.iter().filter(|e| e.scene == scene) {
                    if e.variants
                        .as_ref()
                        .is_none_or(|names| names.contains(&v.name))
                    {
                        nx.extend(&e.resolutions);
                    }
                }
                nx.sort_unstable();
                nx.dedup();
                out.extend(nx.into_iter().map(|n| (scene, v, n)));
            }
        }
        out
    }

    pub fn len(&self) -> usize {
        self.plan().len()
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
    let plan = spec.plan();
    let mut out = Vec::with_capacity(plan.len());
    for (k, (scene, v, nx)) in plan.iter().enumerate() {
        on_run(k, plan.len(), &format!("{scene} {} nx={nx}", v.name));
        let req = RunRequest::new(scene, (*v).clone(), *nx)?;
        out.push(run(&req, on_progress)?);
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
        Column::new("scene".into(), s(&|r| r.scene.clone())),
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
        Column::new("err_u_ghia".into(), of(&|r| r.errors.u_rms_ghia)),
        Column::new("err_v_ghia".into(), of(&|r| r.errors.v_rms_ghia)),
    ];
    Ok(DataFrame::new(runs.len(), cols)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(name: &str) -> Variant {
        crate::variant::load(&format!(
            "{}/variants/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .expect("variant")
    }

    /// The full plan adds the headline resolutions to the named variants only, keeps each
    /// variant's rows in ascending nx (the order column relies on it), and the quick plan is
    /// the plain matrix.
    #[test]
    fn full_plan_adds_headline_runs_to_named_variants_only() {
        let vs = vec![load("paper"), load("paper-adami"), load("recommended")];
        let quick = StudySpec::quick(crate::problem::names(), vs.clone());
        assert_eq!(quick.len(), 3 * 3 * 3);
        let full = StudySpec::full(crate::problem::names(), vs);
        let nx_of = |scene: &str, name: &str| -> Vec<usize> {
            full.plan()
                .iter()
                .filter(|(s, v, _)| *s == scene && v.name == name)
                .map(|r| r.2)
                .collect()
        };
        assert_eq!(nx_of("cavity-re100", "recommended"), [20, 40, 60, 80, 100]);
        assert_eq!(nx_of("cavity-re100", "paper-adami"), [20, 40, 60]);
        assert_eq!(nx_of("stokes-mms", "paper-adami"), [20, 40, 60, 80]);
    }
}
