//! Variants: a map of checked keys (`keys::KEYS`), read from a TOML file, from the file's
//! `base` and from inline overrides, then turned into a [`Variant`] with an enum per
//! family. `dispatch::physics` matches those enums once and picks the pair loop.
//!
//! A variant is named `recommended`, a file's own name, or a derived name such as
//! `recommended+viscosity=monaghan`: the base's name and the overrides in key-table order,
//! so the same variant always has the same name in every table.
//!
//! Length: about 550 lines of code (loading, overrides, naming, checks) and their unit tests.

pub mod keys;
pub mod parse;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::executor::Integrator;
use crate::registry::{
    self, DensityKind, EosName, Family, KernelKind, Value, ViscosityKind, WallName,
};
use crate::scheme::eos::Eos;
use parse::{Map, Origin, Val};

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
    /// The walls are left out of the continuity sum.
    Excluded,
}

/// Lennard-Jones wall parameters (paper eq. 11, corrected cut-off) and the wall row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LennardJonesSpec {
    pub n1: i32,
    pub n2: i32,
    /// r₀ in units of the fluid spacing Δx.
    pub r0_over_dx: f64,
    /// D in units of U_max².
    pub d_over_umax2: f64,
    /// Row spacing in Δx, particle mass in ρ₀Δx² and density in ρ₀.
    pub spacing: f64,
    pub mass: f64,
    pub density: f64,
    /// Wall particles carry zero pressure (else the EOS at their density).
    pub zero_pressure: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    pub fn needed_layers(kernel: KernelKind, h_over_dx: f64) -> usize {
        (kernel.support() * h_over_dx).ceil() as usize
    }

    /// The layers the wall has at h/Δx.
    pub fn layers(&self, kernel: KernelKind, h_over_dx: f64) -> usize {
        match self {
            WallKind::Adami { layers: Some(n) }
            | WallKind::MorrisFictitious { layers: Some(n) } => *n,
            _ => Self::needed_layers(kernel, h_over_dx),
        }
    }
}

/// Moving walls start along the problem's ramp, or impulsively.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LidStart {
    Ramp,
    Impulsive,
}

/// A checked variant.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    pub c_over_u: Option<f64>,
    /// η/h of the viscous regularisation r² + η² (None: 0.1).
    pub viscosity_eta: Option<f64>,
    pub delta_sph: f64,
    /// Background pressure of the transport velocity, in c²ρ₀.
    pub tvf_background: f64,
    pub density_bound: f64,
    pub wall_continuity: WallContinuity,
    /// Adami dummy velocities extrapolated linearly in the wall distance (else mirrored).
    #[serde(default)]
    pub wall_velocity_linear: bool,
    /// Integrated densities scaled back to fill the fluid's area after every step.
    pub volume_correction: bool,
    pub lid_start: LidStart,
    pub cfl: f64,
    pub fourier: Option<f64>,
    pub force_cfl: f64,
    /// The implicit viscous step (None: the viscous term is explicit).
    #[serde(default)]
    pub viscous: Option<crate::executor::ImplicitViscosity>,
    /// Every scheme key's resolved value as text, in key-table order (the study matrix, the
    /// result store and the tables read it).
    pub settings: Vec<(String, String)>,
    /// Where each of `settings` came from: "FILE line N", "default" or "override 'k=v'".
    #[serde(default)]
    pub origins: Vec<String>,
    /// The files read, the named one first, then its bases.
    #[serde(default)]
    pub files: Vec<PathBuf>,
}

impl Variant {
    /// The resolved value of a key, as text.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.settings
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The registry name of a family's component.
    pub fn component(&self, family: Family) -> &'static str {
        let name = |v| registry::name_of(v);
        match family {
            Family::Kernel => name(Value::Kernel(self.kernel)),
            Family::Density => name(Value::Density(self.density)),
            Family::Viscosity => name(Value::Viscosity(self.viscosity)),
            Family::Wall => match self.wall {
                WallKind::LennardJones(_) => name(Value::Wall(WallName::LennardJones)),
                WallKind::Adami { .. } => name(Value::Wall(WallName::Adami)),
                WallKind::MorrisFictitious { .. } => name(Value::Wall(WallName::MorrisFictitious)),
            },
            Family::Eos => name(Value::Eos(match self.eos {
                Eos::Morris => EosName::Morris,
                Eos::Linear { .. } => EosName::Linear,
                Eos::Tait { .. } => EosName::Tait,
            })),
            Family::Integrator => name(Value::Integrator(self.integrator)),
        }
    }

    /// This variant with overrides applied, named `self+key=value…` (key-table order).
    pub fn with(&self, overrides: &[(String, Val)]) -> Result<Variant> {
        let mut map = Map::new();
        for (k, v) in &self.settings {
            let val = match keys::get(k).map(|key| key.kind) {
                Some(keys::Kind::Float { .. } | keys::Kind::Int { .. }) => {
                    Val::Num(v.parse().unwrap_or(f64::NAN))
                }
                _ => Val::Text(v.clone()),
            };
            map.insert(
                keys::get(k).map_or("?", |key| key.name),
                (val, Origin::Default),
            );
        }
        let mut names = Vec::new();
        for (k, v) in overrides {
            parse::set(
                &mut map,
                k,
                v.clone(),
                Origin::Override(format!("{k}={}", v.text())),
            )?;
            names.push(k.as_str());
        }
        let suffix: String = keys::KEYS
            .iter()
            .filter(|key| names.contains(&key.name))
            .map(|key| format!("+{}={}", key.name, map[key.name].0.text()))
            .collect();
        let name = format!("{}{suffix}", self.name);
        let mut v = build(&map, name, self.description.clone())?;
        // A key the overrides leave keeps the file line it came from.
        for ((k, _), (o, own)) in v
            .settings
            .iter()
            .zip(v.origins.iter_mut().zip(&self.origins))
        {
            if !names.contains(&k.as_str()) {
                o.clone_from(own);
            }
        }
        v.files.clone_from(&self.files);
        Ok(v)
    }
}

fn text<'a>(map: &'a Map, key: &str) -> Option<&'a str> {
    match map.get(key) {
        Some((Val::Text(s), _)) => Some(s.as_str()),
        _ => None,
    }
}

fn num(map: &Map, key: &str) -> Option<f64> {
    match map.get(key) {
        Some((Val::Num(x), _)) => Some(*x),
        Some((Val::Text(s), _)) => s.parse().ok(),
        None => None,
    }
}

/// The component a family's key names (checked when it was set).
fn component(map: &Map, family: Family) -> Result<Value> {
    let name = text(map, family.key()).ok_or_else(|| Error::InvalidValue {
        key: family.key().into(),
        value: "(missing)".into(),
        reason: format!("required; allowed: {}", registry::names(family).join(", ")),
    })?;
    Ok(registry::lookup(family, name)?.value)
}

/// Turns a resolved map into a variant, with the checks across keys.
fn build(map: &Map, name: String, description: String) -> Result<Variant> {
    let kernel = match component(map, Family::Kernel)? {
        Value::Kernel(k) => k,
        _ => unreachable!("the kernel key holds a kernel"),
    };
    let density = match component(map, Family::Density)? {
        Value::Density(d) => d,
        _ => unreachable!("the density key holds a density form"),
    };
    let viscosity = match component(map, Family::Viscosity)? {
        Value::Viscosity(v) => v,
        _ => unreachable!("the viscosity key holds a viscous operator"),
    };
    let integrator = match component(map, Family::Integrator)? {
        Value::Integrator(i) => i,
        _ => unreachable!("the integrator key holds an integrator"),
    };
    let background = num(map, "background").unwrap_or(0.0);
    let eos = match component(map, Family::Eos)? {
        Value::Eos(EosName::Morris) => Eos::Morris,
        Value::Eos(EosName::Linear) => Eos::Linear { background },
        Value::Eos(EosName::Tait) => Eos::Tait { background },
        _ => unreachable!("the eos key holds an equation of state"),
    };
    let layers = num(map, "wall_layers").map(|x| x as usize);
    let lj = LennardJonesSpec {
        n1: num(map, "lennard_jones.n1").unwrap_or(12.0) as i32,
        n2: num(map, "lennard_jones.n2").unwrap_or(6.0) as i32,
        r0_over_dx: num(map, "lennard_jones.r0_over_dx").unwrap_or(0.5),
        d_over_umax2: num(map, "lennard_jones.d_over_umax2").unwrap_or(1.0),
        spacing: num(map, "wall_spacing").unwrap_or(0.5),
        mass: num(map, "wall_mass").unwrap_or(1.0),
        density: num(map, "wall_density").unwrap_or(1.0),
        zero_pressure: text(map, "wall_pressure") == Some("zero"),
    };
    if lj.n1 <= lj.n2 {
        return Err(Error::InvalidValue {
            key: "lennard_jones.n1/n2".into(),
            value: format!("({}, {})", lj.n1, lj.n2),
            reason: "need n1 > n2 for a repulsive core".into(),
        });
    }
    let wall = match component(map, Family::Wall)? {
        Value::Wall(WallName::LennardJones) => WallKind::LennardJones(lj),
        Value::Wall(WallName::Adami) => WallKind::Adami { layers },
        Value::Wall(WallName::MorrisFictitious) => WallKind::MorrisFictitious { layers },
        _ => unreachable!("the wall key holds a wall treatment"),
    };
    let (settings, origins) = keys::scheme_keys()
        .filter_map(|k| {
            map.get(k.name)
                .map(|(v, o)| ((k.name.to_string(), v.text()), o.to_string()))
        })
        .unzip();
    let v = Variant {
        name,
        description,
        kernel,
        density,
        viscosity,
        wall,
        eos,
        integrator,
        h_over_dx: num(map, "h_over_dx"),
        delta: num(map, "delta").unwrap_or(0.01),
        local_sound_speed: text(map, "sound_speed") == Some("morris-local"),
        c_over_u: num(map, "c_over_u"),
        viscosity_eta: num(map, "viscosity_eta"),
        delta_sph: num(map, "delta_sph").unwrap_or(0.1),
        tvf_background: num(map, "tvf_background").unwrap_or(1.0),
        density_bound: num(map, "density_bound").unwrap_or(1.0),
        wall_continuity: match text(map, "wall_continuity") {
            Some("prescribed") => WallContinuity::Prescribed,
            Some("excluded") => WallContinuity::Excluded,
            _ => WallContinuity::Kinematic,
        },
        wall_velocity_linear: text(map, "wall_velocity") == Some("linear"),
        volume_correction: text(map, "density_correction") == Some("volume"),
        lid_start: match text(map, "lid_start") {
            Some("impulsive") => LidStart::Impulsive,
            _ => LidStart::Ramp,
        },
        cfl: num(map, "cfl").unwrap_or(0.25),
        fourier: num(map, "fourier"),
        force_cfl: num(map, "force_cfl").unwrap_or(0.25),
        viscous: viscous_step(map)?,
        settings,
        origins,
        files: Vec::new(),
    };
    if let Some(h) = v.h_over_dx {
        check_h_over_dx(&v, h)?;
    }
    let implicit = v.viscous.is_some_and(|s| !s.only_where_binding);
    if v.viscosity == ViscosityKind::LeastSquares && !implicit {
        return Err(Error::InvalidValue {
            key: "viscosity".into(),
            value: "least-squares".into(),
            reason: "its weights belong to each particle's row, so it is assembled for the implicit viscous step only; set viscous_step = \"implicit\"".into(),
        });
    }
    if v.wall_velocity_linear && !matches!(v.wall, WallKind::Adami { .. }) {
        return Err(Error::InvalidValue {
            key: "wall_velocity".into(),
            value: "linear".into(),
            reason: "extrapolates Adami's dummy velocity; set wall = \"adami\"".into(),
        });
    }
    Ok(v)
}

/// The implicit viscous step's keys. Its tolerance is tied to the error budget: the solve's
/// relative error per step adds up over the 1/(λ_min Δt) steps in which the slowest mode
/// decays (about 10³ on cavity-re1 at nx = 160), so 10⁻⁸ keeps the sum near 10⁻⁵ U, a
/// hundredth of the 0.1 % of U the reports resolve.
fn viscous_step(map: &Map) -> Result<Option<crate::executor::ImplicitViscosity>> {
    let step = text(map, "viscous_step");
    if matches!(step, Some("implicit" | "auto")) {
        return Ok(Some(crate::executor::ImplicitViscosity {
            theta: num(map, "viscous_theta").unwrap_or(1.0),
            tolerance: num(map, "viscous_tolerance").unwrap_or(1e-8),
            max_iterations: num(map, "viscous_max_iterations").unwrap_or(200.0) as usize,
            only_where_binding: step == Some("auto"),
        }));
    }
    let stray = [
        "viscous_theta",
        "viscous_tolerance",
        "viscous_max_iterations",
    ];
    match stray.into_iter().find(|k| map.contains_key(*k)) {
        Some(k) => Err(Error::InvalidValue {
            key: k.into(),
            value: map[k].0.text(),
            reason: "applies to the implicit viscous step only; set viscous_step = \"implicit\" or \"auto\"".into(),
        }),
        None => Ok(None),
    }
}

/// Checks the smoothing length a run will use (the variant's, or the problem's default)
/// against the keys that depend on it.
pub fn check_h_over_dx(v: &Variant, h_over_dx: f64) -> Result<()> {
    let need = WallKind::needed_layers(v.kernel, h_over_dx);
    match &v.wall {
        WallKind::LennardJones(lj) if lj.r0_over_dx >= v.kernel.support() * h_over_dx => {
            Err(Error::InvalidValue {
                key: "lennard_jones.r0_over_dx".into(),
                value: crate::error::short(lj.r0_over_dx),
                reason: format!(
                    "must be below the kernel support {} dx",
                    crate::error::short(v.kernel.support() * h_over_dx)
                ),
            })
        }
        WallKind::Adami { layers: Some(n) } | WallKind::MorrisFictitious { layers: Some(n) }
            if *n < need =>
        {
            Err(Error::InvalidValue {
                key: "wall_layers".into(),
                value: n.to_string(),
                reason: format!(
                    "thinner than the kernel support ({need} layers at h/dx = {} with the {}): the wall would be missing from the sums",
                    crate::error::short(h_over_dx),
                    v.component(Family::Kernel)
                ),
            })
        }
        _ => Ok(()),
    }
}

/// Folders searched for `NAME.toml`: $SPHBENCH_VARIANTS, ./variants, then the crate's own.
pub fn search_dirs() -> Vec<PathBuf> {
    let mut d: Vec<PathBuf> = std::env::var_os("SPHBENCH_VARIANTS")
        .map(PathBuf::from)
        .into_iter()
        .collect();
    d.push(PathBuf::from("variants"));
    let own = Path::new(env!("CARGO_MANIFEST_DIR")).join("variants");
    if !d.contains(&own) {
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
        let with_toml = PathBuf::from(format!("{name_or_path}.toml"));
        if !p.exists() && !name_or_path.ends_with(".toml") && with_toml.is_file() {
            return Err(Error::InvalidValue {
                key: "variant".into(),
                value: name_or_path.to_string(),
                reason: format!("no such file; did you mean '{}'?", with_toml.display()),
            });
        }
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

/// The file a `base` names, as its file means it: a path relative to the file's own
/// folder, or a name looked up beside the file first, then in the search folders. The
/// working folder plays no part, so a file means the same from wherever it is run.
fn resolve_base(base: &str, file: &Path, origin: &Origin) -> Result<PathBuf> {
    let dir = file.parent().unwrap_or(Path::new(""));
    let beside = if base.ends_with(".toml") || base.contains('/') {
        dir.join(base)
    } else {
        dir.join(format!("{base}.toml"))
    };
    let found = if beside.is_file() || base.ends_with(".toml") || base.contains('/') {
        beside
    } else {
        resolve(base)?
    };
    if !found.is_file() {
        return Err(Error::VariantParse {
            path: file.to_path_buf(),
            message: format!(
                "{origin}: base {base:?} is {}, which is not a file",
                found.display()
            ),
        });
    }
    Ok(found)
}

/// The defaults of every key that has one.
fn defaults() -> Map {
    let mut map = Map::new();
    for k in keys::KEYS {
        if let Some(d) = k.default {
            let val = match k.kind {
                keys::Kind::Float { .. } | keys::Kind::Int { .. } => {
                    Val::Num(d.parse().unwrap_or(f64::NAN))
                }
                _ => Val::Text(d.to_string()),
            };
            map.insert(k.name, (val, Origin::Default));
        }
    }
    map
}

/// The largest variant file read (the shipped ones are under 2 KB).
const FILE_LIMIT: u64 = 256 * 1024;

/// The longest `base` chain followed (the shipped ones are two deep).
pub const MAX_BASE_DEPTH: usize = 16;

/// Reads a variant file into its resolved map, following `base` (cycles and chains deeper
/// than [`MAX_BASE_DEPTH`] refused); `chain` gathers the files read, canonical. The name and
/// description are the file's own: a file without `name` is named after the file (its
/// stem), never after its base.
fn read(path: &Path, chain: &mut Vec<PathBuf>) -> Result<(Map, String, String)> {
    let canon = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    if chain.len() >= MAX_BASE_DEPTH {
        return Err(Error::VariantParse {
            path: path.to_path_buf(),
            message: format!("its base chain is deeper than {MAX_BASE_DEPTH} files"),
        });
    }
    if chain.contains(&canon) {
        return Err(Error::VariantParse {
            path: path.to_path_buf(),
            message: "its base chain comes back to it".into(),
        });
    }
    chain.push(canon);
    let source = crate::output::read_text(path, FILE_LIMIT).map_err(|source| Error::VariantIo {
        path: path.to_path_buf(),
        source,
    })?;
    let entries = parse::parse_file(&source, path)?;
    let base = entries
        .iter()
        .find(|(k, _, _)| k == "base")
        .map(|(_, v, o)| (v.clone(), o.clone()));
    let mut map = match &base {
        Some((Val::Text(b), o)) => read(&resolve_base(b, path, o)?, chain)?.0,
        Some((v, o)) => {
            return Err(Error::InvalidValue {
                key: format!("base ({o})"),
                value: v.text(),
                reason: "must be a variant name or path".into(),
            })
        }
        None => defaults(),
    };
    map.remove("name");
    map.remove("description");
    let mut seen_keys = BTreeSet::new();
    for (k, v, origin) in entries {
        if !seen_keys.insert(k.clone()) {
            return Err(Error::VariantParse {
                path: path.to_path_buf(),
                message: format!("{origin}: duplicate key {k}"),
            });
        }
        if k != "base" {
            parse::set(&mut map, &k, v, origin)?;
        }
    }
    let name = match text(&map, "name") {
        Some(n) => n.to_string(),
        None => file_name(path)?,
    };
    check_name_is_its_own(&name, path)?;
    let description = match (text(&map, "description"), base) {
        (Some(d), _) => d.to_string(),
        (None, Some((b, _))) => format!("{} with the changes in {}", b.text(), path.display()),
        (None, None) => String::new(),
    };
    Ok((map, name, description))
}

/// The name of a file without one: its stem, which must be a valid variant name.
fn file_name(path: &Path) -> Result<String> {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if !parse::valid_name(&stem) {
        return Err(Error::VariantParse {
            path: path.to_path_buf(),
            message: format!(
                "no name, and the file name {stem:?} is not a valid one (letters, digits and . _ - + =): add a name key"
            ),
        });
    }
    Ok(stem)
}

/// A file may not take the name of a variant of the search folders that it is not: its
/// rows, outputs and store records would pass for that variant's.
fn check_name_is_its_own(name: &str, path: &Path) -> Result<()> {
    if !known_names().iter().any(|k| k == name) {
        return Ok(());
    }
    let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    match resolve(name) {
        Ok(own) if canon(&own) != canon(path) => Err(Error::VariantParse {
            path: path.to_path_buf(),
            message: format!(
                "it is named '{name}', the name of {}; give it a name of its own",
                own.display()
            ),
        }),
        _ => Ok(()),
    }
}

/// Reads, parses and checks a variant: a name or path, optionally followed by overrides
/// (`recommended+viscosity=monaghan`). Overrides set scheme keys only: a `name`, a
/// `description` or a `base` belongs in a variant file.
pub fn load(spec: &str) -> Result<Variant> {
    let (base, overrides) = parse::split_spec(spec)?;
    if let Some((k, v)) = overrides
        .iter()
        .find(|(k, _)| matches!(k.as_str(), "name" | "description" | "base"))
    {
        return Err(Error::InvalidValue {
            key: format!("variant override '{k}={}'", v.text()),
            value: spec.to_string(),
            reason: format!(
                "{k} cannot be overridden inline (overrides set scheme keys); write a variant file with its own name and base"
            ),
        });
    }
    let path = resolve(&base)?;
    let mut chain = Vec::new();
    let (map, name, description) = read(&path, &mut chain)?;
    let mut v = build(&map, name, description)?;
    v.files = chain;
    if overrides.is_empty() {
        Ok(v)
    } else {
        v.with(&overrides)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_own(name: &str) -> Variant {
        load(&format!(
            "{}/variants/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap()
    }

    #[test]
    fn overrides_make_a_stable_name_and_change_one_key() {
        let r = load_own("recommended");
        let m = r
            .with(&[
                ("viscosity".into(), Val::Text("monaghan".into())),
                ("kernel".into(), Val::Text("cubic".into())),
            ])
            .unwrap();
        assert_eq!(m.name, "recommended+kernel=cubic+viscosity=monaghan");
        assert_eq!(m.viscosity, ViscosityKind::Monaghan);
        assert_eq!(m.kernel, KernelKind::Cubic);
        let changed: Vec<&String> = m
            .settings
            .iter()
            .zip(&r.settings)
            .filter(|(a, b)| a.1 != b.1)
            .map(|(a, _)| &a.0)
            .collect();
        assert_eq!(changed, ["kernel", "viscosity"]);
        let e = r
            .with(&[("viscosity".into(), Val::Text("moris".into()))])
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean 'morris'"), "{e}");
    }

    #[test]
    fn a_file_with_a_base_overrides_single_keys() {
        let dir = tempfile::tempdir().unwrap();
        let own = format!("{}/variants/recommended.toml", env!("CARGO_MANIFEST_DIR"));
        let f = dir.path().join("mine.toml");
        std::fs::write(
            &f,
            format!("name = \"mine\"\nbase = \"{own}\"\nviscosity = \"monaghan\"\n"),
        )
        .unwrap();
        let v = load(&f.to_string_lossy()).unwrap();
        assert_eq!(v.name, "mine");
        assert_eq!(v.viscosity, ViscosityKind::Monaghan);
        // Two levels of base: recommended sets the density, recommended-summation the kernel.
        assert_eq!(v.density, DensityKind::ContinuityTvf);
        assert_eq!(v.kernel, KernelKind::Quintic);
        let g = dir.path().join("loop.toml");
        std::fs::write(&g, format!("name = \"loop\"\nbase = \"{}\"\n", g.display())).unwrap();
        assert!(load(&g.to_string_lossy())
            .unwrap_err()
            .to_string()
            .contains("comes back"));
    }
}
