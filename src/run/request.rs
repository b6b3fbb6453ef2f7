//! What a run is asked to do: the problem, the variant, the resolution and the options
//! beyond the variant, and the limits on the work a run may take.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::problem::{self, Problem};
use crate::variant::Variant;

/// Settings of a run beyond the variant.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RunOptions {
    /// Overrides the problem's Reynolds number.
    pub reynolds: Option<f64>,
    /// A fixed end time, in the case's time unit.
    pub t_end: Option<f64>,
    /// Random initial displacement of every fluid particle, uniform in [−ε, ε]Δx along each
    /// axis, from `seed`.
    pub perturbation: f64,
    pub seed: u64,
    /// A fixed step, in the case's time unit, overriding the step rule.
    pub dt: Option<f64>,
    /// The step cap (default [`MAX_STEPS`]).
    pub max_steps: Option<u64>,
    /// Start from this coarser run's end state (`warm`), with the walls at full speed.
    #[serde(skip)]
    pub warm: Option<std::sync::Arc<super::WarmState>>,
    /// Run a sequenced case directly from rest (`run::ladder`).
    #[serde(default)]
    pub cold: bool,
}

/// No run takes more steps than this unless `--max-steps` says so: a run that would is
/// refused before it starts (Δt shrinks with ν, so an extreme Re would never end).
pub const MAX_STEPS: u64 = 20_000_000;

/// The most threads a pool may have (RAYON_NUM_THREADS, --threads, a stored record).
pub const MAX_THREADS: usize = 1024;

/// Nor more particle-steps than this (about a day on two cores at the measured
/// 1.6e6 particle-steps per second of `recommended`), unless `--max-steps` says so: at
/// nx = 1024 a million particles would otherwise be allowed twenty million steps.
pub const MAX_WORK: f64 = 1e11;

/// The step cap of a run of `particles` fluid particles: `--max-steps`, else the smaller of
/// [`MAX_STEPS`] and [`MAX_WORK`] per particle.
pub fn step_cap(options: &RunOptions, particles: usize) -> u64 {
    options
        .max_steps
        .unwrap_or_else(|| MAX_STEPS.min((MAX_WORK / particles.max(1) as f64) as u64))
}

/// What to run.
#[derive(Clone)]
pub struct RunRequest {
    pub problem: &'static dyn Problem,
    pub variant: Variant,
    pub nx: usize,
    pub options: RunOptions,
}

impl RunRequest {
    /// A request by problem name (checked against the registry).
    pub fn new(problem: &str, variant: Variant, nx: usize) -> Result<Self> {
        Ok(Self {
            problem: problem::lookup(problem)?,
            variant,
            nx,
            options: RunOptions::default(),
        })
    }
}
