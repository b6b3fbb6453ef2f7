//! Writing results without destroying anything.
//!
//! * Files are written to a temporary name beside the target and renamed into place, so a
//!   reader never sees half a file. A report (several files) is rendered into a staging
//!   folder first and moved into place only once every file is written ([`publish`]).
//! * A run's folder is staged beside its target and swapped in whole at the end.
//! * sphbench replaces or writes into only folders it made itself: each one holds the marker
//!   file [`MARKER`], which says whether it holds one run (which a later run may replace)
//!   or a study (a store of results, which only a study writes into, never `run`). Any
//!   other existing path is refused unless `--force` is given, and a path that is not a
//!   folder (a regular file, a device, a symlink) is refused even then.
//! * `--force` acts once: it lets a study write into a foreign folder without marking it,
//!   and lets a run replace a foreign folder by its own output. It never leaves a marker in
//!   a folder sphbench did not create, so a later command without `--force` is refused there
//!   again.
//! * Output paths with control characters (a newline, an escape) are refused: they end up
//!   in scripts, logs and tables.
//! * The checks run before any work starts, so a bad `--out` costs nothing.
//! * A kill can leave `.NAME.partial-PID` (staging) and `.NAME.old-PID` (the previous output,
//!   between the two renames of a swap) beside a target. The next start removes the staging
//!   folders of dead processes and puts an orphaned previous output back if the target is
//!   missing. Only marked folders are ever removed.
//!
//! Length: about 480 lines of code and the tests of every refusal, kept beside the rules
//! they check.

use std::io::Read;
use std::path::{Path, PathBuf};

/// The file that marks a folder as written by sphbench.
pub const MARKER: &str = ".sphbench-output";

/// What a marked folder holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    /// One run's output (`run`, `reference`): a later run may replace it whole.
    Run,
    /// A study's folder (reports and a result store): studies write into it; `run` never
    /// replaces it.
    Study,
}

impl Owner {
    fn text(self) -> &'static str {
        match self {
            Owner::Run => "This folder was written by sphbench (run output), which may replace it. Remove this file to protect it.\n",
            Owner::Study => "This folder was written by sphbench (study folder): studies write into it, and no run replaces it. Remove this file to protect it.\n",
        }
    }
}

pub use crate::error::OutputError;

/// Refuses a path with a control character anywhere in it.
pub fn check_path_text(path: &Path) -> Result<(), OutputError> {
    if path.to_string_lossy().chars().any(char::is_control) {
        return Err(OutputError::ControlCharacter {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// A name made safe for a file name: letters, digits and `. _ - + =` kept, anything else
/// (a path separator, a space, a quote) replaced by `_`, and no `..`.
pub fn sanitized(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-+=".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let s = s.replace("..", "__");
    let s = s.trim_start_matches('.').to_string();
    if s.is_empty() {
        "unnamed".into()
    } else {
        s.chars().take(200).collect()
    }
}

/// Reads a text file that came from outside (a record, a cache, a variant file): a regular
/// file (a FIFO or a device would block or never end), at most `limit` bytes, UTF-8.
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    let meta = std::fs::metadata(path)?;
    let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidData, m);
    if !meta.is_file() {
        return Err(invalid("not a regular file".into()));
    }
    if meta.len() > limit {
        return Err(invalid(format!(
            "{} bytes, above the limit of {limit} for this kind of file",
            meta.len()
        )));
    }
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(invalid(format!("above the limit of {limit} bytes")));
    }
    Ok(text)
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

/// What the marked folder `dir` holds, if it carries the marker. A marker of an older
/// version (no kind in its text) holds a study when the folder has a result store.
pub fn owner(dir: &Path) -> Option<Owner> {
    let marker = dir.join(MARKER);
    if !std::fs::symlink_metadata(&marker).is_ok_and(|m| m.is_file()) {
        return None;
    }
    let text = read_text(&marker, 4096).unwrap_or_default();
    Some(if text.contains("(study folder)") {
        Owner::Study
    } else if text.contains("(run output)") {
        Owner::Run
    } else if dir.join("store").is_dir() {
        Owner::Study
    } else {
        Owner::Run
    })
}

fn mark(dir: &Path, owner: Owner) -> std::io::Result<()> {
    write_atomic(&dir.join(MARKER), owner.text().as_bytes())
}

/// The parent folder of `target` (`.` for a bare name) and its final component.
fn split(target: &Path) -> Result<(PathBuf, String), OutputError> {
    check_path_text(target)?;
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

/// Checks that a run may replace `target`: missing, or one run's output, or anything but a
/// study with `force`.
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
    match owner(target) {
        Some(Owner::Run) => Ok(()),
        Some(Owner::Study) => Err(OutputError::HoldsStudy {
            path: target.to_path_buf(),
        }),
        None if force => Ok(()),
        None => Err(OutputError::NotOurs {
            path: target.to_path_buf(),
        }),
    }
}

/// Creates `dir` and its missing parents. A part of the path that exists as a file is named
/// as such, not reported as the operating system's "File exists".
fn create_dirs(dir: &Path) -> Result<(), OutputError> {
    if let Some(file) = dir
        .ancestors()
        .find(|a| std::fs::symlink_metadata(a).is_ok_and(|m| !m.is_dir() && !a.is_dir()))
    {
        return Err(OutputError::NotAFolder {
            path: file.to_path_buf(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Unwritable {
        path: dir.to_path_buf(),
        source,
    })
}

/// Makes `dir` a folder a study may write files into: created and marked if missing; an
/// existing one must be a marked study folder, or `force` lets the study write into it
/// this once, without marking it (a run's output folder becomes a study folder).
pub fn claim_dir(dir: &Path, force: bool) -> Result<(), OutputError> {
    check_path_text(dir)?;
    let unwritable = |source| OutputError::Unwritable {
        path: dir.to_path_buf(),
        source,
    };
    match std::fs::symlink_metadata(dir) {
        Err(_) => {
            create_dirs(dir)?;
            mark(dir, Owner::Study).map_err(unwritable)
        }
        Ok(m) if !m.is_dir() => Err(OutputError::NotAFolder {
            path: dir.to_path_buf(),
        }),
        Ok(_) => match owner(dir) {
            Some(Owner::Study) => {
                clean_partial_files(dir);
                Ok(())
            }
            Some(Owner::Run) if force => mark(dir, Owner::Study).map_err(unwritable),
            Some(Owner::Run) => Err(OutputError::HoldsRun {
                path: dir.to_path_buf(),
            }),
            None if force => Ok(()),
            None => Err(OutputError::NotOurs {
                path: dir.to_path_buf(),
            }),
        },
    }
}

/// Renders several files into `dir` as one unit: `render` writes them into a staging
/// folder inside `dir`, and only when it succeeds are they renamed into place. A failure
/// leaves `dir` as it was.
pub fn publish(
    dir: &Path,
    render: impl FnOnce(&Path) -> crate::Result<()>,
) -> crate::Result<Vec<PathBuf>> {
    let stage = dir.join(format!(".report.partial-{}", std::process::id()));
    if stage.exists() {
        std::fs::remove_dir_all(&stage)?;
    }
    std::fs::create_dir_all(&stage)?;
    let moved = render(&stage).and_then(|()| {
        let mut moved = Vec::new();
        let mut files: Vec<PathBuf> = std::fs::read_dir(&stage)?
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        for f in files {
            let to = dir.join(f.file_name().unwrap_or_default());
            std::fs::rename(&f, &to)?;
            moved.push(to);
        }
        Ok(moved)
    });
    let _ = std::fs::remove_dir_all(&stage);
    moved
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
        if !path.is_dir() || owner(&path).is_none() {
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

/// Removes `.X.partial-PID` files and report staging folders of dead processes inside one
/// of our folders.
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
        let Ok(meta) = std::fs::symlink_metadata(entry.path()) else {
            continue;
        };
        if !(file.starts_with('.') && dead) {
            continue;
        }
        if meta.is_file() {
            let _ = std::fs::remove_file(entry.path());
        } else if meta.is_dir() && file.starts_with(".report.partial-") {
            let _ = std::fs::remove_dir_all(entry.path());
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
        create_dirs(&parent)?;
        clean_orphans(&parent, &name, target);
        check_replaceable(target, force)?;
        let staging = sibling(target, "partial");
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(unwritable)?;
        }
        std::fs::create_dir(&staging).map_err(unwritable)?;
        mark(&staging, Owner::Run).map_err(unwritable)?;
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

    /// The refusal of a folder without the marker names the marker file itself.
    #[test]
    fn not_ours_names_the_marker() {
        let e = OutputError::NotOurs { path: "x".into() };
        assert!(e.to_string().contains(&format!("no {MARKER})")), "{e}");
    }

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

    /// `--force` lets a study write into a foreign folder once, without marking it; a run
    /// replaces only a run's output (a study folder never, `--force` or not); a control
    /// character in a path is refused; a report is published whole or not at all.
    #[test]
    fn force_acts_once_and_runs_never_replace_studies() {
        let tmp = tempfile::tempdir().unwrap();
        let user = tmp.path().join("user");
        std::fs::create_dir(&user).unwrap();
        std::fs::write(user.join("thesis.tex"), "precious").unwrap();
        assert!(matches!(
            claim_dir(&user, false),
            Err(OutputError::NotOurs { .. })
        ));
        claim_dir(&user, true).unwrap();
        assert_eq!(owner(&user), None, "--force marked a user's folder");
        assert!(matches!(
            check_replaceable(&user, false),
            Err(OutputError::NotOurs { .. })
        ));
        let study = tmp.path().join("study");
        claim_dir(&study, false).unwrap();
        assert_eq!(owner(&study), Some(Owner::Study));
        for force in [false, true] {
            assert!(matches!(
                check_replaceable(&study, force),
                Err(OutputError::HoldsStudy { .. })
            ));
        }
        let run = tmp.path().join("run");
        StagedDir::new(&run, false).unwrap().commit().unwrap();
        assert_eq!(owner(&run), Some(Owner::Run));
        assert!(matches!(
            claim_dir(&run, false),
            Err(OutputError::HoldsRun { .. })
        ));
        // A marker of an earlier version: a study when there is a store.
        let legacy = tmp.path().join("legacy");
        std::fs::create_dir_all(legacy.join("store")).unwrap();
        std::fs::write(legacy.join(MARKER), "").unwrap();
        assert_eq!(owner(&legacy), Some(Owner::Study));
        for bad in ["a\nb", "tab\there", "esc\u{1b}[31m"] {
            let p = tmp.path().join(bad);
            assert!(matches!(
                claim_dir(&p, true),
                Err(OutputError::ControlCharacter { .. })
            ));
            assert!(matches!(
                StagedDir::new(&p, true),
                Err(OutputError::ControlCharacter { .. })
            ));
            assert!(!p.exists());
        }
        std::fs::write(study.join("report.md"), "old").unwrap();
        let failed = publish(&study, |stage| {
            std::fs::write(stage.join("report.md"), "new")?;
            Err(crate::Error::Io(std::io::Error::other("render failed")))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(study.join("report.md")).unwrap(), b"old");
        publish(&study, |stage| {
            Ok(std::fs::write(stage.join("report.md"), "new")?)
        })
        .unwrap();
        assert_eq!(std::fs::read(study.join("report.md")).unwrap(), b"new");
        let left: Vec<_> = std::fs::read_dir(&study)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert!(
            left.iter()
                .all(|n| !n.to_string_lossy().contains("partial")),
            "{left:?}"
        );
        let s = sanitized("recommended+description=/../../x y");
        assert!(
            s.starts_with("recommended+description=") && s.ends_with("x_y"),
            "{s}"
        );
        assert!(
            !s.contains('/') && !s.contains("..") && !s.contains(' '),
            "{s}"
        );
        assert_eq!(sanitized("../.."), "_____");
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
        mark(&orphan, Owner::Run).unwrap();
        let s = StagedDir::new(&out, false).unwrap();
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), b"1");
        assert!(!orphan.exists() && !old.exists());
        drop(s);
    }
}
