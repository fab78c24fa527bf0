//! Results as files (layer 11 of the design): solutions as JSON and CSV,
//! simulation logs as JSON.

pub mod read;
mod reference;
mod simulation;
mod solution;

pub use reference::{motion_solution, reference_json, write_reference, REFERENCE_FORMAT};
pub use simulation::{slug, terrain_json, SimulationLog};
pub use solution::{impedance, robot_json, RiskSolution, Solution, Timeline, WriteError};
