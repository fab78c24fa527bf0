//! A constrained solver: sequential quadratic programming over the
//! multiple-shooting problem, each subproblem one sparse QP/SOCP solved by
//! clarabel (interior point, exact second-order cones).
//!
//! Iteration `i` at the iterate `(x̄, ū)` (states on the manifold, steps in
//! its tangent spaces):
//! 1. evaluate every knot and its derivatives, and the gaps
//!    `f̄_{t+1} = f(x̄_t, ū_t) ⊖ x̄_{t+1}`, `f̄_0 = x₀ ⊖ x̄_0`;
//! 2. solve the QP of [`qp`]: the knots' Gauss–Newton cost models, the
//!    linearised dynamics as equalities, the linearised constraints
//!    ([`crate::pieces::constraint`]) as bounds and cones;
//! 3. stop if the KKT residual of the nonlinear problem is small:
//!    stationarity `‖∇ℓ + Jᵀz‖∞ ≤ th_stop · max(1, ‖∇ℓ‖∞)` (the QP's
//!    Lagrangian gradient at `δ = 0`, with its multipliers `z`, relative to
//!    the cost gradient: Crocoddyl-style weights reach 1e7) and feasibility
//!    `max(‖f̄‖∞, max violation) ≤ th_feas`;
//! 4. otherwise search along `δ` on the ℓ1 merit function
//!    `φ = J + μ (Σ‖f̄_t‖₁ + Σ violation)` with `μ ≥ merit_scale·‖z‖∞`
//!    (non-decreasing), accepting the first step length `α` of
//!    `alphas` with `φ(α) ≤ φ(0) + c₁ α (qᵀδ − μ h(0))` (Armijo).
//!
//! The trial point is `x̄_t ⊕ α δx_t`, `ū_t + α δu_t` (no rollout): gaps
//! close as the QP's linearisation predicts. The solution carries the
//! feedback gains of the final QP with its active constraints held as
//! equalities ([`gains`]), so that the simulator can play the policy back.
#![allow(non_snake_case)]

mod gains;
use gains::ActiveSetGains;
mod qp;

use clarabel::solver::DefaultSettings;

use super::callback::Callback;
use super::options::SolverOptions;
use super::report::{IterationRecord, SolveReport, SolveStatus, SolverError};
use super::Solver;
use crate::linalg::Mat;
use crate::problem::ShootingProblem;
use qp::{HorizonQp, QpFailure};

/// Settings of [`Sqp`] beyond the shared [`SolverOptions`] (of which it
/// reads `max_iter`, `th_stop` (stationarity) and `alphas`).
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// Feasibility tolerance of the stopping test: largest gap and largest
    /// constraint violation.
    pub th_feas: f64,
    /// Armijo constant `c₁` of the line search.
    pub armijo: f64,
    /// The merit weight `μ` is kept at least `merit_scale · ‖z‖∞`.
    pub merit_scale: f64,
    /// Smallest merit weight.
    pub merit_min: f64,
    /// A constraint counts as active in the feedback gains when it is
    /// within this relative distance of its bound at the solution.
    pub active_tol: f64,
    /// clarabel's tolerances and limits.
    pub qp: QpSettings,
}

/// The clarabel settings the SQP exposes (the others keep clarabel's defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct QpSettings {
    /// Absolute duality-gap tolerance (clarabel `tol_gap_abs`).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance (`tol_gap_rel`).
    pub tol_gap_rel: f64,
    /// Feasibility tolerance (`tol_feas`).
    pub tol_feas: f64,
    /// Interior-point iteration limit (`max_iter`).
    pub max_iter: u32,
    /// Print clarabel's own log.
    pub verbose: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            max_iter: 200,
            verbose: false,
        }
    }
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            th_feas: 1e-8,
            armijo: 1e-4,
            merit_scale: 1.1,
            merit_min: 1.0,
            active_tol: 1e-6,
            qp: QpSettings::default(),
        }
    }
}

impl SqpSettings {
    /// Checks every setting; the message names the bad one.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("th_feas", self.th_feas),
            ("armijo", self.armijo),
            ("merit_scale", self.merit_scale),
            ("active_tol", self.active_tol),
            ("qp.tol_gap_abs", self.qp.tol_gap_abs),
            ("qp.tol_gap_rel", self.qp.tol_gap_rel),
            ("qp.tol_feas", self.qp.tol_feas),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be positive and finite, got {v}"));
            }
        }
        if self.armijo >= 1.0 {
            return Err(format!("armijo must be below 1, got {}", self.armijo));
        }
        if !(self.merit_min.is_finite() && self.merit_min >= 0.0) {
            return Err(format!(
                "merit_min must be non-negative and finite, got {}",
                self.merit_min
            ));
        }
        if self.qp.max_iter == 0 {
            return Err("qp.max_iter must be at least 1".into());
        }
        Ok(())
    }

    fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: self.qp.verbose,
            tol_gap_abs: self.qp.tol_gap_abs,
            tol_gap_rel: self.qp.tol_gap_rel,
            tol_feas: self.qp.tol_feas,
            max_iter: self.qp.max_iter,
            // The pattern must survive data updates.
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_threads: 1,
            ..DefaultSettings::default()
        }
    }
}

/// The constrained SQP solver (see the module documentation).
pub struct Sqp {
    problem: ShootingProblem,
    options: SolverOptions,
    settings: SqpSettings,
    callbacks: Vec<Box<dyn Callback>>,
    qp: Option<HorizonQp>,
    xs: Vec<Vec<f64>>,
    us: Vec<Vec<f64>>,
    xs_try: Vec<Vec<f64>>,
    us_try: Vec<Vec<f64>>,
    fs: Vec<Vec<f64>>,
    step: Vec<f64>,
    /// The feedback gains and value function of the solution.
    gains: ActiveSetGains,
    is_feasible: bool,
    merit_weight: f64,
    /// The KKT parts of the last iteration: (stationarity, gaps, violation).
    kkt: (f64, f64, f64),
    qp_iterations: Vec<u32>,
}

impl Sqp {
    /// The shared options with the SQP's defaults: `th_stop = 1e-6` on the
    /// stationarity (Crocoddyl's other defaults; `max_iter = 100`).
    pub fn default_options() -> SolverOptions {
        SolverOptions {
            th_stop: 1e-6,
            ..SolverOptions::default()
        }
    }

    /// A solver for `problem` with the default settings ([`Sqp::default_options`], [`SqpSettings::default`]).
    pub fn new(problem: ShootingProblem) -> Self {
        let (xs, us) = problem.zero_trajectory();
        let t = problem.horizon();
        let ndx = problem.ndx();
        Self {
            options: Self::default_options(),
            settings: SqpSettings::default(),
            callbacks: Vec::new(),
            qp: None,
            xs_try: xs.clone(),
            us_try: us.clone(),
            fs: vec![vec![0.0; ndx]; t + 1],
            step: vec![0.0; ndx],
            gains: ActiveSetGains::new(&problem),
            xs,
            us,
            is_feasible: false,
            merit_weight: 0.0,
            kkt: (f64::NAN, f64::NAN, f64::NAN),
            qp_iterations: Vec::new(),
            problem,
        }
    }

    /// A solver with the given settings.
    pub fn with_settings(problem: ShootingProblem, options: SolverOptions, settings: SqpSettings) -> Self {
        let mut s = Self::new(problem);
        s.options = options;
        s.settings = settings;
        s
    }

    /// The SQP-specific settings.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// The SQP-specific settings, mutably.
    pub fn settings_mut(&mut self) -> &mut SqpSettings {
        &mut self.settings
    }

    /// The KKT residual parts at the last iteration: stationarity, largest
    /// gap, largest constraint violation.
    pub fn kkt(&self) -> (f64, f64, f64) {
        self.kkt
    }

    /// clarabel's interior-point iterations, one entry per QP solved.
    pub fn qp_iterations(&self) -> &[u32] {
        &self.qp_iterations
    }

    /// The largest constraint violation of every knot at the current iterate
    /// (after a solve: at the solution), in knot order (the terminal knot last).
    pub fn constraint_violations(&mut self) -> Vec<f64> {
        self.problem.constraint_violations(&self.xs, &self.us)
    }

    /// Consumes the solver and returns its problem.
    pub fn into_problem(self) -> ShootingProblem {
        self.problem
    }

    /// Gaps of the problem's last `calc` at `(xs, us)` into `fs`; returns
    /// `(Σ‖f̄‖₁ + Σ violation, ‖f̄‖∞, largest violation)`.
    fn infeasibility(problem: &ShootingProblem, xs: &[Vec<f64>], fs: &mut [Vec<f64>]) -> (f64, f64, f64) {
        let t_max = problem.horizon();
        let s = problem.terminal().state();
        s.diff(&xs[0], problem.x0(), &mut fs[0]);
        for t in 0..t_max {
            problem
                .node(t)
                .state()
                .diff(&xs[t + 1], &problem.node(t).data().xnext, &mut fs[t + 1]);
        }
        let mut l1 = 0.0;
        let mut linf: f64 = 0.0;
        for f in fs.iter() {
            for v in f {
                l1 += v.abs();
                linf = linf.max(v.abs());
            }
        }
        let mut viol = 0.0;
        let mut vmax: f64 = 0.0;
        for t in 0..=t_max {
            let n = if t < t_max { problem.node(t) } else { problem.terminal() };
            if let Some(l) = n.constraints() {
                let g = &n.data().g;
                viol += l.violation(g);
                vmax = vmax.max(l.max_violation(g));
            }
        }
        // NaN anywhere makes the merit NaN (rejected by the line search).
        (l1 + viol, linf, vmax)
    }

    fn first_non_finite_knot(&self) -> Option<usize> {
        let t_max = self.problem.horizon();
        (0..t_max)
            .find(|&t| !self.problem.node(t).data().cost.is_finite())
            .or_else(|| (!self.problem.terminal().data().cost.is_finite()).then_some(t_max))
    }

    fn iterate(&mut self) -> Result<SolveReport, SolverError> {
        let mut history = Vec::with_capacity(self.options.max_iter);
        self.qp_iterations.clear();
        self.merit_weight = self.settings.merit_min;
        let mut cost = self.problem.calc(&self.xs, &self.us);
        if !cost.is_finite() {
            return Err(SolverError::NonFiniteInitialCost {
                cost,
                node: self.first_non_finite_knot(),
            });
        }
        let mut status = SolveStatus::MaxIterations;
        let mut iter = self.options.max_iter;
        let mut last_stop = f64::NAN;
        for i in 0..self.options.max_iter {
            self.problem.calc_diff(&self.xs, &self.us);
            let (h0, gap_max, viol_max) = Self::infeasibility(&self.problem, &self.xs, &mut self.fs);
            let qp = self
                .qp
                .get_or_insert_with(|| HorizonQp::new(&self.problem, self.settings.clarabel()));
            qp.fill(&self.problem, &self.fs);
            match qp.solve() {
                Ok(()) => {}
                Err(QpFailure::Infeasible(knots)) => return Err(SolverError::QpInfeasible { iter: i, knots }),
                Err(QpFailure::Status(status)) => return Err(SolverError::QpFailed { iter: i, status }),
            }
            self.qp_iterations.push(qp.iterations);
            let stationarity = qp.relative_stationarity();
            self.kkt = (stationarity, gap_max, viol_max);
            let feas = gap_max.max(viol_max);
            last_stop = stationarity;
            self.is_feasible = gap_max <= self.settings.th_feas;
            if stationarity <= self.options.th_stop && feas <= self.settings.th_feas {
                let record = IterationRecord {
                    iter: i,
                    cost,
                    stop: stationarity,
                    grad: stationarity,
                    preg: 0.0,
                    step: 0.0,
                    ffeas: feas,
                    dv_exp: 0.0,
                    dv: 0.0,
                    accepted: false,
                };
                history.push(record);
                for cb in self.callbacks.iter_mut() {
                    cb.on_iteration(&record);
                }
                status = SolveStatus::Converged;
                iter = i;
                break;
            }
            // Merit weight and directional derivative.
            let zmax = crate::linalg::norm_inf(&qp.z);
            self.merit_weight = self.merit_weight.max(self.settings.merit_scale * zmax);
            let mu = self.merit_weight;
            let phi0 = cost + mu * h0;
            let slope = qp.cost_slope() - mu * h0;
            let mut accepted = None;
            let mut last = (f64::NAN, f64::NAN, 0.0);
            for &alpha in &self.options.alphas {
                let ndx = self.problem.ndx();
                for t in 0..=self.problem.horizon() {
                    let o = qp.ox[t];
                    for (a, &d) in self.step.iter_mut().zip(&qp.x[o..o + ndx]) {
                        *a = alpha * d;
                    }
                    let s = self.problem.terminal().state();
                    s.integrate(&self.xs[t], &self.step, &mut self.xs_try[t]);
                    if t < self.problem.horizon() {
                        for (j, u) in self.us_try[t].iter_mut().enumerate() {
                            *u = self.us[t][j] + alpha * qp.x[o + ndx + j];
                        }
                    }
                }
                let c = self.problem.calc(&self.xs_try, &self.us_try);
                let (h, _, _) = Self::infeasibility(&self.problem, &self.xs_try, &mut self.fs);
                let phi = c + mu * h;
                last = (phi - phi0, alpha * slope, alpha);
                if phi.is_finite() && phi <= phi0 + self.settings.armijo * alpha * slope {
                    accepted = Some((alpha, c));
                    break;
                }
            }
            let record = IterationRecord {
                iter: i,
                cost: accepted.map_or(cost, |(_, c)| c),
                stop: stationarity,
                grad: stationarity,
                preg: 0.0,
                step: last.2,
                ffeas: feas,
                dv_exp: -last.1,
                dv: -last.0,
                accepted: accepted.is_some(),
            };
            history.push(record);
            for cb in self.callbacks.iter_mut() {
                cb.on_iteration(&record);
            }
            match accepted {
                Some((_, c)) => {
                    std::mem::swap(&mut self.xs, &mut self.xs_try);
                    std::mem::swap(&mut self.us, &mut self.us_try);
                    cost = c;
                }
                None => {
                    // Restore the knots' evaluation at the iterate.
                    self.problem.calc(&self.xs, &self.us);
                    return Err(SolverError::LineSearchFailed {
                        iter: i,
                        merit: phi0,
                        slope,
                    });
                }
            }
        }
        if status == SolveStatus::MaxIterations {
            // Derivatives, gaps and QP at the final iterate, for the gains.
            self.problem.calc(&self.xs, &self.us);
            self.problem.calc_diff(&self.xs, &self.us);
            let (_, gap_max, viol_max) = Self::infeasibility(&self.problem, &self.xs, &mut self.fs);
            let qp = self
                .qp
                .get_or_insert_with(|| HorizonQp::new(&self.problem, self.settings.clarabel()));
            qp.fill(&self.problem, &self.fs);
            if qp.solve().is_ok() {
                last_stop = qp.relative_stationarity();
            }
            self.kkt = (last_stop, gap_max, viol_max);
            self.is_feasible = gap_max <= self.settings.th_feas;
        }
        let qp = self
            .qp
            .get_or_insert_with(|| HorizonQp::new(&self.problem, self.settings.clarabel()));
        self.gains
            .compute(&self.problem, qp, &self.fs, self.settings.active_tol)
            .map_err(|e| SolverError::ActiveSetNotPositive { iter, knot: e.knot })?;
        Ok(SolveReport {
            status,
            iter,
            cost,
            stop: last_stop,
            preg: 0.0,
            is_feasible: self.is_feasible,
            history,
            phases: Default::default(),
        })
    }

    fn run(&mut self) -> Result<SolveReport, SolverError> {
        self.options.validate().map_err(SolverError::InvalidOptions)?;
        self.settings.validate().map_err(SolverError::InvalidOptions)?;
        for cb in self.callbacks.iter_mut() {
            cb.on_start("SQP");
        }
        let report = self.iterate()?;
        for cb in self.callbacks.iter_mut() {
            cb.on_finish(&report);
        }
        Ok(report)
    }
}

impl Solver for Sqp {
    fn name(&self) -> &'static str {
        "SQP"
    }
    fn solve(&mut self) -> Result<SolveReport, SolverError> {
        let s = self.problem.terminal().state();
        for x in self.xs.iter_mut() {
            s.zero_into(x);
        }
        for u in self.us.iter_mut() {
            u.fill(0.0);
        }
        self.run()
    }
    fn solve_from(&mut self, xs: &[Vec<f64>], us: &[Vec<f64>], _is_feasible: bool) -> Result<SolveReport, SolverError> {
        self.problem.check_trajectory(xs, us)?;
        for (a, b) in self.xs.iter_mut().zip(xs) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.us.iter_mut().zip(us) {
            a.copy_from_slice(b);
        }
        self.run()
    }
    fn problem(&self) -> &ShootingProblem {
        &self.problem
    }
    fn problem_mut(&mut self) -> &mut ShootingProblem {
        &mut self.problem
    }
    fn options(&self) -> &SolverOptions {
        &self.options
    }
    fn options_mut(&mut self) -> &mut SolverOptions {
        &mut self.options
    }
    fn add_callback(&mut self, cb: Box<dyn Callback>) {
        self.callbacks.push(cb);
    }
    fn clear_callbacks(&mut self) {
        self.callbacks.clear();
    }
    fn xs(&self) -> &[Vec<f64>] {
        &self.xs
    }
    fn us(&self) -> &[Vec<f64>] {
        &self.us
    }
    fn K(&self) -> &[Mat<f64>] {
        &self.gains.K
    }
    fn k(&self) -> &[Vec<f64>] {
        &self.gains.k
    }
    fn Vx(&self) -> &[Vec<f64>] {
        &self.gains.Vx
    }
    fn Vxx(&self) -> &[Mat<f64>] {
        &self.gains.Vxx
    }
    fn fs(&self) -> &[Vec<f64>] {
        &self.fs
    }
    fn is_feasible(&self) -> bool {
        self.is_feasible
    }
}
