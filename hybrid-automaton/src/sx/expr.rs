//! SX expressions through the core's expression language: parsing a piece
//! of a file with its errors placed in the file, splitting the conjunctions
//! SpaceEx writes (`v := -c*v & x := 0`, `loc(a) == l & x <= 1`), and
//! binding a tree's names to the system's variables and folded constants.

use super::error::{SxError, SxErrorKind};
use super::source::{Source, SxText};
use crate::expr::{Assignment, CompileError, Expr, ExprKind, ParseError, Span};

/// The byte ranges of `text` between the separators `sep` (`&`/`&&` or
/// `|`/`||`) that stand outside parentheses.
pub(crate) fn split_top(text: &str, sep: u8) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut depth = 0i64;
    let mut start = 0;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'(' => depth += 1,
            b')' => depth -= 1,
            b if b == sep && depth == 0 => {
                out.push((start, i));
                i += if bytes.get(i + 1) == Some(&sep) { 2 } else { 1 };
                start = i;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out.push((start, bytes.len()));
    out
}

/// A piece of a file: its text, and the element it is in.
pub(crate) struct Piece<'a> {
    pub(crate) source: &'a Source,
    pub(crate) text: &'a SxText,
    pub(crate) element: &'a str,
}

impl Piece<'_> {
    /// The error `kind` at byte `at` of the piece's text.
    pub(crate) fn error(&self, at: usize, kind: SxErrorKind) -> SxError {
        kind.at(self.source, self.text.file_offset(at), self.element)
    }

    /// The error `kind` at the start of `span` of the text from `offset`.
    pub(crate) fn error_in(&self, offset: usize, span: Span, kind: SxErrorKind) -> SxError {
        self.error(offset + span.start, kind)
    }

    fn parse_error(&self, offset: usize, e: &ParseError) -> SxError {
        self.error_in(
            offset,
            e.span,
            SxErrorKind::Expression {
                reason: e.to_string(),
            },
        )
    }

    /// A compile error (an unknown name, mostly) at its place.
    pub(crate) fn compile_error(&self, offset: usize, e: &CompileError) -> SxError {
        self.error_in(
            offset,
            e.span,
            SxErrorKind::Expression {
                reason: e.to_string(),
            },
        )
    }

    /// The condition in bytes `range` of the text.
    pub(crate) fn condition(&self, range: (usize, usize)) -> Result<Expr, SxError> {
        let t = &self.text.as_str()[range.0..range.1];
        Expr::parse_condition(t).map_err(|e| self.parse_error(range.0, &e))
    }
}

/// Assignments and relations on primed variables, each with its byte.
type AssignmentParts = (Vec<(Assignment, usize)>, Vec<(Expr, usize)>);

impl Piece<'_> {
    /// The parts of an assignment joined by `&`: the assignments `x := e`
    /// and `x' == e`, and the relations on primed variables (`0 <= x' <=
    /// 0.1`, `x' >= x - 1`), each with the byte where it starts.
    pub(crate) fn assignments_and_relations(&self) -> Result<AssignmentParts, SxError> {
        let text = self.text.as_str();
        let mut out = (Vec::new(), Vec::new());
        if text.trim() == "true" {
            return Ok(out);
        }
        for (a, b) in split_top(text, b'&') {
            let part = &text[a..b];
            let lead = part.len() - part.trim_start().len();
            let at = a + lead;
            match Assignment::parse(part.trim()) {
                Ok(parsed) => out.0.push((parsed, at)),
                Err(e) => match Expr::parse_condition(part.trim()) {
                    Ok(rel) if has_primed(&rel) => out.1.push((rel, at)),
                    _ => return Err(self.parse_error(at, &e)),
                },
            }
        }
        Ok(out)
    }
}

fn has_primed(e: &Expr) -> bool {
    let mut found = false;
    e.visit(&mut |x| found |= matches!(x.kind, ExprKind::Primed(_)));
    found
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
pub(crate) fn rebind(
    e: &Expr,
    bind: &dyn Fn(&str) -> Result<Bound, SxErrorKind>,
) -> Result<Expr, (Span, SxErrorKind)> {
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
            Bound::Value(_) => {
                return Err((
                    e.span,
                    SxErrorKind::Conflict {
                        reason: format!("`{n}'`: `{n}` is a constant"),
                    },
                ));
            }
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

    #[test]
    fn splits_outside_parentheses_only() {
        let t = "x := 1 & y := (a & b) && z := 2";
        let parts: Vec<&str> = split_top(t, b'&').iter().map(|&(a, b)| &t[a..b]).collect();
        assert_eq!(parts, ["x := 1 ", " y := (a & b) ", " z := 2"]);
        assert_eq!(split_top("a | b || c", b'|').len(), 3);
        assert_eq!(split_top("", b'&'), [(0, 0)]);
    }

    #[test]
    fn binding_folds_arithmetic_on_numbers() {
        let e = Expr::parse("a1*x - a1*x0 + sin(0) - -(-k)").unwrap();
        let bound = rebind(&e, &|n| {
            Ok(match n {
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
