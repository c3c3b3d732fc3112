//! Errors in the text of an expression.

use super::span::{LineCol, Span};
#[cfg(doc)]
use super::{dialect::Dialect, parser::MAX_EXPR_DEPTH};
use std::fmt;

/// What is wrong in the text of an expression.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseErrorKind {
    /// A character that is no part of the grammar.
    #[error("unexpected character `{ch}`")]
    UnexpectedChar {
        /// The character.
        ch: char,
    },
    /// A token where another was expected.
    #[error("expected {expected}, found `{found}`")]
    Unexpected {
        /// What the grammar wanted there.
        expected: &'static str,
        /// The token found.
        found: String,
    },
    /// The text ended too early.
    #[error("expected {expected}, found the end of the text")]
    UnexpectedEnd {
        /// What the grammar wanted there.
        expected: &'static str,
    },
    /// A number that is not a finite `f64`.
    #[error("`{text}` is not a finite number")]
    BadNumber {
        /// The text of the number.
        text: String,
    },
    /// A call of a function that is not built in.
    #[error("unknown function `{name}` (known: {known})")]
    UnknownFunction {
        /// The name called.
        name: String,
        /// The built-in functions.
        known: String,
    },
    /// A call with the wrong number of arguments.
    #[error("`{function}` takes {expected} argument(s), found {found}")]
    Arity {
        /// The function.
        function: &'static str,
        /// How many it takes (`2`, `at least 2`).
        expected: String,
        /// How many were given.
        found: usize,
    },
    /// A real expression where a condition is needed.
    #[error(
        "expected a condition (a comparison such as `x <= 1`, or `&`, `|`, `!` of them), found a real expression"
    )]
    NotACondition,
    /// A condition where a real expression is needed.
    #[error("expected a real expression, found a condition")]
    NotAReal,
    /// Nesting deeper than [`MAX_EXPR_DEPTH`].
    #[error("expression nested deeper than {max} levels")]
    TooDeep {
        /// The limit.
        max: usize,
    },
    /// A `g(` without its `)` ([`Dialect::guards`]).
    #[error("unclosed `g(`")]
    UnclosedGuardRef,
    /// A `g(..)` without two mode names ([`Dialect::guards`]).
    #[error("`g({inner})` needs two modes, `g(source,target)`")]
    GuardRefModes {
        /// The text between the parentheses, without whitespace.
        inner: String,
    },
}

/// An error in the text of an expression, with the span it concerns.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    /// What is wrong.
    pub kind: ParseErrorKind,
    /// Where, in bytes of the text parsed.
    pub span: Span,
}

impl ParseError {
    /// Line and column of the error in `text` (the text that was parsed).
    pub fn line_col(&self, text: &str) -> LineCol {
        self.span.line_col(text)
    }
}

impl fmt::Display for ParseError {
    /// The message alone; the caller, who knows the file, adds the place
    /// (see [`ParseError::line_col`]).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.kind.fmt(f)
    }
}

impl std::error::Error for ParseError {}
