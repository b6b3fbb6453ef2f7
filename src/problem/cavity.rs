//! Shear-driven cavity (Coelho & Bertoldi §III): side L = 1e-3 m, lid U = 1e-2 m/s in +x at
//! y = L, ν = UL/Re. Re ≤ 1 uses h = Δx, larger Re h = 1.3Δx, as in the paper.
//!
//! Scored against the finite-difference reference at the same Re (`reference/fd_cavity`,
//! Richardson of n = 128 and 256), with Ghia, Ghia & Shin 1982 beside it where they tabulate
//! that Re. The probes are Ghia's points where there is a table (so both references are
//! read at the same points), else the 129 nodes of the FD reference.

use super::geometry::BoxGeometry;
use super::{BodyForce, Case, Lines, Problem, Reference, SteadyRule};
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
}

/// When the flow is steady. Stokes-like (Re ≤ 10): transients decay on L²/ν (by 0.15 L²/ν
/// in the FD limit); SPH probe means fluctuate by about 1 % between windows, hence the
/// tolerance. Convective: the primary vortex settles over tens of L/U; SPH probe means keep
/// fluctuating by 3-7 % between 2 L/U windows at nx = 20 (measured), so the window is 5 L/U
/// and the tolerance 2 %.
fn steady_rule(re: f64, length: f64, lid: f64, nu: f64) -> (SteadyRule, f64) {
    if re <= 10.0 {
        let td = length * length / nu;
        let rule = SteadyRule {
            window: 0.05 * td,
            tol: 1e-2,
            t_max: 1.0 * td,
        };
        // One acoustic crossing L/c at c = 10U.
        (rule, 0.1 * length / lid)
    } else {
        let tc = length / lid;
        let rule = SteadyRule {
            window: 5.0 * tc,
            tol: 2e-2,
            t_max: 30.0 * tc,
        };
        (rule, 1.0 * tc)
    }
}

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
    Ok(Reference {
        source: fd.describe(),
        label: "FD reference".into(),
        lines,
        secondary,
        field: None,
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
            steady,
            reference: reference(re)?,
        })
    }
}
