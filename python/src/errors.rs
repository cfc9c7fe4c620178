//! quadnav's errors as Python exceptions, carrying the command line's messages.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use quadnav::experiment::PrepareError;
use quadnav::scene::SceneError as CoreSceneError;

create_exception!(
    quadnav,
    QuadnavError,
    PyException,
    "Base class of every error quadnav raises."
);
create_exception!(
    quadnav,
    SceneError,
    QuadnavError,
    "A scene could not be loaded: the message names the file, the field and what is allowed \
     (attributes `file` and `field` when a field is at fault)."
);
create_exception!(
    quadnav,
    PlanError,
    QuadnavError,
    "The planner found no path, or the path could not be timed."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("QuadnavError", py.get_type::<QuadnavError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    Ok(())
}

/// A scene error as `quadnav.SceneError` with the CLI's message; `file` and `field` are set
/// when the error names a field (`None` otherwise).
pub fn scene_error(py: Python<'_>, e: &CoreSceneError) -> PyErr {
    let err = SceneError::new_err(e.to_string());
    let (file, field) = match e {
        CoreSceneError::Invalid { file, field, .. } => (Some(file.clone()), Some(field.clone())),
        CoreSceneError::Io { file, .. } => (Some(file.clone()), None),
        _ => (None, None),
    };
    let value = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail in practice; if it did,
    // the message alone still names the field.
    let _ = value.setattr("file", file);
    let _ = value.setattr("field", field);
    err
}

/// A preparation failure with the CLI's message: `quadnav.SceneError` for a scene that does
/// not validate, `quadnav.PlanError` when planning or timing fails.
pub fn plan_error(py: Python<'_>, e: &PrepareError) -> PyErr {
    match e {
        PrepareError::Invalid(s) => scene_error(py, s),
        other => PlanError::new_err(other.to_string()),
    }
}

/// A bad argument (e.g. an unknown controller name) as `ValueError` with the CLI's message.
pub fn value_error(msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(msg.to_string())
}
