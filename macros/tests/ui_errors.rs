//! Compile-fail tests of the `problem!` macro: schema and syntax errors are
//! compile errors at the offending token (`tests/ui/*.rs`, with the
//! expected messages in `tests/ui/*.stderr`; regenerate them with
//! `TRYBUILD=overwrite cargo test -p crocus-macros` and check the carets).
//!
//! They live in the macro crate and call `crocus_macros::problem!` directly:
//! a rejected problem expands to its `compile_error!` alone, so trybuild's
//! scratch crate needs this dependency-free crate only, not crocus and its
//! dependency tree.

#[test]
fn problem_macro_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
