//! Rendering: CSV, JSON, markdown and SVG made from results and tables, never physics.

pub mod convergence_md;
pub mod cost_md;
pub mod markdown;
pub mod paper_md;
pub mod peers_md;
pub mod race_md;
pub mod reference_md;
pub mod run_output;
pub mod stability_maps;
pub mod stability_md;
pub mod summary_md;
pub mod svg;
pub mod verification_md;
pub mod vtk;
