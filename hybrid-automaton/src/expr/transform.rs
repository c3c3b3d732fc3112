//! Rewriting trees: substituting expressions for names.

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
}
