//! The application: the simulator and playback, the paper's experiments, the `crocus` binary and the viewer (its browser test is opt-in).
//!
//! One test binary per layer (`cargo test --test app MODULE::`): each former
//! test file is a module, so a first build links a few binaries, not dozens.

#[macro_use]
#[path = "../common/mod.rs"]
mod common;

mod cli;
mod experiment_jump;
mod experiment_trot;
mod experiments;
mod mpc;
mod plan;
mod sim;
mod sim_playback;
mod view;
mod view_browser;
