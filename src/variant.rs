//! Variant files: `VariantSpec` (what a TOML file says, unknown keys rejected) is checked into
//! a `Variant` (an enum per family). `run::dispatch` matches those enums once and calls the
//! monomorphised solver.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::executor::Integrator;
use crate::registry::{self, Family};
use crate::scheme::eos::Eos;

/// Which wall velocity enters the continuity sum (the paper does not say).
///
/// `Prescribed` uses the lid speed on lid particles. Because those particles do not move,
/// the sum Σ m_b v_ab·∇W over the lid row does not cancel where the row ends, and the two
/// fluid particles in the top corners are compressed (or expanded) at a rate ~ ρU/h from the
/// first step: measured, a 10 % density deviation in under 20 steps at nx = 20.
/// `Kinematic` uses the wall particles' actual velocity, zero, so the lid adds no spurious
/// divergence; the prescribed velocity still drives the viscous sum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WallContinuity {
    #[default]
    Kinematic,
    Prescribed,
}

/// A variant file as written.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    pub name: String,
    pub description: String,
    pub kernel: String,
    pub density: String,
    pub viscosity: String,
    pub wall: String,
    pub eos: String,
    pub integrator: String,
    /// h/Δx; absent means the scene's own default (the paper uses 1.0 for Re = 1, 1.3 else).
    pub h_over_dx: Option<f64>,
    /// δ = Δρ/ρ₀ of the Morris sound-speed rule c² = max(U²/δ, νU/(Lδ), FL/δ).
    #[serde(default = "default_delta")]
    pub delta: f64,
    /// Length in the viscous term of the sound-speed rule: "morris" (the box side L, the
    /// paper's eq. 4) or "morris-local" (the smoothing length h).
    #[serde(default = "default_sound_speed")]
    pub sound_speed: String,
    /// δ of the δ-SPH density diffusion ("continuity-delta" only).
    #[serde(default = "default_delta_sph")]
    pub delta_sph: f64,
    /// Background pressure of the linear and Tait EOS, in units of c²ρ₀.
    #[serde(default)]
    pub background: f64,
    /// A run fails once |ρ/ρ₀ − 1| exceeds this.
    #[serde(default = "default_density_bound")]
    pub density_bound: f64,
    #[serde(default)]
    pub lennard_jones: LennardJonesSpec,
    /// Dummy-particle layers of the "adami" wall (default: enough to cover the kernel support).
    pub wall_layers: Option<usize>,
    /// Wall velocity in the continuity sum: "kinematic" (zero) or "prescribed" (lid speed).
    #[serde(default)]
    pub wall_continuity: WallContinuity,
}

fn default_delta() -> f64 {
    0.01
}
fn default_sound_speed() -> String {
    "morris".into()
}
fn default_delta_sph() -> f64 {
    0.1
}
fn default_density_bound() -> f64 {
    0.1
}

/// Lennard-Jones wall parameters (paper eq. 11, corrected cut-off).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LennardJonesSpec {
    pub n1: i32,
    pub n2: i32,
    /// r₀ in units of the fluid spacing Δx.
    pub r0_over_dx: f64,
    /// D in units of U_max².
    pub d_over_umax2: f64,
}

impl Default for LennardJonesSpec {
    fn default() -> Self {
        Self {
            n1: 12,
            n2: 6,
            r0_over_dx: 0.5,
            d_over_umax2: 1.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum KernelKind {
    Cubic,
    Quintic,
    WendlandC2,
    WendlandC4,
    Gaussian,
}

impl KernelKind {
    pub const ALL: [KernelKind; 5] = [
        KernelKind::Cubic,
        KernelKind::Quintic,
        KernelKind::WendlandC2,
        KernelKind::WendlandC4,
        KernelKind::Gaussian,
    ];

    /// The registry name.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Cubic => "cubic",
            KernelKind::Quintic => "quintic",
            KernelKind::WendlandC2 => "wendland-c2",
            KernelKind::WendlandC4 => "wendland-c4",
            KernelKind::Gaussian => "gaussian",
        }
    }

    /// Support radius in units of h.
    pub fn support(self) -> f64 {
        match self {
            KernelKind::Quintic | KernelKind::Gaussian => 3.0,
            _ => 2.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum DensityKind {
    Continuity,
    Summation,
    ContinuityDeltaSph,
    SummationTvf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum ViscosityKind {
    Morris,
    Monaghan,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum WallKind {
    LennardJones(LennardJonesSpec),
    Adami { layers: Option<usize> },
    MorrisFictitious { layers: Option<usize> },
}

impl WallKind {
    /// Walls made of several lattice layers (Adami, Morris), as opposed to the paper's row.
    pub fn is_lattice(&self) -> bool {
        !matches!(self, WallKind::LennardJones(_))
    }

    /// Dummy layers that cover the support of a kernel at h/Δx.
    pub fn layers(&self, kernel: KernelKind, h_over_dx: f64) -> usize {
        match self {
            WallKind::Adami { layers: Some(n) }
            | WallKind::MorrisFictitious { layers: Some(n) } => *n,
            _ => (kernel.support() * h_over_dx).ceil() as usize,
        }
    }
}

/// A checked variant.
#[derive(Clone, Debug, Serialize)]
pub struct Variant {
    pub name: String,
    pub description: String,
    pub kernel: KernelKind,
    pub density: DensityKind,
    pub viscosity: ViscosityKind,
    pub wall: WallKind,
    pub eos: Eos,
    pub integrator: Integrator,
    pub h_over_dx: Option<f64>,
    pub delta: f64,
    /// Viscous length of the sound-speed rule is h (else L).
    pub local_sound_speed: bool,
    pub delta_sph: f64,
    pub density_bound: f64,
    pub wall_continuity: WallContinuity,
}

fn positive(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::InvalidValue {
            key: key.into(),
            value: v.to_string(),
            reason: "must be a finite number > 0".into(),
        })
    }
}

impl VariantSpec {
    pub fn check(&self) -> Result<Variant> {
        let name = registry::lookup(Family::Kernel, &self.kernel)?.name;
        // `KernelKind::name` is the one map between kinds and registry names.
        let kernel = KernelKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .unwrap_or(KernelKind::Gaussian);
        let density = match registry::lookup(Family::Density, &self.density)?.name {
            "continuity" => DensityKind::Continuity,
            "continuity-delta" => DensityKind::ContinuityDeltaSph,
            "summation-tvf" => DensityKind::SummationTvf,
            _ => DensityKind::Summation,
        };
        let viscosity = match registry::lookup(Family::Viscosity, &self.viscosity)?.name {
            "morris" => ViscosityKind::Morris,
            _ => ViscosityKind::Monaghan,
        };
        let wall_name = registry::lookup(Family::Wall, &self.wall)?.name;
        let lj = &self.lennard_jones;
        positive("lennard_jones.r0_over_dx", lj.r0_over_dx)?;
        positive("lennard_jones.d_over_umax2", lj.d_over_umax2)?;
        if lj.n1 <= lj.n2 || lj.n2 < 1 {
            return Err(Error::InvalidValue {
                key: "lennard_jones.n1/n2".into(),
                value: format!("({}, {})", lj.n1, lj.n2),
                reason: "need n1 > n2 >= 1 for a repulsive core".into(),
            });
        }
        let wall = match wall_name {
            "lennard-jones" => WallKind::LennardJones(lj.clone()),
            _ => {
                if self.wall_layers == Some(0) {
                    return Err(Error::InvalidValue {
                        key: "wall_layers".into(),
                        value: "0".into(),
                        reason: "need at least one layer".into(),
                    });
                }
                let layers = self.wall_layers;
                if wall_name == "adami" {
                    WallKind::Adami { layers }
                } else {
                    WallKind::MorrisFictitious { layers }
                }
            }
        };
        let background = self.background;
        if !background.is_finite() || background < 0.0 {
            return Err(Error::InvalidValue {
                key: "background".into(),
                value: background.to_string(),
                reason: "must be >= 0".into(),
            });
        }
        let eos = match registry::lookup(Family::Eos, &self.eos)?.name {
            "morris" => Eos::Morris,
            "linear" => Eos::Linear { background },
            _ => Eos::Tait { background },
        };
        let integrator = match registry::lookup(Family::Integrator, &self.integrator)?.name {
            "kdk" => Integrator::KickDriftKick,
            _ => Integrator::SymplecticEuler,
        };
        if let Some(h) = self.h_over_dx {
            positive("h_over_dx", h)?;
        }
        let delta = positive("delta", self.delta)?;
        let density_bound = positive("density_bound", self.density_bound)?;
        let v = Variant {
            name: self.name.clone(),
            description: self.description.clone(),
            kernel,
            density,
            viscosity,
            wall,
            eos,
            integrator,
            h_over_dx: self.h_over_dx,
            delta,
            density_bound,
            delta_sph: positive("delta_sph", self.delta_sph)?,
            local_sound_speed: match self.sound_speed.as_str() {
                "morris" => false,
                "morris-local" => true,
                other => {
                    return Err(Error::UnknownComponent {
                        family: "sound_speed",
                        name: other.into(),
                        allowed: "morris, morris-local".into(),
                        suggestion: registry::nearest(other, &["morris", "morris-local"]),
                    })
                }
            },
            wall_continuity: self.wall_continuity,
        };
        if let Some(h) = v.h_over_dx {
            check_h_over_dx(&v, h)?;
        }
        Ok(v)
    }
}

/// Checks the smoothing length a run will use (the variant's, or the scene's default).
pub fn check_h_over_dx(v: &Variant, h_over_dx: f64) -> Result<()> {
    positive("h_over_dx", h_over_dx)?;
    let WallKind::LennardJones(lj) = &v.wall else {
        return Ok(());
    };
    if lj.r0_over_dx >= v.kernel.support() * h_over_dx {
        return Err(Error::InvalidValue {
            key: "lennard_jones.r0_over_dx".into(),
            value: lj.r0_over_dx.to_string(),
            reason: format!(
                "must be below the kernel support {} dx",
                v.kernel.support() * h_over_dx
            ),
        });
    }
    Ok(())
}

/// Folders searched for `NAME.toml`: ./variants, then the crate's own variants/.
pub fn search_dirs() -> Vec<PathBuf> {
    let mut d = vec![PathBuf::from("variants")];
    let own = Path::new(env!("CARGO_MANIFEST_DIR")).join("variants");
    if own != d[0] {
        d.push(own);
    }
    d
}

/// Names of the variant files in the first search folder that exists.
pub fn known_names() -> Vec<String> {
    for dir in search_dirs() {
        if let Ok(rd) = std::fs::read_dir(&dir) {
            let mut v: Vec<String> = rd
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
                .collect();
            v.sort();
            return v;
        }
    }
    Vec::new()
}

/// Paths of every variant file, sorted by name.
pub fn all_paths() -> Vec<PathBuf> {
    known_names()
        .iter()
        .filter_map(|n| resolve(n).ok())
        .collect()
}

/// A path (anything with a `/` or ending in `.toml`) or a name in the search folders.
pub fn resolve(name_or_path: &str) -> Result<PathBuf> {
    let p = Path::new(name_or_path);
    if name_or_path.ends_with(".toml") || name_or_path.contains('/') {
        return Ok(p.to_path_buf());
    }
    for dir in search_dirs() {
        let c = dir.join(format!("{name_or_path}.toml"));
        if c.is_file() {
            return Ok(c);
        }
    }
    let known = known_names();
    let refs: Vec<&str> = known.iter().map(String::as_str).collect();
    Err(Error::UnknownVariant {
        name: name_or_path.to_string(),
        suggestion: registry::nearest(name_or_path, &refs),
        known: known.join(", "),
    })
}

/// Reads, parses and checks a variant by name or path.
pub fn load(name_or_path: &str) -> Result<Variant> {
    let path = resolve(name_or_path)?;
    let text = std::fs::read_to_string(&path).map_err(|source| Error::VariantIo {
        path: path.clone(),
        source,
    })?;
    let spec: VariantSpec = toml::from_str(&text).map_err(|e| Error::VariantParse {
        path: path.clone(),
        message: e.message().to_string(),
    })?;
    spec.check().map_err(|e| match e {
        // Name the file in every error about its content.
        Error::UnknownComponent { .. } | Error::InvalidValue { .. } => Error::VariantParse {
            path: path.clone(),
            message: e.to_string(),
        },
        other => other,
    })
}
