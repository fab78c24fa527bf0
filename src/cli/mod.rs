//! Subcommands of the `crocus` binary.

pub mod inspect;
