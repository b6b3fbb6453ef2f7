//! Which records a verdict may use, and the checks that can still take a record out: the
//! long-time check, the flagged runs, the warm/cold pairs and the sequences of resolutions.

use std::collections::BTreeMap;

use super::gci::{analyse, Level, Sequence};
use crate::study::store::Record;

/// Finished as intended (steady, or a transient run that reached its end) and clean: no
/// soft failure after the wall ramp and no drift. Only such runs feed a verdict.
pub fn usable(r: &Record) -> bool {
    (r.status == "steady" || r.status == "completed") && r.clean
}

/// A run that finished but is not clean: its flag, when it fired, or its drift.
pub fn flagged(r: &Record) -> bool {
    r.status == "drifting" || ((r.status == "steady" || r.status == "completed") && !r.clean)
}

/// Runs that repeat another planned run in another form (the long-time check, the warm
/// start) or that vary Δt: none of them takes a rank of its own.
pub fn repeats(r: &Record) -> bool {
    let repeated = [
        "longtime",
        "warm-start",
        "temporal",
        "temporal-no-tvf",
        "temporal-implicit",
    ];
    repeated.contains(&r.family.as_str()) || r.dt.is_some() || r.t_end.is_some()
}

/// The larger standard error of a record's u and v errors (zero if it has none).
pub fn se(r: &Record) -> f64 {
    larger_se(r.u_sem, r.v_sem)
}

/// The larger of two standard errors, a missing one counting as zero.
pub fn larger_se(u: Option<f64>, v: Option<f64>) -> f64 {
    u.unwrap_or(0.0).max(v.unwrap_or(0.0))
}

/// The smallest change that marks a steady row drifting in the long-time check: 0.05 %
/// of U, or two standard errors of the change.
pub const LONG_TIME_FLOOR: f64 = 5e-4;

/// The long-time check's change between a run's (u, v) errors and its rerun's:
/// max(|Δu|, |Δv|).
pub fn long_time_change(first: (f64, f64), long: (f64, f64)) -> f64 {
    (long.0 - first.0).abs().max((long.1 - first.1).abs())
}

/// The threshold that change is held to: max([`LONG_TIME_FLOOR`], two standard errors of
/// the change, from each run's own).
pub fn long_time_threshold(se_first: f64, se_long: f64) -> f64 {
    LONG_TIME_FLOOR.max(2.0 * se_first.hypot(se_long))
}

/// A steady run beside its rerun to twice its steady end.
#[derive(Clone, Debug)]
pub struct LongTime {
    /// The key of the original run.
    pub key: String,
    pub scene: String,
    pub variant: String,
    pub nx: usize,
    pub t_first: f64,
    pub t_long: f64,
    pub first: (f64, f64),
    /// The rerun's errors, `None` if it did not finish clean (its status says why).
    pub long: Option<(f64, f64)>,
    pub long_status: String,
    /// max(|Δu|, |Δv|), and the threshold it is held to.
    pub change: Option<f64>,
    pub threshold: f64,
    pub drifting: bool,
}

/// Each long-time rerun beside the steady run it repeats.
pub fn long_time(rows: &[Record]) -> Vec<LongTime> {
    // A rerun the follow-ups plan for two reasons (a base that is also among the best) is
    // one rerun.
    let mut seen = std::collections::BTreeSet::new();
    rows.iter()
        .filter(|l| l.family == "longtime" && seen.insert(l.key.as_str()))
        .filter_map(|l| {
            let first = rows.iter().find(|r| {
                r.family != "longtime"
                    && r.spec == l.spec
                    && r.scene == l.scene
                    && r.nx == l.nx
                    && r.t_end.is_none()
                    && r.dt.is_none()
            })?;
            let (u0, v0) = (first.u_rms?, first.v_rms?);
            let long = usable(l).then_some(l.u_rms.zip(l.v_rms)).flatten();
            let threshold = long_time_threshold(se(first), se(l));
            let change = long.map(|long| long_time_change((u0, v0), long));
            Some(LongTime {
                key: first.key.clone(),
                scene: l.scene.clone(),
                variant: l.variant.clone(),
                nx: l.nx,
                t_first: first.simulated_time,
                t_long: l.simulated_time,
                first: (u0, v0),
                long,
                long_status: rerun_outcome(l),
                change,
                threshold,
                // A rerun that fails, flags or drifts leaves the first verdict unconfirmed.
                drifting: change.map_or(true, |c| c > threshold),
            })
        })
        .collect()
}

/// How a long-time rerun ended, in words that cannot read as a pass: a rerun that ends
/// steady but flags a soft failure says so.
fn rerun_outcome(l: &Record) -> String {
    match (&l.soft_failure, &l.drift) {
        _ if usable(l) => l.status.clone(),
        (_, Some(d)) => format!("{}: {d}", l.status),
        (Some(f), None) => format!(
            "{} but not clean: {f} at t = {:.3}",
            l.status,
            l.soft_failure_time.unwrap_or(f64::NAN)
        ),
        (None, None) => status_of(l),
    }
}

/// Marks not clean every row whose planned long-time rerun (`planned`, the follow-ups of the
/// records) has no record yet, as after merging shards that could not run it: a verdict
/// the check has not confirmed is not final.
pub fn mark_pending(rows: &mut [Record], planned: &[crate::study::matrix::Planned]) {
    for p in planned.iter().filter(|p| p.family == "longtime") {
        let ran = rows.iter().any(|l| {
            l.family == "longtime" && l.spec == p.spec && l.scene == p.scene && l.nx == p.nx
        });
        if ran {
            continue;
        }
        for r in rows.iter_mut().filter(|r| {
            r.spec == p.spec
                && r.scene == p.scene
                && r.nx == p.nx
                && r.family != "longtime"
                && r.t_end.is_none()
                && r.dt.is_none()
                && r.clean
        }) {
            r.clean = false;
            r.drift = Some(format!(
                "long-time check pending: its rerun to t = {:.3} has no record (`convergence` on this folder runs it)",
                p.t_end.unwrap_or(f64::NAN)
            ));
        }
    }
}

/// A record's status with its flag or drift, for a table cell.
pub fn status_of(r: &Record) -> String {
    match (&r.soft_failure, &r.drift) {
        (_, Some(d)) => format!("{} ({})", r.status, d),
        (Some(f), None) => format!(
            "{} ({f} at t = {:.3})",
            r.status,
            r.soft_failure_time.unwrap_or(f64::NAN)
        ),
        (None, None) if r.reason.is_empty() => r.status.clone(),
        (None, None) => format!("{} ({})", r.status, r.reason),
    }
}

/// Marks `drifting` every steady row whose long-time check moved it beyond its threshold:
/// it is then neither clean nor ranked.
pub fn mark_drifting(rows: &mut [Record]) {
    for c in long_time(rows).into_iter().filter(|c| c.drifting) {
        for r in rows
            .iter_mut()
            .filter(|r| r.key == c.key && r.family != "longtime")
        {
            r.status = "drifting".into();
            r.clean = false;
            r.drift = Some(match c.change {
                Some(d) => format!(
                    "long-time check: error moved {:.3} % of U from t = {:.3} to {:.3}",
                    100.0 * d,
                    c.t_first,
                    c.t_long
                ),
                None => format!("long-time check: the rerun ended {}", c.long_status),
            });
        }
    }
}

/// The rank of each record within its scene and nx: clean steady rows only, by error
/// (equal keys share a rank); `None` for every other row.
pub fn ranks(rows: &[Record]) -> Vec<Option<usize>> {
    let mut groups: BTreeMap<(&str, usize), Vec<(f64, &str)>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.ranked() && !repeats(r)) {
        if let Some(e) = r.error() {
            groups
                .entry((&r.scene, r.nx))
                .or_default()
                .push((e, &r.key));
        }
    }
    for g in groups.values_mut() {
        g.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(b.1)));
        g.dedup_by(|a, b| a.1 == b.1);
    }
    rows.iter()
        .map(|r| {
            if !r.ranked() || repeats(r) {
                return None;
            }
            let g = groups.get(&(r.scene.as_str(), r.nx))?;
            g.iter().position(|(_, k)| *k == r.key).map(|i| i + 1)
        })
        .collect()
}

/// One variant's errors over its resolutions on one problem.
#[derive(Clone, Debug)]
pub struct SequenceRow {
    pub variant: String,
    pub scene: String,
    /// `base`, or the ladder (`ladder-h`, `ladder-c`).
    pub family: String,
    pub seq: Sequence,
    /// Planned levels without a usable record: (nx, status).
    pub left_out: Vec<(usize, String)>,
    /// Another code's runs (`study::peers`): its finest level's solve seconds and when and
    /// how it was measured; `None` for ours.
    pub peer: Option<PeerNote>,
}

/// How a peer's sequence was measured.
#[derive(Clone, Debug)]
pub struct PeerNote {
    pub wall_seconds: f64,
    /// "measured here on DATE", with the load when the machine was shared.
    pub measured: String,
}

/// The sequences of the bases, the scored variants and the ladders, over every resolution
/// they ran at; only usable runs enter the statistics.
pub fn sequences(rows: &[Record]) -> Vec<SequenceRow> {
    let mut groups: Vec<(String, String, String)> = Vec::new();
    for r in rows.iter().filter(|r| !repeats(r)) {
        if ["base", "ladder-h", "ladder-c"].contains(&r.family.as_str()) {
            let label = if r.family == "base" {
                r.spec.clone()
            } else {
                r.base.clone()
            };
            let g = (label, r.scene.clone(), r.family.clone());
            if !groups.contains(&g) {
                groups.push(g);
            }
        }
    }
    groups
        .into_iter()
        .filter_map(|(variant, scene, family)| {
            let here: Vec<&Record> = rows
                .iter()
                .filter(|r| !repeats(r) && r.scene == scene && r.family == family)
                .filter(|r| {
                    if family == "base" {
                        r.spec == variant
                    } else {
                        r.base == variant
                    }
                })
                .collect();
            let mut levels = Vec::new();
            let mut left_out = Vec::new();
            for r in &here {
                match r.error().filter(|_| usable(r)) {
                    Some(e) if !levels.iter().any(|l: &Level| l.nx == r.nx) => levels.push(Level {
                        nx: r.nx,
                        error: e,
                        se: se(r),
                    }),
                    Some(_) => {}
                    None => left_out.push((r.nx, status_of(r))),
                }
            }
            left_out.sort_by_key(|l| l.0);
            (here.len() >= 2).then(|| SequenceRow {
                variant,
                scene,
                family,
                seq: analyse(&levels),
                left_out,
                peer: None,
            })
        })
        .collect()
}

/// The variants that show which change removes the floor of the problems with an exact
/// solution, each with what it changes from the one before it.
pub const FLOORS: &[(&str, &str)] = &[
    ("recommended", "Morris' Laplacian, η = 0.1h, explicit"),
    (
        crate::study::matrix::LOW_RE,
        "the implicit step where the Fourier limit binds",
    ),
    (crate::study::matrix::SMALL_ETA, "η = 0.001h"),
    (
        crate::study::matrix::LEAST_SQUARES,
        "the least-squares Laplacian (implicit everywhere)",
    ),
    (
        crate::study::matrix::LINEAR_WALLS,
        "Adami's dummy velocity extrapolated linearly, not mirrored",
    ),
];

/// The problems whose exact solution lets the floors table say what is left.
pub const EXACT: &[&str] = &["stokes-mms", "poiseuille", "couette", "taylor-green"];

/// The base sequences of [`FLOORS`] on the [`EXACT`] problems, by problem, with what each
/// changes.
pub fn floors(seqs: &[SequenceRow]) -> Vec<(&SequenceRow, &'static str)> {
    let mut out = Vec::new();
    for scene in EXACT {
        for &(variant, change) in FLOORS {
            let hit = seqs
                .iter()
                .find(|s| s.family == "base" && s.scene == *scene && s.variant == variant);
            out.extend(hit.map(|s| (s, change)));
        }
    }
    out
}

/// One run of `variant` and what it varies, on a problem none of whose runs of it is clean,
/// at every resolution it ran at: error and status, clean or not.
#[derive(Clone, Debug)]
pub struct UncleanRow {
    /// The variant, its ladder (`variant (ladder-h)`), or its sweep member (`variant+key=v`).
    pub label: String,
    /// (nx, error if any, status with its flag), by nx.
    pub levels: Vec<(usize, Option<f64>, String)>,
}

/// The problems on which `variant` ran but never clean, each with the rows of `variant`, its
/// ladders and its sweeps there that ran at two resolutions or more. The three-grid table
/// takes clean runs only and says nothing on such a problem; this is what it leaves out.
pub fn unclean_sequences(rows: &[Record], variant: &str) -> Vec<(String, Vec<UncleanRow>)> {
    let mine = |r: &&Record| !repeats(r) && (r.spec == variant || r.base == variant);
    let mut scenes: Vec<&str> = rows.iter().filter(mine).map(|r| r.scene.as_str()).collect();
    scenes.sort();
    scenes.dedup();
    scenes.retain(|s| {
        !rows
            .iter()
            .any(|r| r.scene == *s && r.spec == variant && usable(r))
    });
    scenes
        .into_iter()
        .map(|scene| {
            let mut by: BTreeMap<String, Vec<(usize, Option<f64>, String)>> = BTreeMap::new();
            for r in rows.iter().filter(mine).filter(|r| r.scene == scene) {
                let label = match r.family.as_str() {
                    _ if r.spec == variant => variant.to_string(),
                    "ladder-h" | "ladder-c" => format!("{variant} ({})", r.family),
                    f if r.spec == format!("{variant}+{f}={}", r.member) => r.spec.clone(),
                    _ => continue,
                };
                let levels = by.entry(label).or_default();
                if !levels.iter().any(|l| l.0 == r.nx) {
                    levels.push((r.nx, r.error(), status_of(r)));
                }
            }
            let mut out: Vec<UncleanRow> = by
                .into_iter()
                .filter(|(_, l)| l.len() >= 2)
                .map(|(label, mut levels)| {
                    levels.sort_by_key(|l| l.0);
                    UncleanRow { label, levels }
                })
                .collect();
            out.sort_by_key(|r| r.label != variant);
            (scene.to_string(), out)
        })
        .filter(|(_, r)| !r.is_empty())
        .collect()
}

/// A cold run beside its warm start from nx/2, at one resolution.
#[derive(Clone, Debug)]
pub struct WarmPair<'a> {
    pub cold: &'a Record,
    pub warm: &'a Record,
}

impl WarmPair<'_> {
    /// The gap between warm and cold in u and in v, over the standard error of that
    /// difference, √(SE_w² + SE_c²); none where a run has no steady error.
    pub fn gap_in_se(&self) -> Option<(f64, f64)> {
        let gap = |w: Option<f64>, c: Option<f64>, sw: Option<f64>, sc: Option<f64>| {
            let se = sw?.hypot(sc?);
            Some((w? - c?).abs() / se.max(f64::MIN_POSITIVE))
        };
        let (w, c) = (self.warm, self.cold);
        Some((
            gap(w.u_rms, c.u_rms, w.u_sem, c.u_sem)?,
            gap(w.v_rms, c.v_rms, w.v_sem, c.v_sem)?,
        ))
    }

    /// Equivalent: both finished clean, and within two standard errors in u and in v.
    pub fn equivalent(&self) -> bool {
        usable(self.warm)
            && usable(self.cold)
            && self.gap_in_se().is_some_and(|(u, v)| u <= 2.0 && v <= 2.0)
    }
}

/// The planned warm/cold pairs.
pub fn warm_pairs(rows: &[Record]) -> Vec<WarmPair<'_>> {
    let of = |m: &'static str| {
        rows.iter()
            .filter(move |r| r.family == "warm-start" && r.member == m)
    };
    of("cold")
        .filter_map(|cold| {
            let warm = of("warm")
                .find(|w| w.scene == cold.scene && w.nx == cold.nx && w.spec == cold.spec)?;
            Some(WarmPair { cold, warm })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steady(key: &str, u: f64, se: f64) -> Record {
        Record {
            key: key.into(),
            spec: "s".into(),
            family: "base".into(),
            u_rms: Some(u),
            v_rms: Some(u),
            u_sem: Some(se),
            v_sem: Some(se),
            simulated_time: 46.0,
            ..Record::example()
        }
    }

    fn long(of: &Record, u: f64) -> Record {
        Record {
            key: format!("{}-long", of.key),
            family: "longtime".into(),
            t_end: Some(92.0),
            simulated_time: 92.0,
            u_rms: Some(u),
            v_rms: Some(u),
            ..of.clone()
        }
    }

    /// A gap of 1.2 standard errors of the difference is equivalent; one of 2.4 is not.
    #[test]
    fn a_warm_start_is_equivalent_within_two_standard_errors() {
        let mk = |member: &str, u: f64, se: f64| Record {
            family: "warm-start".into(),
            member: member.into(),
            clean: true,
            ..steady(member, u, se)
        };
        let rows = [mk("cold", 0.0100, 0.0003), mk("warm", 0.0106, 0.0004)];
        let pairs = warm_pairs(&rows);
        let (u, v) = pairs[0].gap_in_se().unwrap();
        assert!((u - 1.2).abs() < 1e-9 && (v - 1.2).abs() < 1e-9, "{u} {v}");
        assert!(pairs[0].equivalent());
        let rows = [mk("cold", 0.0100, 0.0003), mk("warm", 0.0112, 0.0004)];
        assert!(!warm_pairs(&rows)[0].equivalent());
    }

    /// A change of 0.35 % of U over the doubled run marks the row drifting (the symptom
    /// that opened this check); one within two standard errors does not.
    #[test]
    fn the_long_time_check_marks_a_drifting_row() {
        let a = steady("a", 0.0044, 1e-4);
        let b = steady("b", 0.0044, 1e-4);
        let mut rows = vec![a.clone(), long(&a, 0.0079), b.clone(), long(&b, 0.0045)];
        rows.push(rows[3].clone());
        assert_eq!(long_time(&rows).len(), 2, "a rerun listed twice is one row");
        mark_drifting(&mut rows);
        assert_eq!(rows[0].status, "drifting");
        assert!(!rows[0].clean && flagged(&rows[0]) && !usable(&rows[0]));
        assert!(rows[0].drift.as_deref().unwrap().contains("0.350 %"));
        assert_eq!(rows[2].status, "steady");
        assert!(usable(&rows[2]));
    }

    /// A rerun that fails does not confirm its steady row.
    #[test]
    fn a_failed_rerun_leaves_the_row_unconfirmed() {
        let a = steady("a", 0.004, 1e-4);
        let mut l = long(&a, 0.004);
        l.status = "failed".into();
        l.reason = "supersonic".into();
        let mut rows = vec![a, l];
        mark_drifting(&mut rows);
        assert_eq!(rows[0].status, "drifting");
    }

    /// Only clean steady rows get a rank (equal keys share one): not a flagged row, a
    /// drifting one, or a long-time rerun of a ranked one, however small its error.
    #[test]
    fn only_clean_steady_rows_are_ranked() {
        let base = Record::example();
        let with = |key: &str, status: &str, e: f64| Record {
            key: key.into(),
            status: status.into(),
            u_rms: Some(e),
            v_rms: Some(e),
            ..base.clone()
        };
        let rows = vec![
            with("a", "steady", 0.03),
            with("b", "not-steady", 0.001),
            with("c", "steady", 0.01),
            with("a", "steady", 0.03),
            with("d", "degenerate", 0.0),
            Record {
                clean: false,
                soft_failure: Some("clumping".into()),
                ..with("e", "steady", 0.0)
            },
            with("f", "drifting", 0.0),
            Record {
                family: "longtime".into(),
                t_end: Some(2.0),
                ..with("g", "steady", 0.0)
            },
        ];
        assert_eq!(
            ranks(&rows),
            vec![Some(2), None, Some(1), Some(2), None, None, None, None]
        );
    }

    /// A flagged level stays out of the sequence and is listed with its flag.
    #[test]
    fn sequences_use_clean_levels_only() {
        let at = |nx: usize, e: f64, clean: bool| Record {
            key: format!("k{nx}"),
            nx,
            clean,
            soft_failure: (!clean).then(|| "clumping".to_string()),
            soft_failure_time: (!clean).then_some(3.0),
            ..steady("x", e, 0.0)
        };
        let rows = vec![
            at(20, 0.04, true),
            at(40, 0.01, true),
            at(80, 0.0025, true),
            at(160, 0.001, false),
        ];
        let s = &sequences(&rows)[0];
        assert_eq!(s.seq.levels.len(), 3);
        assert_eq!(
            s.left_out,
            vec![(160, "steady (clumping at t = 3.000)".to_string())]
        );
        assert!((s.seq.three.unwrap().order.unwrap() - 2.0).abs() < 1e-9);
    }

    /// A problem where the variant has a clean run is left to the three-grid table; on one
    /// where it has none, its levels and its sweep's come out with their flags, and a
    /// member at one resolution only, or another base's run, does not.
    #[test]
    fn unclean_sequences_show_every_level_where_none_is_clean() {
        let run =
            |scene: &str, spec: &str, family: &str, member: &str, nx: usize, clean: bool| Record {
                key: format!("{scene}{spec}{nx}"),
                scene: scene.into(),
                spec: spec.into(),
                base: "r".into(),
                family: family.into(),
                member: member.into(),
                status: "completed".into(),
                nx,
                clean,
                soft_failure: (!clean).then(|| "clumping".to_string()),
                soft_failure_time: (!clean).then_some(0.061),
                l2: Some(0.01 * nx as f64 / 40.0),
                ..Record::example()
            };
        let rows = vec![
            run("tg", "r", "base", "base", 40, false),
            run("tg", "r", "base", "base", 80, false),
            run("tg", "r+p=1", "p", "1", 40, false),
            run("tg", "r+p=1", "p", "1", 80, true),
            run("tg", "r+q=2", "q", "2", 40, false),
            run("tg", "other", "base", "base", 40, false),
            run("cavity", "r", "base", "base", 40, true),
            run("cavity", "r", "base", "base", 80, false),
        ];
        let got = unclean_sequences(&rows, "r");
        assert_eq!(got.len(), 1, "{got:?}");
        let (scene, table) = &got[0];
        assert_eq!(scene, "tg");
        let labels: Vec<&str> = table.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(labels, ["r", "r+p=1"]);
        assert_eq!(
            table[0].levels[1],
            (
                80,
                Some(0.02),
                "completed (clumping at t = 0.061)".to_string()
            )
        );
        assert_eq!(table[1].levels[1].2, "completed");
    }

    /// A row whose planned long-time rerun has no record (a merge of shards that could not
    /// run it) is not clean until the rerun exists; with it, the row stands as it is.
    #[test]
    fn a_row_whose_long_time_check_is_pending_is_not_clean() {
        let first = steady("a", 0.02, 1e-4);
        let planned = crate::study::matrix::Planned {
            scene: "cavity-re100",
            spec: first.spec.clone(),
            nx: first.nx,
            base: first.base.clone(),
            family: "longtime".into(),
            member: first.spec.clone(),
            dt: None,
            t_end: Some(2.0 * first.simulated_time),
            start: crate::study::matrix::Start::Default,
        };
        let mut rows = vec![first.clone()];
        mark_pending(&mut rows, std::slice::from_ref(&planned));
        assert!(!rows[0].clean && !usable(&rows[0]));
        assert!(rows[0]
            .drift
            .as_deref()
            .is_some_and(|d| d.contains("pending")));
        let rerun = Record {
            key: "b".into(),
            family: "longtime".into(),
            ..first.clone()
        };
        let mut rows = vec![first, rerun];
        mark_pending(&mut rows, &[planned]);
        assert!(rows[0].clean && rows[0].drift.is_none());
    }

    /// A rerun that ends steady but flags a soft failure is not described as a pass.
    #[test]
    fn a_flagged_rerun_says_it_is_not_clean() {
        let l = Record {
            soft_failure: Some("clumping".into()),
            soft_failure_time: Some(1.381),
            clean: false,
            ..steady("l", 0.02, 1e-4)
        };
        assert_eq!(
            rerun_outcome(&l),
            "steady but not clean: clumping at t = 1.381"
        );
    }
}
