//! The race: the cheapest configuration that reaches a peer's accuracy, on 1 thread and on
//! 2, beside the peer's measured time: on cavity-re100 (a steady state) and on taylor-green
//! (particles that move, scored at t = 2). Runs go one at a time (never two at once: their
//! wall times are the result), each on its own pool of `threads` threads.
//!
//! One timing on a shared machine varies by 10–40 %, more than the gap between the best
//! configurations, so the finalists (those that reached the target within [`CLOSE`] of the
//! fastest) are timed [`TIMINGS`] times in all, taking turns, and ranked by their median.
//! A steady row is chosen only if it also passes the long-time check of the convergence
//! study (`verdicts::long_time_threshold`: run to twice its steady end, errors moved by at most
//! 0.05 % of U or two standard errors), so that the race's answer does not depend on when
//! the run happened to stop.

use crate::run::{run, RunOptions, RunRequest, RunResult, Status};
use crate::study::analysis::verdicts::{larger_se, long_time_change, long_time_threshold};
use crate::study::peers::Peer;

/// Target accuracy. On the cavity: RMS of U over Ghia's interior points against the FD
/// reference, at a steady state. On taylor-green: the particle L2 over max|v_exact| at the
/// last scored time (t = 2). The defaults are the peers' own errors by these metrics
/// (reference_data/peers/).
#[derive(Clone, Copy, Debug)]
pub struct Target {
    pub u: f64,
    pub v: f64,
    pub l2: f64,
}

/// The peer each problem's race runs against: PySPH's own example with this scheme (in its
/// label, any case) at its default resolution.
pub const RACE_PEERS: &[(&str, &str, usize)] = &[
    ("cavity-re100", "(tvf)", 50),
    ("taylor-green", "(edac)", 50),
];

/// The stored row the race on `scene` runs against.
pub fn race_peer<'a>(peers: &'a [Peer], scene: &str) -> Option<&'a Peer> {
    let &(_, scheme, nx) = RACE_PEERS.iter().find(|r| r.0 == scene)?;
    peers
        .iter()
        .find(|p| p.scene == scene && p.nx == nx && p.label.to_lowercase().contains(scheme))
}

/// The target: the race peers' own errors by our metric (reference_data/peers/).
pub fn peer_target(peers: &[Peer]) -> Result<Target, String> {
    let missing = |scene: &str| {
        format!("no stored peer row for the {scene} race (reference_data/peers/; `sphbench peers` makes it)")
    };
    let cavity = race_peer(peers, "cavity-re100").ok_or_else(|| missing("cavity-re100"))?;
    let tg = race_peer(peers, "taylor-green").ok_or_else(|| missing("taylor-green"))?;
    let (u, v, l2) = (cavity.u_rms, cavity.v_rms, tg.l2);
    match (u, v, l2) {
        (Some(u), Some(v), Some(l2)) => Ok(Target { u, v, l2 }),
        _ => Err("the race's peer rows lack their errors (u_rms, v_rms on the cavity, l2 on taylor-green)".into()),
    }
}

impl Target {
    /// Whether a run reached the target: steady within u and v, or completed within L2.
    pub fn reached(&self, r: &RunResult) -> bool {
        let e = &r.errors;
        match r.status {
            Status::Steady => {
                e.u_rms.is_some_and(|u| u <= self.u) && e.v_rms.is_some_and(|v| v <= self.v)
            }
            Status::Completed => l2(r).is_some_and(|x| x <= self.l2),
            _ => false,
        }
    }
}

/// The particle L2 at the last scored time of a transient run.
pub fn l2(r: &RunResult) -> Option<f64> {
    r.checkpoints.last().map(|c| c.l2)
}

/// One configuration: a problem, a variant spec (with its step-rule and sound-speed keys)
/// and nx.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    pub scene: &'static str,
    pub spec: &'static str,
    pub nx: usize,
}

const fn c(spec: &'static str, nx: usize) -> Config {
    Config {
        scene: "cavity-re100",
        spec,
        nx,
    }
}

const fn tg(spec: &'static str, nx: usize) -> Config {
    Config {
        scene: "taylor-green",
        spec,
        nx,
    }
}

/// What the race tries on the cavity: `recommended`, and the members that ran clean in its
/// predecessor's families in the convergence study (the Tait EOS, the Gaussian kernel: both
/// `recommended-pb16+…` there) on `recommended` itself, at resolutions down to where
/// cleanliness or the target stops. The losers stay in the table, with their flags. The old
/// base with a wide Wendland C4, and the same at a lower sound speed (fewer acoustic steps,
/// more compressibility error), show what a flagged or Ma > 0.1 run would have bought.
/// The Gaussian member also with the lagged kick–drift–kick: one rate evaluation per step
/// where the predictor–corrector takes two, at the price of first order in the viscous and
/// continuity terms, which the race measures rather than assumes.
/// On taylor-green: `recommended` from the peer's nx = 50 down (convergence.md has its
/// errors there), and with more δ-SPH density diffusion (δ = 0.2 and 0.3 against its 0.1,
/// both clean members of the δ sweep on cavity-re100), which lowers the error at a given nx
/// on this problem (docs/performance.md, the race).
pub const FULL: &[Config] = &[
    c("recommended", 30),
    c("recommended", 26),
    c("recommended+eos=tait", 26),
    c("recommended+eos=tait", 24),
    c("recommended+eos=tait", 22),
    c("recommended+kernel=gaussian", 24),
    c("recommended+kernel=gaussian", 22),
    c("recommended+kernel=gaussian", 20),
    c("recommended+kernel=gaussian", 18),
    c("recommended+kernel=gaussian+integrator=kdk-lagged", 22),
    c("recommended+kernel=gaussian+integrator=kdk-lagged", 20),
    c("recommended+kernel=gaussian+integrator=kdk-lagged", 18),
    c("recommended-summation", 40),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 30),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=5",
        28,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=4",
        26,
    ),
    tg("recommended", 50),
    tg("recommended", 45),
    tg("recommended", 40),
    tg("recommended+delta_sph=0.2", 40),
    tg("recommended+delta_sph=0.2", 35),
    tg("recommended+delta_sph=0.3", 40),
    tg("recommended+delta_sph=0.3", 35),
    tg("recommended+delta_sph=0.3", 30),
];

/// Minutes: the same kinds of configuration, too coarse to reach the target.
pub const QUICK: &[Config] = &[
    c("recommended-summation", 16),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 16),
    tg("recommended", 15),
];

/// The problems of `configs`, in the order they first appear (the order the race runs them).
pub fn scenes(configs: impl IntoIterator<Item = Config>) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for c in configs {
        if !out.contains(&c.scene) {
            out.push(c.scene);
        }
    }
    out
}

/// The weak-compressibility convention the peer's own cavity example keeps (c = 10 U,
/// Ma = 0.1): a configuration at a lower sound speed may reach the target but is not chosen,
/// since its density error (of order Ma²) is not what the peer pays for.
pub const MIN_C_OVER_U: f64 = 10.0;

/// Timings of a finalist, and how close to the fastest first timing a configuration that
/// reached the target must be to become one.
pub const TIMINGS: usize = 3;
pub const CLOSE: f64 = 1.25;

/// One configuration run on `threads` threads.
#[derive(Clone, Debug)]
pub struct Entry {
    pub config: Config,
    pub threads: usize,
    /// The first run; for a finalist its `wall_seconds` is the median of `timings`.
    pub result: RunResult,
    /// Every wall time measured, in order (one, or [`TIMINGS`] for a finalist).
    pub timings: Vec<f64>,
    /// Within the target ([`Target::reached`]).
    pub reached: bool,
    /// The long-time check, for the steady entries [`choose`] considered.
    pub long: Option<LongCheck>,
    pub chosen: bool,
}

/// A steady run beside its rerun to twice its simulated time.
#[derive(Clone, Debug, PartialEq)]
pub struct LongCheck {
    /// The rerun's end time (the case's time unit), its status and its u and v errors.
    pub t_end: f64,
    pub status: Status,
    pub errors: Option<(f64, f64)>,
    /// max(|Δu|, |Δv|), and the threshold it is held to.
    pub change: Option<f64>,
    pub threshold: f64,
    pub passed: bool,
}

impl LongCheck {
    /// The check of `first` against `long`, its rerun: passed when the rerun ended clean
    /// and steady and moved u and v by at most [`long_time_threshold`].
    pub fn of(first: &RunResult, long: &RunResult) -> LongCheck {
        let pair = |r: &RunResult| r.errors.u_rms.zip(r.errors.v_rms);
        let se = |r: &RunResult| larger_se(r.errors.u_sem, r.errors.v_sem);
        let usable = long.status == Status::Steady && long.clean;
        let errors = pair(long).filter(|_| usable);
        let change = pair(first).zip(errors).map(|(a, b)| long_time_change(a, b));
        let threshold = long_time_threshold(se(first), se(long));
        LongCheck {
            t_end: long.simulated_time_scaled,
            status: long.status,
            errors,
            change,
            threshold,
            passed: change.is_some_and(|c| c <= threshold),
        }
    }
}

impl Entry {
    /// Whether the entry may be a finalist and be chosen: it reached the target, ran clean
    /// (no soft failure after the ramp, no drift), at c ≥ [`MIN_C_OVER_U`] U.
    pub fn eligible(&self) -> bool {
        self.reached && self.result.clean && self.result.c_over_u >= MIN_C_OVER_U - 1e-9
    }

    /// The `sphbench run` command that reproduces this row.
    pub fn command(&self) -> String {
        format!(
            "sphbench run --scene {} --variant {} --nx {} --threads {}",
            self.config.scene, self.config.spec, self.config.nx, self.threads
        )
    }
}

/// Runs one configuration on a pool of `threads` threads.
pub fn run_config(config: Config, threads: usize, target: Target) -> crate::Result<Entry> {
    let variant = crate::variant::load(config.spec)?;
    let req = RunRequest::new(config.scene, variant, config.nx)?;
    let result = run_on(&req, threads)?;
    let reached = target.reached(&result);
    Ok(Entry {
        config,
        threads,
        timings: vec![result.wall_seconds],
        result,
        reached,
        long: None,
        chosen: false,
    })
}

/// The long-time check of a steady entry: its configuration rerun on its threads to twice
/// the simulated time of its first run.
pub fn long_check(entry: &Entry) -> crate::Result<LongCheck> {
    let c = entry.config;
    let mut req = RunRequest::new(c.scene, crate::variant::load(c.spec)?, c.nx)?;
    req.options = RunOptions {
        t_end: Some(2.0 * entry.result.simulated_time_scaled),
        ..RunOptions::default()
    };
    let long = run_on(&req, entry.threads)?;
    Ok(LongCheck::of(&entry.result, &long))
}

/// `req` run on a pool of its own of `threads` threads.
fn run_on(req: &RunRequest, threads: usize) -> crate::Result<RunResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    pool.install(|| run(req, &mut |_| {}))
}

/// The entries of `scene` that reached the target on `threads` threads within [`CLOSE`] of
/// the fastest of them, by first timing.
pub fn finalists(entries: &[Entry], scene: &str, threads: usize) -> Vec<usize> {
    let reached = |e: &&Entry| e.config.scene == scene && e.threads == threads && e.eligible();
    let Some(best) = entries
        .iter()
        .filter(reached)
        .map(|e| e.timings[0])
        .min_by(f64::total_cmp)
    else {
        return Vec::new();
    };
    (0..entries.len())
        .filter(|&i| reached(&&entries[i]) && entries[i].timings[0] <= CLOSE * best)
        .collect()
}

/// Runs an entry's configuration once more and adds the timing; its wall time becomes the
/// median. The run must repeat the first one step for step (the results are deterministic),
/// or the timings would not be of the same work.
pub fn retime(entry: &mut Entry, target: Target) -> crate::Result<()> {
    let again = run_config(entry.config, entry.threads, target)?;
    let (a, b) = (&entry.result, &again.result);
    let same = |r: &RunResult| (r.steps, r.errors.u_rms, r.errors.v_rms, l2(r));
    if same(a) != same(b) {
        let said = |r: &RunResult| {
            format!(
                "{} steps, u {:?}, v {:?}",
                r.steps, r.errors.u_rms, r.errors.v_rms
            )
        };
        return Err(crate::Error::NotReproducible(format!(
            "{} at nx = {}: {}, then {}",
            entry.config.spec,
            entry.config.nx,
            said(a),
            said(b)
        )));
    }
    entry.timings.push(b.wall_seconds);
    entry.result.wall_seconds = median(&entry.timings);
    Ok(())
}

fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Marks, per problem and thread count, the fastest eligible entry that passes `check`
/// (none if none does). `check` is asked for steady entries only, fastest first, and only
/// until one passes; a configuration checked on one thread count is not rerun for the other
/// (the results are the same bits on any number of threads).
pub fn choose(
    entries: &mut [Entry],
    mut check: impl FnMut(&Entry) -> crate::Result<LongCheck>,
) -> crate::Result<()> {
    let mut cells: Vec<(&str, usize)> = entries
        .iter()
        .map(|e| (e.config.scene, e.threads))
        .collect();
    cells.sort();
    cells.dedup();
    for (scene, t) in cells {
        let mut order: Vec<usize> = (0..entries.len())
            .filter(|&i| {
                let e = &entries[i];
                e.config.scene == scene && e.threads == t && e.eligible()
            })
            .collect();
        order.sort_by(|&a, &b| {
            let wall = |i: usize| entries[i].result.wall_seconds;
            wall(a).total_cmp(&wall(b))
        });
        for i in order {
            if entries[i].result.status == Status::Steady && !passes_long(entries, i, &mut check)? {
                continue;
            }
            entries[i].chosen = true;
            break;
        }
    }
    Ok(())
}

/// Whether entry `i` passes its long-time check: the one already made for its configuration
/// (on the other thread count), else `check`'s; kept in the entry either way.
fn passes_long(
    entries: &mut [Entry],
    i: usize,
    check: &mut impl FnMut(&Entry) -> crate::Result<LongCheck>,
) -> crate::Result<bool> {
    let c = entries[i].config;
    let done = entries
        .iter()
        .find_map(|e| e.long.clone().filter(|_| e.config == c));
    let long = match done {
        Some(l) => l,
        None => check(&entries[i])?,
    };
    let passed = long.passed;
    entries[i].long = Some(long);
    Ok(passed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::analysis::verdicts::LONG_TIME_FLOOR;

    /// The race's targets are the committed peer rows at the examples' default resolution.
    #[test]
    fn the_target_is_the_stored_race_peers_errors() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reference_data/peers");
        let peers = crate::study::peers::load(&dir).unwrap();
        let t = peer_target(&peers).unwrap();
        let cavity = race_peer(&peers, "cavity-re100").unwrap();
        assert_eq!(
            (cavity.nx, t.u, t.v),
            (50, cavity.u_rms.unwrap(), cavity.v_rms.unwrap())
        );
        assert_eq!(t.l2, race_peer(&peers, "taylor-green").unwrap().l2.unwrap());
        let others: Vec<Peer> = peers.into_iter().filter(|p| p.nx != 50).collect();
        assert!(peer_target(&others).is_err(), "no race peer, no target");
    }

    fn entry(threads: usize, wall: f64, reached: bool) -> Entry {
        let mut result = RunResult::default();
        result.wall_seconds = wall;
        result.clean = true;
        result.c_over_u = 10.0;
        Entry {
            config: c("x", 8),
            threads,
            result,
            timings: vec![wall],
            reached,
            long: None,
            chosen: false,
        }
    }

    /// No entry of these tests is steady, so no long-time check may be asked for.
    fn unchecked(_: &Entry) -> crate::Result<LongCheck> {
        panic!("a long-time check asked for an entry that is not steady")
    }

    #[test]
    fn finalists_are_the_reached_entries_close_to_the_fastest() {
        let e = vec![
            entry(1, 10.0, true),
            entry(1, 12.4, true),
            entry(1, 12.6, true),
            entry(1, 8.0, false),
            entry(2, 10.0, true),
        ];
        assert_eq!(finalists(&e, "cavity-re100", 1), [0, 1]);
        assert_eq!(finalists(&e, "cavity-re100", 2), [4]);
        assert!(finalists(&e, "cavity-re100", 3).is_empty());
        assert!(finalists(&e, "taylor-green", 1).is_empty());
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0]), 2.5);
    }

    #[test]
    fn one_chosen_per_thread_count_and_only_among_those_that_reached() {
        let mut e = vec![
            entry(1, 5.0, false),
            entry(1, 9.0, true),
            entry(1, 7.0, true),
            entry(2, 1.0, false),
            entry(2, 4.0, true),
            entry(3, 1.0, false),
        ];
        choose(&mut e, unchecked).unwrap();
        let chosen: Vec<bool> = e.iter().map(|x| x.chosen).collect();
        assert_eq!(chosen, [false, false, true, false, true, false]);
    }

    /// A faster entry that reached the target but flagged, or ran below c = 10 U, is not
    /// chosen.
    #[test]
    fn flagged_or_low_sound_speed_entries_are_not_chosen() {
        let mut e = vec![
            entry(2, 1.0, true),
            entry(2, 2.0, true),
            entry(2, 3.0, true),
        ];
        e[0].result.clean = false;
        e[1].result.c_over_u = 4.0;
        choose(&mut e, unchecked).unwrap();
        assert_eq!(
            e.iter().map(|x| x.chosen).collect::<Vec<_>>(),
            [false, false, true]
        );
        assert_eq!(finalists(&e, "cavity-re100", 2), [2]);
    }

    /// Taylor–Green is reached by its L2 at the last checkpoint, when it completed; the
    /// cavity by u and v at a steady state. Each problem has its own chosen row.
    #[test]
    fn each_problem_has_its_target_and_its_chosen_row() {
        let t = Target {
            u: 0.01,
            v: 0.01,
            l2: 0.02,
        };
        let mut r = RunResult::default();
        r.status = Status::Completed;
        r.checkpoints = vec![crate::score::Checkpoint {
            l2: 0.015,
            ..Default::default()
        }];
        assert!(t.reached(&r));
        r.checkpoints[0].l2 = 0.025;
        assert!(!t.reached(&r));
        r.status = Status::Steady;
        r.errors.u_rms = Some(0.005);
        r.errors.v_rms = Some(0.02);
        assert!(!t.reached(&r), "v above its target");
        r.errors.v_rms = Some(0.005);
        assert!(t.reached(&r));
        let mut e = vec![entry(1, 3.0, true), entry(1, 5.0, true)];
        e[1].config = tg("x", 8);
        choose(&mut e, unchecked).unwrap();
        assert!(e[0].chosen && e[1].chosen);
    }

    fn steady(u: f64, v: f64, se: f64) -> RunResult {
        let mut r = RunResult::default();
        (r.status, r.clean, r.c_over_u) = (Status::Steady, true, 10.0);
        r.simulated_time_scaled = 46.0;
        (r.errors.u_rms, r.errors.v_rms) = (Some(u), Some(v));
        (r.errors.u_sem, r.errors.v_sem) = (Some(se), Some(se));
        r
    }

    /// The change is held to max(0.05 % of U, two standard errors of the change); a rerun
    /// that is not clean and steady fails.
    #[test]
    fn the_long_time_check_holds_the_change_to_its_threshold() {
        let first = steady(0.0070, 0.0030, 1e-5);
        let near = LongCheck::of(&first, &steady(0.0074, 0.0032, 1e-5));
        assert!(near.passed && (near.change.unwrap() - 4e-4).abs() < 1e-12);
        assert_eq!(near.threshold, LONG_TIME_FLOOR);
        assert!(!LongCheck::of(&first, &steady(0.0076, 0.0030, 1e-5)).passed);
        let noisy = LongCheck::of(&first, &steady(0.0076, 0.0030, 4e-4));
        assert!(noisy.passed, "two SE of the change exceed the floor");
        let mut flagged = steady(0.0070, 0.0030, 1e-5);
        flagged.clean = false;
        let f = LongCheck::of(&first, &flagged);
        assert!(!f.passed && f.errors.is_none() && f.change.is_none());
    }

    /// The fastest eligible steady entry whose long-time check fails is passed over for the
    /// next; a configuration is checked once for both thread counts.
    #[test]
    fn a_steady_row_is_chosen_only_if_its_long_time_check_passes() {
        let mut e = vec![
            entry(1, 5.0, true),
            entry(1, 7.0, true),
            entry(2, 3.0, true),
        ];
        e[1].config.nx = 10;
        for x in &mut e {
            let wall = x.result.wall_seconds;
            x.result = steady(0.007, 0.003, 1e-5);
            x.result.wall_seconds = wall;
        }
        let mut asked = Vec::new();
        choose(&mut e, |x| {
            asked.push((x.config.nx, x.threads));
            // The nx = 8 configuration drifts when run longer; nx = 10 holds.
            let u = if x.config.nx == 8 { 0.009 } else { 0.007 };
            Ok(LongCheck::of(&x.result, &steady(u, 0.003, 1e-5)))
        })
        .unwrap();
        assert_eq!(asked, [(8, 1), (10, 1)], "nx = 8 is checked once");
        assert_eq!(
            e.iter().map(|x| x.chosen).collect::<Vec<_>>(),
            [false, true, false]
        );
        assert!(e.iter().all(|x| x.long.is_some()));
    }

    #[test]
    fn every_configuration_names_a_variant_that_loads_at_a_resolution_its_scene_takes() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        for cfg in FULL.iter().chain(QUICK) {
            crate::variant::load(cfg.spec).unwrap();
            let problem = crate::problem::lookup(cfg.scene).unwrap();
            crate::problem::case(problem, cfg.nx, None).unwrap();
        }
    }
}
