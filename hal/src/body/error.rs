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

    /// Turns a TOML/serde error into a [`ModelError`]: the dotted key at the error's position, its
    /// line and column, and the parser's message.
    pub(crate) fn from_toml(text: &str, source: &str, e: &toml::de::Error) -> ModelError {
        let message = e.message().trim().to_string();
        let Some(span) = e.span() else {
            return ModelError { source: source.to_string(), field: "(document)".into(), location: None, message };
        };
        let mut start = span.start.min(text.len());
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        let before = &text[..start];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        let line_text = text[line_start..].lines().next().unwrap_or("").trim();
        // The innermost table header above the error, e.g. `[joints.left_knee]`.
        let table = text[..line_start]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
        let key = if line_text.starts_with('[') {
            Some(line_text.trim_matches(|c| c == '[' || c == ']').trim().to_string())
        } else {
            line_text.split_once('=').map(|(k, _)| k.trim().to_string()).filter(|k| !k.is_empty())
        };
        let field = match (table, key) {
            (_, Some(k)) if line_text.starts_with('[') => k,
            (Some(t), Some(k)) => format!("{t}.{k}"),
            (None, Some(k)) => k,
            (Some(t), None) => t,
            (None, None) => "(document)".into(),
        };
        // serde reports a missing key at its table: name the key itself.
        let field = match message.strip_prefix("missing field `").and_then(|rest| rest.split('`').next()) {
            Some(missing) if field == "(document)" => missing.to_string(),
            Some(missing) => format!("{field}.{missing}"),
            None => field,
        };
        ModelError { source: source.to_string(), field, location: Some((line, column)), message }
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
