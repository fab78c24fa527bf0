//! Python action models that problem files name: `register_model("name",
//! Model)` makes `model: {type: name, a: 1, b: 2}` in a YAML phase build
//! `Model(a=1, b=2)` when the file is loaded from Python.
//!
//! The registrations are the module's (one list per interpreter). A load
//! builds crocus's [`Registry`] of the built-in models and one builder per
//! registered Python model; a builder calls the Python factory with the
//! phase's parameters as keyword arguments and wraps the model it returns
//! ([`PyActionModel`]). Its errors are problem-file errors at the model's
//! parameters, with the Python exception as their cause.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use crocus::dsl::tree::{TreeError, Value};
use crocus::dsl::Registry;
use crocus::problem::KnotModel;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyCFunction, PyDict, PyTuple};

use crate::model::{PyActionModel, Raised};
use crate::tree::to_python;

/// A registered Python model: its name, description and factory.
struct Entry {
    name: String,
    description: String,
    factory: Py<PyAny>,
}

/// The Python models registered so far (in order).
static MODELS: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

fn models() -> std::sync::MutexGuard<'static, Vec<Entry>> {
    MODELS.lock().unwrap_or_else(|e| e.into_inner())
}

/// What a load built with Python models: the registry, and what its
/// builders leave behind.
pub struct PythonModels {
    pub registry: Registry,
    /// The first exception a factory or a model raised.
    pub raised: Raised,
    /// Whether a Python model was built (the problem then runs on the calling thread).
    pub used: Arc<AtomicBool>,
}

impl PythonModels {
    /// The built-in models and the registered Python ones.
    pub fn new(py: Python<'_>) -> Self {
        let mut registry = Registry::with_builtins();
        let raised = Raised::default();
        let used = Arc::new(AtomicBool::new(false));
        for e in models().iter() {
            let factory = Arc::new(e.factory.clone_ref(py));
            let (raised, used, name) = (raised.clone(), used.clone(), e.name.clone());
            registry.register(&e.name, &e.description, move |args| {
                let model = Python::attach(|py| -> PyResult<PyActionModel> {
                    let kwargs = PyDict::new(py);
                    if let Value::Map(entries) = &args.params.value {
                        for (k, v) in entries {
                            kwargs.set_item(&k.name, to_python(py, v)?)?;
                        }
                    }
                    let obj = factory.bind(py).call((), Some(&kwargs))?;
                    PyActionModel::new(&obj, raised.clone())
                });
                match model {
                    Ok(m) => {
                        used.store(true, Ordering::Relaxed);
                        Ok(KnotModel::new(Arc::new(m)))
                    }
                    Err(e) => {
                        let message =
                            Python::attach(|py| format!("model '{name}' (a Python model): {}", describe(py, &e)));
                        let mut r = raised.lock().unwrap_or_else(|e| e.into_inner());
                        if r.is_none() {
                            *r = Some(e);
                        }
                        Err(TreeError {
                            pos: args.pos(),
                            message,
                        })
                    }
                }
            });
        }
        Self { registry, raised, used }
    }

    /// Whether a Python model was built.
    pub fn used(&self) -> bool {
        self.used.load(Ordering::Relaxed)
    }

    /// The exception a factory or model raised, taken.
    pub fn take_raised(&self) -> Option<PyErr> {
        self.raised.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

/// `TypeError: …`: an exception in one line.
fn describe(py: Python<'_>, e: &PyErr) -> String {
    let kind = e
        .get_type(py)
        .name()
        .map_or_else(|_| "Exception".to_string(), |n| n.to_string());
    format!("{kind}: {}", e.value(py))
}

/// Registers a Python action model under `name`, for problem files loaded
/// from Python: a phase `model: {type: name, a: 1, b: [2, 3]}` builds its
/// model as `factory(a=1, b=[2, 3])` (one model per phase, one data per
/// knot). `factory` is usually the `crocus.ActionModel` subclass itself;
/// `description` defaults to the first line of its docstring. Registering a
/// name again replaces it; the built-in names (`unicycle`, `lqr`, `linear`,
/// `cartpole`) cannot be taken. Without `factory` it returns a decorator:
/// `@crocus.register_model("name")` above the class.
#[pyfunction]
#[pyo3(signature = (name, factory=None, description=None))]
pub fn register_model<'py>(
    py: Python<'py>,
    name: &str,
    factory: Option<Bound<'py, PyAny>>,
    description: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    if name.is_empty() || name.chars().any(|c| c.is_whitespace()) {
        return Err(PyValueError::new_err(format!(
            "register_model: the name {name:?} must be a non-empty word (no spaces)"
        )));
    }
    if Registry::with_builtins().get(name).is_some() {
        return Err(PyValueError::new_err(format!(
            "register_model: `{name}` is a built-in model; choose another name"
        )));
    }
    let Some(factory) = factory else {
        // The decorator form: register the decorated class and return it.
        let name = name.to_string();
        let decorator = PyCFunction::new_closure(
            py,
            None,
            Some(c"registers the decorated model under the name given to register_model"),
            move |args: &Bound<'_, PyTuple>, _kwargs| -> PyResult<Py<PyAny>> {
                let py = args.py();
                let f = args.get_item(0)?;
                register_model(py, &name, Some(f.clone()), description.clone())?;
                Ok(f.unbind())
            },
        )?;
        return Ok(decorator.into_any());
    };
    if !factory.is_callable() {
        return Err(PyValueError::new_err(format!(
            "register_model(\"{name}\", …): the factory must be callable (a crocus.ActionModel subclass, \
             or a function returning a model), got {}",
            factory.get_type().name()?
        )));
    }
    let description = match description {
        Some(d) => d,
        None => factory
            .getattr("__doc__")
            .ok()
            .and_then(|d| d.extract::<String>().ok())
            .and_then(|d| d.trim().lines().next().map(str::to_string))
            .unwrap_or_else(|| "a Python action model".to_string()),
    };
    let mut list = models();
    list.retain(|e| e.name != name);
    list.push(Entry {
        name: name.to_string(),
        description,
        factory: factory.clone().unbind(),
    });
    Ok(factory)
}

/// The models a problem file can name from Python: `{name: description}`,
/// the built-in ones first, then those of `register_model`.
#[pyfunction]
pub fn registered_models(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (n, desc) in PythonModels::new(py).registry.describe() {
        d.set_item(n, desc)?;
    }
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(register_model, m)?)?;
    m.add_function(wrap_pyfunction!(registered_models, m)?)?;
    Ok(())
}
