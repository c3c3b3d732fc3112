//! Guards: boolean expressions over named atoms (the sets `g(q_i, q_j)` of
//! the tuple, written `(A | B) \ C`). The grammar is on [`Guard`].

use crate::expr::{Dialect, Expr, ExprKind, MAX_EXPR_DEPTH, ParseError, ParseErrorKind};
use std::collections::BTreeSet;
use std::fmt;

/// Deepest nesting [`Guard::parse`] accepts (and the builder accepts in
/// guards built in code), so that evaluating a guard never exhausts the stack.
pub const MAX_GUARD_DEPTH: usize = 200;

// `Guard::parse` relies on the expression parser's depth bound, which
// counts nesting as `Guard::depth` does.
const _: () = assert!(MAX_GUARD_DEPTH == MAX_EXPR_DEPTH);

/// Errors in the text of a guard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GuardParseError {
    /// A character that is no part of the grammar.
    #[error("unexpected character `{ch}` at byte {pos}")]
    UnexpectedChar {
        /// Byte offset in the text.
        pos: usize,
        /// The character.
        ch: char,
    },
    /// A token where another was expected.
    #[error("expected {expected} at byte {pos}, found `{found}`")]
    Unexpected {
        /// Byte offset in the text.
        pos: usize,
        /// What the grammar wanted there.
        expected: &'static str,
        /// The token found.
        found: String,
    },
    /// The text ended too early.
    #[error("expected {expected} at the end of the guard")]
    UnexpectedEnd {
        /// What the grammar wanted there.
        expected: &'static str,
    },
    /// Nesting deeper than [`MAX_GUARD_DEPTH`].
    #[error("guard nested deeper than {max} levels")]
    TooDeep {
        /// The limit.
        max: usize,
    },
}

impl From<ParseError> for GuardParseError {
    /// The error of the expression parser in [`Dialect::guards`], as guards
    /// have always reported it.
    fn from(e: ParseError) -> GuardParseError {
        let pos = e.span.start;
        match e.kind {
            ParseErrorKind::UnexpectedChar { ch } => GuardParseError::UnexpectedChar { pos, ch },
            ParseErrorKind::Unexpected { expected, found } => GuardParseError::Unexpected {
                pos,
                expected,
                found,
            },
            ParseErrorKind::UnexpectedEnd { expected } => {
                GuardParseError::UnexpectedEnd { expected }
            }
            ParseErrorKind::TooDeep { .. } => GuardParseError::TooDeep {
                max: MAX_GUARD_DEPTH,
            },
            // The other errors (numbers, functions, types, references)
            // concern tokens the guard dialect does not produce, or that
            // `Guard::parse` does not allow; each names its place.
            kind => GuardParseError::Unexpected {
                pos,
                expected: "a guard",
                found: kind.to_string(),
            },
        }
    }
}

/// A guard: a boolean expression over named atoms, with `|` for ∪, `&` for
/// ∩, `!` for the complement and `\` for the relative complement of eqs.
/// 8–10 (`Diff(a, b)` is `a \ b`, i.e. `a & !b`).
///
/// # Grammar
///
/// ```text
/// or    := diff ( '|' diff )*
/// diff  := and  ( '\' and )*          (left-associative: a \ b \ c = (a \ b) \ c)
/// and   := not  ( '&' not )*
/// not   := '!' not | atom
/// atom  := 'true' | 'false' | IDENT | '(' or ')'
/// IDENT := [A-Za-z_][A-Za-z0-9_]*     (except `true` and `false`)
/// ```
///
/// Precedence, tightest first: `!`, `&`, `\`, `|`. So `A | B \ C & D` reads
/// `A | (B \ (C & D))`. Whitespace is ignored. Binary operators associate to
/// the left, and [`Display`](std::fmt::Display) prints the fewest
/// parentheses that parse back to the same tree:
/// `Guard::parse(&g.to_string()) == Ok(g)`, e.g. `(Q1 | Q2) & !FAR`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub enum Guard {
    /// Always holds (the default).
    #[default]
    True,
    /// Never holds.
    False,
    /// A named atom (declared on the builder).
    Atom(String),
    /// Complement.
    Not(Box<Guard>),
    /// Intersection.
    And(Box<Guard>, Box<Guard>),
    /// Union.
    Or(Box<Guard>, Box<Guard>),
    /// Relative complement `a \ b` = `a & !b`.
    Diff(Box<Guard>, Box<Guard>),
}

impl Guard {
    /// The guard with each atom for which `value` gives a truth value
    /// replaced by it, and the constants folded away (`A & true` is `A`,
    /// `A | false` is `A`, `A \ false` is `A`, `!true` is `false`).
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::automaton::Guard;
    /// let g = Guard::parse("FAR | ((Q1 | Q2) & NO_BEND_LEFT)").unwrap();
    /// let printed = g.with_atoms(&|a| (a == "NO_BEND_LEFT").then_some(false));
    /// assert_eq!(printed.to_string(), "FAR");
    /// ```
    pub fn with_atoms(&self, value: &dyn Fn(&str) -> Option<bool>) -> Guard {
        let lit = |b: bool| if b { Guard::True } else { Guard::False };
        match self {
            Guard::True | Guard::False => self.clone(),
            Guard::Atom(a) => value(a).map_or_else(|| self.clone(), lit),
            Guard::Not(g) => match g.with_atoms(value) {
                Guard::True => Guard::False,
                Guard::False => Guard::True,
                g => Guard::Not(Box::new(g)),
            },
            Guard::And(a, b) => match (a.with_atoms(value), b.with_atoms(value)) {
                (Guard::False, _) | (_, Guard::False) => Guard::False,
                (Guard::True, g) | (g, Guard::True) => g,
                (a, b) => Guard::And(Box::new(a), Box::new(b)),
            },
            Guard::Or(a, b) => match (a.with_atoms(value), b.with_atoms(value)) {
                (Guard::True, _) | (_, Guard::True) => Guard::True,
                (Guard::False, g) | (g, Guard::False) => g,
                (a, b) => Guard::Or(Box::new(a), Box::new(b)),
            },
            Guard::Diff(a, b) => match (a.with_atoms(value), b.with_atoms(value)) {
                (Guard::False, _) | (_, Guard::True) => Guard::False,
                (g, Guard::False) => g,
                (Guard::True, b) => Guard::Not(Box::new(b)),
                (a, b) => Guard::Diff(Box::new(a), Box::new(b)),
            },
        }
    }

    /// Parses the grammar above, with [`Expr::parse_with`] in
    /// [`Dialect::guards`]; nesting deeper than [`MAX_GUARD_DEPTH`] is an
    /// error.
    ///
    /// # Errors
    ///
    /// A [`GuardParseError`] with the byte offset: an empty text, a token that
    /// is not `!`, `&`, `|`, `\\`, a parenthesis, `true`, `false` or an atom name,
    /// two atoms with no operator between them, an unclosed parenthesis, or a
    /// nesting deeper than the limit.
    pub fn parse(text: &str) -> Result<Guard, GuardParseError> {
        let e = Expr::parse_with(text, &Dialect::guards()).map_err(GuardParseError::from)?;
        Guard::of_expr(&e, &mut |leaf| {
            Err(GuardParseError::Unexpected {
                pos: leaf.span.start,
                expected: "an atom",
                found: leaf.to_string(),
            })
        })
    }

    /// The guard of a condition parsed in [`Dialect::guards`]: its atoms
    /// become [`Guard::Atom`], and every other leaf (a `g(..)` reference,
    /// or a comparison in another dialect) is what `other` makes of it.
    pub(crate) fn of_expr<E>(
        e: &Expr,
        other: &mut dyn FnMut(&Expr) -> Result<Guard, E>,
    ) -> Result<Guard, E> {
        e.skeleton(&mut |leaf| match &leaf.kind {
            ExprKind::Atom(name) => Ok(Guard::Atom(name.clone())),
            _ => other(leaf),
        })
    }

    /// The atom `name`.
    pub fn atom(name: &str) -> Guard {
        Guard::Atom(name.to_string())
    }

    /// `self & o`.
    pub fn and(self, o: Guard) -> Guard {
        Guard::And(Box::new(self), Box::new(o))
    }

    /// `self | o`.
    pub fn or(self, o: Guard) -> Guard {
        Guard::Or(Box::new(self), Box::new(o))
    }

    /// `!self`.
    #[allow(clippy::should_implement_trait)] // the name the API contract uses
    pub fn not(self) -> Guard {
        Guard::Not(Box::new(self))
    }

    /// `self \ o`, the relative complement.
    pub fn minus(self, o: Guard) -> Guard {
        Guard::Diff(Box::new(self), Box::new(o))
    }

    /// The names of the atoms the guard mentions.
    pub fn atoms(&self) -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        self.collect_atoms(&mut out);
        out
    }

    fn collect_atoms(&self, out: &mut BTreeSet<String>) {
        match self {
            Guard::True | Guard::False => {}
            Guard::Atom(a) => {
                out.insert(a.clone());
            }
            Guard::Not(g) => g.collect_atoms(out),
            Guard::And(a, b) | Guard::Or(a, b) | Guard::Diff(a, b) => {
                a.collect_atoms(out);
                b.collect_atoms(out);
            }
        }
    }

    /// Nesting depth (an atom has depth 1).
    pub fn depth(&self) -> usize {
        match self {
            Guard::True | Guard::False | Guard::Atom(_) => 1,
            Guard::Not(g) => 1 + g.depth(),
            Guard::And(a, b) | Guard::Or(a, b) | Guard::Diff(a, b) => 1 + a.depth().max(b.depth()),
        }
    }

    /// The reference semantics: evaluates the guard with `value_of` giving
    /// each atom's truth value. Short-circuits left to right.
    pub fn eval(&self, value_of: &mut dyn FnMut(&str) -> bool) -> bool {
        match self {
            Guard::True => true,
            Guard::False => false,
            Guard::Atom(a) => value_of(a),
            Guard::Not(g) => !g.eval(value_of),
            Guard::And(a, b) => a.eval(value_of) && b.eval(value_of),
            Guard::Or(a, b) => a.eval(value_of) || b.eval(value_of),
            Guard::Diff(a, b) => a.eval(value_of) && !b.eval(value_of),
        }
    }

    /// Binding strength for printing: larger binds tighter.
    fn precedence(&self) -> u8 {
        match self {
            Guard::Or(..) => 1,
            Guard::Diff(..) => 2,
            Guard::And(..) => 3,
            Guard::Not(_) => 4,
            Guard::True | Guard::False | Guard::Atom(_) => 5,
        }
    }

    fn fmt_at(&self, f: &mut fmt::Formatter<'_>, min: u8) -> fmt::Result {
        let own = self.precedence();
        if own < min {
            f.write_str("(")?;
            self.fmt_at(f, 0)?;
            return f.write_str(")");
        }
        match self {
            Guard::True => f.write_str("true"),
            Guard::False => f.write_str("false"),
            Guard::Atom(a) => f.write_str(a),
            Guard::Not(g) => {
                f.write_str("!")?;
                g.fmt_at(f, own)
            }
            Guard::And(a, b) | Guard::Or(a, b) | Guard::Diff(a, b) => {
                let op = match self {
                    Guard::And(..) => " & ",
                    Guard::Or(..) => " | ",
                    _ => " \\ ",
                };
                // Left-associative: the left operand may have the same
                // precedence, the right one must bind tighter.
                a.fmt_at(f, own)?;
                f.write_str(op)?;
                b.fmt_at(f, own + 1)
            }
        }
    }
}

impl std::ops::BitAnd for Guard {
    type Output = Guard;
    /// `a & b`, the intersection.
    fn bitand(self, o: Guard) -> Guard {
        self.and(o)
    }
}

impl std::ops::BitOr for Guard {
    type Output = Guard;
    /// `a | b`, the union.
    fn bitor(self, o: Guard) -> Guard {
        self.or(o)
    }
}

impl std::ops::Not for Guard {
    type Output = Guard;
    /// `!a`, the complement.
    fn not(self) -> Guard {
        Guard::Not(Box::new(self))
    }
}

impl fmt::Display for Guard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_at(f, 0)
    }
}

impl std::str::FromStr for Guard {
    type Err = GuardParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Guard::parse(s)
    }
}

impl serde::Serialize for Guard {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Guard {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Guard::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// `true` when `name` is a valid atom identifier of the grammar.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_') && name != "true" && name != "false"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Guard {
        Guard::parse(s).unwrap()
    }

    #[test]
    fn precedence_is_not_and_diff_or() {
        let a = || Guard::atom("A");
        let b = || Guard::atom("B");
        let c = || Guard::atom("C");
        let d = || Guard::atom("D");
        assert_eq!(p("A | B \\ C & D"), a().or(b().minus(c().and(d()))));
        assert_eq!(p("!A & B"), a().not().and(b()));
        assert_eq!(p("A \\ B \\ C"), a().minus(b()).minus(c()));
        assert_eq!(p("(A | B) & !C"), a().or(b()).and(c().not()));
        assert_eq!(p("(A | B) & !C"), (a() | b()) & !c());
    }

    #[test]
    fn display_uses_minimal_parentheses() {
        let g = Guard::atom("Q1")
            .or(Guard::atom("Q2"))
            .and(Guard::atom("FAR").not());
        assert_eq!(g.to_string(), "(Q1 | Q2) & !FAR");
        assert_eq!(p("A & (B & C)").to_string(), "A & (B & C)");
        assert_eq!(p("(A & B) & C").to_string(), "A & B & C");
        assert_eq!(p("!(A | B)").to_string(), "!(A | B)");
        assert_eq!(p("(A \\ B) | C").to_string(), "A \\ B | C");
        assert_eq!(p("A \\ (B | C)").to_string(), "A \\ (B | C)");
    }

    #[test]
    fn round_trip_is_structural() {
        for s in [
            "true",
            "!false",
            "A | B | C",
            "A | (B | C)",
            "!!A",
            "(Q1 | Q2) \\ FAR",
            "A & !(B \\ C) | D",
            "A \\ (B \\ C)",
        ] {
            let g = p(s);
            assert_eq!(p(&g.to_string()), g, "{s}");
        }
    }

    #[test]
    fn errors_state_where() {
        assert!(matches!(
            Guard::parse("A + B"),
            Err(GuardParseError::UnexpectedChar { pos: 2, ch: '+' })
        ));
        assert!(matches!(
            Guard::parse("A &"),
            Err(GuardParseError::UnexpectedEnd { .. })
        ));
        assert!(matches!(
            Guard::parse("(A"),
            Err(GuardParseError::UnexpectedEnd { .. })
        ));
        assert!(matches!(
            Guard::parse("A B"),
            Err(GuardParseError::Unexpected { pos: 2, .. })
        ));
        assert!(matches!(
            Guard::parse(""),
            Err(GuardParseError::UnexpectedEnd { .. })
        ));
        let deep = format!("{}A{}", "(".repeat(500), ")".repeat(500));
        assert!(matches!(
            Guard::parse(&deep),
            Err(GuardParseError::TooDeep { .. })
        ));
        let nots = format!("{}A", "!".repeat(500));
        assert!(matches!(
            Guard::parse(&nots),
            Err(GuardParseError::TooDeep { .. })
        ));
        let chain = vec!["A"; 1000].join(" & ");
        assert!(matches!(
            Guard::parse(&chain),
            Err(GuardParseError::TooDeep { .. })
        ));
        assert!(Guard::parse(&vec!["A"; 100].join(" & ")).is_ok());
        assert!(Guard::parse("é").is_err());
    }

    #[test]
    fn only_the_guard_grammar_is_accepted() {
        // Tokens of the full expression language are no part of guards.
        for (text, pos, ch) in [
            ("A + B", 2, '+'),
            ("A < B", 2, '<'),
            ("1", 0, '1'),
            ("A'", 1, '\''),
            ("A , B", 2, ','),
        ] {
            assert_eq!(
                Guard::parse(text),
                Err(GuardParseError::UnexpectedChar { pos, ch }),
                "{text}"
            );
        }
        // `&&` is two `&`, the second where an operand belongs.
        assert_eq!(
            Guard::parse("A && B"),
            Err(GuardParseError::Unexpected {
                pos: 3,
                expected: "an atom, `true`, `false`, `!` or `(`",
                found: "&".into(),
            })
        );
        // A name before `(` is an atom, not a function call.
        assert!(matches!(
            Guard::parse("sin(A)"),
            Err(GuardParseError::Unexpected { pos: 3, .. })
        ));
        // `g(..)` is only a reference in bound files.
        assert!(Guard::parse("g(a,b)").is_err());
        assert_eq!(
            Guard::parse("(A").unwrap_err().to_string(),
            "expected `)` at the end of the guard"
        );
        let deep = format!("{}A{}", "(".repeat(201), ")".repeat(201));
        assert_eq!(
            Guard::parse(&deep).unwrap_err().to_string(),
            "guard nested deeper than 200 levels"
        );
        assert_eq!(
            Guard::parse("A é").unwrap_err(),
            GuardParseError::UnexpectedChar { pos: 2, ch: 'é' }
        );
    }

    #[test]
    fn any_whitespace_separates_and_the_depth_limit_is_exact() {
        assert_eq!(p("A\u{a0}&\tB\n| C"), p("A & B | C"));
        let at_limit = format!("{}A{}", "(".repeat(200), ")".repeat(200));
        assert_eq!(p(&at_limit), Guard::atom("A"));
        let nots = format!("{}A", "!".repeat(199));
        assert_eq!(p(&nots).depth(), 200);
    }

    #[test]
    fn eval_follows_set_semantics() {
        let g = p("(A | B) \\ C");
        let val = |a: bool, b: bool, c: bool| {
            g.eval(&mut |n| match n {
                "A" => a,
                "B" => b,
                _ => c,
            })
        };
        assert!(val(true, false, false));
        assert!(!val(true, false, true));
        assert!(!val(false, false, false));
    }

    #[test]
    fn identifiers() {
        assert!(is_identifier("FAR"));
        assert!(is_identifier("_q1"));
        assert!(!is_identifier("1q"));
        assert!(!is_identifier("true"));
        assert!(!is_identifier(""));
        assert!(!is_identifier("a-b"));
    }
}
