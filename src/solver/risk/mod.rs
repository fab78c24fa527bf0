//! The risk-sensitive solver with measurement uncertainty (Hammoud, Khadiv,
//! Righetti, RA-L 2021, §II-C–D and §III; exact discrete form).
//!
//! Around the nominal trajectory it minimises `(1/σ) log E exp(σ·L)` for
//! the linearised dynamics with the Gaussian noise of a [`Noise`], under an
//! output-feedback policy `u = u_t − k_t − K_t (x̂ ⊖ x_t)` that acts on the
//! estimate `x̂` of an extended Kalman filter run along the nominal
//! trajectory ([`filter`]). The backward pass ([`sweep`]) is the exact
//! LEQG recursion on the augmented system of state and estimation error,
//! with `W = (I − σL̃ᵀS'L̃)⁻¹` factored by Cholesky: its failure is a
//! [`SolverError::RiskBreakdown`] at the knot (σ too large for the noise),
//! distinct from a non-positive-definite `Quu`. `σ > 0` is risk-averse,
//! `σ < 0` risk-seeking, `σ = 0` the risk-neutral (LQG) limit; without a
//! measurement the state is known and the recursion is iterative LEQG.

mod filter;
mod sweep;

use super::engine::{Engine, Variant};
use super::report::SolverError;
use crate::linalg::Mat;
use crate::noise::{Noise, NoiseError};
use crate::problem::ShootingProblem;
use filter::{Filter, SingularInnovation};
use sweep::{Objective, Sweep, SweepFailure};

/// The risk-sensitive solver.
pub struct RiskSensitive {
    engine: Engine,
    noise: Noise,
    filter: Filter,
    sweep: Sweep,
    sigma: f64,
    objective: Objective,
}

#[allow(non_snake_case)]
impl RiskSensitive {
    /// A solver for `problem` with the uncertainty `noise` and sensitivity
    /// `sigma`; the noise must fit the problem's horizon and tangent space.
    pub fn new(problem: ShootingProblem, noise: Noise, sigma: f64) -> Result<Self, NoiseError> {
        noise.check(problem.horizon(), problem.ndx())?;
        if !sigma.is_finite() {
            return Err(NoiseError::NotCovariance {
                what: "sigma".into(),
                why: format!("{sigma} is not finite"),
            });
        }
        let engine = Engine::new(Variant::Fddp, problem);
        let filter = Filter::new(&engine.problem, &noise);
        let sweep = Sweep::new(&engine.problem, &filter, &noise);
        Ok(Self {
            engine,
            noise,
            filter,
            sweep,
            sigma,
            objective: Objective::default(),
        })
    }

    /// The risk sensitivity σ.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Sets the iterate `(xs, us)`.
    pub fn set_candidate(&mut self, xs: &[Vec<f64>], us: &[Vec<f64>], is_feasible: bool) -> Result<(), SolverError> {
        self.engine.set_candidate(xs, us, is_feasible)
    }

    /// Evaluates the knots and their derivatives at the iterate, and its gaps; returns the cost.
    pub fn calc_diff(&mut self) -> f64 {
        self.engine.calc_diff()
    }

    /// The filter pass and one risk-sensitive backward pass at the current
    /// derivatives (with the solver's current regularisation).
    pub fn backward_pass(&mut self) -> Result<(), SolverError> {
        let iter = self.engine.ws.iter;
        self.filter
            .run(&self.engine.problem, &self.noise)
            .map_err(|SingularInnovation(knot)| SolverError::SingularInnovation { iter, knot })?;
        let preg = self.engine.ws.preg;
        let sigma = self.sigma;
        self.objective = self
            .sweep
            .run(
                &self.engine.problem,
                &self.filter,
                &self.noise,
                &mut self.engine.ws,
                sigma,
                preg,
            )
            .map_err(|f| match f {
                SweepFailure::Breakdown(knot) => SolverError::RiskBreakdown { iter, knot, sigma },
                SweepFailure::NotPositiveDefinite(node) => SolverError::QuuNotPositiveDefinite { iter, node, preg },
                SweepFailure::NonFinite(node) => SolverError::NonFiniteValueFunction { iter, node, preg },
            })?;
        Ok(())
    }

    /// The risk-sensitive objective of the current iterate under its
    /// feedback (the deterministic cost included), from the last backward pass.
    pub fn objective(&self) -> f64 {
        self.objective.merit
    }

    /// The objective the last backward pass predicts after its full
    /// feed-forward step.
    pub fn predicted_objective(&self) -> f64 {
        self.objective.predicted
    }

    /// Feedback gains `K_t` (`nu × ndx`) on the estimate:
    /// `u = u_t − k_t − K_t (x̂ ⊖ x_t)`.
    pub fn K(&self) -> &[Mat<f64>] {
        &self.engine.ws.K
    }

    /// Feed-forward terms `k_t`.
    pub fn k(&self) -> &[Vec<f64>] {
        &self.engine.ws.k
    }

    /// The Kalman gains `G_t` of the last filter pass (`ndx × ny`; empty without a measurement).
    pub fn filter_gains(&self) -> impl ExactSizeIterator<Item = &Mat<f64>> {
        self.filter.knots.iter().map(|k| &k.G)
    }

    /// The estimation-error covariances `Σ_0 … Σ_T` of the last filter pass
    /// (zero without a measurement).
    pub fn covariances(&self) -> &[Mat<f64>] {
        &self.filter.sigma
    }

    /// The quadratic value functions `S_t` in `(δx̂, e)` (`2ndx` square; `ndx` without a measurement).
    pub fn value_hessians(&self) -> &[Mat<f64>] {
        &self.sweep.S
    }

    /// Their linear terms `s_t`.
    pub fn value_gradients(&self) -> &[Vec<f64>] {
        &self.sweep.s
    }

    /// Their constant terms `c_t`.
    pub fn value_constants(&self) -> &[f64] {
        &self.sweep.c
    }

    /// The problem.
    pub fn problem(&self) -> &ShootingProblem {
        &self.engine.problem
    }

    /// The state trajectory.
    pub fn xs(&self) -> &[Vec<f64>] {
        &self.engine.ws.xs
    }

    /// The control trajectory.
    pub fn us(&self) -> &[Vec<f64>] {
        &self.engine.ws.us
    }
}
