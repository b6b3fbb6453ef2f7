//! `convergence --emit-slurm N`: the study as a Slurm job array of N shards and a merge that
//! depends on all of them, written as batch scripts into OUT/slurm. Nothing runs here; the
//! scheduler calls `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`, so a task that is
//! requeued resumes from its own folder's store.
//!
//! Every path enters the scripts as one single-quoted shell word, and only in commands:
//! never in a comment or a `#SBATCH` line, which the shell and sbatch read differently.
//! The folders a job runs in and logs to are given to sbatch by `submit.sh`, from its own
//! location. A path with a control character is refused before anything is written.

use std::path::Path;

use anyhow::{Context, Result};

use super::study_args::StudyArgs;
use super::{shell_word, Stdout};

/// `n` (1..=10000, checked by the caller before it claims `dir`) shards.
pub fn emit(a: &StudyArgs, dir: &Path, n: usize) -> Result<()> {
    let cwd = std::env::current_dir().context("reading the working folder")?;
    let bin = std::env::current_exe().context("locating the sphbench binary")?;
    let slurm = write_scripts(a, &cwd.join(dir), n, &bin)?;
    Stdout.line(&format!(
        "Slurm scripts for {n} shards written to {}; submit them with `sh {}`",
        slurm.display(),
        shell_word(&slurm.join("submit.sh").to_string_lossy())
    ))
}

/// Writes shards.sbatch, merge.sbatch and submit.sh into `out/slurm`, running `bin`, and
/// returns that folder.
pub fn write_scripts(
    a: &StudyArgs,
    out: &Path,
    n: usize,
    bin: &Path,
) -> Result<std::path::PathBuf> {
    for p in [out, bin] {
        crate::output::check_path_text(p)?;
    }
    let slurm = out.join("slurm");
    std::fs::create_dir_all(out.join("shards"))
        .with_context(|| format!("creating {}", out.display()))?;
    std::fs::create_dir_all(&slurm).with_context(|| format!("creating {}", slurm.display()))?;
    let word = |p: &Path| shell_word(&p.to_string_lossy());
    let (b, o) = (word(bin), word(out));
    let quick = if a.plan.quick { " --quick" } else { "" };
    let fresh = if a.exec.fresh { " --fresh" } else { "" };
    let force = if a.plan.force { " --force" } else { "" };
    let jobs = a.exec.jobs.unwrap_or(1);
    let shards = format!(
        "#!/bin/sh\n\
         # Task i of this array runs shard i/{n} of the study into ../shards/i.\n\
         #SBATCH --job-name=sphbench-shards\n\
         #SBATCH --array=1-{n}\n\
         #SBATCH --cpus-per-task={jobs}\n\
         set -e\n\
         exec {b} convergence{quick}{fresh} --shard \"$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\" \\\n  \
         --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --out {o}/shards/\"$SLURM_ARRAY_TASK_ID\"\n",
    );
    let dirs: Vec<String> = (1..=n).map(|i| format!("{o}/shards/{i}")).collect();
    let merge = format!(
        "#!/bin/sh\n\
         # After every shard succeeded: merge their stores into the study folder and render the report.\n\
         #SBATCH --job-name=sphbench-merge\n\
         set -e\n\
         exec {b} merge{quick}{force} --out {o} \\\n  {}\n",
        dirs.join(" \\\n  "),
    );
    // sbatch reads % in --output as a pattern: %% is a literal %.
    let submit = "#!/bin/sh\n\
         # Submits the shard array, then the merge with afterok on the whole array; both run\n\
         # in this folder and log here.\n\
         set -e\n\
         cd \"$(dirname \"$0\")\"\n\
         here=$(pwd)\n\
         logs=$(printf '%s' \"$here\" | sed 's/%/%%/g')\n\
         array=$(sbatch --parsable --chdir=\"$here\" --output=\"$logs/shard-%a.log\" shards.sbatch)\n\
         array=${array%%;*}\n\
         merge=$(sbatch --parsable --chdir=\"$here\" --output=\"$logs/merge.log\" --dependency=afterok:\"$array\" merge.sbatch)\n\
         merge=${merge%%;*}\n\
         echo \"$merge\" > merge.jobid\n\
         echo \"submitted: shard array $array, merge $merge after it\"\n";
    for (name, text) in [
        ("shards.sbatch", shards.as_str()),
        ("merge.sbatch", &merge),
        ("submit.sh", submit),
    ] {
        let path = slurm.join(name);
        crate::output::write_atomic(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(slurm)
}
