//! Small models for tests, examples and benchmarks.
//!
//! - [`Lqr`]: linear dynamics, quadratic cost with cross terms;
//! - [`Unicycle`]: Crocoddyl's `ActionModelUnicycle` (same dynamics, weights, time step);
//! - [`CartPole`]: a nonlinear differential model (cart with a pole) with a
//!   weighted state/control cost, to be integrated with Euler or RK4;
//! - [`LinearDifferential`]: `a = A x + B u + f` with a quadratic cost.

mod cartpole;
mod linear;
mod lqr;
mod quadratic;
mod unicycle;

pub use cartpole::{CartPole, CartPoleParams, StateControlCost};
pub use linear::LinearDifferential;
pub use lqr::{LinearConstraints, Lqr};
pub use quadratic::{QuadraticCost, QuadraticScratch};
pub use unicycle::Unicycle;

/// A dimension or value error in a toy model's definition.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ToyModelError {
    /// A matrix or vector has the wrong shape.
    #[error("{what} has shape {got}, expected {expected}")]
    Shape {
        /// The offending argument.
        what: &'static str,
        /// Its shape.
        got: String,
        /// The expected shape.
        expected: String,
    },
    /// A parameter is not finite or out of range.
    #[error("{what} must be {requirement}, got {value}")]
    Value {
        /// The offending parameter.
        what: &'static str,
        /// What it must satisfy.
        requirement: &'static str,
        /// Its value.
        value: f64,
    },
}

/// A small deterministic generator (SplitMix64) for `random` constructors, so
/// that the library does not depend on `rand`.
pub(crate) struct SplitMix(u64);

impl SplitMix {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// Uniform in [-1, 1).
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

pub(crate) fn check_shape(
    what: &'static str,
    m: &crate::linalg::Mat<f64>,
    r: usize,
    c: usize,
) -> Result<(), ToyModelError> {
    if m.nrows() != r || m.ncols() != c {
        return Err(ToyModelError::Shape {
            what,
            got: format!("{}×{}", m.nrows(), m.ncols()),
            expected: format!("{r}×{c}"),
        });
    }
    if !crate::linalg::all_finite(m.as_ref()) {
        return Err(ToyModelError::Value {
            what,
            requirement: "finite",
            value: f64::NAN,
        });
    }
    Ok(())
}

pub(crate) fn check_len(what: &'static str, v: &[f64], n: usize) -> Result<(), ToyModelError> {
    if v.len() != n {
        return Err(ToyModelError::Shape {
            what,
            got: v.len().to_string(),
            expected: n.to_string(),
        });
    }
    if let Some(&bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(ToyModelError::Value {
            what,
            requirement: "finite",
            value: bad,
        });
    }
    Ok(())
}
