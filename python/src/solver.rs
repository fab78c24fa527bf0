//! Solvers: `crocus.DDP(problem)`, `FDDP`, `BoxFDDP`, `SQP`, all
//! `crocus.Solver`s with Crocoddyl's interface (`solve(init_xs, init_us,
//! max_iter, is_feasible)`, then `xs`, `us`, `K`, `k`, `cost`, `stop`, `iter`).

use std::sync::{Arc, Mutex, MutexGuard};

use crocus::dsl::spec::Recursion;
use crocus::problem::ShootingProblem;
use crocus::solver::{
    Callback, IterationRecord, OnBreakdown, SolveReport, SolveStatus, Solver, SolverChoice, SolverOptions, SqpSettings,
    Verbose,
};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::errors;
use crate::model::Raised;
use crate::problem::{PyProblem, RobotPlay};
use crocus::dsl::Guess;

/// A solver on a copy of a problem (the problem's models shared, its data
/// the solver's own), holding the last solution.
#[pyclass(name = "Solver", module = "crocus", subclass, frozen)]
pub struct PySolver {
    inner: Mutex<Box<dyn Solver>>,
    last: Mutex<Option<SolveReport>>,
    /// Python callbacks `f(record)` after each iteration, and the first exception one raised.
    callbacks: Arc<Mutex<PyCallbacks>>,
    /// The first exception a Python action model of the problem raised.
    raised: Raised,
    /// What `solve()` starts from without `init_xs`, `init_us`: the
    /// problem's guess (the file's, or the cold start), or the
    /// risk-sensitive solver's start; and whether it is feasible.
    start: Mutex<(Guess, bool)>,
    /// The problem file's robot, for `crocus.simulate`.
    robot: Option<Arc<RobotPlay>>,
    /// Whether the problem has Python models (a solve then keeps the GIL).
    python_models: bool,
}

#[derive(Default)]
struct PyCallbacks {
    functions: Vec<Py<PyAny>>,
    error: Option<PyErr>,
}

/// The Rust side of the Python callbacks: each iteration's record, as a dict.
struct CallPython(Arc<Mutex<PyCallbacks>>);

impl Callback for CallPython {
    fn on_iteration(&mut self, record: &IterationRecord) {
        let mut cbs = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if cbs.functions.is_empty() || cbs.error.is_some() {
            return;
        }
        Python::attach(|py| {
            let result = record_dict(py, record).and_then(|d| {
                for f in &cbs.functions {
                    f.call1(py, (d.clone(),))?;
                }
                Ok(())
            });
            if let Err(e) = result {
                cbs.error = Some(e);
            }
        });
    }
}

fn record_dict<'py>(py: Python<'py>, r: &IterationRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("iter", r.iter)?;
    d.set_item("cost", r.cost)?;
    d.set_item("stop", r.stop)?;
    d.set_item("grad", r.grad)?;
    d.set_item("preg", r.preg)?;
    d.set_item("step", r.step)?;
    d.set_item("ffeas", r.ffeas)?;
    d.set_item("dV_exp", r.dv_exp)?;
    d.set_item("dV", r.dv)?;
    d.set_item("accepted", r.accepted)?;
    Ok(d)
}

impl PySolver {
    /// `choice` with `options` on a copy of `problem`.
    pub(crate) fn build(problem: &PyProblem, choice: SolverChoice, options: SolverOptions) -> PyResult<Self> {
        let shooting = problem.shooting();
        problem.check_raised()?;
        Self::build_on(problem, shooting, choice, options, (problem.guess(), false))
    }

    /// `choice` with `options` on `shooting` (a copy of `problem`'s), starting from `start`.
    fn build_on(
        problem: &PyProblem,
        shooting: ShootingProblem,
        choice: SolverChoice,
        options: SolverOptions,
        start: (Guess, bool),
    ) -> PyResult<Self> {
        let mut s = choice
            .build(shooting, options)
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", problem.source)))?;
        let callbacks = Arc::new(Mutex::new(PyCallbacks::default()));
        s.add_callback(Box::new(CallPython(callbacks.clone())));
        Ok(Self {
            inner: Mutex::new(s),
            last: Mutex::new(None),
            callbacks,
            raised: problem.raised.clone(),
            start: Mutex::new(start),
            robot: problem.robot.clone(),
            python_models: problem.python_models,
        })
    }

    fn lock(&self) -> MutexGuard<'_, Box<dyn Solver>> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn report(&self) -> PyResult<SolveReport> {
        self.last
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
            .ok_or_else(|| PyRuntimeError::new_err("the solver has not solved yet: call solve() first"))
    }

    /// Solves from `(xs, us)` with the GIL released; whether it converged.
    pub(crate) fn solve_from(
        &self,
        py: Python<'_>,
        xs: Vec<Vec<f64>>,
        us: Vec<Vec<f64>>,
        feasible: bool,
    ) -> PyResult<bool> {
        let mut s = self.lock();
        let name = s.name();
        let solver = &mut **s;
        // A problem of Python models keeps the GIL (its models take it at
        // every call; Python's own switching still lets other threads run
        // while they do); any other releases it for the whole solve.
        let result = if self.python_models {
            solver.solve_from(&xs, &us, feasible)
        } else {
            py.detach(|| solver.solve_from(&xs, &us, feasible))
        };
        if let Some(e) = self.raised.lock().unwrap_or_else(|e| e.into_inner()).take() {
            return Err(e);
        }
        if let Some(e) = self.callbacks.lock().unwrap_or_else(|e| e.into_inner()).error.take() {
            return Err(e);
        }
        let report = result.map_err(|e| errors::solver_error(py, name, &e))?;
        let converged = report.converged();
        *self.last.lock().unwrap_or_else(|e| e.into_inner()) = Some(report);
        Ok(converged)
    }
}

#[pymethods]
impl PySolver {
    /// Solves from `init_xs`, `init_us` (lists of arrays; the problem's
    /// initial guess — the file's, or the cold start — where not given), for
    /// at most `max_iter` iterations (the solver's setting where not given).
    /// `is_feasible`: the states are a rollout of the controls. Returns
    /// whether the stopping test was met; raises a `crocus.SolverError` on
    /// a typed failure. The GIL is released while it runs.
    #[pyo3(signature = (init_xs=None, init_us=None, max_iter=None, is_feasible=false))]
    pub(crate) fn solve(
        &self,
        py: Python<'_>,
        init_xs: Option<&Bound<'_, PyAny>>,
        init_us: Option<&Bound<'_, PyAny>>,
        max_iter: Option<usize>,
        mut is_feasible: bool,
    ) -> PyResult<bool> {
        let (xs, us) = {
            let mut s = self.lock();
            if let Some(m) = max_iter {
                s.options_mut().max_iter = m;
            }
            let p = s.problem();
            let (t, nx) = (p.horizon(), p.nx());
            let ((gx, gu), feasible) = self.start.lock().unwrap_or_else(|e| e.into_inner()).clone();
            if init_xs.is_none() && init_us.is_none() && feasible {
                is_feasible = true;
            }
            let xs = match init_xs {
                Some(xs) if !xs.is_none() => convert::trajectory("init_xs", xs, t + 1, |_| nx)?,
                _ => gx,
            };
            let us = match init_us {
                Some(us) if !us.is_none() => convert::trajectory("init_us", us, t, |k| p.node(k).nu())?,
                _ => gu,
            };
            (xs, us)
        };
        self.solve_from(py, xs, us, is_feasible)
    }

    /// Adds `f(record)`, called after each iteration with a dict (`iter`,
    /// `cost`, `stop`, `grad`, `preg`, `step`, `ffeas`, `dV_exp`, `dV`,
    /// `accepted`). An exception it raises ends the solve's callbacks and is
    /// raised by `solve()`.
    fn add_callback(&self, f: Py<PyAny>) {
        self.callbacks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .functions
            .push(f);
    }

    /// Prints Crocoddyl's iteration table to the process's standard output.
    fn set_verbose(&self) {
        self.lock().add_callback(Box::new(Verbose::new()));
    }

    /// The solver's name (`"FDDP"`, …).
    #[getter]
    fn name(&self) -> &'static str {
        self.lock().name()
    }

    /// The stopping threshold.
    #[getter]
    fn th_stop(&self) -> f64 {
        self.lock().options().th_stop
    }

    #[setter]
    fn set_th_stop(&self, v: f64) -> PyResult<()> {
        if !(v.is_finite() && v > 0.0) {
            return Err(PyValueError::new_err(format!("th_stop: {v} is not a positive number")));
        }
        self.lock().options_mut().th_stop = v;
        Ok(())
    }

    /// The iteration limit.
    #[getter]
    fn max_iter(&self) -> usize {
        self.lock().options().max_iter
    }

    #[setter]
    fn set_max_iter(&self, v: usize) {
        self.lock().options_mut().max_iter = v;
    }

    /// The states `x_0 … x_T` (a list of arrays).
    #[getter]
    fn xs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list1(py, self.lock().xs())
    }

    /// The controls `u_0 … u_{T-1}`.
    #[getter]
    fn us<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list1(py, self.lock().us())
    }

    /// The feedback gains `K_t` (nu × ndx): `u = u_t − K_t (x ⊖ x_t)`, Crocoddyl's sign.
    #[getter(K)]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list2(py, self.lock().K())
    }

    /// The feed-forward terms `k_t`.
    #[getter]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list1(py, self.lock().k())
    }

    /// The value function's gradients `Vx_t`.
    #[getter(Vx)]
    fn value_gradients<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list1(py, self.lock().Vx())
    }

    /// The value function's Hessians `Vxx_t`.
    #[getter(Vxx)]
    fn value_hessians<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list2(py, self.lock().Vxx())
    }

    /// The gaps `f_t` of the last iterate (zero when feasible).
    #[getter]
    fn fs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list1(py, self.lock().fs())
    }

    /// The final total cost of the last solve.
    #[getter]
    fn cost(&self) -> PyResult<f64> {
        Ok(self.report()?.cost)
    }

    /// The final stopping criterion.
    #[getter]
    fn stop(&self) -> PyResult<f64> {
        Ok(self.report()?.stop)
    }

    /// Crocoddyl's `iter`: the iteration that met the stopping test (`max_iter` if none did).
    #[getter]
    fn iter(&self) -> PyResult<usize> {
        Ok(self.report()?.iter)
    }

    /// The number of iterations the last solve ran.
    #[getter]
    fn iterations(&self) -> PyResult<usize> {
        Ok(self.report()?.history.len())
    }

    /// Whether the last solve met its stopping test.
    #[getter]
    fn converged(&self) -> PyResult<bool> {
        Ok(self.report()?.status == SolveStatus::Converged)
    }

    /// Whether the last iterate is dynamically feasible.
    #[getter]
    fn is_feasible(&self) -> bool {
        self.lock().is_feasible()
    }

    /// A risk-sensitive solution's summary, `None` for the other solvers: a
    /// dict of `sigma`, `recursion`, `objective` (the exact objective
    /// `(1/σ) log E exp(σL)` of the last backward pass; None for `ral2021`),
    /// and `kept_gains` (why the gains were kept, when `on_breakdown` is
    /// `"keep_last_gains"` and the solve ended so; else None).
    #[getter]
    fn risk<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(r) = self.lock().risk() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("sigma", r.sigma)?;
        d.set_item("recursion", r.recursion)?;
        d.set_item("objective", r.objective)?;
        d.set_item("kept_gains", r.kept_gains.map(|k| k.summary()))?;
        Ok(Some(d))
    }

    /// The final regularisation.
    #[getter]
    fn preg(&self) -> PyResult<f64> {
        Ok(self.report()?.preg)
    }

    /// The iteration log of the last solve: one dict per iteration (see `add_callback`).
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let r = self.report()?;
        PyList::new(
            py,
            r.history
                .iter()
                .map(|h| record_dict(py, h))
                .collect::<PyResult<Vec<_>>>()?,
        )
    }

    fn __repr__(&self) -> String {
        let s = self.lock();
        let last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        match &*last {
            Some(r) => format!(
                "<crocus.{} T = {}: {} in {} iterations, cost {:.6e}, stop {:.3e}>",
                s.name(),
                s.problem().horizon(),
                if r.converged() { "converged" } else { "not converged" },
                r.history.len(),
                r.cost,
                r.stop
            ),
            None => format!("<crocus.{} T = {}: not solved yet>", s.name(), s.problem().horizon()),
        }
    }
}

/// One subclass per solver, each built from a problem with its solver's
/// default settings (Crocoddyl's).
macro_rules! solver_class {
    ($rust:ident, $py:literal, $doc:literal, $choice:expr) => {
        #[doc = $doc]
        #[pyclass(name = $py, module = "crocus", extends = PySolver, frozen)]
        pub struct $rust;

        #[pymethods]
        impl $rust {
            #[new]
            fn new(problem: &PyProblem) -> PyResult<PyClassInitializer<Self>> {
                let choice: SolverChoice = $choice;
                let options = choice.default_options();
                Ok(PyClassInitializer::from(PySolver::build(problem, choice, options)?).add_subclass($rust))
            }
        }
    };
}

solver_class!(
    PyDdp,
    "DDP",
    "Differential dynamic programming (Crocoddyl's SolverDDP).",
    SolverChoice::Ddp
);
solver_class!(
    PyFddp,
    "FDDP",
    "Feasibility-driven DDP (Crocoddyl's SolverFDDP).",
    SolverChoice::Fddp
);
solver_class!(
    PyBoxFddp,
    "BoxFDDP",
    "FDDP with control bounds (Crocoddyl's SolverBoxFDDP).",
    SolverChoice::BoxFddp
);
solver_class!(
    PySqp,
    "SQP",
    "The constrained SQP on clarabel (the problem's constraint rows).",
    SolverChoice::Sqp(SqpSettings::default())
);

/// The risk-sensitive solver with the noise of the problem file's
/// `solver.noise` section (the paper's measurement and contact uncertainty),
/// as `crocus solve --solver risk_sensitive` builds it, or with `noise`, a
/// dict of that section's keys (`{"process": 1e-4, "initial": [...],
/// "measurement": {"form": "predictor", "jacobian": [[...]], "covariance":
/// [...]}}`, numbers, lists or numpy arrays; the contact models need a
/// problem file's robot); `sigma` and the `recursion` (`"exact"`,
/// `"ral2021"`, `"whittle"`) and `on_breakdown` (`"fail"`,
/// `"keep_last_gains"`, ral2021 only) from the file unless given. When the
/// file asks for its warm start (`warm_start: fddp`, the paper's protocol,
/// and the default) the constructor first solves FDDP from the problem's
/// guess; the noise is built at that start, and `solve()` without
/// arguments starts there.
#[pyclass(name = "RiskSensitive", module = "crocus", extends = PySolver, frozen)]
pub struct PyRisk;

#[pymethods]
impl PyRisk {
    #[new]
    #[pyo3(signature = (problem, noise=None, sigma=None, recursion=None, on_breakdown=None))]
    fn new(
        py: Python<'_>,
        problem: &PyProblem,
        noise: Option<&Bound<'_, PyAny>>,
        sigma: Option<f64>,
        recursion: Option<&str>,
        on_breakdown: Option<&str>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let src = &problem.source;
        let given = match noise {
            Some(n) => {
                let node = crate::tree::to_node("noise", n)?;
                let built = problem
                    .noise_target()
                    .build(&node, "RiskSensitive(noise=...)")
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                Some(built)
            }
            None => None,
        };
        let Some(noise) = given.as_ref().or(problem.noise.as_ref()) else {
            return Err(PyValueError::new_err(format!(
                "{src}: the problem has no `solver.noise` section; give the uncertainty the risk-sensitive \
                 solver plans against: RiskSensitive(problem, noise={{\"process\": ...}}) (the section's \
                 keys, see the book's problem file reference)"
            )));
        };
        let Some(sigma) = sigma.or(noise.sigma()) else {
            return Err(PyValueError::new_err(format!(
                "{src}: no `solver.sigma` in the file; give the risk sensitivity: RiskSensitive(problem, sigma=...)"
            )));
        };
        if !sigma.is_finite() {
            return Err(PyValueError::new_err(format!(
                "sigma = {sigma}: σ must be a finite number"
            )));
        }
        let recursion = match recursion {
            None => None,
            Some("exact") => Some(Recursion::Exact),
            Some("ral2021") => Some(Recursion::Ral2021),
            Some("whittle") => Some(Recursion::Whittle),
            Some(r) => {
                return Err(PyValueError::new_err(format!(
                    "recursion `{r}`: expected \"exact\", \"ral2021\" or \"whittle\""
                )))
            }
        };
        let on_breakdown = match on_breakdown {
            None => None,
            Some("fail") => Some(OnBreakdown::Fail),
            Some("keep_last_gains") => Some(OnBreakdown::KeepLastGains),
            Some(b) => {
                return Err(PyValueError::new_err(format!(
                    "on_breakdown `{b}`: expected \"fail\" or \"keep_last_gains\""
                )))
            }
        };
        let options = problem.options();
        let (xs, us) = problem.guess();
        let start = noise.start(problem.shooting(), &options, Some((xs.clone(), us.clone())), |f| {
            py.detach(|| f.solve_from(&xs, &us, false))
        });
        let start = start.map_err(|e| errors::solver_error(py, "the FDDP warm start", &e))?;
        problem.check_raised()?;
        let choice = noise.choice(&start.xs, sigma, recursion, on_breakdown).map_err(|e| {
            PyValueError::new_err(format!("{src}: the contact-uncertainty model failed at the start: {e}"))
        })?;
        let base = PySolver::build_on(
            problem,
            start.problem,
            choice,
            options,
            ((start.xs, start.us), start.is_feasible),
        )?;
        Ok(PyClassInitializer::from(base).add_subclass(PyRisk))
    }
}

/// Plays the solver's solution (its feedback policy `u = u_t − K_t (x ⊖
/// x_t)`, at 1 kHz) in crocus's penalty-contact simulator, as `crocus
/// simulate` does: the floor under the feet in stance at the start, and
/// `blocks`, each `(x, y, sx, sy, h)` (m), standing on it; `torque_limit` a
/// symmetric limit on every actuated joint. The problem must come from a
/// problem file with a robot. Returns a dict of arrays: `t` (N), `q` (N ×
/// nq), `v` (N × nv), `u` (N × nu), `forces` (N × contacts × 3, world
/// frame), `contacts` (their frames), `knots_played`, `diverged_at` (the
/// time the state stopped being finite, or None) and `floor`. The GIL is
/// released while it runs.
#[pyfunction]
#[pyo3(signature = (solver, blocks=None, torque_limit=None))]
fn simulate<'py>(
    py: Python<'py>,
    solver: &PySolver,
    blocks: Option<&Bound<'_, PyAny>>,
    torque_limit: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let Some(robot) = solver.robot.clone() else {
        return Err(PyValueError::new_err(
            "simulate: the solver's problem has no robot (simulate solves of problem files with a `robot:` section)",
        ));
    };
    let mut bs: Vec<[f64; 5]> = Vec::new();
    if let Some(b) = blocks {
        for i in 0..b.len()? {
            let v = convert::vector(&format!("blocks[{i}]"), &b.get_item(i)?, 5)?;
            let v: [f64; 5] = [v[0], v[1], v[2], v[3], v[4]];
            if !crocus::sim::block_is_valid(&v) {
                return Err(PyValueError::new_err(format!(
                    "blocks[{i}] = {v:?}: (x, y, sx, sy, h) in metres, the sizes and height positive"
                )));
            }
            bs.push(v);
        }
    }
    if let Some(l) = torque_limit {
        if !(l.is_finite() && l > 0.0) {
            return Err(PyValueError::new_err(format!(
                "torque_limit = {l}: a positive number (N·m)"
            )));
        }
    }
    let (xs, us, gains) = {
        let s = solver.lock();
        (s.xs().to_vec(), s.us().to_vec(), s.K().to_vec())
    };
    solver.report()?;
    let play = crocus::sim::SolutionPlay {
        xs: &xs,
        us: &us,
        gains: &gains,
        durations: &robot.durations,
        feet: &robot.feet,
        stance: &robot.stance,
        blocks: &bs,
        torque_limit,
    };
    let model = robot.model.clone();
    let (log, floor) = py
        .detach(|| crocus::sim::play_solution(model, &play))
        .map_err(|e| PyValueError::new_err(format!("simulate: {e}")))?;
    let n = log.len();
    use numpy::ndarray::Array2;
    let d = PyDict::new(py);
    d.set_item("t", convert::array1(py, &log.t))?;
    d.set_item(
        "q",
        Array2::from_shape_fn((n, log.nq), |(i, j)| log.q(i)[j]).into_pyarray(py),
    )?;
    d.set_item(
        "v",
        Array2::from_shape_fn((n, log.nv), |(i, j)| log.v(i)[j]).into_pyarray(py),
    )?;
    d.set_item(
        "u",
        Array2::from_shape_fn((n, log.nu), |(i, j)| log.u(i)[j]).into_pyarray(py),
    )?;
    let forces = numpy::ndarray::Array3::from_shape_fn((n, log.contacts, 3), |(i, c, k)| log.forces(i)[c][k]);
    d.set_item("forces", forces.into_pyarray(py))?;
    d.set_item("contacts", robot.feet.clone())?;
    d.set_item("knots_played", log.knots_played())?;
    d.set_item("diverged_at", log.diverged_at)?;
    d.set_item("floor", floor)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_class::<PySolver>()?;
    m.add_class::<PyRisk>()?;
    m.add_class::<PyDdp>()?;
    m.add_class::<PyFddp>()?;
    m.add_class::<PyBoxFddp>()?;
    m.add_class::<PySqp>()?;
    Ok(())
}
