//! `convergence --emit-slurm N`: the study as a Slurm job array of N shards and a merge that
//! depends on all of them, written as batch scripts into OUT/slurm. Nothing runs here; the
//! scheduler calls `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`, so a task that is
//! requeued resumes from its own folder's store.

use std::path::Path;

use anyhow::{Context, Result};

use super::study::StudyArgs;
use super::Stdout;

/// A path as one single-quoted shell word.
fn quoted(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// `n` (1..=10000, checked by the caller before it claims `dir`) shards.
pub fn emit(a: &StudyArgs, dir: &Path, n: usize) -> Result<()> {
    let cwd = std::env::current_dir().context("reading the working folder")?;
    let bin = std::env::current_exe().context("locating the sphbench binary")?;
    let out = cwd.join(dir);
    let slurm = out.join("slurm");
    std::fs::create_dir_all(out.join("shards"))
        .with_context(|| format!("creating {}", out.display()))?;
    std::fs::create_dir_all(&slurm).with_context(|| format!("creating {}", slurm.display()))?;
    let quick = if a.quick { " --quick" } else { "" };
    let jobs = a.jobs.unwrap_or(1);
    let (b, o) = (quoted(&bin), quoted(&out));
    let shards = format!(
        "#!/bin/sh\n\
         # Task i of this array runs shard i/{n} of the study into {out}/shards/i.\n\
         #SBATCH --job-name=sphbench-shards\n\
         #SBATCH --array=1-{n}\n\
         #SBATCH --cpus-per-task={jobs}\n\
         #SBATCH --chdir={cwd}\n\
         #SBATCH --output={out}/slurm/shard-%a.log\n\
         set -e\n\
         exec {b} convergence{quick} --shard \"$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\" \\\n  \
         --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --out {o}/shards/\"$SLURM_ARRAY_TASK_ID\"\n",
        out = out.display(),
        cwd = cwd.display(),
    );
    let dirs: Vec<String> = (1..=n).map(|i| format!("{o}/shards/{i}")).collect();
    let merge = format!(
        "#!/bin/sh\n\
         # After every shard succeeded: merge their stores into {out} and render the report.\n\
         #SBATCH --job-name=sphbench-merge\n\
         #SBATCH --chdir={cwd}\n\
         #SBATCH --output={out}/slurm/merge.log\n\
         set -e\n\
         exec {b} merge{quick} --out {o} \\\n  {}\n",
        dirs.join(" \\\n  "),
        out = out.display(),
        cwd = cwd.display(),
    );
    let submit = "#!/bin/sh\n\
         # Submits the shard array, then the merge with afterok on the whole array.\n\
         set -e\n\
         cd \"$(dirname \"$0\")\"\n\
         array=$(sbatch --parsable shards.sbatch)\n\
         array=${array%%;*}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" merge.sbatch)\n\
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
    Stdout.line(&format!(
        "Slurm scripts for {n} shards written to {}; submit them with `sh {}`",
        slurm.display(),
        slurm.join("submit.sh").display()
    ))
}
