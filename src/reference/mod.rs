//! References the SPH results are scored against.

pub mod analytic;
pub mod fd_cavity;
pub mod ghia;
