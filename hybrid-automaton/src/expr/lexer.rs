//! Tokens of the expression language, each with its byte span.

use super::dialect::{Dialect, Mode};
use super::error::{ParseError, ParseErrorKind};
use super::span::Span;
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Token {
    Num(f64),
    Ident(String),
    /// `x'`: an identifier immediately followed by a prime.
    Primed(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Le,
    Lt,
    Ge,
    Gt,
    EqEq,
    /// `=`, only in `x' = e`.
    Eq,
    /// `:=`.
    Assign,
    /// `&` or `&&`.
    And,
    /// `|` or `||`.
    Or,
    /// `\`, the relative complement of guards.
    Diff,
    Bang,
    Open,
    Close,
    Comma,
    /// `;` between assignments (only in [`Dialect::affine`]).
    Semi,
    /// `g(source,target)`, read whole (only in [`Dialect::guards`] with
    /// guard references).
    GuardRef(String, String),
}

impl fmt::Display for Token {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Token::Num(v) => return write!(f, "{v}"),
            Token::Ident(s) => return f.write_str(s),
            Token::Primed(s) => return write!(f, "{s}'"),
            Token::Plus => "+",
            Token::Minus => "-",
            Token::Star => "*",
            Token::Slash => "/",
            Token::Caret => "^",
            Token::Le => "<=",
            Token::Lt => "<",
            Token::Ge => ">=",
            Token::Gt => ">",
            Token::EqEq => "==",
            Token::Eq => "=",
            Token::Assign => ":=",
            Token::And => "&",
            Token::Or => "|",
            Token::Diff => "\\",
            Token::Bang => "!",
            Token::Open => "(",
            Token::Close => ")",
            Token::Comma => ",",
            Token::Semi => ";",
            Token::GuardRef(a, b) => return write!(f, "g({a},{b})"),
        };
        f.write_str(s)
    }
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// Splits `text` into tokens as `dialect` reads them. Whitespace separates
/// tokens and is otherwise ignored.
pub(crate) fn lex(text: &str, dialect: &Dialect) -> Result<Vec<(Span, Token)>, ParseError> {
    match dialect.mode {
        Mode::Full => lex_full(text),
        Mode::Guards => lex_guards(text, dialect.guard_refs),
        Mode::Affine => lex_affine(text),
    }
}

fn unexpected_char(text: &str, i: usize) -> ParseError {
    let ch = text[i..].chars().next().unwrap_or('?');
    ParseError {
        kind: ParseErrorKind::UnexpectedChar { ch },
        span: Span::new(i, i + ch.len_utf8()),
    }
}

/// The length of the (Unicode) whitespace character at byte `i`, if there
/// is one: guards and affine expressions have always allowed any
/// whitespace, the full grammar only ASCII whitespace.
fn unicode_space(text: &str, i: usize) -> Option<usize> {
    text[i..]
        .chars()
        .next()
        .filter(|c| c.is_whitespace())
        .map(char::len_utf8)
}

fn ident_end(b: &[u8], from: usize) -> usize {
    let mut j = from + 1;
    while j < b.len() && is_ident_char(b[j]) {
        j += 1;
    }
    j
}

/// The full grammar.
fn lex_full(text: &str) -> Result<Vec<(Span, Token)>, ParseError> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let two = |second: u8| b.get(i + 1) == Some(&second);
        let (tok, len) = match c {
            b'+' => (Token::Plus, 1),
            b'-' => (Token::Minus, 1),
            b'*' => (Token::Star, 1),
            b'/' => (Token::Slash, 1),
            b'^' => (Token::Caret, 1),
            b'(' => (Token::Open, 1),
            b')' => (Token::Close, 1),
            b',' => (Token::Comma, 1),
            b'!' => (Token::Bang, 1),
            b'\\' => (Token::Diff, 1),
            b'<' if two(b'=') => (Token::Le, 2),
            b'<' => (Token::Lt, 1),
            b'>' if two(b'=') => (Token::Ge, 2),
            b'>' => (Token::Gt, 1),
            b'=' if two(b'=') => (Token::EqEq, 2),
            b'=' => (Token::Eq, 1),
            b':' if two(b'=') => (Token::Assign, 2),
            b'&' if two(b'&') => (Token::And, 2),
            b'&' => (Token::And, 1),
            b'|' if two(b'|') => (Token::Or, 2),
            b'|' => (Token::Or, 1),
            c if c.is_ascii_digit()
                || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) =>
            {
                let len = number_len(&b[i..]);
                (Token::Num(number(text, i, i + len)?), len)
            }
            c if is_ident_start(c) => {
                let j = ident_end(b, i);
                let name = text[i..j].to_string();
                if b.get(j) == Some(&b'\'') {
                    (Token::Primed(name), j + 1 - i)
                } else {
                    (Token::Ident(name), j - i)
                }
            }
            _ => return Err(unexpected_char(text, i)),
        };
        i += len;
        out.push((Span::new(start, i), tok));
    }
    Ok(out)
}

/// The value of the number `text[from..to]`, which must be a finite `f64`.
fn number(text: &str, from: usize, to: usize) -> Result<f64, ParseError> {
    let s = &text[from..to];
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ParseError {
            kind: ParseErrorKind::BadNumber {
                text: s.to_string(),
            },
            span: Span::new(from, to),
        }),
    }
}

/// Guards over atoms: `|`, `&`, `\`, `!`, parentheses and names, each
/// operator one character (`&&` is two `&`), and, with `refs`, the guard
/// references `g(source,target)`.
fn lex_guards(text: &str, refs: bool) -> Result<Vec<(Span, Token)>, ParseError> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if let Some(len) = unicode_space(text, i) {
            i += len;
            continue;
        }
        let start = i;
        let (tok, len) = match b[i] {
            b'|' => (Token::Or, 1),
            b'&' => (Token::And, 1),
            b'!' => (Token::Bang, 1),
            b'\\' => (Token::Diff, 1),
            b'(' => (Token::Open, 1),
            b')' => (Token::Close, 1),
            b'g' if refs && b.get(i + 1) == Some(&b'(') => guard_ref(text, i)?,
            c if is_ident_start(c) => {
                let j = ident_end(b, i);
                (Token::Ident(text[i..j].to_string()), j - i)
            }
            _ => return Err(unexpected_char(text, i)),
        };
        i += len;
        out.push((Span::new(start, i), tok));
    }
    Ok(out)
}

/// `g(source,target)` at byte `at`: everything up to the first `)`, with
/// whitespace removed, split at the first `,`. A mode id need not be an
/// identifier, so the names are not read as tokens.
fn guard_ref(text: &str, at: usize) -> Result<(Token, usize), ParseError> {
    let close = text[at..].find(')').ok_or(ParseError {
        kind: ParseErrorKind::UnclosedGuardRef,
        span: Span::new(at, text.len()),
    })? + at;
    let inner: String = text[at + 2..close]
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    match inner.split_once(',') {
        Some((s, t)) if !s.is_empty() && !t.is_empty() => Ok((
            Token::GuardRef(s.to_string(), t.to_string()),
            close + 1 - at,
        )),
        _ => Err(ParseError {
            kind: ParseErrorKind::GuardRefModes { inner },
            span: Span::new(at, close + 1),
        }),
    }
}

/// Affine expressions, comparisons and assignments: numbers, names,
/// `+ - * / ( ) < <= > >= == := ;`. A number runs on over letters, digits
/// and dots (`2e`, `1x` are bad numbers, not a number and a name).
fn lex_affine(text: &str) -> Result<Vec<(Span, Token)>, ParseError> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if let Some(len) = unicode_space(text, i) {
            i += len;
            continue;
        }
        let start = i;
        let two = |second: u8| b.get(i + 1) == Some(&second);
        let (tok, len) = match b[i] {
            b':' if two(b'=') => (Token::Assign, 2),
            b'<' if two(b'=') => (Token::Le, 2),
            b'>' if two(b'=') => (Token::Ge, 2),
            b'=' if two(b'=') => (Token::EqEq, 2),
            b'+' => (Token::Plus, 1),
            b'-' => (Token::Minus, 1),
            b'*' => (Token::Star, 1),
            b'/' => (Token::Slash, 1),
            b'(' => (Token::Open, 1),
            b')' => (Token::Close, 1),
            b'<' => (Token::Lt, 1),
            b'>' => (Token::Gt, 1),
            b';' => (Token::Semi, 1),
            c if c.is_ascii_digit() || c == b'.' => {
                let mut j = i;
                while j < b.len()
                    && (b[j].is_ascii_alphanumeric()
                        || b[j] == b'.'
                        || (matches!(b[j], b'+' | b'-') && matches!(b[j - 1], b'e' | b'E')))
                {
                    j += 1;
                }
                (Token::Num(number(text, i, j)?), j - i)
            }
            c if is_ident_start(c) => {
                let j = ident_end(b, i);
                (Token::Ident(text[i..j].to_string()), j - i)
            }
            _ => return Err(unexpected_char(text, i)),
        };
        i += len;
        out.push((Span::new(start, i), tok));
    }
    Ok(out)
}

/// Length of the number at the start of `b`: `digits [. digits] [e [+-] digits]`
/// or `. digits [e ...]`. An `e` not followed by digits is not part of it.
fn number_len(b: &[u8]) -> usize {
    let digits = |from: usize| {
        let mut j = from;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        j
    };
    let mut j = digits(0);
    if b.get(j) == Some(&b'.') {
        j = digits(j + 1);
    }
    if matches!(b.get(j), Some(b'e' | b'E')) {
        let mut k = j + 1;
        if matches!(b.get(k), Some(b'+' | b'-')) {
            k += 1;
        }
        if b.get(k).is_some_and(u8::is_ascii_digit) {
            j = digits(k);
        }
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Vec<Token> {
        lex(s, &Dialect::new())
            .unwrap()
            .into_iter()
            .map(|(_, t)| t)
            .collect()
    }

    #[test]
    fn tokens_and_spans() {
        assert_eq!(
            toks("x' = -1.5e-3*y_2 && !(a||b) := ,"),
            vec![
                Token::Primed("x".into()),
                Token::Eq,
                Token::Minus,
                Token::Num(1.5e-3),
                Token::Star,
                Token::Ident("y_2".into()),
                Token::And,
                Token::Bang,
                Token::Open,
                Token::Ident("a".into()),
                Token::Or,
                Token::Ident("b".into()),
                Token::Close,
                Token::Assign,
                Token::Comma,
            ]
        );
        let spans: Vec<Span> = lex(" ab <= .5", &Dialect::new())
            .unwrap()
            .into_iter()
            .map(|(s, _)| s)
            .collect();
        assert_eq!(
            spans,
            vec![Span::new(1, 3), Span::new(4, 6), Span::new(7, 9)]
        );
        assert_eq!(toks("2e"), vec![Token::Num(2.0), Token::Ident("e".into())]);
        assert_eq!(toks("1E+2"), vec![Token::Num(100.0)]);
    }

    #[test]
    fn bad_characters_and_numbers_are_located() {
        let e = lex("x + #", &Dialect::new()).unwrap_err();
        assert_eq!(e.span, Span::new(4, 5));
        let e = lex("x + é", &Dialect::new()).unwrap_err();
        assert_eq!(e.kind, ParseErrorKind::UnexpectedChar { ch: 'é' });
        let e = lex("1e999", &Dialect::new()).unwrap_err();
        assert!(matches!(e.kind, ParseErrorKind::BadNumber { .. }));
    }
}
