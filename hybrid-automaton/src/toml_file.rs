//! What the two TOML front ends (model files and bound model files) share:
//! the error that names file, line, column and field, the reader that turns
//! a span of the text into that place, and the `[[decision]]` table. Not a
//! front end itself: neither front end imports the other, both import this.

use crate::expr::Span;
use crate::system::Decision;
use serde::Deserialize;
use std::fmt;
use std::ops::Range;

/// A model file that cannot be read. Printed as
/// `file:line:column: field: what is wrong` (without the place when the
/// error concerns no place in the file, as an unknown `--set` name).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ModelFileError {
    /// The file, as the user named it.
    pub file: String,
    /// Line and column (from 1), if the error has a place in the file.
    pub at: Option<(usize, usize)>,
    /// The field, e.g. `edge heel_strike: guard`.
    pub field: String,
    /// What is wrong, in lowercase.
    pub message: String,
}

impl fmt::Display for ModelFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::text::one_line;
        write!(f, "{}", one_line(&self.file))?;
        if let Some((line, column)) = self.at {
            write!(f, ":{line}:{column}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", one_line(&self.field))?;
        }
        write!(f, ": {}", one_line(&self.message))
    }
}

impl std::error::Error for ModelFileError {}

impl From<RawDecision> for Decision {
    fn from(d: RawDecision) -> Decision {
        Decision {
            hole: d.hole,
            choice: d.choice,
            reason: d.reason,
            applies_to: d.applies_to,
            addition: d.addition,
        }
    }
}

/// `[[decision]]`, in model files and bound model files.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDecision {
    pub(crate) hole: String,
    pub(crate) choice: String,
    pub(crate) reason: String,
    #[serde(default)]
    pub(crate) applies_to: Vec<String>,
    #[serde(default)]
    pub(crate) addition: bool,
}

/// A TOML file being read: its name (as the user gave it) and its text.
pub(crate) struct Reader<'a> {
    pub(crate) file: &'a str,
    pub(crate) text: &'a str,
}

impl Reader<'_> {
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        let lc = Span::new(offset, offset).line_col(self.text);
        (lc.line, lc.column)
    }

    pub(crate) fn error(&self, offset: usize, field: &str, message: String) -> ModelFileError {
        ModelFileError {
            file: self.file.to_string(),
            at: Some(self.line_col(offset)),
            field: field.to_string(),
            message,
        }
    }

    /// The byte offset of the first character inside the string literal at
    /// `span` (after `"`, `'`, `"""` or `'''`, and the newline a multi-line
    /// literal may start with). Offsets inside hold for literals without
    /// escapes.
    pub(crate) fn content_start(&self, span: &Range<usize>) -> usize {
        let s = &self.text[span.start.min(self.text.len())..];
        if s.starts_with("\"\"\"") || s.starts_with("'''") {
            let rest = &s[3..];
            span.start
                + 3
                + if rest.starts_with("\r\n") {
                    2
                } else if rest.starts_with('\n') {
                    1
                } else {
                    0
                }
        } else {
            span.start + 1
        }
    }
}
