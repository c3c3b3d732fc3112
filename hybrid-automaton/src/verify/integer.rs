//! Integrality of declared integer counters in a question: branch and bound
//! on top of [`lp::decide`].
//!
//! A conjunction of linear literals over reals some of which are integers
//! has a point when, with every integer coordinate held at an integer by
//! the branch's bounds, the exact decision of [`lp::decide`] finds one;
//! nothing is rounded. A branch splits on its first integer coordinate not
//! held, at the integer `r` nearest the float point's value, into
//! `x_i = r` (tried first), `x_i <= r - 1` and `x_i >= r + 1` (the side of
//! the float point next). A branch keeps one lower and one upper bound per
//! coordinate, the tightest. An infeasible relaxation closes a branch.
//! Reason: the relaxation alone gives a counter values no run has
//! (`n = 0.5` between `n <= 0` and `n >= 1`), which made states between
//! two guards look reachable; and trying the nearest integer first finds a
//! point of an unbounded set (`n <= 0`) at once, where splitting at
//! `floor`/`ceil` and going down first descended `n <= -1, -2, …` until
//! the bound on branches.
//!
//! The search is bounded by [`MAX_NODES`] branches; past it the answer is
//! [`LpResult::Undecided`], never "no point".

use super::lp::{self, Decision, LpResult};
use crate::automaton::{Cmp, HybridAutomaton, LinearConstraint, VarKind};

/// Most branches one question may open before it is left undecided.
pub(crate) const MAX_NODES: usize = 256;

/// The real coordinates of `aut` that are declared integer counters
/// (`[[discrete]]` of kind `int`, by name among the automaton's reals).
pub(crate) fn coordinates<Q, X>(aut: &HybridAutomaton<Q, X>) -> Vec<usize> {
    aut.discrete
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::Int)
        .filter_map(|v| aut.variables.iter().position(|n| *n == v.name))
        .collect()
}

/// Decides the conjunction of `literals` over `dim` reals, the coordinates
/// in `ints` taking integer values only.
pub(crate) fn decide(
    dim: usize,
    literals: &[(&LinearConstraint, bool)],
    ints: &[usize],
    tolerance: f64,
) -> LpResult {
    decide_exact(dim, literals, ints, tolerance).result
}

/// [`decide`], with the rational point of a feasible answer (integral at
/// `ints`).
pub(crate) fn decide_exact(
    dim: usize,
    literals: &[(&LinearConstraint, bool)],
    ints: &[usize],
    tolerance: f64,
) -> Decision {
    let undecided = |why: String| Decision {
        result: LpResult::Undecided(why),
        point: None,
        core: None,
    };
    let ints: Vec<usize> = ints.iter().copied().filter(|&i| i < dim).collect();
    if ints.is_empty() {
        return lp::decide_exact(dim, literals, tolerance);
    }
    let mut nodes = 0usize;
    let mut why_undecided = None;
    // Each pending branch: per integer coordinate (in `ints`' order) its
    // lower and upper bound, integers as doubles.
    type Bounds = Vec<(Option<f64>, Option<f64>)>;
    let mut stack: Vec<Bounds> = vec![vec![(None, None); ints.len()]];
    while let Some(node) = stack.pop() {
        nodes += 1;
        if nodes > MAX_NODES {
            return undecided(format!(
                "branch and bound on the integer counters opened more than {MAX_NODES} branches"
            ));
        }
        let bound = |i: usize, cmp: Cmp, b: f64| {
            let mut a = vec![0.0; dim];
            a[i] = 1.0;
            LinearConstraint { a, cmp, b }
        };
        let mut bounds: Vec<LinearConstraint> = Vec::new();
        for (&i, &(lo, hi)) in ints.iter().zip(&node) {
            bounds.extend(lo.map(|b| bound(i, Cmp::Ge, b)));
            bounds.extend(hi.map(|b| bound(i, Cmp::Le, b)));
        }
        let mut all: Vec<(&LinearConstraint, bool)> = literals.to_vec();
        all.extend(bounds.iter().map(|c| (c, true)));
        let decision = lp::decide_exact(dim, &all, tolerance);
        match &decision.result {
            // With no bound of the branching added, the relaxation's core
            // is a core of the question.
            LpResult::Infeasible if nodes == 1 => return decision,
            LpResult::Infeasible => {}
            LpResult::Undecided(why) => why_undecided = Some(why.clone()),
            LpResult::Feasible(x) => {
                let Some(k) = node.iter().position(|&(lo, hi)| lo.is_none() || lo != hi) else {
                    // Every integer coordinate is held at an integer by the
                    // branch's own bounds, and the exact decision found a
                    // point: an integral point, with nothing rounded.
                    debug_assert!(
                        decision
                            .point
                            .as_ref()
                            .is_some_and(|p| lp::integral_at(p, &ints))
                    );
                    return decision;
                };
                // Where to split is the float point's hint; the three
                // branches cover every integer of this one.
                let v = x[ints[k]];
                let (lo, hi) = node[k];
                let mut r = v.round();
                if let Some(l) = lo {
                    r = r.max(l);
                }
                if let Some(h) = hi {
                    r = r.min(h);
                }
                let with = |lo: Option<f64>, hi: Option<f64>| {
                    let mut n = node.clone();
                    n[k] = (lo, hi);
                    n
                };
                let below = (lo.is_none_or(|l| l <= r - 1.0)).then(|| with(lo, Some(r - 1.0)));
                let above = (hi.is_none_or(|h| h >= r + 1.0)).then(|| with(Some(r + 1.0), hi));
                let (near, far) = if v < r {
                    (below, above)
                } else {
                    (above, below)
                };
                stack.extend(far);
                stack.extend(near);
                stack.push(with(Some(r), Some(r)));
            }
        }
    }
    match why_undecided {
        Some(why) => undecided(why),
        None => Decision {
            result: LpResult::Infeasible,
            point: None,
            core: None,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(a: &[f64], cmp: Cmp, b: f64) -> LinearConstraint {
        LinearConstraint {
            a: a.to_vec(),
            cmp,
            b,
        }
    }

    #[test]
    fn a_counter_between_two_integers_has_no_point() {
        // n > 0 and n < 1: the relaxation has n = 0.5, the integers none.
        let lo = c(&[1.0], Cmp::Gt, 0.0);
        let hi = c(&[1.0], Cmp::Lt, 1.0);
        let lits = [(&lo, true), (&hi, true)];
        assert!(matches!(lp::decide(1, &lits, 1e-7), LpResult::Feasible(_)));
        assert_eq!(decide(1, &lits, &[0], 1e-7), LpResult::Infeasible);
    }

    #[test]
    fn an_integral_point_is_found_and_holds() {
        // 2 n == x, 0.5 <= n <= 1.5, x real: n = 1, x = 2.
        let eq = c(&[-2.0, 1.0], Cmp::Eq, 0.0);
        let lo = c(&[1.0, 0.0], Cmp::Ge, 0.5);
        let hi = c(&[1.0, 0.0], Cmp::Le, 1.5);
        let lits = [(&eq, true), (&lo, true), (&hi, true)];
        let LpResult::Feasible(p) = decide(2, &lits, &[0], 1e-7) else {
            panic!("expected a point");
        };
        assert_eq!(p[0], 1.0);
        assert!(lits.iter().all(|(c, v)| c.holds(&p) == *v));
    }

    #[test]
    fn reals_alone_are_the_lp() {
        let lo = c(&[1.0], Cmp::Gt, 0.0);
        let hi = c(&[1.0], Cmp::Lt, 1.0);
        let lits = [(&lo, true), (&hi, true)];
        assert!(matches!(decide(1, &lits, &[], 1e-7), LpResult::Feasible(_)));
    }

    #[test]
    fn an_equality_band_and_a_strict_bound_part_only_over_the_integers() {
        // n == 3 and n > 3: over the reals they share (3, 3 + 4e-9]; an
        // integer n has no value there.
        let eq = c(&[1.0], Cmp::Eq, 3.0);
        let gt = c(&[1.0], Cmp::Gt, 3.0);
        let lits = [(&eq, true), (&gt, true)];
        let real = lp::decide_exact(1, &lits, 1e-7);
        let x = real.point.expect("a real point in the band");
        assert!(
            !x[0].is_integer()
                && lits
                    .iter()
                    .all(|&(c, v)| lp::literal_holds_exactly(c, v, &x))
        );
        assert_eq!(decide(1, &lits, &[0], 1e-7), LpResult::Infeasible);
        // n == 3 with x > n - 1e-10 beside it: n = 3, and the point is exact.
        let x_eq = c(&[1.0, 0.0], Cmp::Eq, 3.0);
        let near = c(&[-1.0, 1.0], Cmp::Gt, -1e-10);
        let lits = [(&x_eq, true), (&near, true)];
        let d = decide_exact(2, &lits, &[0], 1e-7);
        let p = d.point.expect("an integral point");
        assert_eq!(p[0], crate::certificate::Rational::from_integer(3.into()));
        assert!(
            lits.iter()
                .all(|&(c, v)| lp::literal_holds_exactly(c, v, &p))
        );
    }

    #[test]
    fn an_index_past_the_reals_is_no_counter() {
        let lo = c(&[1.0], Cmp::Gt, 0.0);
        let hi = c(&[1.0], Cmp::Lt, 1.0);
        let lits = [(&lo, true), (&hi, true)];
        assert!(matches!(
            decide(1, &lits, &[3], 1e-7),
            LpResult::Feasible(_)
        ));
    }

    #[test]
    fn an_unbounded_counter_is_pinned_at_once() {
        // n <= 0 alone: the nearest integer is tried first, not n <= -1,
        // n <= -2, … down to the bound on branches.
        let le = c(&[1.0], Cmp::Le, 0.0);
        let d = decide_exact(1, &[(&le, true)], &[0], 1e-7);
        let p = d.point.expect("an integer point");
        assert!(p[0].is_integer() && p[0] <= crate::certificate::Rational::from_integer(0.into()));
        // 2 n == 2 m + 1 within the band, both integers: no point, and
        // each branch closes with a certificate (or the bound says undecided).
        let odd = c(&[2.0, -2.0], Cmp::Eq, 1.0);
        let box_n = c(&[1.0, 0.0], Cmp::Le, 3.0);
        let box_n0 = c(&[1.0, 0.0], Cmp::Ge, -3.0);
        let lits = [(&odd, true), (&box_n, true), (&box_n0, true)];
        assert_eq!(decide(2, &lits, &[0, 1], 1e-7), LpResult::Infeasible);
    }
}
