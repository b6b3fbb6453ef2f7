//! Density forms (PHYSICS.md §3).

/// How ρ is obtained each step.
pub trait DensityForm: Copy + Send + Sync + 'static {
    const NAME: &'static str;
    /// `true`: ρ_a = Σ_b m_b W_ab (an extra gather pass before the forces);
    /// `false`: ρ integrated from dρ/dt.
    const SUMMATION: bool;
}

/// Summation density (Monaghan 1992), self and wall particles included.
#[derive(Clone, Copy, Debug, Default)]
pub struct Summation;

impl DensityForm for Summation {
    const NAME: &'static str = "summation";
    const SUMMATION: bool = true;
}

/// Continuity equation, the paper's eq. (9) (Morris form):
/// dρ_a/dt = Σ_b m_b v_ab · ∇_a W_ab.
#[derive(Clone, Copy, Debug, Default)]
pub struct Continuity;

impl DensityForm for Continuity {
    const NAME: &'static str = "continuity";
    const SUMMATION: bool = false;
}
