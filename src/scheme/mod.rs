//! The interchangeable parts of the scheme. What changes the pair loop is a type (density
//! form, viscous operator); what is only a number (EOS coefficients,
//! δ, h/Δx) is data.

pub mod density;
pub mod eos;
pub mod least_squares;
pub mod viscosity;
pub mod wall;
