//! Errors as Python exceptions, classified as the command line's exit codes classify them
//! (`src/cli/mod.rs`, `exit_code`): bad input is `ValueError`, every other failure
//! `RuntimeError`.

use hsm_gpu::model::error::{DesignError, EngineError, TableError};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;
use std::error::Error;

/// Bad input: `ValueError` with `msg`.
pub fn bad(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A runtime failure: `RuntimeError` with `msg`.
pub fn runtime(msg: impl Into<String>) -> PyErr {
    PyRuntimeError::new_err(msg.into())
}

/// A library error that is bad input or not.
pub trait Classify: Error {
    fn is_bad_input(&self) -> bool;
}

impl Classify for DesignError {
    fn is_bad_input(&self) -> bool {
        true
    }
}

impl Classify for TableError {
    fn is_bad_input(&self) -> bool {
        true
    }
}

/// A design the analysis is not defined for is bad input; a device failure is not.
impl Classify for EngineError {
    fn is_bad_input(&self) -> bool {
        matches!(self, EngineError::Analysis(_))
    }
}

/// The message of an error and its sources, as the command line prints it (anyhow's `{:#}`).
pub fn message(e: &dyn Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// The exception of a library error.
pub fn to_py_err<E: Classify>(e: E) -> PyErr {
    if e.is_bad_input() {
        bad(message(&e))
    } else {
        runtime(message(&e))
    }
}

/// A Python exception that engine errors convert into (for the library's generic callbacks).
pub struct Fail(pub PyErr);

impl From<EngineError> for Fail {
    fn from(e: EngineError) -> Fail {
        Fail(to_py_err(e))
    }
}
