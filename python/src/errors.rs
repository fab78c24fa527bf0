//! crocus's typed errors as Python exceptions.
//!
//! `CrocusError` is the base of all. `ProblemFileError` (a problem file that
//! does not read or build: `file`, `line`, `column`, `snippet`), `UrdfError`,
//! and `SolverError`, whose subclasses are the solvers' typed failures with
//! their fields as attributes (`iter`, `knot`, …). Wrong arguments (array
//! shapes, non-finite values, unknown names) raise `ValueError`, a missing
//! file `FileNotFoundError`.

use crocus::solver::SolverError as E;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(crocus, CrocusError, PyException, "The base of crocus's errors.");
create_exception!(
    crocus,
    ProblemFileError,
    CrocusError,
    "A problem file that does not read or build (attributes `file`, `line`, `column`, `snippet`)."
);
create_exception!(
    crocus,
    UrdfError,
    CrocusError,
    "A robot description that does not load."
);
create_exception!(
    crocus,
    SolverError,
    CrocusError,
    "A solver failed (the base of its typed failures)."
);
create_exception!(
    crocus,
    InvalidSolverOptions,
    SolverError,
    "A solver setting is out of range."
);
create_exception!(
    crocus,
    WarmStartError,
    SolverError,
    "The warm start does not fit the problem."
);
create_exception!(
    crocus,
    NonFiniteInitialCost,
    SolverError,
    "The cost at the initial guess is not finite (attributes `cost`, `knot`)."
);
create_exception!(
    crocus,
    QuuNotPositiveDefinite,
    SolverError,
    "Quu stayed indefinite up to the largest regularisation (attributes `iter`, `knot`, `preg`)."
);
create_exception!(
    crocus,
    NonFiniteValueFunction,
    SolverError,
    "The value function became non-finite (attributes `iter`, `knot`, `preg`)."
);
create_exception!(
    crocus,
    NonFiniteRollout,
    SolverError,
    "Every line-search trial gave a non-finite rollout (attributes `iter`, `knot`)."
);
create_exception!(
    crocus,
    RiskBreakdown,
    SolverError,
    "The risk-sensitive solution does not exist: σ is too large for the noise (attributes `iter`, `knot` \
     (None: the initial state), `sigma`, `condition`)."
);
create_exception!(
    crocus,
    SingularInnovation,
    SolverError,
    "The estimator's innovation covariance is singular (attributes `iter`, `knot`)."
);
create_exception!(
    crocus,
    QpInfeasible,
    SolverError,
    "The constrained QP is certified infeasible (attributes `iter`, `knots`)."
);
create_exception!(
    crocus,
    QpFailed,
    SolverError,
    "clarabel ended without a solution (attributes `iter`, `status`)."
);
create_exception!(
    crocus,
    LineSearchFailed,
    SolverError,
    "The SQP line search found no step (attributes `iter`, `merit`, `slope`)."
);
create_exception!(
    crocus,
    ActiveSetNotPositive,
    SolverError,
    "The constrained solution has no feedback gains at a knot (attributes `iter`, `knot`)."
);
create_exception!(
    crocus,
    RegularizationExhausted,
    SolverError,
    "The line search failed until the regularisation reached its maximum (attributes `iter`, `preg`)."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("CrocusError", py.get_type::<CrocusError>())?;
    m.add("ProblemFileError", py.get_type::<ProblemFileError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("InvalidSolverOptions", py.get_type::<InvalidSolverOptions>())?;
    m.add("WarmStartError", py.get_type::<WarmStartError>())?;
    m.add("NonFiniteInitialCost", py.get_type::<NonFiniteInitialCost>())?;
    m.add("QuuNotPositiveDefinite", py.get_type::<QuuNotPositiveDefinite>())?;
    m.add("NonFiniteValueFunction", py.get_type::<NonFiniteValueFunction>())?;
    m.add("NonFiniteRollout", py.get_type::<NonFiniteRollout>())?;
    m.add("RiskBreakdown", py.get_type::<RiskBreakdown>())?;
    m.add("SingularInnovation", py.get_type::<SingularInnovation>())?;
    m.add("QpInfeasible", py.get_type::<QpInfeasible>())?;
    m.add("QpFailed", py.get_type::<QpFailed>())?;
    m.add("LineSearchFailed", py.get_type::<LineSearchFailed>())?;
    m.add("ActiveSetNotPositive", py.get_type::<ActiveSetNotPositive>())?;
    m.add("RegularizationExhausted", py.get_type::<RegularizationExhausted>())?;
    Ok(())
}

/// A problem file's error, located.
pub fn spec_error(py: Python<'_>, e: &crocus::dsl::SpecError) -> PyErr {
    let err = ProblemFileError::new_err(e.to_string());
    let v = err.value(py);
    let (line, column) = e
        .position
        .as_ref()
        .map_or((None, None), |p| (Some(p.line), Some(p.column)));
    let _ = v.setattr("file", e.file.clone());
    let _ = v.setattr("line", line);
    let _ = v.setattr("column", column);
    let _ = v.setattr("snippet", e.snippet.clone());
    err
}

/// An attribute of an exception: its name and value.
type Attr = (&'static str, PyResult<Py<PyAny>>);

/// A solver's typed failure as the matching exception, its fields as attributes.
pub fn solver_error(py: Python<'_>, solver: &str, e: &E) -> PyErr {
    let msg = format!("{solver}: {e}");
    let (err, attrs): (PyErr, Vec<Attr>) = match e {
        E::InvalidOptions(_) => (InvalidSolverOptions::new_err(msg), vec![]),
        E::WarmStart(_) => (WarmStartError::new_err(msg), vec![]),
        E::NonFiniteInitialCost { cost, node } => (
            NonFiniteInitialCost::new_err(msg),
            vec![("cost", cost.into_py_any(py)), ("knot", node.into_py_any(py))],
        ),
        E::QuuNotPositiveDefinite { iter, node, preg } => (
            QuuNotPositiveDefinite::new_err(msg),
            vec![
                ("iter", iter.into_py_any(py)),
                ("knot", node.into_py_any(py)),
                ("preg", preg.into_py_any(py)),
            ],
        ),
        E::NonFiniteValueFunction { iter, node, preg } => (
            NonFiniteValueFunction::new_err(msg),
            vec![
                ("iter", iter.into_py_any(py)),
                ("knot", node.into_py_any(py)),
                ("preg", preg.into_py_any(py)),
            ],
        ),
        E::NonFiniteRollout { iter, node } => (
            NonFiniteRollout::new_err(msg),
            vec![("iter", iter.into_py_any(py)), ("knot", node.into_py_any(py))],
        ),
        E::RiskBreakdown {
            iter,
            knot,
            sigma,
            condition,
        } => (
            RiskBreakdown::new_err(msg),
            vec![
                ("iter", iter.into_py_any(py)),
                ("knot", knot.into_py_any(py)),
                ("sigma", sigma.into_py_any(py)),
                ("condition", condition.to_string().into_py_any(py)),
            ],
        ),
        E::SingularInnovation { iter, knot } => (
            SingularInnovation::new_err(msg),
            vec![("iter", iter.into_py_any(py)), ("knot", knot.into_py_any(py))],
        ),
        E::QpInfeasible { iter, knots } => (
            QpInfeasible::new_err(msg),
            vec![("iter", iter.into_py_any(py)), ("knots", knots.clone().into_py_any(py))],
        ),
        E::QpFailed { iter, status } => (
            QpFailed::new_err(msg),
            vec![
                ("iter", iter.into_py_any(py)),
                ("status", status.clone().into_py_any(py)),
            ],
        ),
        E::LineSearchFailed { iter, merit, slope } => (
            LineSearchFailed::new_err(msg),
            vec![
                ("iter", iter.into_py_any(py)),
                ("merit", merit.into_py_any(py)),
                ("slope", slope.into_py_any(py)),
            ],
        ),
        E::ActiveSetNotPositive { iter, knot } => (
            ActiveSetNotPositive::new_err(msg),
            vec![("iter", iter.into_py_any(py)), ("knot", knot.into_py_any(py))],
        ),
        E::RegularizationExhausted { iter, preg } => (
            RegularizationExhausted::new_err(msg),
            vec![("iter", iter.into_py_any(py)), ("preg", preg.into_py_any(py))],
        ),
    };
    let v = err.value(py);
    for (k, val) in attrs {
        if let Ok(val) = val {
            let _ = v.setattr(k, val);
        }
    }
    err
}

trait IntoAny {
    fn into_py_any(self, py: Python<'_>) -> PyResult<Py<PyAny>>;
}

impl<T: for<'py> IntoPyObject<'py>> IntoAny for T {
    fn into_py_any(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        pyo3::IntoPyObjectExt::into_py_any(self, py)
    }
}
