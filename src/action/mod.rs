//! Action models: the discrete dynamics `x' = f(x, u)` and running cost
//! `ℓ(x, u)` of one knot, with their derivatives; and their continuous-time
//! counterparts, turned into discrete ones by the integrators.
//!
//! Model/data split: a model is immutable and `Send + Sync`; everything it
//! computes goes into an [`ActionData`] (outputs read by the solvers) and a
//! model-specific, typed `Workspace`, both created once per knot.

mod data;
mod differential;
pub mod integrator;
mod limits;
pub mod multibody;
pub mod numdiff;
pub mod toy;

pub use data::{ActionData, DifferentialActionData};
pub use differential::DifferentialActionModel;
pub use limits::{clamp_controls, has_control_limits, ControlLimits, ControlLimitsError};

use crate::pieces::constraint::ConstraintLayout;
use crate::state::State;

/// A discrete-time action model (one knot of a shooting problem).
///
/// `calc` fills `xnext` and `cost`; `calc_diff` fills `Fx`, `Fu`, `Lx`, `Lu`,
/// `Lxx`, `Lxu`, `Luu` and may assume that `calc` was just called with the same
/// arguments and the same data (Crocoddyl's contract). The `*_terminal`
/// variants evaluate the model without control, as a terminal node.
///
/// None of the four methods may allocate. Failures (a singular system inside
/// the model, say) are signalled by writing non-finite values, which the
/// solvers detect and report as typed errors.
/// Runs `f` on a zero control of length `nu` (from a static buffer up to
/// 64 controls, so that the default terminal methods do not allocate).
fn with_zero_control<R>(nu: usize, f: impl FnOnce(&[f64]) -> R) -> R {
    static ZEROS: [f64; 64] = [0.0; 64];
    if nu <= ZEROS.len() {
        f(&ZEROS[..nu])
    } else {
        f(&vec![0.0; nu])
    }
}

pub trait ActionModel: Send + Sync {
    /// Model-specific scratch and intermediate results, one per knot.
    type Workspace: Send;

    /// The state space.
    fn state(&self) -> &dyn State;
    /// Control dimension.
    fn nu(&self) -> usize;
    /// Creates the workspace of one knot.
    fn create_workspace(&self) -> Self::Workspace;

    /// Creates the output data of one knot. Override it to write constant
    /// derivatives once (e.g. the `Fx = A` of a linear model), so that
    /// `calc_diff` only updates what changes.
    fn create_data(&self) -> ActionData {
        let s = self.state();
        ActionData::new(s.nx(), s.ndx(), self.nu()).with_constraints(self.constraints().map_or(0, |c| c.ng()))
    }

    /// `xnext = f(x, u)`, `cost = ℓ(x, u)`.
    fn calc(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]);
    /// Derivatives of `f` and `ℓ` at `(x, u)`.
    fn calc_diff(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]);
    /// Terminal evaluation: `xnext = x`, `cost = ℓ_T(x)`. By default
    /// (Crocoddyl's `calc(data, x)`) `ℓ_T(x) = ℓ(x, 0)`, the running cost at
    /// zero control.
    fn calc_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        with_zero_control(self.nu(), |u| self.calc(d, w, x, u));
        d.xnext.copy_from_slice(x);
    }
    /// Terminal derivatives: `Lx` and `Lxx` (a terminal knot's `Fx`, `Fu`,
    /// `Lu`, `Lxu`, `Luu` are not read by the solvers). By default those of
    /// `ℓ(x, 0)` ([`Self::calc_terminal`]), with `Fx = I`.
    fn calc_diff_terminal(&self, d: &mut ActionData, w: &mut Self::Workspace, x: &[f64]) {
        with_zero_control(self.nu(), |u| self.calc_diff(d, w, x, u));
        crate::linalg::fill_zero(d.Fx.as_mut());
        for i in 0..d.Fx.nrows().min(d.Fx.ncols()) {
            d.Fx[(i, i)] = 1.0;
        }
    }

    /// A short name, used in error messages and reports.
    fn name(&self) -> &str {
        "action"
    }

    /// Control bounds `(u_lb, u_ub)`, each of length `nu` (Crocoddyl's
    /// `u_lb`/`u_ub`); `None` (the default): unbounded. Only the
    /// box-constrained solver ([`crate::solver::BoxFddp`]) reads them, and
    /// only if [`has_control_limits`] holds for them.
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        None
    }

    /// The rows of the hard constraints `g(x, u)` this model writes into
    /// [`ActionData::g`] (with `Gx`, `Gu` in `calc_diff`); `None` (the
    /// default): none. At a terminal knot `g = g(x)` and `Gu` is zero. Only
    /// the constrained solver ([`crate::solver::Sqp`]) enforces them.
    fn constraints(&self) -> Option<&ConstraintLayout> {
        None
    }
}
