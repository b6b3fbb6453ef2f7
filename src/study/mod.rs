//! Studies: many runs, one table (a polars DataFrame, one row per run).

pub mod convergence;
pub mod hdx_sweep;
pub mod reference;
