//! Solvers: DDP, FDDP and Box-FDDP against Crocoddyl, the risk-sensitive recursions against dense linear-Gaussian references, the SQP against clarabel and mim-solvers, typed failures, determinism across thread counts.
//!
//! One test binary per layer (`cargo test --test solvers MODULE::`): each former
//! test file is a module, so a first build links a few binaries, not dozens.

#[macro_use]
#[path = "../common/mod.rs"]
mod common;

mod centroidal_plan;
mod choice;
mod crocoddyl_boxfddp;
mod crocoddyl_examples;
mod crocoddyl_solo12;
mod crocoddyl_unicycle;
mod dense_lq;
mod errors;
mod fddp_infeasible;
mod gait_solo12;
mod lqr_riccati;
mod mpc;
mod risk_lq;
mod risk_ral2021;
mod risk_solo12;
mod risk_whittle;
mod sqp_convex;
mod sqp_csqp;
mod sqp_solo12;
mod threads;
