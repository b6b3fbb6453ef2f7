//! The one static list of component names. The variant parser, `sphbench list` and the
//! "did you mean" in errors all read this table, so a name exists in one place only.

use crate::error::Error;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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

#[derive(Debug)]
pub struct Component {
    pub family: Family,
    pub name: &'static str,
    pub summary: &'static str,
    pub citation: &'static str,
}

pub static COMPONENTS: &[Component] = &[
    Component {
        family: Family::Kernel,
        name: "cubic",
        summary: "cubic B-spline M4, support 2h, sigma = 10/(7 pi)",
        citation: "Monaghan & Lattanzio 1985",
    },
    Component {
        family: Family::Kernel,
        name: "quintic",
        summary: "quintic B-spline M6, support 3h, sigma = 7/(478 pi)",
        citation: "Morris, Fox & Zhu 1997",
    },
    Component {
        family: Family::Kernel,
        name: "wendland-c2",
        summary: "Wendland C2, support 2h, sigma = 7/(4 pi)",
        citation: "Wendland 1995; Dehnen & Aly 2012",
    },
    Component {
        family: Family::Kernel,
        name: "wendland-c4",
        summary: "Wendland C4, support 2h, sigma = 9/(4 pi)",
        citation: "Wendland 1995; Dehnen & Aly 2012",
    },
    Component {
        family: Family::Kernel,
        name: "gaussian",
        summary: "Gaussian truncated at 3h, renormalised",
        citation: "Gingold & Monaghan 1977",
    },
    Component {
        family: Family::Density,
        name: "continuity",
        summary: "d rho/dt = sum m_b v_ab . grad W (paper eq. 9)",
        citation: "Monaghan 1992; Morris et al. 1997",
    },
    Component {
        family: Family::Density,
        name: "continuity-delta",
        summary: "continuity plus delta-SPH diffusion 2 delta h c sum V_b (rho_a - rho_b) F_ab, delta = 0.1",
        citation: "Molteni & Colagrossi 2009; Marrone et al. 2011",
    },
    Component {
        family: Family::Density,
        name: "summation",
        summary: "rho = sum m_b W_ab, wall particles included",
        citation: "Monaghan 1992",
    },
    Component {
        family: Family::Density,
        name: "summation-tvf",
        summary: "summation density, particles advected with the transport velocity (background pressure c^2 rho0)",
        citation: "Adami, Hu & Adams 2013",
    },
    Component {
        family: Family::Viscosity,
        name: "morris",
        summary: "sum m_b (mu_a+mu_b) v_ab (r.gradW)/(rho_a rho_b (r^2+eta^2)), mu = rho nu",
        citation: "Morris, Fox & Zhu 1997",
    },
    Component {
        family: Family::Viscosity,
        name: "monaghan",
        summary: "laminar projected operator, 2(d+2) nu (v.r)/(r^2+eta^2) grad W",
        citation: "Monaghan 2005; Sun et al. 2017",
    },
    Component {
        family: Family::Wall,
        name: "lennard-jones",
        summary: "one row of wall particles at dx/2 in every sum, LJ repulsion for r < r0",
        citation: "Monaghan 1994; Liu & Liu 2003",
    },
    Component {
        family: Family::Wall,
        name: "adami",
        summary: "dummy-particle layers to the kernel support, extrapolated pressure, no-slip dummy velocity",
        citation: "Adami, Hu & Adams 2012",
    },
    Component {
        family: Family::Wall,
        name: "morris-fictitious",
        summary: "lattice layers to the kernel support at rho0, viscous v_ab = beta (v_a - v_w), beta = min(1.5, 1 + d_b/d_a)",
        citation: "Morris, Fox & Zhu 1997",
    },
    Component {
        family: Family::Eos,
        name: "morris",
        summary: "P = c^2 rho (paper eq. 3)",
        citation: "Morris, Fox & Zhu 1997",
    },
    Component {
        family: Family::Eos,
        name: "linear",
        summary: "P = c^2 (rho - rho0) + background c^2 rho0",
        citation: "Adami, Hu & Adams 2013",
    },
    Component {
        family: Family::Eos,
        name: "tait",
        summary: "P = rho0 c^2/7 ((rho/rho0)^7 - 1) + background c^2 rho0",
        citation: "Cole 1948; Monaghan 1994",
    },
    Component {
        family: Family::Integrator,
        name: "kdk",
        summary: "kick-drift-kick (velocity Verlet), one rate evaluation per step",
        citation: "Verlet 1967; PySPH TransportVelocityStep",
    },
    Component {
        family: Family::Integrator,
        name: "symplectic-euler",
        summary: "semi-implicit Euler, first order",
        citation: "Hairer, Lubich & Wanner 2006",
    },
];

/// Names of a family, in registry order.
pub fn names(family: Family) -> Vec<&'static str> {
    COMPONENTS
        .iter()
        .filter(|c| c.family == family)
        .map(|c| c.name)
        .collect()
}

/// Checks `name` against the family; an unknown name is answered with the allowed ones and
/// the nearest match.
pub fn lookup(family: Family, name: &str) -> Result<&'static Component, Error> {
    COMPONENTS
        .iter()
        .find(|c| c.family == family && c.name == name)
        .ok_or_else(|| {
            let allowed = names(family);
            Error::UnknownComponent {
                family: family.key(),
                name: name.to_string(),
                suggestion: nearest(name, &allowed),
                allowed: allowed.join(", "),
            }
        })
}

/// The candidate closest to `name` by edit distance, if it is plausibly a misspelling.
pub fn nearest(name: &str, candidates: &[&str]) -> Option<String> {
    candidates
        .iter()
        .map(|c| (levenshtein(name, c), *c))
        .min()
        .filter(|(d, c)| *d <= 3.max(c.len() / 3))
        .map(|(_, c)| c.to_string())
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parser finds a kernel kind by `KernelKind::name`, so the two lists must agree.
    #[test]
    fn every_registry_kernel_has_a_kind_of_that_name() {
        let kinds: Vec<&str> = crate::variant::KernelKind::ALL
            .iter()
            .map(|k| k.name())
            .collect();
        assert_eq!(kinds, names(Family::Kernel));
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
