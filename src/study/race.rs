//! The race: the cheapest configuration that reaches a target accuracy on cavity-re100, on
//! 1 thread and on 2, beside a peer's measured time. Runs go one at a time (never two at
//! once: their wall times are the result), each on its own pool of `threads` threads.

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
    c("recommended-summation", 40),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=1.6", 40),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 32),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 30),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 28),
    c("recommended-summation+kernel=wendland-c4+h_over_dx=2", 24),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=7",
        30,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=7",
        28,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=5",
        30,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=5",
        28,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=5",
        26,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=5",
        24,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=4",
        30,
    ),
    c(
        "recommended-summation+kernel=wendland-c4+h_over_dx=2+c_over_u=4",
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

/// One configuration run on `threads` threads.
#[derive(Clone, Debug)]
pub struct Entry {
    pub config: Config,
    pub threads: usize,
    pub result: RunResult,
    /// Steady and within the target on both lines.
    pub reached: bool,
    pub chosen: bool,
}

impl Entry {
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
        result,
        reached,
        chosen: false,
    })
}

/// Marks, per thread count, the fastest entry that reached the target (none if none did).
pub fn choose(entries: &mut [Entry]) {
    let mut counts: Vec<usize> = entries.iter().map(|e| e.threads).collect();
    counts.sort();
    counts.dedup();
    for t in counts {
        let best = entries
            .iter()
            .enumerate()
            .filter(|(_, e)| e.threads == t && e.reached)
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
        Entry {
            config: c("x", 8),
            threads,
            result,
            reached,
            chosen: false,
        }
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
