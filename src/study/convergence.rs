//! Runs a plan against the result store: resolves every planned run to its key, skips the
//! stored ones, runs the rest on `jobs` workers and stores each record as it ends. The
//! records come back in plan order, so the tables do not depend on which run ended first.

use super::matrix::{Planned, Start};
use super::store::{key, Earlier, Record, Store, Unusable};
use crate::error::{Error, Result};
use crate::run::{run, RunOptions, RunRequest};
use crate::variant::Variant;

/// How to execute a plan.
#[derive(Clone, Copy, Debug)]
pub struct Execution {
    /// Concurrent runs; each gets max(1, threads / jobs) threads.
    pub jobs: usize,
    pub threads: usize,
    /// Ignore the store (records are still written).
    pub fresh: bool,
    /// Run only the planned runs with index % n == i.
    pub shard: Option<(usize, usize)>,
    /// Start the runs in plan order (the plan orders them itself) rather than by tier and
    /// cost.
    pub plan_order: bool,
}

/// A planned run resolved to its variant and key.
pub struct Resolved {
    pub planned: Planned,
    pub variant: Variant,
    pub key: String,
    pub revision: String,
    /// Its keys at earlier revisions shown to give the same numbers ([`Store::equivalent`]),
    /// with those revisions.
    pub earlier: Vec<(String, String)>,
}

impl Resolved {
    /// Its record: at this revision, else at an equivalent earlier one.
    pub fn record(&self, store: &Store) -> Option<Record> {
        self.lookup(store).ok()
    }

    /// Its record, or why none counts: a file under one of its keys must hold this run
    /// (scene, resolution, step options, components, and the revision of that key), or it
    /// is rejected and the run is done again.
    pub fn lookup(&self, store: &Store) -> std::result::Result<Record, Unusable> {
        let mut rejected = None;
        let keys = std::iter::once((&self.key, &self.revision))
            .chain(self.earlier.iter().map(|(k, r)| (k, r)));
        for (key, revision) in keys {
            match store.read(key) {
                Ok(rec) => match self.disagreement(&rec, revision) {
                    None => return Ok(rec),
                    Some(why) => rejected = Some(why),
                },
                Err(Unusable::Rejected(why)) => rejected = Some(why),
                Err(Unusable::Missing) => {}
            }
        }
        Err(rejected.map_or(Unusable::Missing, Unusable::Rejected))
    }

    /// What in a record disagrees with this planned run, if anything.
    fn disagreement(&self, r: &Record, revision: &str) -> Option<String> {
        use crate::registry::Family;
        let p = &self.planned;
        let v = &self.variant;
        let checks = [
            ("scene", r.scene == p.scene),
            ("nx", r.nx == p.nx),
            ("dt", r.dt == p.dt),
            ("t_end", r.t_end == p.t_end),
            ("revision", r.revision == revision),
            ("kernel", r.kernel == v.component(Family::Kernel)),
            ("density", r.density == v.component(Family::Density)),
            ("viscosity", r.viscosity == v.component(Family::Viscosity)),
            ("wall", r.wall == v.component(Family::Wall)),
            ("eos", r.eos == v.component(Family::Eos)),
            (
                "integrator",
                r.integrator == v.component(Family::Integrator),
            ),
        ];
        let wrong: Vec<&str> = checks.iter().filter(|c| !c.1).map(|c| c.0).collect();
        (!wrong.is_empty()).then(|| {
            format!(
                "record {} disagrees with the planned run {} {} nx={} in {}",
                r.key,
                p.scene,
                p.spec,
                p.nx,
                wrong.join(", ")
            )
        })
    }
}

/// Resolves every planned run (a spec that does not load is a plan error, before any work).
pub fn resolve(plan: &[Planned], revision: &str) -> Result<Vec<Resolved>> {
    resolve_with(plan, revision, &[])
}

/// [`resolve`], with the keys at the `earlier` revisions too.
/// An earlier revision stands for a run only down the chain to the first equivalence that
/// leaves the run's component out.
pub fn resolve_with(
    plan: &[Planned],
    revision: &str,
    earlier: &[Earlier],
) -> Result<Vec<Resolved>> {
    plan.iter()
        .map(|p| {
            let variant = crate::variant::load(&p.spec)?;
            Ok(Resolved {
                key: key(p, &variant, revision),
                revision: revision.to_string(),
                earlier: earlier
                    .iter()
                    .take_while(|e| !e.excludes(&p.scene, &variant))
                    .map(|e| (key(p, &variant, &e.revision), e.revision.clone()))
                    .collect(),
                planned: p.clone(),
                variant,
            })
        })
        .collect()
}

/// The runs of shard k of n (1 ≤ k ≤ n), in plan order: those whose key is the j-th
/// distinct key of the plan with j ≡ k − 1 (mod n). Sharding distinct keys, not plan rows,
/// keeps a run that several families share in one shard only.
pub fn shard<'a>(all: &'a [Resolved], shard: Option<(usize, usize)>) -> Vec<&'a Resolved> {
    let mut index = std::collections::HashMap::new();
    for r in all {
        let next = index.len();
        index.entry(r.key.as_str()).or_insert(next);
    }
    all.iter()
        .filter(|r| shard.is_none_or(|(k, n)| index[r.key.as_str()] % n == k - 1))
        .collect()
}

/// What the store holds of a plan's distinct runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Holding {
    pub distinct: usize,
    /// Valid records of this plan's runs.
    pub held: usize,
    /// Files under a planned key that are not this run's record (they will be rerun), each
    /// with the reason.
    pub rejected: Vec<String>,
}

/// How many distinct keys of `runs` the store already holds, and how many are distinct.
pub fn reusable(runs: &[&Resolved], store: &Store) -> Holding {
    let mut distinct = std::collections::BTreeMap::new();
    for r in runs {
        distinct.entry(r.key.as_str()).or_insert(r);
    }
    let mut h = Holding {
        distinct: distinct.len(),
        ..Default::default()
    };
    for r in distinct.values() {
        match r.lookup(store) {
            Ok(_) => h.held += 1,
            Err(Unusable::Rejected(why)) => h.rejected.push(why),
            Err(Unusable::Missing) => {}
        }
    }
    h
}

/// Runs one resolved plan entry to a record. A run the harness refuses (its step cap, a
/// resolution it cannot build) is a `failed` record with the refusal as reason.
fn run_one(r: &Resolved, revision: &str) -> Record {
    run_resolved(r, revision).0
}

/// `run_one`, with the run's whole result (its profiles, for a figure) when it ran.
pub fn run_resolved(r: &Resolved, revision: &str) -> (Record, Option<crate::run::RunResult>) {
    let p = &r.planned;
    let options = RunOptions {
        dt: p.dt,
        t_end: p.t_end,
        cold: p.start == Start::Cold,
        ..Default::default()
    };
    let outcome = RunRequest::new(p.scene, r.variant.clone(), p.nx).and_then(|mut req| {
        req.options = options;
        match p.start {
            Start::WarmFrom(from) => crate::run::run_warm_from(&req, from, &mut |_| {}),
            _ => run(&req, &mut |_| {}),
        }
    });
    match outcome {
        Ok(res) => (Record::of(p, &r.key, revision, &r.variant, &res), Some(res)),
        Err(e) => (
            Record::refused(p, &r.key, revision, &r.variant, &e.to_string()),
            None,
        ),
    }
}

/// Executes the runs missing from the store; `done(k, n, record)` after each. Returns the
/// records of `runs` in their order.
pub fn execute(
    runs: &[&Resolved],
    store: &Store,
    how: Execution,
    revision: &str,
    done: &(dyn Fn(usize, usize, &Record) + Sync),
) -> Result<Vec<Record>> {
    let mut seen = std::collections::HashSet::new();
    let mut missing: Vec<usize> = (0..runs.len())
        .filter(|&i| seen.insert(runs[i].key.as_str()))
        .filter(|&i| how.fresh || runs[i].record(store).is_none())
        .collect();
    // In tiers (see `tier`), so that a study stopped early (and resumed later) holds the rows
    // the report leads with; within a tier, largest nx first (a run's cost grows as nx³), so
    // that the longest runs do not start last and leave one worker idle. The records still
    // come back in plan order.
    if !how.plan_order {
        missing.sort_by_key(|&i| {
            (
                tier(&runs[i].planned),
                std::cmp::Reverse(runs[i].planned.nx),
            )
        });
    }
    let work = |k: usize| -> Result<Record> {
        let rec = run_one(runs[missing[k]], revision);
        store.put(&rec)?;
        Ok(rec)
    };
    super::pool::run_all(missing.len(), how.jobs, how.threads, &work, done)?;
    let (records, missing) = stored(runs, store);
    if missing > 0 {
        return Err(Error::Store {
            path: store.dir.clone(),
            message: format!("{missing} records missing after their runs"),
        });
    }
    Ok(records)
}

/// The order in which the missing runs start: the levels of the variants that remove the
/// viscous floor on the problems with an exact solution (the question the report leads
/// with), the longest run of the plan (the low-Re companion's cavity-re1 at nx = 160, which
/// its long-time check follows), the recommendation's matrix rows, the families on cavity-re100 (the ranking the report leads
/// with), the first base's other rows and the paper's departures, the recommendation's deep
/// levels, then the rest.
fn tier(p: &Planned) -> u8 {
    let first = crate::study::matrix::FULL.bases[0];
    use crate::study::matrix::{LEAST_SQUARES, LINEAR_WALLS, LOW_RE, SMALL_ETA};
    let longest = p.spec == LOW_RE && p.scene == "cavity-re1";
    let floors = [SMALL_ETA, LEAST_SQUARES, LINEAR_WALLS].contains(&p.spec.as_str())
        && crate::study::analysis::verdicts::EXACT.contains(&p.scene);
    match (p.spec.as_str(), p.base.as_str()) {
        _ if floors => 0,
        _ if longest && p.nx >= 160 => 1,
        ("recommended", _) if p.nx <= 50 => 0,
        _ if p.scene == "cavity-re100" && p.nx <= 40 && p.family != "longtime" => 1,
        (_, "paper") => 2,
        _ if p.base == first && p.nx <= 50 => 2,
        ("recommended", _) => 3,
        _ => 4,
    }
}

/// The records of a plan that the store holds (for `report` and `merge`), in plan order;
/// planned runs without a record are returned as their count.
pub fn stored(all: &[&Resolved], store: &Store) -> (Vec<Record>, usize) {
    let (records, missing) = stored_or_missing(all, store);
    (records, missing.len())
}

/// As [`stored`], with the planned runs that have no record, as `scene nx spec` lines.
pub fn stored_or_missing(all: &[&Resolved], store: &Store) -> (Vec<Record>, Vec<String>) {
    let mut out = Vec::new();
    let mut missing = Vec::new();
    for r in all {
        match r.record(store) {
            // A record is found by what ran; the row names it as this plan does.
            Some(rec) => out.push(Record {
                variant: r.variant.name.clone(),
                family: r.planned.family.clone(),
                member: r.planned.member.clone(),
                base: r.planned.base.clone(),
                spec: r.planned.spec.clone(),
                ..rec
            }),
            None => missing.push(format!(
                "{} nx={} `{}`",
                r.planned.scene, r.planned.nx, r.planned.spec
            )),
        }
    }
    missing.dedup();
    (out, missing)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::matrix::{plan, FULL, QUICK};

    fn resolved(size: &crate::study::matrix::Size) -> Vec<Resolved> {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        resolve(&plan(size), "test-revision").unwrap()
    }

    /// Shards partition the distinct keys: each key in exactly one shard, every planned row
    /// in the shard of its key, plan order kept, sizes within one of each other.
    #[test]
    fn shards_partition_the_distinct_keys() {
        for size in [&QUICK, &FULL] {
            let all = resolved(size);
            let distinct: std::collections::BTreeSet<&str> =
                all.iter().map(|r| r.key.as_str()).collect();
            for n in [1, 2, 3, 7] {
                let mut owner = std::collections::HashMap::new();
                let mut sizes = Vec::new();
                for k in 1..=n {
                    let part = shard(&all, Some((k, n)));
                    let keys: std::collections::BTreeSet<&str> =
                        part.iter().map(|r| r.key.as_str()).collect();
                    sizes.push(keys.len());
                    for key in keys {
                        assert!(owner.insert(key, k).is_none(), "{key} in two shards");
                    }
                    let pos: Vec<usize> = part
                        .iter()
                        .map(|r| all.iter().position(|a| std::ptr::eq(a, *r)).unwrap())
                        .collect();
                    assert!(pos.windows(2).all(|w| w[0] < w[1]), "plan order");
                }
                assert_eq!(owner.len(), distinct.len());
                let rows: usize = (1..=n).map(|k| shard(&all, Some((k, n))).len()).sum();
                assert_eq!(rows, all.len(), "every planned row in one shard");
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1, "{sizes:?}");
            }
        }
    }

    /// The records a report is rendered from come back in plan order, whichever store (one
    /// folder, or shards merged in any order) holds them; a refused run (h/Δx never
    /// resolved, NaN) is a record too.
    #[test]
    fn stored_records_follow_the_plan_not_the_store() {
        let all = resolved(&QUICK);
        let runs = shard(&all, None);
        let tmp = tempfile::tempdir().unwrap();
        let (a, b) = (
            Store::new(tmp.path().join("a")),
            Store::new(tmp.path().join("b")),
        );
        let rec =
            |r: &Resolved| Record::refused(&r.planned, &r.key, "test-revision", &r.variant, "x");
        for r in all.iter().rev() {
            a.put(&rec(r)).unwrap();
        }
        for k in [2, 1] {
            for r in shard(&all, Some((k, 2))) {
                b.put(&rec(r)).unwrap();
            }
        }
        let (ra, ma) = stored(&runs, &a);
        let (rb, mb) = stored(&runs, &b);
        assert_eq!((ma, mb), (0, 0));
        let keys = |v: &[Record]| v.iter().map(|r| r.key.clone()).collect::<Vec<_>>();
        assert_eq!(keys(&ra), keys(&rb));
        assert_eq!(
            keys(&ra),
            runs.iter().map(|r| r.key.clone()).collect::<Vec<_>>()
        );
    }
}

#[cfg(test)]
mod concurrency {
    use super::*;
    use crate::study::matrix::{plan, QUICK};

    /// The records of `runs` executed on `jobs` workers into a fresh store, one JSON line
    /// each in plan order (every column of convergence.csv comes from them), with the
    /// wall times and thread counts zeroed (the only fields that may differ).
    fn records_with(runs: &[&Resolved], jobs: usize, dir: &std::path::Path) -> String {
        let store = Store::new(dir.join(format!("store-{jobs}")));
        let how = Execution {
            plan_order: false,
            jobs,
            threads: 2,
            fresh: true,
            shard: None,
        };
        let mut recs = execute(runs, &store, how, "test-revision", &|_, _, _| {}).unwrap();
        // Time and the pool size are how a run was made, not what it found.
        recs.iter_mut().for_each(|r| {
            (r.wall_seconds, r.climbed_seconds, r.threads) = (0.0, 0.0, 0);
        });
        let line = |r: &Record| serde_json::to_string(r).unwrap();
        std::iter::once("records".to_string())
            .chain(recs.iter().map(line))
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// The speed issue's check: two concurrent workers (one thread each) and one serial
    /// worker (two threads) give the same CSV, although the runs end in a different order.
    /// The runs are the quick plan's stokes-mms ones at nx = 20 (a fraction of a second
    /// each), steady and failed ones alike.
    #[test]
    fn concurrent_and_serial_studies_give_the_same_records() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let all = resolve(&plan(&QUICK), "test-revision").unwrap();
        let runs: Vec<&Resolved> = all
            .iter()
            .filter(|r| r.planned.scene == "stokes-mms" && r.planned.nx == 20)
            .take(8)
            .collect();
        assert!(runs.len() >= 4, "only {} runs picked", runs.len());
        let tmp = tempfile::tempdir().unwrap();
        let serial = records_with(&runs, 1, tmp.path());
        let concurrent = records_with(&runs, 2, tmp.path());
        assert_eq!(serial.lines().count(), runs.len() + 1);
        assert_eq!(serial, concurrent);
    }

    /// Two shards run into their own stores and merged give every row of the unsharded
    /// study, in plan order, equal in every field but the time and the pool size.
    #[test]
    fn two_shards_merged_give_the_unsharded_records() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let all: Vec<Resolved> = resolve(&plan(&QUICK), "test-revision")
            .unwrap()
            .into_iter()
            .filter(|r| r.planned.scene == "stokes-mms" && r.planned.nx == 20)
            .take(6)
            .collect();
        let tmp = tempfile::tempdir().unwrap();
        let how = |shard| Execution {
            plan_order: false,
            jobs: 1,
            threads: 1,
            fresh: true,
            shard,
        };
        let merged = Store::new(tmp.path().join("merged"));
        for k in 1..=2 {
            let st = Store::<Record>::new(tmp.path().join(format!("s{k}")));
            let part = shard(&all, Some((k, 2)));
            let recs = execute(
                &part,
                &st,
                how(Some((k, 2))),
                "test-revision",
                &|_, _, _| {},
            );
            recs.unwrap().iter().for_each(|r| merged.put(r).unwrap());
        }
        let (mut got, missing) = stored_or_missing(&shard(&all, None), &merged);
        assert!(missing.is_empty(), "{missing:?}");
        let whole = records_with(&shard(&all, None), 1, tmp.path());
        got.iter_mut().for_each(|r| {
            (r.wall_seconds, r.climbed_seconds, r.threads) = (0.0, 0.0, 0);
        });
        let line = |r: &Record| serde_json::to_string(r).unwrap();
        let got: Vec<String> = std::iter::once("records".to_string())
            .chain(got.iter().map(line))
            .collect();
        assert_eq!(got.join("\n"), whole);
    }

    /// A record whose scene (or components, or revision) was edited is not its planned
    /// run's record: it is rejected with the reason and counted for rerunning.
    #[test]
    fn a_record_that_disagrees_with_its_planned_run_is_rerun() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::<Record>::new(tmp.path());
        let all = resolve(&plan(&QUICK), "rev").unwrap();
        let r = all
            .iter()
            .find(|r| r.planned.scene == "stokes-mms")
            .unwrap();
        let rec = Record::refused(&r.planned, &r.key, "rev", &r.variant, "x");
        st.put(&rec).unwrap();
        assert!(r.record(&st).is_some());
        for edit in [
            Record {
                scene: "cavity-re100".into(),
                ..rec.clone()
            },
            Record {
                kernel: "cubic".into(),
                ..rec.clone()
            },
            Record {
                revision: "other".into(),
                ..rec.clone()
            },
            Record {
                nx: rec.nx + 1,
                ..rec.clone()
            },
        ] {
            st.put(&edit).unwrap();
            match r.lookup(&st) {
                Err(Unusable::Rejected(why)) => assert!(why.contains("disagrees"), "{why}"),
                other => panic!("{other:?}"),
            }
            let h = reusable(&[r], &st);
            assert_eq!((h.held, h.rejected.len()), (0, 1));
        }
    }

    /// A record stored at an equivalent earlier revision is found and keeps its revision;
    /// without the equivalence it is missing.
    #[test]
    fn records_of_an_equivalent_revision_are_reused() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::<Record>::new(tmp.path());
        let old = resolve(&plan(&QUICK), "rev-old").unwrap();
        let r = &old[0];
        st.put(&Record::refused(
            &r.planned, &r.key, "rev-old", &r.variant, "x",
        ))
        .unwrap();
        let plain = resolve(&plan(&QUICK), "rev-new").unwrap();
        assert!(plain[0].record(&st).is_none());
        let earlier = |except: Option<&str>| Earlier {
            revision: "rev-old".into(),
            except: except.map(str::to_string),
        };
        let with = resolve_with(&plan(&QUICK), "rev-new", &[earlier(None)]).unwrap();
        let found = with[0].record(&st).expect("found under the earlier key");
        assert_eq!(
            (found.revision.as_str(), found.key.as_str()),
            ("rev-old", r.key.as_str())
        );
        let kernel = format!(
            "kernel={}",
            r.variant.component(crate::registry::Family::Kernel)
        );
        let except = resolve_with(&plan(&QUICK), "rev-new", &[earlier(Some(&kernel))]).unwrap();
        assert!(except[0].record(&st).is_none(), "its component is excepted");
    }
}
