//! Errors of the aerodynamic core. Every user-reachable failure is a value of [`UvlmError`], never a panic.
//! Each variant names the offending field, the value seen and what was expected, so the Python layer can pass the
//! message through unchanged.

use std::fmt;

/// Which broad kind of problem an error is; the Python bindings map each kind to one exception class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// A user input is malformed: NaN, wrong shape, out of range.
    Input,
    /// A mesh is degenerate: zero-area or inverted panels, open or inconsistently oriented body.
    Geometry,
    /// The numerical solve failed: singular system, non-finite result.
    Solver,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UvlmError {
    /// An input value is invalid.
    #[error("invalid {field}: got {value}, expected {expected}")]
    InvalidInput {
        field: String,
        value: String,
        expected: String,
    },
    /// A mesh is degenerate.
    #[error("degenerate geometry in {field}: {detail}")]
    Geometry { field: String, detail: String },
    /// The solve failed or produced non-finite values.
    #[error("solver failure in {stage}: {detail}")]
    Solver { stage: String, detail: String },
}

impl UvlmError {
    pub fn input(field: impl Into<String>, value: impl fmt::Display, expected: impl Into<String>) -> Self {
        UvlmError::InvalidInput {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
    pub fn geometry(field: impl Into<String>, detail: impl Into<String>) -> Self {
        UvlmError::Geometry {
            field: field.into(),
            detail: detail.into(),
        }
    }
    pub fn solver(stage: impl Into<String>, detail: impl Into<String>) -> Self {
        UvlmError::Solver {
            stage: stage.into(),
            detail: detail.into(),
        }
    }
    pub fn kind(&self) -> ErrorKind {
        match self {
            UvlmError::InvalidInput { .. } => ErrorKind::Input,
            UvlmError::Geometry { .. } => ErrorKind::Geometry,
            UvlmError::Solver { .. } => ErrorKind::Solver,
        }
    }
}

pub type Result<T> = std::result::Result<T, UvlmError>;

/// Check that a scalar is finite, naming the field in the error.
pub fn check_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(UvlmError::input(field, value, "a finite number"))
    }
}

/// Check that a scalar is finite and strictly positive.
pub fn check_positive(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(UvlmError::input(field, value, "a finite number > 0"))
    }
}
