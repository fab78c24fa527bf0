//! The one solve loop of the DDP-family solvers: evaluation, a direction
//! (with regularisation increased until it succeeds), a line search over the
//! step lengths, the regularisation schedule, the iteration record and the
//! stopping test. A solver family plugs in through [`Direction`], which
//! carries the family's own data: the backward pass (Riccati sweep, box-QP
//! gains, the risk-sensitive recursions), the expected improvement, the
//! acceptance test, whether trial controls are clamped. The defaults are
//! Crocoddyl 3.x's rules for DDP and FDDP (Mastalli et al., ICRA 2020).

use super::callback::Callback;
use super::options::SolverOptions;
use super::report::{IterationRecord, PhaseTimes, RiskSummary, SolveReport, SolveStatus, SolverError};
use super::workspace::{BackwardFailure, Workspace};
use crate::action::{clamp_controls, has_control_limits};
use crate::linalg::{dot, gemv, Op};
use crate::problem::ShootingProblem;
use std::sync::Arc;
use std::time::Instant;

/// A guess `(xs, us)`.
pub(crate) type WarmStart<'a> = (&'a [Vec<f64>], &'a [Vec<f64>]);

/// How a direction failed: in a way more regularisation may cure, or fatally.
pub(crate) enum DirectionFailure {
    /// `Quu` not positive definite or a non-finite value function at a knot.
    Backward(BackwardFailure),
    /// Anything else (a risk breakdown, a singular innovation).
    Fatal(SolverError),
}

/// How the line search of one iteration ended.
pub(crate) struct LineSearch {
    /// Whether a trial was accepted.
    pub accepted: bool,
    /// The index in `alphas` of the last step length tried.
    pub last: usize,
    /// Whether any trial rollout was finite.
    pub any_finite: bool,
    /// The knot of the last non-finite trial rollout.
    pub last_nonfinite: Option<usize>,
}

/// What an iteration reports: the stopping criterion, the gradient and the
/// expected improvement of the step taken.
pub(crate) struct Measures {
    pub stop: f64,
    pub grad: f64,
    pub dv_exp: f64,
}

/// A solver family's part of the iteration. The engine owns the problem,
/// the workspace and the loop; a direction owns what its family adds.
pub(crate) trait Direction: Send {
    /// The solver's name, as Crocoddyl's class without `Solver`.
    fn name(&self) -> &'static str;

    /// Whether the iteration is FDDP's (gap-closing rollouts, its expected
    /// improvement and acceptance test) rather than DDP's.
    fn feasibility_driven(&self) -> bool;

    /// Whether trial controls are clamped to the knots' control bounds (Box-FDDP).
    fn clamps_controls(&self) -> bool {
        false
    }

    /// Checks the family's own settings before a solve.
    fn validate(&self) -> Result<(), SolverError> {
        Ok(())
    }

    /// Resets what the family counts over one solve.
    fn start(&mut self) {}

    /// Replaces the family's noise ([`super::Solver::set_noise`]); the
    /// families without one refuse.
    fn set_noise(
        &mut self,
        _problem: &ShootingProblem,
        _noise: crate::noise::Noise,
    ) -> Result<(), crate::noise::NoiseError> {
        Err(crate::noise::NoiseError::Unsupported {
            what: format!("the noise of {}", self.name()),
            why: "the solver has no noise (a risk-sensitive solver has)".into(),
        })
    }

    /// Work at a new iterate, after the knots' derivatives and the gaps
    /// (the risk-sensitive filter pass).
    fn prepare(&mut self, _problem: &ShootingProblem, _ws: &mut Workspace) -> Result<(), SolverError> {
        Ok(())
    }

    /// The backward pass at the current derivatives and regularisation
    /// `ws.preg`: writes the gains `K`, `k` and the value function into `ws`.
    fn backward(&mut self, problem: &ShootingProblem, ws: &mut Workspace) -> Result<(), DirectionFailure>;

    /// The expected improvement `ws.d = [d₀, d₁]` of the new direction.
    fn expected_improvement(&mut self, _problem: &ShootingProblem, ws: &mut Workspace) {
        expected_improvement(ws, self.feasibility_driven());
    }

    /// Whether the trial of step `alpha` (rolled out, `ws.dV = cost − cost_try`) is accepted.
    fn accepts(&mut self, problem: &ShootingProblem, ws: &mut Workspace, alpha: f64, o: &SolverOptions) -> bool {
        trial_expected_improvement(problem, ws, alpha, self.feasibility_driven());
        accepts(ws, o, self.feasibility_driven())
    }

    /// Takes the accepted trial as the iterate.
    fn take_trial(&mut self, ws: &mut Workspace, alpha: f64) {
        ws.was_feasible = ws.is_feasible;
        let feasible = !self.feasibility_driven() || ws.was_feasible || alpha == 1.0;
        ws.accept_trial(feasible);
        ws.cost = ws.cost_try;
    }

    /// The regularisation after the line search (Crocoddyl's schedule).
    fn regularize(&mut self, ws: &mut Workspace, o: &SolverOptions, search: &LineSearch) -> Result<(), SolverError> {
        if ws.steplength > o.th_stepdec {
            ws.decrease_regularization(o.reg_dec_factor, o.reg_min);
        }
        if ws.steplength <= o.th_stepinc {
            ws.increase_regularization(o.reg_inc_factor, o.reg_min, o.reg_max);
            if ws.preg >= o.reg_max {
                return Err(match (search.any_finite, search.last_nonfinite) {
                    (false, Some(node)) => SolverError::NonFiniteRollout { iter: ws.iter, node },
                    _ => SolverError::RegularizationExhausted {
                        iter: ws.iter,
                        preg: ws.preg,
                    },
                });
            }
        }
        Ok(())
    }

    /// When the regularisation reaches `reg_max` (a backward pass that fails
    /// at every regularisation, or the schedule's cap after the line
    /// search): `Err(error)` fails the solve, as every family does by
    /// default; `Ok(())` ends it with [`SolveStatus::KeptLastGains`], the
    /// last accepted iterate and the gains as the backward passes left them
    /// (`ral2021`'s `on_breakdown: keep_last_gains`).
    fn on_exhausted(&mut self, _ws: &Workspace, error: SolverError) -> Result<(), SolverError> {
        Err(error)
    }

    /// The iteration's stopping criterion, gradient and expected improvement:
    /// `|d₀ + ½d₁|`, `|d₀|`, `α(d₀ + ½αd₁)`.
    fn measures(&self, ws: &Workspace) -> Measures {
        Measures {
            stop: (ws.d[0] + 0.5 * ws.d[1]).abs(),
            grad: ws.d[0].abs(),
            dv_exp: ws.dV_exp,
        }
    }

    /// Whether the solve has converged after the iteration (`ws.stop` set).
    fn converged(&self, ws: &Workspace, o: &SolverOptions) -> bool {
        ws.was_feasible && ws.stop < o.th_stop
    }

    /// What the family adds to a solution (a risk-sensitive one: σ, the
    /// objective, the filter), for [`super::Solver::risk`].
    fn solution_extras(&self, _problem: &ShootingProblem) -> Option<RiskSummary> {
        None
    }
}

/// DDP's expected improvement, and FDDP's with the gaps:
/// `dg = Σ Quᵀk − Σ Vxᵀf̄`, `dq = −Σ kᵀQuu k + Σ f̄ᵀVxx f̄` (Mastalli et al. 2020, eq. 19).
pub(crate) fn expected_improvement(ws: &mut Workspace, feasibility_driven: bool) {
    ws.expected_improvement_ddp();
    if feasibility_driven {
        let [mut dg, mut dq] = ws.d;
        if !ws.is_feasible {
            for t in 0..ws.fs.len() {
                dg -= dot(&ws.Vx[t], &ws.fs[t]);
                gemv(&mut ws.tmp_dx, Op::Set, ws.Vxx[t].as_ref(), &ws.fs[t], 1.0);
                dq += dot(&ws.fs[t], &ws.tmp_dx);
            }
        }
        ws.dg = dg;
        ws.dq = dq;
        ws.d = [dg, dq];
    }
}

/// The expected improvement of the trial of step `alpha`,
/// `ws.dV_exp = α(d₀ + ½αd₁)`; for FDDP first
/// `dv = −Σ f̄ᵀVxx (x̂ ⊖ x)`, `d₀ = dg + dv`, `d₁ = dq − 2dv`.
pub(crate) fn trial_expected_improvement(
    problem: &ShootingProblem,
    ws: &mut Workspace,
    alpha: f64,
    feasibility_driven: bool,
) {
    if feasibility_driven {
        let mut dv = 0.0;
        if !ws.is_feasible {
            let horizon = problem.horizon();
            for t in 0..=horizon {
                let s = if t < horizon {
                    problem.node(t).state()
                } else {
                    problem.terminal().state()
                };
                s.diff(&ws.xs_try[t], &ws.xs[t], &mut ws.dx[t]);
                gemv(&mut ws.tmp_dx, Op::Set, ws.Vxx[t].as_ref(), &ws.dx[t], 1.0);
                dv -= dot(&ws.fs[t], &ws.tmp_dx);
            }
        }
        ws.d = [ws.dg + dv, ws.dq - 2.0 * dv];
    }
    ws.dV_exp = alpha * (ws.d[0] + 0.5 * alpha * ws.d[1]);
}

/// Crocoddyl's acceptance test of a trial against its expected improvement.
pub(crate) fn accepts(ws: &Workspace, o: &SolverOptions, feasibility_driven: bool) -> bool {
    if !feasibility_driven {
        ws.dV_exp >= 0.0 && (ws.d[0].abs() < o.th_grad || !ws.is_feasible || ws.dV > o.th_acceptstep * ws.dV_exp)
    } else if ws.dV_exp >= 0.0 {
        ws.d[0].abs() < o.th_grad || ws.dV > o.th_acceptstep * ws.dV_exp
    } else {
        !ws.is_feasible && ws.dV > o.th_acceptnegstep * ws.dV_exp
    }
}

/// The error of a backward pass that failed at the regularisation `preg`.
pub(crate) fn backward_error(f: BackwardFailure, iter: usize, preg: f64) -> SolverError {
    match f {
        BackwardFailure::NotPositiveDefinite(node) => SolverError::QuuNotPositiveDefinite { iter, node, preg },
        BackwardFailure::NonFinite(node) => SolverError::NonFiniteValueFunction { iter, node, preg },
    }
}

/// Why a forward pass was rejected.
pub(crate) struct NonFinite {
    pub node: usize,
}

/// The engine: a problem, its workspace, the settings, the callbacks and
/// the iteration history, driven by the direction `D` of one family.
pub(crate) struct Engine<D> {
    pub dir: D,
    pub problem: ShootingProblem,
    pub ws: Workspace,
    /// Shared with the running solve (which reads it while the engine is
    /// borrowed mutably): a clone per solve would allocate its `alphas`.
    pub options: Arc<SolverOptions>,
    pub callbacks: Vec<Box<dyn Callback>>,
    pub history: Vec<IterationRecord>,
    pub phases: PhaseTimes,
}

impl<D: Direction> Engine<D> {
    /// An engine for `problem` with the direction `dir`, its workspace
    /// `ws` (sized for `problem`) and the settings `options`.
    pub(crate) fn new(dir: D, problem: ShootingProblem, ws: Workspace, options: SolverOptions) -> Self {
        let history = Vec::with_capacity(options.max_iter);
        Self {
            dir,
            problem,
            ws,
            options: Arc::new(options),
            callbacks: Vec::new(),
            history,
            phases: PhaseTimes::default(),
        }
    }

    pub(crate) fn name(&self) -> &'static str {
        self.dir.name()
    }

    /// Solves from `(xs, us)`, or from zero states and controls (Crocoddyl's
    /// cold start) when `warm` is `None`.
    pub(crate) fn solve(&mut self, warm: Option<WarmStart<'_>>, is_feasible: bool) -> Result<SolveReport, SolverError> {
        let mut report = SolveReport::empty();
        self.solve_into(warm, is_feasible, &mut report)?;
        Ok(report)
    }

    /// [`Self::solve`], its report written into `report` (the storage of its
    /// history reused: a serial solve into a report that has held as many
    /// iterations allocates nothing).
    pub(crate) fn solve_into(
        &mut self,
        warm: Option<WarmStart<'_>>,
        is_feasible: bool,
        report: &mut SolveReport,
    ) -> Result<(), SolverError> {
        self.options.validate().map_err(SolverError::InvalidOptions)?;
        self.dir.validate()?;
        match warm {
            Some((xs, us)) => self.set_candidate(xs, us, is_feasible)?,
            None => {
                let s = self.problem.terminal().state();
                for x in self.ws.xs.iter_mut() {
                    s.zero_into(x);
                }
                for u in self.ws.us.iter_mut() {
                    u.fill(0.0);
                }
            }
        }
        self.ws.is_feasible = is_feasible;
        self.history.clear();
        self.history.reserve(self.options.max_iter);
        let name = self.dir.name();
        for cb in self.callbacks.iter_mut() {
            cb.on_start(name);
        }
        let result = if self.problem.parallel() && rayon::current_thread_index().is_none() {
            // Run the whole solve on a worker of the pool, so that the knots'
            // parallel evaluation never injects jobs from outside (which would
            // allocate); one injection per solve, at setup.
            rayon::scope(|_| self.iterate())
        } else {
            self.iterate()
        };
        let status = result?;
        self.report_into(status, report);
        for cb in self.callbacks.iter_mut() {
            cb.on_finish(report);
        }
        Ok(())
    }

    /// Sets the iterate (Crocoddyl's `setCandidate`), checking its dimensions.
    pub(crate) fn set_candidate(
        &mut self,
        xs: &[Vec<f64>],
        us: &[Vec<f64>],
        is_feasible: bool,
    ) -> Result<(), SolverError> {
        self.problem.check_trajectory(xs, us)?;
        for (a, b) in self.ws.xs.iter_mut().zip(xs) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.ws.us.iter_mut().zip(us) {
            a.copy_from_slice(b);
        }
        self.ws.is_feasible = is_feasible;
        Ok(())
    }

    /// `calc` and `calc_diff` of every knot at the iterate, and its gaps; returns the cost.
    pub(crate) fn calc_diff(&mut self) -> f64 {
        let ws = &mut self.ws;
        self.problem.calc(&ws.xs, &ws.us);
        ws.cost = self.problem.calc_diff(&ws.xs, &ws.us);
        ws.compute_gaps(&self.problem);
        ws.cost
    }

    /// The direction's preparation and one backward pass at the current
    /// derivatives and regularisation (Crocoddyl's `backwardPass`).
    pub(crate) fn backward_pass(&mut self) -> Result<(), SolverError> {
        let (iter, preg) = (self.ws.iter, self.ws.preg);
        self.dir.prepare(&self.problem, &mut self.ws)?;
        self.dir.backward(&self.problem, &mut self.ws).map_err(|f| match f {
            DirectionFailure::Backward(b) => backward_error(b, iter, preg),
            DirectionFailure::Fatal(e) => e,
        })
    }

    /// Runs the forward pass with step `alpha` and returns `dV = cost − cost_try`
    /// (NaN if the rollout is not finite); the trial is not accepted.
    pub(crate) fn try_step(&mut self, alpha: f64) -> f64 {
        match self.forward_pass(alpha) {
            Ok(()) => self.ws.cost - self.ws.cost_try,
            Err(_) => f64::NAN,
        }
    }

    /// The report of the solve that ended with `status`, into `out`.
    pub(crate) fn report_into(&self, status: SolveStatus, out: &mut SolveReport) {
        out.status = status;
        out.iter = self.ws.iter;
        out.cost = self.ws.cost;
        out.stop = self.ws.stop;
        out.preg = self.ws.preg;
        out.is_feasible = self.ws.is_feasible;
        out.history.clone_from(&self.history);
        out.phases = self.phases;
    }

    /// At iteration 0 the initial cost must be finite; then `calc_diff` of
    /// the iterate, its gaps and the direction's preparation.
    fn evaluate(&mut self) -> Result<(), SolverError> {
        let ws = &mut self.ws;
        if ws.iter == 0 {
            let cost = self.problem.calc(&ws.xs, &ws.us);
            if !cost.is_finite() {
                let node = (0..self.problem.horizon())
                    .find(|&t| !self.problem.node(t).data().cost.is_finite())
                    .or(Some(self.problem.horizon()));
                return Err(SolverError::NonFiniteInitialCost { cost, node });
            }
        }
        ws.cost = self.problem.calc_diff(&ws.xs, &ws.us);
        ws.compute_gaps(&self.problem);
        self.dir.prepare(&self.problem, ws)
    }

    fn iterate(&mut self) -> Result<SolveStatus, SolverError> {
        let o = Arc::clone(&self.options);
        let ws = &mut self.ws;
        ws.xs_try[0].copy_from_slice(self.problem.x0());
        ws.preg = o.reg_init.unwrap_or(o.reg_min);
        ws.was_feasible = false;
        self.dir.start();
        let mut recalc = true;
        self.ws.iter = 0;
        self.phases = PhaseTimes::default();
        let started = Instant::now();
        while self.ws.iter < o.max_iter {
            if recalc {
                let t0 = Instant::now();
                self.evaluate()?;
                self.phases.calc_diff += t0.elapsed();
                self.phases.calc_diff_count += 1;
            }
            // Direction, with regularisation increased until the backward pass succeeds.
            let t0 = Instant::now();
            loop {
                self.phases.backward_count += 1;
                match self.dir.backward(&self.problem, &mut self.ws) {
                    Ok(()) => break,
                    Err(DirectionFailure::Fatal(e)) => return Err(e),
                    Err(DirectionFailure::Backward(f)) => {
                        self.ws.increase_regularization(o.reg_inc_factor, o.reg_min, o.reg_max);
                        if self.ws.preg >= o.reg_max {
                            let error = backward_error(f, self.ws.iter, self.ws.preg);
                            self.phases.backward += t0.elapsed();
                            self.dir.on_exhausted(&self.ws, error)?;
                            return Ok(SolveStatus::KeptLastGains);
                        }
                    }
                }
            }
            self.dir.expected_improvement(&self.problem, &mut self.ws);
            self.phases.backward += t0.elapsed();
            recalc = false;
            let ffeas = self.ws.ffeas;
            let mut search = LineSearch {
                accepted: false,
                last: 0,
                any_finite: false,
                last_nonfinite: None,
            };
            for (i, &alpha) in o.alphas.iter().enumerate() {
                search.last = i;
                self.ws.steplength = alpha;
                let t0 = Instant::now();
                let rollout = self.forward_pass(alpha);
                self.phases.rollouts += t0.elapsed();
                self.phases.rollout_count += 1;
                if let Err(NonFinite { node }) = rollout {
                    search.last_nonfinite = Some(node);
                    continue;
                }
                search.any_finite = true;
                let ws = &mut self.ws;
                ws.dV = ws.cost - ws.cost_try;
                if self.dir.accepts(&self.problem, ws, alpha, &o) {
                    self.dir.take_trial(ws, alpha);
                    recalc = true;
                    search.accepted = true;
                    break;
                }
            }
            let exhausted = match self.dir.regularize(&mut self.ws, &o, &search) {
                Ok(()) => false,
                Err(error) => {
                    self.dir.on_exhausted(&self.ws, error)?;
                    true
                }
            };
            let m = self.dir.measures(&self.ws);
            let ws = &mut self.ws;
            ws.stop = m.stop;
            let record = IterationRecord {
                iter: ws.iter,
                cost: ws.cost,
                stop: ws.stop,
                grad: m.grad,
                preg: ws.preg,
                step: ws.steplength,
                ffeas,
                dv_exp: m.dv_exp,
                dv: ws.dV,
                accepted: search.accepted,
            };
            self.history.push(record);
            for cb in self.callbacks.iter_mut() {
                cb.on_iteration(&record);
            }
            if exhausted {
                return Ok(SolveStatus::KeptLastGains);
            }
            if self.dir.converged(&self.ws, &o) {
                return Ok(SolveStatus::Converged);
            }
            self.ws.iter += 1;
            if o.time_limit.is_some_and(|l| started.elapsed() >= l) && self.ws.iter < o.max_iter {
                return Ok(SolveStatus::TimeLimit);
            }
        }
        Ok(SolveStatus::MaxIterations)
    }

    /// The trial `û_t = u_t − αk_t − K_t(x̂_t ⊖ x_t)`, `x̂_{t+1} = f(x̂_t, û_t)`;
    /// FDDP with gaps instead starts each knot at `f(x̂_{t−1}, û_{t−1}) ⊕ (α − 1)f̄_t`;
    /// Box-FDDP clamps `û_t` to the knot's control bounds.
    pub(crate) fn forward_pass(&mut self, alpha: f64) -> Result<(), NonFinite> {
        let ws = &mut self.ws;
        let horizon = self.problem.horizon();
        let fddp = self.dir.feasibility_driven();
        let clamp = self.dir.clamps_controls();
        let shrink_gaps = fddp && !(ws.is_feasible || alpha == 1.0);
        ws.cost_try = 0.0;
        ws.tmp_x.copy_from_slice(self.problem.x0());
        for t in 0..=horizon {
            if fddp || t > 0 {
                let s = self.problem.terminal().state();
                if shrink_gaps {
                    for (a, f) in ws.tmp_dx.iter_mut().zip(&ws.fs[t]) {
                        *a = (alpha - 1.0) * f;
                    }
                    s.integrate(&ws.tmp_x, &ws.tmp_dx, &mut ws.xs_try[t]);
                } else {
                    ws.xs_try[t].copy_from_slice(&ws.tmp_x);
                }
            }
            if t == horizon {
                let n = self.problem.terminal_mut();
                n.calc_terminal(&ws.xs_try[t]);
                ws.cost_try += n.data().cost;
                if !ws.cost_try.is_finite() {
                    return Err(NonFinite { node: t });
                }
                break;
            }
            let n = self.problem.node_mut(t);
            n.state().diff(&ws.xs[t], &ws.xs_try[t], &mut ws.dx[t]);
            let ut = &mut ws.us_try[t];
            for ((a, b), c) in ut.iter_mut().zip(&ws.us[t]).zip(&ws.k[t]) {
                *a = b - alpha * c;
            }
            gemv(ut, Op::Add, ws.K[t].as_ref(), &ws.dx[t], -1.0);
            if clamp {
                if let Some((lb, ub)) = n.control_limits().filter(|(lb, ub)| has_control_limits(lb, ub)) {
                    clamp_controls(ut, lb, ub);
                }
            }
            n.calc(&ws.xs_try[t], &ws.us_try[t]);
            let d = n.data();
            ws.cost_try += d.cost;
            if !ws.cost_try.is_finite() || d.xnext.iter().any(|v| !v.is_finite()) {
                return Err(NonFinite { node: t });
            }
            ws.tmp_x.copy_from_slice(&d.xnext);
        }
        Ok(())
    }
}
