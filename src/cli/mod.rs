//! Subcommands of the `crocus` binary.

pub mod inspect;
pub mod problem_file;
pub mod solve;
