//! Shear-driven cavity (paper §III): side L = 1e-3 m, lid U = 1e-2 m/s in +x at y = L,
//! ν = UL/Re. Re = 1 uses h = Δx, Re = 100 uses h = 1.3Δx, as in the paper.

use super::{Scene, SceneConfig, SteadyRule};
use crate::error::Result;
use crate::reference::fd_cavity;
use crate::reference::ghia::{self, RefPoint};

pub fn config(scene: Scene, nx: usize, re: f64) -> SceneConfig {
    let (length, lid) = (1e-3, 1e-2);
    let nu = lid * length / re;
    let steady = if re <= 10.0 {
        // Stokes-like: transients decay on L²/ν (by 0.15 L²/ν in the FD-like limit). SPH
        // probe means fluctuate by about 1 % between windows, hence the tolerance.
        let td = length * length / nu;
        SteadyRule {
            window: 0.05 * td,
            tol: 1e-2,
            t_max: 1.0 * td,
            // One acoustic crossing L/c at c = 10U.
            lid_ramp: 0.1 * length / lid,
        }
    } else {
        // Convective: the primary vortex settles over tens of L/U. SPH probe means keep
        // fluctuating by 3-7 % between 2 L/U windows at nx = 20 (measured), so the window is
        // 5 L/U and the tolerance 2 %; most runs end at the cap, and the CSV says so.
        let tc = length / lid;
        SteadyRule {
            window: 5.0 * tc,
            tol: 2e-2,
            t_max: 30.0 * tc,
            lid_ramp: 1.0 * tc,
        }
    };
    SceneConfig {
        scene,
        nx,
        length,
        dx: length / nx as f64,
        rho0: 1000.0,
        nu,
        u_scale: lid,
        lid_speed: lid,
        force_max: 0.0,
        mms_amplitude: 0.0,
        default_h_over_dx: if re <= 1.0 { 1.0 } else { 1.3 },
        steady,
    }
}

/// Reference centreline profiles of a cavity scene.
#[derive(Clone, Debug)]
pub struct CavityReference {
    /// Where the values come from (for reports).
    pub source: String,
    /// u on x = 0.5 by y, and v on y = 0.5 by x (non-dimensional).
    pub u: Vec<RefPoint>,
    pub v: Vec<RefPoint>,
}

/// The scene's primary reference: Ghia Table I/II for Re = 100, the cached finite-difference
/// solution for Re = 1 (None when the cache is missing: never a finer SPH run).
pub fn cavity_reference(scene: Scene) -> Result<Option<CavityReference>> {
    Ok(match scene {
        Scene::CavityRe100 => Some(CavityReference {
            source: "Ghia, Ghia & Shin 1982, Tables I-II (Re = 100)".into(),
            u: ghia::u_vertical(100)?,
            v: ghia::v_horizontal(100)?,
        }),
        Scene::CavityRe1 => fd_cavity::cached_reference(1.0)?.map(|c| CavityReference {
            source: c.describe(),
            u: c.u_points(),
            v: c.v_points(),
        }),
        Scene::StokesMms => None,
    })
}
