//! The exception tree, the panic guard, and the mapping of the core's errors
//! to Python exceptions.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyOSError, PyValueError};
use pyo3::prelude::*;

use arslrm::scenario::ScenarioError as CoreScenarioError;
use arslrm::{DocumentError as CoreDocumentError, Error, FieldError, PlanError};

pyo3::create_exception!(
    arslrm_rs._core,
    ArslrmError,
    PyException,
    "Base class of every error raised by arslrm_rs (a Rust panic is reported as this class)."
);
pyo3::create_exception!(
    arslrm_rs._core,
    ScenarioError,
    ArslrmError,
    "A scenario file could not be read, parsed or validated; the message names file:line: field."
);
pyo3::create_exception!(
    arslrm_rs._core,
    SimulationError,
    ArslrmError,
    "The closed-loop simulator could not be assembled."
);
pyo3::create_exception!(
    arslrm_rs._core,
    PlanningError,
    ArslrmError,
    "The planner refused to start (invalid start pose or planner configuration)."
);
pyo3::create_exception!(
    arslrm_rs._core,
    DocumentError,
    ArslrmError,
    "A plan.json text does not read (not JSON, a missing or inconsistent field, another schema version)."
);

/// The text of a panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// A panic as `ArslrmError`.
pub(crate) fn panic_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    ArslrmError::new_err(format!(
        "internal error (Rust panic): {}",
        panic_message(payload)
    ))
}

/// Runs `f`, turning a Rust panic into `ArslrmError`.
pub(crate) fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(panic_error(p.as_ref())),
    }
}

/// A bad value as `ValueError("field: message")`.
pub(crate) fn field_error(e: &FieldError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A scenario error as `ScenarioError`, with `origin`, `field` and `line`.
pub(crate) fn scenario_error(py: Python<'_>, e: &CoreScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let origin = match e {
        CoreScenarioError::Io { path, .. } => path.clone(),
        CoreScenarioError::Parse { origin, .. } | CoreScenarioError::Invalid { origin, .. } => {
            origin.clone()
        }
    };
    let value = err.value(py);
    // Best effort: the message alone is the contract.
    let _ = value.setattr("origin", origin);
    let _ = value.setattr("field", e.field());
    let _ = value.setattr("line", e.line());
    err
}

/// A saved plan that does not read.
pub(crate) fn document_error(py: Python<'_>, e: &CoreDocumentError) -> PyErr {
    match e {
        CoreDocumentError::Scenario(s) => scenario_error(py, s),
        other => DocumentError::new_err(other.to_string()),
    }
}

/// A plan that cannot be exported, as the matching Python exception.
pub(crate) fn export_error(py: Python<'_>, e: &arslrm::export::ExportError) -> PyErr {
    use arslrm::export::ExportError as E;
    match e {
        E::Request(f) => field_error(f),
        E::Document(d) => document_error(py, d),
        E::Io { .. } => PyOSError::new_err(e.to_string()),
        E::Encode(_) => ArslrmError::new_err(e.to_string()),
    }
}

/// Any error of a core job as the matching Python exception.
pub(crate) fn core_error(py: Python<'_>, e: &Error) -> PyErr {
    match e {
        Error::Scenario(s) => scenario_error(py, s),
        Error::Request(f) => field_error(f),
        Error::Plan(PlanError::Sim(s)) | Error::Sim(s) => SimulationError::new_err(s.to_string()),
        Error::Plan(PlanError::Config(f)) => field_error(f),
        Error::Plan(p) => PlanningError::new_err(p.to_string()),
        Error::Document(d) => document_error(py, d),
        Error::Cancelled(m) => PyKeyboardInterrupt::new_err(m.clone()),
        Error::Io { .. } => PyOSError::new_err(e.to_string()),
        other => ArslrmError::new_err(other.to_string()),
    }
}

/// Registers the exception classes in the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ArslrmError", py.get_type::<ArslrmError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    m.add("DocumentError", py.get_type::<DocumentError>())?;
    Ok(())
}
