//! The stability study on the result store: one record per task (a bisection or a list of
//! points), written the moment the task ends. A killed study resumes from its finished
//! tasks, `--shard I/N` runs every N-th task, and shards merge by copying files.

use serde::{Deserialize, Serialize};

use super::convergence::Execution;
use super::stability::{run_task, Limit, Row, Task};
use super::store::{self, Store, Stored};
use crate::error::Result;

/// One finished task: what was planned and its rows (and, for a bisection, its bracket).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskRecord {
    pub key: String,
    pub revision: String,
    /// The task as planned (its `Debug` text): a record says what it holds, and a reader
    /// checks it against the task it looks for.
    pub task: String,
    pub rows: Vec<Row>,
    pub limit: Option<Limit>,
}

/// The study driver's own source is part of every key: its bisection, points and row
/// fields decide the rows as much as the numerics do (comments and tests aside).
const DRIVER: &str = include_str!("stability.rs");

/// The key of a task at a code revision, with its variant's resolved settings (a task
/// names its variant, and a name may come to mean other settings).
pub fn key(t: &Task, revision: &str) -> Result<String> {
    let v = crate::variant::load(names(t).0)?;
    Ok(store::fnv1a(&format!(
        "stability|{revision}|{}|{t:?}|{}",
        store::fnv1a(&super::revision::canonical(DRIVER)),
        store::settings(&v)
    )))
}

/// A task's variant, case and axis.
fn names(t: &Task) -> (&'static str, &'static str, &'static str) {
    match t {
        Task::Points {
            variant,
            case,
            axis,
            ..
        }
        | Task::Bisect {
            variant,
            case,
            axis,
            ..
        } => (variant, case.name, axis),
    }
}

/// The store folder of a stability output folder.
pub fn in_folder(out: &std::path::Path) -> Store<TaskRecord> {
    Store::new(out.join("stability-store"))
}

/// A field rendered into markdown and CSV: one short line, without the characters that
/// would break out of a table cell or a code span.
fn text_ok(what: &str, s: &str) -> std::result::Result<(), String> {
    if s.len() > 2000 || s.chars().any(|c| c.is_control() || "`|<>".contains(c)) {
        return Err(format!("its {what} is not a short line of plain text"));
    }
    Ok(())
}

impl Stored for TaskRecord {
    /// A bisection's rows with their sampled series: some hundred KB.
    const LIMIT: u64 = 16 << 20;
    const PRETTY: bool = false;

    fn key(&self) -> &str {
        &self.key
    }

    fn validate(&self) -> std::result::Result<(), String> {
        if !store::valid_key(&self.key) {
            return Err(format!("{:?} is not a store key", self.key));
        }
        if self.rows.is_empty() || self.rows.len() > 10_000 {
            return Err(format!("it holds {} rows", self.rows.len()));
        }
        text_ok("revision", &self.revision)?;
        for r in &self.rows {
            for (what, s) in [
                ("variant", &r.variant),
                ("case", &r.case),
                ("axis", &r.axis),
                ("outcome", &r.outcome),
                ("command", &r.command),
            ] {
                text_ok(what, s)?;
            }
            // Only in stability.csv, which quotes it: a refusal's message may hold any text.
            if r.binding.len() > 2000 || r.binding.chars().any(char::is_control) {
                return Err("its binding is not a short line of text".into());
            }
        }
        if let Some(l) = &self.limit {
            for (what, s) in [
                ("variant", &l.variant),
                ("case", &l.case),
                ("failure", &l.failure),
            ] {
                text_ok(what, s)?;
            }
        }
        Ok(())
    }

    fn same_result(&self, other: &Self) -> bool {
        let bare = |t: &TaskRecord| {
            let mut t = t.clone();
            t.rows.iter_mut().for_each(|r| r.wall_seconds = 0.0);
            serde_json::to_string(&t).ok()
        };
        bare(self) == bare(other)
    }
}

/// The tasks of a shard (all of them without one): index % n == i − 1.
pub fn shard(tasks: &[Task], shard: Option<(usize, usize)>) -> Vec<usize> {
    (0..tasks.len())
        .filter(|k| shard.is_none_or(|(i, n)| k % n == i - 1))
        .collect()
}

/// The stored record of a task, if there is a valid one for exactly this task: the task
/// it names and every row's variant, case and axis are the task's.
pub fn stored(st: &Store<TaskRecord>, t: &Task, revision: &str) -> Option<TaskRecord> {
    let (variant, case, axis) = names(t);
    st.get(&key(t, revision).ok()?).filter(|r| {
        r.task == format!("{t:?}")
            && r.rows
                .iter()
                .all(|x| x.variant == variant && x.case == case && x.axis == axis)
    })
}

/// Runs the tasks of `which` that the store lacks (all with `fresh`), storing each as it
/// ends; returns every task's record in `which`'s order and how many were reused.
pub fn execute(
    tasks: &[Task],
    which: &[usize],
    st: &Store<TaskRecord>,
    how: Execution,
    revision: &str,
    done: &(dyn Fn(usize, usize, &TaskRecord) + Sync),
) -> Result<(Vec<TaskRecord>, usize)> {
    let mut held: Vec<Option<TaskRecord>> = which
        .iter()
        .map(|&k| {
            (!how.fresh)
                .then(|| stored(st, &tasks[k], revision))
                .flatten()
        })
        .collect();
    let reused = held.iter().flatten().count();
    let todo: Vec<usize> = (0..which.len()).filter(|&j| held[j].is_none()).collect();
    let work = |j: usize| -> Result<TaskRecord> {
        let t = &tasks[which[todo[j]]];
        let (rows, limit) = run_task(t)?;
        let r = TaskRecord {
            key: key(t, revision)?,
            revision: revision.into(),
            task: format!("{t:?}"),
            rows,
            limit,
        };
        st.put(&r)?;
        Ok(r)
    };
    let ran = super::pool::run_all(todo.len(), how.jobs, how.threads, &work, &|k, n, r| {
        done(reused + k, reused + n, r)
    })?;
    for (j, r) in todo.into_iter().zip(ran) {
        held[j] = Some(r);
    }
    Ok((held.into_iter().flatten().collect(), reused))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stability::{Point, StressCase};

    fn tasks() -> Vec<Task> {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let case = |name, problem, at_rest| StressCase {
            name,
            problem,
            t_end: 0.05,
            at_rest,
            t_probe: 0.05,
        };
        let at = |cfl| Point {
            cfl: Some(cfl),
            nx: 8,
            ..Default::default()
        };
        vec![
            Task::Points {
                variant: "recommended",
                case: case("null-box", "cavity-re100", true),
                axis: "cfl",
                points: vec![at(0.1), at(0.2)],
            },
            Task::Points {
                variant: "recommended-summation",
                case: case("stokes-mms", "stokes-mms", false),
                axis: "cfl",
                points: vec![at(0.1)],
            },
            Task::Bisect {
                variant: "recommended",
                case: case("cavity-re1", "cavity-re1", false),
                axis: "cfl",
                lo: 0.1,
                hi: 0.4,
                base: at(0.1),
            },
        ]
    }

    fn how(fresh: bool, shard: Option<(usize, usize)>) -> Execution {
        Execution {
            jobs: 1,
            threads: 1,
            fresh,
            shard,
            plan_order: true,
        }
    }

    /// Shards run disjoint tasks whose union is the plan; their stores merged by copying
    /// files hold every task, and a run over the merged store reuses them all and returns the
    /// rows a fresh run gives (wall times aside).
    #[test]
    fn shards_merge_into_the_uninterrupted_study() {
        let all = tasks();
        let tmp = tempfile::tempdir().unwrap();
        let nothing = |_: usize, _: usize, _: &TaskRecord| {};
        let (a, b) = (shard(&all, Some((1, 2))), shard(&all, Some((2, 2))));
        assert_eq!((a.clone(), b.clone()), (vec![0, 2], vec![1]));
        let merged = in_folder(&tmp.path().join("m"));
        for (k, part) in [a, b].iter().enumerate() {
            let st = in_folder(&tmp.path().join(format!("s{k}")));
            let (recs, reused) =
                execute(&all, part, &st, how(false, None), "r1", &nothing).unwrap();
            assert_eq!((recs.len(), reused), (part.len(), 0));
            let (held, bad) = st.all();
            assert!(bad.is_empty() && held.len() == part.len());
            for r in held {
                merged.put(&r).unwrap();
            }
        }
        let every = shard(&all, None);
        let (resumed, reused) =
            execute(&all, &every, &merged, how(false, None), "r1", &nothing).unwrap();
        assert_eq!(reused, all.len());
        let fresh = in_folder(&tmp.path().join("f"));
        let (again, _) = execute(&all, &every, &fresh, how(true, None), "r1", &nothing).unwrap();
        for (x, y) in resumed.iter().zip(&again) {
            assert!(x.same_result(y), "{} differs", x.task);
            assert_eq!(
                x.task,
                format!(
                    "{:?}",
                    all[resumed.iter().position(|r| r.key == x.key).unwrap()]
                )
            );
        }
        assert!(again[2].limit.is_some() && again[0].limit.is_none());
        // Rows that are not the task's make its record unusable.
        let mut forged = stored(&merged, &all[1], "r1").unwrap();
        forged.rows[0].variant = "paper".into();
        merged.put(&forged).unwrap();
        assert!(stored(&merged, &all[1], "r1").is_none());
        forged.rows[0].variant = "recommended-summation".into();
        forged.rows[0].command.push('`');
        assert!(merged.put(&forged).is_err(), "a backtick is refused");
        // Another revision reads nothing; a record under another task's key is not used.
        assert!(stored(&merged, &all[0], "r2").is_none());
        let mut wrong = stored(&merged, &all[0], "r1").unwrap();
        wrong.key = key(&all[1], "r1").unwrap();
        merged.put(&wrong).unwrap();
        assert!(stored(&merged, &all[1], "r1").is_none());
    }
}
