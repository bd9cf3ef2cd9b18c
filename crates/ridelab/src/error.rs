//! Typed errors. Library code never panics on user input: it returns one of these.

use thiserror::Error;

/// Every failure ridelab reports.
///
/// `Invalid` carries the key path of the offending value (the same dotted path syntax
/// that scenario files, sweeps and overrides use, e.g. `vehicle.body.mass`) and a message
/// that says what is allowed. The CLI prefixes the file name.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A value in the input is missing, of the wrong type, non-finite or out of range.
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
    /// A value became non-finite during a run: `state` names the state, the recorded
    /// channel or the metric (`metric <name>`) where it was found.
    #[error("simulation diverged at t = {t} s: `{state}` = {value}")]
    Diverged { t: f64, state: String, value: f64 },
    /// A linear-algebra operation failed (singular matrix, no convergence).
    #[error("linear algebra: {0}")]
    Linalg(String),
    /// An integrator could not proceed (step size underflow, too many steps).
    #[error("integrator: {0}")]
    Integrator(String),
    /// A numerical failure of a run (`inner`: [`Error::Integrator`] or
    /// [`Error::Diverged`]) traced to the input value most likely to have caused it, an
    /// extreme one (`scenario::suspect`): `path` is its key, `also` lists other extreme
    /// values (empty, or ` (also extreme: …)`).
    #[error("{path}: {} is the most likely cause of this failure: {inner}{also}; allowed: values a run can resolve in double precision (magnitudes in SI between 1e-15 and 1e15 are safe)", crate::number::format(*.value))]
    LikelyCause {
        path: String,
        value: f64,
        inner: Box<Error>,
        also: String,
    },
    /// The operation needs a cargo feature this build does not have (e.g. `lmi`).
    #[error("{0}")]
    Unsupported(String),
    /// Reading an input file failed.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// A controller names states, channels or commands the model does not have (or the
    /// model has commands the controller does not drive): see `control::Signature`.
    #[error("{0}")]
    Binding(Box<BindingError>),
    /// An error located in a file (a study's scenario, a run of a study): `FILE: error`.
    #[error("{}", in_file_message(.file, .inner))]
    InFile { file: String, inner: Box<Error> },
}

fn in_file_message(file: &str, inner: &Error) -> String {
    match inner {
        Error::Invalid { path, message } if path.is_empty() => format!("{file}: {message}"),
        e => format!("{file}: {e}"),
    }
}

/// What did not match when a controller was bound to a model by name.
#[derive(Debug, Clone, PartialEq)]
pub struct BindingError {
    /// The controller's name (`lqr`, `pdc`, …).
    pub controller: String,
    /// `state`, `channel` or `command`.
    pub kind: String,
    /// Names the controller needs that the model lacks.
    pub missing: Vec<String>,
    /// Commands of the model the controller does not drive.
    pub undriven: Vec<String>,
    /// What the controller expects, in its own order.
    pub expected: Vec<String>,
    /// What the model offers, in its order.
    pub offered: Vec<String>,
}

impl std::fmt::Display for BindingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = &self.kind;
        let mut problems = Vec::new();
        if !self.missing.is_empty() {
            problems.push(format!("the model has no {kind} {}", quoted(&self.missing)));
        }
        if !self.undriven.is_empty() {
            problems.push(format!(
                "it does not drive the model's {kind} {}",
                quoted(&self.undriven)
            ));
        }
        write!(
            f,
            "control: the `{}` controller does not fit this model: {}; it expects the {kind}s [{}], the model has [{}]",
            self.controller,
            problems.join(" and "),
            self.expected.join(", "),
            self.offered.join(", ")
        )
    }
}

fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Error {
    /// The same error located under `prefix`: an `Invalid` path `p` becomes `prefix.p` (or
    /// `prefix` when empty), so a table checked on its own reports where it sits in the
    /// file. Other errors pass through.
    pub fn within(self, prefix: &str) -> Self {
        match self {
            Error::Invalid { path, message } => Error::Invalid {
                path: if path.is_empty() {
                    prefix.to_string()
                } else {
                    format!("{prefix}.{path}")
                },
                message,
            },
            other => other,
        }
    }

    /// The same error, located in `file` ([`Error::InFile`]). A failure to read `file`
    /// itself already names it and is returned as it is.
    pub fn in_file(self, file: &str) -> Self {
        if matches!(&self, Error::Io { path, .. } if path == file) {
            return self;
        }
        Error::InFile {
            file: file.to_string(),
            inner: Box::new(self),
        }
    }

    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(path: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            path: path.into(),
            message: message.into(),
        }
    }
}

/// Result alias used throughout the library.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite and strictly positive; names `path` otherwise.
pub fn require_positive(path: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            path,
            format!("must be a finite number > 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and ≥ 0; names `path` otherwise.
pub fn require_non_negative(path: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            path,
            format!("must be a finite number >= 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite; names `path` otherwise.
pub fn require_finite(path: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(
            path,
            format!("must be a finite number, got {value}"),
        ))
    }
}
