//! crocus from Python: the native module `crocus._crocus` (PyO3, CPython's
//! stable ABI from 3.9). The Python package `crocus` (python/crocus/)
//! re-exports it; its type stubs are python/crocus/_crocus.pyi.
//!
//! Every long call (a solve, a rollout over the horizon) releases the GIL, so
//! that Python threads can run several at once (but the solve of a problem
//! of Python models, which need it at every call). Arrays go in as anything
//! numpy converts to float64 and are checked for shape and finiteness before
//! they reach crocus; they come out as new float64 arrays.

use pyo3::prelude::*;

mod convert;
mod errors;
mod experiment;
mod model;
mod mpc;
mod multibody;
mod problem;
mod registry;
mod solver;
mod tree;

/// crocus's native module.
#[pymodule]
fn _crocus(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    problem::register(m)?;
    model::register(m)?;
    registry::register(m)?;
    solver::register(m)?;
    multibody::register(m)?;
    experiment::register(m)?;
    mpc::register(m)?;
    Ok(())
}
