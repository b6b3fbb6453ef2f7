//! The study flags shared by `convergence`, `report`, `merge`, `stability` and the Slurm
//! scripts, and the plan file a study folder records (quick or full).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;

use crate::study::matrix::{Size, FULL, QUICK};

/// Where a study writes, and which plan it runs (`convergence`, `report`, `merge`, `paper`,
/// `stability`).
#[derive(Args, Debug, Clone)]
pub struct PlanArgs {
    /// The small plan (minutes; its report says what it holds).
    #[arg(long)]
    pub quick: bool,
    /// Report folder (default: reports, or out/COMMAND-quick with --quick). Where the command
    /// keeps a store there (one record per finished run or task), the same command resumes.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into an existing folder that sphbench did not create (this once: the folder is
    /// not marked as sphbench's, so the next command there needs --force again).
    #[arg(long)]
    pub force: bool,
}

/// How a stored study executes (`convergence`, `stability`): its workers, whether stored
/// records count, and which shard of the plan it runs.
#[derive(Args, Debug, Clone)]
pub struct ExecArgs {
    /// Concurrent runs or tasks (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run everything again, ignoring stored records.
    #[arg(long)]
    pub fresh: bool,
    /// Run only shard I of N (1 ≤ I ≤ N): the distinct runs or tasks whose index is I − 1
    /// modulo N.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
}

#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    #[command(flatten)]
    pub exec: ExecArgs,
    /// Write Slurm batch scripts for N shards into OUT/slurm (a job array and a dependent
    /// merge), run nothing, and print how to submit them.
    #[arg(long, value_name = "N", conflicts_with = "shard")]
    pub emit_slurm: Option<usize>,
}

pub(crate) fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("invalid shard '{s}': expected I/N with 1 <= I <= N, for example 1/4");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

impl PlanArgs {
    pub(crate) fn size(&self) -> &'static Size {
        if self.quick {
            &QUICK
        } else {
            &FULL
        }
    }

    /// The convergence study's folder.
    pub(crate) fn dir(&self) -> PathBuf {
        self.dir_for("convergence")
    }

    /// `--out`, or by default reports (the full plan) or out/STUDY-quick.
    pub(crate) fn dir_for(&self, study: &str) -> PathBuf {
        match (&self.out, self.quick) {
            (Some(o), _) => o.clone(),
            (None, true) => PathBuf::from(format!("out/{study}-quick")),
            (None, false) => PathBuf::from("reports"),
        }
    }

    /// `--quick`, `--out` and `--force` as given, for printed and emitted commands.
    pub(crate) fn flags(&self) -> String {
        let mut c = String::new();
        if self.quick {
            c.push_str(" --quick");
        }
        if let Some(o) = &self.out {
            c.push_str(&format!(
                " --out {}",
                super::shell_word(&o.to_string_lossy())
            ));
        }
        if self.force {
            c.push_str(" --force");
        }
        c
    }
}

impl ExecArgs {
    /// The command that reruns `command` with these flags (the shard is the one that names
    /// what it ran; jobs and --fresh do not change what it writes).
    pub(crate) fn command(&self, command: &str, plan: &PlanArgs) -> String {
        let mut c = format!("cargo run --release -- {command}{}", plan.flags());
        if let Some((i, n)) = self.shard {
            c.push_str(&format!(" --shard {i}/{n}"));
        }
        c
    }
}

impl StudyArgs {
    pub(crate) fn command(&self) -> String {
        self.exec.command("convergence", &self.plan)
    }
}

/// The file in a study folder that names the convergence plan it holds.
pub(crate) const PLAN_FILE: &str = "plan.txt";

/// The plan a study folder was run with (`file`: quick or full), if it says.
pub(crate) fn recorded_plan(dir: &Path, file: &str) -> Option<bool> {
    match crate::output::read_text(&dir.join(file), 64).ok()?.trim() {
        "quick" => Some(true),
        "full" => Some(false),
        _ => None,
    }
}

pub(crate) fn plan_name(quick: bool) -> &'static str {
    if quick {
        "quick"
    } else {
        "full"
    }
}

/// Whether `dirs` hold the quick plan: what they recorded, which `--quick` must not
/// contradict; `--quick` alone where none recorded a plan.
pub(crate) fn plan_of(dirs: &[PathBuf], file: &str, quick_flag: bool) -> Result<bool> {
    let seen: std::collections::BTreeSet<bool> =
        dirs.iter().filter_map(|d| recorded_plan(d, file)).collect();
    match seen.into_iter().collect::<Vec<_>>().as_slice() {
        [] => Ok(quick_flag),
        [q] if *q == quick_flag || *q => Ok(*q),
        [q] => anyhow::bail!(
            "the study folders hold the {} plan: drop --quick",
            plan_name(*q)
        ),
        _ => anyhow::bail!("the study folders mix the quick and the full plan"),
    }
}

/// Refuses to put a study of one plan into a folder that holds the other, unless `force`.
pub(crate) fn check_plan(dir: &Path, quick: bool, force: bool) -> Result<()> {
    match recorded_plan(dir, PLAN_FILE) {
        Some(q) if q != quick && !force => anyhow::bail!(
            "{} holds a study of the {} plan (see its plan.txt), and this is the {} plan: nothing was changed; use another --out, or --force to replace its report",
            dir.display(),
            plan_name(q),
            plan_name(quick)
        ),
        _ => Ok(()),
    }
}

pub(crate) fn write_plan(dir: &Path, file: &str, quick: bool) -> Result<()> {
    let name = format!("{}\n", plan_name(quick));
    crate::output::write_atomic(&dir.join(file), name.as_bytes())
        .with_context(|| format!("writing {}", dir.join(file).display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `merge` and `report` take the plan the folders recorded; `--quick` may not contradict it.
    #[test]
    fn the_plan_comes_from_the_folders() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = |name: &str, plan: Option<&str>| {
            let d = tmp.path().join(name);
            std::fs::create_dir_all(&d).unwrap();
            if let Some(p) = plan {
                std::fs::write(d.join("plan.txt"), p).unwrap();
            }
            d
        };
        let (q1, q2, f, none) = (
            dir("q1", Some("quick\n")),
            dir("q2", Some("quick\n")),
            dir("f", Some("full\n")),
            dir("n", None),
        );
        assert!(
            plan_of(&[q1.clone(), q2.clone()], PLAN_FILE, false).unwrap(),
            "quick shards merge as quick without --quick"
        );
        assert!(plan_of(&[q1.clone(), none.clone()], PLAN_FILE, true).unwrap());
        assert!(!plan_of(&[f.clone()], PLAN_FILE, false).unwrap());
        assert!(
            plan_of(&[f.clone()], PLAN_FILE, true).is_err(),
            "--quick on full shards"
        );
        assert!(
            plan_of(&[q1.clone(), f.clone()], PLAN_FILE, false).is_err(),
            "mixed plans"
        );
        assert!(
            !plan_of(&[none.clone()], PLAN_FILE, false).unwrap()
                && plan_of(&[none], PLAN_FILE, true).unwrap()
        );
        assert!(
            check_plan(&f, true, false).is_err(),
            "quick into a full study"
        );
        assert!(check_plan(&f, true, true).is_ok() && check_plan(&q1, true, false).is_ok());
    }
}
