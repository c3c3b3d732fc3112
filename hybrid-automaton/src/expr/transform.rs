//! Rewriting trees: substituting expressions for names, and widening a
//! condition by a margin.

use super::ast::{BinOp, Expr, ExprKind};
use crate::automaton::Cmp;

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

    /// The condition widened by `margin`: each comparison `l (cmp) r` moved
    /// by `margin` in the direction that makes the whole condition easier
    /// to satisfy (`l >= r` becomes `l + margin >= r` where it holds
    /// positively, `l - margin >= r` under a `!`; `l == r` becomes
    /// `r - margin <= l <= r + margin`). A state within `margin` of the set
    /// (in each comparison's `l - r`) satisfies the widened condition.
    pub fn widened(&self, margin: f64) -> Expr {
        self.widen(margin, true, false)
    }

    /// The condition with only its equalities widened by `margin` (as in
    /// [`Expr::widened`]): the comparisons that a state located by
    /// bisection almost never satisfies exactly.
    pub fn widened_equalities(&self, margin: f64) -> Expr {
        self.widen(margin, true, true)
    }

    fn widen(&self, margin: f64, positive: bool, only_eq: bool) -> Expr {
        let w = |e: &Expr, p: bool| Box::new(e.widen(margin, p, only_eq));
        let kind = match &self.kind {
            ExprKind::Compare(c, l, r) => {
                let shift = |by: f64| {
                    let (op, k) = if by < 0.0 {
                        (BinOp::Sub, -by)
                    } else {
                        (BinOp::Add, by)
                    };
                    Box::new(Expr::new(ExprKind::Binary(
                        op,
                        l.clone(),
                        Box::new(Expr::num(k)),
                    )))
                };
                // `+ margin` helps `>=`/`>`, `- margin` helps `<=`/`<`.
                let up = matches!(c, Cmp::Ge | Cmp::Gt) == positive;
                match c {
                    Cmp::Eq if positive => ExprKind::And(
                        Box::new(Expr::new(ExprKind::Compare(
                            Cmp::Le,
                            shift(-margin),
                            r.clone(),
                        ))),
                        Box::new(Expr::new(ExprKind::Compare(
                            Cmp::Ge,
                            shift(margin),
                            r.clone(),
                        ))),
                    ),
                    Cmp::Eq => self.kind.clone(),
                    _ if only_eq => self.kind.clone(),
                    _ => ExprKind::Compare(*c, shift(if up { margin } else { -margin }), r.clone()),
                }
            }
            ExprKind::Not(a) => ExprKind::Not(w(a, !positive)),
            ExprKind::And(a, b) => ExprKind::And(w(a, positive), w(b, positive)),
            ExprKind::Or(a, b) => ExprKind::Or(w(a, positive), w(b, positive)),
            ExprKind::Diff(a, b) => ExprKind::Diff(w(a, positive), w(b, !positive)),
            _ => self.kind.clone(),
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

    fn holds(text: &str, x: &[f64]) -> bool {
        let e = Expr::parse_condition(text).unwrap();
        Program::compile(&e, &Names::new(&["x", "y"]))
            .unwrap()
            .holds(x)
    }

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
    fn widening_admits_states_within_the_margin_and_no_further() {
        for (text, inside, near, far) in [
            ("x >= 0", [0.0, 0.0], [-0.5e-6, 0.0], [-2e-6, 0.0]),
            ("x < 1", [0.0, 0.0], [1.0 + 0.5e-6, 0.0], [1.0 + 2e-6, 0.0]),
            ("!(x > 0)", [0.0, 0.0], [0.5e-6, 0.0], [2e-6, 0.0]),
            ("x == y", [1.0, 1.0], [1.0, 1.0 + 0.5e-6], [1.0, 1.0 + 2e-6]),
            (
                "x >= 0 | y >= 0",
                [1.0, -1.0],
                [-0.5e-6, -1.0],
                [-2e-6, -1.0],
            ),
        ] {
            let w = Expr::parse_condition(text).unwrap().widened(1e-6);
            assert!(holds(text, &inside) && holds_expr(&w, &inside), "{text}");
            assert!(!holds(text, &near) && holds_expr(&w, &near), "{text}: {w}");
            assert!(!holds_expr(&w, &far), "{text}: {w}");
        }
    }

    #[test]
    fn widening_equalities_leaves_inequalities_alone() {
        let e = Expr::parse_condition("x == 0 & y < 1").unwrap();
        let w = e.widened_equalities(1e-6);
        assert_eq!(w.to_string(), "x - 1e-6 <= 0 & x + 1e-6 >= 0 & y < 1");
        assert!(holds_expr(&w, &[0.5e-6, 0.0]));
        assert!(!holds_expr(&w, &[0.5e-6, 1.0]));
    }
}
