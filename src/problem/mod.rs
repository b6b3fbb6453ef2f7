//! Problems: one file per case. A problem owns its geometry (walls and periodic axes), its
//! initial state, its body force, the velocity schedule of its moving walls, its reference,
//! how it is scored and when a run of it ends. It builds a [`Case`]: plain data the
//! executor and the scoring read, so nothing downstream matches on a problem.
//!
//! Adding a problem is one file and one line in [`PROBLEMS`].

mod cavity;
mod couette;
pub mod geometry;
mod poiseuille;
mod stokes_mms;
mod taylor_green;

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::reference::ghia::RefPoint;
use geometry::BoxGeometry;

/// Every problem the harness knows, in the order `list` and the reports show them.
pub static PROBLEMS: &[&dyn Problem] = &[
    &stokes_mms::StokesMms,
    &cavity::Cavity::RE1,
    &cavity::Cavity::RE100,
    &cavity::Cavity::RE400,
    &cavity::Cavity::RE1000,
    &taylor_green::TaylorGreen::RE100,
    &taylor_green::TaylorGreen::RE1000,
    &taylor_green::TaylorGreen::ALIGNED,
    &poiseuille::Poiseuille::MORRIS,
    &poiseuille::Poiseuille::RE1,
    &couette::Couette,
];

/// A case family with its physical parameters; `case` fixes the resolution.
pub trait Problem: Sync {
    /// Registry name, as given to `--scene`.
    fn name(&self) -> &'static str;
    /// One line with the source of the case.
    fn summary(&self) -> &'static str;
    /// The Reynolds number it runs at, and the range `--re` may set.
    fn reynolds(&self) -> f64;
    fn reynolds_range(&self) -> (f64, f64);
    /// The case at `nx` fluid particles per side (or across a channel), at `reynolds`
    /// (already checked against the range).
    fn case(&self, nx: usize, reynolds: f64) -> Result<Case>;
}

/// Smallest resolution accepted: below it the kernel support spans the box.
pub const MIN_NX: usize = 8;
/// Largest accepted (memory and time stay sane on a 2-core machine).
pub const MAX_NX: usize = 1024;

/// The registered problem of that name; an unknown name gets the list and the nearest one.
pub fn lookup(name: &str) -> Result<&'static dyn Problem> {
    PROBLEMS
        .iter()
        .copied()
        .find(|p| p.name() == name)
        .ok_or_else(|| {
            let names = names();
            Error::UnknownComponent {
                family: "scene",
                name: name.to_string(),
                suggestion: crate::suggest::nearest(name, &names),
                allowed: names.join(", "),
            }
        })
}

pub fn names() -> Vec<&'static str> {
    PROBLEMS.iter().map(|p| p.name()).collect()
}

/// Builds the case of `problem` at `nx`, at its own Reynolds number or at `reynolds`.
pub fn case(problem: &dyn Problem, nx: usize, reynolds: Option<f64>) -> Result<Case> {
    if !(MIN_NX..=MAX_NX).contains(&nx) {
        return Err(Error::InvalidValue {
            key: "nx".into(),
            value: nx.to_string(),
            reason: format!("allowed range is {MIN_NX}..={MAX_NX}"),
        });
    }
    let re = reynolds.unwrap_or_else(|| problem.reynolds());
    let (lo, hi) = problem.reynolds_range();
    if !(re.is_finite() && (lo..=hi).contains(&re)) {
        return Err(Error::InvalidValue {
            key: "re".into(),
            value: crate::error::short(re),
            reason: format!(
                "{} runs at Re in [{}, {}] (the viscosity must be positive and the reference must exist)",
                problem.name(),
                crate::error::short(lo),
                crate::error::short(hi)
            ),
        });
    }
    let case = problem.case(nx, re)?;
    if case.start == Start::Turned && !case.geometry.turns() {
        let lo = nx / 5 * 5;
        let near = match lo >= MIN_NX {
            true => format!("{lo} or {}", lo + 5),
            false => (lo + 5).to_string(),
        };
        return Err(Error::InvalidValue {
            key: "nx".into(),
            value: nx.to_string(),
            reason: format!(
                "{} starts on the lattice turned by atan(3/4), which fits the periodic box only when nx is a multiple of 5 (try {near})",
                problem.name()
            ),
        });
    }
    Ok(case)
}

/// A uniform or position-dependent body acceleration.
#[derive(Clone)]
pub enum BodyForce {
    None,
    /// The same acceleration everywhere (it also enters the Adami wall pressure, eq. 27).
    Uniform([f64; 2]),
    Field(Arc<dyn ForceField>),
}

/// A body acceleration that depends on position.
pub trait ForceField: Send + Sync {
    /// Adds the acceleration at (`x[i]`, `y[i]`) to `rate[i][0..2]`.
    fn add(&self, x: &[f64], y: &[f64], rate: &mut [[f64; 5]]);
}

/// The field of a closure, evaluated in a loop the closure is inlined in: called through
/// `dyn Fn` once per particle, the manufactured forcing took a tenth of a rate evaluation
/// of the Stokes case at nx = 160.
pub struct FieldFn<F>(pub F);

impl<F: Fn(f64, f64) -> [f64; 2] + Send + Sync> ForceField for FieldFn<F> {
    fn add(&self, x: &[f64], y: &[f64], rate: &mut [[f64; 5]]) {
        for ((r, &x), &y) in rate.iter_mut().zip(x).zip(y) {
            let g = (self.0)(x, y);
            r[0] += g[0];
            r[1] += g[1];
        }
    }
}

impl BodyForce {
    /// The uniform part, for the Adami wall pressure.
    pub fn uniform(&self) -> [f64; 2] {
        match self {
            BodyForce::Uniform(g) => *g,
            _ => [0.0, 0.0],
        }
    }
}

/// When a steady run counts as steady: the change of the window means of the probe
/// velocities between consecutive windows of length `window`, RMS over the scored probes
/// and in units of the velocity scale, falls below `tol`, once the walls are up to speed;
/// `t_max` caps the run (then it is not steady). Times in seconds.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct SteadyRule {
    pub window: f64,
    /// No steady verdict before this time (seconds): the transient must be over first, not
    /// merely hidden in the sampling noise.
    pub t_min: f64,
    pub tol: f64,
    pub t_max: f64,
    /// The span the errors are scored over, ending with the window that met the rule (the
    /// run goes on for it); `window` when the window mean is precise enough.
    pub score: f64,
}

/// How a run of the case ends.
#[derive(Clone, Debug, serde::Serialize)]
pub enum Termination {
    /// At a steady state (or at the cap).
    Steady(SteadyRule),
    /// Scored at each of these times (seconds), then, if given, run on to a steady state.
    Checkpoints {
        times: Vec<f64>,
        then: Option<SteadyRule>,
    },
}

/// An exact velocity field (physical units) at a point.
pub type ExactField = Arc<dyn Fn(f64, f64) -> [f64; 2] + Send + Sync>;

/// An exact velocity field in space and time (physical units), and the scale its errors are
/// divided by at time t (max |v_exact(t)|, or the case's velocity scale).
#[derive(Clone)]
pub struct Exact {
    pub velocity: Arc<dyn Fn(f64, f64, f64) -> [f64; 2] + Send + Sync>,
    pub scale: Arc<dyn Fn(f64) -> f64 + Send + Sync>,
    /// What `scale` is, for summary.json.
    pub scale_name: &'static str,
    /// The exact decay rate of the kinetic energy (1/s), where there is one.
    pub energy_decay_rate: Option<f64>,
}

/// What the kinetic energy should do (for the energy-growth soft failure).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Energy {
    /// Driven by walls or a force: no expectation.
    Driven,
    /// Decays (Taylor–Green): growth is a failure.
    Decays,
    /// At rest: any growth is a failure.
    AtRest,
}

/// Reference values on the two centrelines (u on x = ½L by y, v on y = ½L by x), in units
/// of the velocity scale.
#[derive(Clone, Debug)]
pub struct Lines {
    pub u: Vec<RefPoint>,
    pub v: Vec<RefPoint>,
}

/// What a case is scored against, resolved before the run starts.
#[derive(Clone)]
pub struct Reference {
    /// Where the values come from (for reports), and a short legend label.
    pub source: String,
    pub label: String,
    /// The primary reference on the centrelines; the probes are its points.
    pub lines: Lines,
    /// Another reference at the same points (Ghia's table beside the FD solution).
    pub secondary: Option<Lines>,
    /// The primary reference at 129 evenly spaced points per line, for figures (an exact
    /// field is sampled by the run itself).
    pub dense: Option<Lines>,
    /// The exact field, where one exists. For a transient case the line values are taken
    /// from it at the scored time.
    pub exact: Option<Exact>,
}

/// One problem at one resolution: everything a run needs besides the variant.
#[derive(Clone)]
pub struct Case {
    pub problem: &'static str,
    pub nx: usize,
    /// Length scale L (the box side).
    pub length: f64,
    pub rho0: f64,
    pub nu: f64,
    /// Velocity scale U₀ (lid speed, or max |u| of the manufactured solution).
    pub velocity_scale: f64,
    /// The time unit of reports (L/U or L²/ν), in seconds.
    pub time_unit: f64,
    pub reynolds: f64,
    /// The paper's h/Δx for this case.
    pub default_h_over_dx: f64,
    pub geometry: BoxGeometry,
    pub body_force: BodyForce,
    /// max |F| of the body force (for c² and the force time-step limit).
    pub force_max: f64,
    /// Moving walls reach their speed as sin²(πt/2T) over this time T (0: impulsive). An
    /// impulsive start sends Δρ/ρ ≈ U/c into the corners; the steady state does not depend
    /// on the ramp, and the steady rule waits for its end.
    pub wall_ramp: f64,
    pub termination: Termination,
    pub reference: Reference,
    /// Initial velocity (physical units); at rest when `None`.
    pub initial_velocity: Option<ExactField>,
    /// Initial pressure, where the flow needs one from the start.
    pub initial_pressure: Option<InitialPressure>,
    pub energy: Energy,
    /// The pressure of a singular corner the exact flow has, as K in p ≈ K μU/Δx at the
    /// nearest particles (0 without one). A lid meeting a fixed wall is Taylor's scraping
    /// corner, p ~ μU/r; measured at the corner particles of cavity-re100, K = 3.9 at
    /// nx = 80 and 4.9 at nx = 40 (`monitor::density_bound`).
    pub corner_pressure: f64,
    /// A convective steady case whose spin-up dominates a fine run: from nx = 2·[`LADDER_BASE`]
    /// on, `run` reaches it by grid sequencing (`run::ladder`).
    pub sequenced: bool,
    /// The particles' start arrangement.
    pub start: Start,
}

/// Where the fluid particles start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// The box's lattice, aligned with its sides ([`BoxGeometry::fluid`]).
    Lattice,
    /// The lattice turned by atan(3/4) ([`BoxGeometry::turned_fluid`]): where the flow strains
    /// along the box axes, the aligned lattice's neighbours close up along them at once.
    Turned,
}

/// The coarsest level of a grid sequence.
pub const LADDER_BASE: usize = 40;

/// An initial pressure field p(x, y), and the lattice displacement ξ(x, y) that realises it
/// under summation density: −∇·ξ = p/(ρ₀c²) = δρ/ρ₀ (to first order, for every EOS here),
/// given for p/(ρ₀c²) = 1, so a run with sound speed c displaces by ξ/c² · (1/ρ₀)·ρ₀.
#[derive(Clone)]
pub struct InitialPressure {
    pub pressure: Arc<dyn Fn(f64, f64) -> f64 + Send + Sync>,
    /// ξ for p measured in ρ₀ units: the displacement is ξ(x, y)/c².
    pub displacement: ExactField,
}

impl Case {
    pub fn dx(&self) -> f64 {
        self.geometry.dx
    }

    /// The name of the time unit: L/U, or L²/ν for the viscous problems.
    pub fn time_unit_name(&self) -> &'static str {
        let convective = self.length / self.velocity_scale;
        if (self.time_unit / convective - 1.0).abs() < 1e-9 {
            "L/U"
        } else {
            "L²/ν"
        }
    }

    /// Factor on the prescribed wall velocities at time t.
    pub fn wall_factor(&self, t: f64) -> f64 {
        if t >= self.wall_ramp {
            1.0
        } else {
            (0.5 * std::f64::consts::PI * t / self.wall_ramp)
                .sin()
                .powi(2)
        }
    }

    /// Probe points: the reference's points on both centrelines, u-line first.
    pub fn probes(&self) -> Vec<[f64; 2]> {
        let l = self.length;
        let lines = &self.reference.lines;
        lines
            .u
            .iter()
            .map(|p| [0.5 * l, p.s * l])
            .chain(lines.v.iter().map(|p| [p.s * l, 0.5 * l]))
            .collect()
    }
}
