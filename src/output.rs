//! Writing results without destroying anything.
//!
//! * Files are written to a temporary name beside the target and renamed into place, so a
//!   reader never sees half a file.
//! * A run's folder is staged beside its target and swapped in whole at the end.
//! * sphbench replaces or writes into only folders it made itself: each one holds the marker
//!   file [`MARKER`]. Any other existing path is refused unless `--force` is given, and a path
//!   that is not a folder (a regular file, a device, a symlink) is refused even then.
//! * The checks run before any work starts, so a bad `--out` costs nothing.
//! * A kill can leave `.NAME.partial-PID` (staging) and `.NAME.old-PID` (the previous output,
//!   between the two renames of a swap) beside a target. The next start removes the staging
//!   folders of dead processes and puts an orphaned previous output back if the target is
//!   missing. Only marked folders are ever removed.

use std::path::{Path, PathBuf};

/// The file that marks a folder as written by sphbench.
pub const MARKER: &str = ".sphbench-output";

const MARKER_TEXT: &str =
    "This folder was written by sphbench, which may replace it. Remove this file to protect it.\n";

/// Why an output path was refused. Nothing has been changed when one of these is returned.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: exists and is not a folder (nothing was changed; sphbench writes only into folders)")]
    NotAFolder { path: PathBuf },
    #[error("{path}: exists and was not written by sphbench (it has no {MARKER}); nothing was changed; pass --force to replace it")]
    NotOurs { path: PathBuf },
    #[error("{path}: is the working folder or one of its parents; choose another output folder")]
    HoldsWorkingDir { path: PathBuf },
    #[error("{path}: not a usable folder name")]
    BadName { path: PathBuf },
    #[error("{path}: cannot write here: {source}")]
    Unwritable {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Writes `bytes` to `path` via a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = sibling(path, "partial");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// `.NAME.TAG-PID` beside `path`.
fn sibling(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

fn is_marked(dir: &Path) -> bool {
    dir.join(MARKER).is_file()
}

fn mark(dir: &Path) -> std::io::Result<()> {
    std::fs::write(dir.join(MARKER), MARKER_TEXT)
}

/// The parent folder of `target` (`.` for a bare name) and its final component.
fn split(target: &Path) -> Result<(PathBuf, String), OutputError> {
    let bad = || OutputError::BadName {
        path: target.to_path_buf(),
    };
    let name = target.file_name().ok_or_else(bad)?.to_string_lossy();
    if name.is_empty() || name == "." || name == ".." {
        return Err(bad());
    }
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name.into_owned()))
}

/// Refuses a target that is the working folder or one of its parents (replacing it would
/// pull the folder out from under the user, `--force` or not).
fn check_not_working_dir(target: &Path) -> Result<(), OutputError> {
    let (Ok(t), Ok(cwd)) = (target.canonicalize(), std::env::current_dir()) else {
        return Ok(());
    };
    let cwd = cwd.canonicalize().unwrap_or(cwd);
    if cwd.starts_with(&t) {
        return Err(OutputError::HoldsWorkingDir {
            path: target.to_path_buf(),
        });
    }
    Ok(())
}

/// Checks that sphbench may replace `target` (missing, or a folder it wrote, or `force`).
pub fn check_replaceable(target: &Path, force: bool) -> Result<(), OutputError> {
    split(target)?;
    let Ok(meta) = std::fs::symlink_metadata(target) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return Err(OutputError::NotAFolder {
            path: target.to_path_buf(),
        });
    }
    check_not_working_dir(target)?;
    if !force && !is_marked(target) {
        return Err(OutputError::NotOurs {
            path: target.to_path_buf(),
        });
    }
    Ok(())
}

/// Makes `dir` a folder sphbench may write files into (a study's report folder): creates and
/// marks it if missing; an existing one must carry the marker, or `force` marks it.
pub fn claim_dir(dir: &Path, force: bool) -> Result<(), OutputError> {
    let unwritable = |source| OutputError::Unwritable {
        path: dir.to_path_buf(),
        source,
    };
    match std::fs::symlink_metadata(dir) {
        Err(_) => {
            std::fs::create_dir_all(dir).map_err(unwritable)?;
            mark(dir).map_err(unwritable)
        }
        Ok(m) if !m.is_dir() => Err(OutputError::NotAFolder {
            path: dir.to_path_buf(),
        }),
        Ok(_) if is_marked(dir) => {
            clean_partial_files(dir);
            Ok(())
        }
        Ok(_) if force => mark(dir).map_err(unwritable),
        Ok(_) => Err(OutputError::NotOurs {
            path: dir.to_path_buf(),
        }),
    }
}

fn pid_alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// The PID of an orphan name `.NAME.TAG-PID`, if `entry` is one for `name` and `tag`.
fn orphan_pid(entry: &str, name: &str, tag: &str) -> Option<u32> {
    entry.strip_prefix(&format!(".{name}.{tag}-"))?.parse().ok()
}

/// Removes the staging folders of dead processes beside `target` and restores an orphaned
/// previous output when the target itself is missing. Only marked folders are touched.
fn clean_orphans(parent: &Path, name: &str, target: &Path) {
    let Ok(rd) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in rd.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        if !path.is_dir() || !is_marked(&path) {
            continue;
        }
        if orphan_pid(&file, name, "partial").is_some_and(|p| !pid_alive(p)) {
            let _ = std::fs::remove_dir_all(&path);
        } else if orphan_pid(&file, name, "old").is_some_and(|p| !pid_alive(p)) {
            if target.exists() {
                let _ = std::fs::remove_dir_all(&path);
            } else {
                let _ = std::fs::rename(&path, target);
            }
        }
    }
}

/// Removes `.X.partial-PID` files of dead processes inside one of our folders.
fn clean_partial_files(dir: &Path) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in rd.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let dead = file
            .rsplit_once(".partial-")
            .and_then(|(_, pid)| pid.parse::<u32>().ok())
            .is_some_and(|p| !pid_alive(p));
        if file.starts_with('.') && dead && entry.path().is_file() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// A folder that becomes `target` only on `commit`; dropped uncommitted, it is removed.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Checks `target` (see [`check_replaceable`]), clears orphans of earlier kills and creates
    /// the marked staging folder now, so an unwritable place fails before any work.
    pub fn new(target: &Path, force: bool) -> Result<Self, OutputError> {
        let (parent, name) = split(target)?;
        let unwritable = |source| OutputError::Unwritable {
            path: target.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(&parent).map_err(unwritable)?;
        clean_orphans(&parent, &name, target);
        check_replaceable(target, force)?;
        let staging = sibling(target, "partial");
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(unwritable)?;
        }
        std::fs::create_dir(&staging).map_err(unwritable)?;
        mark(&staging).map_err(unwritable)?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Whether something already stands at the target (a previous output).
    pub fn target_exists(&self) -> bool {
        std::fs::symlink_metadata(&self.target).is_ok()
    }

    /// Replaces `target` (if any) by the staged folder. The previous output is moved aside
    /// first and removed only once the new one is in place.
    pub fn commit(mut self) -> std::io::Result<PathBuf> {
        if self.target_exists() {
            let old = sibling(&self.target, "old");
            std::fs::rename(&self.target, &old)?;
            if let Err(e) = std::fs::rename(&self.staging, &self.target) {
                let _ = std::fs::rename(&old, &self.target);
                return Err(e);
            }
            std::fs::remove_dir_all(&old)?;
        } else {
            std::fs::rename(&self.staging, &self.target)?;
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Short git revision of the working tree (with `-dirty`), or "unknown".
pub fn git_revision() -> String {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "--short=10", "HEAD"]) {
        Some(rev) => {
            // Generated reports do not make the source dirty (the run rewrites them).
            let dirty = run(&[
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                ":!reports",
            ])
            .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{rev}-dirty")
            } else {
                rev
            }
        }
        None => "unknown".into(),
    }
}

/// Machine facts for report footers: rustc version, threads, CPU model.
pub fn environment() -> String {
    let rustc = std::process::Command::new("rustc")
        .arg("--version")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "rustc unknown".into());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!(
        "revision {}, {rustc}, {} rayon threads, {cpu}",
        git_revision(),
        rayon::current_num_threads()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(snapshot(&p));
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
        out.sort();
        out
    }

    #[test]
    fn refuses_foreign_folders_files_and_the_working_dir() {
        let tmp = tempfile::tempdir().unwrap();
        let user = tmp.path().join("user");
        std::fs::create_dir(&user).unwrap();
        std::fs::write(user.join("thesis.tex"), "precious").unwrap();
        let before = snapshot(&user);
        let e = StagedDir::new(&user, false).err().unwrap();
        assert!(matches!(e, OutputError::NotOurs { .. }), "{e}");
        assert!(e.to_string().contains("--force"));
        assert_eq!(snapshot(&user), before);
        let file = tmp.path().join("file");
        std::fs::write(&file, "x").unwrap();
        for force in [false, true] {
            let e = StagedDir::new(&file, force).err().unwrap();
            assert!(matches!(e, OutputError::NotAFolder { .. }), "{e}");
        }
        assert_eq!(std::fs::read(&file).unwrap(), b"x");
        // Nothing staged is left behind by a refusal.
        let names: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.contains("partial")), "{names:?}");
        let here = std::env::current_dir().unwrap();
        let e = check_replaceable(&here, true).err().unwrap();
        assert!(matches!(e, OutputError::HoldsWorkingDir { .. }), "{e}");
        assert!(matches!(
            check_replaceable(Path::new(".."), true),
            Err(OutputError::BadName { .. })
        ));
    }

    #[test]
    fn replaces_its_own_output_and_restores_after_a_kill() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let s = StagedDir::new(&out, false).unwrap();
        std::fs::write(s.path().join("summary.json"), "1").unwrap();
        s.commit().unwrap();
        assert!(out.join(MARKER).is_file());
        let s = StagedDir::new(&out, false).unwrap();
        std::fs::write(s.path().join("summary.json"), "2").unwrap();
        drop(s);
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), b"1");
        // A kill between the two renames of a swap: the target is gone, the previous output
        // sits under .run.old-PID of a dead process, and a staging folder is orphaned.
        let dead = 4_000_000_000u32;
        let old = tmp.path().join(format!(".run.old-{dead}"));
        std::fs::rename(&out, &old).unwrap();
        let orphan = tmp.path().join(format!(".run.partial-{dead}"));
        std::fs::create_dir(&orphan).unwrap();
        mark(&orphan).unwrap();
        let s = StagedDir::new(&out, false).unwrap();
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), b"1");
        assert!(!orphan.exists() && !old.exists());
        drop(s);
    }
}
