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
//!
//! The iteration is FDDP's (Mastalli et al. 2020; the shared engine of
//! [`super::Fddp`]): gap-closing rollouts, step lengths 2⁻ⁿ, the
//! regularisation schedule on `Quu`, the acceptance test against the
//! expected improvement `α(d₀ + ½αd₁)`, here from the risk-sensitive Q
//! function, of the actual decrease of a merit: the deterministic cost plus
//! the risk part of the objective as the local model predicts it (that
//! expected improvement minus the deterministic model's, from a policy
//! evaluation of the same gains), and the stopping test `|d₀ + ½d₁| <
//! th_stop` at a feasible iterate: the risk-sensitive gradient along the
//! feed-forward step vanishes. At σ → 0 it is FDDP. The risk-sensitive
//! objective of the iterate (deterministic cost plus the noise's
//! contribution) is [`RiskSensitive::objective`].

/// What every risk-sensitive solver offers beside its constructor
/// `new(problem, noise, sigma)`: settings, σ, the noise, one backward pass.
macro_rules! risk_solver_common {
    ($name:ident) => {
        impl $name {
            /// A solver with the given settings.
            pub fn with_options(
                problem: ShootingProblem,
                noise: Noise,
                sigma: f64,
                options: SolverOptions,
            ) -> Result<Self, NoiseError> {
                let mut s = Self::new(problem, noise, sigma)?;
                s.0.options = std::sync::Arc::new(options);
                Ok(s)
            }

            /// The risk sensitivity σ.
            pub fn sigma(&self) -> f64 {
                self.0.dir.sigma
            }

            /// The noise.
            pub fn noise(&self) -> &Noise {
                &self.0.dir.noise
            }

            /// The filter pass and one backward pass at the current
            /// derivatives (with the solver's current regularisation).
            pub fn backward_pass(&mut self) -> Result<(), SolverError> {
                self.0.backward_pass()
            }
        }
    };
}

mod closed_loop;
mod filter;
mod ral2021;
mod sweep;
mod whittle;

pub use ral2021::{OnBreakdown, RiskSensitiveRal2021};
pub use whittle::{OutputFeedback, RiskSensitiveWhittle};

use super::callback::Callback;
use super::engine::{accepts, trial_expected_improvement, Direction, DirectionFailure, Engine};
use super::options::SolverOptions;
use super::report::{RiskCondition, RiskSummary, SolveReport, SolverError};
use super::workspace::{BackwardFailure, Workspace};
use super::Solver;
use crate::linalg::Mat;
use crate::noise::{Noise, NoiseError};
use crate::problem::ShootingProblem;
use filter::{Filter, SingularInnovation};
use sweep::{Objective, Sweep, SweepFailure};

/// The risk-sensitive direction: the noise, the estimator and the exact
/// backward pass, and the objective of the last pass; FDDP's iteration.
pub(crate) struct RiskDirection {
    noise: Noise,
    sigma: f64,
    filter: Filter,
    sweep: Sweep,
    objective: Objective,
}

impl Direction for RiskDirection {
    fn name(&self) -> &'static str {
        "RiskSensitive"
    }

    fn feasibility_driven(&self) -> bool {
        true
    }

    /// The noise replaced: the filter and the sweep rebuilt for its shapes.
    fn set_noise(&mut self, problem: &ShootingProblem, noise: Noise) -> Result<(), NoiseError> {
        check(problem, &noise, self.sigma)?;
        self.filter = Filter::new(problem, &noise);
        self.sweep = Sweep::new(problem, &self.filter, &noise);
        self.noise = noise;
        Ok(())
    }

    /// The filter pass at the knots' current derivatives.
    fn prepare(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), SolverError> {
        let iter = ws.iter;
        self.filter
            .run(problem, &self.noise)
            .map_err(|SingularInnovation(knot)| SolverError::SingularInnovation { iter, knot })
    }

    /// The exact LEQG backward pass, writing the gains into `ws`.
    fn backward(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), DirectionFailure> {
        let (iter, preg, sigma) = (ws.iter, ws.preg, self.sigma);
        self.objective = self
            .sweep
            .run(problem, &self.filter, &self.noise, ws, sigma, preg, false)
            .map_err(|f| sweep_failure(f, iter, sigma, RiskCondition::Expectation))?;
        Ok(())
    }

    /// FDDP's test on a merit: the deterministic cost plus the risk part of
    /// the objective as the local model predicts it (the risk-sensitive
    /// model's `dV_exp` minus the deterministic model's).
    fn accepts(&mut self, problem: &ShootingProblem, ws: &mut Workspace, alpha: f64, o: &SolverOptions) -> bool {
        trial_expected_improvement(problem, ws, alpha, true);
        ws.dV += ws.dV_exp - self.sweep.deterministic_expected(alpha);
        accepts(ws, o, true)
    }

    fn solution_extras(&self, _problem: &ShootingProblem) -> Option<RiskSummary> {
        Some(RiskSummary {
            sigma: self.sigma,
            recursion: "exact",
            objective: Some(self.objective.merit),
            covariances: self.filter.sigma.to_vec(),
            filter_gains: self.filter.knots.iter().map(|k| k.G.clone()).collect(),
            kept_gains: None,
        })
    }
}

/// A failed sweep as the engine sees it: a breakdown (of `condition`) is
/// fatal, a non-positive-definite `Quu` or a non-finite value asks for more
/// regularisation.
fn sweep_failure(f: SweepFailure, iter: usize, sigma: f64, condition: RiskCondition) -> DirectionFailure {
    match f {
        SweepFailure::Breakdown(knot) => DirectionFailure::Fatal(SolverError::RiskBreakdown {
            iter,
            knot,
            sigma,
            condition,
        }),
        SweepFailure::NotPositiveDefinite(t) => DirectionFailure::Backward(BackwardFailure::NotPositiveDefinite(t)),
        SweepFailure::NonFinite(t) => DirectionFailure::Backward(BackwardFailure::NonFinite(t)),
    }
}

/// Checks that `noise` fits the problem's horizon and tangent space and
/// that σ is finite (both recursions).
fn check(problem: &ShootingProblem, noise: &Noise, sigma: f64) -> Result<(), NoiseError> {
    noise.check(problem.horizon(), problem.ndx())?;
    if !sigma.is_finite() {
        return Err(NoiseError::NotCovariance {
            what: "sigma".into(),
            why: format!("{sigma} is not finite"),
        });
    }
    Ok(())
}

/// Checks that `gains` has one `nu × ndx` gain per knot (any empty gain at a
/// knot without controls).
fn check_gains(problem: &ShootingProblem, gains: &[Mat<f64>]) -> Result<(), SolverError> {
    let horizon = problem.horizon();
    let ndx = problem.ndx();
    if gains.len() != horizon {
        return Err(SolverError::InvalidOptions(format!(
            "evaluate_policy: {} gains for {horizon} knots",
            gains.len()
        )));
    }
    for (t, k) in gains.iter().enumerate() {
        let nu = problem.node(t).nu();
        // A knot without controls (an impulse) takes any empty gain.
        if k.nrows() != nu || (nu > 0 && k.ncols() != ndx) {
            return Err(SolverError::InvalidOptions(format!(
                "evaluate_policy: the gain of knot {t} is {}×{}, the knot needs {nu}×{ndx}",
                k.nrows(),
                k.ncols()
            )));
        }
    }
    Ok(())
}

/// What [`RiskSensitive::evaluate_policy`] finds for a policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolicyEvaluation {
    /// The sensitivity σ of the objective.
    pub sigma: f64,
    /// `J(σ) = (1/σ) log E exp(σL)` (`E[L]` at σ = 0).
    pub objective: f64,
    /// `E[L]`.
    pub expected: f64,
}

/// The risk-sensitive solver (see the module documentation).
pub struct RiskSensitive(Engine<RiskDirection>);

impl RiskSensitive {
    /// A solver for `problem` with the uncertainty `noise` and sensitivity
    /// `sigma`; the noise must fit the problem's horizon and tangent space.
    pub fn new(problem: ShootingProblem, noise: Noise, sigma: f64) -> Result<Self, NoiseError> {
        check(&problem, &noise, sigma)?;
        let filter = Filter::new(&problem, &noise);
        let sweep = Sweep::new(&problem, &filter, &noise);
        let dir = RiskDirection {
            noise,
            sigma,
            filter,
            sweep,
            objective: Objective::default(),
        };
        let ws = Workspace::new(&problem);
        Ok(Self(Engine::new(dir, problem, ws, SolverOptions::default())))
    }

    fn part(&self) -> &RiskDirection {
        &self.0.dir
    }

    /// The risk-sensitive objective `(1/σ) log E exp(σL)` of the iterate of
    /// the last backward pass under its feedback, for the local model (the
    /// deterministic cost plus the noise's contribution).
    pub fn objective(&self) -> f64 {
        self.part().objective.merit
    }

    /// The objective the last backward pass predicts after its full
    /// feed-forward step.
    pub fn predicted_objective(&self) -> f64 {
        self.part().objective.predicted
    }

    /// The exact risk-sensitive objective `J(σ) = (1/σ) log E exp(σL)` and
    /// the expected cost `E[L]` of the affine output-feedback policy
    /// `u_t = ū_t − K_t (x̂_t ⊖ x̄_t)` around `(xs, us)` (any gains: DDP's,
    /// another recursion's, scaled ones), with the estimator of this
    /// solver's noise (the Kalman filter along `xs`), on the local
    /// linear-Gaussian model: the linearised dynamics with the gaps of
    /// `(xs, us)`, the quadratic cost model, the noise. The sweep's
    /// exponential-quadratic recursion on `(δx, e)` with `K̃ = [K, −K]` given
    /// (steps 1 and 4 of the sweep), its log-det constants and both existence
    /// conditions (every knot, and the initial-state uncertainty); `E[L]` is
    /// the same recursion at σ = 0. For a linear-quadratic problem it is exact.
    ///
    /// # Errors
    /// [`SolverError::WarmStart`] if `(xs, us)` or the gains do not fit the
    /// problem; [`SolverError::SingularInnovation`]; [`SolverError::RiskBreakdown`]
    /// (iteration 0) when `E exp(σL)` is infinite for this policy.
    pub fn evaluate_policy(
        &mut self,
        xs: &[Vec<f64>],
        us: &[Vec<f64>],
        gains: &[Mat<f64>],
    ) -> Result<PolicyEvaluation, SolverError> {
        check_gains(&self.0.problem, gains)?;
        self.0.set_candidate(xs, us, false)?;
        self.0.calc_diff();
        let dir = &mut self.0.dir;
        dir.filter
            .run(&self.0.problem, &dir.noise)
            .map_err(|SingularInnovation(knot)| SolverError::SingularInnovation { iter: 0, knot })?;
        let mut values = [0.0; 2];
        for (v, sigma) in values.iter_mut().zip([dir.sigma, 0.0]) {
            for (a, b) in self.0.ws.K.iter_mut().zip(gains).filter(|(a, _)| a.nrows() > 0) {
                a.copy_from(b);
            }
            let o = dir
                .sweep
                .run(
                    &self.0.problem,
                    &dir.filter,
                    &dir.noise,
                    &mut self.0.ws,
                    sigma,
                    0.0,
                    true,
                )
                .map_err(|f| match f {
                    SweepFailure::Breakdown(knot) => SolverError::RiskBreakdown {
                        iter: 0,
                        knot,
                        sigma,
                        condition: RiskCondition::Expectation,
                    },
                    SweepFailure::NotPositiveDefinite(t) | SweepFailure::NonFinite(t) => {
                        SolverError::NonFiniteValueFunction {
                            iter: 0,
                            node: t,
                            preg: 0.0,
                        }
                    }
                })?;
            *v = o.merit;
        }
        Ok(PolicyEvaluation {
            sigma: dir.sigma,
            objective: values[0],
            expected: values[1],
        })
    }

    /// The Kalman gains `G_t` of the last filter pass (`ndx × ny`; empty without a measurement).
    pub fn filter_gains(&self) -> impl ExactSizeIterator<Item = &Mat<f64>> {
        self.part().filter.knots.iter().map(|k| &k.G)
    }

    /// The estimation-error covariances `Σ_0 … Σ_T` of the last filter pass
    /// (zero without a measurement).
    pub fn covariances(&self) -> &[Mat<f64>] {
        &self.part().filter.sigma
    }

    /// Keeps every knot's value Hessian after each backward pass, for
    /// [`Self::value_hessians`] (off by default: the sweep then works on two
    /// matrices of size `2ndx` instead of `T + 1`).
    pub fn keep_value_hessians(&mut self, keep: bool) {
        let horizon = self.0.problem.horizon();
        self.0.dir.sweep.keep_value_hessians(keep, horizon);
    }

    /// The quadratic value functions `S_t` in `(δx, e)`, `e = δx − δx̂` the
    /// estimation error (`2ndx` square; `ndx`, in `δx`, without a
    /// measurement), of the last backward pass — if they are kept
    /// ([`Self::keep_value_hessians`]; empty otherwise).
    pub fn value_hessians(&self) -> &[Mat<f64>] {
        &self.part().sweep.S
    }

    /// Their linear terms `s_t`.
    pub fn value_gradients(&self) -> &[Vec<f64>] {
        &self.part().sweep.s
    }

    /// Their constant terms `c_t`.
    pub fn value_constants(&self) -> &[f64] {
        &self.part().sweep.c
    }
}

engine_solver!(RiskSensitive);
risk_solver_common!(RiskSensitive);
