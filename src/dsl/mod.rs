//! The problem language (layer 9 of the design): YAML problem files checked
//! against the robot model with source positions, and the `problem!` macro
//! producing the same spec. So far: the source layer ([`source`]) and the
//! robot section with `x0` ([`robot`]).

pub mod robot;
pub mod source;
