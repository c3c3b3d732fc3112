//! The guards of a bound model file: stay conditions, and edge guards with
//! their `g(source,target)` references to other edges' guards expanded.

use super::raw::RawBound;
use super::{MAX_EXPANDED_GUARD_NODES, RESERVED};
use crate::automaton::{Guard, GuardParseError, MAX_GUARD_DEPTH};
use crate::expr::{Dialect, Expr, ExprKind, ParseError, ParseErrorKind};
use crate::toml_file::{ModelFileError, Reader};
use std::collections::{BTreeMap, BTreeSet};
use toml::Spanned;

impl Reader<'_> {
    /// A guard without references, every atom declared.
    pub(super) fn guard(
        &self,
        s: &Spanned<String>,
        field: &str,
        atoms: &BTreeSet<&str>,
    ) -> Result<Guard, ModelFileError> {
        let start = self.content_start(&s.span());
        let g = Guard::parse(s.get_ref()).map_err(|e| self.guard_error(start, field, e))?;
        self.declared(&g, s, field, atoms)?;
        Ok(g)
    }

    fn declared(
        &self,
        g: &Guard,
        s: &Spanned<String>,
        field: &str,
        atoms: &BTreeSet<&str>,
    ) -> Result<(), ModelFileError> {
        let start = self.content_start(&s.span());
        match g
            .atoms()
            .into_iter()
            .find(|a| !atoms.contains(a.as_str()) && !a.starts_with(RESERVED))
        {
            None => Ok(()),
            Some(a) => {
                let offset = find_word(s.get_ref(), &a).unwrap_or(0);
                Err(self.error(start + offset, field, format!("unknown atom `{a}`")))
            }
        }
    }

    /// An error of the expression parser in a guard whose text starts at
    /// byte `start` of the file: a bad `g(..)` at the reference, any other
    /// as [`Guard::parse`] reports it.
    fn expr_guard_error(&self, start: usize, field: &str, e: ParseError) -> ModelFileError {
        match e.kind {
            ParseErrorKind::UnclosedGuardRef | ParseErrorKind::GuardRefModes { .. } => {
                self.error(start + e.span.start, field, e.to_string())
            }
            _ => self.guard_error(start, field, GuardParseError::from(e)),
        }
    }

    fn guard_error(&self, start: usize, field: &str, e: GuardParseError) -> ModelFileError {
        let offset = match &e {
            GuardParseError::UnexpectedChar { pos, .. }
            | GuardParseError::Unexpected { pos, .. } => start + pos,
            _ => start,
        };
        self.error(offset, field, strip_byte(&e.to_string()))
    }

    /// Every edge's guard, parsed in [`Dialect::guards`] with its `g(a,b)`
    /// references, each read as a reserved placeholder atom, then expanded.
    pub(super) fn guards(
        &self,
        raw: &RawBound,
        atoms: &BTreeSet<&str>,
    ) -> Result<BTreeMap<String, Guard>, ModelFileError> {
        struct Parsed {
            guard: Guard,
            /// Placeholder -> (referenced label, byte offset in the file).
            refs: BTreeMap<String, (String, usize)>,
            /// Byte offset of the guard's text in the file.
            start: usize,
        }
        let dialect = Dialect::guards().guard_refs(true);
        let mut parsed: BTreeMap<String, Parsed> = BTreeMap::new();
        let mut count = 0usize;
        for e in &raw.edges {
            let label = format!("{}->{}", e.source.get_ref(), e.target.get_ref());
            let field = format!("edge {label}: guard");
            let start = self.content_start(&e.guard.span());
            let expr = Expr::parse_with(e.guard.get_ref(), &dialect)
                .map_err(|err| self.expr_guard_error(start, &field, err))?;
            let mut refs = BTreeMap::new();
            let guard = Guard::of_expr(&expr, &mut |leaf| {
                let ExprKind::GuardRef { source, target } = &leaf.kind else {
                    return Err(self.error(
                        start + leaf.span.start,
                        &field,
                        format!("expected an atom, found `{leaf}`"),
                    ));
                };
                let placeholder = format!("{RESERVED}{count}");
                count += 1;
                refs.insert(
                    placeholder.clone(),
                    (format!("{source}->{target}"), start + leaf.span.start),
                );
                Ok(Guard::Atom(placeholder))
            })?;
            self.declared(&guard, &e.guard, &field, atoms)?;
            parsed.insert(label, Parsed { guard, refs, start });
        }
        fn expand(
            label: &str,
            parsed: &BTreeMap<String, Parsed>,
            done: &mut BTreeMap<String, Guard>,
            stack: &mut Vec<String>,
            reader: &Reader,
        ) -> Result<Guard, ModelFileError> {
            if let Some(g) = done.get(label) {
                return Ok(g.clone());
            }
            let p = &parsed[label];
            stack.push(label.to_string());
            let guard = substitute(&p.guard, &mut |name| {
                let Some((referenced, at)) = p.refs.get(name) else {
                    return Ok(None);
                };
                let field = format!("edge {label}: guard");
                if !parsed.contains_key(referenced) {
                    Err(reader.error(*at, &field, format!("unknown edge `{referenced}` in g(..)")))
                } else if stack.len() >= MAX_GUARD_DEPTH {
                    Err(reader.error(
                        *at,
                        &field,
                        format!("guard references nested deeper than {MAX_GUARD_DEPTH} edges"),
                    ))
                } else if stack.iter().any(|l| l == referenced) {
                    Err(reader.error(
                        *at,
                        &field,
                        format!("guards refer to each other in a cycle through `{referenced}`"),
                    ))
                } else {
                    expand(referenced, parsed, done, stack, reader).map(Some)
                }
            });
            stack.pop();
            let guard = guard?;
            if guard.depth() > MAX_GUARD_DEPTH {
                return Err(reader.error(
                    p.start,
                    &format!("edge {label}: guard"),
                    format!("with its references expanded, the guard is nested deeper than {MAX_GUARD_DEPTH} levels"),
                ));
            }
            if nodes(&guard) > MAX_EXPANDED_GUARD_NODES {
                return Err(reader.error(
                    p.start,
                    &format!("edge {label}: guard"),
                    format!("with its references expanded, the guard has more than {MAX_EXPANDED_GUARD_NODES} nodes"),
                ));
            }
            done.insert(label.to_string(), guard.clone());
            Ok(guard)
        }
        let mut done = BTreeMap::new();
        for label in parsed.keys() {
            expand(label, &parsed, &mut done, &mut Vec::new(), self)?;
        }
        Ok(done)
    }
}

/// `g` with each atom for which `f` gives a guard replaced by it; the
/// first error of `f` stops the substitution.
fn substitute<E>(
    g: &Guard,
    f: &mut dyn FnMut(&str) -> Result<Option<Guard>, E>,
) -> Result<Guard, E> {
    let mut sub = |a: &Guard| substitute(a, f).map(Box::new);
    Ok(match g {
        Guard::True | Guard::False => g.clone(),
        Guard::Atom(name) => f(name)?.unwrap_or_else(|| g.clone()),
        Guard::Not(a) => Guard::Not(sub(a)?),
        Guard::And(a, b) => Guard::And(sub(a)?, sub(b)?),
        Guard::Or(a, b) => Guard::Or(sub(a)?, sub(b)?),
        Guard::Diff(a, b) => Guard::Diff(sub(a)?, sub(b)?),
    })
}

/// The number of nodes of `g`, stopping once past the limit.
fn nodes(g: &Guard) -> usize {
    fn count(g: &Guard, n: &mut usize) {
        *n += 1;
        if *n > MAX_EXPANDED_GUARD_NODES {
            return;
        }
        match g {
            Guard::True | Guard::False | Guard::Atom(_) => {}
            Guard::Not(a) => count(a, n),
            Guard::And(a, b) | Guard::Or(a, b) | Guard::Diff(a, b) => {
                count(a, n);
                count(b, n);
            }
        }
    }
    let mut n = 0;
    count(g, &mut n);
    n
}

/// The byte offset of `word` as a whole identifier in `text`.
fn find_word(text: &str, word: &str) -> Option<usize> {
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    text.match_indices(word).map(|(i, _)| i).find(|&i| {
        let before = text[..i].chars().next_back().is_none_or(|c| !is_ident(c));
        let after = text[i + word.len()..]
            .chars()
            .next()
            .is_none_or(|c| !is_ident(c));
        before && after
    })
}

/// A guard parse error's message without its `at byte N` (the error's
/// place says where).
fn strip_byte(message: &str) -> String {
    match message.find(" at byte ") {
        Some(i) => {
            let rest = &message[i + " at byte ".len()..];
            let digits = rest
                .find(|c: char| !c.is_ascii_digit())
                .unwrap_or(rest.len());
            format!("{}{}", &message[..i], &rest[digits..])
        }
        None => message.to_string(),
    }
}
