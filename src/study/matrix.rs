//! The convergence study's runs, as data: bases, one factor at a time around each, an h/Δx
//! sweep per kernel, a small full factorial, the search for the smallest working departure
//! from the paper, and the time-step halving of the temporal-order table. Every run is named
//! by a variant spec (`base+key=value…`), so a table row says exactly what ran.

use crate::registry::{self, Family};

/// One planned run.
#[derive(Clone, Debug, PartialEq)]
pub struct Planned {
    pub scene: &'static str,
    /// Variant spec: a name and overrides.
    pub spec: String,
    pub nx: usize,
    /// The base it varies, the factor and its value ("base" for the base itself).
    pub base: String,
    pub family: String,
    pub member: String,
    /// Fixed time step and end time in the scene's time unit (temporal-order runs only).
    pub dt: Option<f64>,
    pub t_end: Option<f64>,
    /// How the run starts (as `run` does, from rest, or from a coarser run's end).
    pub start: Start,
}

/// How a planned run starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Start {
    /// As `sphbench run` does: from rest, or up its grid sequence (`run::ladder`).
    #[default]
    Default,
    /// From rest, even where `run` would climb a grid sequence (`--cold`).
    Cold,
    /// From the end state of the same run at this coarser nx, itself run from rest.
    WarmFrom(usize),
}

impl Start {
    /// The key's word for it (empty for the default, so that default runs keep their key).
    pub fn key(self) -> String {
        match self {
            Start::Default => String::new(),
            Start::Cold => "|cold".into(),
            Start::WarmFrom(n) => format!("|warm-from-{n}"),
        }
    }
}

/// The scenes and resolutions of a study size.
pub struct Size {
    pub scenes: &'static [&'static str],
    pub nx: &'static [usize],
    /// Transient problems, at their own resolutions.
    pub transient: &'static [&'static str],
    pub transient_nx: &'static [usize],
    pub bases: &'static [&'static str],
    /// Resolutions of the bases after the first (the first has `nx`).
    pub other_nx: &'static [usize],
    /// The h/Δx sweep per kernel (first base only), and its resolutions.
    pub h_over_dx: &'static [f64],
    pub h_over_dx_nx: &'static [usize],
    pub factorial: bool,
    /// Largest number of departures combined in the paper search.
    pub departures: usize,
    /// The first base on the convective cavities beyond Re = 100: (problem, nx).
    pub high_re: &'static [(&'static str, usize)],
    /// One family around the first base at a finer transient resolution: (family, problem,
    /// nx). The density forms differ most on taylor-green, and nx = 20 is too coarse there
    /// to tell the forms' own error from the resolution's.
    pub family_fine: &'static [(&'static str, &'static str, usize)],
    /// Variants scored as the first base is, on every problem, resolution and high-Re
    /// cavity, without families of their own: the project's recommendation and the
    /// alternatives it was chosen over, which are not the bases the families vary (a base's
    /// families are about 450 runs at its cost).
    pub scored: &'static [&'static str],
    /// The deep levels, where users run: (variant, problem, resolutions) beyond the matrix,
    /// for the three-grid statistics (`study::analysis::gci`).
    pub deep: &'static [(&'static str, &'static str, &'static [usize])],
    /// Deep rows that the long-time check follows up as well: (variant, problem, nx).
    pub deep_longtime: &'static [(&'static str, &'static str, usize)],
    /// Ladders that may converge: (problem, resolutions) on which the focus variant runs with
    /// h/Δx ∝ nx^{1/3} and, apart, with c/U ∝ nx^{1/2}, both from their values at nx = 40.
    pub ladders: &'static [(&'static str, &'static [usize])],
    /// Warm and cold starts side by side: (variant, problem, resolutions); each runs cold
    /// and warm from nx/2.
    pub warm_check: &'static [(&'static str, &'static str, &'static [usize])],
    /// The resolution at which the best clean variants of each problem run again
    /// (`study::followups`); none in the quick plan, which must stay within minutes.
    pub finer_nx: Option<usize>,
    /// One-factor families around a scored variant on one problem and resolution. The first
    /// base is flagged after the lid's ramp on cavity-re100, so its families there rank
    /// nothing; the ranking needs members of a clean base.
    pub focus: &'static [Focus],
    /// One variant key swept around a focus variant: (variant, problem, nx, key, values).
    /// The family is the key.
    pub sweeps: &'static [Sweep],
}

/// One-factor families around `variant` on one problem and resolution, with its own h/Δx
/// sweep and further members.
#[derive(Clone, Copy, Debug)]
pub struct Focus {
    pub variant: &'static str,
    pub problem: &'static str,
    pub nx: usize,
    pub h_over_dx: &'static [f64],
    /// Members beside the one-factor ones: (family, member, the overrides of `variant`).
    pub members: &'static [(&'static str, &'static str, &'static str)],
}

/// A variant key swept around a variant on one problem and resolution.
pub type Sweep = (
    &'static str,
    &'static str,
    usize,
    &'static str,
    &'static [&'static str],
);

/// Scored as `recommended` is, beside it: its predecessor (p_b = 16 c²ρ₀), around which
/// the focus families, sweeps and ladders run, and the rejected p_b = 12 c²ρ₀, so that the
/// report shows what the choice of 14 rests on (docs/physics.md, failure rules).
pub const ALTERNATIVES: [&str; 2] = ["recommended-pb16", "recommended+tvf_background=12"];

/// `recommended` with the implicit viscous step where the Fourier limit would bind.
pub const LOW_RE: &str = "recommended-lowre";

/// The variants that remove the viscous operator's resolution-free bias (docs/physics.md
/// §4): Morris' form with η = 0.001h, and the least-squares Laplacian.
pub const SMALL_ETA: &str = "recommended-small-eta";
pub const LEAST_SQUARES: &str = "recommended-least-squares";
/// The least-squares Laplacian with the dummy velocity extrapolated linearly in the wall
/// distance (`scheme::wall::adami2012`): the slip of Adami's mirror removed.
pub const LINEAR_WALLS: &str = "recommended-least-squares-linear-walls";

/// The variant the families, sweeps and ladders vary: `recommended`'s predecessor, whose
/// families are in the store (their records are keyed by resolved settings).
const FOCUS: &str = ALTERNATIVES[0];

pub const FULL: Size = Size {
    scenes: &["cavity-re100", "stokes-mms", "cavity-re1"],
    nx: &[20, 30, 40],
    transient: &["taylor-green", "poiseuille", "couette"],
    transient_nx: &[20],
    bases: &["recommended-summation", "paper-nearest"],
    other_nx: &[20, 30],
    h_over_dx: &[1.0, 1.3, 1.6, 2.0],
    h_over_dx_nx: &[20, 40],
    factorial: true,
    departures: 4,
    high_re: &[("cavity-re400", 50), ("cavity-re1000", 50)],
    family_fine: &[("density", "taylor-green", 50)],
    scored: &["recommended", ALTERNATIVES[0], ALTERNATIVES[1]],
    deep: &[
        ("recommended", "stokes-mms", &[80, 160]),
        ("recommended", "taylor-green", &[40, 80, 160]),
        ("recommended", "poiseuille", &[40, 80, 160]),
        ("recommended", "couette", &[40, 80, 160]),
        ("recommended", "cavity-re100", &[80, 160]),
        ("recommended", "cavity-re1", &[80]),
        ("recommended", "cavity-re1000", &[100]),
        ("recommended-summation", "stokes-mms", &[80, 160]),
        ("recommended-summation", "taylor-green", &[40, 80, 160]),
        ("recommended-summation", "poiseuille", &[40, 80, 160]),
        ("recommended-summation", "couette", &[40, 80, 160]),
        ("recommended-summation", "cavity-re100", &[80]),
        ("recommended-summation", "cavity-re1", &[80]),
        (FOCUS, "stokes-mms", &[80, 160]),
        (FOCUS, "taylor-green", &[40, 80, 160]),
        (FOCUS, "poiseuille", &[40, 80, 160]),
        (FOCUS, "couette", &[40, 80, 160]),
        (FOCUS, "cavity-re100", &[80, 160]),
        (FOCUS, "cavity-re1", &[80]),
        (FOCUS, "cavity-re1000", &[100]),
        (ALTERNATIVES[1], "taylor-green", &[40, 80, 160]),
        (ALTERNATIVES[1], "cavity-re100", &[80, 160]),
        (ALTERNATIVES[1], "cavity-re1", &[80]),
        (ALTERNATIVES[1], "cavity-re1000", &[100]),
        // The implicit viscous step where the Fourier limit binds, beside `recommended`.
        (LOW_RE, "stokes-mms", &[20, 30, 40, 80, 160]),
        (LOW_RE, "poiseuille", &[20, 40, 80, 160]),
        (LOW_RE, "couette", &[20, 40, 80, 160]),
        (LOW_RE, "cavity-re1", &[20, 30, 40, 80, 160]),
        // Which change removes the floor of the problems with an exact solution.
        (SMALL_ETA, "stokes-mms", &[20, 40, 80, 160]),
        (SMALL_ETA, "poiseuille", &[20, 40, 80, 160]),
        (SMALL_ETA, "couette", &[20, 40, 80, 160]),
        (SMALL_ETA, "taylor-green", &[20, 40, 80, 160]),
        (SMALL_ETA, "cavity-re100", &[20, 40, 80]),
        (SMALL_ETA, "cavity-re1", &[20, 40]),
        (LEAST_SQUARES, "stokes-mms", &[20, 40, 80, 160]),
        (LEAST_SQUARES, "poiseuille", &[20, 40, 80, 160]),
        (LEAST_SQUARES, "couette", &[20, 40, 80, 160]),
        (LEAST_SQUARES, "taylor-green", &[20, 40, 80, 160]),
        (LEAST_SQUARES, "cavity-re100", &[20, 40]),
        (LEAST_SQUARES, "cavity-re1", &[20, 40]),
        (LINEAR_WALLS, "stokes-mms", &[20, 40, 80, 160]),
        (LINEAR_WALLS, "poiseuille", &[20, 40, 80, 160]),
        (LINEAR_WALLS, "couette", &[20, 40, 80, 160]),
        (LINEAR_WALLS, "taylor-green", &[20, 40, 80, 160]),
        (LINEAR_WALLS, "cavity-re100", &[20, 40]),
        (LINEAR_WALLS, "cavity-re1", &[20, 40]),
    ],
    deep_longtime: &[(LOW_RE, "cavity-re1", 160)],
    ladders: &[
        ("taylor-green", &[40, 80, 160]),
        ("cavity-re100", &[40, 80]),
    ],
    warm_check: &[
        ("recommended", "cavity-re100", &[40, 80]),
        (FOCUS, "cavity-re100", &[40, 80]),
    ],
    finer_nx: Some(80),
    focus: &[Focus {
        variant: FOCUS,
        problem: "cavity-re100",
        nx: 40,
        h_over_dx: &[1.3, 2.0],
        members: FOCUS_MEMBERS,
    }],
    // The transport velocity's background pressure (Adami, Hu & Adams 2013 use p_b = p₀;
    // the focus variant has 16 c²ρ₀, `recommended` the member 14), the δ-SPH diffusion, the
    // sound speed, the step and the EOS's background pressure.
    sweeps: &[
        (
            FOCUS,
            "cavity-re100",
            40,
            "tvf_background",
            &["1", "4", "8", "12", "14", "24", "32"],
        ),
        (
            FOCUS,
            "cavity-re100",
            40,
            "delta_sph",
            &["0.05", "0.15", "0.2", "0.3"],
        ),
        (
            FOCUS,
            "cavity-re100",
            40,
            "c_over_u",
            &["12", "15", "20", "25"],
        ),
        (FOCUS, "cavity-re100", 40, "cfl", &["0.1", "0.15", "0.2"]),
        (FOCUS, "cavity-re100", 40, "background", &["0.1", "1"]),
        // The focus variant drifts on cavity-re1 at nx = 40 in its long-time check (the mean
        // nearest-neighbour distance); these members run it too, and the best clean three
        // get the check of their own.
        (FOCUS, "cavity-re1", 40, "eos", &["tait"]),
        (
            FOCUS,
            "cavity-re1",
            40,
            "tvf_background",
            &["8", "12", "14"],
        ),
        (FOCUS, "cavity-re1", 40, "delta_sph", &["0.15", "0.2"]),
        // On taylor-green the focus variant's error rises with nx; the background pressure
        // sets what its start, where the exact flow strains the lattice, costs
        // (docs/physics.md, failure rules).
        tg_background(50),
        tg_background(80),
        tg_background(160),
    ],
};

/// The background pressures swept around the focus variant on taylor-green at nx.
const fn tg_background(nx: usize) -> Sweep {
    (
        FOCUS,
        "taylor-green",
        nx,
        "tvf_background",
        &["1", "4", "12", "14"],
    )
}

pub const QUICK: Size = Size {
    scenes: &["cavity-re100", "stokes-mms"],
    nx: &[16, 24],
    transient: &["taylor-green", "poiseuille"],
    transient_nx: &[15],
    bases: &["recommended-summation"],
    other_nx: &[],
    h_over_dx: &[1.3],
    h_over_dx_nx: &[16],
    factorial: false,
    departures: 1,
    high_re: &[],
    family_fine: &[("density", "taylor-green", 30)],
    scored: &["recommended"],
    deep: &[
        ("recommended", "stokes-mms", &[48]),
        (LOW_RE, "stokes-mms", &[48]),
        (SMALL_ETA, "stokes-mms", &[48]),
        (LEAST_SQUARES, "stokes-mms", &[48]),
        (LINEAR_WALLS, "stokes-mms", &[48]),
    ],
    deep_longtime: &[],
    ladders: &[],
    warm_check: &[],
    finer_nx: None,
    focus: &[],
    sweeps: &[],
};

impl Size {
    /// The variants whose one-factor families the plan holds: the bases, then the focus
    /// variants.
    pub fn family_bases(&self) -> Vec<&'static str> {
        let mut out: Vec<&'static str> = self.bases.to_vec();
        for f in self.focus {
            if !out.contains(&f.variant) {
                out.push(f.variant);
            }
        }
        out
    }
}

/// The single departures from the paper's printed scheme the search combines: the choices
/// the paper leaves open (wall mass and spacing, r₀ and D, lid start, wall velocity in the
/// continuity sum, the time-step constants) and single component changes.
pub const DEPARTURES: &[&str] = &[
    "wall=adami",
    "eos=linear",
    "density=summation",
    "sound_speed=morris-local",
    "density=continuity-delta",
    "wall_mass=0.5",
    "wall_spacing=1",
    "lennard_jones.r0_over_dx=1",
    "lennard_jones.d_over_umax2=10",
    "lid_start=impulsive",
    "wall_continuity=prescribed",
    "cfl=0.1",
];

/// Departures worth combining (the component changes; the rest are tried one at a time).
const COMBINED: usize = 5;

fn planned(
    scene: &'static str,
    spec: String,
    nx: usize,
    base: &str,
    family: &str,
    member: &str,
) -> Planned {
    Planned {
        scene,
        spec,
        nx,
        base: base.into(),
        family: family.into(),
        member: member.into(),
        dt: None,
        t_end: None,
        start: Start::Default,
    }
}

/// Members the family also runs with the settings they need (the override beside each),
/// because at the base's settings they sit at, or past, their own stability edge. Both rows
/// are kept: the failure at the base's settings is a property of the member too, and the
/// wall-time ratio shows what the settings cost.
/// - δ-SPH continuity's bisected CFL limit on cavity-re100 is 0.32, 0.31 and 0.27 at
///   nx = 16, 24 and 32 (reports/stability.md), so at the default C = 0.25 it fails the
///   cavity from nx = 40 on; C = 0.15 is inside that limit.
/// - The transport velocity with an integrated pressure fails taylor-green with the lagged
///   kick–drift–kick; it needs the predictor–corrector and p_b = 16c²ρ₀
///   (`scheme::density::ContinuityTvf`): with them it is `variants/recommended-pb16.toml`.
const COMPANIONS: &[(Family, &str, &str)] = &[
    (Family::Density, "continuity-delta", "cfl=0.15"),
    (
        Family::Density,
        "continuity-tvf",
        "integrator=predictor-corrector+tvf_background=16",
    ),
];

/// Members of the focus variant's families that flag or fail at its settings on cavity-re100
/// at nx = 40, with the change each needs to run clean there (found with `sphbench run --scene
/// cavity-re100 --nx 40`; the flags at the base's settings are in reports/convergence.md):
/// - summation-tvf flags density fluctuation at t = 7.2 with p_b = 16c²ρ₀, not at 8c²ρ₀;
/// - the lagged kick–drift–kick, first order in the continuity, flags density fluctuation at
///   t = 4.6 with C = 0.25, not with C = 0.15 (p_b = 8c²ρ₀ does not mend it);
/// - the Wendland kernels leave the domain with p_b = 16c²ρ₀; C2 at h = 1.6Δx with p_b = 4c²ρ₀
///   runs clean (C4 with 4c²ρ₀ still clumps at h = 2Δx and flags kernel consistency at h = Δx).
/// No Morris-wall setting tried (p_b = 8 or 12c²ρ₀, C = 0.15) clears its kernel-consistency
/// flag at the end of the ramp, nor any h = 1.3Δx quintic (p_b = 8 or 24c²ρ₀, C = 0.15) its
/// clumping.
const FOCUS_MEMBERS: &[(&str, &str, &str)] = &[
    (
        "density",
        "summation-tvf+tvf_background=8",
        "density=summation-tvf+tvf_background=8",
    ),
    (
        "integrator",
        "kdk-lagged+cfl=0.15",
        "integrator=kdk-lagged+cfl=0.15",
    ),
    (
        "h_over_dx",
        "wendland-c2@1.6+tvf_background=4",
        "kernel=wendland-c2+h_over_dx=1.6+tvf_background=4",
    ),
];

/// Every member of every family, and h/Δx per kernel, around `base`: (family, member, spec).
pub fn one_factor(base: &str, h_over_dx: &[f64]) -> Vec<(String, String, String)> {
    let mut out = vec![("base".to_string(), "base".to_string(), base.to_string())];
    for family in Family::ALL {
        for name in registry::names(family) {
            let mut spec = format!("{base}+{}={name}", family.key());
            if (family, name) == (Family::Viscosity, "least-squares") {
                // It is assembled for the implicit viscous step only.
                spec.push_str("+viscous_step=implicit");
            }
            out.push((family.key().into(), name.into(), spec.clone()));
            for &(_, _, with) in COMPANIONS
                .iter()
                .filter(|(f, n, _)| *f == family && *n == name)
            {
                out.push((
                    family.key().into(),
                    format!("{name}+{with}"),
                    format!("{spec}+{with}"),
                ));
            }
        }
    }
    for kernel in registry::names(Family::Kernel) {
        for h in h_over_dx {
            out.push((
                "h_over_dx".into(),
                format!("{kernel}@{h}"),
                format!("{base}+kernel={kernel}+h_over_dx={h}"),
            ));
        }
    }
    out
}

/// The small full factorial (kernel × density × viscosity × wall) at the coarsest nx.
fn factorial(base: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for k in ["cubic", "quintic", "wendland-c2"] {
        for d in ["summation-tvf", "continuity-delta"] {
            for v in ["morris", "monaghan"] {
                for w in ["adami", "morris-fictitious"] {
                    out.push((
                        format!("{k}/{d}/{v}/{w}"),
                        format!("{base}+kernel={k}+density={d}+viscosity={v}+wall={w}"),
                    ));
                }
            }
        }
    }
    out
}

/// Subsets of `DEPARTURES` of size `k` (for k > 1 only among the first `COMBINED`: the
/// open choices fail alone with the Lennard-Jones wall and are tried one at a time), in
/// lexicographic order.
pub fn departure_sets(k: usize) -> Vec<Vec<&'static str>> {
    let pool = if k > 1 {
        &DEPARTURES[..COMBINED]
    } else {
        DEPARTURES
    };
    let mut out = Vec::new();
    let mut idx: Vec<usize> = (0..k).collect();
    if k == 0 || k > pool.len() {
        return out;
    }
    loop {
        let set: Vec<&str> = idx.iter().map(|&i| pool[i]).collect();
        // Two values of one key are one departure (the later wins): not a set of k.
        let keys: std::collections::BTreeSet<&str> =
            set.iter().filter_map(|d| d.split('=').next()).collect();
        if keys.len() == set.len() {
            out.push(set);
        }
        let mut i = k;
        while i > 0 && idx[i - 1] == pool.len() - k + i - 1 {
            i -= 1;
        }
        if i == 0 {
            return out;
        }
        idx[i - 1] += 1;
        for j in i..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// The temporal-order runs: taylor-green at `nx` to t = 0.2 L/U with a fixed Δt₀, Δt₀/2,
/// Δt₀/4, where Δt₀ = 0.2 h/(c + U) at h = Δx, c = 10U: inside every integrator's acoustic
/// limit (0.25 h/(c + U) is the adaptive rule's). Once with `recommended-summation` (family
/// `temporal`), once without its transport velocity (`temporal-no-tvf`): the transport
/// velocity moves particles with ṽ = v + ½Δt â, a correction that itself shrinks with Δt, so
/// with it the halving changes the scheme as well as its time error. Members are
/// `label@dt/k`.
pub fn temporal(nx: usize) -> Vec<Planned> {
    let dt0 = 0.2 / (nx as f64 * 11.0);
    let mut out = Vec::new();
    let mut add = |spec: String, family: &str, label: &str| {
        for k in 0..3 {
            let member = format!("{label}@dt/{}", 1u32 << k);
            let base = "recommended-summation";
            let mut p = planned("taylor-green", spec.clone(), nx, base, family, &member);
            p.dt = Some(dt0 / f64::from(1u32 << k));
            p.t_end = Some(0.2);
            out.push(p);
        }
    };
    for (family, extra) in [("temporal", ""), ("temporal-no-tvf", "+density=summation")] {
        for integ in registry::names(Family::Integrator) {
            add(
                format!("recommended-summation{extra}+integrator={integ}"),
                family,
                integ,
            );
        }
    }
    out
}

/// The implicit viscous step's temporal order (family `temporal-implicit`): poiseuille
/// (Re = 0.0125, where the viscous term sets the flow) at nx = 20 to t = 0.1 L²/ν with a
/// fixed Δt₀ = 5 × 10⁻⁴ L²/ν, Δt₀/2, Δt₀/4, without the transport velocity (whose shift
/// changes with Δt) and with the predictor–corrector: the explicit step (Δt₀ is inside its
/// Fourier limit, 5.3 × 10⁻⁴ L²/ν at h = 1.3Δx) and the implicit one at θ = 1 and ½.
pub fn temporal_implicit() -> Vec<Planned> {
    let base = "recommended-no-tvf";
    let mut out = Vec::new();
    for (label, extra) in [
        ("predictor-corrector, explicit", ""),
        (
            "predictor-corrector, implicit θ = 1",
            "+viscous_step=implicit+viscous_theta=1",
        ),
        (
            "predictor-corrector, implicit θ = 0.5",
            "+viscous_step=implicit+viscous_theta=0.5",
        ),
    ] {
        let spec = format!("{base}+integrator=predictor-corrector{extra}");
        for k in 0..3 {
            let member = format!("{label}@dt/{}", 1u32 << k);
            let mut p = planned(
                "poiseuille",
                spec.clone(),
                20,
                base,
                "temporal-implicit",
                &member,
            );
            p.dt = Some(5e-4 / f64::from(1u32 << k));
            p.t_end = Some(0.1);
            out.push(p);
        }
    }
    out
}

/// The matrix of one base on the steady scenes (finest first) and on the transient ones.
fn base_matrix(size: &Size, base: &str, first: bool) -> Vec<Planned> {
    let hdx: &[f64] = if first { size.h_over_dx } else { &[] };
    let members = one_factor(base, hdx);
    let nxs = if first { size.nx } else { size.other_nx };
    let mut out = Vec::new();
    for &scene in size.scenes {
        for &nx in nxs.iter().rev() {
            for (family, member, spec) in members
                .iter()
                .filter(|m| m.0 != "h_over_dx" || size.h_over_dx_nx.contains(&nx))
            {
                out.push(planned(scene, spec.clone(), nx, base, family, member));
            }
        }
    }
    for &scene in size.transient {
        for &nx in size.transient_nx {
            for (family, member, spec) in members.iter().filter(|m| m.0 != "h_over_dx") {
                out.push(planned(scene, spec.clone(), nx, base, family, member));
            }
        }
    }
    for &(fam, scene, nx) in size.family_fine.iter().filter(|_| first) {
        for (family, member, spec) in members.iter().filter(|m| m.0 == "base" || m.0 == fam) {
            out.push(planned(scene, spec.clone(), nx, base, family, member));
        }
    }
    out
}

/// A variant's own rows (family `base`) wherever the first base has them: the steady
/// problems at `nx`, the transient ones at `transient_nx` and at the `family_fine`
/// resolutions.
fn base_rows(size: &Size, spec: &str) -> Vec<Planned> {
    let row = |scene, nx| planned(scene, spec.to_string(), nx, spec, "base", "base");
    let mut out = Vec::new();
    for &scene in size.scenes {
        out.extend(size.nx.iter().rev().map(|&nx| row(scene, nx)));
    }
    for &scene in size.transient {
        out.extend(size.transient_nx.iter().map(|&nx| row(scene, nx)));
    }
    out.extend(
        size.family_fine
            .iter()
            .map(|&(_, scene, nx)| row(scene, nx)),
    );
    out
}

/// The departure search: each set of departures from `paper` on its three cases at nx = 20.
pub fn departures(size: &Size) -> Vec<Planned> {
    let mut out = Vec::new();
    for k in 1..=size.departures {
        for set in departure_sets(k) {
            let spec = format!("paper+{}", set.join("+"));
            for scene in ["cavity-re1", "cavity-re100", "stokes-mms"] {
                out.push(planned(
                    scene,
                    spec.clone(),
                    20,
                    "paper",
                    "departure",
                    &set.join(" "),
                ));
            }
        }
    }
    out
}

/// The whole plan of a study size, in the order it runs: the first base's matrix (the
/// figures the report leads with), the scored variants, the departure search, the
/// temporal order, the high-Re cavities, the other bases, the factorial.
pub fn plan(size: &Size) -> Vec<Planned> {
    let mut out = Vec::new();
    if let Some(first) = size.bases.first() {
        out.extend(base_matrix(size, first, true));
    }
    for spec in size.scored {
        out.extend(base_rows(size, spec));
    }
    out.extend(departures(size));
    out.extend(temporal(if size.factorial { 30 } else { 15 }));
    out.extend(temporal_implicit());
    for spec in size.bases.iter().take(1).chain(size.scored) {
        for &(scene, nx) in size.high_re {
            out.push(planned(scene, spec.to_string(), nx, spec, "base", "base"));
        }
    }
    for base in size.bases.iter().skip(1) {
        out.extend(base_matrix(size, base, false));
    }
    if size.factorial {
        let nx = size.nx[0];
        for (member, spec) in factorial(size.bases[0]) {
            out.push(planned(
                "cavity-re100",
                spec,
                nx,
                size.bases[0],
                "factorial",
                &member,
            ));
        }
    }
    for &(spec, scene, nxs) in size.deep {
        out.extend(
            nxs.iter()
                .map(|&nx| planned(scene, spec.into(), nx, spec, "base", "base")),
        );
    }
    for &(scene, nxs) in size.ladders {
        for &nx in nxs {
            for (family, spec) in ladder_specs(nx) {
                out.push(planned(scene, spec, nx, FOCUS, family, "base"));
            }
        }
    }
    for f in size.focus {
        for (family, member, s) in one_factor(f.variant, f.h_over_dx) {
            out.push(planned(f.problem, s, f.nx, f.variant, &family, &member));
        }
        for &(family, member, with) in f.members {
            let s = format!("{}+{with}", f.variant);
            out.push(planned(f.problem, s, f.nx, f.variant, family, member));
        }
    }
    for &(spec, scene, nx, key, values) in size.sweeps {
        for v in values {
            let s = format!("{spec}+{key}={v}");
            out.push(planned(scene, s, nx, spec, key, v));
        }
    }
    for &(spec, scene, nxs) in size.warm_check {
        for &nx in nxs {
            for (member, start) in [("cold", Start::Cold), ("warm", Start::WarmFrom(nx / 2))] {
                let mut p = planned(scene, spec.into(), nx, spec, "warm-start", member);
                p.start = start;
                out.push(p);
            }
        }
    }
    out
}

/// The focus variant on the two ladders at nx: h/Δx = (nx/40)^{1/3} (its h/Δx at 40 is 1)
/// and c/U = 10 (nx/40)^{1/2} (its c at 40 is 10 U), each to three digits.
pub fn ladder_specs(nx: usize) -> [(&'static str, String); 2] {
    let r = nx as f64 / 40.0;
    let three = |x: f64| (x * 1000.0).round() / 1000.0;
    [
        (
            "ladder-h",
            format!("{FOCUS}+h_over_dx={}", three(r.powf(1.0 / 3.0))),
        ),
        (
            "ladder-c",
            format!("{FOCUS}+c_over_u={}", three(10.0 * r.sqrt())),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_factor_covers_every_member_and_every_spec_loads() {
        let m = one_factor("recommended-summation", &[1.0, 2.0]);
        for family in Family::ALL {
            for name in registry::names(family) {
                assert!(
                    m.iter().any(|(f, n, _)| f == family.key() && n == name),
                    "{name}"
                );
            }
        }
        std::env::set_var(
            "SPHBENCH_VARIANTS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/variants"),
        );
        for (_, _, spec) in &m {
            crate::variant::load(spec).unwrap_or_else(|e| panic!("{spec}: {e}"));
        }
        for f in FULL.focus {
            for (_, _, with) in f.members {
                let spec = format!("{}+{with}", f.variant);
                crate::variant::load(&spec).unwrap_or_else(|e| panic!("{spec}: {e}"));
            }
        }
    }

    /// Every planned run of both plans is a case its problem builds: a resolution the
    /// problem takes (taylor-green's turned start needs nx a multiple of 5).
    #[test]
    fn every_planned_scene_takes_its_resolution() {
        for size in [&FULL, &QUICK] {
            for p in plan(size) {
                let problem = crate::problem::lookup(p.scene).unwrap();
                crate::problem::case(problem, p.nx, None)
                    .unwrap_or_else(|e| panic!("{} at nx = {}: {e}", p.scene, p.nx));
            }
        }
    }

    /// A focus member is planned in its family around the focus variant, beside the
    /// one-factor members, so the family table and its verdict see it.
    #[test]
    fn focus_members_join_their_family() {
        let p = plan(&FULL);
        for f in FULL.focus {
            for &(family, member, with) in f.members {
                let spec = format!("{}+{with}", f.variant);
                let found = p
                    .iter()
                    .filter(|r| r.base == f.variant && r.family == family && r.member == member);
                let hits: Vec<_> = found.collect();
                assert_eq!(hits.len(), 1, "{member}");
                assert_eq!(
                    (hits[0].scene, hits[0].nx, hits[0].spec.as_str()),
                    (f.problem, f.nx, spec.as_str())
                );
                assert!(
                    p.iter()
                        .any(|r| r.base == f.variant && r.family == family && r.member != member),
                    "{family} has its one-factor members too"
                );
            }
        }
    }

    #[test]
    fn departure_sets_are_the_subsets() {
        assert_eq!(departure_sets(1).len(), DEPARTURES.len());
        // Subsets of the five component changes, without the two density values together.
        assert_eq!(departure_sets(2).len(), 9);
        assert_eq!(departure_sets(3).len(), 7);
        assert_eq!(departure_sets(4).len(), 2);
        assert!(departure_sets(3).iter().all(|s| s.len() == 3));
    }
}
