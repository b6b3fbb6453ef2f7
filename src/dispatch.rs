//! The one match over a variant's families: it picks the monomorphised pair loop and hands
//! it to the executor as a trait object. The kernel's branch comes from the kernel list
//! (`kernel::KernelKind::visit`); nothing else in the crate is generic over the scheme, so
//! the build compiles kernels × 5 density forms × 2 viscous operators pair loops and one of
//! everything else. The wall model is a runtime value the pair loop matches per wall pair.

use crate::kernel::{Kernel, KernelVisitor};
use crate::particles::Walls;
use crate::registry::{DensityKind, ViscosityKind};
use crate::scheme::density::{
    Continuity, ContinuityDeltaSph, ContinuityTvf, DensityForm, Summation, SummationTvf,
};
use crate::scheme::viscosity::{LeastSquares, MonaghanLaminar, Morris};
use crate::solver::{PairLoop, Params, Physics, WallModel};
use crate::variant::Variant;

pub fn physics(v: &Variant, params: Params, walls: Walls, wall: WallModel) -> Box<dyn Physics> {
    v.kernel.visit(Build {
        v,
        params,
        walls,
        wall,
    })
}

/// The pair loop of a variant, once its kernel type is known.
struct Build<'a> {
    v: &'a Variant,
    params: Params,
    walls: Walls,
    wall: WallModel,
}

impl KernelVisitor for Build<'_> {
    type Out = Box<dyn Physics>;
    fn visit<K: Kernel>(self) -> Box<dyn Physics> {
        with_kernel::<K>(self.v, self.params, self.walls, self.wall)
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
        ViscosityKind::LeastSquares => {
            Box::new(PairLoop::<K, D, LeastSquares>::new(params, walls, wall))
        }
    }
}

/// Λ = λ_max h²/ν of the variant's viscous operator and of Morris' on the lattice at h/Δx
/// (see `scheme::viscosity::lattice_rate`).
pub fn lattice_rates(v: &Variant, hdx: f64) -> (f64, f64) {
    use crate::scheme::viscosity::lattice_rate;
    struct Rates(ViscosityKind, f64, Option<f64>);
    impl KernelVisitor for Rates {
        type Out = (f64, f64);
        fn visit<K: Kernel>(self) -> (f64, f64) {
            let Rates(op, hdx, eta) = self;
            let morris = lattice_rate::<K, Morris>(hdx, eta);
            let own = match op {
                // The least-squares operator runs implicitly: no Fourier limit to fit.
                ViscosityKind::Morris | ViscosityKind::LeastSquares => morris,
                ViscosityKind::Monaghan => lattice_rate::<K, MonaghanLaminar>(hdx, eta),
            };
            (own, morris)
        }
    }
    v.kernel.visit(Rates(v.viscosity, hdx, v.viscosity_eta))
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
