//! The stability study: where each variant survives. Limits in the acoustic CFL number and
//! in the Fourier number found by geometric bisection (to ±2 %), and outcomes over the
//! initial disorder ε (several seeds), c/U, h/Δx and Re, on a null test (fluid at rest in
//! the closed box), the cavities, stokes-mms, taylor-green and poiseuille. Every row holds
//! every axis value, the seed, the outcome (`stable`, the first soft failure, or the hard
//! failure's name), where it happened and the disorder growth rate.

use serde::{Deserialize, Serialize};

pub use super::stability_plan::{kernel_variant, tasks, Plan, FULL, INFLECTIONS, QUICK};

use crate::error::Result;
use crate::problem::{self, Case, Energy};
use crate::run::{run_case, RunOptions, RunResult};

/// A case of the study: a problem (or the null test) and its end time in its time unit.
#[derive(Clone, Copy, Debug)]
pub struct StressCase {
    pub name: &'static str,
    pub problem: &'static str,
    pub t_end: f64,
    /// The lid stopped and the energy expected to stay at rest.
    pub at_rest: bool,
    /// The shorter horizon of the bisections, maps and sweeps (a step size past its limit
    /// blows up within a few acoustic times); the unperturbed runs and the pairing map run
    /// to `t_end`.
    pub t_probe: f64,
}

impl StressCase {
    /// The case cut to its probe horizon.
    pub fn probe(self) -> Self {
        Self {
            t_end: self.t_probe,
            ..self
        }
    }
}

/// The axis values of one run.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Point {
    pub cfl: Option<f64>,
    pub fourier: Option<f64>,
    pub c_over_u: Option<f64>,
    pub h_over_dx: Option<f64>,
    pub eps: f64,
    pub seed: u64,
    pub re: Option<f64>,
    pub nx: usize,
}

/// One row of stability.csv.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Row {
    pub variant: String,
    pub case: String,
    /// The study axis this row belongs to (cfl, fourier, eps, c_over_u, h_over_dx, re).
    pub axis: String,
    pub point: Point,
    pub outcome: String,
    pub hard: bool,
    /// Step and time (time units) of the first failure, hard or soft; empty when stable.
    pub step: Option<u64>,
    #[serde(with = "super::exact_f64::option")]
    pub time: Option<f64>,
    pub particle: Option<u32>,
    /// The `sphbench run …` command that reproduces the row.
    pub command: String,
    pub steps: u64,
    #[serde(with = "super::exact_f64")]
    pub wall_seconds: f64,
    /// Which limit set most steps (acoustic, viscous, force).
    pub binding: String,
    /// Fitted growth rate (1/time unit) of ln(density spread) and of ln(kernel-sum
    /// deviation) over the second half of the run.
    #[serde(with = "super::exact_f64::option")]
    pub density_growth: Option<f64>,
    #[serde(with = "super::exact_f64::option")]
    pub kernel_growth: Option<f64>,
    #[serde(with = "super::exact_f64::option")]
    pub min_pair: Option<f64>,
    /// (t in time units, min pair distance, mean nearest-neighbour distance, max kernel-sum
    /// deviation, density spread) per sample, for the disorder growth curves.
    #[serde(with = "super::exact_f64::rows5")]
    pub series: Vec<[f64; 5]>,
}

/// The null test: every moving wall stopped, the energy expected to stay at rest, and the
/// run scored against a fluid at rest (its errors are the spurious currents, in units of
/// the velocity scale). Only a problem driven by its walls alone has one: with a body force
/// or an initial velocity, stopping the walls would not leave a fluid at rest.
pub fn make_null(case: &mut Case) -> Result<()> {
    let moving = case
        .geometry
        .walls
        .iter()
        .flatten()
        .any(|w| *w != [0.0, 0.0]);
    let driven = !matches!(case.body_force, crate::problem::BodyForce::None)
        || case.initial_velocity.is_some();
    if !moving || driven {
        return Err(crate::error::Error::InvalidValue {
            key: "at-rest".into(),
            value: case.problem.into(),
            reason: "the null test stops the moving walls, and this problem has none or is driven otherwise (a body force or an initial velocity); it applies to the cavities and couette".into(),
        });
    }
    for w in case.geometry.walls.iter_mut().flatten() {
        *w = [0.0, 0.0];
    }
    case.energy = Energy::AtRest;
    (case.corner_pressure, case.sequenced) = (0.0, false);
    let rest = |pts: &[crate::reference::ghia::RefPoint]| {
        pts.iter()
            .map(|p| crate::reference::ghia::RefPoint { value: 0.0, ..*p })
            .collect()
    };
    let r = &mut case.reference;
    r.lines = crate::problem::Lines {
        u: rest(&r.lines.u),
        v: rest(&r.lines.v),
    };
    r.dense = r.dense.take().map(|d| crate::problem::Lines {
        u: rest(&d.u),
        v: rest(&d.v),
    });
    r.secondary = None;
    let u0 = case.velocity_scale;
    r.exact = Some(crate::problem::Exact {
        velocity: std::sync::Arc::new(|_, _, _| [0.0, 0.0]),
        scale: std::sync::Arc::new(move |_| u0),
        scale_name: "the velocity scale (the exact fluid is at rest)",
        energy_decay_rate: None,
    });
    r.source = "the fluid at rest (null test: every wall stopped)".into();
    r.label = "at rest".into();
    Ok(())
}

/// The case built for a stress run: the problem's, or its null version.
fn case_of(c: &StressCase, p: &Point) -> Result<Case> {
    let mut case = problem::case(problem::lookup(c.problem)?, p.nx, p.re)?;
    if c.at_rest {
        make_null(&mut case)?;
    }
    Ok(case)
}

/// The command that reproduces a point.
fn command(variant: &str, c: &StressCase, p: &Point) -> String {
    let mut s = format!(
        "sphbench run --scene {} --variant '{}' --nx {} --t-end {}",
        c.problem,
        spec_at(variant, p),
        p.nx,
        c.t_end
    );
    if c.at_rest {
        s.push_str(" --at-rest");
    }
    if p.eps > 0.0 {
        s.push_str(&format!(" --perturb {} --seed {}", p.eps, p.seed));
    }
    if let Some(re) = p.re {
        s.push_str(&format!(" --re {re}"));
    }
    s
}

/// The variant spec with the point's overrides.
fn spec_at(variant: &str, p: &Point) -> String {
    let mut s = variant.to_string();
    for (k, v) in [
        ("cfl", p.cfl),
        ("fourier", p.fourier),
        ("c_over_u", p.c_over_u),
        ("h_over_dx", p.h_over_dx),
    ] {
        if let Some(v) = v {
            s.push_str(&format!("+{k}={v}"));
        }
    }
    s
}

/// Least-squares growth rate of ln(y) over the second half of a series.
fn growth(series: &[(f64, f64)]) -> Option<f64> {
    let half = &series[series.len() / 2..];
    let pts: Vec<(f64, f64)> = half
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|p| (p.0, p.1.ln()))
        .collect();
    crate::metrics::slope(&pts)
}

/// Runs one point to a row. A run the harness refuses (for example a step size whose run
/// would pass the step cap) is a row with outcome `refused`.
pub fn run_point(variant: &str, c: &StressCase, axis: &str, p: &Point) -> Result<Row> {
    let v = crate::variant::load(&spec_at(variant, p))?;
    let case = case_of(c, p)?;
    let options = RunOptions {
        t_end: Some(c.t_end),
        perturbation: p.eps,
        seed: p.seed,
        ..Default::default()
    };
    let row = |outcome: String, r: Option<&RunResult>| {
        let r0 = RunResult::default();
        let r = r.unwrap_or(&r0);
        let f = r.failure.as_ref();
        let tu = case.time_unit;
        let s = |g: fn(&crate::driver::Sample) -> f64| {
            r.series
                .iter()
                .map(|x| (x.t / tu, g(x)))
                .collect::<Vec<_>>()
        };
        let sr = &r.step_report;
        let binding = [
            (sr.acoustic_steps, "acoustic"),
            (sr.viscous_steps, "viscous"),
            (sr.force_steps, "force"),
        ]
        .iter()
        .max_by_key(|x| x.0)
        .map(|x| x.1)
        .unwrap_or("")
        .to_string();
        Row {
            variant: variant.into(),
            case: c.name.into(),
            axis: axis.into(),
            point: *p,
            hard: f.is_some_and(|f| !matches!(f, crate::error::Failure::StepCap { .. })),
            step: r.failure_step,
            time: r.failure_time,
            particle: f.and_then(particle_of),
            command: command(variant, c, p),
            outcome,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            binding,
            density_growth: growth(&s(|x| x.density_spread)),
            kernel_growth: growth(&s(|x| x.kernel_sum)),
            min_pair: r.series.iter().map(|x| x.min_pair).reduce(f64::min),
            series: r
                .series
                .iter()
                .map(|x| {
                    [
                        x.t / tu,
                        x.min_pair,
                        x.mean_nn,
                        x.kernel_sum,
                        x.density_spread,
                    ]
                })
                .collect(),
        }
    };
    match run_case(&case, &v, &options, &mut |_| {}) {
        // The outcome `run` writes into summary.json, so a row and its command agree.
        Ok(r) => Ok(row(r.outcome.clone(), Some(&r))),
        Err(e @ crate::error::Error::InvalidValue { .. }) => {
            let mut r = row("refused".into(), None);
            r.binding = e.to_string();
            Ok(r)
        }
        Err(e) => Err(e),
    }
}

fn particle_of(f: &crate::error::Failure) -> Option<u32> {
    use crate::error::Failure::*;
    match f {
        NonFinite { particle, .. }
        | LeftDomain { particle, .. }
        | Density { particle, .. }
        | Velocity { particle, .. } => Some(*particle),
        EnergyBlowup { .. } | StepCollapse { .. } | StepCap { .. } | ViscousSolve { .. } => None,
    }
}

/// A run survives when no hard failure stopped it (soft failures are recorded, not fatal).
pub fn survives(r: &Row) -> bool {
    !r.hard && r.outcome != "refused"
}

/// The largest value of an axis in [lo, hi] at which the run survives, by geometric
/// bisection until hi/lo ≤ 1 + tol: (lower bound, upper bound, rows). An upper bound of
/// None means it survived at `hi`; a lower bound of None that it failed at `lo`.
pub fn bisect(
    lo: f64,
    hi: f64,
    tol: f64,
    run: &mut dyn FnMut(f64) -> Result<Row>,
) -> Result<(Option<f64>, Option<f64>, Vec<Row>)> {
    let mut rows = Vec::new();
    let top = run(hi)?;
    let ok_top = survives(&top);
    rows.push(top);
    if ok_top {
        return Ok((Some(hi), None, rows));
    }
    let bottom = run(lo)?;
    let ok_bottom = survives(&bottom);
    rows.push(bottom);
    if !ok_bottom {
        return Ok((None, Some(lo), rows));
    }
    let (mut a, mut b) = (lo, hi);
    while b / a > 1.0 + tol {
        let m = (a * b).sqrt();
        let r = run(m)?;
        if survives(&r) {
            a = m;
        } else {
            b = m;
        }
        rows.push(r);
    }
    Ok((Some(a), Some(b), rows))
}

/// One unit of work: a bisection or a list of points, run in order on one worker.
#[derive(Debug)]
pub enum Task {
    /// Bisects `axis` (cfl or fourier) from `base`, which holds the other axis values.
    Bisect {
        variant: &'static str,
        case: StressCase,
        axis: &'static str,
        lo: f64,
        hi: f64,
        base: Point,
    },
    Points {
        variant: &'static str,
        case: StressCase,
        axis: &'static str,
        points: Vec<Point>,
    },
}

/// A bracket found by bisection, for the limits table.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limit {
    pub variant: String,
    pub case: String,
    pub axis: String,
    pub nx: usize,
    /// Set for the per-h/Δx limits of the maps (None: the variant's own h/Δx), and the
    /// initial disorder the bisection started from.
    pub h_over_dx: Option<f64>,
    pub eps: f64,
    pub survived: Option<f64>,
    pub failed: Option<f64>,
    /// The outcome at the failing end.
    pub failure: String,
}

/// Runs one task: its rows and, for a bisection, its bracket.
pub fn run_task(t: &Task) -> Result<(Vec<Row>, Option<Limit>)> {
    match t {
        Task::Points {
            variant,
            case,
            axis,
            points,
        } => {
            let rows = points
                .iter()
                .map(|p| run_point(variant, case, axis, p))
                .collect::<Result<Vec<_>>>()?;
            Ok((rows, None))
        }
        Task::Bisect {
            variant,
            case,
            axis,
            lo,
            hi,
            base,
        } => {
            let mut run = |x: f64| {
                let p = match *axis {
                    "cfl" => Point {
                        cfl: Some(x),
                        ..*base
                    },
                    _ => Point {
                        fourier: Some(x),
                        ..*base
                    },
                };
                run_point(variant, case, axis, &p)
            };
            let (a, b, rows) = bisect(*lo, *hi, 0.02, &mut run)?;
            let failure = rows
                .iter()
                .filter(|r| !survives(r))
                .last()
                .map(|r| r.outcome.clone())
                .unwrap_or_default();
            let limit = Limit {
                variant: variant.to_string(),
                case: case.name.into(),
                axis: axis.to_string(),
                nx: base.nx,
                h_over_dx: base.h_over_dx,
                eps: base.eps,
                survived: a,
                failed: b,
                failure,
            };
            Ok((rows, Some(limit)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fake(limit: f64) -> impl FnMut(f64) -> Result<Row> {
        move |x| {
            Ok(Row {
                variant: String::new(),
                case: String::new(),
                axis: "cfl".into(),
                point: Point::default(),
                outcome: if x <= limit {
                    "stable".into()
                } else {
                    "density-bound".into()
                },
                hard: x > limit,
                step: None,
                time: None,
                particle: None,
                command: String::new(),
                steps: 0,
                wall_seconds: 0.0,
                binding: String::new(),
                density_growth: None,
                kernel_growth: None,
                min_pair: None,
                series: Vec::new(),
            })
        }
    }

    #[test]
    fn bisection_brackets_the_limit_to_two_percent() {
        let (a, b, rows) = bisect(0.05, 1.0, 0.02, &mut fake(0.37)).unwrap();
        let (a, b) = (a.unwrap(), b.unwrap());
        assert!(a <= 0.37 && 0.37 < b && b / a <= 1.02, "{a} {b}");
        assert!(rows.len() <= 12, "{} runs", rows.len());
        assert_eq!(bisect(0.05, 1.0, 0.02, &mut fake(5.0)).unwrap().1, None);
        assert_eq!(bisect(0.05, 1.0, 0.02, &mut fake(0.01)).unwrap().0, None);
    }
}
