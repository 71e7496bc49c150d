//! The one error type of the body module: a robot model file or parameter set that cannot be used.
//!
//! Guarantees: every error names the source (file path or "built-in"), the field (a dotted path
//! such as `joints.left_knee.max`, with a line and column when the file is TOML), what is wrong,
//! and what to do about it.

use std::fmt;

/// A robot model or body parameter that was rejected.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    /// Where the model came from (a file path, or a description such as "built-in KidSize").
    pub source: String,
    /// The offending field as a dotted path, e.g. `segments.thigh`.
    pub field: String,
    /// The line and column (1-based) in the source text, when known.
    pub location: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

impl ModelError {
    pub(crate) fn field(source: &str, field: impl Into<String>, message: impl Into<String>) -> ModelError {
        ModelError { source: source.to_string(), field: field.into(), location: None, message: message.into() }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "robot model {}", self.source)?;
        if let Some((line, column)) = self.location {
            write!(f, ":{line}:{column}")?;
        }
        write!(
            f,
            ": field `{}`: {}. Fix this field (the format is described in docs/body.md, \
             hal/config/kidsize.toml is a complete example)",
            self.field, self.message
        )
    }
}

impl std::error::Error for ModelError {}
