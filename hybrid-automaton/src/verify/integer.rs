//! Integrality of declared integer counters in a question: branch and bound
//! on top of [`lp::decide`].
//!
//! A conjunction of linear literals over reals some of which are integers
//! has a point when the LP relaxation has one whose integer coordinates are
//! integral (checked by rounding them and re-evaluating every literal with
//! [`LinearConstraint::holds`]); otherwise the first fractional coordinate
//! `v` splits the question into `x_i <= floor(v)` and `x_i >= ceil(v)`.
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
                let fractional = ints
                    .iter()
                    .copied()
                    .find(|&i| (x[i] - x[i].round()).abs() > 1e-9);
                match fractional {
                    None => {
                        let mut y = x.clone();
                        for &i in ints {
                            y[i] = y[i].round();
                        }
                        if all.iter().all(|(c, v)| c.holds(&y) == *v) {
                            return LpResult::Feasible(y);
                        }
                        // Rounding broke a literal: split on the first
                        // integer coordinate not yet pinned.
                        let free = ints.iter().copied().find(|&i| {
                            !(extra.iter().any(|&(j, u, v)| j == i && u && v == y[i])
                                && extra.iter().any(|&(j, u, v)| j == i && !u && v == y[i]))
                        });
                        match free {
                            Some(i) => {
                                let mut pin = extra.clone();
                                pin.push((i, true, y[i]));
                                pin.push((i, false, y[i]));
                                stack.push(pin);
                            }
                            None => undecided = Some(
                                "an integral point of the relaxation misses a literal as evaluated"
                                    .into(),
                            ),
                        }
                    }
                    Some(i) => {
                        let mut down = extra.clone();
                        down.push((i, true, x[i].floor()));
                        let mut up = extra;
                        up.push((i, false, x[i].ceil()));
                        stack.push(up);
                        stack.push(down);
                    }
                }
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
