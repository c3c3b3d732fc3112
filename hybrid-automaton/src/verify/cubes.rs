//! The questions every guard check asks and the cases they have: formulas
//! over atoms, and the cubes that [`super::sat`] finds for them.
//!
//! A formula is a conjunction of compiled guards, each wanted true or
//! false (`I(q) ∧ g_i ∧ g_j`, `I(q) ∧ ¬S(q) ∧ ¬g_1 ∧ …`). A *cube* is a
//! partial assignment of its atoms on which it is already true under
//! three-valued (Kleene) evaluation: every completion of it satisfies the
//! formula, and its linear literals have a common point.

use super::guards::Context;
use super::lp::LpResult;
use crate::automaton::{Expr, Mode};
use std::collections::BTreeSet;

/// One conjunct: `expr` wanted `want`, its atom ids shifted by `offset`
/// (non-zero for the image of the target's atoms through a reset).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Part<'e> {
    pub(crate) expr: &'e Expr,
    pub(crate) want: bool,
    pub(crate) offset: u32,
}

/// A conjunction of parts.
#[derive(Debug, Clone, Default)]
pub(crate) struct Formula<'e> {
    pub(crate) parts: Vec<Part<'e>>,
}

/// Kleene evaluation of `e` under a partial valuation.
pub(crate) fn eval3(e: &Expr, v: &mut dyn FnMut(u32) -> Option<bool>) -> Option<bool> {
    match e {
        Expr::True => Some(true),
        Expr::False => Some(false),
        Expr::Atom(i) => v(*i),
        Expr::Not(a) => eval3(a, v).map(|b| !b),
        Expr::And(a, b) => match eval3(a, v) {
            Some(false) => Some(false),
            x => match (x, eval3(b, v)) {
                (_, Some(false)) => Some(false),
                (Some(true), Some(true)) => Some(true),
                _ => None,
            },
        },
        Expr::Or(a, b) => match eval3(a, v) {
            Some(true) => Some(true),
            x => match (x, eval3(b, v)) {
                (_, Some(true)) => Some(true),
                (Some(false), Some(false)) => Some(false),
                _ => None,
            },
        },
        Expr::Diff(a, b) => match eval3(a, v) {
            Some(false) => Some(false),
            x => match (x, eval3(b, v).map(|b| !b)) {
                (_, Some(false)) => Some(false),
                (Some(true), Some(true)) => Some(true),
                _ => None,
            },
        },
    }
}

impl<'e> Formula<'e> {
    pub(crate) fn new() -> Self {
        Formula { parts: Vec::new() }
    }

    /// Adds `expr` wanted `want`.
    #[must_use]
    pub(crate) fn and(mut self, expr: &'e Expr, want: bool) -> Self {
        self.parts.push(Part {
            expr,
            want,
            offset: 0,
        });
        self
    }

    /// Adds `expr` over the image atoms at `offset`, wanted `want`.
    #[must_use]
    pub(crate) fn and_image(mut self, expr: &'e Expr, want: bool, offset: u32) -> Self {
        self.parts.push(Part { expr, want, offset });
        self
    }

    /// The atom ids it mentions (shifted), in first-mention order.
    pub(crate) fn atoms(&self) -> Vec<u32> {
        let mut seen = BTreeSet::new();
        let mut out = Vec::new();
        for p in &self.parts {
            let mut s = BTreeSet::new();
            p.expr.atoms(&mut s);
            for a in s {
                if seen.insert(a + p.offset) {
                    out.push(a + p.offset);
                }
            }
        }
        out
    }

    /// Three-valued truth under `v` (by shifted ids).
    pub(crate) fn eval3(&self, v: &mut dyn FnMut(u32) -> Option<bool>) -> Option<bool> {
        let mut all = Some(true);
        for p in &self.parts {
            let r = eval3(p.expr, &mut |a| v(a + p.offset)).map(|b| b == p.want);
            match r {
                Some(false) => return Some(false),
                None => all = None,
                Some(true) => {}
            }
        }
        all
    }

    /// Two-valued truth under `v` (by shifted ids).
    pub(crate) fn eval(&self, v: &mut dyn FnMut(u32) -> bool) -> bool {
        self.parts
            .iter()
            .all(|p| p.expr.eval(&mut |a| v(a + p.offset)) == p.want)
    }
}

/// Whether `main ∧ relations` is already true under Kleene evaluation on
/// the partial assignment `value` (by the atoms' positions): the test that
/// makes a prefix of an assignment a cube, in the search and in its theory.
pub(crate) fn kleene_true(
    main: &Formula<'_>,
    relations: &Formula<'_>,
    position: &std::collections::HashMap<u32, usize>,
    value: &[Option<bool>],
) -> bool {
    let mut at = |a: u32| position.get(&a).and_then(|&p| value[p]);
    main.eval3(&mut at) == Some(true) && relations.eval3(&mut at) == Some(true)
}

/// A partial assignment on which the formula is true, with the LP's word
/// on its linear literals.
#[derive(Debug, Clone)]
pub(crate) struct Cube {
    /// `(atom id, value)`, in the order assigned.
    pub(crate) lits: Vec<(u32, bool)>,
    /// The LP on the linear literals (`Feasible(vec![])` when there are none).
    pub(crate) lp: LpResult,
}

/// What one search found.
#[derive(Debug, Clone, Default)]
pub(crate) struct Found {
    pub(crate) cubes: Vec<Cube>,
    /// The search stopped at its limit of cubes with another case left.
    pub(crate) truncated: bool,
    /// Calls of the SAT solver (one per case, and one per atom fixed while
    /// a case is made a cube).
    pub(crate) solves: u64,
    /// Full assignments the SAT solver proposed, each checked by the LP on
    /// its linear literals.
    pub(crate) checked: u64,
    /// Of those, the ones the LP ruled out (each learnt as a clause).
    pub(crate) by_lp: u64,
    /// Atoms searched.
    pub(crate) atoms: usize,
}

impl Found {
    /// The tallies, for a check's summary.
    pub(crate) fn text(&self) -> String {
        format!(
            "{} assignments of {} atoms found by the SAT solver, {} ruled out by the LP",
            self.checked, self.atoms, self.by_lp
        )
    }

    /// Adds another search's tallies to these.
    pub(crate) fn absorb(&mut self, other: &Found) {
        self.solves += other.solves;
        self.checked += other.checked;
        self.by_lp += other.by_lp;
        self.atoms = self.atoms.max(other.atoms);
    }
}

/// The cubes of `main ∧ relations` (up to `limit`), atoms assigned in
/// first-mention order (`main`'s first, so that the invariant, listed
/// first, is decided first).
pub(crate) fn search<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    main: &Formula<'_>,
    relations: &Formula<'_>,
    limit: usize,
) -> Found {
    search_with(ctx, main, relations, limit, true)
}

/// [`search`], without assuming the declared relations when
/// `assume_relations` is false (how a relation itself is checked).
pub(crate) fn search_with<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    main: &Formula<'_>,
    relations: &Formula<'_>,
    limit: usize,
    assume_relations: bool,
) -> Found {
    // Contradictory declared relations leave no case, but only for a
    // search that assumes them (a relation is checked without them).
    if assume_relations && ctx.relations_satisfiable() == Some(false) {
        let mut atoms: BTreeSet<u32> = main.atoms().into_iter().collect();
        atoms.extend(relations.atoms());
        return Found {
            atoms: atoms.len(),
            ..Found::default()
        };
    }
    super::sat::search(ctx, main, relations, limit)
}
