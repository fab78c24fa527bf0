//! Model-predictive control over a plan: a receding horizon of `N` knots
//! taken from a longer problem (the plan, `T` knots), re-solved at every
//! tick from the measured state and warm-started from the previous tick's
//! solution shifted by one knot.
//!
//! At tick `t` the window's running knots are the plan's knots `t … t+N−1`
//! and its terminal knot is the plan's knot `t+N` evaluated as a terminal
//! knot (`calc_terminal`: its cost without control), or the plan's terminal
//! knot once `t+N ≥ T`. Past the plan's end the window holds: its running
//! knots beyond `T − 1` are copies of the plan's last running knot (the same
//! model, data of their own). Every knot's data is made once, at setup: a
//! shift moves knots between the window and the pool in place.
//!
//! The warm start of tick `t > 0` is the previous solution shifted,
//! `x̄_i ← x̄_{i+1}`, `ū_i ← ū_{i+1}`, its last state and control held, and
//! its first state replaced by the measured one (an infeasible start, which
//! FDDP's gaps absorb). A tick runs at most `max_iter` iterations, and
//! stops after the first iteration that ends past its time budget if it
//! has one.
//!
//! The solver works on a fixed layout of controls, so every knot of the plan
//! must have the same `nu` (a plan with impulse knots, `nu = 0`, is refused
//! with the knot named).
//!
//! With a risk-sensitive solver ([`SolverChoice::RiskSensitive`]) the
//! noise is the plan's, one entry per plan knot: window `t` gets the noise
//! of knots `t … t+N−1` ([`Noise::window`], held past the end), set at each
//! new tick with [`Solver::set_noise`], which rebuilds the solver's
//! estimator and sweep (it allocates).
//!
//! After setup an FDDP, DDP or Box-FDDP tick allocates nothing when the
//! knots are evaluated on the calling thread (`set_parallel(false)`,
//! tests/allocations.rs); with the thread pool, a solve hands its work to
//! the pool once, which allocates.

mod closed_loop;
pub use closed_loop::{ClosedLoop, LoopSettings, TickFailure, TickGap};

use std::time::Instant;

use crate::linalg::Mat;
use crate::noise::Noise;
use crate::problem::{Knots, Node, ProblemError, ShootingProblem};
use crate::solver::{SolveReport, SolveStatus, Solver, SolverChoice, SolverError, SolverOptions};

/// The settings of a receding horizon.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcSettings {
    /// The number of running knots `N` of the window (≤ the plan's `T`).
    pub horizon: usize,
    /// Iterations per tick (≥ 1).
    pub max_iter: usize,
    /// A wall-time budget per tick (`None`: none): the solve ends after the
    /// first iteration that ends past it ([`SolverOptions::time_limit`]).
    pub time_budget: Option<std::time::Duration>,
}

/// Why a receding horizon could not be set up, or a tick failed.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum MpcError {
    /// A setting is out of range.
    #[error("MPC settings: {0}")]
    Settings(String),
    /// The plan's knots do not all have the same control dimension.
    #[error(
        "knot {knot} of the plan ({name}) has nu = {nu}, knot 0 has {expected}: MPC needs the same nu at every knot \
         (a plan without impulse knots)"
    )]
    ControlSize {
        knot: usize,
        name: String,
        nu: usize,
        expected: usize,
    },
    /// The plan's guess, or a measured state, does not fit the problem.
    #[error("{0}")]
    Problem(#[from] ProblemError),
    /// The solver refused the window (its options, its noise).
    #[error("the solver refused the receding horizon: {0}")]
    Solver(String),
    /// A tick's solve failed; [`Mpc::policy`] is still the last good
    /// policy, shifted to the current tick.
    #[error("tick {tick}: {error} (the previous policy is kept)")]
    Tick { tick: usize, error: SolverError },
    /// Every knot of the plan has been played.
    #[error("tick {tick}: the plan has only {plan} knots")]
    PastTheEnd { tick: usize, plan: usize },
    /// A tick before the current one.
    #[error("tick {tick}: the window is at tick {current} already (a receding horizon does not go back)")]
    Backwards { tick: usize, current: usize },
}

/// What a tick did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// The tick (the plan's knot the window starts at).
    pub tick: usize,
    /// Iterations run.
    pub iterations: usize,
    /// The window's cost at the end.
    pub cost: f64,
    /// The stopping criterion at the end.
    pub stop: f64,
    /// Whether the stopping test was met within the budget.
    pub converged: bool,
    /// Whether the time budget ended the solve.
    pub timed_out: bool,
    /// The solve's wall time (s).
    pub seconds: f64,
}

/// The policy of the current window: `u = ū_i − K_i (x ⊖ x̄_i)` over its
/// knots, index 0 the coming one.
#[derive(Clone, Copy, Debug)]
pub struct WindowPolicy<'a> {
    /// `x̄_0 … x̄_N`.
    pub xs: &'a [Vec<f64>],
    /// `ū_0 … ū_{N−1}`.
    pub us: &'a [Vec<f64>],
    /// `K_0 … K_{N−1}`.
    pub gains: &'a [Mat<f64>],
}

/// A receding-horizon controller over a plan (see the module documentation).
pub struct Mpc {
    solver: Box<dyn Solver>,
    /// A risk-sensitive plan's noise (one per plan knot), and the tick
    /// whose window's slice the solver holds.
    plan_noise: Option<Noise>,
    noise_at: usize,
    /// The plan's running knots not in the window, by knot (then the held
    /// copies of the last one, `T … T+N−1`).
    pool: Vec<Option<Box<dyn Node>>>,
    /// The plan's terminal knot, when not in the window.
    plan_terminal: Option<Box<dyn Node>>,
    plan_horizon: usize,
    horizon: usize,
    /// The plan's knot the window starts at.
    tick: usize,
    /// Whether the window at `tick` has been solved.
    solved: bool,
    /// The warm start of the next solve.
    xs: Vec<Vec<f64>>,
    us: Vec<Vec<f64>>,
    /// The last good policy, shifted to the current tick.
    policy_xs: Vec<Vec<f64>>,
    policy_us: Vec<Vec<f64>>,
    policy_gains: Vec<Mat<f64>>,
    /// The last solve's report (its storage reused from tick to tick).
    report: SolveReport,
}

impl Mpc {
    /// Sets up the receding horizon over `plan` (its models and `x0`), with
    /// the plan's trajectory `guess` (`T + 1` states, `T` controls: the
    /// first window's warm start, and where the held knots start), solved
    /// by `choice` with `options` (their `max_iter` replaced by the
    /// settings').
    pub fn new(
        plan: ShootingProblem,
        guess: (&[Vec<f64>], &[Vec<f64>]),
        choice: SolverChoice,
        mut options: SolverOptions,
        settings: &MpcSettings,
    ) -> Result<Self, MpcError> {
        let (t_plan, n) = (plan.horizon(), settings.horizon);
        if n == 0 {
            return Err(MpcError::Settings(
                "horizon = 0: a window needs at least one knot".into(),
            ));
        }
        if n > t_plan {
            return Err(MpcError::Settings(format!(
                "horizon = {n} knots is longer than the plan's {t_plan}"
            )));
        }
        if settings.max_iter == 0 {
            return Err(MpcError::Settings(
                "max_iter = 0: a tick needs a budget of at least one iteration".into(),
            ));
        }
        if settings.time_budget.is_some_and(|b| b.is_zero()) {
            return Err(MpcError::Settings(
                "time_budget = 0: a tick needs a positive time budget (None: no limit)".into(),
            ));
        }
        let nu = plan.node(0).nu();
        for k in 0..t_plan {
            let node = plan.node(k);
            if node.nu() != nu {
                return Err(MpcError::ControlSize {
                    knot: k,
                    name: node.name().to_string(),
                    nu: node.nu(),
                    expected: nu,
                });
            }
        }
        plan.check_trajectory(guess.0, guess.1)?;
        let parallel = plan.parallel();
        let Knots { x0, running, terminal } = plan.into_knots();
        let held: Vec<Box<dyn Node>> = (0..n).map(|_| running[t_plan - 1].fresh()).collect();
        let mut pool: Vec<Option<Box<dyn Node>>> = running.into_iter().chain(held).map(Some).collect();
        let mut plan_terminal = Some(terminal);
        let window: Vec<Box<dyn Node>> = (0..n).map(|k| pool[k].take().expect("in the pool")).collect();
        let first_terminal = if n < t_plan {
            pool[n].take().expect("in the pool")
        } else {
            plan_terminal.take().expect("the plan's terminal")
        };
        let mut problem = ShootingProblem::from_knots(x0, window, first_terminal)?;
        problem.set_parallel(parallel);
        // The plan's trajectory over the first window, held past the end.
        let state_at = |k: usize| guess.0[k.min(t_plan)].clone();
        let control_at = |k: usize| guess.1[k.min(t_plan - 1)].clone();
        let xs: Vec<Vec<f64>> = (0..=n).map(state_at).collect();
        let us: Vec<Vec<f64>> = (0..n).map(control_at).collect();
        options.max_iter = settings.max_iter;
        options.time_limit = settings.time_budget;
        let ndx = problem.ndx();
        // A risk-sensitive plan's noise covers the plan; each window gets its slice.
        let (choice, plan_noise) = match choice {
            SolverChoice::RiskSensitive {
                noise,
                sigma,
                recursion,
                on_breakdown,
            } => {
                noise
                    .check(t_plan, ndx)
                    .map_err(|e| MpcError::Solver(format!("the plan's noise: {e}")))?;
                let window = SolverChoice::RiskSensitive {
                    noise: noise.window(0, n),
                    sigma,
                    recursion,
                    on_breakdown,
                };
                (window, Some(noise))
            }
            choice => (choice, None),
        };
        let solver = choice
            .build(problem, options)
            .map_err(|e| MpcError::Solver(e.to_string()))?;
        Ok(Self {
            policy_xs: xs.clone(),
            policy_us: us.clone(),
            policy_gains: (0..n).map(|_| Mat::zeros(nu, ndx)).collect(),
            solver,
            plan_noise,
            noise_at: 0,
            pool,
            plan_terminal,
            plan_horizon: t_plan,
            horizon: n,
            tick: 0,
            solved: false,
            xs,
            us,
            report: SolveReport {
                history: Vec::with_capacity(settings.max_iter),
                ..SolveReport::empty()
            },
        })
    }

    /// The plan's knot the current window starts at.
    pub fn tick(&self) -> usize {
        self.tick
    }

    /// Whether the window at the current tick has been solved.
    pub fn solved(&self) -> bool {
        self.solved
    }

    /// The number of knots `N` of the window.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The solver (its window problem, its last solution).
    pub fn solver(&self) -> &dyn Solver {
        self.solver.as_ref()
    }

    /// The warm start the next tick's solve will start from (`N + 1`
    /// states, `N` controls).
    pub fn warm_start(&self) -> (&[Vec<f64>], &[Vec<f64>]) {
        (&self.xs, &self.us)
    }

    /// The policy for the current window: the last solve's, or, after a
    /// failed tick, the last good one shifted to it.
    pub fn policy(&self) -> WindowPolicy<'_> {
        WindowPolicy {
            xs: &self.policy_xs,
            us: &self.policy_us,
            gains: &self.policy_gains,
        }
    }

    /// Solves the window that starts at the plan's knot `t` from the state
    /// `x` measured there, and returns what the solve did; [`Self::policy`]
    /// is then its policy. The window moves on to `t` first (`t` ≥ the
    /// current tick; the same tick again re-solves it from `x`, warm-started
    /// from its last solution). A failed solve is [`MpcError::Tick`], and
    /// the policy stays the last good one, shifted to `t`.
    pub fn step(&mut self, t: usize, x: &[f64]) -> Result<TickReport, MpcError> {
        if t < self.tick {
            return Err(MpcError::Backwards {
                tick: t,
                current: self.tick,
            });
        }
        if t >= self.plan_horizon {
            return Err(MpcError::PastTheEnd {
                tick: t,
                plan: self.plan_horizon,
            });
        }
        while self.tick < t {
            self.advance()?;
        }
        if let Some(noise) = &self.plan_noise {
            if self.noise_at != self.tick {
                self.solver
                    .set_noise(noise.window(self.tick, self.horizon))
                    .map_err(|e| MpcError::Solver(format!("tick {}: the window's noise: {e}", self.tick)))?;
                self.noise_at = self.tick;
            }
        }
        if self.solved {
            // The same window again: from its last solution.
            for (a, b) in self.xs.iter_mut().zip(&self.policy_xs) {
                a.copy_from_slice(b);
            }
            for (a, b) in self.us.iter_mut().zip(&self.policy_us) {
                a.copy_from_slice(b);
            }
        }
        self.solver.problem_mut().set_x0(x)?;
        self.xs[0].copy_from_slice(x);
        let started = Instant::now();
        let result = self.solver.solve_from_into(&self.xs, &self.us, false, &mut self.report);
        let seconds = started.elapsed().as_secs_f64();
        self.solved = true;
        result.map_err(|error| MpcError::Tick { tick: self.tick, error })?;
        let report = &self.report;
        for (a, b) in self.policy_xs.iter_mut().zip(self.solver.xs()) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.policy_us.iter_mut().zip(self.solver.us()) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.policy_gains.iter_mut().zip(self.solver.K()) {
            a.copy_from(b);
        }
        Ok(TickReport {
            tick: self.tick,
            iterations: report.history.len(),
            cost: report.cost,
            stop: report.stop,
            converged: report.status == SolveStatus::Converged,
            timed_out: report.status == SolveStatus::TimeLimit,
            seconds,
        })
    }

    /// Moves the window one knot on: the knots (in place), the warm start
    /// (the last good policy shifted, its end held) and the kept policy.
    fn advance(&mut self) -> Result<(), MpcError> {
        let (t, n, t_plan) = (self.tick + 1, self.horizon, self.plan_horizon);
        if t >= t_plan {
            return Err(MpcError::PastTheEnd { tick: t, plan: t_plan });
        }
        let problem = self.solver.problem_mut();
        // Every knot has the plan's state dimensions (checked when the window
        // was built), so neither `replace_terminal` nor `shift_running` can
        // refuse one. The knot that joins the running end is t − 1 + N.
        let joining = if t - 1 + n < t_plan {
            // It is the current terminal: the new one is knot t + N, or the plan's.
            let next = if t + n < t_plan {
                self.pool[t + n].take()
            } else {
                self.plan_terminal.take()
            }
            .expect("the next terminal knot is in the pool");
            problem.replace_terminal(next).map_err(|(_, e)| e)?
        } else {
            self.pool[t - 1 + n].take().expect("a held knot is in the pool")
        };
        let leaving = problem.shift_running(joining).map_err(|(_, e)| e)?;
        self.pool[t - 1] = Some(leaving);
        self.tick = t;
        self.solved = false;
        // The kept policy, shifted (its end held), is the next warm start.
        shift_holding_last(&mut self.policy_xs, |a, b| a.copy_from_slice(b));
        shift_holding_last(&mut self.policy_us, |a, b| a.copy_from_slice(b));
        shift_holding_last(&mut self.policy_gains, |a, b| a.copy_from(b));
        for (a, b) in self.xs.iter_mut().zip(&self.policy_xs) {
            a.copy_from_slice(b);
        }
        for (a, b) in self.us.iter_mut().zip(&self.policy_us) {
            a.copy_from_slice(b);
        }
        Ok(())
    }
}

/// `v_i ← v_{i+1}` and the last entry held (`v_{n−1} ← v_{n−2}`), in place:
/// the rotation moves the first entry's storage to the end, then `copy`
/// overwrites it.
fn shift_holding_last<T>(v: &mut [T], copy: impl Fn(&mut T, &T)) {
    v.rotate_left(1);
    if let [.., before, last] = v {
        copy(last, before);
    }
}
