//! The stability study: where each variant survives. Limits in the acoustic CFL number and
//! in the Fourier number found by geometric bisection (to ±2 %), and outcomes over the
//! initial disorder ε (several seeds), c/U, h/Δx and Re, on a null test (fluid at rest in
//! the closed box), the cavities, stokes-mms, taylor-green and poiseuille. Every row holds
//! every axis value, the seed, the outcome (`stable`, the first soft failure, or the hard
//! failure's name), where it happened and the disorder growth rate.

use serde::{Deserialize, Serialize};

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
    pub time: Option<f64>,
    pub particle: Option<u32>,
    /// The `sphbench run …` command that reproduces the row.
    pub command: String,
    pub steps: u64,
    pub wall_seconds: f64,
    /// Which limit set most steps (acoustic, viscous, force).
    pub binding: String,
    /// Fitted growth rate (1/time unit) of ln(density spread) and of ln(kernel-sum
    /// deviation) over the second half of the run.
    pub density_growth: Option<f64>,
    pub kernel_growth: Option<f64>,
    pub min_pair: Option<f64>,
    /// (t in time units, min pair distance, mean nearest-neighbour distance, max kernel-sum
    /// deviation, density spread) per sample, for the disorder growth curves.
    #[serde(skip)]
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
        EnergyBlowup { .. } | StepCollapse { .. } | StepCap { .. } => None,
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

/// A study size.
pub struct Plan {
    pub variants: &'static [&'static str],
    pub cases: &'static [StressCase],
    /// Cases that get the bisections (the others only the default point); the first two
    /// (the null test and cavity-re100) are bisected at every resolution.
    pub bisected: &'static [&'static str],
    pub nx: usize,
    pub eps: &'static [f64],
    pub seeds: &'static [u64],
    pub c_over_u: &'static [f64],
    pub h_over_dx: &'static [f64],
    pub re: &'static [f64],
    pub resolutions: &'static [usize],
    /// The pairing map: every kernel over this h/Δx grid on the null test, started with a
    /// small disorder so that a pairing mode has something to grow from.
    pub pairing_h: &'static [f64],
    /// The h/Δx × CFL maps (null test, ε = 0.05, every seed): the kernels, and the grid.
    /// Each h/Δx also gets its CFL limit bisected (seed 1).
    pub map_kernels: &'static [&'static str],
    /// Resolution of the maps and the pairing runs.
    pub map_nx: usize,
    pub map_h: &'static [f64],
    pub map_cfl: &'static [f64],
    /// The CFL × Fourier maps on cavity-re1 and stokes-mms (variants × grid).
    pub cf_variants: &'static [&'static str],
    pub cf_cfl: &'static [f64],
    pub cf_fourier: &'static [f64],
    /// Survival over Re × ε on the cavity with the transport velocity, without it and
    /// with δ-SPH.
    pub re_eps_variants: &'static [&'static str],
}

/// The kernels' inflection points in h/Δx: beyond them the nearest neighbours sit inside
/// the kernel's flat core, where the gradient weakens (the pairing instability's onset
/// argument of Dehnen & Aly 2012 for 2-D lattices).
pub const INFLECTIONS: &[(&str, f64)] = &[
    ("cubic", 1.50),
    ("quintic", 1.32),
    ("gaussian", 1.41),
    ("wendland-c2", 2.00),
    ("wendland-c4", 2.12),
];

const fn case(
    name: &'static str,
    problem: &'static str,
    (t_end, t_probe): (f64, f64),
    at_rest: bool,
) -> StressCase {
    StressCase {
        name,
        problem,
        t_end,
        at_rest,
        t_probe,
    }
}

pub const FULL: Plan = Plan {
    variants: &[
        "recommended",
        "recommended-summation",
        "paper-nearest",
        "recommended-summation+viscosity=monaghan",
        "recommended-summation+kernel=cubic",
        "recommended-summation+density=continuity-delta",
    ],
    cases: &[
        case("null-box", "cavity-re100", (50.0, 10.0), true),
        case("cavity-re100", "cavity-re100", (50.0, 10.0), false),
        case("cavity-re1", "cavity-re1", (2.0, 0.5), false),
        case("stokes-mms", "stokes-mms", (0.3, 0.3), false),
        case("taylor-green", "taylor-green", (2.0, 1.0), false),
        case("poiseuille", "poiseuille", (1.0, 1.0), false),
    ],
    bisected: &[
        "null-box",
        "cavity-re100",
        "cavity-re1",
        "stokes-mms",
        "taylor-green",
    ],
    nx: 24,
    eps: &[0.0, 0.05, 0.1, 0.2, 0.3],
    seeds: &[1, 2],
    c_over_u: &[5.0, 10.0, 20.0, 40.0],
    h_over_dx: &[1.0, 1.3, 1.6, 2.0, 2.5],
    re: &[1.0, 100.0, 400.0, 1000.0],
    resolutions: &[16, 24, 32],
    pairing_h: &[1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5],
    map_kernels: &["cubic", "quintic", "wendland-c2", "wendland-c4", "gaussian"],
    map_nx: 16,
    map_h: &[1.0, 1.3, 1.6, 2.0, 2.5],
    map_cfl: &[0.1, 0.25, 0.5, 1.0, 2.0],
    cf_variants: &[
        "recommended-summation",
        "paper-nearest",
        "recommended-summation+viscosity=monaghan",
        "recommended-summation+kernel=cubic",
    ],
    cf_cfl: &[0.1, 0.25, 0.5, 1.0, 2.0],
    cf_fourier: &[0.05, 0.1, 0.25, 0.5, 1.0, 2.0],
    re_eps_variants: &[
        "recommended-summation",
        "recommended-summation+density=summation",
        "recommended-summation+density=continuity-delta",
    ],
};

pub const QUICK: Plan = Plan {
    variants: &[
        "recommended",
        "recommended-summation",
        "paper-nearest",
        "recommended-summation+viscosity=monaghan",
        "recommended-summation+kernel=cubic",
    ],
    cases: &[
        case("null-box", "cavity-re100", (3.0, 3.0), true),
        case("cavity-re100", "cavity-re100", (3.0, 3.0), false),
        case("cavity-re1", "cavity-re1", (0.5, 0.5), false),
        case("stokes-mms", "stokes-mms", (0.2, 0.2), false),
        case("taylor-green", "taylor-green", (1.0, 1.0), false),
        case("poiseuille", "poiseuille", (0.3, 0.3), false),
    ],
    bisected: &["null-box", "cavity-re100", "cavity-re1", "stokes-mms"],
    nx: 16,
    eps: &[0.0, 0.1, 0.3],
    seeds: &[1, 2],
    c_over_u: &[5.0, 10.0, 40.0],
    h_over_dx: &[1.0, 2.0],
    re: &[1.0, 100.0],
    resolutions: &[12, 16, 24],
    pairing_h: &[1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5],
    map_kernels: &["cubic", "wendland-c2"],
    map_nx: 16,
    map_h: &[1.0, 1.5, 2.0, 2.5],
    map_cfl: &[0.25, 0.5, 1.0, 2.0],
    cf_variants: &[
        "recommended-summation",
        "recommended-summation+viscosity=monaghan",
    ],
    cf_cfl: &[0.25, 0.5, 1.0, 2.0],
    cf_fourier: &[0.1, 0.25, 0.5, 1.0, 2.0],
    re_eps_variants: &[
        "recommended-summation",
        "recommended-summation+density=summation",
        "recommended-summation+density=continuity-delta",
    ],
};

/// One unit of work: a bisection or a list of points, run in order on one worker.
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

/// The tasks of a plan.
pub fn tasks(plan: &Plan) -> Vec<Task> {
    let base = Point {
        nx: plan.nx,
        ..Default::default()
    };
    let mut out = Vec::new();
    for &variant in plan.variants {
        for c in plan.cases {
            if plan.bisected.contains(&c.name) {
                let nxs: &[usize] = if plan.bisected[..2].contains(&c.name) {
                    plan.resolutions
                } else {
                    std::slice::from_ref(&plan.nx)
                };
                for &nx in nxs {
                    let base = Point { nx, ..base };
                    out.push(bisect_cfl(variant, c.probe(), base));
                    out.push(Task::Bisect {
                        variant,
                        case: c.probe(),
                        axis: "fourier",
                        lo: 0.01,
                        hi: 2.0,
                        base,
                    });
                }
            } else {
                out.push(Task::Points {
                    variant,
                    case: *c,
                    axis: "default",
                    points: vec![base],
                });
            }
        }
        let find = |n: &str| plan.cases.iter().find(|c| c.name == n).copied();
        let (Some(cav), Some(null), Some(tg)) =
            (find("cavity-re100"), find("null-box"), find("taylor-green"))
        else {
            continue;
        };
        for c in [cav, null, tg] {
            // The unperturbed start runs long (its samples are the growth curves); the
            // perturbed ones to the probe horizon.
            out.push(Task::Points {
                variant,
                case: c,
                axis: "eps",
                points: vec![base],
            });
            let pts = plan.eps.iter().filter(|&&e| e > 0.0).flat_map(|&eps| {
                plan.seeds
                    .iter()
                    .map(move |&seed| Point { eps, seed, ..base })
            });
            out.push(Task::Points {
                variant,
                case: c.probe(),
                axis: "eps",
                points: pts.collect(),
            });
        }
        let pts = plan
            .c_over_u
            .iter()
            .map(|&m| Point {
                c_over_u: Some(m),
                ..base
            })
            .collect();
        out.push(Task::Points {
            variant,
            case: cav.probe(),
            axis: "c_over_u",
            points: pts,
        });
        let pts = plan
            .h_over_dx
            .iter()
            .map(|&h| Point {
                h_over_dx: Some(h),
                ..base
            })
            .collect();
        out.push(Task::Points {
            variant,
            case: null.probe(),
            axis: "h_over_dx",
            points: pts,
        });
        let pts = plan
            .re
            .iter()
            .map(|&re| Point {
                re: Some(re),
                ..base
            })
            .collect();
        out.push(Task::Points {
            variant,
            case: cav.probe(),
            axis: "re",
            points: pts,
        });
        let pts = plan
            .resolutions
            .iter()
            .map(|&nx| Point { nx, ..base })
            .collect();
        out.push(Task::Points {
            variant,
            case: cav.probe(),
            axis: "nx",
            points: pts,
        });
    }
    let null = plan.cases.iter().find(|c| c.name == "null-box").copied();
    for (kernel, _) in INFLECTIONS.iter().filter(|_| null.is_some()) {
        let variant = kernel_variant(kernel);
        let pts = plan
            .pairing_h
            .iter()
            .map(|&h| Point {
                h_over_dx: Some(h),
                eps: 0.05,
                seed: 1,
                nx: plan.map_nx,
                ..base
            })
            .collect();
        if let Some(c) = null {
            out.push(Task::Points {
                variant,
                case: c,
                axis: "pairing",
                points: pts,
            });
        }
    }
    out.extend(map_tasks(plan));
    out
}

/// `recommended-summation` with each kernel, for the per-kernel maps.
const KERNEL_VARIANTS: &[(&str, &str)] = &[
    ("cubic", "recommended-summation+kernel=cubic"),
    ("quintic", "recommended-summation+kernel=quintic"),
    ("gaussian", "recommended-summation+kernel=gaussian"),
    ("wendland-c2", "recommended-summation+kernel=wendland-c2"),
    ("wendland-c4", "recommended-summation+kernel=wendland-c4"),
];

/// The variant of `kernel` in [`KERNEL_VARIANTS`] (the plans name only those kernels; an
/// unknown one falls back to its own override spelled out, which then fails to load with a
/// clear error rather than running a different kernel).
pub fn kernel_variant(kernel: &str) -> &'static str {
    KERNEL_VARIANTS
        .iter()
        .find(|(k, _)| *k == kernel)
        .map(|(_, v)| *v)
        .unwrap_or("recommended-summation+kernel=unknown")
}

/// The CFL bisection from `base` over [0.05, 2].
fn bisect_cfl(variant: &'static str, case: StressCase, base: Point) -> Task {
    Task::Bisect {
        variant,
        case,
        axis: "cfl",
        lo: 0.05,
        hi: 2.0,
        base,
    }
}

/// The map tasks, at the probe horizon and `map_nx`: h/Δx × CFL per kernel on the null test (every seed, and a bisected limit
/// per h/Δx), CFL × Fourier on cavity-re1 and stokes-mms, Re × ε on the cavity.
fn map_tasks(plan: &Plan) -> Vec<Task> {
    let find = |n: &str| plan.cases.iter().find(|c| c.name == n).copied();
    let mut out = Vec::new();
    let base = Point {
        nx: plan.map_nx,
        ..Default::default()
    };
    if let Some(null) = find("null-box").map(StressCase::probe) {
        for k in plan.map_kernels {
            let variant = kernel_variant(k);
            for &h in plan.map_h {
                let at_h = Point {
                    h_over_dx: Some(h),
                    eps: 0.05,
                    ..base
                };
                let points = plan
                    .map_cfl
                    .iter()
                    .flat_map(|&c| {
                        plan.seeds.iter().map(move |&seed| Point {
                            cfl: Some(c),
                            seed,
                            ..at_h
                        })
                    })
                    .collect();
                out.push(Task::Points {
                    variant,
                    case: null,
                    axis: "h-cfl",
                    points,
                });
                out.push(bisect_cfl(variant, null, Point { seed: 1, ..at_h }));
            }
        }
    }
    for c in ["cavity-re1", "stokes-mms"]
        .into_iter()
        .filter_map(find)
        .map(StressCase::probe)
    {
        for &variant in plan.cf_variants {
            let points = plan
                .cf_cfl
                .iter()
                .flat_map(|&cfl| {
                    plan.cf_fourier.iter().map(move |&fo| Point {
                        cfl: Some(cfl),
                        fourier: Some(fo),
                        ..base
                    })
                })
                .collect();
            out.push(Task::Points {
                variant,
                case: c,
                axis: "cfl-fourier",
                points,
            });
        }
    }
    if let Some(cav) = find("cavity-re100").map(StressCase::probe) {
        for &variant in plan.re_eps_variants {
            let points = plan
                .re
                .iter()
                .flat_map(|&re| {
                    plan.eps.iter().flat_map(move |&eps| {
                        let seeds: &[u64] = if eps == 0.0 { &[0] } else { plan.seeds };
                        seeds.iter().map(move |&seed| Point {
                            re: Some(re),
                            eps,
                            seed,
                            ..base
                        })
                    })
                })
                .collect();
            out.push(Task::Points {
                variant,
                case: cav,
                axis: "re-eps",
                points,
            });
        }
    }
    out
}

/// A bracket found by bisection, for the limits table.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
