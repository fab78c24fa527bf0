//! What a solve returns, and the typed ways it can fail.

use crate::linalg::Mat;
use crate::problem::ProblemError;

/// One row of the iteration history (the columns of Crocoddyl's verbose table).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IterationRecord {
    /// Iteration index (from 0).
    pub iter: usize,
    /// Total cost after the iteration's step.
    pub cost: f64,
    /// Stopping criterion `|d₀ + ½d₁|`.
    pub stop: f64,
    /// `|d₀|`, the first-order term of the expected improvement.
    pub grad: f64,
    /// Regularisation after the iteration.
    pub preg: f64,
    /// Step length of the last trial (the accepted one, if any).
    pub step: f64,
    /// `‖f̄‖∞`, the largest gap at the start of the iteration.
    pub ffeas: f64,
    /// Expected cost reduction of the last trial.
    pub dv_exp: f64,
    /// Actual cost reduction of the last trial.
    pub dv: f64,
    /// Whether a step was accepted.
    pub accepted: bool,
}

/// How a solve ended without error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// The iterate is feasible and `stop < th_stop`.
    Converged,
    /// `max_iter` iterations ran without meeting the stopping test.
    MaxIterations,
    /// The options' `time_limit` ran out before the stopping test was met
    /// (the iterate is the last accepted one).
    TimeLimit,
    /// The regularisation reached `reg_max` and the solver, told to
    /// (`ral2021`'s `on_breakdown: keep_last_gains`), kept its last arrays
    /// instead of failing: the iterate is the last accepted one, the gains
    /// are what the backward passes last wrote ([`KeptGains`] says which
    /// knots' come from a failed pass).
    KeptLastGains,
}

/// Where a solve's time went, by phase (wall clock, measured around each
/// phase: four clock reads per iteration). Solvers that are not built on the
/// DDP engine (the SQP) report zeros.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// `calc_diff` of every knot at the iterate, its gaps and the direction's
    /// preparation (Crocoddyl's `calcDiff`), and the initial `calc`.
    pub calc_diff: std::time::Duration,
    /// Backward passes, regularisation retries included, and the expected
    /// improvement (Crocoddyl's `backwardPass`, `updateExpectedImprovement`).
    pub backward: std::time::Duration,
    /// Trial rollouts of the line search (Crocoddyl's `forwardPass`: `calc` of
    /// every knot along the rollout).
    pub rollouts: std::time::Duration,
    /// Number of derivative evaluations.
    pub calc_diff_count: usize,
    /// Number of backward passes (retries included).
    pub backward_count: usize,
    /// Number of trial rollouts.
    pub rollout_count: usize,
}

/// The outcome of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveReport {
    /// How it ended.
    pub status: SolveStatus,
    /// Crocoddyl's `iter`: index of the iteration that met the stopping test,
    /// or `max_iter` if none did.
    pub iter: usize,
    /// Final total cost.
    pub cost: f64,
    /// Final stopping criterion.
    pub stop: f64,
    /// Final regularisation.
    pub preg: f64,
    /// Whether the final iterate is dynamically feasible (all gaps closed).
    pub is_feasible: bool,
    /// One record per iteration.
    pub history: Vec<IterationRecord>,
    /// Where the time went.
    pub phases: PhaseTimes,
}

impl SolveReport {
    /// A report of no solve yet (what [`crate::solver::Solver::solve_from_into`] fills).
    pub fn empty() -> Self {
        Self {
            status: SolveStatus::MaxIterations,
            iter: 0,
            cost: f64::NAN,
            stop: f64::NAN,
            preg: 0.0,
            is_feasible: false,
            history: Vec::new(),
            phases: PhaseTimes::default(),
        }
    }

    /// Whether the stopping test was met.
    pub fn converged(&self) -> bool {
        self.status == SolveStatus::Converged
    }
}

/// Why a solve failed.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SolverError {
    /// A solver setting is out of range.
    #[error("invalid solver options: {0}")]
    InvalidOptions(String),
    /// The warm start does not fit the problem.
    #[error("invalid warm start: {0}")]
    WarmStart(#[from] ProblemError),
    /// The problem's cost at the initial guess is NaN or infinite.
    #[error("the cost at the initial guess is not finite ({cost}); first non-finite knot: {node:?}")]
    NonFiniteInitialCost {
        /// The total cost.
        cost: f64,
        /// The first knot whose cost is not finite (T = terminal).
        node: Option<usize>,
    },
    /// `Quu` stayed non-positive-definite up to the largest regularisation.
    #[error("Quu is not positive definite at knot {node} (iteration {iter}) even with regularisation {preg:e}")]
    QuuNotPositiveDefinite {
        /// Iteration index.
        iter: usize,
        /// Knot index.
        node: usize,
        /// Regularisation reached.
        preg: f64,
    },
    /// The value function became NaN or infinite up to the largest regularisation.
    #[error("the value function is not finite at knot {node} (iteration {iter}) even with regularisation {preg:e}")]
    NonFiniteValueFunction {
        /// Iteration index.
        iter: usize,
        /// Knot index.
        node: usize,
        /// Regularisation reached.
        preg: f64,
    },
    /// Every trial of the line search produced a NaN or infinite rollout, up to the largest regularisation.
    #[error("every line-search trial of iteration {iter} produced a non-finite rollout (first at knot {node})")]
    NonFiniteRollout {
        /// Iteration index.
        iter: usize,
        /// Knot where the last trial became non-finite (T = terminal).
        node: usize,
    },
    /// The risk-sensitive solution does not exist: an existence condition
    /// ([`RiskCondition`]) fails at a knot, or at the initial-state
    /// uncertainty (`knot: None`). σ is too large for this noise.
    #[error("risk breakdown at {}: σ = {sigma} is too large for the noise ({condition}; iteration {iter})", match knot { Some(k) => format!("knot {k}"), None => "the initial-state uncertainty".to_string() })]
    RiskBreakdown {
        /// Iteration index.
        iter: usize,
        /// Knot index (`None`: the initial state).
        knot: Option<usize>,
        /// The sensitivity.
        sigma: f64,
        /// The condition that fails.
        condition: RiskCondition,
    },
    /// The estimator's innovation covariance is singular at a knot (no
    /// measurement noise on a direction the error covariance also lacks).
    #[error("the innovation covariance of the estimator is not positive definite at knot {knot} (iteration {iter}): give the measurement some noise")]
    SingularInnovation {
        /// Iteration index.
        iter: usize,
        /// Knot index.
        knot: usize,
    },
    /// The constrained solver's QP has no solution: clarabel certified it
    /// primal infeasible. `knots` are those whose rows carry the certificate
    /// (T = terminal); the dynamics rows of `t → t+1` count for `t`.
    #[error("the constrained QP of iteration {iter} is infeasible (certified by clarabel); knots involved: {knots:?}")]
    QpInfeasible {
        /// Iteration index.
        iter: usize,
        /// The knots involved.
        knots: Vec<usize>,
    },
    /// clarabel ended without a solution or certificate.
    #[error("the constrained QP of iteration {iter} failed: {status}")]
    QpFailed {
        /// Iteration index.
        iter: usize,
        /// clarabel's status.
        status: String,
    },
    /// No step length decreased the SQP's merit function enough.
    #[error("the SQP line search failed at iteration {iter}: no step decreases the merit {merit:e} (slope {slope:e})")]
    LineSearchFailed {
        /// Iteration index.
        iter: usize,
        /// The merit at the iterate.
        merit: f64,
        /// Its directional derivative along the QP step.
        slope: f64,
    },
    /// The SQP's solution has no feedback gains at a knot: `Quu` is not
    /// positive definite on the null space of the active constraints there.
    #[error("the constrained solution has no feedback gains at knot {knot}: Quu is not positive definite on the null space of the active constraints (iteration {iter})")]
    ActiveSetNotPositive {
        /// Iteration index.
        iter: usize,
        /// Knot index.
        knot: usize,
    },
    /// The line search kept failing until the regularisation reached its maximum.
    #[error("the line search failed at iteration {iter}: regularisation reached its maximum {preg:e}")]
    RegularizationExhausted {
        /// Iteration index.
        iter: usize,
        /// Regularisation reached.
        preg: f64,
    },
}

/// The existence conditions of the risk-sensitive solutions, one per
/// matrix that must be positive definite (σ > 0 risk-averse; each holds at
/// σ ≤ 0 when the cost Hessians are positive semi-definite, except the
/// closed loop's, which a risk-seeking σ can break through an indefinite
/// cost).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RiskCondition {
    /// `I − σL̃ᵀS'L̃ ≻ 0`: the expectation of the exact recursion (`exact`),
    /// or of a policy's evaluation.
    Expectation,
    /// `I − σC_fᵀΠ'C_f ≻ 0`: the perfect-information control Riccati
    /// (`whittle`).
    Control,
    /// `V_a⁻¹ − σLxx ≻ 0`: the risk-sensitive filter (`whittle`).
    Filter,
    /// `V⁻¹ − σΠ ≻ 0`: the coupling of filter and control (`whittle`).
    Coupling,
    /// `I − σℒᵀS'ℒ ≻ 0` in the closed loop of plant, estimator and policy:
    /// `E exp(σL)` of the policy is infinite (`whittle`).
    ClosedLoop,
}

impl std::fmt::Display for RiskCondition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            RiskCondition::Expectation => "I − σ·L̃ᵀS'L̃ is not positive definite",
            RiskCondition::Control => "the control Riccati's I − σ·C_fᵀΠ'C_f is not positive definite",
            RiskCondition::Filter => "the risk-sensitive filter's V_a⁻¹ − σ·Lxx is not positive definite",
            RiskCondition::Coupling => "the coupling V⁻¹ − σ·Π is not positive definite",
            RiskCondition::ClosedLoop => {
                "E exp(σL) of the policy's closed loop is infinite (Quu − σ·QuxVccQxu, or I − σ·ℒᵀS'ℒ of \
                 its evaluation, is not positive definite)"
            }
        })
    }
}

/// What a risk-sensitive solver adds to a solution ([`super::Solver::risk`]).
#[derive(Clone, Debug)]
pub struct RiskSummary {
    /// The risk sensitivity σ.
    pub sigma: f64,
    /// The recursion: `"exact"`, `"ral2021"` or `"whittle"`.
    pub recursion: &'static str,
    /// The risk-sensitive objective `(1/σ) log E exp(σL)` of the last
    /// backward pass (`None` for `ral2021`: its first-order recursion has no
    /// constant term).
    pub objective: Option<f64>,
    /// The estimation-error covariances `Σ₀ … Σ_T` of the last filter pass (`ndx × ndx`).
    pub covariances: Vec<Mat<f64>>,
    /// The Kalman gains `G_t` of the last filter pass (`ndx × ny`; `ndx × 0` without a measurement).
    pub filter_gains: Vec<Mat<f64>>,
    /// When the solve ended with [`SolveStatus::KeptLastGains`]: why, and
    /// where each knot's gains come from.
    pub kept_gains: Option<KeptGains>,
}

/// What a solve that kept its last arrays ([`SolveStatus::KeptLastGains`])
/// played: the error it would otherwise have returned, and per knot the
/// backward pass that last wrote the knot's gains `K_t`, `k_t`.
#[derive(Clone, Debug, PartialEq)]
pub struct KeptGains {
    /// The error the solve would have returned
    /// ([`SolverError::RegularizationExhausted`], or a backward pass that
    /// failed at a knot at every regularisation).
    pub cause: SolverError,
    /// Per knot `t < T`: the iteration and regularisation `μ` of the
    /// backward pass that last wrote the knot's gains, or `None` if none did
    /// (the gains are the warm start's, zero).
    pub written: Vec<Option<(usize, f64)>>,
    /// Per knot: whether that pass failed (it stopped at a lower knot, so
    /// the knot's gains were never used by a line search).
    pub from_failed_pass: Vec<bool>,
}

/// Consecutive knots `first ..= last` whose gains have the same origin
/// ([`KeptGains::runs`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeptRun {
    /// The first knot.
    pub first: usize,
    /// The last knot.
    pub last: usize,
    /// The iteration and `μ` of the pass that wrote them (`None`: none did).
    pub written: Option<(usize, f64)>,
    /// Whether that pass failed.
    pub from_failed_pass: bool,
}

impl KeptGains {
    /// The knots whose gains come from a failed pass or from no pass.
    pub fn failed_knots(&self) -> Vec<usize> {
        (0..self.written.len())
            .filter(|&t| self.from_failed_pass[t] || self.written[t].is_none())
            .collect()
    }

    /// The knots in runs of the same origin, in order.
    pub fn runs(&self) -> Vec<KeptRun> {
        let mut runs: Vec<KeptRun> = Vec::new();
        for (t, (&written, &failed)) in self.written.iter().zip(&self.from_failed_pass).enumerate() {
            match runs.last_mut() {
                Some(r) if r.written == written && r.from_failed_pass == failed => r.last = t,
                _ => runs.push(KeptRun {
                    first: t,
                    last: t,
                    written,
                    from_failed_pass: failed,
                }),
            }
        }
        runs
    }

    /// One sentence: why, and where the gains of each run of knots come from.
    pub fn summary(&self) -> String {
        let runs: Vec<String> = self
            .runs()
            .iter()
            .map(|r| {
                let (a, b, w, failed) = (r.first, r.last, r.written, r.from_failed_pass);
                let knots = if a == b {
                    format!("knot {a}")
                } else {
                    format!("knots {a}–{b}")
                };
                match w {
                    None => format!("{knots}: no pass (zero gains)"),
                    Some((iter, preg)) => format!(
                        "{knots}: {} pass of iteration {iter} at μ = {preg:e}",
                        if failed { "a failed" } else { "the" }
                    ),
                }
            })
            .collect();
        format!("kept the last gains ({}); {}", self.cause, runs.join("; "))
    }
}
