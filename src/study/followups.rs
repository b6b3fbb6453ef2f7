//! The runs a study plans from its own results: the long-time check (each base, the three
//! best clean variants of each steady problem and the plan's `deep_longtime` rows, run again
//! to twice the end of their steady run) and the three best clean variants of each problem one level finer. They
//! depend on the matrix's records, so they run after it (a sharded study leaves them to the
//! unsharded `convergence` that follows the merge).

use super::matrix::{Planned, Size, Start};
use super::store::Record;

/// How many ranked variants of each problem are followed up.
pub const BEST: usize = 3;

/// The long-time check of a record: the same run to twice the end of its steady run, to the
/// digit the record holds.
fn longtime(scene: &'static str, r: &Record) -> Planned {
    Planned {
        scene,
        spec: r.spec.clone(),
        nx: r.nx,
        base: r.base.clone(),
        family: "longtime".into(),
        member: r.spec.clone(),
        dt: None,
        t_end: Some(2.0 * r.simulated_time),
        start: Start::Default,
    }
}

/// Variants the plan holds only as deep levels (the low-Re companion): they repeat a scored
/// variant in another form, so they take none of the follow-up slots of the matrix (a
/// `deep_longtime` row is checked on its own).
fn deep_only<'a>(size: &'a Size) -> Vec<&'a str> {
    let matrix: Vec<&str> = size.bases.iter().chain(size.scored).copied().collect();
    let deep = size.deep.iter().map(|d| d.0);
    deep.filter(|s| !matrix.contains(s)).collect()
}

/// The follow-up runs of `size` given the records of its plan.
pub fn plan(size: &Size, all: &[Record]) -> Vec<Planned> {
    let skip = deep_only(size);
    let matrix: Vec<Record> = all
        .iter()
        .filter(|r| !skip.contains(&r.spec.as_str()))
        .cloned()
        .collect();
    let records = matrix.as_slice();
    let mut out = Vec::new();
    let finest = size.nx.iter().copied().max().unwrap_or(0);
    let bases: Vec<&str> = size.bases.iter().chain(size.scored).copied().collect();
    for &scene in size.scenes {
        let here: Vec<&Record> = records
            .iter()
            .filter(|r| r.scene == scene && r.nx == finest && r.dt.is_none() && r.t_end.is_none())
            .collect();
        let mut chosen: Vec<&Record> = bases
            .iter()
            .filter_map(|b| {
                here.iter()
                    .find(|r| r.family == "base" && r.spec == *b && r.status != "failed")
                    .copied()
            })
            .collect();
        for r in best(&here) {
            if !chosen.iter().any(|c| c.key == r.key) {
                chosen.push(r);
            }
        }
        let timed = chosen.iter().filter(|r| r.simulated_time.is_finite());
        out.extend(timed.map(|r| longtime(scene, r)));
    }
    for &(spec, scene, nx) in size.deep_longtime {
        let deep = all.iter().find(|r| {
            (r.spec == spec && r.scene == scene && r.nx == nx && r.family == "base")
                && (r.dt.is_none() && r.t_end.is_none() && r.simulated_time.is_finite())
        });
        out.extend(deep.map(|r| longtime(scene, r)));
    }
    let Some(finer) = size.finer_nx else {
        return out;
    };
    for &scene in size.scenes.iter().chain(size.transient) {
        let nx = records
            .iter()
            .filter(|r| r.scene == scene && r.family != "longtime")
            .map(|r| r.nx)
            .filter(|&n| n < finer)
            .max();
        let Some(nx) = nx else { continue };
        let here: Vec<&Record> = records
            .iter()
            .filter(|r| r.scene == scene && r.nx == nx && r.dt.is_none() && r.t_end.is_none())
            .collect();
        for r in best(&here) {
            out.push(Planned {
                scene,
                spec: r.spec.clone(),
                nx: finer,
                base: r.base.clone(),
                family: "finer".into(),
                member: r.spec.clone(),
                dt: None,
                t_end: None,
                start: Start::Default,
            });
        }
    }
    out
}

/// The [`BEST`] best distinct clean runs among `rows`: steady ones by their error, or, on
/// a problem without a steady end, completed ones by their last scored L2.
fn best<'a>(rows: &[&'a Record]) -> Vec<&'a Record> {
    let mut clean: Vec<&Record> = rows
        .iter()
        .filter(|r| r.clean && r.error().is_some())
        .copied()
        .collect();
    clean.sort_by(|a, b| {
        let e = |r: &Record| r.error().unwrap_or(f64::INFINITY);
        e(a).total_cmp(&e(b)).then(a.key.cmp(&b.key))
    });
    clean.dedup_by(|a, b| a.key == b.key);
    clean.truncate(BEST);
    clean
}
