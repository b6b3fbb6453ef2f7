//! The result store: one JSON record per finished run (whatever its status), written by
//! temp file + rename the moment the run ends, so a kill at any instant leaves either the
//! whole record or none. A directory of small files rather than an embedded database: it
//! needs no dependency, two machines' stores merge by copying files, and a record can be
//! read with any tool. The file name is the key: a hash of everything that decides the
//! result (resolved variant, problem, nx, options, code revision).
//!
//! Length: about 400 lines of code; the rest are the tests of every way a stored file can
//! be wrong (each one a record that must not count as a result).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::matrix::Planned;
pub use super::revision::{fnv1a, revision};
use crate::error::Result;
use crate::run::RunResult;
use crate::variant::Variant;

/// An earlier revision whose records stand for a later one's ([`Store::equivalent`]), except
/// for the runs of one component or problem, the one the change between them touched
/// (`except`, as `kernel=gaussian` or `scene=taylor-green`).
#[derive(Clone, Debug, PartialEq)]
pub struct Earlier {
    pub revision: String,
    pub except: Option<String>,
}

impl Earlier {
    /// Whether the equivalence leaves out the runs of `v` on `scene`: those of the excepted
    /// component or scene, and every run if the exception names neither.
    pub fn excludes(&self, scene: &str, v: &Variant) -> bool {
        use crate::registry::Family;
        let Some(except) = &self.except else {
            return false;
        };
        let named = except.split_once('=').and_then(|(family, name)| {
            if family == "scene" {
                return Some(scene == name);
            }
            let f = Family::ALL.into_iter().find(|f| f.key() == family)?;
            Some(v.component(f) == name)
        });
        named.unwrap_or(true)
    }
}

/// One stored run: what was planned, what the variant resolved to, and the result's
/// numbers (the table columns). A field this version does not know makes a file not a
/// record of this version.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Record {
    pub key: String,
    pub revision: String,
    pub scene: String,
    pub spec: String,
    /// The variant's canonical name (overrides in key-table order).
    pub variant: String,
    pub nx: usize,
    pub base: String,
    pub family: String,
    pub member: String,
    pub kernel: String,
    pub density: String,
    pub viscosity: String,
    pub wall: String,
    pub eos: String,
    pub integrator: String,
    /// NaN when the variant leaves h/Δx to the run and the run never started.
    #[serde(deserialize_with = "nan_if_null")]
    pub h_over_dx: f64,
    #[serde(deserialize_with = "present")]
    pub dt: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub t_end: Option<f64>,
    pub status: String,
    pub reason: String,
    /// The soft failure that counts (the first after the wall ramp) and when it fired, in
    /// the time unit.
    #[serde(deserialize_with = "present")]
    pub soft_failure: Option<String>,
    #[serde(deserialize_with = "present")]
    pub soft_failure_time: Option<f64>,
    /// The drifting quantities of a steady-looking run, with their rates.
    #[serde(deserialize_with = "present")]
    pub drift: Option<String>,
    /// Finished as intended, not drifting, no soft failure after the ramp.
    pub clean: bool,
    /// max |ρ/ρ₀ − 1| over the scored span.
    #[serde(deserialize_with = "present")]
    pub density_dev: Option<f64>,
    /// The cost: fluid particles, the threads the run had, particle-steps over every level
    /// of a grid sequence, and the wall time of its lower levels (part of `wall_seconds`).
    pub particles: usize,
    pub threads: usize,
    pub particle_steps: f64,
    pub climbed_seconds: f64,
    /// How it started: `rest`, or the coarser levels it climbed (`40>80`).
    pub start: String,
    pub steps: u64,
    #[serde(deserialize_with = "nan_if_null")]
    pub wall_seconds: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub simulated_time: f64,
    #[serde(deserialize_with = "present")]
    pub field_rms: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub u_rms: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub v_rms: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub u_rms_ghia: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub v_rms_ghia: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub u_sem: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub v_sem: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub steady_resolution: Option<f64>,
    /// The last scored time of a transient problem: L2, L∞ and the decay-rate error.
    #[serde(deserialize_with = "present")]
    pub l2: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub linf: Option<f64>,
    #[serde(deserialize_with = "present")]
    pub decay_rate_error: Option<f64>,
    /// The field norms over every fluid particle at the last scored time (`score::Errors`).
    /// A record written before they existed has none: [`Record::field_l2`] reads its
    /// `field_rms` or `l2`, which are the same norm.
    #[serde(default)]
    pub field_l2: Option<f64>,
    #[serde(default)]
    pub field_linf: Option<f64>,
}

/// An optional field that must be present (as null when empty): a record missing a field
/// is not a record of this version, not one with that field empty.
fn present<'de, D, T>(d: D) -> std::result::Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    <Option<T> as serde::Deserialize>::deserialize(d)
}

/// JSON has no NaN: serde_json writes it as null, which reads back as NaN here, so a record
/// with an undefined number is still a record and not a missing run rerun forever.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl Record {
    /// The record of a finished run.
    pub fn of(
        p: &Planned,
        key: &str,
        revision: &str,
        v: &crate::variant::Variant,
        r: &RunResult,
    ) -> Self {
        use crate::registry::Family;
        let last = r.checkpoints.last();
        Record {
            key: key.into(),
            revision: revision.into(),
            scene: p.scene.into(),
            spec: p.spec.clone(),
            variant: v.name.clone(),
            nx: p.nx,
            base: p.base.clone(),
            family: p.family.clone(),
            member: p.member.clone(),
            kernel: v.component(Family::Kernel).into(),
            density: v.component(Family::Density).into(),
            viscosity: v.component(Family::Viscosity).into(),
            wall: v.component(Family::Wall).into(),
            eos: v.component(Family::Eos).into(),
            integrator: v.component(Family::Integrator).into(),
            h_over_dx: r.h_over_dx,
            dt: p.dt,
            t_end: p.t_end,
            status: r.status.label().into(),
            reason: r.reason.clone(),
            soft_failure: r.soft_failure.map(|s| s.kind.name().to_string()),
            soft_failure_time: r.soft_failure.map(|s| s.time),
            drift: (r.status == crate::run::Status::Drifting).then(|| r.reason.clone()),
            clean: r.clean,
            density_dev: r.scored_density_dev,
            particles: r.n_fluid,
            threads: rayon::current_num_threads(),
            particle_steps: r.n_fluid as f64 * r.steps as f64
                + r.sequence
                    .iter()
                    .map(|l| (l.nx * l.nx) as f64 * l.steps as f64)
                    .sum::<f64>(),
            climbed_seconds: r.sequence.iter().map(|l| l.wall_seconds).sum(),
            start: match r.sequence.as_slice() {
                [] => "rest".into(),
                levels => levels
                    .iter()
                    .map(|l| l.nx.to_string())
                    .chain([r.nx.to_string()])
                    .collect::<Vec<_>>()
                    .join(">"),
            },
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            simulated_time: r.simulated_time_scaled,
            field_rms: r.errors.field_rms,
            u_rms: r.errors.u_rms,
            v_rms: r.errors.v_rms,
            u_rms_ghia: r.errors.u_rms_ghia,
            v_rms_ghia: r.errors.v_rms_ghia,
            u_sem: r.errors.u_sem,
            v_sem: r.errors.v_sem,
            steady_resolution: r.steady_resolution,
            l2: last.map(|c| c.l2),
            linf: last.map(|c| c.linf),
            decay_rate_error: last.and_then(|c| c.decay_rate_error),
            field_l2: r.errors.field_l2,
            field_linf: r.errors.field_linf,
        }
    }

    /// The record of a run the harness refused before it started (its step cap, say).
    pub fn refused(
        p: &Planned,
        key: &str,
        revision: &str,
        v: &crate::variant::Variant,
        why: &str,
    ) -> Self {
        let mut r = Record::of(p, key, revision, v, &RunResult::default());
        r.status = "failed".into();
        r.reason = format!("refused: {why}");
        r.h_over_dx = v.h_over_dx.unwrap_or(f64::NAN);
        r
    }

    /// Whether the run is ranked: steady and clean (a completed transient run is clean but
    /// has no steady rank).
    pub fn ranked(&self) -> bool {
        self.status == "steady" && self.clean
    }

    /// The figure of merit: where the problem has an exact solution, the field L2 error over
    /// every fluid particle at its last scored time; otherwise (the cavities) the mean of the
    /// centreline RMS errors against the FD reference.
    pub fn error(&self) -> Option<f64> {
        match (self.field_l2(), self.u_rms, self.v_rms) {
            (Some(l2), _, _) => Some(l2),
            (None, Some(u), Some(v)) => Some(0.5 * (u + v)),
            _ => None,
        }
    }

    /// The paper's figure of merit: the particle L2 error at the last scored time of a
    /// problem scored in time, otherwise the mean of the centreline RMS errors (the paper
    /// compares centrelines; so do its report's tables).
    pub fn centreline_error(&self) -> Option<f64> {
        match (self.l2, self.u_rms, self.v_rms) {
            (Some(l2), _, _) => Some(l2),
            (None, Some(u), Some(v)) => Some(0.5 * (u + v)),
            _ => None,
        }
    }

    /// The field L2 error against the exact solution; from `field_rms` (steady) or `l2` (the
    /// last checkpoint) on a record older than the field norms.
    pub fn field_l2(&self) -> Option<f64> {
        self.field_l2.or(self.field_rms).or(self.l2)
    }

    /// The field L∞ error; from `linf` on an older record of a problem scored in time.
    pub fn field_linf(&self) -> Option<f64> {
        self.field_linf.or(self.linf)
    }
}

/// What a store holds: a record that carries its own key and checks itself when read.
pub trait Stored: Serialize + serde::de::DeserializeOwned {
    /// The largest file read as one record.
    const LIMIT: u64;
    /// Written indented (a record a person reads) or compact (bulk samples).
    const PRETTY: bool = true;
    fn key(&self) -> &str;
    /// Checks a record read from disk; one that fails is not a result.
    fn validate(&self) -> std::result::Result<(), String>;
    /// Whether two records hold the same result (wall times aside).
    fn same_result(&self, other: &Self) -> bool;
}

impl Stored for Record {
    /// A real record is about 2 KB.
    const LIMIT: u64 = 64 * 1024;
    fn key(&self) -> &str {
        &self.key
    }
    fn validate(&self) -> std::result::Result<(), String> {
        Record::validate(self)
    }
    fn same_result(&self, other: &Self) -> bool {
        Record::same_result(self, other)
    }
}

/// Whether `key` is a store key: 16 lowercase hexadecimal digits (an FNV-1a hash). Only such
/// a key becomes a file name, so no record can name a path.
pub fn valid_key(key: &str) -> bool {
    key.len() == 16
        && key
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// Every status a record may carry.
pub const STATUSES: &[&str] = &[
    "steady",
    "drifting",
    "not-steady",
    "completed",
    "degenerate",
    "failed",
];

impl Record {
    /// Whether two records hold the same result: every field but the wall time (the same
    /// run on another machine), NaN equal to NaN.
    pub fn same_result(&self, other: &Record) -> bool {
        let bare = |r: &Record| {
            serde_json::to_value(Record {
                wall_seconds: 0.0,
                ..r.clone()
            })
            .ok()
        };
        bare(self) == bare(other)
    }

    /// Checks a record read from disk against the schema: a valid key, a known problem,
    /// status, soft failure and components, resolutions and numbers in their ranges (an
    /// error is never negative). A record that fails is not a result.
    pub fn validate(&self) -> std::result::Result<(), String> {
        use crate::registry::Family;
        let text_ok = |name: &str, s: &str, max: usize| {
            if s.len() > max || s.chars().any(char::is_control) {
                Err(format!(
                    "{name} is not plain text of at most {max} characters"
                ))
            } else {
                Ok(())
            }
        };
        if !valid_key(&self.key) {
            return Err(format!("key {:?} is not a store key", self.key));
        }
        text_ok("revision", &self.revision, 64)?;
        for (n, s) in [
            ("spec", &self.spec),
            ("variant", &self.variant),
            ("base", &self.base),
            ("family", &self.family),
            ("member", &self.member),
            ("reason", &self.reason),
        ] {
            text_ok(n, s, 2000)?;
        }
        if crate::problem::lookup(&self.scene).is_err() {
            return Err(format!("unknown scene {:?}", self.scene));
        }
        if !(crate::problem::MIN_NX..=crate::problem::MAX_NX).contains(&self.nx) {
            return Err(format!("nx = {} out of range", self.nx));
        }
        for (family, name) in [
            (Family::Kernel, &self.kernel),
            (Family::Density, &self.density),
            (Family::Viscosity, &self.viscosity),
            (Family::Wall, &self.wall),
            (Family::Eos, &self.eos),
            (Family::Integrator, &self.integrator),
        ] {
            if crate::registry::lookup(family, name).is_err() {
                return Err(format!("unknown {} {name:?}", family.key()));
            }
        }
        if !STATUSES.contains(&self.status.as_str()) {
            return Err(format!("unknown status {:?}", self.status));
        }
        if let Some(s) = &self.soft_failure {
            if crate::error::SoftKind::from_name(s).is_none() {
                return Err(format!("unknown soft failure {s:?}"));
            }
        }
        if !(self.h_over_dx.is_nan() || (0.8..=3.0).contains(&self.h_over_dx)) {
            return Err(format!("h_over_dx = {} out of range", self.h_over_dx));
        }
        let nonneg = |name: &str, x: f64| {
            if x.is_nan() || (x.is_finite() && x >= 0.0) {
                Ok(())
            } else {
                Err(format!("{name} = {x} (must be finite and not negative)"))
            }
        };
        nonneg("wall_seconds", self.wall_seconds)?;
        nonneg("simulated_time", self.simulated_time)?;
        for (name, x) in [("dt", self.dt), ("t_end", self.t_end)] {
            if x.is_some_and(|x| !(x.is_finite() && x > 0.0)) {
                return Err(format!("{name} must be finite and positive"));
            }
        }
        for (name, x) in [
            ("field_rms", self.field_rms),
            ("u_rms", self.u_rms),
            ("v_rms", self.v_rms),
            ("u_rms_ghia", self.u_rms_ghia),
            ("v_rms_ghia", self.v_rms_ghia),
            ("u_sem", self.u_sem),
            ("v_sem", self.v_sem),
            ("steady_resolution", self.steady_resolution),
            ("l2", self.l2),
            ("linf", self.linf),
            ("field_l2", self.field_l2),
            ("field_linf", self.field_linf),
        ] {
            if let Some(x) = x {
                if !(x.is_finite() && x >= 0.0) {
                    return Err(format!(
                        "{name} = {x} (an error is finite and not negative)"
                    ));
                }
            }
        }
        for (name, x) in [
            ("soft_failure_time", self.soft_failure_time),
            ("density_dev", self.density_dev),
        ] {
            if x.is_some_and(|x| !(x.is_finite() && x >= 0.0)) {
                return Err(format!("{name} must be finite and not negative"));
            }
        }
        text_ok("start", &self.start, 200)?;
        for (name, x) in [
            ("particle_steps", self.particle_steps),
            ("climbed_seconds", self.climbed_seconds),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("{name} = {x} (must be finite and not negative)"));
            }
        }
        if self.threads > crate::run::MAX_THREADS || self.particles > 1 << 22 {
            return Err("threads or particles out of range".into());
        }
        if self.clean && !matches!(self.status.as_str(), "steady" | "completed") {
            return Err(format!("a {} run cannot be clean", self.status));
        }
        if self.clean && self.soft_failure.is_some() {
            return Err("a run with a soft failure cannot be clean".into());
        }
        if self
            .drift
            .as_ref()
            .is_some_and(|d| d.len() > 2000 || d.chars().any(char::is_control))
        {
            return Err("drift is not plain text".into());
        }
        if self.decay_rate_error.is_some_and(|x| !x.is_finite()) {
            return Err("decay_rate_error is not finite".into());
        }
        Ok(())
    }
}

#[cfg(test)]
impl Record {
    /// A steady, clean cavity-re100 record at nx = 20 with 2 % errors, for tests to vary.
    pub fn example() -> Record {
        Record {
            key: "k".into(),
            revision: "r".into(),
            scene: "cavity-re100".into(),
            spec: "s".into(),
            variant: "v".into(),
            nx: 20,
            base: "b".into(),
            family: "f".into(),
            member: "m".into(),
            kernel: "quintic".into(),
            density: "d".into(),
            viscosity: "v".into(),
            wall: "w".into(),
            eos: "e".into(),
            integrator: "i".into(),
            h_over_dx: 1.0,
            dt: None,
            t_end: None,
            status: "steady".into(),
            reason: String::new(),
            soft_failure: None,
            soft_failure_time: None,
            drift: None,
            clean: true,
            density_dev: None,
            particles: 400,
            threads: 1,
            particle_steps: 400.0,
            climbed_seconds: 0.0,
            start: "rest".into(),
            steps: 1,
            wall_seconds: 1.0,
            simulated_time: 1.0,
            field_rms: None,
            u_rms: Some(0.02),
            v_rms: Some(0.02),
            u_rms_ghia: None,
            v_rms_ghia: None,
            u_sem: None,
            v_sem: None,
            steady_resolution: None,
            l2: None,
            linf: None,
            decay_rate_error: None,
            field_l2: None,
            field_linf: None,
        }
    }
}

/// The key of a planned run: everything that decides its numbers.
pub fn key(p: &Planned, v: &crate::variant::Variant, revision: &str) -> String {
    fnv1a(&format!(
        "{revision}|{}|{}|{:?}|{:?}|{}{}",
        p.scene,
        p.nx,
        p.dt,
        p.t_end,
        settings(v),
        p.start.key()
    ))
}

/// A variant's resolved settings, the part of a key that says what ran (not its name: a
/// name may come to mean other settings, and two names the same ones).
pub fn settings(v: &crate::variant::Variant) -> String {
    let s: Vec<String> = v.settings.iter().map(|(k, x)| format!("{k}={x}")).collect();
    s.join(";")
}

/// Why a key has no usable record.
#[derive(Clone, Debug, PartialEq)]
pub enum Unusable {
    Missing,
    /// A file is there but is not a valid record of that key.
    Rejected(String),
}

/// A store folder of `R`s.
pub struct Store<R = Record> {
    pub dir: PathBuf,
    held: std::marker::PhantomData<fn() -> R>,
}

impl<R: Stored> Store<R> {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            held: std::marker::PhantomData,
        }
    }

    fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{key}.json"))
    }

    /// The record stored under `key`, or why there is none that counts.
    pub fn read(&self, key: &str) -> std::result::Result<R, Unusable> {
        if !valid_key(key) {
            return Err(Unusable::Rejected(format!("{key:?} is not a store key")));
        }
        let path = self.path(key);
        let text = match crate::output::read_text(&path, R::LIMIT) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Unusable::Missing),
            Err(e) => return Err(Unusable::Rejected(e.to_string())),
        };
        let r: R = serde_json::from_str(&text)
            .map_err(|e| Unusable::Rejected(format!("not a record of this version: {e}")))?;
        r.validate().map_err(Unusable::Rejected)?;
        if r.key() != key {
            return Err(Unusable::Rejected(format!(
                "it holds the record of key {}",
                r.key()
            )));
        }
        Ok(r)
    }

    /// The record of a key, if stored and valid. A file that does not parse or fails
    /// [`Stored::validate`] is not a result and reads as missing (its run is done again).
    pub fn get(&self, key: &str) -> Option<R> {
        self.read(key).ok()
    }

    /// Writes a record atomically, under its (validated) key.
    pub fn put(&self, r: &R) -> Result<()> {
        let fail = |message: String| crate::error::Error::Store {
            path: self.dir.clone(),
            message,
        };
        r.validate()
            .map_err(|m| fail(format!("refusing to store an invalid record: {m}")))?;
        self.check_folder().map_err(fail)?;
        let text = if R::PRETTY {
            serde_json::to_string_pretty(r)
        } else {
            serde_json::to_string(r)
        }
        .map_err(|e| fail(e.to_string()))?;
        crate::output::write_atomic(&self.path(r.key()), text.as_bytes())
            .map_err(|e| fail(e.to_string()))
    }

    /// A store folder is a real folder (a symlink would send the records elsewhere), or
    /// does not exist yet.
    pub fn check_folder(&self) -> std::result::Result<(), String> {
        match std::fs::symlink_metadata(&self.dir) {
            Ok(m) if !m.is_dir() => Err("is not a folder (a symlink or a file)".into()),
            _ => Ok(()),
        }
    }

    /// Removes the temporary files of writers that no longer run (a killed study leaves at
    /// most one per job: `.KEY.json.partial-PID`). They were never read as results.
    pub fn sweep(&self) {
        for e in std::fs::read_dir(&self.dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let Some((_, pid)) = name.rsplit_once(".partial-") else {
                continue;
            };
            let alive = pid
                .parse::<u32>()
                .is_ok_and(|p| Path::new(&format!("/proc/{p}")).exists());
            if name.starts_with('.') && !alive {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }

    /// The earlier revisions whose records stand for `revision`'s, nearest first (a
    /// revision may have been shown equal to several: each is followed), from
    /// `equivalent.csv` (`revision,same_numbers_as,except,evidence` per line, written by
    /// `scripts/store_equivalence.py` only when every record it reran came out equal). A
    /// record keeps the revision it was computed at, so a report shows where it came from.
    pub fn equivalent(&self, revision: &str) -> Vec<Earlier> {
        let text =
            crate::output::read_text(&self.dir.join("equivalent.csv"), 1 << 20).unwrap_or_default();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let except = header.iter().position(|c| c.trim() == "except");
        let links: Vec<(&str, Earlier)> = lines
            .filter_map(|l| {
                let f: Vec<&str> = l.split(',').map(str::trim).collect();
                let except = except.and_then(|i| f.get(i)).filter(|e| !e.is_empty());
                Some((
                    *f.first()?,
                    Earlier {
                        revision: f.get(1)?.to_string(),
                        except: except.map(|e| e.to_string()),
                    },
                ))
            })
            .collect();
        let mut out: Vec<Earlier> = Vec::new();
        let mut next = 0;
        let mut at = revision.to_string();
        loop {
            for (_, e) in links.iter().filter(|(new, _)| *new == at) {
                if e.revision != revision && !out.iter().any(|o| o.revision == e.revision) {
                    out.push(e.clone());
                }
            }
            match out.get(next) {
                Some(e) => (at, next) = (e.revision.clone(), next + 1),
                None => break,
            }
        }
        out
    }

    /// Every valid record in the folder (for `merge`), sorted by key, and the files that
    /// are not, each with the reason.
    pub fn all(&self) -> (Vec<R>, Vec<(PathBuf, String)>) {
        let (mut out, mut bad) = (Vec::new(), Vec::new());
        if self.check_folder().is_err() {
            bad.push((self.dir.clone(), "is not a folder".into()));
            return (out, bad);
        }
        for e in std::fs::read_dir(&self.dir).into_iter().flatten().flatten() {
            let path = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            let Some(stem) = name.strip_suffix(".json") else {
                continue;
            };
            if stem.starts_with('.') {
                continue;
            }
            match self.read(stem) {
                Ok(r) => out.push(r),
                Err(Unusable::Missing) => {}
                Err(Unusable::Rejected(why)) => bad.push((path, why)),
            }
        }
        out.sort_by(|a: &R, b| a.key().cmp(b.key()));
        bad.sort();
        (out, bad)
    }
}

/// The store folder of a study output folder.
pub fn in_folder(out: &Path) -> Store {
    Store::new(out.join("store"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(key: &str, status: &str) -> Record {
        let p = Planned {
            scene: "stokes-mms",
            spec: "recommended".into(),
            nx: 12,
            base: "recommended".into(),
            family: "base".into(),
            member: "base".into(),
            dt: None,
            t_end: None,
            start: Default::default(),
        };
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let v = crate::variant::load("recommended").unwrap();
        let mut r = Record::refused(&p, key, "rev", &v, "test");
        r.status = status.into();
        r
    }

    const K1: &str = "0123456789abcdef";

    /// A stored record reads back equal; a half-written or foreign file reads as missing.
    #[test]
    fn sweep_removes_only_dead_writers_temporaries() {
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::<Record>::new(tmp.path());
        st.put(&record(K1, "steady")).unwrap();
        let dead = tmp.path().join(".k2.json.partial-4294967295");
        let live = tmp
            .path()
            .join(format!(".k3.json.partial-{}", std::process::id()));
        std::fs::write(&dead, "{").unwrap();
        std::fs::write(&live, "{").unwrap();
        st.sweep();
        assert!(!dead.exists() && live.exists());
        assert_eq!(st.all().0.len(), 1, "a temporary is never a record");
    }

    /// A record with a negative error or an unknown status, one copied under another key's
    /// file name, and one whose key names a path are rejected on reading, each with a
    /// reason; none can be written.
    #[test]
    fn store_records_are_validated() {
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::<Record>::new(tmp.path());
        let good = record(K1, "steady");
        st.put(&good).unwrap();
        let write = |name: &str, r: &Record| {
            std::fs::write(
                st.dir.join(format!("{name}.json")),
                serde_json::to_string(r).unwrap(),
            )
            .unwrap()
        };
        let cases: Vec<(&str, Record, &str)> = vec![
            (
                "1111111111111111",
                Record {
                    key: "1111111111111111".into(),
                    l2: Some(-0.5),
                    ..good.clone()
                },
                "l2",
            ),
            (
                "2222222222222222",
                Record {
                    key: "2222222222222222".into(),
                    status: "wonderful".into(),
                    ..good.clone()
                },
                "status",
            ),
            ("3333333333333333", good.clone(), "holds the record of key"),
            (
                "4444444444444444",
                Record {
                    key: "../../data".into(),
                    ..good.clone()
                },
                "not a store key",
            ),
            (
                "5555555555555555",
                Record {
                    key: "5555555555555555".into(),
                    scene: "bogus".into(),
                    ..good.clone()
                },
                "scene",
            ),
            (
                "6666666666666666",
                Record {
                    key: "6666666666666666".into(),
                    u_rms: Some(-1e-3),
                    ..good.clone()
                },
                "u_rms",
            ),
        ];
        for (name, r, why) in &cases {
            write(name, r);
            match st.read(name) {
                Err(Unusable::Rejected(m)) => assert!(m.contains(why), "{name}: {m}"),
                other => panic!("{name}: {other:?}"),
            }
            assert!(st.get(name).is_none());
        }
        assert_eq!(
            st.read("/etc/passwd"),
            Err(Unusable::Rejected(
                "\"/etc/passwd\" is not a store key".into()
            ))
        );
        let (ok, bad) = st.all();
        assert_eq!((ok.len(), bad.len()), (1, cases.len()));
        for (_, r, _) in &cases[..2] {
            assert!(st.put(r).is_err(), "an invalid record is never stored");
        }
        let escaping = Record {
            key: "../escape".into(),
            ..good.clone()
        };
        assert!(st.put(&escaping).is_err());
        assert!(!tmp.path().parent().unwrap().join("escape.json").exists());
    }

    /// Equivalences chain from the newest revision back, and a cycle ends the chain.
    #[test]
    fn equivalent_revisions_chain_newest_first() {
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::<Record>::new(tmp.path());
        assert!(st.equivalent("c").is_empty(), "no file: no equivalents");
        let csv = "revision,same_numbers_as,except,evidence\nc,b,,12 runs\nb,a,kernel=gaussian,3 runs\na,c,,loop\n";
        std::fs::write(tmp.path().join("equivalent.csv"), csv).unwrap();
        let revisions =
            |r: &str| -> Vec<String> { st.equivalent(r).into_iter().map(|e| e.revision).collect() };
        assert_eq!(revisions("c"), ["b", "a"]);
        assert_eq!(revisions("b"), ["a", "c"]);
        assert!(st.equivalent("z").is_empty());
        assert_eq!(
            st.equivalent("b")[0].except.as_deref(),
            Some("kernel=gaussian")
        );
        assert_eq!(st.equivalent("b")[1].except, None);
        // A revision shown equal to two earlier ones reaches both, and what each reaches.
        let csv =
            "revision,same_numbers_as,except,evidence\nd,b,,5 runs\nd,x,,4 runs\nb,a,,3 runs\n";
        std::fs::write(tmp.path().join("equivalent.csv"), csv).unwrap();
        assert_eq!(revisions("d"), ["b", "x", "a"]);
    }

    /// An exception leaves out the runs of its component or scene only, and one that names
    /// neither leaves out every run.
    #[test]
    fn an_exception_leaves_out_its_component_or_scene() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let load = |s: &str| crate::variant::load(s).unwrap();
        let e = |except: Option<&str>| Earlier {
            revision: "a".into(),
            except: except.map(str::to_string),
        };
        let (plain, gaussian) = (load("recommended"), load("recommended+kernel=gaussian"));
        let tg = "taylor-green";
        assert!(!e(None).excludes(tg, &gaussian));
        assert!(e(Some("kernel=gaussian")).excludes(tg, &gaussian));
        assert!(!e(Some("kernel=gaussian")).excludes(tg, &plain));
        assert!(e(Some("scene=taylor-green")).excludes(tg, &plain));
        assert!(!e(Some("scene=taylor-green")).excludes("taylor-green-aligned", &plain));
        assert!(e(Some("colour=red")).excludes(tg, &plain));
        assert!(e(Some("anything")).excludes(tg, &plain));
    }

    #[test]
    fn records_round_trip_and_junk_is_not_a_result() {
        let tmp = tempfile::tempdir().unwrap();
        let st = Store::<Record>::new(tmp.path().join("store"));
        let r = record(K1, "steady");
        st.put(&r).unwrap();
        assert_eq!(st.get(K1), Some(r));
        let bad = "fedcba9876543210";
        std::fs::write(
            st.dir.join(format!("{bad}.json")),
            "{\"key\": \"bad\", \"scene\"",
        )
        .unwrap();
        assert_eq!(st.get(bad), None);
        assert_eq!(st.all().0.len(), 1);
        assert_eq!(fnv1a("a"), "af63dc4c8601ec8c");
    }

    /// The key changes with the numerics revision and with the resolved variant, not with
    /// the family label.
    #[test]
    fn keys_follow_what_decides_the_numbers() {
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        let v = crate::variant::load("recommended").unwrap();
        let w = crate::variant::load("recommended+cfl=0.2").unwrap();
        let mut p = Planned {
            scene: "stokes-mms",
            spec: "recommended".into(),
            nx: 12,
            base: "b".into(),
            family: "f".into(),
            member: "m".into(),
            dt: None,
            t_end: None,
            start: Default::default(),
        };
        let k = key(&p, &v, "r1");
        assert_ne!(k, key(&p, &v, "r2"));
        assert_ne!(k, key(&p, &w, "r1"));
        p.family = "other".into();
        assert_eq!(k, key(&p, &v, "r1"));
    }
}
