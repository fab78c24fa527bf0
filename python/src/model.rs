//! Action models written in Python, used in shooting problems with the Rust
//! solvers: a subclass of `crocus.ActionModel` (python/crocus/action.py)
//! implements `calc(data, x, u)` and `calc_diff(data, x, u)` on numpy arrays,
//! as in Crocoddyl's `ActionModelAbstract`.
//!
//! Each knot owns one Python data object (`model.create_data()`); a call
//! copies `x`, `u` into numpy arrays, calls the model with the GIL held, and
//! copies the outputs back, checking their shapes and finiteness. A Python
//! exception, or a bad output, cannot unwind through the solver: it is kept,
//! the knot's cost becomes NaN (which stops the solver with a typed error),
//! and the call that started the solve raises the kept exception instead.

use std::sync::{Arc, Mutex};

use crocus::action::numdiff::NumDiff;
use crocus::action::{ActionData, ActionModel};
use crocus::linalg::Mat;
use crocus::problem::ShootingProblem;
use crocus::state::{State, StateVector};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert;

/// The first exception a Python model raised during a call from Rust.
pub type Raised = Arc<Mutex<Option<PyErr>>>;

/// A Python action model behind crocus's [`ActionModel`].
pub struct PyActionModel {
    obj: Py<PyAny>,
    /// Its bound methods `calc`, `calc_diff`, `calc_terminal`, `calc_diff_terminal`.
    methods: [Py<PyAny>; 4],
    state: StateVector,
    nu: usize,
    name: String,
    raised: Raised,
}

impl PyActionModel {
    /// Wraps the `crocus.ActionModel` instance `obj` (its `nx`, `nu`).
    pub fn new(obj: &Bound<'_, PyAny>, raised: Raised) -> PyResult<Self> {
        let nx: usize = obj.getattr("nx").and_then(|v| v.extract()).map_err(|_| {
            PyValueError::new_err("an action model needs `nx` (call crocus.ActionModel.__init__(self, nx, nu))")
        })?;
        let nu: usize = obj.getattr("nu").and_then(|v| v.extract()).map_err(|_| {
            PyValueError::new_err("an action model needs `nu` (call crocus.ActionModel.__init__(self, nx, nu))")
        })?;
        if nx == 0 {
            return Err(PyValueError::new_err("an action model needs nx ≥ 1"));
        }
        for m in ["calc", "calc_diff", "create_data"] {
            if !obj.getattr(m).is_ok_and(|f| f.is_callable()) {
                return Err(PyValueError::new_err(format!(
                    "{}: an action model needs a `{m}` method (subclass crocus.ActionModel)",
                    obj.get_type().name()?
                )));
            }
        }
        let name = obj.get_type().name()?.to_string();
        let method = |m: &str| obj.getattr(m).map(Bound::unbind);
        Ok(Self {
            methods: [
                method("calc")?,
                method("calc_diff")?,
                method("calc_terminal")?,
                method("calc_diff_terminal")?,
            ],
            obj: obj.clone().unbind(),
            state: StateVector::new(nx),
            nu,
            name,
            raised,
        })
    }

    /// Runs `f` with the GIL; an error is kept (the first one) and the knot's cost set to NaN.
    fn call(&self, d: &mut ActionData, f: impl FnOnce(Python<'_>, &mut ActionData) -> PyResult<()>) {
        Python::attach(|py| {
            if let Err(e) = f(py, d) {
                d.cost = f64::NAN;
                let mut r = self.raised.lock().unwrap_or_else(|e| e.into_inner());
                if r.is_none() {
                    *r = Some(e);
                }
            }
        });
    }

    /// Calls method `k` of [`Self::methods`] on the knot's data with `x` (and `u`),
    /// copied into the knot's own arrays.
    fn run(&self, py: Python<'_>, w: &Knot, k: usize, x: &[f64], u: Option<&[f64]>) -> PyResult<()> {
        let xa = w.x.bind(py);
        xa.readwrite().as_slice_mut()?.copy_from_slice(x);
        let f = self.methods[k].bind(py);
        match u {
            Some(u) => {
                let ua = w.u.bind(py);
                ua.readwrite().as_slice_mut()?.copy_from_slice(u);
                f.call1((w.data.bind(py), xa, ua))?
            }
            None => f.call1((w.data.bind(py), xa))?,
        };
        Ok(())
    }
}

/// A knot's Python data object and the arrays its `x`, `u` are passed in.
pub struct Knot {
    data: Py<PyAny>,
    x: Py<PyArray1<f64>>,
    u: Py<PyArray1<f64>>,
}

/// A vector attribute `name` of the data object, checked and copied into `out`.
/// (Attribute names are interned strings: a call does not allocate them.)
fn read_vector(data: &Bound<'_, PyAny>, model: &str, name: &Bound<'_, PyString>, out: &mut [f64]) -> PyResult<()> {
    let obj = data.getattr(name)?;
    // The fast path: a contiguous float64 array of the right length, finite.
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if let Ok(r) = a.try_readonly() {
            if let Ok(v) = r.as_slice() {
                if v.len() == out.len() && v.iter().all(|x| x.is_finite()) {
                    out.copy_from_slice(v);
                    return Ok(());
                }
            }
        }
    }
    let v = convert::vector(&format!("{model}: data.{name}"), &obj, out.len())?;
    out.copy_from_slice(&v);
    Ok(())
}

/// A matrix attribute `name` of the data object, checked and copied into `out`.
fn read_matrix(data: &Bound<'_, PyAny>, model: &str, name: &Bound<'_, PyString>, out: &mut Mat<f64>) -> PyResult<()> {
    let (r, c) = (out.nrows(), out.ncols());
    let obj = data.getattr(name)?;
    // The fast path: a C-contiguous float64 array of the right shape, finite.
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        if let Ok(ro) = a.try_readonly() {
            if ro.shape() == [r, c] {
                if let Ok(v) = ro.as_slice() {
                    if v.iter().all(|x| x.is_finite()) {
                        // C order: row i is v[i c .. (i + 1) c].
                        for i in 0..r {
                            for j in 0..c {
                                out[(i, j)] = v[i * c + j];
                            }
                        }
                        return Ok(());
                    }
                }
            }
        }
    }
    let what = || format!("{model}: data.{name}");
    let arr: PyReadonlyArray2<'_, f64> = obj
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{}: expected a float64 array of shape ({r}, {c})", what())))?;
    if arr.shape() != [r, c] {
        return Err(PyValueError::new_err(format!(
            "{}: expected shape ({r}, {c}), got {:?}",
            what(),
            arr.shape()
        )));
    }
    let view = arr.as_array();
    for i in 0..r {
        for j in 0..c {
            let v = view[(i, j)];
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "{}[{i}, {j}] is {v}, not a finite number",
                    what()
                )));
            }
            out[(i, j)] = v;
        }
    }
    Ok(())
}

fn read_cost(data: &Bound<'_, PyAny>, model: &str) -> PyResult<f64> {
    let c: f64 = data
        .getattr(intern!(data.py(), "cost"))?
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{model}: data.cost must be a number")))?;
    if !c.is_finite() {
        return Err(PyValueError::new_err(format!(
            "{model}: data.cost is {c}, not a finite number"
        )));
    }
    Ok(c)
}

impl ActionModel for PyActionModel {
    type Workspace = Knot;

    fn state(&self) -> &dyn State {
        &self.state
    }
    fn nu(&self) -> usize {
        self.nu
    }
    fn name(&self) -> &str {
        &self.name
    }

    fn create_workspace(&self) -> Knot {
        Python::attach(|py| {
            let data = match self.obj.call_method0(py, "create_data") {
                Ok(d) => d,
                Err(e) => {
                    let mut r = self.raised.lock().unwrap_or_else(|e| e.into_inner());
                    if r.is_none() {
                        *r = Some(e);
                    }
                    py.None()
                }
            };
            Knot {
                data,
                x: PyArray1::zeros(py, self.state.nx(), false).unbind(),
                u: PyArray1::zeros(py, self.nu, false).unbind(),
            }
        })
    }

    fn calc(&self, d: &mut ActionData, w: &mut Knot, x: &[f64], u: &[f64]) {
        self.call(d, |py, d| {
            self.run(py, w, 0, x, Some(u))?;
            let data = w.data.bind(py);
            read_vector(data, &self.name, intern!(py, "xnext"), &mut d.xnext)?;
            d.cost = read_cost(data, &self.name)?;
            Ok(())
        });
    }

    fn calc_diff(&self, d: &mut ActionData, w: &mut Knot, x: &[f64], u: &[f64]) {
        self.call(d, |py, d| {
            self.run(py, w, 1, x, Some(u))?;
            let data = w.data.bind(py);
            let n = &self.name;
            read_matrix(data, n, intern!(py, "Fx"), &mut d.Fx)?;
            read_matrix(data, n, intern!(py, "Fu"), &mut d.Fu)?;
            read_vector(data, n, intern!(py, "Lx"), &mut d.Lx)?;
            read_vector(data, n, intern!(py, "Lu"), &mut d.Lu)?;
            read_matrix(data, n, intern!(py, "Lxx"), &mut d.Lxx)?;
            read_matrix(data, n, intern!(py, "Lxu"), &mut d.Lxu)?;
            read_matrix(data, n, intern!(py, "Luu"), &mut d.Luu)?;
            Ok(())
        });
    }

    fn calc_terminal(&self, d: &mut ActionData, w: &mut Knot, x: &[f64]) {
        self.call(d, |py, d| {
            self.run(py, w, 2, x, None)?;
            d.cost = read_cost(w.data.bind(py), &self.name)?;
            d.xnext.copy_from_slice(x);
            Ok(())
        });
    }

    fn calc_diff_terminal(&self, d: &mut ActionData, w: &mut Knot, x: &[f64]) {
        self.call(d, |py, d| {
            self.run(py, w, 3, x, None)?;
            let data = w.data.bind(py);
            read_vector(data, &self.name, intern!(py, "Lx"), &mut d.Lx)?;
            read_matrix(data, &self.name, intern!(py, "Lxx"), &mut d.Lxx)?;
            Ok(())
        });
    }
}

/// A shooting problem of Python (or any) action models: `T` running models
/// and a terminal one from `x0`, as Crocoddyl's `ShootingProblem(x0,
/// running_models, terminal_model)`. Evaluated on the calling thread (the
/// models need the GIL).
pub fn shooting_problem(
    py: Python<'_>,
    x0: &Bound<'_, PyAny>,
    running: &Bound<'_, PyAny>,
    terminal: &Bound<'_, PyAny>,
    raised: &Raised,
) -> PyResult<ShootingProblem> {
    let n = running.len()?;
    let mut models: Vec<(Py<PyAny>, Arc<PyActionModel>)> = Vec::new();
    let mut knot = |obj: Bound<'_, PyAny>| -> PyResult<Arc<PyActionModel>> {
        // One Rust model per Python object, shared by the knots that use it.
        if let Some((_, m)) = models.iter().find(|(o, _)| o.bind(py).is(&obj)) {
            return Ok(m.clone());
        }
        let m = Arc::new(PyActionModel::new(&obj, raised.clone())?);
        models.push((obj.unbind(), m.clone()));
        Ok(m)
    };
    let terminal = knot(terminal.clone())?;
    let nx = terminal.state.nx();
    let x0 = convert::vector("x0", x0, nx)?;
    let mut b = ShootingProblem::builder(x0);
    for t in 0..n {
        let m = knot(running.get_item(t)?)?;
        if m.state.nx() != nx {
            return Err(PyValueError::new_err(format!(
                "running_models[{t}] ({}) has nx = {}, the terminal model {nx}",
                m.name,
                m.state.nx()
            )));
        }
        b = b.running(m);
    }
    let mut p = b
        .terminal(terminal)
        .map_err(|e| PyValueError::new_err(format!("ShootingProblem: {e}")))?;
    p.set_parallel(false);
    if let Some(e) = raised.lock().unwrap_or_else(|e| e.into_inner()).take() {
        return Err(e);
    }
    Ok(p)
}

/// Compares a model's `calc_diff` with finite differences of its `calc` at
/// `(x, u)` (crocus's `NumDiff`: central differences with step ε^{1/3} for
/// first derivatives, the four-point formula with ε^{1/4} for the cost's
/// Hessian) and returns each derivative's largest absolute error: `Fx`, `Fu`,
/// `Lx`, `Lu`, `Lxx`, `Lxu`, `Luu` at the running knot, `terminal Lx` and
/// `terminal Lxx` at the terminal one. Right derivatives give about 1e-8 or
/// less on a well-scaled model.
#[pyfunction]
fn check_derivatives<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let raised = Raised::default();
    let m = PyActionModel::new(model, raised.clone())?;
    let x = convert::vector("x", x, m.state.nx())?;
    let u = convert::vector("u", u, m.nu)?;
    let errors = NumDiff::new(m).errors(&x, &u);
    if let Some(e) = raised.lock().unwrap_or_else(|e| e.into_inner()).take() {
        return Err(e);
    }
    let d = PyDict::new(py);
    for (name, e) in errors.named() {
        d.set_item(name, e)?;
    }
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_derivatives, m)?)?;
    Ok(())
}
