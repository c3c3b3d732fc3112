//! Affine expressions over the declared discrete variables, and the small
//! text syntax they are written in (`targets_left - 1`, `2 * a + b`,
//! `a >= 1`, `a := a - 1; b := max_bends`).
//!
//! The grammar is affine by construction: `*` and `/` need a constant on
//! one side (on the right for `/`), so every expression that parses is
//! `c0 + Σ c_i v_i` with its coefficients known exactly, which is what the
//! verifier's LPs need. Names are variables or named constants; numbers are
//! decimal (`1`, `0.5`, `1e3`). It is written here rather than taken from a
//! parser crate because it is forty lines of recursive descent whose only
//! job is to extract coefficients with positions for errors.

use super::atom::{Cmp, eq_margin};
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

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(&'static str),
}

fn tokens(text: &str) -> Result<Vec<(Tok, usize)>, ExprError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len()
                && (chars[i].is_ascii_alphanumeric()
                    || chars[i] == '.'
                    || ((chars[i] == '+' || chars[i] == '-') && matches!(chars[i - 1], 'e' | 'E')))
            {
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            let v: f64 = s.parse().map_err(|_| ExprError {
                column: col,
                message: format!("`{s}` is not a number"),
            })?;
            if !v.is_finite() {
                return Err(ExprError {
                    column: col,
                    message: format!("`{s}` is not finite"),
                });
            }
            out.push((Tok::Num(v), col));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push((Tok::Ident(chars[start..i].iter().collect()), col));
        } else {
            let two: String = chars[i..(i + 2).min(chars.len())].iter().collect();
            let op = match two.as_str() {
                ":=" => Some(":="),
                "<=" => Some("<="),
                ">=" => Some(">="),
                "==" => Some("=="),
                _ => None,
            };
            if let Some(op) = op {
                out.push((Tok::Op(op), col));
                i += 2;
                continue;
            }
            let op = match c {
                '+' => "+",
                '-' => "-",
                '*' => "*",
                '/' => "/",
                '(' => "(",
                ')' => ")",
                '<' => "<",
                '>' => ">",
                ';' => ";",
                _ => {
                    return Err(ExprError {
                        column: col,
                        message: format!("unexpected character `{c}`"),
                    });
                }
            };
            out.push((Tok::Op(op), col));
            i += 1;
        }
    }
    Ok(out)
}

struct Parser<'r> {
    toks: Vec<(Tok, usize)>,
    at: usize,
    end: usize,
    resolve: &'r dyn Fn(&str) -> Option<Name>,
}

impl Parser<'_> {
    fn col(&self) -> usize {
        self.toks.get(self.at).map_or(self.end, |t| t.1)
    }

    fn err<T>(&self, message: String) -> Result<T, ExprError> {
        Err(ExprError {
            column: self.col(),
            message,
        })
    }

    fn peek_op(&self) -> Option<&'static str> {
        match self.toks.get(self.at) {
            Some((Tok::Op(o), _)) => Some(o),
            _ => None,
        }
    }

    fn expr(&mut self) -> Result<Affine, ExprError> {
        let mut acc = self.term()?;
        while let Some(op @ ("+" | "-")) = self.peek_op() {
            self.at += 1;
            let rhs = self.term()?;
            acc = acc.plus(if op == "+" { 1.0 } else { -1.0 }, &rhs);
        }
        Ok(acc)
    }

    fn term(&mut self) -> Result<Affine, ExprError> {
        let mut acc = self.unary()?;
        while let Some(op @ ("*" | "/")) = self.peek_op() {
            let col = self.col();
            self.at += 1;
            let rhs = self.unary()?;
            let not_affine = |what: &str| ExprError {
                column: col,
                message: format!("{what}: the expression must be affine in the variables"),
            };
            acc = if op == "*" {
                if rhs.is_constant() {
                    acc.scaled(rhs.constant)
                } else if acc.is_constant() {
                    rhs.scaled(acc.constant)
                } else {
                    return Err(not_affine("a product of two variables"));
                }
            } else if !rhs.is_constant() {
                return Err(not_affine("a division by a variable"));
            } else if rhs.constant == 0.0 {
                return Err(ExprError {
                    column: col,
                    message: "division by zero".into(),
                });
            } else {
                acc.scaled(1.0 / rhs.constant)
            };
        }
        Ok(acc)
    }

    fn unary(&mut self) -> Result<Affine, ExprError> {
        if self.peek_op() == Some("-") {
            self.at += 1;
            return Ok(self.unary()?.scaled(-1.0));
        }
        if self.peek_op() == Some("+") {
            self.at += 1;
            return self.unary();
        }
        let Some((tok, col)) = self.toks.get(self.at).cloned() else {
            return self.err("expected a number, a name or `(`".into());
        };
        self.at += 1;
        match tok {
            Tok::Num(v) => Ok(Affine::constant(v)),
            Tok::Ident(name) => match (self.resolve)(&name) {
                Some(Name::Var(i)) => Ok(Affine::var(i)),
                Some(Name::Const(v)) => Ok(Affine::constant(v)),
                None => Err(ExprError {
                    column: col,
                    message: format!("unknown name `{name}` (not a declared variable or constant)"),
                }),
            },
            Tok::Op("(") => {
                let e = self.expr()?;
                if self.peek_op() != Some(")") {
                    return self.err("expected `)`".into());
                }
                self.at += 1;
                Ok(e)
            }
            Tok::Op(o) => Err(ExprError {
                column: col,
                message: format!("unexpected `{o}`"),
            }),
        }
    }

    fn done(&self) -> Result<(), ExprError> {
        if self.at < self.toks.len() {
            return self.err("unexpected text after the expression".into());
        }
        Ok(())
    }
}

fn parser<'r>(
    text: &str,
    resolve: &'r dyn Fn(&str) -> Option<Name>,
) -> Result<Parser<'r>, ExprError> {
    let toks = tokens(text)?;
    Ok(Parser {
        toks,
        at: 0,
        end: text.chars().count() + 1,
        resolve,
    })
}

/// Parses an affine expression.
pub(crate) fn parse_affine(
    text: &str,
    resolve: &dyn Fn(&str) -> Option<Name>,
) -> Result<Affine, ExprError> {
    let mut p = parser(text, resolve)?;
    let e = p.expr()?;
    p.done()?;
    Ok(e)
}

/// Parses a comparison `lhs (<= | < | >= | > | ==) rhs`.
pub(crate) fn parse_constraint(
    text: &str,
    resolve: &dyn Fn(&str) -> Option<Name>,
) -> Result<DiscreteConstraint, ExprError> {
    let mut p = parser(text, resolve)?;
    let lhs = p.expr()?;
    let cmp = match p.peek_op() {
        Some("<=") => Cmp::Le,
        Some("<") => Cmp::Lt,
        Some(">=") => Cmp::Ge,
        Some(">") => Cmp::Gt,
        Some("==") => Cmp::Eq,
        _ => return p.err("expected a comparison (<=, <, >=, >, ==)".into()),
    };
    p.at += 1;
    let rhs = p.expr()?;
    p.done()?;
    Ok(DiscreteConstraint {
        expr: lhs.plus(-1.0, &rhs),
        cmp,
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
    let mut p = parser(text, resolve)?;
    let mut out: Vec<(usize, Affine)> = Vec::new();
    while p.at < p.toks.len() {
        let col = p.col();
        let Some((Tok::Ident(name), _)) = p.toks.get(p.at).cloned() else {
            return p.err("expected `variable := expression`".into());
        };
        let Some(Name::Var(i)) = resolve(&name) else {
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
        p.at += 1;
        if p.peek_op() != Some(":=") {
            return p.err("expected `:=`".into());
        }
        p.at += 1;
        out.push((i, p.expr()?));
        match p.peek_op() {
            Some(";") => p.at += 1,
            None if p.at == p.toks.len() => {}
            _ => return p.err("expected `;` between assignments".into()),
        }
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

    #[test]
    fn substitution() {
        let e = parse_affine("2 * a + b", &names).unwrap();
        let s = e.substitute(0, &parse_affine("a - 1", &names).unwrap());
        assert_eq!(s, parse_affine("2 * a + b - 2", &names).unwrap());
    }
}
