//! Dialects: what a parse accepts beyond the plain grammar, or instead of it.

#[cfg(doc)]
use super::ast::{Assignment, ExprKind};
use std::collections::BTreeSet;

/// What a parse accepts beyond the plain grammar: names that stand for
/// atoms (conditions defined elsewhere, as guards over atoms write them),
/// `g(source, target)` references to the guard of another edge, and the
/// two restricted grammars of guards ([`Dialect::guards`]) and of affine
/// expressions ([`Dialect::affine`]).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Dialect {
    pub(super) atoms: BTreeSet<String>,
    pub(crate) guard_refs: bool,
    pub(crate) mode: Mode,
}

/// Which tokens and operands a [`Dialect`] reads.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) enum Mode {
    /// The whole language.
    #[default]
    Full,
    /// Guards: every name is an atom; only `!`, `&`, `|`, `\`, parentheses,
    /// `true` and `false`.
    Guards,
    /// Affine expressions: numbers, names, `+`, `-`, `*`, `/` (and unary
    /// `+`), parentheses around reals, comparisons, `:=` and `;`.
    Affine,
}

impl Dialect {
    /// The plain grammar: no atom names, no guard references.
    pub fn new() -> Dialect {
        Dialect::default()
    }

    /// The grammar of guards over named atoms (`(Q1 | Q2) & !FAR`): every
    /// name is an [`ExprKind::Atom`], and only `!`, `&`, `|`, `\`,
    /// parentheses, `true` and `false` are tokens (`&&`, numbers and
    /// arithmetic are errors); any Unicode whitespace separates tokens.
    /// With [`guard_refs`](Dialect::guard_refs), `g(source,target)` is read
    /// whole up to its `)`, whitespace removed, so mode ids need not be
    /// identifiers.
    pub fn guards() -> Dialect {
        Dialect {
            mode: Mode::Guards,
            ..Dialect::default()
        }
    }

    /// The grammar of affine expressions, comparisons and updates over
    /// discrete variables (`2 * a - b / 2 >= 1`, `a := a - 1; b := k`):
    /// numbers, names, `+`, `-` (also unary `+`), `*`, `/`, parentheses
    /// around real expressions, the comparisons `<= < >= > ==`, `:=` and
    /// `;` (see [`Assignment::parse_list_with`]); every name is a
    /// [`ExprKind::Name`], there are no function calls, `true` or `false`;
    /// any Unicode whitespace separates tokens.
    pub fn affine() -> Dialect {
        Dialect {
            mode: Mode::Affine,
            ..Dialect::default()
        }
    }

    /// Names that parse as [`ExprKind::Atom`] (conditions), not as reals.
    #[must_use]
    pub fn atoms<S: AsRef<str>>(mut self, names: impl IntoIterator<Item = S>) -> Dialect {
        self.atoms
            .extend(names.into_iter().map(|s| s.as_ref().to_string()));
        self
    }

    /// Whether `g(source, target)` parses as [`ExprKind::GuardRef`].
    #[must_use]
    pub fn guard_refs(mut self, on: bool) -> Dialect {
        self.guard_refs = on;
        self
    }

    /// What the grammar wants where an operand is missing.
    pub(super) fn operand(&self) -> &'static str {
        match self.mode {
            Mode::Full => "a number, a name, a function call, `-`, `!` or `(`",
            Mode::Guards => "an atom, `true`, `false`, `!` or `(`",
            Mode::Affine => "a number, a name or `(`",
        }
    }
}
