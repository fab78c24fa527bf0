//! Results as files (layer 11 of the design): solutions as JSON and CSV.

mod solution;

pub use solution::{impedance, RiskSolution, Solution, WriteError};
