//! Models and their pieces: spatial algebra, the multibody layer against Pinocchio, states, residuals, activations, constraints, action models and noise maps, against finite differences and fixtures.
//!
//! One test binary per layer (`cargo test --test models MODULE::`): each former
//! test file is a module, so a first build links a few binaries, not dozens.

#[macro_use]
#[path = "../common/mod.rs"]
mod common;

mod activations;
mod constraint_derivatives;
mod crocoddyl_residuals;
mod derivatives;
mod multibody_actions;
mod multibody_derivatives;
mod noise_contact;
mod pinocchio;
mod residuals;
mod robot_zoo;
mod spatial;
mod srdf;
mod state_multibody;
mod urdf_errors;
