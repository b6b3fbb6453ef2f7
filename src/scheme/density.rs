//! Density forms (docs/physics.md §3).

/// How ρ is obtained each step.
pub trait DensityForm: Copy + Send + Sync + 'static {
    const NAME: &'static str;
    /// `true`: ρ_a = Σ_b m_b W_ab (an extra gather pass before the forces);
    /// `false`: ρ integrated from dρ/dt.
    const SUMMATION: bool;
    /// Adds the δ-SPH density diffusion term to dρ/dt.
    const DIFFUSION: bool = false;
    /// Moves particles with the Adami 2013 transport velocity.
    const TRANSPORT: bool = false;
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

/// Continuity with δ-SPH density diffusion (Molteni & Colagrossi 2009; Marrone et al. 2011):
/// dρ_a/dt += δ h c Σ_b V_b ψ_ab·∇_a W_ab, ψ_ab = 2(ρ_a − ρ_b) r_ab/(r² + 0.01h²), so the
/// term is 2δhc Σ_b V_b (ρ_a − ρ_b) F_ab r²/(r² + 0.01h²) (docs/physics.md §3). δ = 0.1 by default.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContinuityDeltaSph;

impl DensityForm for ContinuityDeltaSph {
    const NAME: &'static str = "continuity-delta";
    const SUMMATION: bool = false;
    const DIFFUSION: bool = true;
}

/// Summation density with the transport-velocity formulation of Adami, Hu & Adams 2013
/// (J. Comput. Phys. 241:292; docs/physics.md §7). Particles are advected with
/// ṽ_a = v_a + Δt·(−p_b/m_a) Σ_b (V_a² + V_b²) ∇_a W_ab, a constant background pressure
/// p_b = c²ρ₀ that pushes them towards a uniform distribution, and the momentum equation
/// gains (1/m_a) Σ_b (V_a² + V_b²) ½(A_a + A_b)·∇_a W_ab with A = ρ v (ṽ − v)ᵀ (fluid
/// neighbours only, as PySPH's `MomentumEquationArtificialStress`). Pressure and viscous
/// terms keep the forms of the other variants, so this changes advection only.
#[derive(Clone, Copy, Debug, Default)]
pub struct SummationTvf;

impl DensityForm for SummationTvf {
    const NAME: &'static str = "summation-tvf";
    const SUMMATION: bool = true;
    const TRANSPORT: bool = true;
}

/// The transport velocity of Adami, Hu & Adams 2013 with a pressure that follows the flow,
/// not the particles: ρ, so p = EOS(ρ), is integrated by continuity with the δ-SPH diffusion
/// of [`ContinuityDeltaSph`]. That is the pressure equation of the EDAC scheme of
/// Ramachandran & Puri 2019 (Comput. Fluids 179:579), dp/dt = −ρc²∇·v + ν_e∇²p, which is
/// c² times this dρ/dt for ν_e = δhc. Why: with summed density the pressure answers every
/// deformation of the particle arrangement. On the Taylor–Green vortex the straining at the
/// hyperbolic points changes the summed density by a few percent, ten times the flow's own
/// δρ/ρ₀ = p/(ρ₀c²) ≈ 0.005, and that noise takes 70 % of the kinetic energy by t = 1.
/// Measured there (nx = 50): it needs the predictor–corrector (with the lagged kick–drift–kick
/// it fails before t = 1.4) and a background pressure of 16c²ρ₀, which pushes the particles
/// back to a uniform arrangement faster than the vortex strains them; 24c²ρ₀ is unstable.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContinuityTvf;

impl DensityForm for ContinuityTvf {
    const NAME: &'static str = "continuity-tvf";
    const SUMMATION: bool = false;
    const DIFFUSION: bool = true;
    const TRANSPORT: bool = true;
}
