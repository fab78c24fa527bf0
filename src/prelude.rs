//! What writing a custom action model, building a problem and solving it
//! need, in one import: `use crocus::prelude::*;`.

pub use crate::action::numdiff::NumDiff;
pub use crate::action::{ActionData, ActionModel};
pub use crate::linalg::{fill_zero, Mat};
pub use crate::problem::{KnotModel, ShootingProblem};
pub use crate::solver::{Ddp, Fddp, Solver, SolverChoice, SolverOptions, Verbose};
pub use crate::state::{State, StateVector};
