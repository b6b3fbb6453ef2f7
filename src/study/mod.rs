//! Studies: many runs as data (a plan), a result store, and tables for the renderers.

pub mod analysis;
pub mod convergence;
pub mod exact_f64;
pub mod followups;
pub mod matrix;
pub mod paper;
pub mod peers;
pub mod pool;
pub mod race;
pub mod reference;
pub mod revision;
pub mod stability;
pub mod stability_plan;
pub mod stability_store;
pub mod store;
