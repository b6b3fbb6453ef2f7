//! sphbench: a verification and benchmarking harness for weakly-compressible SPH on confined,
//! low-Reynolds flows (Coelho & Bertoldi's three cases, scored against exact solutions,
//! Ghia et al. 1982 and an independent finite-difference solver).

pub mod cli;
pub mod dispatch;
pub mod drift;
pub mod driver;
pub mod error;
pub mod executor;
pub mod frame;
pub mod hash;
pub mod kernel;
pub mod metrics;
pub mod monitor;
pub mod neighbors;
pub mod output;
pub mod particle_field;
pub mod particles;
pub mod problem;
pub mod reference;
pub mod registry;
pub mod report;
pub mod run;
pub mod scattered;
pub mod scheme;
pub mod score;
pub mod simd;
pub mod solver;
pub mod study;
pub mod suggest;
pub mod table;
pub mod variant;

pub use error::{Error, Result};
