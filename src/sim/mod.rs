//! The penalty-contact simulator (layer 10 of the design): what a feedback
//! policy does when the world differs from the plan.
//!
//! Each contact point (a frame's origin, e.g. a foot) that penetrates the
//! [`Terrain`] is pulled toward an anchor by a spring–damper,
//! `f = k (a − p) − b ṗ` (world axes): the anchor is set at touchdown on the
//! surface under the point, the force is unilateral (no pulling) and stays
//! in the Coulomb cone `‖f_t‖ ≤ μ f_n` — a force outside is projected onto
//! the cone and the anchor slides with it ([`ContactPoint`]). The contact
//! forces enter the articulated-body algorithm as external forces
//! ([`crate::multibody::algorithms::aba_with_forces`]) and the state is
//! integrated by a first-order Euler step ([`Integrator`]) at a fixed
//! `dt` (1e-4 s by default), as the paper's evaluation (§IV; the original
//! code's consim `LinearPenaltyContactModel`, research note §3.1).

mod contact;
pub mod monte_carlo;
mod playback;
mod simulator;
mod solution;
mod terrain;

pub use contact::{ContactParams, ContactPoint};
pub use playback::{
    play, play_controlled, play_observed, Controller, KnotLaw, KnotObserver, Playback, PlaybackOptions, Policy,
};
pub use simulator::{Integrator, SimError, SimParams, Simulator};
pub use solution::{block_is_valid, play_solution, SolutionPlay, CONTROL_DT};
pub use terrain::{Block, Penetration, Terrain, TerrainError};
