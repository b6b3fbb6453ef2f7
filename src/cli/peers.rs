//! `sphbench peers`: reruns the peers that this machine can run (PySPH, through
//! scripts/peers/run_pysph.py, which scores each run with this program and stores its row),
//! then renders every stored row into peers.md.

use std::path::PathBuf;
use std::process::Command;

use anyhow::{Context, Result};
use clap::Args;

use super::Stdout;

#[derive(Args, Clone, Debug)]
pub struct PeersArgs {
    /// One small taylor-green run instead of every peer.
    #[arg(long)]
    pub quick: bool,
    /// The Python that has PySPH (a venv's, see scripts/peers/README.md).
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Where PySPH writes its outputs (outside the repository; a rerun resumes there).
    #[arg(long, default_value = "out/peers-runs")]
    pub work: PathBuf,
    /// Report folder (default: reports).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into an existing folder that sphbench did not create.
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: PeersArgs) -> Result<()> {
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("reports"));
    crate::output::claim_dir(&dir, a.force)
        .with_context(|| format!("output folder {}", dir.display()))?;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let importable = Command::new(&a.python)
        .args(["-c", "import pysph"])
        .output()
        .is_ok_and(|o| o.status.success());
    let how = if importable {
        let exe = std::env::current_exe().context("locating this program for the scorer")?;
        let mut cmd = Command::new(&a.python);
        cmd.arg(root.join("scripts/peers/run_pysph.py"))
            .arg("--out")
            .arg(&a.work)
            .arg("--sphbench")
            .arg(exe);
        if a.quick {
            cmd.arg("--quick");
        }
        let status = cmd
            .status()
            .with_context(|| format!("running scripts/peers/run_pysph.py with {}", a.python))?;
        anyhow::ensure!(status.success(), "scripts/peers/run_pysph.py failed ({status}); the stored rows are unchanged where no run finished");
        format!("PySPH is importable by the Python given (`--python`): `sphbench peers{}` ran what the store lacked and stored its rows.", if a.quick { " --quick" } else { "" })
    } else {
        String::from("PySPH is not importable by the Python given (`--python`, default python3), so nothing was rerun: these are the stored rows.")
    };
    let peers = crate::study::peers::load(&crate::study::peers::default_dir())
        .context("reading the stored peer rows")?;
    crate::report::peers_md::write(&dir, &peers, &how, &crate::output::environment())
        .with_context(|| format!("writing {}", dir.join("peers.md").display()))?;
    Stdout.line(&format!(
        "{how} {} stored rows rendered into {}",
        peers.len(),
        dir.join("peers.md").display()
    ))
}
