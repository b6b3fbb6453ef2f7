//! Studies: many runs, one table (a polars DataFrame, one row per run).

pub mod reference;
