//! # crocus
//!
//! Multi-contact optimal control in Rust, in the lineage of Crocoddyl and
//! Pinocchio. The crate is organised in layers, each using only those above it:
//!
//! | module | layer |
//! |---|---|
//! | [`linalg`] | crocus's matrix and views, dense kernels (on faer, kept private) |
//! | [`spatial`] | SE3, motions, forces, inertias, exp/log and their Jacobians |
//! | [`multibody`] | rigid-body models from URDF, kinematics, dynamics, contacts and derivatives |
//! | [`state`] | states on manifolds: `⊕`, `⊖` and their Jacobians (Euclidean, multibody) |
//! | [`pieces`] | what multibody action models are built from: actuation, activations |
//! | [`action`] | action models (discrete, differential), integrators, toy models, finite differences |
//! | [`problem`](mod@problem) | shooting problems: knots, `calc`, `calc_diff`, rollout |
//! | [`gait`] | quadruped gait problems (trot, jump, swing) as Crocoddyl builds them |
//! | [`noise`] | process and measurement noise, initial-state uncertainty, per knot |
//! | [`solver`] | DDP, FDDP, Box-FDDP, the risk-sensitive solver and the constrained SQP |
//! | [`mpc`] | model-predictive control: a receding horizon over a plan, shifted and warm-started |
//! | [`plan`] | reference motions: contact plans and the centroidal momentum planner |
//! | [`dsl`] | problem files (YAML) and the `problem!` macro's schema, checked against the robot |
//! | [`sim`] | the penalty-contact simulator and policy playback |
//! | [`report`] | solutions and simulations as files |
//! | `experiment` | the paper's three experiments, with figures (feature `app`) |
//! | `view` | the browser viewer: one self-contained HTML page per motion (feature `app`) |
//!
//! The feature `app` (on by default) adds the application layers —
//! `experiment`, `view` and the `crocus` binary — and their dependencies
//! (plotters, indicatif, clap); `default-features = false` gives the core.
//!
//! ```
//! use std::sync::Arc;
//! use crocus::action::toy::Unicycle;
//! use crocus::problem::ShootingProblem;
//! use crocus::solver::{Ddp, Solver};
//!
//! let model = Arc::new(Unicycle::new());
//! let problem = ShootingProblem::new(vec![-1.0, -1.0, 1.0], vec![model.clone(); 20], model).unwrap();
//! let mut ddp = Ddp::new(problem);
//! let report = ddp.solve().unwrap();
//! assert!(report.converged());
//! ```

#![deny(unsafe_op_in_unsafe_fn)]

#[forbid(unsafe_code)]
pub mod action;
#[forbid(unsafe_code)]
pub mod bundled;
#[forbid(unsafe_code)]
pub mod dsl;
#[cfg(feature = "app")]
#[forbid(unsafe_code)]
pub mod experiment;
#[forbid(unsafe_code)]
pub mod gait;
// The one module with `unsafe` code (kernels; each block has a `SAFETY:` note).
pub mod linalg;
#[forbid(unsafe_code)]
pub mod mpc;
#[forbid(unsafe_code)]
pub mod multibody;
#[forbid(unsafe_code)]
pub mod noise;
#[forbid(unsafe_code)]
pub mod pieces;
#[forbid(unsafe_code)]
pub mod plan;
#[forbid(unsafe_code)]
pub mod prelude;
#[forbid(unsafe_code)]
pub mod problem;
#[forbid(unsafe_code)]
pub mod report;
#[forbid(unsafe_code)]
pub mod sim;
#[forbid(unsafe_code)]
pub mod solver;
#[forbid(unsafe_code)]
pub mod spatial;
#[forbid(unsafe_code)]
pub mod state;
#[cfg(feature = "app")]
#[forbid(unsafe_code)]
pub mod view;

/// A problem description in crocus's problem language, written as Rust
/// tokens and checked at compile time; it evaluates to a
/// [`dsl::Document`].
///
/// The body is the problem file's top-level mapping in YAML's flow style:
/// `key: value` entries separated by commas, `[a, b]` lists, `{k: v}`
/// mappings, numbers (`10` is an integer, `0.5` and `1.0e6` floats), `true`
/// / `false`, `inf`, string literals, and bare words as strings. Each value
/// is placed at the line and column of its token: a schema error (an
/// unknown key, a string where a number is expected, a negative weight) is
/// a compile error at the token, and an error found when the problem is
/// built (an unknown frame) names the Rust file, line and column. Relative
/// paths (URDF, SRDF, output directory) start at the crate root
/// (`CARGO_MANIFEST_DIR`). The book's chapter *The problem! macro* has the
/// details.
///
/// ```no_run
/// let doc = crocus::problem! {
///     name: stand,
///     robot: {urdf: "problems/robots/solo12.urdf", srdf: "problems/robots/solo12.srdf", base: free_flyer},
///     x0: standing,
///     dt: 0.01,
///     costs: {stateReg: {residual: state, weight: 1.0e-2}, ctrlReg: {residual: control, weight: 1.0e-3}},
///     phases: [{knots: 10, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [stateReg, ctrlReg]}],
/// };
/// let problem = doc.build()?;
/// assert_eq!(problem.problem.horizon(), 10);
/// # Ok::<(), crocus::dsl::SpecError>(())
/// ```
pub use crocus_macros::problem;
