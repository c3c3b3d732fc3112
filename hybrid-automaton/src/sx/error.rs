//! Why an SX model or its `.cfg` was refused: one error naming the file,
//! the line and column, and the element, with the facts.

use super::source::{Position, Source};
use std::fmt;

/// An SX model or `.cfg` that cannot be read. Printed as
/// `file:line:column: element: what is wrong`.
#[derive(Debug, Clone, PartialEq)]
pub struct SxError(Box<Inner>);

#[derive(Debug, Clone, PartialEq)]
struct Inner {
    file: String,
    at: Option<Position>,
    element: String,
    kind: SxErrorKind,
}

impl SxError {
    /// The error `kind` in `file` at `at`, in `element` (empty when the
    /// error is about the whole file).
    pub fn new(file: &str, at: Option<Position>, element: &str, kind: SxErrorKind) -> SxError {
        SxError(Box::new(Inner {
            file: file.to_string(),
            at,
            element: element.to_string(),
            kind,
        }))
    }

    /// The file, as the user named it.
    pub fn file(&self) -> &str {
        &self.0.file
    }

    /// Where in it (`None` when the file could not be read at all).
    pub fn at(&self) -> Option<Position> {
        self.0.at
    }

    /// The element or field, e.g. `<map key="g">` or `initially`.
    pub fn element(&self) -> &str {
        &self.0.element
    }

    /// What is wrong.
    pub fn kind(&self) -> &SxErrorKind {
        &self.0.kind
    }
}

impl std::error::Error for SxError {}

impl fmt::Display for SxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = &self.0;
        write!(f, "{}", e.file)?;
        if let Some(at) = e.at {
            write!(f, ":{at}")?;
        }
        if !e.element.is_empty() {
            write!(f, ": {}", e.element)?;
        }
        write!(f, ": {}", e.kind)
    }
}

/// What is wrong with an SX model or `.cfg`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SxErrorKind {
    /// The file could not be read.
    #[error("cannot read the file: {reason}")]
    Io {
        /// The operating system's reason.
        reason: String,
    },
    /// The file is not well-formed XML.
    #[error("malformed XML: {reason}")]
    Xml {
        /// The XML parser's reason.
        reason: String,
    },
    /// The XML is well-formed but not an SX document as version 0.2
    /// defines it (a missing attribute, an element out of place…).
    #[error("{reason}")]
    Structure {
        /// What is out of place.
        reason: String,
    },
    /// Two things of one kind share a name.
    #[error("duplicate {kind} `{name}`")]
    Duplicate {
        /// `component`, `location id`, `param`, `bind`…
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A bind names a component the document does not declare.
    #[error("unknown component `{id}` (declared: {declared})")]
    UnknownComponent {
        /// The name.
        id: String,
        /// The components the document declares.
        declared: String,
    },
    /// A transition names a location id its component does not have.
    #[error("unknown location id `{id}` in component `{component}`")]
    UnknownLocation {
        /// The id.
        id: String,
        /// The component.
        component: String,
    },
    /// A map's key is not a param of the bound component.
    #[error("`{key}` is not a param of component `{component}`")]
    UnknownKey {
        /// The key.
        key: String,
        /// The bound component.
        component: String,
    },
    /// A map's value, or a param left unmapped, names no param of the
    /// network (or is empty).
    #[error("{what} maps to nothing: {reason}")]
    MapToNothing {
        /// `key `x``, or `unmapped param `x``.
        what: String,
        /// Why there is nothing there.
        reason: String,
    },
    /// A map connects params of different kinds (a label to a variable, a
    /// variable to a number…).
    #[error("{reason}")]
    KindMismatch {
        /// The two kinds.
        reason: String,
    },
    /// Components bind each other in a cycle.
    #[error("components bind each other in a cycle: {cycle}")]
    BindCycle {
        /// `a -> b -> a`.
        cycle: String,
    },
    /// The system the `.cfg` or `--system` names is not a component.
    #[error("no component `{name}` to analyse as the system (declared: {declared})")]
    MissingSystem {
        /// The name asked for, empty when none was given and no single
        /// choice exists.
        name: String,
        /// The components the document declares.
        declared: String,
    },
    /// An expression names a variable, constant or label that its
    /// component does not declare.
    #[error("unknown {kind} `{name}`")]
    Unknown {
        /// `variable`, `label`, `component`…
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// An expression of a component names none of its params.
    #[error("unknown name `{name}` (params of component `{component}`: {known})")]
    UnknownName {
        /// The name.
        name: String,
        /// The component.
        component: String,
        /// Its params, comma-separated.
        known: String,
    },
    /// An expression does not parse.
    #[error("{reason}")]
    Expression {
        /// The parser's reason.
        reason: String,
    },
    /// An expression is not affine where an affine one is required.
    #[error("not affine in the variables: {what}")]
    NotAffine {
        /// What is not affine, and where it is required.
        what: String,
    },
    /// Something SX allows that this import cannot run or analyse.
    #[error("unsupported: {what}")]
    Unsupported {
        /// What.
        what: String,
    },
    /// Components disagree (two flows for one variable, two assignments…).
    #[error("{reason}")]
    Conflict {
        /// The disagreement.
        reason: String,
    },
    /// The flattened automaton would be too large.
    #[error("{what} exceeds the limit of {limit}")]
    TooLarge {
        /// What is counted.
        what: String,
        /// The limit.
        limit: usize,
    },
    /// A `.cfg` line or value is wrong.
    #[error("{reason}")]
    Cfg {
        /// What is wrong.
        reason: String,
    },
}

impl From<crate::expr::PrimedConstant> for SxErrorKind {
    fn from(p: crate::expr::PrimedConstant) -> SxErrorKind {
        SxErrorKind::Conflict {
            reason: p.to_string(),
        }
    }
}

impl SxErrorKind {
    /// The error at byte `offset` of `source`, in `element`.
    pub(crate) fn at(self, source: &Source, offset: usize, element: impl AsRef<str>) -> SxError {
        SxError::new(
            source.name(),
            Some(source.position(offset)),
            element.as_ref(),
            self,
        )
    }
}
