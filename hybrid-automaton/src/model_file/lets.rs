//! `[[let]]`: local definitions. A let names a real expression over the
//! parameters, the variables and the lets before it; every expression
//! field of the file may use the name, and reading the file substitutes
//! the let's expression tree for it, so that the system (and whatever
//! prints or exports it) has no lets left.

use super::raw::RawFile;
use super::{ModelFileError, Scope, is_identifier};
use crate::expr::{Expr, ExprKind, MAX_EXPR_DEPTH, Span};
use crate::toml_file::Reader;

/// The most nodes an expression may have once its lets are substituted:
/// a chain of lets that each use the one before twice doubles at every
/// let, and this keeps what a file can ask for small.
pub const MAX_EXPANDED_NODES: usize = 10_000;

impl Reader<'_> {
    /// Reads the file's lets into `scope`, in order, each bound in the
    /// scope of the lets before it.
    pub(super) fn lets(&self, raw: &RawFile, scope: &mut Scope) -> Result<(), ModelFileError> {
        for (k, l) in raw.lets.iter().enumerate() {
            let name = l.name.get_ref();
            let f = format!("let {name}");
            let at = l.name.span().start;
            if !is_identifier(name) {
                return Err(self.error(at, &f, format!("`{name}` is not a name")));
            }
            if scope.variables.contains(name) || scope.parameters.contains_key(name) {
                return Err(self.error(
                    at,
                    &f,
                    format!("`{name}` is already a variable or a parameter"),
                ));
            }
            if raw.modes.iter().any(|m| m.name.get_ref() == name) {
                return Err(self.error(at, &f, format!("`{name}` is already a mode")));
            }
            if scope.lets.iter().any(|(n, _)| n == name) {
                return Err(self.error(at, &f, format!("duplicate let `{name}`")));
            }
            // The lets from this one on are not defined yet.
            scope.later = raw.lets[k..]
                .iter()
                .map(|l| l.name.get_ref().clone())
                .collect();
            let field = format!("{f}: value");
            let e = self.parse_in(&l.value, &field, Expr::parse_real)?;
            let value = self.bind(&e, self.content_start(&l.value.span()), &field, scope)?;
            scope.lets.push((name.clone(), value));
        }
        scope.later.clear();
        Ok(())
    }

    /// `e` with its lets substituted, refused where the result is deeper
    /// than [`MAX_EXPR_DEPTH`] or larger than [`MAX_EXPANDED_NODES`].
    pub(super) fn expand(
        &self,
        e: &Expr,
        start: usize,
        field: &str,
        scope: &Scope,
    ) -> Result<Expr, ModelFileError> {
        if scope.lets.is_empty() {
            return Ok(e.clone());
        }
        let out = expand_at(e, &scope.lets, None);
        let mut nodes = 0usize;
        out.visit(&mut |_| nodes += 1);
        if nodes > MAX_EXPANDED_NODES || out.depth() > MAX_EXPR_DEPTH {
            return Err(self.error(
                start + e.span.start,
                field,
                format!(
                    "with its lets substituted the expression has {nodes} nodes and depth {}: \
                     at most {MAX_EXPANDED_NODES} nodes and depth {MAX_EXPR_DEPTH}",
                    out.depth()
                ),
            ));
        }
        Ok(out)
    }
}

/// `e` with each let it names replaced by the let's tree; every node of a
/// replacement placed where the name is written (`at` once inside one),
/// so that an error found in it later points at the name.
fn expand_at(e: &Expr, lets: &[(String, Expr)], at: Option<Span>) -> Expr {
    if let ExprKind::Name(n) = &e.kind
        && let Some((_, v)) = lets.iter().find(|(m, _)| m == n)
    {
        // A let's tree is already expanded: nothing in it is a let.
        return expand_at(v, &[], Some(at.unwrap_or(e.span)));
    }
    let x = |a: &Expr| Box::new(expand_at(a, lets, at));
    let kind = match &e.kind {
        ExprKind::Num(_)
        | ExprKind::Bool(_)
        | ExprKind::Name(_)
        | ExprKind::Primed(_)
        | ExprKind::Atom(_)
        | ExprKind::GuardRef { .. } => e.kind.clone(),
        ExprKind::Neg(a) => ExprKind::Neg(x(a)),
        ExprKind::Binary(op, a, b) => ExprKind::Binary(*op, x(a), x(b)),
        ExprKind::Call(f, args) => {
            ExprKind::Call(*f, args.iter().map(|a| expand_at(a, lets, at)).collect())
        }
        ExprKind::Compare(c, a, b) => ExprKind::Compare(*c, x(a), x(b)),
        ExprKind::Not(a) => ExprKind::Not(x(a)),
        ExprKind::And(a, b) => ExprKind::And(x(a), x(b)),
        ExprKind::Or(a, b) => ExprKind::Or(x(a), x(b)),
        ExprKind::Diff(a, b) => ExprKind::Diff(x(a), x(b)),
    };
    Expr {
        kind,
        span: at.unwrap_or(e.span),
    }
}
