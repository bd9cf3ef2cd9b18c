//! Library errors as Python exceptions. Bad input (a value out of range, an unknown key,
//! a file that cannot be read) is `ScenarioError`, with the same one-line message as the
//! CLI and attributes `file` (or None), `path` (the key path, e.g. `vehicle.body.mass`,
//! or None) and `allowed` (the allowed values the message lists, or an empty list);
//! what goes wrong while simulating is `SimulationError`. Both derive from
//! `ridelab.Error`.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use ridelab::error::Error as LibError;

create_exception!(
    _ridelab,
    Error,
    PyException,
    "Base class of ridelab's errors."
);
create_exception!(
    _ridelab,
    ScenarioError,
    Error,
    "Bad input: the message names the file, the key path and what is allowed (attributes `file`, `path`, `allowed`)."
);
create_exception!(
    _ridelab,
    SimulationError,
    Error,
    "A run could not be completed (diverged, integrator or linear-algebra failure)."
);

/// The outermost file, the innermost error.
fn unwrap_located(e: &LibError) -> (Option<String>, &LibError) {
    let mut file = None;
    let mut inner = e;
    while let LibError::InFile { file: f, inner: i } = inner {
        if file.is_none() {
            file = Some(f.clone());
        }
        inner = i;
    }
    (file, inner)
}

/// The items after `allowed:` in a message (`a, b` or `` `a`, `b` ``).
fn allowed(message: &str) -> Vec<String> {
    let Some((_, rest)) = message.rsplit_once("allowed: ") else {
        return Vec::new();
    };
    rest.split(',')
        .map(|s| s.trim().trim_matches('`').trim_end_matches('.').to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// The Python exception for a library error.
pub fn to_py(e: LibError) -> PyErr {
    Python::attach(|py| {
        let text = e.to_string();
        let (file, inner) = unwrap_located(&e);
        let (kind, path, message) = match inner {
            LibError::Invalid { path, message } => (
                0,
                Some(path.clone()).filter(|p| !p.is_empty()),
                message.clone(),
            ),
            LibError::Io { path, message } => (0, None, format!("{path}: {message}")),
            LibError::Binding(b) => (0, Some("control".to_string()), b.to_string()),
            LibError::Unsupported(m) => (0, None, m.clone()),
            // A failure of the run, located at the input value that most likely caused it.
            LibError::LikelyCause { path, .. } => (1, Some(path.clone()), inner.to_string()),
            other => (1, None, other.to_string()),
        };
        let err = if kind == 0 {
            ScenarioError::new_err(text)
        } else {
            SimulationError::new_err(text)
        };
        let value = err.value(py);
        let _ = value.setattr("file", file);
        let _ = value.setattr("path", path);
        let _ = value.setattr("allowed", allowed(&message));
        err
    })
}

/// A capability this build lacks (e.g. the `lmi` feature), as `ridelab.Error`.
#[allow(dead_code)]
pub fn unsupported(message: &str) -> PyErr {
    Error::new_err(message.to_string())
}
