//! The paper's three cases as its authors ran them (Coelho & Bertoldi, *Confined Flow Study
//! using SPH*): the printed scheme (`variants/paper.toml`) under every combination of the
//! choices the paper leaves open, at its resolution, then the convergence study's departure
//! search. Plan and analysis as data; `report::paper_md` renders them.

use super::matrix::{Planned, Start};
use super::store::Record;

/// The cases, in the paper's order: eq. 12–14 (Fig. 1), Re = 1 (Figs. 4–5), Re = 100
/// (Figs. 6–7).
pub const CASES: [&str; 3] = ["stokes-mms", "cavity-re1", "cavity-re100"];

/// The paper's resolution, 1600 fluid particles (nx = 40), except Re = 100, which it ran with
/// 64 000 (nx ≈ 253, some 250 times the cost of nx = 40): there nx = 80 stands in.
pub fn nx(case: &str, quick: bool) -> usize {
    match (quick, case) {
        (true, _) => 20,
        (false, "cavity-re100") => 80,
        (false, _) => 40,
    }
}

/// A choice the paper leaves open: the value `variants/paper.toml` takes, and the
/// alternatives (variant overrides) the search combines it with.
pub struct OpenChoice {
    pub name: &'static str,
    pub printed: &'static str,
    pub levels: &'static [&'static str],
    /// Without a moving wall the choice changes nothing (stokes-mms is driven by a body
    /// force), so there it is left out and the runs it would duplicate are not made.
    pub moving_wall_only: bool,
    /// Where the alternatives come from.
    pub why: &'static str,
}

pub const OPEN_CHOICES: &[OpenChoice] = &[
    OpenChoice {
        name: "LJ r₀",
        printed: "Δx/2",
        levels: &["lennard_jones.r0_over_dx=1"],
        moving_wall_only: false,
        why: "\"approximately the initial separation\": the fluid–wall gap Δx/2 (Liu & Liu's rr0) or the fluid spacing Δx",
    },
    OpenChoice {
        name: "LJ D",
        printed: "U²",
        levels: &["lennard_jones.d_over_umax2=10000"],
        moving_wall_only: false,
        why: "the paper's U², or Liu & Liu's 10⁻² m²/s² at U = 10⁻³ m/s (10⁴ U²)",
    },
    OpenChoice {
        name: "wall spacing",
        printed: "Δx/2",
        levels: &["wall_spacing=1"],
        moving_wall_only: false,
        why: "320 wall particles at nx = 40: one row at Δx/2, or (two rows at) Δx",
    },
    OpenChoice {
        name: "wall mass",
        printed: "ρ₀Δx²",
        levels: &["wall_mass=0.5"],
        moving_wall_only: false,
        why: "Liu & Liu's ρ₀Δx², or the mass of a wall particle's own area at Δx/2 spacing",
    },
    OpenChoice {
        name: "wall pressure",
        printed: "EOS",
        levels: &["wall_pressure=zero"],
        moving_wall_only: false,
        why: "the EOS at the wall density, or zero as Liu & Liu's virtual particles start",
    },
    OpenChoice {
        name: "lid start",
        printed: "ramp",
        levels: &["lid_start=impulsive"],
        moving_wall_only: true,
        why: "a sin² ramp over one time unit, or Liu & Liu's impulsive lid",
    },
    OpenChoice {
        name: "Δt constants",
        printed: "0.25, 0.125",
        levels: &["cfl=0.1+force_cfl=0.1+fourier=0.05"],
        moving_wall_only: false,
        why: "eq. 10's constants, or smaller ones (its nesting is misprinted)",
    },
    OpenChoice {
        name: "walls in continuity",
        printed: "at rest",
        levels: &["wall_continuity=prescribed", "wall_continuity=excluded"],
        moving_wall_only: true,
        why: "the wall particles enter the continuity sum at rest, with the lid speed, or not at all",
    },
];

/// The choices the quick plan combines (the rest keep their printed value).
const QUICK_CHOICES: &[&str] = &["LJ r₀", "wall pressure", "walls in continuity"];

/// One alternative of an open choice: (index in `OPEN_CHOICES`, index in its levels).
pub type Pick = (usize, usize);

fn override_of((c, l): Pick) -> &'static str {
    OPEN_CHOICES[c].levels[l]
}

/// Every combination of the open choices' values, as the alternatives it picks (none: as
/// printed), fewest first.
pub fn open_sets(quick: bool) -> Vec<Vec<Pick>> {
    let mut sets: Vec<Vec<Pick>> = vec![Vec::new()];
    for (i, c) in OPEN_CHOICES.iter().enumerate() {
        if quick && !QUICK_CHOICES.contains(&c.name) {
            continue;
        }
        sets = sets
            .into_iter()
            .flat_map(|s| {
                let alternatives = (0..c.levels.len()).map(move |l| (i, l));
                std::iter::once(s.clone()).chain(alternatives.map(move |p| {
                    let mut t = s.clone();
                    t.push(p);
                    t
                }))
            })
            .collect();
    }
    sets.sort_by_key(Vec::len);
    sets
}

/// A set's name in the tables and the plan: its overrides, or "as printed".
pub fn label(set: &[Pick]) -> String {
    if set.is_empty() {
        "as printed".into()
    } else {
        set.iter()
            .map(|&p| override_of(p))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The variant spec of a set on a case: the overrides that can act there.
pub fn spec(set: &[Pick], moving_wall: bool) -> String {
    std::iter::once("paper")
        .chain(
            set.iter()
                .filter(|&&(c, _)| moving_wall || !OPEN_CHOICES[c].moving_wall_only)
                .map(|&p| override_of(p)),
        )
        .collect::<Vec<_>>()
        .join("+")
}

fn open_run(set: &[Pick], scene: &'static str, quick: bool) -> Planned {
    Planned {
        scene,
        spec: spec(set, scene != "stokes-mms"),
        nx: nx(scene, quick),
        base: "paper".into(),
        family: "open-choice".into(),
        member: label(set),
        dt: None,
        t_end: None,
        start: Start::Default,
    }
}

/// The search's first runs: every open-choice set on stokes-mms and cavity-re1, then the
/// departures (nx = 20).
pub fn plan(quick: bool) -> Vec<Planned> {
    let sets = open_sets(quick);
    let size = if quick {
        &super::matrix::QUICK
    } else {
        &super::matrix::FULL
    };
    CASES[..2]
        .iter()
        .flat_map(|&scene| sets.iter().map(move |set| open_run(set, scene, quick)))
        .chain(super::matrix::departures(size))
        .collect()
}

/// The Re = 100 runs, planned from the first runs' records: the printed scheme, every single
/// open choice, and every set that ran cavity-re1 (neither failed nor degenerate). A set that
/// fails at Re = 1 cannot run all three cases, and at nx = 80 a run that does not fail takes
/// minutes, so those are not made; their cells read `not run`.
pub fn plan_re100(quick: bool, first: &[Record]) -> Vec<Planned> {
    let re1 = |set: &[Pick]| {
        let label = label(set);
        first
            .iter()
            .find(|r| r.family == "open-choice" && r.scene == CASES[1] && r.member == label)
    };
    open_sets(quick)
        .iter()
        .filter(|set| set.len() <= 1 || Fate::of(re1(set)) >= Fate::Ran)
        .map(|set| open_run(set, CASES[2], quick))
        .collect()
}

/// How a set fared on one case, from worst to best.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Fate {
    /// Not in the store.
    Missing,
    /// Failed, or a degenerate flow.
    Failed,
    /// Ran to its end without finishing as intended (not steady, drifting).
    Ran,
    /// Steady or completed, with a soft failure.
    Flagged,
    /// Steady or completed and clean.
    Clean,
}

impl Fate {
    pub fn of(r: Option<&Record>) -> Fate {
        let Some(r) = r else { return Fate::Missing };
        match r.status.as_str() {
            "failed" | "degenerate" => Fate::Failed,
            "steady" | "completed" if r.clean => Fate::Clean,
            "steady" | "completed" => Fate::Flagged,
            _ => Fate::Ran,
        }
    }
}

/// One set of the search with its record per case (in `CASES` order).
#[derive(Clone, Debug)]
pub struct SetRow {
    pub family: String,
    pub member: String,
    /// Open choices (or departures) it changes.
    pub size: usize,
    pub cases: Vec<Option<Record>>,
}

impl SetRow {
    pub fn fates(&self) -> Vec<Fate> {
        self.cases.iter().map(|r| Fate::of(r.as_ref())).collect()
    }

    /// The worst fate over the cases.
    pub fn floor(&self) -> Fate {
        self.fates().into_iter().min().unwrap_or(Fate::Missing)
    }

    /// Mean error over the cases that finished, for ordering sets of one fate.
    fn mean_error(&self) -> f64 {
        let e: Vec<f64> = self
            .cases
            .iter()
            .flatten()
            .filter(|r| Fate::of(Some(r)) >= Fate::Flagged)
            .filter_map(Record::error)
            .collect();
        if e.is_empty() {
            f64::INFINITY
        } else {
            e.iter().sum::<f64>() / e.len() as f64
        }
    }
}

/// The sets of one family in plan order, each with its three records.
pub fn rows(records: &[Record], family: &str) -> Vec<SetRow> {
    let mut out: Vec<SetRow> = Vec::new();
    for r in records.iter().filter(|r| r.family == family) {
        let Some(case) = CASES.iter().position(|c| *c == r.scene) else {
            continue;
        };
        let at = match out.iter().position(|s| s.member == r.member) {
            Some(i) => i,
            None => {
                out.push(SetRow {
                    family: family.into(),
                    member: r.member.clone(),
                    size: if r.member == "as printed" {
                        0
                    } else {
                        r.member.split(' ').count()
                    },
                    cases: vec![None; CASES.len()],
                });
                out.len() - 1
            }
        };
        out[at].cases[case] = Some(r.clone());
    }
    out
}

/// The smallest set whose every case reaches at least `fate` (ties: the lower mean error).
pub fn smallest(rows: &[SetRow], fate: Fate) -> Option<&SetRow> {
    rows.iter().filter(|s| s.floor() >= fate).min_by(|a, b| {
        (a.size, a.mean_error())
            .partial_cmp(&(b.size, b.mean_error()))
            .unwrap_or(std::cmp::Ordering::Equal)
    })
}

/// The best set: the most cases finished, then clean, then the lower mean error, then the
/// fewer changes.
pub fn best(rows: &[SetRow]) -> Option<&SetRow> {
    let score = |s: &SetRow| {
        let f = s.fates();
        (
            f.iter().filter(|x| **x >= Fate::Flagged).count(),
            f.iter().filter(|x| **x == Fate::Clean).count(),
            f.iter().filter(|x| **x >= Fate::Ran).count(),
        )
    };
    rows.iter().max_by(|a, b| {
        score(a).cmp(&score(b)).then(
            (b.mean_error(), b.size)
                .partial_cmp(&(a.mean_error(), a.size))
                .unwrap_or(std::cmp::Ordering::Equal),
        )
    })
}

/// How often each case ended in each way, over one family: (case, clean, flagged, ran, failed).
pub fn tally(rows: &[SetRow]) -> Vec<(&'static str, [usize; 4])> {
    CASES
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut n = [0; 4];
            for s in rows {
                match Fate::of(s.cases[i].as_ref()) {
                    Fate::Clean => n[0] += 1,
                    Fate::Flagged => n[1] += 1,
                    Fate::Ran => n[2] += 1,
                    Fate::Failed => n[3] += 1,
                    Fate::Missing => {}
                }
            }
            (*c, n)
        })
        .collect()
}

/// The first hard-failure words of a failed record (`speed … above the sound speed`, `density
/// deviation …`), for the failure-mode count.
pub fn failure_mode(r: &Record) -> &'static str {
    let why = r.reason.as_str();
    if r.status == "degenerate" {
        "degenerate flow"
    } else if why.contains("sound speed") {
        "speed above c"
    } else if why.contains("density deviation") {
        "density bound"
    } else if why.contains("left the domain") || why.contains("crossed") {
        "left the domain"
    } else if why.contains("energy") {
        "energy blow-up"
    } else if why.contains("step") {
        "step collapse or cap"
    } else {
        "other"
    }
}

/// Failure modes over a family's failed runs, per case: (case, [(mode, count)]).
pub fn failure_modes(rows: &[SetRow]) -> Vec<(&'static str, Vec<(&'static str, usize)>)> {
    CASES
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut m: Vec<(&'static str, usize)> = Vec::new();
            for r in rows.iter().filter_map(|s| s.cases[i].as_ref()) {
                if Fate::of(Some(r)) != Fate::Failed {
                    continue;
                }
                let mode = failure_mode(r);
                match m.iter_mut().find(|(k, _)| *k == mode) {
                    Some(e) => e.1 += 1,
                    None => m.push((mode, 1)),
                }
            }
            m.sort_by(|a, b| b.1.cmp(&a.1));
            (*c, m)
        })
        .collect()
}

/// A case's figure: the run drawn for it, and why that one.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureChoice {
    pub case: &'static str,
    /// `open-choice` or `departure`.
    pub family: String,
    pub member: String,
    pub spec: String,
    pub nx: usize,
}

/// Per case, the run closest to the paper that finished: the open-choice set with the fewest
/// changes (the printed scheme first), then the lowest error on that case; failing that the
/// smallest departure set that finished; failing that the open-choice set that ran longest.
pub fn figure_choices(open: &[SetRow], departures: &[SetRow]) -> Vec<FigureChoice> {
    let pick = |rows: &[SetRow], i: usize, fate: Fate| -> Option<Record> {
        rows.iter()
            .filter_map(|s| Some((s.size, s.cases[i].as_ref()?)))
            .filter(|(_, r)| Fate::of(Some(r)) >= fate)
            .min_by(|a, b| {
                let e = |r: &Record| r.centreline_error().unwrap_or(f64::INFINITY);
                (a.0, e(a.1))
                    .partial_cmp(&(b.0, e(b.1)))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|(_, r)| r.clone())
    };
    CASES
        .iter()
        .enumerate()
        .filter_map(|(i, case)| {
            let r = pick(open, i, Fate::Flagged)
                .or_else(|| pick(departures, i, Fate::Flagged))
                .or_else(|| pick(open, i, Fate::Ran))?;
            Some(FigureChoice {
                case,
                family: r.family.clone(),
                member: r.member.clone(),
                spec: r.spec.clone(),
                nx: r.nx,
            })
        })
        .collect()
}

/// What the search found, for the report's summary lines.
pub struct Findings<'a> {
    /// The smallest open-choice sets that ran, finished and ran clean on all three cases.
    pub open_ran: Option<&'a SetRow>,
    pub open_finished: Option<&'a SetRow>,
    pub open_clean: Option<&'a SetRow>,
    pub open_best: Option<&'a SetRow>,
    pub departure_finished: Option<&'a SetRow>,
    pub departure_ran: Option<&'a SetRow>,
}

pub fn findings<'a>(open: &'a [SetRow], departures: &'a [SetRow]) -> Findings<'a> {
    Findings {
        open_ran: smallest(open, Fate::Ran),
        open_finished: smallest(open, Fate::Flagged),
        open_clean: smallest(open, Fate::Clean),
        open_best: best(open),
        departure_finished: smallest(departures, Fate::Flagged),
        departure_ran: smallest(departures, Fate::Ran),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The full plan is the whole factorial: the product of (1 + alternatives) per choice,
    /// each set once, the printed scheme first; every spec loads.
    #[test]
    fn the_search_is_the_full_factorial() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let sets = open_sets(false);
        let n: usize = OPEN_CHOICES.iter().map(|c| 1 + c.levels.len()).product();
        assert_eq!(sets.len(), n);
        assert!(sets[0].is_empty());
        let labels: std::collections::BTreeSet<String> = sets.iter().map(|s| label(s)).collect();
        assert_eq!(labels.len(), n, "every set once");
        assert!(open_sets(true).len() < 20);
        for p in plan(true) {
            crate::variant::load(&p.spec).unwrap();
        }
        // On stokes-mms the lid choices drop out, so their sets share keys.
        let stokes: std::collections::BTreeSet<String> = plan(false)
            .into_iter()
            .filter(|p| p.scene == "stokes-mms" && p.family == "open-choice")
            .map(|p| p.spec)
            .collect();
        assert_eq!(stokes.len(), n / (2 * 3));
    }

    /// Re = 100 is planned for the printed scheme, every single choice and the sets that ran
    /// Re = 1, at nx = 80.
    #[test]
    fn re100_follows_the_re1_runs() {
        let sets = open_sets(false);
        let two = sets.iter().find(|s| s.len() == 2).unwrap();
        let three = sets.iter().find(|s| s.len() == 3).unwrap();
        let first = [
            rec("cavity-re1", &label(two), "not-steady", false, 0.1),
            rec("cavity-re1", &label(three), "failed", false, 0.1),
        ];
        let planned = plan_re100(false, &first);
        let singles = sets.iter().filter(|s| s.len() <= 1).count();
        assert_eq!(planned.len(), singles + 1);
        assert!(planned
            .iter()
            .all(|p| p.scene == "cavity-re100" && p.nx == 80));
        assert!(planned.iter().any(|p| p.member == label(two)));
        assert!(!planned.iter().any(|p| p.member == label(three)));
    }

    fn rec(scene: &str, member: &str, status: &str, clean: bool, err: f64) -> Record {
        let mut r = Record::example();
        r.scene = scene.into();
        r.family = "open-choice".into();
        r.member = member.into();
        r.status = status.into();
        r.clean = clean;
        r.l2 = None;
        r.u_rms = Some(err);
        r.v_rms = Some(err);
        r
    }

    #[test]
    fn the_smallest_and_the_best_set() {
        let mut recs = Vec::new();
        for c in CASES {
            recs.push(rec(c, "as printed", "failed", false, 0.0));
        }
        recs.push(rec("stokes-mms", "a", "steady", true, 0.01));
        recs.push(rec("cavity-re1", "a", "steady", false, 0.02));
        recs.push(rec("cavity-re100", "a", "not-steady", false, 0.05));
        for c in CASES {
            recs.push(rec(c, "b c", "steady", true, 0.03));
        }
        let rows = rows(&recs, "open-choice");
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0].size, 0);
        assert_eq!(rows[0].floor(), Fate::Failed);
        assert_eq!(rows[1].floor(), Fate::Ran);
        assert_eq!(smallest(&rows, Fate::Ran).unwrap().member, "a");
        assert_eq!(smallest(&rows, Fate::Flagged).unwrap().member, "b c");
        assert_eq!(best(&rows).unwrap().member, "b c");
        assert!(smallest(&rows[..2], Fate::Flagged).is_none());
        assert_eq!(tally(&rows)[2].1, [1, 0, 1, 1]);
        assert_eq!(failure_modes(&rows)[0].1, vec![("other", 1)]);
    }
}
