//! CLI errors: one message naming the file, the key path and what is allowed.

use std::fmt;

/// An error as the user sees it: `FILE: key.path: message`.
#[derive(Debug)]
pub struct CliError {
    pub file: Option<String>,
    pub inner: ridelab::Error,
}

impl CliError {
    pub fn new(file: impl Into<String>, inner: ridelab::Error) -> Self {
        Self {
            file: Some(file.into()),
            inner,
        }
    }
    pub fn plain(message: impl Into<String>) -> Self {
        Self {
            file: None,
            inner: ridelab::Error::invalid("", message.into()),
        }
    }
    pub fn io(path: &std::path::Path, e: impl fmt::Display) -> Self {
        Self {
            file: None,
            inner: ridelab::Error::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            },
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.file, &self.inner) {
            (None, ridelab::Error::Invalid { path, message }) if path.is_empty() => {
                write!(f, "{message}")
            }
            (Some(file), ridelab::Error::Invalid { path, message }) if path.is_empty() => {
                write!(f, "{file}: {message}")
            }
            // An I/O error on the file itself already names it.
            (Some(file), e @ ridelab::Error::Io { path, .. }) if path == file => write!(f, "{e}"),
            (Some(file), e) => write!(f, "{file}: {e}"),
            (None, e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for CliError {}

/// A library error that locates itself (e.g. `Error::InFile`), shown as it is.
impl From<ridelab::Error> for CliError {
    fn from(inner: ridelab::Error) -> Self {
        Self { file: None, inner }
    }
}

impl From<crate::report::PlotError> for CliError {
    fn from(e: crate::report::PlotError) -> Self {
        CliError::plain(format!("plot: {e}"))
    }
}

pub type CliResult<T> = Result<T, CliError>;
