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

/// Passes the differential model's constraints `g(x, u)` (and, with
/// `derivatives`, `Gx`, `Gu`) on to the discrete knot unscaled: the
/// constraint of a knot holds at its start `(x, u)`.
pub(crate) fn pass_constraints(
    d: &mut crate::action::ActionData,
    dd: &crate::action::DifferentialActionData,
    derivatives: bool,
) {
    if d.g.is_empty() {
        return;
    }
    d.g.copy_from_slice(&dd.g);
    if derivatives {
        crate::linalg::copy(d.Gx.as_mut(), dd.Gx.as_ref());
        crate::linalg::copy(d.Gu.as_mut(), dd.Gu.as_ref());
    }
}
