//! The one static list of scheme components. The variant parser, `sphbench list`, the study
//! matrix and the "did you mean" in errors all read this table; each entry carries the enum
//! value it stands for, so parsing a name can never fall through to a wrong component.

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::executor::Integrator;
pub use crate::suggest::nearest;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Family {
    Kernel,
    Density,
    Viscosity,
    Wall,
    Eos,
    Integrator,
}

impl Family {
    pub const ALL: [Family; 6] = [
        Family::Kernel,
        Family::Density,
        Family::Viscosity,
        Family::Wall,
        Family::Eos,
        Family::Integrator,
    ];

    /// The variant key of the family.
    pub fn key(self) -> &'static str {
        match self {
            Family::Kernel => "kernel",
            Family::Density => "density",
            Family::Viscosity => "viscosity",
            Family::Wall => "wall",
            Family::Eos => "eos",
            Family::Integrator => "integrator",
        }
    }
}

pub use crate::kernel::KernelKind;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DensityKind {
    Continuity,
    Summation,
    ContinuityDeltaSph,
    SummationTvf,
    ContinuityTvf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ViscosityKind {
    Morris,
    Monaghan,
    LeastSquares,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallName {
    LennardJones,
    Adami,
    MorrisFictitious,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EosName {
    Morris,
    Linear,
    Tait,
}

/// What a component name stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Value {
    Kernel(KernelKind),
    Density(DensityKind),
    Viscosity(ViscosityKind),
    Wall(WallName),
    Eos(EosName),
    Integrator(Integrator),
}

#[derive(Debug)]
pub struct Component {
    pub family: Family,
    pub name: &'static str,
    pub summary: &'static str,
    pub citation: &'static str,
    pub value: Value,
}

macro_rules! component {
    ($fam:ident, $name:expr, $val:expr, $summary:expr, $cite:expr) => {
        Component {
            family: Family::$fam,
            name: $name,
            summary: $summary,
            citation: $cite,
            value: $val,
        }
    };
}

/// A kernel's entry, from its type's own constants.
struct KernelEntry(KernelKind);

impl crate::kernel::KernelVisitor for KernelEntry {
    type Out = Component;
    fn visit<K: crate::kernel::Kernel>(self) -> Component {
        component!(
            Kernel,
            K::NAME,
            Value::Kernel(self.0),
            K::SUMMARY,
            K::CITATION
        )
    }
}

/// The kernels' entries, in `KernelKind::ALL` order: a new kernel needs no line here.
static KERNELS: std::sync::LazyLock<Vec<Component>> = std::sync::LazyLock::new(|| {
    KernelKind::ALL
        .iter()
        .map(|&k| k.visit(KernelEntry(k)))
        .collect()
});

/// The components besides the kernels, which [`KERNELS`] lists from their types.
pub static COMPONENTS: &[Component] = &[
    component!(Density, "continuity", Value::Density(DensityKind::Continuity),
        "d rho/dt = sum m_b v_ab . grad W (paper eq. 9)", "Monaghan 1992; Morris et al. 1997"),
    component!(Density, "continuity-delta", Value::Density(DensityKind::ContinuityDeltaSph),
        "continuity plus delta-SPH diffusion 2 delta h c sum V_b (rho_a - rho_b) F_ab",
        "Molteni & Colagrossi 2009; Marrone et al. 2011"),
    component!(Density, "summation", Value::Density(DensityKind::Summation),
        "rho = sum m_b W_ab, wall particles included", "Monaghan 1992"),
    component!(Density, "summation-tvf", Value::Density(DensityKind::SummationTvf),
        "summation density, particles advected with the transport velocity (background pressure c^2 rho0)",
        "Adami, Hu & Adams 2013"),
    component!(Density, "continuity-tvf", Value::Density(DensityKind::ContinuityTvf),
        "continuity plus delta-SPH diffusion (the EDAC pressure equation), particles advected with the transport velocity",
        "Adami, Hu & Adams 2013; Ramachandran & Puri 2019"),
    component!(Viscosity, "morris", Value::Viscosity(ViscosityKind::Morris),
        "sum m_b (mu_a+mu_b) v_ab (r.gradW)/(rho_a rho_b (r^2+eta^2)), mu = rho nu",
        "Morris, Fox & Zhu 1997"),
    component!(Viscosity, "monaghan", Value::Viscosity(ViscosityKind::Monaghan),
        "laminar projected operator, 2(d+2) nu (v.r)/(r^2+eta^2) grad W", "Monaghan 2005; Sun et al. 2017"),
    component!(Viscosity, "least-squares", Value::Viscosity(ViscosityKind::LeastSquares),
        "kernel-weighted least-squares Laplacian, exact for quadratic fields on any arrangement (implicit viscous step only)",
        "Tamai & Koshizuka 2014"),
    component!(Wall, "lennard-jones", Value::Wall(WallName::LennardJones),
        "one row of wall particles on the wall line in every sum, LJ repulsion for r < r0",
        "Monaghan 1994; Liu & Liu 2003"),
    component!(Wall, "adami", Value::Wall(WallName::Adami),
        "dummy-particle layers to the kernel support, extrapolated pressure, no-slip dummy velocity",
        "Adami, Hu & Adams 2012"),
    component!(Wall, "morris-fictitious", Value::Wall(WallName::MorrisFictitious),
        "lattice layers to the kernel support at rho0, viscous v_ab = beta (v_a - v_w), beta = min(1.5, 1 + d_b/d_a)",
        "Morris, Fox & Zhu 1997"),
    component!(Eos, "morris", Value::Eos(EosName::Morris), "P = c^2 rho (paper eq. 3)", "Morris, Fox & Zhu 1997"),
    component!(Eos, "linear", Value::Eos(EosName::Linear),
        "P = c^2 (rho - rho0) + background c^2 rho0", "Adami, Hu & Adams 2013"),
    component!(Eos, "tait", Value::Eos(EosName::Tait),
        "P = rho0 c^2/7 ((rho/rho0)^7 - 1) + background c^2 rho0", "Cole 1948; Monaghan 1994"),
    component!(Integrator, "kdk-lagged", Value::Integrator(Integrator::KdkLagged),
        "kick-drift-kick with rates at the half-step velocity and density; one rate evaluation per step; first order in the viscous and continuity terms (not velocity Verlet)",
        "PySPH TransportVelocityStep; Adami et al. 2013"),
    component!(Integrator, "symplectic-euler", Value::Integrator(Integrator::SymplecticEuler),
        "semi-implicit Euler, first order", "Hairer, Lubich & Wanner 2006"),
    component!(Integrator, "predictor-corrector", Value::Integrator(Integrator::PredictorCorrector),
        "midpoint predictor-corrector, two rate evaluations per step, second order",
        "Monaghan 1989; PySPH WCSPHStep"),
];

/// Every component: the kernels, then the rest.
pub fn all() -> impl Iterator<Item = &'static Component> {
    KERNELS.iter().chain(COMPONENTS)
}

/// The components of a family, in registry order.
pub fn of(family: Family) -> impl Iterator<Item = &'static Component> {
    all().filter(move |c| c.family == family)
}

/// Names of a family, in registry order.
pub fn names(family: Family) -> Vec<&'static str> {
    of(family).map(|c| c.name).collect()
}

/// The registry name of a component value.
pub fn name_of(value: Value) -> &'static str {
    all().find(|c| c.value == value).map_or("?", |c| c.name)
}

/// Checks `name` against the family; an unknown name is answered with the allowed ones and
/// the nearest match.
pub fn lookup(family: Family, name: &str) -> Result<&'static Component, Error> {
    of(family).find(|c| c.name == name).ok_or_else(|| {
        let allowed = names(family);
        Error::UnknownComponent {
            family: family.key(),
            name: name.to_string(),
            suggestion: nearest(name, &allowed),
            allowed: allowed.join(", "),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every name is unique within its family and maps back from its value.
    #[test]
    fn names_and_values_are_one_to_one() {
        for fam in Family::ALL {
            let ns = names(fam);
            let mut sorted = ns.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), ns.len(), "{fam:?}");
        }
        for c in all() {
            assert_eq!(name_of(c.value), c.name);
        }
    }

    /// Every registry kernel carries its type's name, support and inflection point, and
    /// every kernel type is in the registry.
    #[test]
    fn registry_kernels_agree_with_their_types() {
        use crate::kernel::{Kernel, KernelVisitor};
        struct Of;
        impl KernelVisitor for Of {
            type Out = (&'static str, f64, f64, f64);
            fn visit<K: Kernel>(self) -> Self::Out {
                (K::NAME, K::SUPPORT, K::INFLECTION, K::SIGMA_2D)
            }
        }
        let kernels: Vec<&Component> = of(Family::Kernel).collect();
        assert_eq!(kernels.len(), KernelKind::ALL.len());
        for c in kernels {
            let Value::Kernel(k) = c.value else {
                panic!("{} is not a kernel", c.name)
            };
            let (name, support, inflection, _) = k.visit(Of);
            assert_eq!((c.name, k.name()), (name, name));
            assert_eq!(k.support(), support);
            assert_eq!(k.inflection(), inflection);
            assert!(inflection > 0.0 && inflection < support, "{name}");
            assert_eq!(lookup(Family::Kernel, name).unwrap().value, c.value);
        }
    }

    #[test]
    fn misspelt_name_gets_nearest_match() {
        let e = lookup(Family::Kernel, "wendland-c3")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("did you mean 'wendland-c2'") || e.contains("did you mean 'wendland-c4'"),
            "{e}"
        );
        let e = lookup(Family::Viscosity, "moris").unwrap_err().to_string();
        assert!(
            e.contains("did you mean 'morris'") && e.contains("allowed: morris, monaghan"),
            "{e}"
        );
        assert!(lookup(Family::Kernel, "cubic").is_ok());
    }
}
