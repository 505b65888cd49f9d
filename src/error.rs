//! Error types shared by the library.
//!
//! Two families, mapped to the exit codes of DESIGN.md §12:
//! bad input (exit 2) and failure during a run (exit 1).

use std::fmt;

/// A physically meaningless or malformed value, located by its field path
/// (for example `nodes[3].position_m`).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted path of the offending field, relative to the file's root.
    pub path: String,
    /// What was expected, in words.
    pub message: String,
}

impl FieldError {
    /// A new error at `path`.
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError { path: path.into(), message: message.into() }
    }

    /// The same error seen from one level up: `prefix.path`.
    pub fn prefixed(mut self, prefix: &str) -> Self {
        if self.path.is_empty() {
            self.path = prefix.to_string();
        } else if self.path.starts_with('[') {
            self.path = format!("{prefix}{}", self.path);
        } else {
            self.path = format!("{prefix}.{}", self.path);
        }
        self
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "field `{}`: {}", self.path, self.message)
    }
}

/// Library error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a file that cannot be read or parsed, or a value that is
    /// rejected. The message names the file and line:column or field path.
    #[error("{0}")]
    Input(String),
    /// A failure during a run (numerical blow-up, internal error).
    #[error("{0}")]
    Run(String),
    /// An I/O failure while writing outputs.
    #[error("{context}: {source}")]
    Io {
        /// What was being done, with the path.
        context: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl Error {
    /// The process exit code for this error (DESIGN.md §12): 2 for bad
    /// input, 1 for anything that fails during a run.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Run(_) | Error::Io { .. } => 1,
        }
    }

    /// An I/O error with context.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io { context: context.into(), source }
    }
}

/// Check helpers used by every `validate` function.
pub mod check {
    use super::FieldError;

    /// `value` must be finite and strictly positive.
    pub fn positive(path: &str, value: f64) -> Result<(), FieldError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(FieldError::new(path, format!("expected a finite value > 0, got {value}")))
        }
    }

    /// `value` must be finite and ≥ 0.
    pub fn non_negative(path: &str, value: f64) -> Result<(), FieldError> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(FieldError::new(path, format!("expected a finite value >= 0, got {value}")))
        }
    }

    /// `value` must be finite.
    pub fn finite(path: &str, value: f64) -> Result<(), FieldError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(FieldError::new(path, format!("expected a finite number, got {value}")))
        }
    }

    /// `value` must lie in `[lo, hi]`.
    pub fn in_range(path: &str, value: f64, lo: f64, hi: f64) -> Result<(), FieldError> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(FieldError::new(path, format!("expected a value in [{lo}, {hi}], got {value}")))
        }
    }
}
