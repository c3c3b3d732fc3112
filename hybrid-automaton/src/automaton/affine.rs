//! Affine expressions over the declared discrete variables, and the small
//! text syntax they are written in (`targets_left - 1`, `2 * a + b`,
//! `a >= 1`, `a := a - 1; b := max_bends`).
//!
//! The grammar is affine by construction: `*` and `/` need a constant on
//! one side (on the right for `/`), so every expression that parses is
//! `c0 + Σ c_i v_i` with its coefficients known exactly, which is what the
//! verifier's LPs need. Names are variables or named constants; numbers are
//! decimal (`1`, `0.5`, `1e3`). The text is parsed by [`crate::expr`] in
//! [`Dialect::affine`]; this module only folds the tree into coefficients
//! and refuses what is not affine, with the column of the offending token.

use super::atom::{Cmp, eq_margin};
use crate::expr::{Assignment, BinOp, Dialect, Expr, ExprKind, ParseError};
use serde::Serialize;
use std::fmt;

/// `constant + Σ coefficient · variable`, variables by index in declaration
/// order. Terms are sorted by variable and have non-zero coefficients.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Affine {
    /// `(variable index, coefficient)`, sorted, no zero coefficient.
    pub terms: Vec<(usize, f64)>,
    /// The constant term.
    pub constant: f64,
}

impl Affine {
    /// The constant `c`.
    pub fn constant(c: f64) -> Affine {
        Affine {
            terms: Vec::new(),
            constant: c,
        }
    }

    /// The variable with index `i`.
    pub fn var(i: usize) -> Affine {
        Affine {
            terms: vec![(i, 1.0)],
            constant: 0.0,
        }
    }

    /// The value at `v` (indexed by variable).
    pub fn eval(&self, v: &[f64]) -> f64 {
        self.constant
            + self
                .terms
                .iter()
                .map(|&(i, c)| c * v.get(i).copied().unwrap_or(f64::NAN))
                .sum::<f64>()
    }

    /// The coefficient of variable `i`.
    pub fn coefficient(&self, i: usize) -> f64 {
        self.terms.iter().find(|t| t.0 == i).map_or(0.0, |t| t.1)
    }

    /// `true` when no variable occurs.
    pub fn is_constant(&self) -> bool {
        self.terms.is_empty()
    }

    /// `self + k · other`.
    pub fn plus(&self, k: f64, other: &Affine) -> Affine {
        let mut terms = self.terms.clone();
        for &(i, c) in &other.terms {
            match terms.iter_mut().find(|t| t.0 == i) {
                Some(t) => t.1 += k * c,
                None => terms.push((i, k * c)),
            }
        }
        terms.retain(|t| t.1 != 0.0);
        terms.sort_by_key(|t| t.0);
        Affine {
            terms,
            constant: self.constant + k * other.constant,
        }
    }

    /// `k · self`.
    pub fn scaled(&self, k: f64) -> Affine {
        Affine::constant(0.0).plus(k, self)
    }

    /// `self` with variable `i` replaced by `by` (substitution).
    pub fn substitute(&self, i: usize, by: &Affine) -> Affine {
        let c = self.coefficient(i);
        if c == 0.0 {
            return self.clone();
        }
        let mut rest = self.clone();
        rest.terms.retain(|t| t.0 != i);
        rest.plus(c, by)
    }

    /// Printed with the variables' names.
    pub fn display<'a>(&'a self, names: &'a [String]) -> impl fmt::Display + 'a {
        AffineText { a: self, names }
    }
}

struct AffineText<'a> {
    a: &'a Affine,
    names: &'a [String],
}

impl fmt::Display for AffineText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for &(i, c) in &self.a.terms {
            let name = self.names.get(i).map_or("?", String::as_str);
            let mag = c.abs();
            match (first, c < 0.0) {
                (true, true) => f.write_str("-")?,
                (true, false) => {}
                (false, true) => f.write_str(" - ")?,
                (false, false) => f.write_str(" + ")?,
            }
            if mag != 1.0 {
                write!(f, "{mag} * ")?;
            }
            f.write_str(name)?;
            first = false;
        }
        let k = self.a.constant;
        if first {
            write!(f, "{k}")
        } else if k > 0.0 {
            write!(f, " + {k}")
        } else if k < 0.0 {
            write!(f, " - {}", -k)
        } else {
            Ok(())
        }
    }
}

/// A comparison `expr (cmp) 0` over the declared variables (an atom of
/// the discrete part, such as `targets_left >= 1`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscreteConstraint {
    /// The left-hand side minus the right-hand side.
    pub expr: Affine,
    /// The comparison with 0.
    pub cmp: Cmp,
    /// The text it was parsed from.
    pub text: String,
}

impl DiscreteConstraint {
    /// Whether the values `v` satisfy it (`==` within [`eq_margin`] of the
    /// constant).
    pub fn holds(&self, v: &[f64]) -> bool {
        cmp_zero(self.expr.eval(v), self.cmp, self.expr.constant)
    }
}

/// `l (cmp) 0`, `==` relative to the constant's size.
pub(crate) fn cmp_zero(l: f64, cmp: Cmp, scale: f64) -> bool {
    match cmp {
        Cmp::Le => l <= 0.0,
        Cmp::Lt => l < 0.0,
        Cmp::Ge => l >= 0.0,
        Cmp::Gt => l > 0.0,
        Cmp::Eq => l.abs() <= eq_margin(scale),
    }
}

/// A parse error: what is wrong and at which 1-based character column.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("column {column}: {message}")]
pub struct ExprError {
    /// 1-based column (in characters) of the offending token.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// What a name in an expression stands for.
pub(crate) enum Name {
    Var(usize),
    Const(f64),
}

/// The 1-based column, in characters, of byte `offset` of `text`.
fn column(text: &str, offset: usize) -> usize {
    text.get(..offset).map_or(0, |t| t.chars().count()) + 1
}

fn expr_error_of(text: &str, e: &ParseError) -> ExprError {
    ExprError {
        column: column(text, e.span.start),
        message: e.to_string(),
    }
}

/// Byte offset of the binary operator of `e` (`a * b`): the first
/// character after the left operand that is not whitespace (the left
/// operand's span covers its own parentheses).
fn operator_at(text: &str, left: &Expr) -> usize {
    let end = left.span.end.min(text.len());
    text.get(end..)
        .and_then(|rest| rest.char_indices().find(|(_, c)| !c.is_whitespace()))
        .map_or(end, |(i, _)| end + i)
}

/// The affine form of the real expression `e` (parsed from `text` in
/// [`Dialect::affine`]): sums, negation, and products and quotients with a
/// constant side, folded in `f64` in the order written.
fn affine_of(
    text: &str,
    e: &Expr,
    resolve: &dyn Fn(&str) -> Option<Name>,
) -> Result<Affine, ExprError> {
    let at = |offset: usize, message: String| ExprError {
        column: column(text, offset),
        message,
    };
    match &e.kind {
        ExprKind::Num(v) => Ok(Affine::constant(*v)),
        ExprKind::Name(name) => match resolve(name) {
            Some(Name::Var(i)) => Ok(Affine::var(i)),
            Some(Name::Const(v)) => Ok(Affine::constant(v)),
            None => Err(at(
                e.span.start,
                format!("unknown name `{name}` (not a declared variable or constant)"),
            )),
        },
        ExprKind::Neg(x) => Ok(affine_of(text, x, resolve)?.scaled(-1.0)),
        ExprKind::Binary(op, x, y) => {
            let l = affine_of(text, x, resolve)?;
            let r = affine_of(text, y, resolve)?;
            let not_affine = |what: &str| {
                at(
                    operator_at(text, x),
                    format!("{what}: the expression must be affine in the variables"),
                )
            };
            match op {
                BinOp::Add => Ok(l.plus(1.0, &r)),
                BinOp::Sub => Ok(l.plus(-1.0, &r)),
                BinOp::Mul if r.is_constant() => Ok(l.scaled(r.constant)),
                BinOp::Mul if l.is_constant() => Ok(r.scaled(l.constant)),
                BinOp::Mul => Err(not_affine("a product of two variables")),
                BinOp::Div if !r.is_constant() => Err(not_affine("a division by a variable")),
                BinOp::Div if r.constant == 0.0 => {
                    Err(at(operator_at(text, x), "division by zero".into()))
                }
                BinOp::Div => Ok(l.scaled(1.0 / r.constant)),
                BinOp::Pow => Err(not_affine("a power")),
            }
        }
        _ => Err(at(
            e.span.start,
            format!(
                "expected an affine expression, found `{}`",
                text.get(e.span.start..e.span.end).unwrap_or_default()
            ),
        )),
    }
}

/// Parses an affine expression.
pub(crate) fn parse_affine(
    text: &str,
    resolve: &dyn Fn(&str) -> Option<Name>,
) -> Result<Affine, ExprError> {
    let e = Expr::parse_with(text, &Dialect::affine()).map_err(|e| expr_error_of(text, &e))?;
    affine_of(text, &e, resolve)
}

/// Parses a comparison `lhs (<= | < | >= | > | ==) rhs`.
pub(crate) fn parse_constraint(
    text: &str,
    resolve: &dyn Fn(&str) -> Option<Name>,
) -> Result<DiscreteConstraint, ExprError> {
    let e = Expr::parse_with(text, &Dialect::affine()).map_err(|e| expr_error_of(text, &e))?;
    let ExprKind::Compare(cmp, lhs, rhs) = &e.kind else {
        // A real expression lacks its comparison at its end; a chain
        // `a <= b <= c` has one comparison too many.
        let offset = match &e.kind {
            ExprKind::And(first, _) => operator_at(text, first),
            _ => e.span.end,
        };
        return Err(ExprError {
            column: column(text, offset),
            message: "expected a comparison (<=, <, >=, >, ==)".into(),
        });
    };
    let lhs = affine_of(text, lhs, resolve)?;
    let rhs = affine_of(text, rhs, resolve)?;
    Ok(DiscreteConstraint {
        expr: lhs.plus(-1.0, &rhs),
        cmp: *cmp,
        text: text.trim().to_string(),
    })
}

/// Parses assignments `v := expr; w := expr` (a trailing `;` is allowed).
/// Each name on the left must be a variable, assigned at most once; the
/// right-hand sides read the values before the update.
pub(crate) fn parse_assignments(
    text: &str,
    resolve: &dyn Fn(&str) -> Option<Name>,
) -> Result<Vec<(usize, Affine)>, ExprError> {
    let list = Assignment::parse_list_with(text, &Dialect::affine())
        .map_err(|e| expr_error_of(text, &e))?;
    let mut out: Vec<(usize, Affine)> = Vec::new();
    for a in &list {
        let col = column(text, a.target_span.start);
        let name = &a.target;
        let Some(Name::Var(i)) = resolve(name) else {
            return Err(ExprError {
                column: col,
                message: format!("`{name}` is not a declared variable"),
            });
        };
        if out.iter().any(|(j, _)| *j == i) {
            return Err(ExprError {
                column: col,
                message: format!("`{name}` is assigned twice"),
            });
        }
        out.push((i, affine_of(text, &a.value, resolve)?));
    }
    out.sort_by_key(|a| a.0);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: &str) -> Option<Name> {
        match n {
            "a" => Some(Name::Var(0)),
            "b" => Some(Name::Var(1)),
            "k" => Some(Name::Const(3.0)),
            _ => None,
        }
    }

    #[test]
    fn affine_expressions_have_exact_coefficients() {
        let e = parse_affine("2 * a - (b - k) / 2 + 1", &names).unwrap();
        assert_eq!(e.terms, vec![(0, 2.0), (1, -0.5)]);
        assert_eq!(e.constant, 2.5);
        assert_eq!(e.eval(&[1.0, 4.0]), 2.0 - 2.0 + 2.5);
        let n = ["a".to_string(), "b".to_string()];
        assert_eq!(e.display(&n).to_string(), "2 * a - 0.5 * b + 2.5");
        assert_eq!(
            parse_affine("-a", &names).unwrap().display(&n).to_string(),
            "-a"
        );
        assert_eq!(
            parse_affine("a - a", &names).unwrap(),
            Affine::constant(0.0)
        );
    }

    #[test]
    fn errors_name_the_column() {
        let e = parse_affine("a * b", &names).unwrap_err();
        assert_eq!(e.column, 3);
        assert!(e.message.contains("affine"), "{e}");
        assert_eq!(parse_affine("a + zz", &names).unwrap_err().column, 5);
        assert_eq!(parse_affine("a +", &names).unwrap_err().column, 4);
        assert_eq!(parse_affine("a / 0", &names).unwrap_err().column, 3);
        assert_eq!(parse_affine("a $", &names).unwrap_err().column, 3);
        assert!(parse_affine("(a", &names).is_err());
        assert!(parse_affine("1e400", &names).is_err());
    }

    #[test]
    fn constraints_and_assignments() {
        let c = parse_constraint("a >= b + 1", &names).unwrap();
        assert_eq!(c.cmp, Cmp::Ge);
        assert!(c.holds(&[3.0, 2.0]));
        assert!(!c.holds(&[2.5, 2.0]));
        assert!(parse_constraint("a + 1", &names).is_err());
        let u = parse_assignments("b := k; a := a - 1;", &names).unwrap();
        assert_eq!(u[0].0, 0);
        assert_eq!(u[0].1, parse_affine("a - 1", &names).unwrap());
        assert_eq!(u[1], (1, Affine::constant(3.0)));
        assert!(parse_assignments("a := 1; a := 2", &names).is_err());
        assert!(parse_assignments("k := 1", &names).is_err());
        assert!(parse_assignments("a = 1", &names).is_err());
        assert!(parse_assignments("", &names).unwrap().is_empty());
    }

    /// The column and message of the error of `text` as an affine expression.
    fn refused(text: &str) -> (usize, String) {
        let e = parse_affine(text, &names).unwrap_err();
        (e.column, e.message)
    }

    #[test]
    fn every_refusal_has_a_column_and_a_reason() {
        let (c, m) = refused("a * b");
        assert_eq!(
            (c, m.as_str()),
            (
                3,
                "a product of two variables: the expression must be affine in the variables"
            )
        );
        let (c, m) = refused("(a + 1) * (b)");
        assert_eq!(c, 9, "{m}");
        let (c, m) = refused("2 / a");
        assert_eq!(
            (c, m.as_str()),
            (
                3,
                "a division by a variable: the expression must be affine in the variables"
            )
        );
        assert_eq!(refused("a / 0"), (3, "division by zero".into()));
        assert_eq!(refused("a / (k - 3)"), (3, "division by zero".into()));
        let (c, m) = refused("zz");
        assert_eq!(
            (c, m.as_str()),
            (1, "unknown name `zz` (not a declared variable or constant)")
        );
        let (c, m) = refused("1e400");
        assert_eq!((c, m.as_str()), (1, "`1e400` is not a finite number"));
        assert_eq!(refused("a $"), (3, "unexpected character `$`".into()));
        assert_eq!(refused("a + é"), (5, "unexpected character `é`".into()));
        assert_eq!(refused("é + a").0, 1);
        // Numbers run on over letters, as they always have.
        assert_eq!(refused("2e").1, "`2e` is not a finite number");
        assert_eq!(refused("1x").1, "`1x` is not a finite number");
        assert_eq!(refused("(a").0, 3);
        assert_eq!(refused("").0, 1);
        assert_eq!(refused("a b").0, 3);
        // What the full expression language has and affine text has not.
        for (text, column) in [
            ("a ^ 2", 3),
            ("abs(a)", 4),
            ("a'", 2),
            ("pi", 1),
            ("true", 1),
            ("a = 1", 3),
            ("a & b", 3),
            ("a <= b", 1),
            ("(a <= b) + 1", 2),
        ] {
            assert_eq!(refused(text).0, column, "{text}: {}", refused(text).1);
        }
        let deep = format!("{}a{}", "(".repeat(300), ")".repeat(300));
        assert!(
            refused(&deep).1.contains("nested deeper"),
            "{}",
            refused(&deep).1
        );
    }

    #[test]
    fn accepted_forms_fold_as_written() {
        let e = |t: &str| parse_affine(t, &names).unwrap();
        assert_eq!(e("+a"), Affine::var(0));
        assert_eq!(e("- + - a"), Affine::var(0));
        assert_eq!(e("k * +2"), Affine::constant(6.0));
        assert_eq!(e("a\u{a0}+\tb"), e("a + b"));
        assert_eq!(e("1. + .5 + 1e+1"), Affine::constant(11.5));
        let long = vec!["a"; 400].join(" + ");
        assert_eq!(e(&long).terms, vec![(0, 400.0)]);
        let long = vec!["a"; 400].join(" - ");
        assert_eq!(e(&long).terms, vec![(0, -398.0)]);
    }

    #[test]
    fn constraint_and_assignment_refusals() {
        let c = |t: &str| parse_constraint(t, &names).unwrap_err();
        assert_eq!(c("a + 1").column, 6);
        assert!(c("a + 1").message.contains("expected a comparison"));
        assert_eq!(c("a <= b <= 1").column, 8);
        assert_eq!(c("a <= b * a").column, 8);
        assert_eq!(c("(a <= b)").column, 2);
        assert_eq!(c("a >= 1 & b >= 1").column, 8);
        let u = |t: &str| parse_assignments(t, &names).unwrap_err();
        assert_eq!(u("a := 1 b := 2").column, 8);
        assert_eq!(u("a := 1; a := 2").column, 9);
        assert_eq!(u("b := 1; k := 2").column, 9);
        assert_eq!(u("a := a * b").column, 8);
        assert_eq!(u("a' := 1").column, 2);
        assert_eq!(u("a := ").column, 6);
        assert_eq!(u("a := 1;;").column, 8);
        assert_eq!(u("; a := 1").column, 1);
        let c = parse_constraint("  a == 2  ", &names).unwrap();
        assert_eq!((c.cmp, c.text.as_str()), (Cmp::Eq, "a == 2"));
    }

    #[test]
    fn substitution() {
        let e = parse_affine("2 * a + b", &names).unwrap();
        let s = e.substitute(0, &parse_affine("a - 1", &names).unwrap());
        assert_eq!(s, parse_affine("2 * a + b - 2", &names).unwrap());
    }
}
