//! Integrators: turn a [`DifferentialActionModel`](crate::action::DifferentialActionModel)
//! into a discrete [`ActionModel`](crate::action::ActionModel).
//!
//! - [`Euler`]: semi-implicit (symplectic) Euler with Crocoddyl's semantics,
//!   `dx = [v·dt + a·dt², a·dt]`, `x' = x ⊕ dx`, running cost `dt·ℓ`.
//! - [`Rk4`]: classical fourth-order Runge–Kutta on the manifold,
//!   `y_i = x ⊕ c_i·dt·k_{i−1}`, `k_i = [v(y_i), a(y_i, u)]`,
//!   `x' = x ⊕ dt/6·(k_0 + 2k_1 + 2k_2 + k_3)`, cost `dt/6·Σ b_i ℓ(y_i, u)`.
//!
//! Terminal nodes evaluate the differential model's terminal cost without
//! scaling (`cost = ℓ_T(x)`, `x' = x`), as Crocoddyl does.

mod euler;
mod rk4;

pub use euler::{Euler, EulerWorkspace};
pub use rk4::{Rk4, Rk4Workspace};

/// Invalid integrator parameter.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum IntegratorError {
    /// The time step is not a positive finite number.
    #[error("the integrator time step must be positive and finite, got {0}")]
    InvalidTimeStep(f64),
}

fn check_dt(dt: f64) -> Result<f64, IntegratorError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(IntegratorError::InvalidTimeStep(dt))
    }
}
