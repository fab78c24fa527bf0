//! Solvers: `crocus.DDP(problem)`, `FDDP`, `BoxFDDP`, `SQP`, all
//! `crocus.Solver`s with Crocoddyl's interface (`solve(init_xs, init_us,
//! max_iter, is_feasible)`, then `xs`, `us`, `K`, `k`, `cost`, `stop`, `iter`).

use std::sync::{Arc, Mutex, MutexGuard};

use crocus::solver::{
    Callback, IterationRecord, SolveReport, SolveStatus, Solver, SolverChoice, SolverOptions, SqpSettings, Verbose,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::errors;
use crate::model::Raised;
use crate::problem::PyProblem;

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
        let result = py.detach(|| solver.solve_from(&xs, &us, feasible));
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
    fn solve(
        &self,
        py: Python<'_>,
        init_xs: Option<&Bound<'_, PyAny>>,
        init_us: Option<&Bound<'_, PyAny>>,
        max_iter: Option<usize>,
        is_feasible: bool,
    ) -> PyResult<bool> {
        let (xs, us) = {
            let mut s = self.lock();
            if let Some(m) = max_iter {
                s.options_mut().max_iter = m;
            }
            let p = s.problem();
            let (t, nx) = (p.horizon(), p.nx());
            let (gx, gu) = p.zero_trajectory();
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

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySolver>()?;
    m.add_class::<PyDdp>()?;
    m.add_class::<PyFddp>()?;
    m.add_class::<PyBoxFddp>()?;
    m.add_class::<PySqp>()?;
    Ok(())
}
