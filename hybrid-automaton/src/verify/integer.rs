//! Integrality of declared integer counters in a question: branch and bound
//! on top of [`lp::decide`].
//!
//! A conjunction of linear literals over reals some of which are integers
//! has a point when, with every integer coordinate held at an integer by
//! the branch's bounds, the exact decision of [`lp::decide`] finds one;
//! nothing is rounded. A branch splits on its first integer coordinate not
//! held: at a fractional value `v` into `x_i <= floor(v)` and
//! `x_i >= ceil(v)`; at a value `r` the float point shows as integral into
//! `x_i = r`, `x_i <= r - 1` and `x_i >= r + 1`.
//! An infeasible relaxation closes a branch. Reason: the relaxation alone
//! gives a counter values no run has (`n = 0.5` between `n <= 0` and
//! `n >= 1`), which made states between two guards look reachable.
//!
//! The search is bounded by [`MAX_NODES`] branches; past it the answer is
//! [`LpResult::Undecided`], never "no point".

use super::lp::{self, LpResult};
use crate::automaton::{Cmp, LinearConstraint};

/// Most branches one question may open before it is left undecided.
pub(crate) const MAX_NODES: usize = 256;

/// Decides the conjunction of `literals` over `dim` reals, the coordinates
/// in `ints` taking integer values only.
pub(crate) fn decide(
    dim: usize,
    literals: &[(&LinearConstraint, bool)],
    ints: &[usize],
    tolerance: f64,
) -> LpResult {
    if ints.is_empty() {
        return lp::decide(dim, literals, tolerance);
    }
    let mut nodes = 0usize;
    let mut undecided = None;
    // Each pending branch: extra bounds `(i, upper?, value)`.
    let mut stack: Vec<Vec<(usize, bool, f64)>> = vec![Vec::new()];
    while let Some(extra) = stack.pop() {
        nodes += 1;
        if nodes > MAX_NODES {
            return LpResult::Undecided(format!(
                "branch and bound on the integer counters opened more than {MAX_NODES} branches"
            ));
        }
        let bounds: Vec<LinearConstraint> = extra
            .iter()
            .map(|&(i, upper, v)| {
                let mut a = vec![0.0; dim];
                a[i] = 1.0;
                LinearConstraint {
                    a,
                    cmp: if upper { Cmp::Le } else { Cmp::Ge },
                    b: v,
                }
            })
            .collect();
        let mut all: Vec<(&LinearConstraint, bool)> = literals.to_vec();
        all.extend(bounds.iter().map(|c| (c, true)));
        match lp::decide(dim, &all, tolerance) {
            LpResult::Infeasible => {}
            LpResult::Undecided(why) => undecided = Some(why),
            LpResult::Feasible(x) => {
                let pinned = |i: usize| {
                    let le = extra.iter().find(|&&(j, u, _)| j == i && u).map(|t| t.2);
                    let ge = extra.iter().find(|&&(j, u, _)| j == i && !u).map(|t| t.2);
                    le.is_some() && le == ge
                };
                let Some(i) = ints.iter().copied().find(|&i| !pinned(i)) else {
                    // Every integer coordinate is held at an integer by the
                    // branch's own bounds, and the exact decision found a
                    // point: an integral point, with nothing rounded.
                    return LpResult::Feasible(x);
                };
                // Which split to take is the float point's hint; every split
                // covers all the integers of the branch.
                let v = x[i];
                let r = v.round();
                let mut below = extra.clone();
                let mut above = extra.clone();
                if (v - r).abs() > 1e-9 {
                    below.push((i, true, v.floor()));
                    above.push((i, false, v.ceil()));
                } else {
                    below.push((i, true, r - 1.0));
                    above.push((i, false, r + 1.0));
                    let mut pin = extra;
                    pin.push((i, true, r));
                    pin.push((i, false, r));
                    stack.push(below);
                    stack.push(above);
                    stack.push(pin);
                    continue;
                }
                stack.push(above);
                stack.push(below);
            }
        }
    }
    match undecided {
        Some(why) => LpResult::Undecided(why),
        None => LpResult::Infeasible,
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
}
