//! Typed errors of the library. The CLI adds context with anyhow.

use std::path::PathBuf;

/// Why a simulation stopped before its end: a hard failure, a state that will not recover
/// (docs/physics.md, "Failure rules", justifies each). The run stops at once and the
/// failure names the step, the time and the particle.
#[derive(Clone, Debug, PartialEq, thiserror::Error, serde::Serialize, serde::Deserialize)]
pub enum Failure {
    #[error("non-finite {quantity} at step {step} (t = {time:.4e} s), particle {particle}")]
    NonFinite {
        step: u64,
        time: f64,
        particle: u32,
        quantity: String,
    },
    #[error(
        "particle {particle} left the domain at step {step} (t = {time:.4e} s): ({x:.4e}, {y:.4e})"
    )]
    LeftDomain {
        step: u64,
        time: f64,
        particle: u32,
        x: f64,
        y: f64,
    },
    /// |ρ/ρ₀ − 1| beyond the variant's bound (1 by default: ρ ≤ 0 or ρ ≥ 2ρ₀, where the
    /// weakly-compressible model has no meaning left).
    #[error(
        "density deviation |rho/rho0 - 1| = {deviation:.3} > {bound} at step {step} (t = {time:.4e} s), particle {particle}"
    )]
    Density {
        step: u64,
        time: f64,
        particle: u32,
        deviation: f64,
        bound: f64,
    },
    /// A particle faster than the sound speed: Ma > 1, outside the weakly-compressible model.
    #[error(
        "speed {speed:.3} U above the sound speed {bound:.3} U (Ma > 1) at step {step} (t = {time:.4e} s), particle {particle}"
    )]
    Velocity {
        step: u64,
        time: f64,
        particle: u32,
        speed: f64,
        bound: f64,
    },
    /// The kinetic energy grew exponentially over several diagnostics samples, far above the
    /// flow's own scale.
    #[error("kinetic energy blow-up at step {step} (t = {time:.4e} s): {ke:.3e} U² per unit mass, growing {rate:.3e} per time unit for {samples} samples")]
    EnergyBlowup {
        step: u64,
        time: f64,
        ke: f64,
        rate: f64,
        samples: usize,
    },
    /// The force limit of the step rule fell far below the acoustic and viscous ones: an
    /// acceleration that large is a blow-up, and stepping on would never end.
    #[error("time step collapsed at step {step} (t = {time:.4e} s): {dt:.3e} s, {ratio:.1e} of the acoustic and viscous limits")]
    StepCollapse {
        step: u64,
        time: f64,
        dt: f64,
        ratio: f64,
    },
    #[error("step cap of {cap} steps reached at t = {time:.4e} s")]
    StepCap { cap: u64, time: f64 },
    /// The implicit viscous solve stopped at its iteration cap above its tolerance.
    #[error("implicit viscous solve did not converge at step {step} (t = {time:.4e} s): relative residual {residual:.3e} after {iterations} iterations, above the tolerance {tolerance:.1e} (viscous_tolerance, viscous_max_iterations)")]
    ViscousSolve {
        step: u64,
        time: f64,
        iterations: usize,
        residual: f64,
        tolerance: f64,
    },
}

impl Failure {
    /// The outcome name (`stability.csv`, summary.json).
    pub fn name(&self) -> &'static str {
        match self {
            Failure::NonFinite { .. } => "non-finite",
            Failure::LeftDomain { .. } => "left-domain",
            Failure::Density { .. } => "density-bound",
            Failure::Velocity { .. } => "supersonic",
            Failure::EnergyBlowup { .. } => "energy-blowup",
            Failure::StepCollapse { .. } => "step-collapse",
            Failure::StepCap { .. } => "step-cap",
            Failure::ViscousSolve { .. } => "viscous-solve",
        }
    }

    /// Step and time of the failure.
    pub fn at(&self) -> (u64, f64) {
        match *self {
            Failure::NonFinite { step, time, .. }
            | Failure::LeftDomain { step, time, .. }
            | Failure::Density { step, time, .. }
            | Failure::Velocity { step, time, .. }
            | Failure::EnergyBlowup { step, time, .. }
            | Failure::StepCollapse { step, time, .. }
            | Failure::ViscousSolve { step, time, .. } => (step, time),
            Failure::StepCap { cap, time } => (cap, time),
        }
    }
}

/// A soft failure: a state that spoils the result without making the run unstable. Each
/// is recorded with the first and last sample it was seen at; the run goes on, and a run
/// flagged after its wall ramp is not clean (docs/physics.md, "Failure rules").
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum SoftKind {
    /// max |ρ/ρ₀ − 1| above the level the flow's pressure can explain.
    DensityFluctuation,
    /// A pair closer than 0.5Δx, or more than 1 % of particles with a neighbour within 0.7Δx.
    Clumping,
    /// max |Σ_b V_b W_ab − 1| above 0.05.
    KernelConsistency,
    /// Kinetic energy growing where the exact solution decays or the fluid is at rest.
    EnergyGrowth,
    /// A particle faster than 10 U (below the sound speed, which is a hard failure).
    FastParticle,
}

impl SoftKind {
    pub const ALL: [SoftKind; 5] = [
        SoftKind::DensityFluctuation,
        SoftKind::Clumping,
        SoftKind::KernelConsistency,
        SoftKind::EnergyGrowth,
        SoftKind::FastParticle,
    ];

    /// The kind of a name written by [`SoftKind::name`].
    pub fn from_name(name: &str) -> Option<SoftKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            SoftKind::DensityFluctuation => "density-fluctuation",
            SoftKind::Clumping => "clumping",
            SoftKind::KernelConsistency => "kernel-consistency",
            SoftKind::EnergyGrowth => "energy-growth",
            SoftKind::FastParticle => "fast-particle",
        }
    }
}

/// A soft failure as seen over a run: where it first fired, with its value and bound, and
/// the last sample that still showed it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SoftFailure {
    pub kind: SoftKind,
    pub step: u64,
    pub time: f64,
    /// The measured value and the bound it crossed, at the first sample.
    pub value: f64,
    pub bound: f64,
    /// Time (seconds) of the last sample that showed it, and how many samples did.
    pub last_time: f64,
    pub samples: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("unknown {family} '{name}'; allowed: {allowed}{}", suggestion.as_ref().map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default())]
    UnknownComponent {
        family: &'static str,
        name: String,
        allowed: String,
        suggestion: Option<String>,
    },
    #[error("invalid value for {key}: {value} ({reason})")]
    InvalidValue {
        key: String,
        value: String,
        reason: String,
    },
    #[error("cannot read variant file {path}: {source}")]
    VariantIo {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("malformed variant file {path}: {message}")]
    VariantParse { path: PathBuf, message: String },
    #[error("unknown variant '{name}'; known: {known}{}", suggestion.as_ref().map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default())]
    UnknownVariant {
        name: String,
        known: String,
        suggestion: Option<String>,
    },
    #[error("reference data {path}: {message}")]
    Reference { path: PathBuf, message: String },
    #[error("finite-difference solver: {0}")]
    Fd(#[from] FdError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error("table: {0}")]
    Table(#[from] polars::error::PolarsError),
    #[error("plot {path}: {message}")]
    Plot { path: PathBuf, message: String },
    #[error("result store {path}: {message}")]
    Store { path: PathBuf, message: String },
    /// A deterministic run that gave different results when run again.
    #[error("not reproducible: {0}")]
    NotReproducible(String),
}

/// Why an output path was refused. Nothing has been changed when one of these is returned.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: exists and is not a folder (nothing was changed; sphbench writes only into folders)")]
    NotAFolder { path: PathBuf },
    #[error("{path}: exists and was not written by sphbench (it has no .sphbench-output); nothing was changed; pass --force to replace it")]
    NotOurs { path: PathBuf },
    #[error("{path}: holds a sphbench study (reports and a result store), which a run never replaces; nothing was changed; choose another output folder")]
    HoldsStudy { path: PathBuf },
    #[error("{path}: holds a single run's output, not a study; nothing was changed; pass --force to write a study into it")]
    HoldsRun { path: PathBuf },
    #[error("{path}: is the working folder or one of its parents; choose another output folder")]
    HoldsWorkingDir { path: PathBuf },
    #[error("{path:?}: not a usable folder name")]
    BadName { path: PathBuf },
    #[error("{path:?}: a path with a control character (newline, tab, escape) is refused: it would end up in scripts and logs")]
    ControlCharacter { path: PathBuf },
    #[error("{path}: cannot write here: {source}")]
    Unwritable {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Errors of the finite-difference solver.
#[derive(Debug, thiserror::Error)]
pub enum FdError {
    #[error("invalid argument {name} = {value}: {reason}")]
    InvalidArgument {
        name: &'static str,
        value: String,
        reason: &'static str,
    },
    #[error("Newton did not converge at Re = {re} on n = {n}: {iterations} iterations, residual {residual:.3e}")]
    NotConverged {
        re: f64,
        n: usize,
        iterations: usize,
        residual: f64,
    },
    #[error("singular Jacobian at Re = {re} on n = {n}, Newton iteration {iteration}")]
    Singular { re: f64, n: usize, iteration: usize },
    #[error("sparse matrix assembly: {0}")]
    Assembly(String),
}

pub type Result<T> = std::result::Result<T, Error>;

/// A number as people read it: plain for ordinary magnitudes, scientific otherwise (so 1e300
/// is not printed with 300 digits), shortest round-trip digits in both.
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
