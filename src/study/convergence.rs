//! Runs a plan against the result store: resolves every planned run to its key, skips the
//! stored ones, runs the rest on `jobs` workers and stores each record as it ends. The
//! records come back in plan order, so the tables do not depend on which run ended first.

use super::matrix::Planned;
use super::store::{key, Record, Store};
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
}

/// A planned run resolved to its variant and key.
pub struct Resolved {
    pub planned: Planned,
    pub variant: Variant,
    pub key: String,
}

/// Resolves every planned run (a spec that does not load is a plan error, before any work).
pub fn resolve(plan: &[Planned], revision: &str) -> Result<Vec<Resolved>> {
    plan.iter()
        .map(|p| {
            let variant = crate::variant::load(&p.spec)?;
            let key = key(p, &variant, revision);
            Ok(Resolved {
                planned: p.clone(),
                variant,
                key,
            })
        })
        .collect()
}

/// The runs of this shard, in plan order.
pub fn shard<'a>(all: &'a [Resolved], shard: Option<(usize, usize)>) -> Vec<&'a Resolved> {
    all.iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|(k, n)| i % n == k))
        .map(|(_, r)| r)
        .collect()
}

/// Runs one resolved plan entry to a record. A run the harness refuses (its step cap, a
/// resolution it cannot build) is a `failed` record with the refusal as reason.
fn run_one(r: &Resolved, revision: &str) -> Record {
    let p = &r.planned;
    let options = RunOptions {
        dt: p.dt,
        t_end: p.t_end,
        ..Default::default()
    };
    let outcome = RunRequest::new(p.scene, r.variant.clone(), p.nx).and_then(|mut req| {
        req.options = options;
        run(&req, &mut |_| {})
    });
    match outcome {
        Ok(res) => Record::of(p, &r.key, revision, &r.variant, &res),
        Err(e) => Record::refused(p, &r.key, revision, &r.variant, &e.to_string()),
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
    let missing: Vec<usize> = (0..runs.len())
        .filter(|&i| seen.insert(runs[i].key.as_str()))
        .filter(|&i| how.fresh || store.get(&runs[i].key).is_none())
        .collect();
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

/// The records of a plan that the store holds (for `report` and `merge`), in plan order;
/// planned runs without a record are returned as their count.
pub fn stored(all: &[&Resolved], store: &Store) -> (Vec<Record>, usize) {
    let mut out = Vec::new();
    let mut missing = 0;
    for r in all {
        match store.get(&r.key) {
            Some(rec) => out.push(Record {
                family: r.planned.family.clone(),
                member: r.planned.member.clone(),
                base: r.planned.base.clone(),
                spec: r.planned.spec.clone(),
                ..rec
            }),
            None => missing += 1,
        }
    }
    (out, missing)
}
