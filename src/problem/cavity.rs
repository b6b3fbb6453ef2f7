//! Shear-driven cavity (Coelho & Bertoldi §III): side L = 1e-3 m, lid U = 1e-2 m/s in +x at
//! y = L, ν = UL/Re. Re ≤ 1 uses h = Δx, larger Re h = 1.3Δx, as in the paper.
//!
//! Scored against the finite-difference reference at the same Re (`reference/fd_cavity`,
//! Richardson of n = 128 and 256), with Ghia, Ghia & Shin 1982 beside it where they tabulate
//! that Re. The probes are Ghia's points where there is a table (so both references are
//! read at the same points), else the 129 nodes of the FD reference.

use super::geometry::BoxGeometry;
use super::{BodyForce, Case, Energy, Lines, Problem, Reference, Start, SteadyRule, Termination};
use crate::error::Result;
use crate::reference::fd_cavity;
use crate::reference::ghia::{self, RefPoint};

/// A cavity at one Reynolds number.
pub struct Cavity {
    name: &'static str,
    re: f64,
}

impl Cavity {
    pub const RE1: Cavity = Cavity {
        name: "cavity-re1",
        re: 1.0,
    };
    pub const RE100: Cavity = Cavity {
        name: "cavity-re100",
        re: 100.0,
    };
    pub const RE400: Cavity = Cavity {
        name: "cavity-re400",
        re: 400.0,
    };
    pub const RE1000: Cavity = Cavity {
        name: "cavity-re1000",
        re: 1000.0,
    };
}

/// When the flow is steady: the window means of the probe velocities change by less than
/// `STEADY_TOL` U (RMS over the scored points) from one window to the next. Stokes-like
/// flows (Re ≤ 10) settle on L²/ν, with windows of 0.5 L²/ν; convective ones over tens of
/// L/U, with windows of 2 L/U and a cap growing with Re. Returns the rule and the lid ramp.
///
/// Why 0.5 L²/ν at Re ≤ 10: the rule compares the change of the window means with their
/// batch-means noise, which is honest only if a batch outlasts the particle-disorder
/// correlation time. At Re = 1 the particles move about 0.1 L per 0.1 L²/ν, so with windows
/// of 0.1 L²/ν the eight batches were correlated: the window means of recommended at
/// nx = 20-40 changed by 2× the noise they claimed while the kinetic energy had been flat
/// (±2 %) since 0.2 L²/ν, and 79 of the 97 distinct runs that did not fail reached the cap
/// (convergence.csv at src-6455d9b72264a5da).
///
/// Why the errors at Re > 10 are scored over 24 L/U, not over the 2 L/U window that met the
/// rule: the probe noise of a steady SPH cavity (1.6 % of U per probe for recommended at
/// nx = 40, Re = 100) holds an acoustic part with a period of about 0.25 L/U and a slow part
/// advected round the vortex, so one 2 L/U mean moves the RMS errors by 0.1-0.2 % of U from
/// window to window (0.54 % at 24 L/U, 0.64 % at 48, 0.82 % at 60 in u). Over 24 L/U the
/// spans ending at 46, 92 and 120 L/U give 0.626, 0.657, 0.649 % in u and 0.553, 0.571,
/// 0.590 % in v (probe samples of one 120 L/U run); 12 L/U still moved them by 0.07 %.
fn steady_rule(re: f64, length: f64, lid: f64, nu: f64) -> (SteadyRule, f64) {
    if re <= 10.0 {
        let td = length * length / nu;
        let rule = SteadyRule {
            window: 0.5 * td,
            // The slowest Stokes mode of the box decays as e^{-~50 t ν/L²}: 1e-4 by 0.2 L²/ν,
            // so windows from 0.5 L²/ν on are past the start-up. The first comparison of two
            // such windows is at 1.5 L²/ν (the window holding the start-up has a batch noise
            // many times the steady one, which would pass any change).
            t_min: 1.5 * td,
            tol: STEADY_TOL,
            t_max: 3.0 * td,
            score: 0.5 * td,
        };
        // One acoustic crossing L/c at c = 10U.
        (rule, 0.1 * length / lid)
    } else {
        let tc = length / lid;
        let rule = SteadyRule {
            window: 2.0 * tc,
            // The primary vortex settles over 10-20 L/U at Re = 100 (FD transient) and longer
            // as Re grows.
            t_min: (20.0 + 0.03 * re) * tc,
            tol: STEADY_TOL,
            t_max: (30.0 + 0.07 * re) * tc,
            score: 24.0 * tc,
        };
        (rule, 1.0 * tc)
    }
}

/// The steady tolerance, in units of U: the reports quote errors to 0.1 % of U, so a window
/// mean that still moves by more than that is not an answer at the printed accuracy. 2e-4
/// was tried first: at nx = 20-40 the window means of a statistically steady SPH flow wander
/// by 0.5-1.6e-2 U at Re = 1 and 100 (particle-disorder noise, measured), so no run was steady.
pub const STEADY_TOL: f64 = 1e-3;

/// Reference values at the points of `at`, keeping their norm flags.
fn at_points(at: &[RefPoint], f: impl Fn(f64) -> f64) -> Vec<RefPoint> {
    at.iter()
        .map(|p| RefPoint {
            value: f(p.s),
            ..*p
        })
        .collect()
}

/// The FD reference, on Ghia's points when Ghia tabulates `re` (Ghia then beside it).
fn reference(re: f64) -> Result<Reference> {
    let fd = fd_cavity::reference(re)?;
    let tabulated = re.fract() == 0.0 && ghia::RE.contains(&(re as u32));
    let (lines, secondary) = if tabulated {
        let g = Lines {
            u: ghia::u_vertical(re as u32)?,
            v: ghia::v_horizontal(re as u32)?,
        };
        let lines = Lines {
            u: at_points(&g.u, |y| fd.u_at(y)),
            v: at_points(&g.v, |x| fd.v_at(x)),
        };
        (lines, Some(g))
    } else {
        let lines = Lines {
            u: fd.u_points(),
            v: fd.v_points(),
        };
        (lines, None)
    };
    let even: Vec<RefPoint> = (0..=128)
        .map(|k| RefPoint {
            s: k as f64 / 128.0,
            value: 0.0,
            in_norm: true,
        })
        .collect();
    let dense = Lines {
        u: at_points(&even, |y| fd.u_at(y)),
        v: at_points(&even, |x| fd.v_at(x)),
    };
    Ok(Reference {
        source: fd.describe(),
        label: "FD reference".into(),
        lines,
        secondary,
        dense: Some(dense),
        exact: None,
    })
}

impl Problem for Cavity {
    fn name(&self) -> &'static str {
        self.name
    }

    fn summary(&self) -> &'static str {
        "lid-driven cavity, scored against the FD reference and Ghia et al. 1982 (Coelho & Bertoldi §III)"
    }

    fn reynolds(&self) -> f64 {
        self.re
    }

    fn reynolds_range(&self) -> (f64, f64) {
        (1e-2, 1000.0)
    }

    fn case(&self, nx: usize, re: f64) -> Result<Case> {
        let (length, lid) = (1e-3, 1e-2);
        let nu = lid * length / re;
        let (steady, wall_ramp) = steady_rule(re, length, lid, nu);
        Ok(Case {
            problem: self.name,
            nx,
            length,
            rho0: 1000.0,
            nu,
            velocity_scale: lid,
            time_unit: length / lid,
            reynolds: lid * length / nu,
            default_h_over_dx: if re <= 1.0 { 1.0 } else { 1.3 },
            geometry: BoxGeometry {
                nx,
                ny: nx,
                dx: length / nx as f64,
                walls: [
                    Some([0.0, 0.0]),
                    Some([0.0, 0.0]),
                    Some([lid, 0.0]),
                    Some([0.0, 0.0]),
                ],
                periodic: [false, false],
            },
            body_force: BodyForce::None,
            force_max: 0.0,
            wall_ramp,
            termination: Termination::Steady(steady),
            reference: reference(re)?,
            initial_velocity: None,
            initial_pressure: None,
            energy: Energy::Driven,
            corner_pressure: 4.0,
            sequenced: re > 10.0,
            start: Start::Lattice,
        })
    }
}
