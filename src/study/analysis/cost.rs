//! What a study cost, per level (problem and resolution) and in all: core-seconds (wall time
//! × the threads the run had), steps and particle-steps (fluid particles × steps, over every
//! level a grid sequence climbed). A run planned in several families is one run: it is
//! counted once, by its key.

use std::collections::BTreeMap;

use crate::study::store::Record;

/// The cost of the runs at one level, or of a whole study (`scene` "all", `nx` 0).
#[derive(Clone, Debug, PartialEq)]
pub struct Cost {
    pub scene: String,
    pub nx: usize,
    pub runs: usize,
    pub core_seconds: f64,
    pub steps: u64,
    pub particle_steps: f64,
}

impl Cost {
    fn new(scene: &str, nx: usize) -> Self {
        Cost {
            scene: scene.into(),
            nx,
            runs: 0,
            core_seconds: 0.0,
            steps: 0,
            particle_steps: 0.0,
        }
    }

    fn add(&mut self, r: &Record) {
        self.runs += 1;
        // A run refused before its first step has no wall time.
        let wall = if r.wall_seconds.is_finite() {
            r.wall_seconds
        } else {
            0.0
        };
        self.core_seconds += wall * r.threads.max(1) as f64;
        self.steps += r.steps;
        self.particle_steps += r.particle_steps;
    }

    /// Core time per particle-step, in nanoseconds (NaN without particle-steps).
    pub fn ns_per_particle_step(&self) -> f64 {
        match self.particle_steps > 0.0 {
            true => 1e9 * self.core_seconds / self.particle_steps,
            false => f64::NAN,
        }
    }
}

/// The cost of each level, by problem then nx, and the total last.
pub fn levels(rows: &[Record]) -> Vec<Cost> {
    let mut seen = std::collections::BTreeSet::new();
    let mut by: BTreeMap<(&str, usize), Cost> = BTreeMap::new();
    let mut total = Cost::new("all", 0);
    for r in rows.iter().filter(|r| seen.insert(r.key.as_str())) {
        by.entry((r.scene.as_str(), r.nx))
            .or_insert_with(|| Cost::new(&r.scene, r.nx))
            .add(r);
        total.add(r);
    }
    by.into_values().chain(std::iter::once(total)).collect()
}

/// One variant's own runs (family `base`) per problem: (nx, core-seconds) in nx order, for
/// how the cost grows with resolution.
pub fn growth(rows: &[Record], variant: &str) -> BTreeMap<String, Vec<(usize, f64)>> {
    let mut out: BTreeMap<String, Vec<(usize, f64)>> = BTreeMap::new();
    for r in rows
        .iter()
        .filter(|r| r.spec == variant && r.family == "base" && r.wall_seconds.is_finite())
    {
        let pts = out.entry(r.scene.clone()).or_default();
        if !pts.iter().any(|p| p.0 == r.nx) {
            pts.push((r.nx, r.wall_seconds * r.threads.max(1) as f64));
        }
    }
    for pts in out.values_mut() {
        pts.sort_by_key(|p| p.0);
    }
    out
}

/// The widest spread of core time per particle-step between the stored runs of one variant
/// on one problem and resolution: what a wall-time ratio of two runs made at different times
/// on a shared machine is worth.
#[derive(Clone, Debug, PartialEq)]
pub struct Spread {
    /// The slowest run's time per particle-step over the fastest's.
    pub ratio: f64,
    pub spec: String,
    pub scene: String,
    pub nx: usize,
}

/// The [`Spread`] over every variant, problem and resolution with two or more distinct runs.
pub fn pace_spread(rows: &[Record]) -> Option<Spread> {
    let mut seen = std::collections::BTreeSet::new();
    let mut by: BTreeMap<(&str, &str, usize), (f64, f64)> = BTreeMap::new();
    for r in rows.iter().filter(|r| {
        r.particle_steps > 0.0 && r.wall_seconds.is_finite() && seen.insert(r.key.as_str())
    }) {
        let pace = r.wall_seconds * r.threads.max(1) as f64 / r.particle_steps;
        let (lo, hi) = by
            .entry((r.spec.as_str(), r.scene.as_str(), r.nx))
            .or_insert((pace, pace));
        (*lo, *hi) = (lo.min(pace), hi.max(pace));
    }
    by.into_iter()
        .map(|((spec, scene, nx), (lo, hi))| Spread {
            ratio: hi / lo,
            spec: spec.into(),
            scene: scene.into(),
            nx,
        })
        .max_by(|a, b| a.ratio.total_cmp(&b.ratio))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A key planned twice costs once; a refused run counts as a run without time; the
    /// total is the sum of the levels.
    #[test]
    fn levels_count_each_run_once_and_total_them() {
        let mut a = Record::example();
        (a.key, a.scene, a.nx) = ("0000000000000001".into(), "s".into(), 20);
        (a.threads, a.wall_seconds) = (2, 3.0);
        (a.steps, a.particle_steps) = (100, 4e4);
        let mut twice = a.clone();
        twice.family = "kernel".into();
        let mut b = a.clone();
        (b.key, b.nx, b.threads, b.wall_seconds) = ("0000000000000002".into(), 40, 1, 5.0);
        let mut refused = b.clone();
        (refused.key, refused.wall_seconds, refused.steps) =
            ("0000000000000003".into(), f64::NAN, 0);
        refused.particle_steps = 0.0;
        let c = levels(&[a, twice, b, refused]);
        assert_eq!(c.len(), 3);
        assert_eq!((c[0].nx, c[0].runs, c[0].core_seconds), (20, 1, 6.0));
        assert_eq!((c[1].nx, c[1].runs, c[1].core_seconds), (40, 2, 5.0));
        assert_eq!((c[2].scene.as_str(), c[2].runs), ("all", 3));
        assert_eq!((c[2].core_seconds, c[2].steps), (11.0, 200));
        assert!((c[0].ns_per_particle_step() - 1.5e5).abs() < 1e-6);
    }

    /// The spread compares distinct runs of one variant, problem and nx: a key stored twice
    /// is one run, and another nx is another group.
    #[test]
    fn pace_spread_is_the_widest_within_one_group() {
        let mut a = Record::example();
        (a.key, a.scene, a.nx, a.threads) = ("1".into(), "s".into(), 20, 1);
        (a.wall_seconds, a.particle_steps) = (1.0, 1e6);
        let mut slow = a.clone();
        (slow.key, slow.wall_seconds) = ("2".into(), 2.5);
        let mut other_nx = a.clone();
        (other_nx.key, other_nx.nx, other_nx.wall_seconds) = ("3".into(), 40, 100.0);
        assert_eq!(
            pace_spread(&[a.clone(), a.clone()]).map(|s| s.ratio),
            Some(1.0)
        );
        let s = pace_spread(&[a, slow, other_nx]).unwrap();
        assert!((s.ratio - 2.5).abs() < 1e-12 && s.nx == 20, "{s:?}");
    }
}

/// One run of a level in a form of the viscous step.
#[derive(Clone, Debug)]
pub struct Side {
    pub steps: u64,
    pub core_seconds: f64,
    /// The scored error (`Record::error`) and its standard error, where the run is usable.
    pub error: Option<f64>,
    pub se: f64,
    pub status: String,
}

/// A level run by both forms: `explicit` (the viscous term in the rates) and `implicit`.
#[derive(Clone, Debug)]
pub struct ViscousPair {
    pub scene: String,
    pub nx: usize,
    pub explicit: Side,
    pub implicit: Side,
}

/// The levels where `explicit` and `implicit` (a variant that differs in `viscous_step`)
/// both have a run of their own (family `base`), by problem then nx.
pub fn viscous_pairs(rows: &[Record], explicit: &str, implicit: &str) -> Vec<ViscousPair> {
    use super::verdicts::{repeats, se, status_of, usable};
    let side = |r: &Record| Side {
        steps: r.steps,
        core_seconds: r.wall_seconds * r.threads.max(1) as f64,
        error: r.error().filter(|_| usable(r)),
        se: se(r),
        status: status_of(r),
    };
    let own = |spec: &str| -> BTreeMap<(String, usize), &Record> {
        rows.iter()
            .filter(|r| r.spec == spec && r.family == "base" && !repeats(r))
            .map(|r| ((r.scene.clone(), r.nx), r))
            .collect()
    };
    let (e, i) = (own(explicit), own(implicit));
    e.iter()
        .filter_map(|(level, re)| {
            i.get(level).map(|ri| ViscousPair {
                scene: level.0.clone(),
                nx: level.1,
                explicit: side(re),
                implicit: side(ri),
            })
        })
        .collect()
}
