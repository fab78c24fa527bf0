//! The DDP-family iteration shared by DDP, FDDP and Box-FDDP: one Riccati
//! sweep, one line search, one regularisation schedule; the variants differ
//! only in the gains (Box-FDDP: a box QP at knots with control bounds), the
//! forward pass, the expected improvement and the acceptance test.

use super::callback::Callback;
use super::options::SolverOptions;
use super::report::{IterationRecord, SolveReport, SolveStatus, SolverError};
use super::risk::{Ral2021Part, RiskFailure, RiskPart};
use super::workspace::{BackwardFailure, Workspace};
use crate::action::{clamp_controls, has_control_limits};
use crate::linalg::{dot, gemv, Op};
use crate::problem::ShootingProblem;

/// A guess `(xs, us)`.
pub(crate) type WarmStart<'a> = (&'a [Vec<f64>], &'a [Vec<f64>]);

/// Which member of the family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Variant {
    /// Classical DDP: every trial is a full nonlinear rollout from `x0`.
    Ddp,
    /// Feasibility-driven DDP (Mastalli et al., ICRA 2020): gaps shrink by `(1 − α)`.
    Fddp,
    /// FDDP with control bounds (Mastalli et al., 2022): box-QP gains at a
    /// feasible iterate, trial controls clamped to the bounds.
    BoxFddp,
    /// FDDP's iteration on the risk-sensitive backward pass ([`super::risk`]).
    RiskSensitive,
    /// The original RA-L 2021 code's first-order recursion and its own
    /// single-shooting loop ([`super::risk::RiskSensitiveRal2021`]).
    Ral2021,
}

impl Variant {
    /// The solver's name, as Crocoddyl's class without `Solver`.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Variant::Ddp => "DDP",
            Variant::Fddp => "FDDP",
            Variant::BoxFddp => "BoxFDDP",
            Variant::RiskSensitive => "RiskSensitive",
            Variant::Ral2021 => "RiskSensitiveRal2021",
        }
    }

    /// Whether the iteration is FDDP's (gap-closing rollout, its expected
    /// improvement and acceptance test).
    fn feasibility_driven(self) -> bool {
        matches!(self, Variant::Fddp | Variant::BoxFddp | Variant::RiskSensitive)
    }
}

/// Why a forward pass was rejected.
pub(crate) struct NonFinite {
    pub node: usize,
}

pub(crate) struct Engine {
    pub variant: Variant,
    pub problem: ShootingProblem,
    pub ws: Workspace,
    pub options: SolverOptions,
    pub callbacks: Vec<Box<dyn Callback>>,
    pub history: Vec<IterationRecord>,
    /// The risk-sensitive variant's noise, filter and backward pass.
    pub risk: Option<Box<RiskPart>>,
    /// The `ral2021` variant's filter and recursion.
    pub ral: Option<Box<Ral2021Part>>,
}

impl Engine {
    pub(crate) fn new(variant: Variant, problem: ShootingProblem) -> Self {
        let mut ws = Workspace::new(&problem);
        let options = match variant {
            Variant::BoxFddp => {
                ws.enable_box(&problem);
                SolverOptions::box_fddp()
            }
            _ => SolverOptions::default(),
        };
        let history = Vec::with_capacity(options.max_iter);
        Self {
            variant,
            problem,
            ws,
            options,
            callbacks: Vec::new(),
            history,
            risk: None,
            ral: None,
        }
    }

    pub(crate) fn name(&self) -> &'static str {
        self.variant.name()
    }

    /// Solves from `(xs, us)`, or from zero states and controls (Crocoddyl's
    /// cold start) when `warm` is `None`.
    pub(crate) fn solve(&mut self, warm: Option<WarmStart<'_>>, is_feasible: bool) -> Result<SolveReport, SolverError> {
        self.options.validate().map_err(SolverError::InvalidOptions)?;
        if let Some(b) = &self.ws.boxed {
            b.qp.options().validate().map_err(SolverError::InvalidOptions)?;
        }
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
        for cb in self.callbacks.iter_mut() {
            cb.on_start(self.variant.name());
        }
        let result = if self.problem.parallel() && rayon::current_thread_index().is_none() {
            // Run the whole solve on a worker of the pool, so that the knots'
            // parallel evaluation never injects jobs from outside (which would
            // allocate); one injection per solve, at setup.
            rayon::scope(|_| self.iterate())
        } else {
            self.iterate()
        };
        let report = result?;
        for cb in self.callbacks.iter_mut() {
            cb.on_finish(&report);
        }
        Ok(report)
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

    /// One Riccati sweep at the current derivatives and regularisation.
    pub(crate) fn backward_pass(&mut self) -> Result<(), SolverError> {
        let (iter, preg) = (self.ws.iter, self.ws.preg);
        self.ws.backward_pass(&self.problem).map_err(|f| match f {
            BackwardFailure::NotPositiveDefinite(node) => SolverError::QuuNotPositiveDefinite { iter, node, preg },
            BackwardFailure::NonFinite(node) => SolverError::NonFiniteValueFunction { iter, node, preg },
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

    pub(crate) fn report(&self, status: SolveStatus) -> SolveReport {
        SolveReport {
            status,
            iter: self.ws.iter,
            cost: self.ws.cost,
            stop: self.ws.stop,
            preg: self.ws.preg,
            is_feasible: self.ws.is_feasible,
            history: self.history.clone(),
        }
    }

    fn iterate(&mut self) -> Result<SolveReport, SolverError> {
        if self.variant == Variant::Ral2021 {
            return self.iterate_ral2021();
        }
        let o = self.options.clone();
        let ws = &mut self.ws;
        ws.xs_try[0].copy_from_slice(self.problem.x0());
        ws.preg = o.reg_init.unwrap_or(o.reg_min);
        ws.was_feasible = false;
        let mut recalc = true;
        ws.iter = 0;
        while self.ws.iter < o.max_iter {
            // Direction, with regularisation increased until the sweep succeeds.
            loop {
                match self.compute_direction(recalc) {
                    Ok(()) => break,
                    Err(DirectionError::Fatal(e)) => return Err(e),
                    Err(DirectionError::Backward(f)) => {
                        recalc = false;
                        self.ws.increase_regularization(o.reg_inc_factor, o.reg_min, o.reg_max);
                        if self.ws.preg >= o.reg_max {
                            let (iter, preg) = (self.ws.iter, self.ws.preg);
                            return Err(match f {
                                BackwardFailure::NotPositiveDefinite(node) => {
                                    SolverError::QuuNotPositiveDefinite { iter, node, preg }
                                }
                                BackwardFailure::NonFinite(node) => {
                                    SolverError::NonFiniteValueFunction { iter, node, preg }
                                }
                            });
                        }
                    }
                }
            }
            self.update_expected_improvement();
            recalc = false;
            let ffeas = self.ws.ffeas;
            let mut accepted = false;
            let mut last_nonfinite: Option<usize> = None;
            let mut any_finite = false;
            for &alpha in &o.alphas {
                self.ws.steplength = alpha;
                if let Err(NonFinite { node }) = self.forward_pass(alpha) {
                    last_nonfinite = Some(node);
                    continue;
                }
                any_finite = true;
                let ws = &mut self.ws;
                ws.dV = ws.cost - ws.cost_try;
                if self.variant.feasibility_driven() {
                    self.trial_expected_improvement();
                }
                let ws = &mut self.ws;
                ws.dV_exp = alpha * (ws.d[0] + 0.5 * alpha * ws.d[1]);
                if let Some(r) = &self.risk {
                    // The merit: the deterministic cost plus the risk part
                    // of the objective, as the local model predicts it.
                    ws.dV += r.risk_improvement(ws, alpha);
                }
                if self.accepts(&o) {
                    let ws = &mut self.ws;
                    ws.was_feasible = ws.is_feasible;
                    let feasible = match self.variant {
                        Variant::Ddp | Variant::Ral2021 => true,
                        Variant::Fddp | Variant::BoxFddp | Variant::RiskSensitive => ws.was_feasible || alpha == 1.0,
                    };
                    ws.accept_trial(feasible);
                    ws.cost = ws.cost_try;
                    recalc = true;
                    accepted = true;
                    break;
                }
            }
            let ws = &mut self.ws;
            if ws.steplength > o.th_stepdec {
                ws.decrease_regularization(o.reg_dec_factor, o.reg_min);
            }
            if ws.steplength <= o.th_stepinc {
                ws.increase_regularization(o.reg_inc_factor, o.reg_min, o.reg_max);
                if ws.preg >= o.reg_max {
                    return Err(match (any_finite, last_nonfinite) {
                        (false, Some(node)) => SolverError::NonFiniteRollout { iter: ws.iter, node },
                        _ => SolverError::RegularizationExhausted {
                            iter: ws.iter,
                            preg: ws.preg,
                        },
                    });
                }
            }
            ws.stop = (ws.d[0] + 0.5 * ws.d[1]).abs();
            let record = IterationRecord {
                iter: ws.iter,
                cost: ws.cost,
                stop: ws.stop,
                grad: ws.d[0].abs(),
                preg: ws.preg,
                step: ws.steplength,
                ffeas,
                dv_exp: ws.dV_exp,
                dv: ws.dV,
                accepted,
            };
            self.history.push(record);
            for cb in self.callbacks.iter_mut() {
                cb.on_iteration(&record);
            }
            let ws = &mut self.ws;
            if ws.was_feasible && ws.stop < o.th_stop {
                return Ok(self.report(SolveStatus::Converged));
            }
            ws.iter += 1;
        }
        Ok(self.report(SolveStatus::MaxIterations))
    }

    fn compute_direction(&mut self, recalc: bool) -> Result<(), DirectionError> {
        if recalc {
            let ws = &mut self.ws;
            if ws.iter == 0 {
                let cost = self.problem.calc(&ws.xs, &ws.us);
                if !cost.is_finite() {
                    let node = (0..self.problem.horizon())
                        .find(|&t| !self.problem.node(t).data().cost.is_finite())
                        .or(Some(self.problem.horizon()));
                    return Err(DirectionError::Fatal(SolverError::NonFiniteInitialCost { cost, node }));
                }
            }
            ws.cost = self.problem.calc_diff(&ws.xs, &ws.us);
            ws.compute_gaps(&self.problem);
            if let Some(r) = self.risk.as_mut() {
                r.filter(&self.problem, ws.iter).map_err(DirectionError::Fatal)?;
            }
        }
        match self.risk.as_mut() {
            None => self.ws.backward_pass(&self.problem).map_err(DirectionError::Backward),
            Some(r) => r.sweep(&self.problem, &mut self.ws).map_err(|f| match f {
                RiskFailure::Fatal(e) => DirectionError::Fatal(e),
                RiskFailure::Backward(b) => DirectionError::Backward(b),
            }),
        }
    }

    fn update_expected_improvement(&mut self) {
        let ws = &mut self.ws;
        match self.variant {
            Variant::Ddp | Variant::Ral2021 => ws.expected_improvement_ddp(),
            Variant::Fddp | Variant::BoxFddp | Variant::RiskSensitive => {
                // dg = Σ Quᵀk − Σ Vxᵀf̄, dq = −Σ kᵀQuu k + Σ f̄ᵀVxx f̄ (Mastalli et al. 2020, eq. 19).
                ws.expected_improvement_ddp();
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
    }

    /// FDDP: `dv = −Σ f̄ᵀVxx (x ⊖ x̂)`, `d₀ = dg + dv`, `d₁ = dq − 2dv`.
    fn trial_expected_improvement(&mut self) {
        let ws = &mut self.ws;
        let mut dv = 0.0;
        if !ws.is_feasible {
            let horizon = self.problem.horizon();
            for t in 0..=horizon {
                let s = if t < horizon {
                    self.problem.node(t).state()
                } else {
                    self.problem.terminal().state()
                };
                s.diff(&ws.xs_try[t], &ws.xs[t], &mut ws.dx[t]);
                gemv(&mut ws.tmp_dx, Op::Set, ws.Vxx[t].as_ref(), &ws.dx[t], 1.0);
                dv -= dot(&ws.fs[t], &ws.tmp_dx);
            }
        }
        ws.d = [ws.dg + dv, ws.dq - 2.0 * dv];
    }

    fn accepts(&self, o: &SolverOptions) -> bool {
        let ws = &self.ws;
        match self.variant {
            Variant::Ddp | Variant::Ral2021 => {
                ws.dV_exp >= 0.0
                    && (ws.d[0].abs() < o.th_grad || !ws.is_feasible || ws.dV > o.th_acceptstep * ws.dV_exp)
            }
            Variant::Fddp | Variant::BoxFddp | Variant::RiskSensitive => {
                if ws.dV_exp >= 0.0 {
                    ws.d[0].abs() < o.th_grad || ws.dV > o.th_acceptstep * ws.dV_exp
                } else {
                    !ws.is_feasible && ws.dV > o.th_acceptnegstep * ws.dV_exp
                }
            }
        }
    }

    /// The trial `û_t = u_t − αk_t − K_t(x̂_t ⊖ x_t)`, `x̂_{t+1} = f(x̂_t, û_t)`;
    /// FDDP with gaps instead starts each knot at `f(x̂_{t−1}, û_{t−1}) ⊕ (α − 1)f̄_t`;
    /// Box-FDDP clamps `û_t` to the knot's control bounds.
    pub(crate) fn forward_pass(&mut self, alpha: f64) -> Result<(), NonFinite> {
        let ws = &mut self.ws;
        let horizon = self.problem.horizon();
        let fddp = self.variant.feasibility_driven();
        let clamp = self.variant == Variant::BoxFddp;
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

enum DirectionError {
    Backward(BackwardFailure),
    Fatal(SolverError),
}
