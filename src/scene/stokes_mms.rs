//! Stokes manufactured solution (paper §III, with PHYSICS.md §12's corrections): unit square,
//! ν = 1, velocity amplitude chosen so that Re = max|u| L/ν = 1e-6, walls at rest,
//! F = −ν∇²u. The forcing omits (u·∇)u, which is O(Re) relative to it (erratum 3).

use super::{Scene, SceneConfig, SteadyRule};
use crate::reference::analytic::mms_max_speed;

pub const REYNOLDS: f64 = 1e-6;

/// max|F| = ν A max|∇²u| / L² (max|∇²u| = 0.76072 on the unit square).
pub fn force_max(nu: f64, amplitude: f64, length: f64) -> f64 {
    nu * amplitude * 0.760_72 / (length * length)
}

pub fn config(nx: usize) -> SceneConfig {
    let (length, nu) = (1.0, 1.0);
    let umax = REYNOLDS * nu / length;
    let amplitude = umax / mms_max_speed();
    SceneConfig {
        scene: Scene::StokesMms,
        nx,
        length,
        dx: length / nx as f64,
        rho0: 1000.0,
        nu,
        u_scale: umax,
        lid_speed: 0.0,
        force_max: force_max(nu, amplitude, length),
        mms_amplitude: amplitude,
        default_h_over_dx: 1.3,
        // Transients decay on L²/ν; a window of 0.02 L²/ν and tol 1e-3 stop once the
        // remaining drift is far below the discretisation error.
        steady: SteadyRule {
            window: 0.02 * length * length / nu,
            tol: 1e-3,
            t_max: 2.0 * length * length / nu,
            lid_ramp: 0.0,
        },
    }
}
