//! SX expressions through the core's expression language: parsing a piece
//! of a file with its errors placed in the file, and splitting the
//! conjunctions SpaceEx writes (`v := -c*v & x := 0`, `loc(a) == l & x <= 1`).
//! Binding names to variables and constants is the expression language's
//! ([`rebind`]).

use super::error::{SxError, SxErrorKind};
use super::source::{Source, SxText};
use crate::expr::{Assignment, CompileError, Expr, ExprKind, ParseError, Span};
pub(crate) use crate::expr::{Bound, and_all, conjuncts, rebind, value};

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
}
