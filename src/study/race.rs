//! The race: the cheapest configuration that reaches a target accuracy on cavity-re100, on
//! 1 thread and on 2, beside a peer's measured time. Runs go one at a time (never two at
//! once: their wall times are the result), each on its own pool of `threads` threads.
//!
//! One timing on a shared machine varies by 10–40 %, more than the gap between the best
//! configurations, so the finalists (those that reached the target within [`CLOSE`] of the
//! fastest) are timed [`TIMINGS`] times in all, taking turns, and ranked by their median.

use crate::run::{run, RunRequest, RunResult, Status};

/// Target accuracy: RMS of U over Ghia's interior points against the FD reference. The
/// default is the peer's own error by that metric (PySPH's cavity example, nx = 50,
/// reference_data/peers/pysph_cavity.csv).
#[derive(Clone, Copy, Debug)]
pub struct Target {
    pub u: f64,
    pub v: f64,
}

pub const PEER_TARGET: Target = Target {
    u: 0.0081,
    v: 0.0143,
};

/// One configuration: a variant spec (with its step-rule and sound-speed keys) and nx.
#[derive(Clone, Copy, Debug)]
pub struct Config {
    pub spec: &'static str,
    pub nx: usize,
}

const fn c(spec: &'static str, nx: usize) -> Config {
    Config { spec, nx }
}

/// What the race tries, from the convergence study's fastest steady cavity-re100 runs under
/// the target (Wendland C4 at h/Δx 1.6–2 at nx = 40) towards coarser resolutions, where a
/// wider kernel buys accuracy per particle, and a lower sound speed (fewer acoustic steps,
/// more compressibility error). The losers stay in the table: they show where the target
/// stops being reached. The nx = 24-26 and c/U = 4 rows were added when the cavity errors
/// came to be scored over 24 L/U after the steady verdict, which doubled each run's time;
/// c/U = 4 at nx = 30 when c/U = 4 at nx = 28 came out no worse than c/U = 5 there.
/// `recommended` itself reaches the target at nx = 30 (0.79 % and 0.86 %; at nx = 20 it is at
/// 2.29 % and 1.56 %), with two rate evaluations per step.
pub const FULL: &[Config] = &[
    c("recommended", 30),
    c("recommended", 26),
    c("recommended", 24),
    c("recommended-summation", 40),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=1.6", 40),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 32),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 30),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 28),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 24),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=5",
        28,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=4",
        26,
    ),
];

/// Minutes: the same kinds of configuration, too coarse to reach the target.
pub const QUICK: &[Config] = &[
    c("recommended-summation", 16),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 16),
];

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
    /// Steady and within the target on both lines.
    pub reached: bool,
    pub chosen: bool,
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
            "sphbench run --scene cavity-re100 --variant {} --nx {} --threads {}",
            self.config.spec, self.config.nx, self.threads
        )
    }
}

/// Runs one configuration on a pool of `threads` threads.
pub fn run_config(config: Config, threads: usize, target: Target) -> crate::Result<Entry> {
    let variant = crate::variant::load(config.spec)?;
    let req = RunRequest::new("cavity-re100", variant, config.nx)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    let result = pool.install(|| run(&req, &mut |_| {}))?;
    let e = &result.errors;
    let reached = result.status == Status::Steady
        && e.u_rms.is_some_and(|u| u <= target.u)
        && e.v_rms.is_some_and(|v| v <= target.v);
    Ok(Entry {
        config,
        threads,
        timings: vec![result.wall_seconds],
        result,
        reached,
        chosen: false,
    })
}

/// The entries that reached the target on `threads` threads within [`CLOSE`] of the fastest
/// of them, by first timing.
pub fn finalists(entries: &[Entry], threads: usize) -> Vec<usize> {
    let reached = |e: &&Entry| e.threads == threads && e.eligible();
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
    if (a.steps, a.errors.u_rms, a.errors.v_rms) != (b.steps, b.errors.u_rms, b.errors.v_rms) {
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

/// Marks, per thread count, the fastest eligible entry (none if none is).
pub fn choose(entries: &mut [Entry]) {
    let mut counts: Vec<usize> = entries.iter().map(|e| e.threads).collect();
    counts.sort();
    counts.dedup();
    for t in counts {
        let best = entries
            .iter()
            .enumerate()
            .filter(|(_, e)| e.threads == t && e.eligible())
            .min_by(|a, b| a.1.result.wall_seconds.total_cmp(&b.1.result.wall_seconds))
            .map(|(i, _)| i);
        if let Some(i) = best {
            entries[i].chosen = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            chosen: false,
        }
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
        assert_eq!(finalists(&e, 1), [0, 1]);
        assert_eq!(finalists(&e, 2), [4]);
        assert!(finalists(&e, 3).is_empty());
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
        choose(&mut e);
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
        choose(&mut e);
        assert_eq!(
            e.iter().map(|x| x.chosen).collect::<Vec<_>>(),
            [false, false, true]
        );
        assert_eq!(finalists(&e, 2), [2]);
    }

    #[test]
    fn every_configuration_names_a_variant_that_loads() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        for cfg in FULL.iter().chain(QUICK) {
            crate::variant::load(cfg.spec).unwrap();
        }
    }
}
