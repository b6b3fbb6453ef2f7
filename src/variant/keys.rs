//! The one table of variant keys: what each takes, its physical range or allowed values,
//! its default and a line of help. Parsing, error messages and `sphbench list` read it.

use crate::registry::Family;

/// What a key takes.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// A component name of a family (the registry lists them).
    Component(Family),
    /// One of these words.
    Choice(&'static [&'static str]),
    /// A number in [lo, hi] (or (lo, hi] when `open_lo`).
    Float { lo: f64, hi: f64, open_lo: bool },
    /// An integer in [lo, hi].
    Int { lo: i64, hi: i64 },
    /// Free text.
    Text,
}

#[derive(Debug)]
pub struct Key {
    pub name: &'static str,
    pub kind: Kind,
    /// The default as written in a file; `None`: required (components) or absent.
    pub default: Option<&'static str>,
    pub doc: &'static str,
}

macro_rules! key {
    ($name:expr, $kind:expr, $default:expr, $doc:expr) => {
        Key {
            name: $name,
            kind: $kind,
            default: $default,
            doc: $doc,
        }
    };
}

const fn f(lo: f64, hi: f64) -> Kind {
    Kind::Float {
        lo,
        hi,
        open_lo: false,
    }
}

const fn f_pos(hi: f64) -> Kind {
    Kind::Float {
        lo: 0.0,
        hi,
        open_lo: true,
    }
}

pub static KEYS: &[Key] = &[
    key!("name", Kind::Text, None, "the variant's name: letters, digits, . _ - + = (no path separators)"),
    key!("description", Kind::Text, Some(""), "one paragraph on what the variant is and why"),
    key!("base", Kind::Text, None, "a variant this one starts from; the keys given here override it"),
    key!("kernel", Kind::Component(Family::Kernel), None, "smoothing kernel"),
    key!("density", Kind::Component(Family::Density), None, "how the density is obtained"),
    key!("viscosity", Kind::Component(Family::Viscosity), None, "viscous operator"),
    key!("wall", Kind::Component(Family::Wall), None, "wall treatment"),
    key!("eos", Kind::Component(Family::Eos), None, "equation of state"),
    key!("integrator", Kind::Component(Family::Integrator), None, "time integrator"),
    key!("h_over_dx", f(0.8, 3.0), None, "smoothing length over the particle spacing (absent: the problem's, 1.0 or 1.3 as in the paper)"),
    key!("delta", Kind::Float { lo: 1e-4, hi: 0.1, open_lo: false }, Some("0.01"), "target density variation of Morris' sound-speed rule c² = max(U²/δ, νU/(ℓδ), FL/δ)"),
    key!("sound_speed", Kind::Choice(&["morris", "morris-local"]), Some("morris"), "length ℓ in the viscous term of the sound-speed rule: the box side (paper) or h"),
    key!("c_over_u", f(2.0, 1000.0), None, "sound speed as c/U, replacing the rule"),
    key!("viscosity_eta", f(1e-3, 0.5), None, "η/h of the viscous operators' regularisation r² + η² (absent: 0.1, η² = 0.01h², Morris et al. 1997); η sets a bias of the Laplacian of order (η/Δx)², which no resolution removes"),
    key!("delta_sph", f(0.0, 1.0), Some("0.1"), "δ of the δ-SPH density diffusion (continuity-delta and continuity-tvf)"),
    key!("background", f(0.0, 10.0), Some("0"), "background pressure of the linear and Tait EOS, in c²ρ₀"),
    key!("tvf_background", f_pos(100.0), Some("1"), "background pressure p_b of the transport velocity, in c²ρ₀ (summation-tvf and continuity-tvf)"),
    key!("density_bound", f_pos(1.0), Some("1"), "a run fails once some |ρ/ρ₀ − 1| exceeds this (1: ρ ≤ 0 or ρ ≥ 2ρ₀, where the weakly-compressible model has no meaning left)"),
    key!("wall_layers", Kind::Int { lo: 1, hi: 8 }, None, "lattice wall layers (absent: enough to cover the kernel support, the least allowed)"),
    key!("wall_continuity", Kind::Choice(&["kinematic", "prescribed", "excluded"]), Some("kinematic"), "the walls in the continuity sum: with velocity zero (the wall particles do not move), with the prescribed velocity, or left out of it"),
    key!("wall_velocity", Kind::Choice(&["mirror", "linear"]), None, "Adami walls: the dummy velocity 2v_w − ṽ (mirror, Adami et al. 2012 eq. 23; absent) or v_w + (d_w/d̄)(v_w − ṽ), linear in the distance to the wall (Morris et al. 1997's ratio on Adami's Shepard mean: exact for a velocity linear in the wall distance)"),
    key!("wall_spacing", Kind::Choice(&["0.25", "0.5", "1"]), Some("0.5"), "spacing of the Lennard-Jones wall row, in Δx"),
    key!("wall_mass", f_pos(4.0), Some("1"), "mass of a Lennard-Jones wall particle, in ρ₀Δx²"),
    key!("wall_density", f(0.5, 2.0), Some("1"), "density of a Lennard-Jones wall particle, in ρ₀"),
    key!("wall_pressure", Kind::Choice(&["eos", "zero"]), Some("eos"), "pressure of a Lennard-Jones wall particle: the equation of state at its density, or zero (as Liu & Liu's virtual particles are initialised)"),
    key!("density_correction", Kind::Choice(&["none", "volume"]), Some("none"), "with an integrated density: none, or scale every density after each step so that the particle volumes fill the fluid's area (the box conserves mass and area)"),
    key!("lid_start", Kind::Choice(&["ramp", "impulsive"]), Some("ramp"), "moving walls start as sin² over the problem's ramp time, or at full speed"),
    key!("cfl", f_pos(2.0), Some("0.25"), "acoustic CFL number C in Δt ≤ C h/(c + max|v|)"),
    key!("fourier", f_pos(2.0), None, "Fourier number Fo in Δt ≤ Fo h²/ν (absent: 0.125 scaled to the operator's lattice stiffness)"),
    key!("force_cfl", f_pos(2.0), Some("0.25"), "C in the force limit Δt ≤ C √(h/|a|)"),
    key!("viscous_step", Kind::Choice(&["explicit", "implicit", "auto"]), None, "the viscous term in the explicit rates (absent: explicit, with the Fourier limit), stepped implicitly by the θ-method over the neighbour lists (no Fourier limit), or auto: implicit only where the Fourier limit would bind at rest"),
    key!("viscous_theta", f(0.5, 1.0), None, "θ of the implicit viscous step: 1 backward Euler, 0.5 Crank–Nicolson (absent: 1)"),
    key!("viscous_tolerance", f(0.0, 1e-2), None, "relative residual at which the implicit viscous solve stops (absent: 1e-8)"),
    key!("viscous_max_iterations", Kind::Int { lo: 1, hi: 100000 }, None, "iteration cap of the implicit viscous solve; above it the run fails (absent: 200)"),
    key!("lennard_jones.n1", Kind::Int { lo: 2, hi: 16 }, Some("12"), "repulsive exponent of the Lennard-Jones wall force"),
    key!("lennard_jones.n2", Kind::Int { lo: 1, hi: 15 }, Some("6"), "attractive exponent (below n1)"),
    key!("lennard_jones.r0_over_dx", f_pos(2.0), Some("0.5"), "cut-off r₀ of the Lennard-Jones force, in Δx"),
    key!("lennard_jones.d_over_umax2", f_pos(1e6), Some("1"), "strength D of the Lennard-Jones force, in U²"),
];

/// The key of that name.
pub fn get(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

/// Keys that distinguish variants (every key but name, description and base).
pub fn scheme_keys() -> impl Iterator<Item = &'static Key> {
    KEYS.iter()
        .filter(|k| !matches!(k.name, "name" | "description" | "base"))
}

impl Kind {
    /// The allowed values, in words (for errors and `list`).
    pub fn allowed(&self) -> String {
        match *self {
            Kind::Component(fam) => crate::registry::names(fam).join(", "),
            Kind::Choice(c) => c.join(", "),
            Kind::Float { lo, hi, open_lo } => format!(
                "a number in {}{}, {}]",
                if open_lo { "(" } else { "[" },
                crate::error::short(lo),
                crate::error::short(hi)
            ),
            Kind::Int { lo, hi } => format!("an integer in [{lo}, {hi}]"),
            Kind::Text => "text".into(),
        }
    }
}
