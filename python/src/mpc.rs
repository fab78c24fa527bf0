//! Model-predictive control from Python: `crocus.MPC(problem, init_xs,
//! init_us, horizon, max_iter, time_budget, solver)` over a plan, its
//! `step(t, x)` re-solving the window at knot `t` from the measured state
//! `x` (book: *Model-predictive control*).

use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

use crocus::mpc::{Mpc, MpcError, MpcSettings, TickReport};
use crocus::solver::SolverChoice;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::errors;
use crate::model::Raised;
use crate::problem::PyProblem;

/// A receding horizon over a plan (`crocus::mpc::Mpc`): at tick `t` the
/// window holds the plan's knots `t … t+N−1` and the knot `t+N` as its
/// terminal, warm-started from the previous tick's solution shifted by a
/// knot, its first state the measured one.
#[pyclass(name = "MPC", module = "crocus", frozen)]
pub struct PyMpc {
    inner: Mutex<Mpc>,
    solver: &'static str,
    raised: Raised,
    python_models: bool,
}

impl PyMpc {
    fn lock(&self) -> MutexGuard<'_, Mpc> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A tick's report as a dict.
fn report_dict<'py>(py: Python<'py>, r: &TickReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("tick", r.tick)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("cost", r.cost)?;
    d.set_item("stop", r.stop)?;
    d.set_item("converged", r.converged)?;
    d.set_item("timed_out", r.timed_out)?;
    d.set_item("seconds", r.seconds)?;
    Ok(d)
}

/// An MPC error as a Python exception: a failed tick's solver error as its
/// typed `crocus.SolverError` (with the attribute `tick`), the others as
/// `ValueError`.
fn mpc_error(py: Python<'_>, solver: &str, e: MpcError) -> PyErr {
    match e {
        MpcError::Tick { tick, error } => {
            let err = errors::solver_error(py, solver, &error);
            // The message says the previous policy is kept, and where.
            let _ = err.value(py).setattr("tick", tick);
            let _ = err.value(py).setattr(
                "args",
                (format!("tick {tick}: {solver}: {error} (the previous policy is kept)"),),
            );
            err
        }
        other => PyValueError::new_err(other.to_string()),
    }
}

#[pymethods]
impl PyMpc {
    /// The receding horizon over `problem` (the plan), warm-started at the
    /// first tick from `init_xs`, `init_us` (the plan's trajectory: `T + 1`
    /// states and `T` controls; the problem's initial guess where not
    /// given, usually a solver's solution of the whole plan), with a window
    /// of `horizon` knots, at most `max_iter` iterations per tick, a
    /// wall-time budget per tick of `time_budget` seconds (None: none) and
    /// `solver` (`"fddp"`, `"ddp"` or `"boxfddp"`) with the problem's
    /// settings. A setting out of range (a window longer than the plan, no
    /// iteration, a budget of zero, a plan with impulse knots) raises
    /// `ValueError`.
    #[new]
    // Python's keyword arguments, one per setting.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (problem, init_xs=None, init_us=None, horizon=100, max_iter=1, time_budget=None, solver="fddp"))]
    fn new(
        py: Python<'_>,
        problem: &PyProblem,
        init_xs: Option<&Bound<'_, PyAny>>,
        init_us: Option<&Bound<'_, PyAny>>,
        horizon: usize,
        max_iter: usize,
        time_budget: Option<f64>,
        solver: &str,
    ) -> PyResult<Self> {
        let (choice, name) = match solver {
            "fddp" => (SolverChoice::Fddp, "FDDP"),
            "ddp" => (SolverChoice::Ddp, "DDP"),
            "boxfddp" => (SolverChoice::BoxFddp, "BoxFDDP"),
            other => {
                return Err(PyValueError::new_err(format!(
                    "solver = {other:?}: expected \"fddp\", \"ddp\" or \"boxfddp\""
                )))
            }
        };
        let time_budget = match time_budget {
            None => None,
            Some(b) if b.is_finite() && b > 0.0 => Some(Duration::from_secs_f64(b)),
            Some(b) => {
                return Err(PyValueError::new_err(format!(
                    "time_budget = {b}: a tick needs a positive, finite budget in seconds (None: no limit)"
                )))
            }
        };
        let plan = problem.shooting();
        problem.check_raised()?;
        let (gx, gu) = problem.guess();
        let (t, nx) = (plan.horizon(), plan.nx());
        let xs = match init_xs {
            Some(xs) if !xs.is_none() => convert::trajectory("init_xs", xs, t + 1, |_| nx)?,
            _ => gx,
        };
        let us = match init_us {
            Some(us) if !us.is_none() => convert::trajectory("init_us", us, t, |k| plan.node(k).nu())?,
            _ => gu,
        };
        let settings = MpcSettings {
            horizon,
            max_iter,
            time_budget,
        };
        let options = problem.options();
        let mpc = Mpc::new(plan, (&xs, &us), choice, options, &settings).map_err(|e| mpc_error(py, name, e))?;
        Ok(Self {
            inner: Mutex::new(mpc),
            solver: name,
            raised: problem.raised.clone(),
            python_models: problem.python_models,
        })
    }

    /// Moves the window to knot `t` (≥ the current tick) and solves it from
    /// the measured state `x`, warm-started from the last solution shifted.
    /// Returns the tick's report (`tick`, `iterations`, `cost`, `stop`,
    /// `converged`, `timed_out`, `seconds`). A failed solve raises its
    /// `crocus.SolverError` (attribute `tick`), and the policy stays the
    /// last good one, shifted to `t`. The GIL is released while it solves.
    fn step<'py>(&self, py: Python<'py>, t: usize, x: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let mut guard = self.lock();
        let mpc: &mut Mpc = &mut guard;
        let nx = mpc.solver().problem().nx();
        let x = convert::vector("x", x, nx)?;
        let result = if self.python_models {
            mpc.step(t, &x)
        } else {
            py.detach(|| mpc.step(t, &x))
        };
        if let Some(e) = self.raised.lock().unwrap_or_else(|e| e.into_inner()).take() {
            return Err(e);
        }
        let report = result.map_err(|e| mpc_error(py, self.solver, e))?;
        report_dict(py, &report)
    }

    /// The plan's knot the window starts at.
    #[getter]
    fn tick(&self) -> usize {
        self.lock().tick()
    }

    /// The window's running knots `N`.
    #[getter]
    fn horizon(&self) -> usize {
        self.lock().horizon()
    }

    /// The policy's states `x̄_0 … x̄_N` (index 0: the coming knot).
    #[getter]
    fn xs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list1(py, self.lock().policy().xs)
    }

    /// The policy's feed-forward controls `ū_0 … ū_{N−1}`.
    #[getter]
    fn us<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list1(py, self.lock().policy().us)
    }

    /// The policy's feedback gains `K_0 … K_{N−1}` (`nu × ndx`): the law
    /// `u = ū_i − K_i (x ⊖ x̄_i)`.
    #[getter(K)]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        convert::list2(py, self.lock().policy().gains)
    }

    fn __repr__(&self) -> String {
        let m = self.lock();
        format!(
            "crocus.MPC({}, horizon={}, tick={})",
            self.solver,
            m.horizon(),
            m.tick()
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMpc>()
}
