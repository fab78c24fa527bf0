//! Shooting problems: `min Σ_t ℓ_t(x_t, u_t) + ℓ_T(x_T)` subject to
//! `x_{t+1} = f_t(x_t, u_t)`, `x_0` given.
//!
//! The problem owns one [`Node`] per knot (model + preallocated data).
//! `calc` and `calc_diff` evaluate the running knots in parallel with rayon
//! (in the ambient thread pool); each knot writes only its own data and the
//! cost is summed serially in knot order, so results are bit-identical for any
//! number of threads.

mod node;

pub use node::Node;

use std::sync::Arc;

use rayon::prelude::*;

use crate::action::ActionModel;
use node::TypedNode;

/// Error in the definition of a shooting problem.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ProblemError {
    /// The initial state does not have the dimension of the first knot's state.
    #[error("x0 has length {got}, but the state of knot 0 has nx = {expected}")]
    InitialState {
        /// Length of the given `x0`.
        got: usize,
        /// `nx` of the first knot.
        expected: usize,
    },
    /// `x0` contains a NaN or an infinity.
    #[error("x0 contains a non-finite value at index {index}")]
    NonFiniteInitialState {
        /// Index of the first bad entry.
        index: usize,
    },
    /// Two consecutive knots have different state dimensions.
    #[error("knot {knot} ({name}) has state dimensions (nx, ndx) = {got:?}, but knot 0 has {expected:?}")]
    StateMismatch {
        /// Index of the knot (the terminal knot has index T).
        knot: usize,
        /// The model's name.
        name: String,
        /// Its `(nx, ndx)`.
        got: (usize, usize),
        /// `(nx, ndx)` of knot 0.
        expected: (usize, usize),
    },
    /// A trajectory passed to the problem has the wrong length or element size.
    #[error("{what}: {detail}")]
    Trajectory {
        /// Which trajectory (`xs` or `us`).
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
}

type KnotArgs<'a> = (&'a mut Box<dyn Node>, (&'a Vec<f64>, &'a Vec<f64>));

/// A trajectory `(xs, us)`: `T + 1` states and `T` controls.
pub type Trajectory = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// A problem's initial state and knots ([`ShootingProblem::into_knots`]).
pub struct Knots {
    pub x0: Vec<f64>,
    pub running: Vec<Box<dyn Node>>,
    pub terminal: Box<dyn Node>,
}

/// An optimal-control problem in shooting form.
pub struct ShootingProblem {
    x0: Vec<f64>,
    running: Vec<Box<dyn Node>>,
    terminal: Box<dyn Node>,
    parallel: bool,
    /// Whether the threads of the pool in use have their linear-algebra
    /// buffers (see [`crate::linalg::warm_up_threads`]).
    warmed: bool,
    nx: usize,
    ndx: usize,
    nu_max: usize,
}

/// A shared action model of any type, from which knots are made: the
/// currency of code that assembles problems from models chosen at run time
/// (the problem-file builder and its model registry).
#[derive(Clone)]
pub struct KnotModel(Arc<dyn MakeNode>);

trait MakeNode: Send + Sync {
    fn node(&self) -> Box<dyn Node>;
    fn nx(&self) -> usize;
    fn ndx(&self) -> usize;
    fn nu(&self) -> usize;
    fn name(&self) -> String;
}

impl<M: ActionModel + 'static> MakeNode for Arc<M> {
    fn node(&self) -> Box<dyn Node> {
        Box::new(TypedNode::new(self.clone()))
    }
    fn nx(&self) -> usize {
        self.state().nx()
    }
    fn ndx(&self) -> usize {
        self.state().ndx()
    }
    fn nu(&self) -> usize {
        ActionModel::nu(self.as_ref())
    }
    fn name(&self) -> String {
        ActionModel::name(self.as_ref()).to_string()
    }
}

impl KnotModel {
    /// Erases the type of `model`.
    pub fn new<M: ActionModel + 'static>(model: Arc<M>) -> Self {
        Self(Arc::new(model))
    }
    /// State dimension.
    pub fn nx(&self) -> usize {
        self.0.nx()
    }
    /// Tangent dimension.
    pub fn ndx(&self) -> usize {
        self.0.ndx()
    }
    /// Control dimension.
    pub fn nu(&self) -> usize {
        self.0.nu()
    }
    /// The model's name.
    pub fn name(&self) -> String {
        self.0.name()
    }
}

/// The same knots (their models shared, their data new), initial state and
/// threading: an independent problem to solve alongside the original.
impl Clone for ShootingProblem {
    fn clone(&self) -> Self {
        Self {
            x0: self.x0.clone(),
            running: self.running.iter().map(|n| n.fresh()).collect(),
            terminal: self.terminal.fresh(),
            parallel: self.parallel,
            warmed: false,
            nx: self.nx,
            ndx: self.ndx,
            nu_max: self.nu_max,
        }
    }
}

/// Builds a [`ShootingProblem`] from heterogeneous knots.
pub struct ProblemBuilder {
    x0: Vec<f64>,
    running: Vec<Box<dyn Node>>,
}

impl ProblemBuilder {
    /// Appends a running knot.
    pub fn running<M: ActionModel + 'static>(mut self, model: Arc<M>) -> Self {
        self.running.push(Box::new(TypedNode::new(model)));
        self
    }

    /// Appends `n` running knots sharing one model.
    pub fn running_n<M: ActionModel + 'static>(mut self, model: Arc<M>, n: usize) -> Self {
        for _ in 0..n {
            self.running.push(Box::new(TypedNode::new(model.clone())));
        }
        self
    }

    /// Appends a running knot of a type-erased model.
    pub fn running_knot(mut self, model: &KnotModel) -> Self {
        self.running.push(model.0.node());
        self
    }

    /// Closes the problem with a type-erased terminal model.
    pub fn terminal_knot(self, model: &KnotModel) -> Result<ShootingProblem, ProblemError> {
        ShootingProblem::from_nodes(self.x0, self.running, model.0.node())
    }

    /// Closes the problem with its terminal knot.
    pub fn terminal<M: ActionModel + 'static>(self, model: Arc<M>) -> Result<ShootingProblem, ProblemError> {
        ShootingProblem::from_nodes(self.x0, self.running, Box::new(TypedNode::new(model)))
    }
}

impl ShootingProblem {
    /// A problem whose running knots all share one model type (models may be
    /// the same `Arc` or different instances).
    pub fn new<M: ActionModel + 'static, MT: ActionModel + 'static>(
        x0: Vec<f64>,
        running: Vec<Arc<M>>,
        terminal: Arc<MT>,
    ) -> Result<Self, ProblemError> {
        let nodes = running
            .into_iter()
            .map(|m| Box::new(TypedNode::new(m)) as Box<dyn Node>)
            .collect();
        Self::from_nodes(x0, nodes, Box::new(TypedNode::new(terminal)))
    }

    /// Starts a problem with knots of different model types.
    pub fn builder(x0: Vec<f64>) -> ProblemBuilder {
        ProblemBuilder {
            x0,
            running: Vec::new(),
        }
    }

    /// A problem of knots already made (their models and data), checked as
    /// [`Self::builder`]'s; [`Self::into_knots`] takes a problem apart.
    pub fn from_knots(
        x0: Vec<f64>,
        running: Vec<Box<dyn Node>>,
        terminal: Box<dyn Node>,
    ) -> Result<Self, ProblemError> {
        Self::from_nodes(x0, running, terminal)
    }

    /// The problem taken apart: its initial state and knots.
    pub fn into_knots(self) -> Knots {
        Knots {
            x0: self.x0,
            running: self.running,
            terminal: self.terminal,
        }
    }

    fn from_nodes(x0: Vec<f64>, running: Vec<Box<dyn Node>>, terminal: Box<dyn Node>) -> Result<Self, ProblemError> {
        let first = running.first().map(|n| n.state()).unwrap_or(terminal.state());
        let (nx, ndx) = (first.nx(), first.ndx());
        if x0.len() != nx {
            return Err(ProblemError::InitialState {
                got: x0.len(),
                expected: nx,
            });
        }
        if let Some(index) = x0.iter().position(|v| !v.is_finite()) {
            return Err(ProblemError::NonFiniteInitialState { index });
        }
        for (knot, n) in running.iter().chain(std::iter::once(&terminal)).enumerate() {
            let got = (n.state().nx(), n.state().ndx());
            if got != (nx, ndx) {
                return Err(ProblemError::StateMismatch {
                    knot,
                    name: n.name().to_string(),
                    got,
                    expected: (nx, ndx),
                });
            }
        }
        let nu_max = running.iter().map(|n| n.nu()).max().unwrap_or(0);
        Ok(Self {
            x0,
            running,
            terminal,
            parallel: true,
            warmed: false,
            nx,
            ndx,
            nu_max,
        })
    }

    /// Number of running knots `T`.
    pub fn horizon(&self) -> usize {
        self.running.len()
    }
    /// The initial state.
    pub fn x0(&self) -> &[f64] {
        &self.x0
    }
    /// Replaces the initial state (same dimension; for MPC).
    pub fn set_x0(&mut self, x0: &[f64]) -> Result<(), ProblemError> {
        if x0.len() != self.nx {
            return Err(ProblemError::InitialState {
                got: x0.len(),
                expected: self.nx,
            });
        }
        if let Some(index) = x0.iter().position(|v| !v.is_finite()) {
            return Err(ProblemError::NonFiniteInitialState { index });
        }
        self.x0.copy_from_slice(x0);
        Ok(())
    }
    /// State dimension.
    pub fn nx(&self) -> usize {
        self.nx
    }
    /// Tangent dimension.
    pub fn ndx(&self) -> usize {
        self.ndx
    }
    /// Largest control dimension over the knots.
    pub fn nu_max(&self) -> usize {
        self.nu_max
    }
    /// Running knot `t`.
    pub fn node(&self, t: usize) -> &dyn Node {
        self.running[t].as_ref()
    }
    /// The terminal knot.
    pub fn terminal(&self) -> &dyn Node {
        self.terminal.as_ref()
    }
    /// Mutable access to running knot `t` (for the solvers' rollouts).
    pub fn node_mut(&mut self, t: usize) -> &mut dyn Node {
        self.running[t].as_mut()
    }
    /// Mutable access to the terminal knot.
    pub fn terminal_mut(&mut self) -> &mut dyn Node {
        self.terminal.as_mut()
    }
    /// Moves the horizon one knot on (receding-horizon control): running
    /// knot 0 leaves and is returned, the others move down one place, and
    /// `node` becomes running knot `T − 1`. In place: nothing is allocated.
    /// `node` must have the problem's state dimensions (else it is handed
    /// back with the error).
    pub fn shift_running(&mut self, node: Box<dyn Node>) -> Result<Box<dyn Node>, (Box<dyn Node>, ProblemError)> {
        if let Err(e) = self.check_node(node.as_ref(), self.horizon().saturating_sub(1)) {
            return Err((node, e));
        }
        if self.running.is_empty() {
            return Err((
                node,
                ProblemError::Trajectory {
                    what: "running knots",
                    detail: "a problem without running knots has none to shift".into(),
                },
            ));
        }
        self.running.rotate_left(1);
        let last = self.running.len() - 1;
        let out = std::mem::replace(&mut self.running[last], node);
        self.nu_max = self.running.iter().map(|n| n.nu()).max().unwrap_or(0);
        Ok(out)
    }

    /// Replaces the terminal knot by `node` and returns the one it replaces
    /// (nothing is allocated); `node` must have the problem's state
    /// dimensions (else it is handed back with the error).
    pub fn replace_terminal(&mut self, node: Box<dyn Node>) -> Result<Box<dyn Node>, (Box<dyn Node>, ProblemError)> {
        if let Err(e) = self.check_node(node.as_ref(), self.horizon()) {
            return Err((node, e));
        }
        Ok(std::mem::replace(&mut self.terminal, node))
    }

    /// Whether `node` has the problem's `(nx, ndx)` (as knot `knot`).
    fn check_node(&self, node: &dyn Node, knot: usize) -> Result<(), ProblemError> {
        let got = (node.state().nx(), node.state().ndx());
        if got != (self.nx, self.ndx) {
            return Err(ProblemError::StateMismatch {
                knot,
                name: node.name().to_string(),
                got,
                expected: (self.nx, self.ndx),
            });
        }
        Ok(())
    }

    /// Whether `calc`/`calc_diff` run the knots in parallel (default: yes).
    pub fn parallel(&self) -> bool {
        self.parallel
    }
    /// Turns the parallel evaluation of knots on or off.
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
        self.warmed = false;
    }

    /// Checks that `xs` has `T + 1` states of size `nx` and `us` has `T` controls of the knots' sizes.
    pub fn check_trajectory(&self, xs: &[Vec<f64>], us: &[Vec<f64>]) -> Result<(), ProblemError> {
        let t = self.horizon();
        if xs.len() != t + 1 {
            return Err(ProblemError::Trajectory {
                what: "xs",
                detail: format!("expected {} states, got {}", t + 1, xs.len()),
            });
        }
        if us.len() != t {
            return Err(ProblemError::Trajectory {
                what: "us",
                detail: format!("expected {t} controls, got {}", us.len()),
            });
        }
        if let Some((i, x)) = xs.iter().enumerate().find(|(_, x)| x.len() != self.nx) {
            return Err(ProblemError::Trajectory {
                what: "xs",
                detail: format!("state {i} has length {}, expected nx = {}", x.len(), self.nx),
            });
        }
        for (i, (u, n)) in us.iter().zip(&self.running).enumerate() {
            if u.len() != n.nu() {
                return Err(ProblemError::Trajectory {
                    what: "us",
                    detail: format!("control {i} has length {}, expected nu = {}", u.len(), n.nu()),
                });
            }
        }
        Ok(())
    }

    /// Applies `f` to every running knot with its `(x_t, u_t)`, in parallel if enabled.
    fn for_each_running(&mut self, xs: &[Vec<f64>], us: &[Vec<f64>], f: impl Fn(&mut dyn Node, &[f64], &[f64]) + Sync) {
        let t = self.horizon();
        let run = |(n, (x, u)): KnotArgs<'_>| f(n.as_mut(), x, u);
        if !self.warmed {
            // Setup, once: per-thread buffers of the matrix kernels, on every
            // thread that may evaluate a knot, so that no later pass allocates.
            crate::linalg::warm_up_threads(self.parallel);
            self.warmed = true;
        }
        if self.parallel {
            self.running
                .par_iter_mut()
                .zip(xs[..t].par_iter().zip(us.par_iter()))
                .for_each(run);
        } else {
            self.running.iter_mut().zip(xs[..t].iter().zip(us.iter())).for_each(run);
        }
    }

    /// Evaluates every knot at `(xs, us)` and returns the total cost.
    pub fn calc(&mut self, xs: &[Vec<f64>], us: &[Vec<f64>]) -> f64 {
        self.for_each_running(xs, us, |n, x, u| n.calc(x, u));
        self.terminal.calc_terminal(&xs[self.horizon()]);
        self.total_cost()
    }

    /// Evaluates the derivatives of every knot at `(xs, us)` (after `calc` at
    /// the same point) and returns the total cost of that `calc`.
    pub fn calc_diff(&mut self, xs: &[Vec<f64>], us: &[Vec<f64>]) -> f64 {
        self.for_each_running(xs, us, |n, x, u| n.calc_diff(x, u));
        self.terminal.calc_diff_terminal(&xs[self.horizon()]);
        self.total_cost()
    }

    /// Evaluates every knot at `(xs, us)` and returns, per knot (the
    /// terminal knot last), the largest violation of its hard constraints
    /// ([`crate::pieces::constraint::ConstraintLayout::max_violation`]; 0
    /// without constraints). Any solver's solution can be checked this way.
    pub fn constraint_violations(&mut self, xs: &[Vec<f64>], us: &[Vec<f64>]) -> Vec<f64> {
        self.calc(xs, us);
        self.running
            .iter()
            .chain(std::iter::once(&self.terminal))
            .map(|n| n.constraints().map_or(0.0, |l| l.max_violation(&n.data().g)))
            .collect()
    }

    /// The sum of the knots' last computed costs, in knot order.
    pub fn total_cost(&self) -> f64 {
        let mut c = 0.0;
        for n in &self.running {
            c += n.data().cost;
        }
        c + self.terminal.data().cost
    }

    /// Integrates the dynamics from `x0` under `us`, writing `xs` (which must
    /// hold `T + 1` states of size `nx`), and evaluates every knot on the way.
    /// Returns the total cost.
    pub fn rollout(&mut self, us: &[Vec<f64>], xs: &mut [Vec<f64>]) -> f64 {
        xs[0].copy_from_slice(&self.x0);
        for (t, n) in self.running.iter_mut().enumerate() {
            n.calc(&xs[t], &us[t]);
            xs[t + 1].copy_from_slice(&n.data().xnext);
        }
        let last = xs.len() - 1;
        self.terminal.calc_terminal(&xs[last]);
        self.total_cost()
    }

    /// Allocates `T + 1` zero states (`State::zero`) and `T` zero controls.
    pub fn zero_trajectory(&self) -> Trajectory {
        let mut xs: Vec<Vec<f64>> = self.running.iter().map(|n| n.state().zero()).collect();
        xs.push(self.terminal.state().zero());
        let us = self.running.iter().map(|n| vec![0.0; n.nu()]).collect();
        (xs, us)
    }
}
