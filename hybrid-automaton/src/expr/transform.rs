//! Rewriting trees: substituting expressions for names, binding names to
//! variables and numbers (with the arithmetic on numbers folded), and
//! splitting and joining conjunctions; what every front end does to the
//! expressions it reads.

use super::Span;
use super::ast::{Expr, ExprKind};

impl Expr {
    /// The tree with each name `n` for which `by(n)` is `Some(e)` replaced
    /// by `e` (all at once: a replacement is not substituted again). A
    /// condition substituted with a reset's right-hand sides says, of the
    /// state before the jump, what it says of the state after it.
    pub fn substitute(&self, by: &dyn Fn(&str) -> Option<Expr>) -> Expr {
        let s = |e: &Expr| Box::new(e.substitute(by));
        let kind = match &self.kind {
            ExprKind::Name(n) => match by(n) {
                Some(e) => return e,
                None => ExprKind::Name(n.clone()),
            },
            ExprKind::Num(_)
            | ExprKind::Bool(_)
            | ExprKind::Primed(_)
            | ExprKind::Atom(_)
            | ExprKind::GuardRef { .. } => self.kind.clone(),
            ExprKind::Neg(a) => ExprKind::Neg(s(a)),
            ExprKind::Binary(op, a, b) => ExprKind::Binary(*op, s(a), s(b)),
            ExprKind::Call(f, args) => {
                ExprKind::Call(*f, args.iter().map(|a| a.substitute(by)).collect())
            }
            ExprKind::Compare(c, a, b) => ExprKind::Compare(*c, s(a), s(b)),
            ExprKind::Not(a) => ExprKind::Not(s(a)),
            ExprKind::And(a, b) => ExprKind::And(s(a), s(b)),
            ExprKind::Or(a, b) => ExprKind::Or(s(a), s(b)),
            ExprKind::Diff(a, b) => ExprKind::Diff(s(a), s(b)),
        };
        Expr {
            kind,
            span: self.span,
        }
    }
}

/// The conjuncts of `e` (`a & b & c` gives `a`, `b`, `c`).
pub(crate) fn conjuncts(e: &Expr) -> Vec<&Expr> {
    let mut out = Vec::new();
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        match &e.kind {
            ExprKind::And(a, b) => {
                stack.push(b);
                stack.push(a);
            }
            _ => out.push(e),
        }
    }
    out
}

/// The conjunction of `parts` (`true` for none).
pub(crate) fn and_all(parts: Vec<Expr>) -> Expr {
    parts
        .into_iter()
        .reduce(|a, b| Expr::new(ExprKind::And(Box::new(a), Box::new(b))))
        .unwrap_or_else(|| Expr::new(ExprKind::Bool(true)))
}

/// A primed name bound to a number (`k'` with `k` a constant): what
/// [`rebind`] refuses of its own.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PrimedConstant(pub(crate) String);

impl std::fmt::Display for PrimedConstant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{0}'`: `{0}` is a constant", self.0)
    }
}

impl From<PrimedConstant> for String {
    fn from(p: PrimedConstant) -> String {
        p.to_string()
    }
}

/// What a name becomes when an expression is bound.
pub(crate) enum Bound {
    /// The system variable of this name.
    Name(String),
    /// A number.
    Value(f64),
}

/// `e` with every name (primed or not) replaced as `bind` says, and the
/// arithmetic on numbers alone folded (`a1*x0` with both bound to numbers
/// becomes one number); `Err` carries the span of the name `bind` refused
/// and why.
pub(crate) fn rebind<E: From<PrimedConstant>>(
    e: &Expr,
    bind: &dyn Fn(&str) -> Result<Bound, E>,
) -> Result<Expr, (Span, E)> {
    let r = |x: &Expr| rebind(x, bind).map(Box::new);
    let kind = match &e.kind {
        ExprKind::Num(v) => ExprKind::Num(*v),
        ExprKind::Bool(b) => ExprKind::Bool(*b),
        ExprKind::Name(n) => match bind(n).map_err(|k| (e.span, k))? {
            Bound::Name(m) => ExprKind::Name(m),
            Bound::Value(v) => return Ok(number(v)),
        },
        ExprKind::Primed(n) => match bind(n).map_err(|k| (e.span, k))? {
            Bound::Name(m) => ExprKind::Primed(m),
            Bound::Value(_) => return Err((e.span, PrimedConstant(n.clone()).into())),
        },
        ExprKind::Neg(a) => {
            let a = r(a)?;
            match (&a.kind, value(&a)) {
                (ExprKind::Neg(_), Some(v)) => return Ok(number(-v)),
                _ => ExprKind::Neg(a),
            }
        }
        ExprKind::Binary(op, a, b) => {
            let (a, b) = (r(a)?, r(b)?);
            if let (Some(x), Some(y)) = (value(&a), value(&b))
                && op.apply(x, y).is_finite()
            {
                return Ok(number(op.apply(x, y)));
            }
            ExprKind::Binary(*op, a, b)
        }
        ExprKind::Call(f, args) => {
            let args: Vec<Expr> = args
                .iter()
                .map(|a| rebind(a, bind))
                .collect::<Result<_, _>>()?;
            let values: Option<Vec<f64>> = args.iter().map(value).collect();
            if let Some(vs) = values {
                let v = match vs.as_slice() {
                    [x] => f.apply1(*x),
                    [x, rest @ ..] => rest.iter().fold(*x, |acc, &y| f.apply2(acc, y)),
                    [] => f64::NAN,
                };
                if v.is_finite() {
                    return Ok(number(v));
                }
            }
            ExprKind::Call(*f, args)
        }
        ExprKind::Compare(c, a, b) => ExprKind::Compare(*c, r(a)?, r(b)?),
        ExprKind::Not(a) => ExprKind::Not(r(a)?),
        ExprKind::And(a, b) => ExprKind::And(r(a)?, r(b)?),
        ExprKind::Or(a, b) => ExprKind::Or(r(a)?, r(b)?),
        ExprKind::Diff(a, b) => ExprKind::Diff(r(a)?, r(b)?),
        // The plain grammar SX is parsed in has no atoms or guard references.
        ExprKind::Atom(_) | ExprKind::GuardRef { .. } => e.kind.clone(),
    };
    Ok(Expr { kind, span: e.span })
}

/// The number `e` is, if it is a literal (`2`, or `-2` as `-(2)`).
pub(crate) fn value(e: &Expr) -> Option<f64> {
    match &e.kind {
        ExprKind::Num(v) => Some(*v),
        ExprKind::Neg(a) => match a.kind {
            ExprKind::Num(v) => Some(-v),
            _ => None,
        },
        _ => None,
    }
}

/// The literal `v`, negative ones as `-(|v|)` as the parser builds them.
pub(crate) fn number(v: f64) -> Expr {
    if v < 0.0 || (v == 0.0 && v.is_sign_negative()) {
        Expr::new(ExprKind::Neg(Box::new(Expr::num(-v))))
    } else {
        Expr::num(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{Names, Program};

    fn holds_expr(e: &Expr, x: &[f64]) -> bool {
        Program::compile(e, &Names::new(&["x", "y"]))
            .unwrap()
            .holds(x)
    }

    #[test]
    fn substitution_reads_the_state_before() {
        let inv = Expr::parse_condition("x >= 0 & y <= x").unwrap();
        let reset = |n: &str| match n {
            "x" => Some(Expr::parse_real("-y").unwrap()),
            "y" => Some(Expr::parse_real("x + 1").unwrap()),
            _ => None,
        };
        let pulled = inv.substitute(&reset);
        assert_eq!(pulled.to_string(), "-y >= 0 & x + 1 <= -y");
        // (x, y) = (-3, -1) maps to (1, -2): inside.
        assert!(holds_expr(&pulled, &[-3.0, -1.0]));
        assert!(!holds_expr(&pulled, &[0.0, 1.0]));
    }

    #[test]
    fn binding_folds_arithmetic_on_numbers() {
        let e = Expr::parse("a1*x - a1*x0 + sin(0) - -(-k)").unwrap();
        let bound = rebind(&e, &|n| {
            Ok::<_, String>(match n {
                "a1" => Bound::Value(-2.0),
                "x0" => Bound::Value(0.7),
                "k" => Bound::Value(3.0),
                other => Bound::Name(other.to_string()),
            })
        })
        .unwrap();
        assert_eq!(bound.to_string(), "-2 * x - -1.4 + 0 - 3");
    }

    #[test]
    fn negative_constants_print_as_the_parser_reads_them() {
        assert_eq!(number(-5.0).to_string(), "-5");
        assert_eq!(Expr::parse("-5").unwrap(), number(-5.0));
        assert_eq!(number(0.75).to_string(), "0.75");
    }
}
