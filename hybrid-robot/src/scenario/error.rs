//! Where in a scenario file something is, and everything that can be wrong
//! with one.

use hybrid_automaton::text::one_line;
use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// Where in a scenario file something is: the file and, when known, the line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The scenario file as given.
    pub file: PathBuf,
    /// 1-based line, when it could be found.
    pub line: Option<usize>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}", one_line(&self.file.display().to_string())),
            None => write!(f, "{}", one_line(&self.file.display().to_string())),
        }
    }
}

/// Everything that can be wrong with a scenario file.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: cannot read the scenario file: {source}", one_line(&file.display().to_string()))]
    Read {
        /// The file.
        file: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{at}: malformed TOML: {}", one_line(message))]
    Syntax {
        /// Where.
        at: Location,
        /// The parser's message.
        message: String,
    },
    /// A key that the scenario (or the overridden struct) does not have.
    #[error(
        "{at}: {}: unknown key (expected one of: {})",
        one_line(field),
        one_line(expected)
    )]
    UnknownKey {
        /// Where.
        at: Location,
        /// Dotted path of the key, e.g. `controller.r_thh`.
        field: String,
        /// The keys allowed there.
        expected: String,
    },
    /// A required key is absent.
    #[error("{at}: {}: missing", one_line(field))]
    Missing {
        /// Where (the enclosing table).
        at: Location,
        /// Dotted path of the missing key.
        field: String,
    },
    /// A value of the wrong type.
    #[error("{at}: {}: {}", one_line(field), one_line(message))]
    WrongType {
        /// Where.
        at: Location,
        /// Dotted path of the value.
        field: String,
        /// What was expected and found.
        message: String,
    },
    /// `nan`, `inf` or a float too large for `f64`.
    #[error(
        "{at}: {}: must be a finite number, got {}",
        one_line(field),
        one_line(value)
    )]
    NonFinite {
        /// Where.
        at: Location,
        /// Dotted path of the value.
        field: String,
        /// The value as written.
        value: String,
    },
    /// A value of the right type outside its allowed range, or values that
    /// contradict each other (also used for the messages of the arm's and
    /// the controller's own `validate()`, see [`Source::invalid`](super::source::Source::invalid)).
    #[error("{at}: {}: {}", one_line(field), one_line(message))]
    Invalid {
        /// Where.
        at: Location,
        /// Dotted path of the value (or of the table it belongs to).
        field: String,
        /// What is wrong, e.g. `must be positive, got -3`.
        message: String,
    },
}

impl ScenarioError {
    /// The location the error points at (`None` for [`ScenarioError::Read`]).
    pub fn location(&self) -> Option<&Location> {
        match self {
            ScenarioError::Read { .. } => None,
            ScenarioError::Syntax { at, .. }
            | ScenarioError::UnknownKey { at, .. }
            | ScenarioError::Missing { at, .. }
            | ScenarioError::WrongType { at, .. }
            | ScenarioError::NonFinite { at, .. }
            | ScenarioError::Invalid { at, .. } => Some(at),
        }
    }

    /// The dotted field path the error names, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            ScenarioError::Read { .. } | ScenarioError::Syntax { .. } => None,
            ScenarioError::UnknownKey { field, .. }
            | ScenarioError::Missing { field, .. }
            | ScenarioError::WrongType { field, .. }
            | ScenarioError::NonFinite { field, .. }
            | ScenarioError::Invalid { field, .. } => Some(field),
        }
    }
}
