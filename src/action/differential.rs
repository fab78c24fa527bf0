//! Continuous-time action models.

use super::DifferentialActionData;
use crate::pieces::constraint::ConstraintLayout;
use crate::state::State;

/// A differential action model: `a = a(x, u)` (the time derivative of the
/// velocity part of `x`) and a cost rate `ℓ(x, u)`. An integrator
/// ([`crate::action::integrator`]) turns it into a discrete [`super::ActionModel`].
///
/// The same contract as for discrete models applies: `calc_diff` follows `calc`
/// at the same point, nothing allocates, failures show as non-finite outputs.
pub trait DifferentialActionModel: Send + Sync {
    /// Model-specific scratch, one per knot.
    type Workspace: Send;

    /// The state space (`nv` of it is the size of `xout`).
    fn state(&self) -> &dyn State;
    /// Control dimension.
    fn nu(&self) -> usize;
    /// Creates the workspace of one knot.
    fn create_workspace(&self) -> Self::Workspace;

    /// Creates the output data of one knot.
    fn create_data(&self) -> DifferentialActionData {
        let s = self.state();
        DifferentialActionData::new(s.nv(), s.ndx(), self.nu())
            .with_constraints(self.constraints().map_or(0, |c| c.ng()))
    }

    /// `xout = a(x, u)`, `cost = ℓ(x, u)`.
    fn calc(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]);
    /// Derivatives at `(x, u)`.
    fn calc_diff(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64], u: &[f64]);
    /// Terminal cost `ℓ_T(x)` (the acceleration is not used).
    fn calc_terminal(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64]);
    /// Terminal derivatives `Lx`, `Lxx`.
    fn calc_diff_terminal(&self, d: &mut DifferentialActionData, w: &mut Self::Workspace, x: &[f64]);

    /// A short name, used in error messages and reports.
    fn name(&self) -> &str {
        "differential action"
    }

    /// Control bounds `(u_lb, u_ub)` (see [`super::ActionModel::control_limits`]),
    /// which the integrators pass on; `None` (the default): unbounded.
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        None
    }

    /// The rows of the hard constraints `g(x, u)` written into
    /// [`DifferentialActionData::g`] (see [`super::ActionModel::constraints`]),
    /// which the integrators pass on unscaled; `None` (the default): none.
    fn constraints(&self) -> Option<&ConstraintLayout> {
        None
    }
}
