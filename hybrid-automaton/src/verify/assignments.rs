//! The feasible truth assignments of a set of atoms: those that satisfy a
//! set of formulas over them and whose linear literals have a common point.
//! Found by the CDCL SAT solver of [`super::sat`] (the same encoding and
//! the same infeasible cores as learnt clauses), with the exact LP as the
//! theory, instead of trying each of the `2^n` assignments.
//!
//! The assignments can be *projected* onto a subset of the atoms: then one
//! assignment is reported per truth assignment of the subset that some
//! feasible completion has, and the completion shown is the least in the
//! order of [`mask_order`] (the order of counting through `2^n` with atom
//! 0 as the lowest bit), so that a caller that used to enumerate all
//! assignments in that order meets the same first ones.

use super::lp::LpResult;
use super::sat::{Encoding, core};
use crate::automaton::Expr;
use batsat::{Lit, SolverInterface, Theory, TheoryArg, lbool};
use std::cmp::Ordering;
use std::collections::HashMap;

/// One feasible assignment.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Assignment {
    /// The value of each atom, by position in the atoms given.
    pub(crate) values: Vec<bool>,
    /// The LP on its linear literals: feasible, or undecided (an
    /// assignment the LP does not rule out stays, as possibly feasible).
    pub(crate) lp: LpResult,
}

/// What an enumeration found.
#[derive(Debug, Clone, Default)]
pub(crate) struct Assignments {
    /// The assignments, each projection once.
    pub(crate) found: Vec<Assignment>,
    /// `false` when the limit stopped the search with another one left.
    pub(crate) complete: bool,
    /// Full assignments the LP was asked about.
    pub(crate) checked: u64,
    /// Of those, the ones it ruled out (one learnt clause each).
    pub(crate) refuted: u64,
}

/// `a` before `b` in the order of counting: the last atom is the most
/// significant, `false` before `true`.
pub(crate) fn mask_order(a: &[bool], b: &[bool]) -> Ordering {
    a.iter().rev().cmp(b.iter().rev())
}

/// The LP's verdict on a sorted set of linear literals and, when it is
/// infeasible and the LP named one, an infeasible subset of it.
pub(crate) type LpCoreOf<'l> = dyn FnMut(&[(u32, bool)]) -> LpAnswer + 'l;

/// The LP's verdict on a literal set and the infeasible subset it named.
pub(crate) type LpAnswer = (LpResult, Option<Vec<(u32, bool)>>);

/// The LP as the theory on full assignments, with a cache of its answers
/// by literal set (a core's bisection asks the same sets again).
struct FullLp<'l, 'o> {
    atoms: &'o [u32],
    linear: &'o [bool],
    /// Position of each atom's boolean, by boolean index.
    position: Vec<Option<usize>>,
    lits: Vec<Lit>,
    lp: &'l mut LpCoreOf<'l>,
    cache: HashMap<Vec<(u32, bool)>, LpAnswer>,
    levels: usize,
    checked: u64,
    refuted: u64,
    clause: Vec<Lit>,
}

impl FullLp<'_, '_> {
    fn ask(&mut self, key: &[(u32, bool)]) -> LpResult {
        self.ask_core(key).0
    }

    fn ask_core(&mut self, key: &[(u32, bool)]) -> (LpResult, Option<Vec<(u32, bool)>>) {
        if let Some(r) = self.cache.get(key) {
            return r.clone();
        }
        let r = (self.lp)(key);
        self.cache.insert(key.to_vec(), r.clone());
        r
    }

    /// The sorted linear literals of a full assignment.
    fn key(&self, values: &[bool]) -> Vec<(u32, bool)> {
        let mut key: Vec<(u32, bool)> = self
            .atoms
            .iter()
            .zip(values)
            .zip(self.linear)
            .filter(|(_, l)| **l)
            .map(|((&a, &v), _)| (a, v))
            .collect();
        key.sort_unstable();
        key
    }
}

impl Theory for FullLp<'_, '_> {
    fn final_check(&mut self, acts: &mut TheoryArg) {
        let mut values = vec![false; self.atoms.len()];
        for l in acts.model() {
            if let Some(Some(p)) = self.position.get(l.var().idx() as usize) {
                values[*p] = l.sign();
            }
        }
        let key = self.key(&values);
        if key.is_empty() {
            return;
        }
        self.checked += 1;
        let (answer, named) = self.ask_core(&key);
        if !matches!(answer, LpResult::Infeasible) {
            return;
        }
        self.refuted += 1;
        let found = named.unwrap_or_else(|| core(&key, &mut |s| self.ask(s)));
        let index: HashMap<u32, usize> = self
            .atoms
            .iter()
            .enumerate()
            .map(|(p, &a)| (a, p))
            .collect();
        self.clause.clear();
        for (a, v) in found {
            self.clause.push(if v {
                !self.lits[index[&a]]
            } else {
                self.lits[index[&a]]
            });
        }
        // batsat's conflict analysis needs a literal of the current
        // decision level in a theory conflict, and a small core may have
        // none (the LP is asked only at full assignments). The last literal
        // on the trail is of that level: with its negation added the clause
        // is still implied (it holds wherever the core's does) and false now.
        if let Some(&last) = acts.model().last()
            && !self.clause.contains(&!last)
        {
            self.clause.push(!last);
        }
        acts.raise_conflict(&self.clause, true);
    }

    fn create_level(&mut self) {
        self.levels += 1;
    }

    fn pop_levels(&mut self, n: usize) {
        self.levels -= n.min(self.levels);
    }

    fn n_levels(&self) -> usize {
        self.levels
    }

    fn explain_propagation(&mut self, _p: Lit) -> &[Lit] {
        // The theory never propagates, so it is never asked to explain.
        &[]
    }
}

/// The feasible truth assignments of `atoms` under which every formula of
/// `hold` is true (atom ids as in `atoms`; an atom a formula mentions that
/// is not in `atoms` is a free boolean), `linear[p]` telling which atoms
/// are linear literals for `lp` (it gets sorted sets of `(atom, value)`).
///
/// With `project` (positions in `atoms`), one assignment per feasible truth
/// assignment of those atoms, each the least completion in
/// [`mask_order`], and in that order of their least completions (with an
/// empty projection, the one assignment found, if any); without,
/// every feasible assignment, in [`mask_order`]. At most `limit`; beyond
/// it `complete` is false.
pub(crate) fn feasible_assignments<'l>(
    atoms: &[u32],
    linear: &[bool],
    hold: &[&Expr],
    project: Option<&[usize]>,
    lp: &'l mut LpCoreOf<'l>,
    limit: usize,
) -> Assignments {
    let mut enc = Encoding::new();
    let lits: Vec<Lit> = atoms.iter().map(|&a| enc.atom_lit(a)).collect();
    for e in hold {
        let l = enc.encode(e, 0);
        enc.clause(&[l]);
    }
    let mut position = vec![None; enc.atom.len()];
    for (p, l) in lits.iter().enumerate() {
        position[l.var().idx() as usize] = Some(p);
    }
    let mut th = FullLp {
        atoms,
        linear,
        position,
        lits: lits.clone(),
        lp,
        cache: HashMap::new(),
        levels: 0,
        checked: 0,
        refuted: 0,
        clause: Vec::new(),
    };
    let mut out = Assignments {
        complete: true,
        ..Assignments::default()
    };
    let model = |enc: &Encoding| -> Vec<bool> {
        lits.iter()
            .map(|l| enc.solver.value_lit(*l) == lbool::TRUE)
            .collect()
    };
    let shown: Vec<usize> = match project {
        Some(p) => p.to_vec(),
        None => (0..atoms.len()).collect(),
    };
    let full = shown.len() == atoms.len();
    let mut assume: Vec<Lit> = Vec::new();
    while enc.solver.solve_limited_th(&mut th, &[]) == lbool::TRUE {
        if out.found.len() >= limit {
            out.complete = false;
            break;
        }
        let mut values = model(&enc);
        if !full && !shown.is_empty() {
            // The least completion in counting order: from the most
            // significant atom down, `false` where some completion has it.
            assume.clear();
            for p in (0..atoms.len()).rev() {
                if values[p] {
                    assume.push(!lits[p]);
                    if enc.solver.solve_limited_th(&mut th, &assume) == lbool::TRUE {
                        values = model(&enc);
                    } else {
                        assume.pop();
                        assume.push(lits[p]);
                    }
                } else {
                    assume.push(!lits[p]);
                }
            }
        }
        let key = th.key(&values);
        let lp = if key.is_empty() {
            LpResult::Feasible(Vec::new())
        } else {
            th.ask(&key)
        };
        let mut block: Vec<Lit> = shown
            .iter()
            .map(|&p| if values[p] { !lits[p] } else { lits[p] })
            .collect();
        out.found.push(Assignment { values, lp });
        if block.is_empty() || !enc.solver.add_clause_reuse(&mut block) {
            break;
        }
    }
    if full {
        out.found.sort_by(|a, b| mask_order(&a.values, &b.values));
    }
    out.checked = th.checked;
    out.refuted = th.refuted;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::{Cmp, LinearConstraint};
    use crate::verify::lp::decide;

    fn c(a: Vec<f64>, cmp: Cmp, b: f64) -> LinearConstraint {
        LinearConstraint { a, cmp, b }
    }

    /// The feasible assignments of `cs`, all linear, under `hold`.
    fn run(
        cs: &[LinearConstraint],
        hold: &[&Expr],
        project: Option<&[usize]>,
        limit: usize,
    ) -> (Assignments, usize) {
        let dim = cs[0].a.len();
        let atoms: Vec<u32> = (0..cs.len() as u32).collect();
        let linear = vec![true; cs.len()];
        let mut asked = 0;
        let mut lp = |key: &[(u32, bool)]| {
            asked += 1;
            let lits: Vec<(&LinearConstraint, bool)> =
                key.iter().map(|&(a, v)| (&cs[a as usize], v)).collect();
            (decide(dim, &lits, 1e-7), None)
        };
        let found = feasible_assignments(&atoms, &linear, hold, project, &mut lp, limit);
        (found, asked)
    }

    /// [`run`] with the cores the LP's multipliers name.
    fn run_named(cs: &[LinearConstraint], hold: &[&Expr]) -> (Assignments, usize) {
        let dim = cs[0].a.len();
        let atoms: Vec<u32> = (0..cs.len() as u32).collect();
        let linear = vec![true; cs.len()];
        let mut asked = 0;
        let mut lp = |key: &[(u32, bool)]| {
            asked += 1;
            let lits: Vec<(&LinearConstraint, bool)> =
                key.iter().map(|&(a, v)| (&cs[a as usize], v)).collect();
            let d = crate::verify::lp::decide_exact(dim, &lits, 1e-7);
            let core = d.core.map(|c| c.iter().map(|&i| key[i]).collect());
            (d.result, core)
        };
        let found = feasible_assignments(&atoms, &linear, hold, None, &mut lp, usize::MAX);
        (found, asked)
    }

    /// Every assignment of `cs` by brute force, in counting order, that the
    /// exact LP does not rule out.
    fn brute(cs: &[LinearConstraint]) -> Vec<Vec<bool>> {
        let dim = cs[0].a.len();
        (0u32..(1 << cs.len()))
            .map(|m| (0..cs.len()).map(|p| (m >> p) & 1 == 1).collect::<Vec<_>>())
            .filter(|v| {
                let lits: Vec<(&LinearConstraint, bool)> =
                    cs.iter().zip(v).map(|(c, &v)| (c, v)).collect();
                !matches!(decide(dim, &lits, 1e-7), LpResult::Infeasible)
            })
            .collect()
    }

    fn atom(a: u32) -> Box<Expr> {
        Box::new(Expr::Atom(a))
    }

    #[test]
    fn one_feasible_assignment_of_two_to_the_twenty() {
        // Atom k: x >= k + 1 (k = 0..20). The formula fixes atom 9 true and
        // atom 10 false (10 <= x < 11); the other 18 atoms are left to the
        // LP, which allows one value each: one assignment of 2^20.
        let cs: Vec<LinearConstraint> = (0..20)
            .map(|k| c(vec![1.0], Cmp::Ge, f64::from(k + 1)))
            .collect();
        let f = Expr::Diff(atom(9), atom(10));
        let (one, asked) = run(&cs, &[&f], None, usize::MAX);
        assert!(one.complete);
        assert_eq!(one.found.len(), 1);
        let want: Vec<bool> = (0..20).map(|k| k <= 9).collect();
        assert_eq!(one.found[0].values, want);
        match &one.found[0].lp {
            LpResult::Feasible(x) => assert!(x[0] >= 10.0 && x[0] < 11.0, "{x:?}"),
            other => panic!("expected a point, got {other:?}"),
        }
        assert!(asked < 1_000, "{asked} LPs for 2^20 assignments");
        // The cores named by the multipliers give the same assignment with
        // fewer LPs than bisection.
        let (named, fewer) = run_named(&cs, &[&f]);
        assert_eq!(named.found, one.found);
        assert!(
            fewer < asked,
            "{fewer} LPs with named cores, {asked} by bisection"
        );
        // Without the formula: the 21 intervals of the line, each one
        // assignment, the same as counting through all 2^20 would give.
        let (all, _) = run(&cs, &[], None, usize::MAX);
        assert!(all.complete);
        assert_eq!(all.found.len(), 21);
        for w in all.found.windows(2) {
            assert_eq!(mask_order(&w[0].values, &w[1].values), Ordering::Less);
        }
        // Atom 10 true with atom 9 false (x >= 11 and x < 10): nothing.
        let g = Expr::Diff(atom(10), atom(9));
        let (none, _) = run(&cs, &[&g], None, usize::MAX);
        assert!(none.found.is_empty() && none.complete);
        // The limit: two of 21, and the search says it stopped.
        let (some, _) = run(&cs, &[], None, 2);
        assert_eq!(some.found.len(), 2);
        assert!(!some.complete);
    }

    #[test]
    fn a_thin_region_is_an_assignment() {
        // 0 < x < 5e-8, against x <= 0 and x >= 5e-8: the strip is not
        // empty however thin, and the brute force agrees on every cell.
        let cs = vec![
            c(vec![1.0], Cmp::Gt, 0.0),
            c(vec![1.0], Cmp::Lt, 5e-8),
            c(vec![1.0], Cmp::Ge, 5e-8),
        ];
        let (all, _) = run(&cs, &[], None, usize::MAX);
        let got: Vec<Vec<bool>> = all.found.iter().map(|a| a.values.clone()).collect();
        assert_eq!(got, brute(&cs));
        let strip = [true, true, false];
        let a = all
            .found
            .iter()
            .find(|a| a.values == strip)
            .expect("the strip 0 < x < 5e-8 is a case");
        match &a.lp {
            LpResult::Feasible(x) => assert!(x[0] > 0.0 && x[0] < 5e-8, "{x:?}"),
            other => panic!("expected a point, got {other:?}"),
        }
        // x < 5e-8 false and x >= 5e-8 false: no point.
        assert!(all.found.iter().all(|a| a.values[1] || a.values[2]));
    }

    #[test]
    fn strict_against_closed_on_one_hyperplane() {
        // x + y <= 1 and x + y < 1: both true (below), only the closed one
        // (on the line), neither (above); `<` without `<=` has no point.
        let cs = vec![
            c(vec![1.0, 1.0], Cmp::Le, 1.0),
            c(vec![1.0, 1.0], Cmp::Lt, 1.0),
        ];
        let (all, _) = run(&cs, &[], None, usize::MAX);
        let (named, _) = run_named(&cs, &[]);
        assert_eq!(named.found, all.found);
        let got: Vec<Vec<bool>> = all.found.iter().map(|a| a.values.clone()).collect();
        assert_eq!(
            got,
            vec![vec![false, false], vec![true, false], vec![true, true]]
        );
        assert_eq!(got, brute(&cs));
        let on = &all.found[1];
        match &on.lp {
            LpResult::Feasible(x) => assert_eq!(x[0] + x[1], 1.0, "{x:?}"),
            other => panic!("expected a point on the line, got {other:?}"),
        }
    }

    #[test]
    fn projected_assignments_show_the_least_completion() {
        // Atoms: 0: x >= 1, 1: x >= 2, 2: y >= 0 (free). Projected onto
        // atom 2, one assignment per value of y >= 0, each with the least
        // completion in counting order (x < 1, both x atoms false).
        let cs = vec![
            c(vec![1.0, 0.0], Cmp::Ge, 1.0),
            c(vec![1.0, 0.0], Cmp::Ge, 2.0),
            c(vec![0.0, 1.0], Cmp::Ge, 0.0),
        ];
        let (p, _) = run(&cs, &[], Some(&[2]), usize::MAX);
        let got: Vec<Vec<bool>> = p.found.iter().map(|a| a.values.clone()).collect();
        assert_eq!(
            got,
            vec![vec![false, false, false], vec![false, false, true]]
        );
        // With x >= 1 required, the least completion has x >= 2 false.
        let f = Expr::Atom(0);
        let (q, _) = run(&cs, &[&f], Some(&[2]), usize::MAX);
        let got: Vec<Vec<bool>> = q.found.iter().map(|a| a.values.clone()).collect();
        assert_eq!(got, vec![vec![true, false, false], vec![true, false, true]]);
        // Each equals the first of the brute force's with that projection.
        for a in &q.found {
            let first = brute(&cs)
                .into_iter()
                .find(|v| v[0] && v[2] == a.values[2])
                .unwrap();
            assert_eq!(a.values, first);
        }
    }
}
