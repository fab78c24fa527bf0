//! The problem language: YAML files and the `problem!` macro, their schema, located errors and mutation tests
//! (and the wrench cone in a problem file).
//!
//! One test binary per layer (`cargo test --test language MODULE::`): each former
//! test file is a module, so a first build links a few binaries, not dozens.

#[macro_use]
#[path = "../common/mod.rs"]
mod common;

mod dsl_errors;
mod dsl_macro;
mod dsl_mutations;
mod dsl_problems;
mod dsl_schema;
mod dsl_solo12;
mod dsl_wrench_cone;
