//! The paper's experiments from Python: `crocus.run_experiment(path, ...)`,
//! as `crocus experiment FILE --out DIR` runs them.

use std::path::PathBuf;

use crocus::experiment::{run_file_with, ExperimentError, RunOptions};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;

/// Runs the experiment file `path` (problems/experiments/) as `crocus
/// experiment` does, writing its table, `summary.json` and figures into
/// `out` (a new temporary directory if not given); `samples` and `seed`
/// override the file's (Monte Carlo studies). Returns a dict: `summary`
/// (the parsed `summary.json`), `table` (Markdown), `files` and `out`. The
/// GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (path, out=None, samples=None, seed=None))]
fn run_experiment<'py>(
    py: Python<'py>,
    path: &Bound<'_, PyAny>,
    out: Option<&Bound<'_, PyAny>>,
    samples: Option<usize>,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let path = PathBuf::from(path.str()?.to_string());
    if !path.is_file() {
        return Err(PyFileNotFoundError::new_err(format!(
            "{}: no such experiment file",
            path.display()
        )));
    }
    let out = match out {
        Some(o) => PathBuf::from(o.str()?.to_string()),
        None => PathBuf::from(
            py.import("tempfile")?
                .call_method1("mkdtemp", ("", "crocus-experiment-"))?
                .str()?
                .to_string(),
        ),
    };
    if samples == Some(0) {
        return Err(PyValueError::new_err("samples = 0: a study needs at least one sample"));
    }
    let options = RunOptions {
        samples,
        seed,
        ..RunOptions::default()
    };
    let outcome = py
        .detach(|| run_file_with(&path, &out, &options))
        .map_err(|e| match &e {
            ExperimentError::Spec(s) => errors::spec_error(py, s),
            ExperimentError::Usage(m) => PyValueError::new_err(m.clone()),
            _ => errors::CrocusError::new_err(e.to_string()),
        })?;
    let d = PyDict::new(py);
    let summary = py
        .import("json")?
        .call_method1("loads", (outcome.summary.to_string(),))?;
    d.set_item("summary", summary)?;
    d.set_item("table", outcome.table)?;
    d.set_item(
        "files",
        outcome
            .files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("out", out.display().to_string())?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_experiment, m)?)?;
    Ok(())
}
