//! Python values and the position-carrying YAML tree of problem files:
//! the parameters of a YAML model phase to Python (keyword arguments of a
//! registered model), and a Python dict to a tree (a `solver.noise` section
//! given as `RiskSensitive(noise=…)`).

use crocus::dsl::tree::{Key, Node, Pos, Value};
use numpy::PyUntypedArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::IntoPyObjectExt;

/// A YAML value as Python: None, bool, int, float, str, list, dict.
pub fn to_python(py: Python<'_>, n: &Node) -> PyResult<Py<PyAny>> {
    match &n.value {
        Value::Null => Ok(py.None()),
        Value::Bool(b) => b.into_py_any(py),
        Value::Int(i) => i.into_py_any(py),
        Value::Float(x) => x.into_py_any(py),
        Value::Str(s) => s.into_py_any(py),
        Value::Seq(items) => {
            let l = PyList::empty(py);
            for i in items {
                l.append(to_python(py, i)?)?;
            }
            l.into_py_any(py)
        }
        Value::Map(entries) => {
            let d = PyDict::new(py);
            for (k, v) in entries {
                d.set_item(&k.name, to_python(py, v)?)?;
            }
            d.into_py_any(py)
        }
    }
}

/// A Python value as a tree (no positions): None, bool, int, float, str,
/// lists and tuples, numpy arrays (as nested lists), dicts with str keys.
/// `what` names the value in errors (`noise['process']`).
pub fn to_node(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Node> {
    let value = if obj.is_none() {
        Value::Null
    } else if obj.is_instance_of::<PyBool>() {
        Value::Bool(obj.extract()?)
    } else if obj.is_instance_of::<PyInt>() {
        Value::Int(
            obj.extract()
                .map_err(|_| PyValueError::new_err(format!("{what}: the integer {obj} is too large")))?,
        )
    } else if obj.is_instance_of::<PyFloat>() {
        Value::Float(obj.extract()?)
    } else if obj.is_instance_of::<PyString>() {
        Value::Str(obj.extract()?)
    } else if obj.is_instance_of::<PyUntypedArray>() {
        // A numpy array: its nested lists (a 0-d array: its number).
        return to_node(what, &obj.call_method0("tolist")?);
    } else if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            items.push(to_node(&format!("{what}[{i}]"), &item?)?);
        }
        Value::Seq(items)
    } else if let Ok(d) = obj.cast::<PyDict>() {
        let mut entries = Vec::new();
        for (k, v) in d.iter() {
            let Ok(name) = k.extract::<String>() else {
                return Err(PyValueError::new_err(format!("{what}: the key {k:?} is not a string")));
            };
            let node = to_node(&format!("{what}['{name}']"), &v)?;
            entries.push((Key::new(name, Pos::default()), node));
        }
        Value::Map(entries)
    } else if let Ok(x) = obj.extract::<f64>() {
        // numpy scalars and other numbers.
        Value::Float(x)
    } else {
        return Err(PyValueError::new_err(format!(
            "{what}: expected a number, a string, a list or a dict, got a value of type {}",
            obj.get_type().name()?
        )));
    };
    Ok(Node {
        value,
        pos: Pos::default(),
    })
}
