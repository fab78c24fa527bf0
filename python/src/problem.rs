//! Problems: `load_problem(path | name)`, the bundled registry, and a
//! problem's sizes, initial state, costs and derivatives at a trajectory.

use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

use crocus::dsl::spec::SolverKind;
use crocus::dsl::{Document, Guess, NoiseTarget, Problem, ProblemNoise};
use crocus::problem::ShootingProblem;
use crocus::solver::{SolverOptions, SqpSettings};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::errors;
use crate::model::Raised;

/// An optimal-control problem: a problem file (or a bundled problem) built.
///
/// `T` running knots and a terminal one; `x0` the initial state; `calc` and
/// `calc_diff` evaluate it at a trajectory; `solve()` solves it as
/// `crocus solve` does (the file's solver, settings and initial guess).
#[pyclass(name = "Problem", module = "crocus", frozen)]
pub struct PyProblem {
    inner: Mutex<ShootingProblem>,
    name: String,
    /// Where it came from (a path, or `bundled:NAME`).
    pub(crate) source: String,
    /// The initial guess `(xs, us)` of the file or the bundled problem.
    guess: Option<Guess>,
    /// The solver that `solve()` uses: the file's, or FDDP with Crocoddyl's settings.
    kind: SolverKind,
    options: SolverOptions,
    sqp: SqpSettings,
    /// The first exception a Python action model of the problem raised.
    pub(crate) raised: Raised,
    /// The file's `solver.noise` section (the risk-sensitive solver's noise).
    pub(crate) noise: Option<ProblemNoise>,
    /// What the simulator needs of a problem file with a robot.
    pub(crate) robot: Option<Arc<RobotPlay>>,
    /// Whether some knots are Python models (evaluated on the calling thread).
    pub(crate) python_models: bool,
    /// What a noise given to `RiskSensitive(noise=…)` is built against (a
    /// file's robot, phases and solver settings; `None`: a plain problem).
    noise_target: Option<NoiseTarget>,
}

/// A problem file's robot, contact frames and knot durations: what
/// `crocus.simulate` plays a solution with.
pub struct RobotPlay {
    pub model: Arc<crocus::multibody::Model>,
    /// Every frame in contact in some phase (sorted).
    pub feet: Vec<String>,
    /// The frames in stance at the first knot.
    pub stance: Vec<String>,
    pub durations: Vec<f64>,
}

impl PyProblem {
    /// Raises the exception a Python model kept during the last call, if any.
    pub(crate) fn check_raised(&self) -> PyResult<()> {
        match self.raised.lock().unwrap_or_else(|e| e.into_inner()).take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, ShootingProblem> {
        // A panic while holding the lock leaves the problem as it was between calls.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A copy of the shooting problem (shared models, new data).
    pub(crate) fn shooting(&self) -> ShootingProblem {
        self.lock().clone()
    }

    /// The problem's initial guess `(xs, us)`: the file's, or the cold start.
    pub(crate) fn guess(&self) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        self.guess.clone().unwrap_or_else(|| self.lock().zero_trajectory())
    }

    fn from_file(built: Problem, source: String) -> Self {
        let (options, sqp) = (built.solver_options(), built.sqp_settings());
        let robot = match (&built.model, built.knot_durations()) {
            (Some(model), Some(durations)) => {
                let mut feet: Vec<String> = built.phases.iter().flat_map(|p| p.contacts.iter().cloned()).collect();
                feet.sort();
                feet.dedup();
                let stance = built.phases.first().map(|p| p.contacts.clone()).unwrap_or_default();
                Some(Arc::new(RobotPlay {
                    model: model.clone(),
                    feet,
                    stance,
                    durations,
                }))
            }
            _ => None,
        };
        let noise_target = Some(built.noise_target());
        let Problem {
            name,
            problem,
            solver,
            guess,
            noise,
            ..
        } = built;
        Self {
            inner: Mutex::new(problem),
            name,
            source,
            guess,
            kind: solver.kind.value,
            options,
            sqp,
            raised: Raised::default(),
            noise,
            robot,
            python_models: false,
            noise_target,
        }
    }

    /// What a noise given as a dict is built against: the file's robot,
    /// phases and solver settings, or (other problems) the sizes alone.
    pub(crate) fn noise_target(&self) -> NoiseTarget {
        match &self.noise_target {
            Some(t) => t.clone(),
            None => {
                let (xs, _) = self.guess();
                let p = self.lock();
                NoiseTarget::plain(p.horizon(), p.ndx(), xs)
            }
        }
    }

    /// The file's solver settings (Crocoddyl's defaults for a bundled problem).
    pub(crate) fn options(&self) -> SolverOptions {
        self.options.clone()
    }
}

/// Checked `(xs, us)` for `p`: `T + 1` states of `nx`, `T` controls of each knot's `nu`.
pub(crate) fn xs_us(p: &ShootingProblem, xs: &Bound<'_, PyAny>, us: &Bound<'_, PyAny>) -> PyResult<Guess> {
    let t = p.horizon();
    let xs = convert::trajectory("xs", xs, t + 1, |_| p.nx())?;
    let us = convert::trajectory("us", us, t, |k| p.node(k).nu())?;
    Ok((xs, us))
}

#[pymethods]
impl PyProblem {
    /// The problem's name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// The number of running knots.
    #[getter(T)]
    fn horizon(&self) -> usize {
        self.lock().horizon()
    }

    /// The state dimension.
    #[getter]
    fn nx(&self) -> usize {
        self.lock().nx()
    }

    /// The tangent dimension.
    #[getter]
    fn ndx(&self) -> usize {
        self.lock().ndx()
    }

    /// The control dimension of each running knot.
    #[getter]
    fn nu(&self) -> Vec<usize> {
        let p = self.lock();
        (0..p.horizon()).map(|k| p.node(k).nu()).collect()
    }

    /// The initial state (a copy; assign to change it).
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        convert::array1(py, self.lock().x0())
    }

    #[setter]
    fn set_x0(&self, x0: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut p = self.lock();
        let x0 = convert::vector("x0", x0, p.nx())?;
        p.set_x0(&x0).map_err(|e| PyValueError::new_err(format!("x0: {e}")))
    }

    /// Whether the knots are evaluated on crocus's thread pool (default
    /// True); False keeps a solve on the calling thread, for running several
    /// in Python threads.
    #[getter]
    fn parallel(&self) -> bool {
        self.lock().parallel()
    }

    #[setter]
    fn set_parallel(&self, parallel: bool) -> PyResult<()> {
        if parallel && self.python_models {
            return Err(PyValueError::new_err(
                "parallel = True: this problem has Python action models, which run on the calling thread",
            ));
        }
        self.lock().set_parallel(parallel);
        Ok(())
    }

    /// The names of the knots' models (`T + 1`, the terminal last).
    #[getter]
    fn knot_names(&self) -> Vec<String> {
        let p = self.lock();
        let t = p.horizon();
        (0..t)
            .map(|k| p.node(k).name().to_string())
            .chain(std::iter::once(p.terminal().name().to_string()))
            .collect()
    }

    /// The file's initial guess `(xs, us)` as lists of arrays (the cold
    /// start, zero states and controls, if the file gives none).
    fn initial_guess<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyList>)> {
        let (xs, us) = self.guess();
        Ok((convert::list1(py, &xs)?, convert::list1(py, &us)?))
    }

    /// The total cost at `(xs, us)`: `Σ_t ℓ_t(x_t, u_t) + ℓ_T(x_T)`.
    fn calc(&self, py: Python<'_>, xs: &Bound<'_, PyAny>, us: &Bound<'_, PyAny>) -> PyResult<f64> {
        let mut p = self.lock();
        let (xs, us) = xs_us(&p, xs, us)?;
        let problem = &mut *p;
        let cost = py.detach(|| problem.calc(&xs, &us));
        self.check_raised()?;
        Ok(cost)
    }

    /// Each knot's cost at `(xs, us)` (`T + 1` numbers, the terminal last).
    fn costs<'py>(
        &self,
        py: Python<'py>,
        xs: &Bound<'_, PyAny>,
        us: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let mut p = self.lock();
        let (xs, us) = xs_us(&p, xs, us)?;
        let problem = &mut *p;
        py.detach(|| problem.calc(&xs, &us));
        self.check_raised()?;
        let t = problem.horizon();
        let c: Vec<f64> = (0..t)
            .map(|k| problem.node(k).data().cost)
            .chain(std::iter::once(problem.terminal().data().cost))
            .collect();
        Ok(convert::array1(py, &c))
    }

    /// `calc`, then the derivatives at `(xs, us)`: a list of `T + 1` dicts with `Fx`,
    /// `Fu` (the running knots), `Lx`, `Lu`, `Lxx`, `Lxu`, `Luu`, `cost` and
    /// `xnext` (Crocoddyl's names; the terminal knot has `Lx`, `Lxx`, `cost`).
    fn calc_diff<'py>(
        &self,
        py: Python<'py>,
        xs: &Bound<'_, PyAny>,
        us: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyList>> {
        let mut p = self.lock();
        let (xs, us) = xs_us(&p, xs, us)?;
        let problem = &mut *p;
        py.detach(|| {
            problem.calc(&xs, &us);
            problem.calc_diff(&xs, &us)
        });
        self.check_raised()?;
        let t = problem.horizon();
        let out = PyList::empty(py);
        for k in 0..=t {
            let terminal = k == t;
            let d = if terminal {
                problem.terminal().data()
            } else {
                problem.node(k).data()
            };
            let dict = PyDict::new(py);
            dict.set_item("cost", d.cost)?;
            dict.set_item("Lx", convert::array1(py, &d.Lx))?;
            dict.set_item("Lxx", convert::array2(py, &d.Lxx))?;
            if !terminal {
                dict.set_item("xnext", convert::array1(py, &d.xnext))?;
                dict.set_item("Fx", convert::array2(py, &d.Fx))?;
                dict.set_item("Fu", convert::array2(py, &d.Fu))?;
                dict.set_item("Lu", convert::array1(py, &d.Lu))?;
                dict.set_item("Lxu", convert::array2(py, &d.Lxu))?;
                dict.set_item("Luu", convert::array2(py, &d.Luu))?;
            }
            out.append(dict)?;
        }
        Ok(out)
    }

    /// Solves the problem as `crocus solve FILE` does: the file's solver and
    /// settings from the file's initial guess (`max_iter` overrides the
    /// file's). Returns the solver, which holds the solution (`xs`, `us`,
    /// `K`, `k`, `cost`, …). Problems whose solver is `risk_sensitive` are
    /// solved with `crocus.RiskSensitive`.
    #[pyo3(signature = (max_iter=None))]
    fn solve(slf: &Bound<'_, Self>, max_iter: Option<usize>) -> PyResult<Py<crate::solver::PySolver>> {
        let py = slf.py();
        let this = slf.get();
        let Some(choice) = crocus::dsl::plain_choice(this.kind, this.sqp.clone()) else {
            return Err(PyValueError::new_err(format!(
                "{}: the file's solver is risk_sensitive; build it with crocus.RiskSensitive(problem, sigma=...)",
                this.source
            )));
        };
        let mut options = this.options.clone();
        if let Some(m) = max_iter {
            options.max_iter = m;
        }
        let solver = crate::solver::PySolver::build(this, choice, options)?;
        let s = Py::new(py, solver)?;
        s.get().solve(py, None, None, None, false)?;
        Ok(s)
    }

    fn __repr__(&self) -> String {
        let p = self.lock();
        format!(
            "<crocus.Problem '{}' from {}: T = {}, nx = {}, ndx = {}, nu = {}>",
            self.name,
            self.source,
            p.horizon(),
            p.nx(),
            p.ndx(),
            p.nu_max()
        )
    }
}

/// Loads a problem: a YAML problem file (`"problems/solo12/trot.yaml"`), or
/// the name of a bundled problem (`"unicycle"`, see `bundled_problems()`).
/// The file's warnings are issued as Python `UserWarning`s.
#[pyfunction]
fn load_problem(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<PyProblem> {
    let path: String = path.str()?.extract()?;
    if !path.ends_with(".yaml") && !path.ends_with(".yml") && !Path::new(&path).exists() {
        if let Some(b) = crocus::bundled::find(&path) {
            return Ok(bundled(b));
        }
    }
    if !Path::new(&path).is_file() {
        let names: Vec<&str> = crocus::bundled::PROBLEMS.iter().map(|b| b.name).collect();
        return Err(PyFileNotFoundError::new_err(format!(
            "{path}: no such problem file (nor a bundled problem: {})",
            names.join(", ")
        )));
    }
    let models = crate::registry::PythonModels::new(py);
    let built = py.detach(|| Document::read(&path).and_then(|d| d.build_with(&models.registry)));
    let built = match built {
        Ok(b) => b,
        Err(e) => {
            let err = errors::spec_error(py, &e);
            // A Python model's failure: its exception is the cause.
            if let Some(cause) = models.take_raised() {
                err.set_cause(py, Some(cause));
            }
            return Err(err);
        }
    };
    if let Some(e) = models.take_raised() {
        return Err(e);
    }
    let warn = py.import("warnings")?.getattr("warn")?;
    for w in &built.warnings {
        warn.call1((w.as_str(),))?;
    }
    let python_models = models.used();
    let mut p = PyProblem::from_file(built, path);
    if python_models {
        // Python models need the GIL: their knots run on the calling thread.
        p.raised = models.raised.clone();
        p.python_models = true;
        p.lock().set_parallel(false);
    }
    Ok(p)
}

/// A bundled problem, solved by FDDP with Crocoddyl's settings from its guess.
fn bundled(b: &crocus::bundled::Bundled) -> PyProblem {
    let problem = (b.build)();
    let guess = b.guess.map(|g| {
        let (xs, us, _) = g(&problem);
        (xs, us)
    });
    PyProblem {
        inner: Mutex::new(problem),
        name: b.name.to_string(),
        source: format!("bundled:{}", b.name),
        guess,
        kind: SolverKind::Fddp,
        options: SolverOptions::default(),
        sqp: SqpSettings::default(),
        raised: Raised::default(),
        noise: None,
        robot: None,
        python_models: false,
        noise_target: None,
    }
}

/// The problems bundled with crocus, by name: `{name: description}`.
#[pyfunction]
fn bundled_problems(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for b in crocus::bundled::PROBLEMS {
        d.set_item(b.name, b.description)?;
    }
    Ok(d)
}

/// A problem of action models (subclasses of `crocus.ActionModel`, written
/// in Python): `T` running models and a terminal one from `x0`, as
/// Crocoddyl's `ShootingProblem(x0, running_models, terminal_model)`. A model
/// object used at several knots is one model; each knot has its own data
/// (`model.create_data()`). Solved by FDDP by default (`problem.solve()`);
/// evaluated on the calling thread.
#[pyfunction(name = "ShootingProblem")]
fn shooting_problem(
    py: Python<'_>,
    x0: &Bound<'_, PyAny>,
    running_models: &Bound<'_, PyAny>,
    terminal_model: &Bound<'_, PyAny>,
) -> PyResult<PyProblem> {
    let raised = Raised::default();
    let problem = crate::model::shooting_problem(py, x0, running_models, terminal_model, &raised)?;
    Ok(PyProblem {
        name: format!("{} knots of Python models", problem.horizon()),
        inner: Mutex::new(problem),
        source: "crocus.ShootingProblem".into(),
        guess: None,
        kind: SolverKind::Fddp,
        options: SolverOptions::default(),
        sqp: SqpSettings::default(),
        raised,
        noise: None,
        robot: None,
        python_models: true,
        noise_target: None,
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyProblem>()?;
    m.add_function(wrap_pyfunction!(shooting_problem, m)?)?;
    m.add_function(wrap_pyfunction!(load_problem, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_problems, m)?)?;
    Ok(())
}
