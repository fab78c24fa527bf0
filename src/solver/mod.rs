//! Solvers for shooting problems.
//!
//! [`Ddp`] and [`Fddp`] reproduce Crocoddyl's `SolverDDP` and `SolverFDDP`
//! (3.x) detail for detail: the Riccati sweep with regularisation `μ` on
//! `Quu` and `Vxx`, gains `K = Quu⁻¹Qxuᵀ`, `k = Quu⁻¹Qu`, the control update
//! `û = u − αk − K(x̂ ⊖ x)`, step lengths 2⁻ⁿ, the acceptance tests, the
//! regularisation schedule and the stopping test `|d₀ + ½d₁| < th_stop` on a
//! feasible iterate. [`BoxFddp`] is Crocoddyl's `SolverBoxFDDP`: FDDP with
//! the models' control bounds ([`crate::action::ActionModel::control_limits`]),
//! enforced by a box QP ([`BoxQp`]) in the backward pass and by clamping in
//! the forward pass. After setup, an iteration allocates nothing.

/// The [`Solver`] methods of a solver that wraps the shared engine
/// (`Self(Engine<D>)`), and the inherent steps of an iteration it shares.
macro_rules! engine_solver {
    ($name:ident) => {
        impl $name {
            /// Sets the iterate `(xs, us)` without solving (Crocoddyl's `setCandidate`).
            pub fn set_candidate(
                &mut self,
                xs: &[Vec<f64>],
                us: &[Vec<f64>],
                is_feasible: bool,
            ) -> Result<(), SolverError> {
                self.0.set_candidate(xs, us, is_feasible)
            }
            /// Evaluates the knots and their derivatives at the iterate, and
            /// its gaps; returns the (deterministic) cost.
            pub fn calc_diff(&mut self) -> f64 {
                self.0.calc_diff()
            }
            /// A forward pass of step length `alpha` from the current gains
            /// (Crocoddyl's `tryStep`): returns the reduction of the
            /// (deterministic) cost, NaN if the rollout blew up.
            pub fn try_step(&mut self, alpha: f64) -> f64 {
                self.0.try_step(alpha)
            }
            /// Consumes the solver and returns its problem.
            pub fn into_problem(self) -> ShootingProblem {
                self.0.problem
            }
        }

        #[allow(non_snake_case)]
        impl Solver for $name {
            fn name(&self) -> &'static str {
                self.0.name()
            }
            fn solve(&mut self) -> Result<SolveReport, SolverError> {
                self.0.solve(None, false)
            }
            fn solve_from(
                &mut self,
                xs: &[Vec<f64>],
                us: &[Vec<f64>],
                is_feasible: bool,
            ) -> Result<SolveReport, SolverError> {
                self.0.solve(Some((xs, us)), is_feasible)
            }
            fn solve_from_into(
                &mut self,
                xs: &[Vec<f64>],
                us: &[Vec<f64>],
                is_feasible: bool,
                report: &mut SolveReport,
            ) -> Result<(), SolverError> {
                self.0.solve_into(Some((xs, us)), is_feasible, report)
            }
            fn problem(&self) -> &ShootingProblem {
                &self.0.problem
            }
            fn problem_mut(&mut self) -> &mut ShootingProblem {
                &mut self.0.problem
            }
            fn options(&self) -> &SolverOptions {
                &self.0.options
            }
            fn options_mut(&mut self) -> &mut SolverOptions {
                std::sync::Arc::make_mut(&mut self.0.options)
            }
            fn add_callback(&mut self, cb: Box<dyn Callback>) {
                self.0.callbacks.push(cb);
            }
            fn clear_callbacks(&mut self) {
                self.0.callbacks.clear();
            }
            fn xs(&self) -> &[Vec<f64>] {
                &self.0.ws.xs
            }
            fn us(&self) -> &[Vec<f64>] {
                &self.0.ws.us
            }
            fn K(&self) -> &[Mat<f64>] {
                &self.0.ws.K
            }
            fn k(&self) -> &[Vec<f64>] {
                &self.0.ws.k
            }
            fn Vx(&self) -> &[Vec<f64>] {
                &self.0.ws.Vx
            }
            fn Vxx(&self) -> &[Mat<f64>] {
                &self.0.ws.Vxx
            }
            fn fs(&self) -> &[Vec<f64>] {
                &self.0.ws.fs
            }
            fn is_feasible(&self) -> bool {
                self.0.ws.is_feasible
            }
            fn risk(&self) -> Option<$crate::solver::RiskSummary> {
                self.0.dir.solution_extras(&self.0.problem)
            }
            fn set_noise(&mut self, noise: $crate::noise::Noise) -> Result<(), $crate::noise::NoiseError> {
                self.0.dir.set_noise(&self.0.problem, noise)
            }
        }
    };
}

mod boxqp;
mod callback;
mod choice;
mod ddp;
mod engine;
mod gains;
mod options;
mod report;
mod risk;
mod sqp;
mod workspace;

pub use boxqp::{BoxQp, BoxQpNotPositiveDefinite, BoxQpOptions, BoxQpStatus};
pub use callback::{Callback, Logger, Sci, Verbose};
pub use choice::{RiskRecursion, SolverChoice};
pub use ddp::{BoxFddp, Ddp, Fddp};
pub use options::SolverOptions;
pub use report::{
    IterationRecord, KeptGains, KeptRun, PhaseTimes, RiskCondition, RiskSummary, SolveReport, SolveStatus, SolverError,
};
pub use risk::{
    OnBreakdown, OutputFeedback, PolicyEvaluation, RiskSensitive, RiskSensitiveRal2021, RiskSensitiveWhittle,
};
pub use sqp::{QpSettings, Sqp, SqpSettings};

use crate::linalg::Mat;
use crate::problem::ShootingProblem;

/// What every solver offers: solve, and read back the solution and its policy.
#[allow(non_snake_case)]
pub trait Solver: Send {
    /// The solver's name (`"DDP"`, `"FDDP"`, `"BoxFDDP"`).
    fn name(&self) -> &'static str;
    /// Solves from Crocoddyl's cold start: zero states (`State::zero`) and zero controls.
    fn solve(&mut self) -> Result<SolveReport, SolverError>;
    /// Solves from the guess `(xs, us)`; `is_feasible` says whether `xs` is a
    /// rollout of `us` from `x0` (if unsure, pass `false`).
    fn solve_from(&mut self, xs: &[Vec<f64>], us: &[Vec<f64>], is_feasible: bool) -> Result<SolveReport, SolverError>;
    /// [`Self::solve_from`], its report written into `report`: the engine's
    /// solvers reuse the report's storage, so that a serial solve into a
    /// report that has held as many iterations allocates nothing (the
    /// receding horizon of [`crate::mpc`] solves this way).
    fn solve_from_into(
        &mut self,
        xs: &[Vec<f64>],
        us: &[Vec<f64>],
        is_feasible: bool,
        report: &mut SolveReport,
    ) -> Result<(), SolverError> {
        *report = self.solve_from(xs, us, is_feasible)?;
        Ok(())
    }
    /// The problem.
    fn problem(&self) -> &ShootingProblem;
    /// The problem, mutably (e.g. to change `x0` between MPC solves).
    fn problem_mut(&mut self) -> &mut ShootingProblem;
    /// The settings.
    fn options(&self) -> &SolverOptions;
    /// The settings, mutably.
    fn options_mut(&mut self) -> &mut SolverOptions;
    /// Adds a callback.
    fn add_callback(&mut self, cb: Box<dyn Callback>);
    /// Removes every callback.
    fn clear_callbacks(&mut self);
    /// The state trajectory (`T + 1` states).
    fn xs(&self) -> &[Vec<f64>];
    /// The control trajectory (`T` controls).
    fn us(&self) -> &[Vec<f64>];
    /// Feedback gains `K_t` (`nu × ndx`); the policy is `u = u_t − K_t (x ⊖ x_t)`.
    fn K(&self) -> &[Mat<f64>];
    /// Feed-forward terms `k_t` of the last backward pass.
    fn k(&self) -> &[Vec<f64>];
    /// Value-function gradients `Vx_t` of the last backward pass.
    fn Vx(&self) -> &[Vec<f64>];
    /// Value-function Hessians `Vxx_t` of the last backward pass.
    fn Vxx(&self) -> &[Mat<f64>];
    /// The gaps `f̄_t` of the iterate at the last derivative evaluation.
    fn fs(&self) -> &[Vec<f64>];
    /// Whether the current iterate is dynamically feasible.
    fn is_feasible(&self) -> bool;
    /// What a risk-sensitive solver adds to its solution (σ, recursion,
    /// objective, the filter's covariances and gains); `None` for the others.
    fn risk(&self) -> Option<RiskSummary> {
        None
    }
    /// Replaces a risk-sensitive solver's noise (one per running knot of
    /// its problem), its estimator and sweep rebuilt for it (this
    /// allocates); the others have no noise and refuse. A receding horizon
    /// over a risk-sensitive plan sets each window's noise this way.
    fn set_noise(&mut self, _noise: crate::noise::Noise) -> Result<(), crate::noise::NoiseError> {
        Err(crate::noise::NoiseError::Unsupported {
            what: format!("the noise of {}", self.name()),
            why: "the solver has no noise (a risk-sensitive solver has)".into(),
        })
    }
}
