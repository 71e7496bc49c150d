//! The one error type of trace export and import.
//!
//! Guarantees: every error says where (file, line/column or record), what went wrong and what to
//! do about it.

use std::fmt;
use std::path::{Path, PathBuf};

/// A trace that could not be written or read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceError {
    /// The file, when known.
    pub file: Option<PathBuf>,
    /// Where inside it (e.g. `line 3, column 2`, `channel /behavior/x, message 7`), or empty.
    pub place: String,
    /// What is wrong.
    pub what: String,
    /// What to do about it.
    pub help: String,
}

impl TraceError {
    /// An error at `place` (may be empty).
    pub fn new(place: impl Into<String>, what: impl Into<String>, help: impl Into<String>) -> Self {
        Self { file: None, place: place.into(), what: what.into(), help: help.into() }
    }

    /// The same error, located in `file`.
    pub fn in_file(mut self, file: &Path) -> Self {
        self.file = Some(file.to_path_buf());
        self
    }
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.file, self.place.is_empty()) {
            (Some(file), false) => write!(f, "{}: {}: ", file.display(), self.place)?,
            (Some(file), true) => write!(f, "{}: ", file.display())?,
            (None, false) => write!(f, "{}: ", self.place)?,
            (None, true) => {}
        }
        write!(f, "{}\n  help: {}", self.what, self.help)
    }
}

impl std::error::Error for TraceError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_says_where_what_and_help() {
        let e = TraceError::new("line 3", "bad number `x`", "write a number").in_file(Path::new("t.csv"));
        assert_eq!(e.to_string(), "t.csv: line 3: bad number `x`\n  help: write a number");
        assert_eq!(TraceError::new("", "w", "h").to_string(), "w\n  help: h");
    }
}
