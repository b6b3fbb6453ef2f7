//! The stability study's plans: which variants, cases and axis values it runs (`QUICK`,
//! `FULL`), and the tasks they make. `stability` runs a task; a task's record in the store
//! is keyed by what it holds, so a plan edit reruns only the tasks it changes.

use super::stability::{Point, StressCase, Task};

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
        case("taylor-green", "taylor-green-aligned", (2.0, 1.0), false),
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
        case("taylor-green", "taylor-green-aligned", (1.0, 1.0), false),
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
        let on = |xs: &[f64], f: fn(Point, f64) -> Point| -> Vec<Point> {
            xs.iter().map(|&x| f(base, x)).collect()
        };
        let sweeps = [
            (
                cav,
                "c_over_u",
                on(plan.c_over_u, |b, m| Point {
                    c_over_u: Some(m),
                    ..b
                }),
            ),
            (
                null,
                "h_over_dx",
                on(plan.h_over_dx, |b, h| Point {
                    h_over_dx: Some(h),
                    ..b
                }),
            ),
            (cav, "re", on(plan.re, |b, re| Point { re: Some(re), ..b })),
            (
                cav,
                "nx",
                plan.resolutions
                    .iter()
                    .map(|&nx| Point { nx, ..base })
                    .collect(),
            ),
        ];
        for (case, axis, points) in sweeps {
            out.push(Task::Points {
                variant,
                case: case.probe(),
                axis,
                points,
            });
        }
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

/// The variant of `kernel` in `KERNEL_VARIANTS` (the plans name only those kernels; an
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
