//! The problem language of crocus, without the robot: the position-carrying
//! document tree ([`tree`]) every problem description is read from, and the
//! typed specification ([`spec`]) read from it with every structural check.
//!
//! Two front ends share it: crocus's YAML reader (`crocus::dsl`), and the
//! `problem!` macro (`crocus-macros`), which checks a problem written as
//! Rust tokens at compile time. So both accept exactly the same language
//! and report the same errors. The crate uses nothing but `std`.

#![forbid(unsafe_code)]

pub mod names;
pub mod spec;
pub mod tree;
