//! Equations of state (docs/physics.md §5). Evaluated once per particle, not per pair, so a data
//! enum costs nothing measurable here.

use serde::{Deserialize, Serialize};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_inverts_pressure() {
        for eos in [
            Eos::Morris,
            Eos::Linear { background: 0.1 },
            Eos::Tait { background: 0.05 },
        ] {
            for rho in [980.0, 1000.0, 1013.0] {
                let p = eos.pressure(rho, 1000.0, 2.5);
                assert!((eos.density(p, 1000.0, 2.5) - rho).abs() < 1e-9, "{eos:?}");
            }
        }
    }
}

/// P(ρ) with the sound speed c and reference density ρ₀.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Eos {
    /// Morris 1997, the paper's eq. (3): P = c² ρ (a built-in background c²ρ₀).
    Morris,
    /// P = c² (ρ − ρ₀) + P_b, with P_b = `background` · c²ρ₀.
    Linear { background: f64 },
    /// Tait (Cole 1948; Monaghan 1994): P = (ρ₀c²/γ)[(ρ/ρ₀)^γ − 1] + P_b, γ = 7.
    Tait { background: f64 },
}

impl Eos {
    #[inline(always)]
    pub fn pressure(&self, rho: f64, rho0: f64, c2: f64) -> f64 {
        match *self {
            Eos::Morris => c2 * rho,
            Eos::Linear { background } => c2 * (rho - rho0) + background * c2 * rho0,
            Eos::Tait { background } => {
                let b = rho0 * c2 / 7.0;
                b * ((rho / rho0).powi(7) - 1.0) + background * c2 * rho0
            }
        }
    }

    /// ρ(P), the inverse of `pressure` (Adami 2012 wall densities).
    #[inline(always)]
    pub fn density(&self, p: f64, rho0: f64, c2: f64) -> f64 {
        match *self {
            Eos::Morris => p / c2,
            Eos::Linear { background } => rho0 + (p - background * c2 * rho0) / c2,
            Eos::Tait { background } => {
                let b = rho0 * c2 / 7.0;
                rho0 * ((p - background * c2 * rho0) / b + 1.0)
                    .max(0.0)
                    .powf(1.0 / 7.0)
            }
        }
    }
}
