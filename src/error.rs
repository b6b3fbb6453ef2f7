//! Typed errors of the library. The CLI adds context with anyhow.

use std::path::PathBuf;

/// Why a simulation stopped before reaching a steady state or its time cap.
#[derive(Clone, Debug, PartialEq, thiserror::Error, serde::Serialize)]
pub enum Instability {
    #[error("non-finite {quantity} at step {step} (t = {time:.4e} s), particle {particle}")]
    NonFinite {
        step: u64,
        time: f64,
        particle: u32,
        quantity: &'static str,
    },
    #[error(
        "particle {particle} left the box at step {step} (t = {time:.4e} s): ({x:.4e}, {y:.4e})"
    )]
    LeftDomain {
        step: u64,
        time: f64,
        particle: u32,
        x: f64,
        y: f64,
    },
    #[error(
        "density deviation |rho/rho0 - 1| = {deviation:.3} > {bound} at step {step} (t = {time:.4e} s), particle {particle}"
    )]
    Density {
        step: u64,
        time: f64,
        particle: u32,
        deviation: f64,
        bound: f64,
    },
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("unknown {family} '{name}'; allowed: {allowed}{}", suggestion.as_ref().map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default())]
    UnknownComponent {
        family: &'static str,
        name: String,
        allowed: String,
        suggestion: Option<String>,
    },
    #[error("invalid value for {key}: {value} ({reason})")]
    InvalidValue {
        key: String,
        value: String,
        reason: String,
    },
    #[error("cannot read variant file {path}: {source}")]
    VariantIo {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("malformed variant file {path}: {message}")]
    VariantParse { path: PathBuf, message: String },
    #[error("unknown variant '{name}'; known: {known}{}", suggestion.as_ref().map(|s| format!(" (did you mean '{s}'?)")).unwrap_or_default())]
    UnknownVariant {
        name: String,
        known: String,
        suggestion: Option<String>,
    },
    #[error("reference data {path}: {message}")]
    Reference { path: PathBuf, message: String },
    #[error("finite-difference solver: {0}")]
    Fd(#[from] crate::reference::fd_cavity::FdError),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error("table: {0}")]
    Table(#[from] polars::error::PolarsError),
    #[error("plot {path}: {message}")]
    Plot { path: PathBuf, message: String },
}

pub type Result<T> = std::result::Result<T, Error>;

/// A number as people read it: plain for ordinary magnitudes, scientific otherwise (so 1e300
/// is not printed with 300 digits), shortest round-trip digits in both.
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
