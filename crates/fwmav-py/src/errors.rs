//! Map `uvlm_core::UvlmError` onto the Python exception hierarchy of `fwmav.errors`, which is declared once, in
//! Python; the message is passed through unchanged.

use pyo3::prelude::*;
use pyo3::types::PyType;
use uvlm_core::{ErrorKind, UvlmError};

/// Convert a core error into the matching `fwmav.errors` exception (ConfigError, GeometryError, SolverError).
pub fn to_pyerr(err: UvlmError) -> PyErr {
    let class = match err.kind() {
        ErrorKind::Input => "ConfigError",
        ErrorKind::Geometry => "GeometryError",
        ErrorKind::Solver => "SolverError",
    };
    let message = err.to_string();
    Python::attach(|py| {
        let exc_type = py
            .import("fwmav.errors")
            .and_then(|m| m.getattr(class))
            .and_then(|t| t.cast_into::<PyType>().map_err(PyErr::from));
        match exc_type {
            Ok(t) => PyErr::from_type(t, message),
            Err(lookup_err) => lookup_err,
        }
    })
}

/// A `ConfigError` raised by the binding layer itself (shape or dtype problems found while converting).
pub fn config_error(field: &str, value: impl std::fmt::Display, expected: &str) -> PyErr {
    to_pyerr(UvlmError::input(field, value, expected))
}
