//! The pieces multibody action models are assembled from (layer 4):
//! actuation models map controls to joint torques, activations turn a
//! residual into a scalar cost, and (next) residuals, cost sums and the
//! holonomic constraints of contacts and impulses.
//!
//! Every piece follows the model/data split: the model is immutable and
//! `Send + Sync`; what it computes goes into data created once per knot.

pub mod activation;
pub mod actuation;
pub mod constraint;
pub mod cost;
pub mod residual;
