//! The one match over a variant's families: it picks the monomorphised pair loop and hands
//! it to the executor as a trait object. Nothing else in the crate is generic over the
//! scheme, so the build compiles 5 kernels × 5 density forms × 2 viscous operators = 50
//! pair loops and one of everything else.

use crate::kernel::{CubicSpline, Gaussian, Kernel, QuinticSpline, WendlandC2, WendlandC4};
use crate::particles::Walls;
use crate::registry::{DensityKind, KernelKind, ViscosityKind};
use crate::scheme::density::{
    Continuity, ContinuityDeltaSph, ContinuityTvf, DensityForm, Summation, SummationTvf,
};
use crate::scheme::viscosity::{MonaghanLaminar, Morris};
use crate::solver::{PairLoop, Params, Physics, WallModel};
use crate::variant::Variant;

pub fn physics(v: &Variant, params: Params, walls: Walls, wall: WallModel) -> Box<dyn Physics> {
    match v.kernel {
        KernelKind::Cubic => with_kernel::<CubicSpline>(v, params, walls, wall),
        KernelKind::Quintic => with_kernel::<QuinticSpline>(v, params, walls, wall),
        KernelKind::WendlandC2 => with_kernel::<WendlandC2>(v, params, walls, wall),
        KernelKind::WendlandC4 => with_kernel::<WendlandC4>(v, params, walls, wall),
        KernelKind::Gaussian => with_kernel::<Gaussian>(v, params, walls, wall),
    }
}

fn with_kernel<K: Kernel>(
    v: &Variant,
    params: Params,
    walls: Walls,
    wall: WallModel,
) -> Box<dyn Physics> {
    match v.density {
        DensityKind::Continuity => with_density::<K, Continuity>(v, params, walls, wall),
        DensityKind::Summation => with_density::<K, Summation>(v, params, walls, wall),
        DensityKind::ContinuityDeltaSph => {
            with_density::<K, ContinuityDeltaSph>(v, params, walls, wall)
        }
        DensityKind::SummationTvf => with_density::<K, SummationTvf>(v, params, walls, wall),
        DensityKind::ContinuityTvf => with_density::<K, ContinuityTvf>(v, params, walls, wall),
    }
}

fn with_density<K: Kernel, D: DensityForm>(
    v: &Variant,
    params: Params,
    walls: Walls,
    wall: WallModel,
) -> Box<dyn Physics> {
    match v.viscosity {
        ViscosityKind::Morris => Box::new(PairLoop::<K, D, Morris>::new(params, walls, wall)),
        ViscosityKind::Monaghan => {
            Box::new(PairLoop::<K, D, MonaghanLaminar>::new(params, walls, wall))
        }
    }
}

/// Λ = λ_max h²/ν of the variant's viscous operator and of Morris' on the lattice at h/Δx
/// (see `scheme::viscosity::lattice_rate`).
pub fn lattice_rates(v: &Variant, hdx: f64) -> (f64, f64) {
    use crate::scheme::viscosity::lattice_rate;
    fn with<K: Kernel>(op: ViscosityKind, hdx: f64) -> (f64, f64) {
        let morris = lattice_rate::<K, Morris>(hdx);
        let own = match op {
            ViscosityKind::Morris => morris,
            ViscosityKind::Monaghan => lattice_rate::<K, MonaghanLaminar>(hdx),
        };
        (own, morris)
    }
    match v.kernel {
        KernelKind::Cubic => with::<CubicSpline>(v.viscosity, hdx),
        KernelKind::Quintic => with::<QuinticSpline>(v.viscosity, hdx),
        KernelKind::WendlandC2 => with::<WendlandC2>(v.viscosity, hdx),
        KernelKind::WendlandC4 => with::<WendlandC4>(v.viscosity, hdx),
        KernelKind::Gaussian => with::<Gaussian>(v.viscosity, hdx),
    }
}

/// Whether the variant's density form sums ρ (else integrates it) and moves particles with
/// the transport velocity: the two facts of the type the executor needs.
pub fn density_flags(v: &Variant) -> (bool, bool) {
    fn flags<D: DensityForm>() -> (bool, bool) {
        (D::SUMMATION, D::TRANSPORT)
    }
    match v.density {
        DensityKind::Continuity => flags::<Continuity>(),
        DensityKind::Summation => flags::<Summation>(),
        DensityKind::ContinuityDeltaSph => flags::<ContinuityDeltaSph>(),
        DensityKind::SummationTvf => flags::<SummationTvf>(),
        DensityKind::ContinuityTvf => flags::<ContinuityTvf>(),
    }
}
