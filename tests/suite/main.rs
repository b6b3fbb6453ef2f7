//! The test suite, one binary (one link step): end-to-end runs, the command line, untrusted
//! input and the fuzz test, one module per concern.

mod accuracy;
mod cli;
mod common;
mod conservation;
mod failures;
mod fuzz;
mod inputs;
mod layers;
mod pins;
mod score;
mod untrusted;
mod vtk;
