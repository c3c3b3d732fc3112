//! The search behind every guard check: the truth assignments of a
//! question's atoms that make its formula true, found by a CDCL SAT solver
//! (`batsat`) with the LP as the theory check.
//!
//! The formula (a conjunction of compiled guards, each wanted true or
//! false, and the declared relations linked to its atoms) is Tseitin
//! encoded: one boolean per atom, one per compound subformula, three
//! clauses per connective. Opaque atoms are free booleans (their concrete
//! search happens afterwards, on the cases found). Of each full assignment
//! the solver proposes, the case it stands for (its shortest prefix on
//! which the formula is Kleene-true) has its linear literals decided by
//! [`lp_key`]: where they have no common point, an infeasible core of them
//! ([`core`]) is learnt as a clause, so that no later assignment repeats
//! it.
//!
//! A case is reported as a *cube*, as the depth-first search before it
//! did: the shortest prefix (in the atoms' first-mention order) of the
//! lexicographically greatest satisfying assignment (true before false) on
//! which the formula is already true under Kleene evaluation. Each cube is
//! then blocked by a clause and the next one is searched, so the cubes come
//! in the order the depth-first search met them, with the same literals and
//! the same LP points. An LP that does not decide leaves the assignment
//! standing (its cube carries [`LpResult::Undecided`], so no check passes
//! on it).
//!
//! [`lp_key`]: super::guards::Context::lp_key

use super::cubes::{Cube, Formula, Found, kleene_true};
use super::guards::Context;
use super::lp::LpResult;
use crate::automaton::{Expr, Mode};
use batsat::{BasicSolver, Lit, SolverInterface, Theory, TheoryArg, Var, lbool};
use std::collections::HashMap;

/// The clauses of one question and the map between atoms and booleans
/// (also used by [`super::assignments`]).
pub(crate) struct Encoding {
    pub(crate) solver: BasicSolver,
    /// Boolean of each atom (shifted id).
    var: HashMap<u32, Var>,
    /// Atom of each boolean that stands for one, by boolean index.
    pub(crate) atom: Vec<Option<u32>>,
    /// The constant `true`, made on first use.
    top: Option<Lit>,
}

impl Encoding {
    pub(crate) fn new() -> Self {
        Encoding {
            solver: BasicSolver::default(),
            var: HashMap::new(),
            atom: Vec::new(),
            top: None,
        }
    }

    fn fresh(&mut self, atom: Option<u32>) -> Var {
        let v = self.solver.new_var(lbool::UNDEF, true);
        let i = v.idx() as usize;
        if self.atom.len() <= i {
            self.atom.resize(i + 1, None);
        }
        self.atom[i] = atom;
        v
    }

    pub(crate) fn atom_lit(&mut self, a: u32) -> Lit {
        if let Some(&v) = self.var.get(&a) {
            return Lit::new(v, true);
        }
        let v = self.fresh(Some(a));
        self.var.insert(a, v);
        Lit::new(v, true)
    }

    pub(crate) fn clause(&mut self, lits: &[Lit]) {
        let mut c = lits.to_vec();
        self.solver.add_clause_reuse(&mut c);
    }

    fn top(&mut self) -> Lit {
        if let Some(t) = self.top {
            return t;
        }
        let t = Lit::new(self.fresh(None), true);
        self.clause(&[t]);
        self.top = Some(t);
        t
    }

    /// A literal equivalent to `e` (atom ids shifted by `offset`).
    pub(crate) fn encode(&mut self, e: &Expr, offset: u32) -> Lit {
        match e {
            Expr::True => self.top(),
            Expr::False => !self.top(),
            Expr::Atom(i) => self.atom_lit(i + offset),
            Expr::Not(a) => !self.encode(a, offset),
            Expr::And(a, b) => {
                let (a, b) = (self.encode(a, offset), self.encode(b, offset));
                self.and(a, b)
            }
            Expr::Diff(a, b) => {
                let (a, b) = (self.encode(a, offset), self.encode(b, offset));
                self.and(a, !b)
            }
            Expr::Or(a, b) => {
                let (a, b) = (self.encode(a, offset), self.encode(b, offset));
                !self.and(!a, !b)
            }
        }
    }

    /// `g ⇔ a ∧ b` for a fresh `g`.
    fn and(&mut self, a: Lit, b: Lit) -> Lit {
        let g = Lit::new(self.fresh(None), true);
        self.clause(&[!g, a]);
        self.clause(&[!g, b]);
        self.clause(&[g, !a, !b]);
        g
    }

    fn value(&self, a: u32) -> Option<bool> {
        let v = self.var.get(&a)?;
        let b = self.solver.value_var(*v);
        if b == lbool::TRUE {
            Some(true)
        } else if b == lbool::FALSE {
            Some(false)
        } else {
            None
        }
    }
}

/// The LP as the theory, on the cases the search reports: of a full
/// assignment, the shortest prefix (in the atoms' order) on which the
/// formula is Kleene-true must have linear literals with a common point.
/// That is the case found (every completion of it satisfies the formula),
/// and its prefixes are shared by many assignments, so the LP is asked far
/// less often than of each full assignment.
struct Lp<'c, 'a, 'f, Q, X> {
    ctx: &'c Context<'a, Q, X>,
    main: &'f Formula<'f>,
    relations: &'f Formula<'f>,
    order: &'f [u32],
    position: &'f HashMap<u32, usize>,
    value: Vec<Option<bool>>,
    /// Atom of each boolean that stands for one.
    atom: Vec<Option<u32>>,
    /// Booleans of the atoms, to write learnt clauses.
    var: HashMap<u32, Var>,
    levels: usize,
    /// Assignments checked.
    checked: u64,
    /// Assignments refuted (one learnt clause each).
    refuted: u64,
    clause: Vec<Lit>,
}

impl<Q: Mode, X: 'static> Lp<'_, '_, '_, Q, X> {
    /// The length of the shortest prefix of `value` (in the atoms' order)
    /// on which the formula is Kleene-true (all of it at worst).
    fn cube_length(&self, value: &mut [Option<bool>]) -> usize {
        let full: Vec<Option<bool>> = value.to_vec();
        value.iter_mut().for_each(|v| *v = None);
        for depth in 0..=self.order.len() {
            if depth > 0 {
                value[depth - 1] = full[depth - 1];
            }
            if kleene_true(self.main, self.relations, self.position, value) {
                return depth;
            }
        }
        self.order.len()
    }
}

impl<Q: Mode, X: 'static> Theory for Lp<'_, '_, '_, Q, X> {
    fn final_check(&mut self, acts: &mut TheoryArg) {
        let mut value = std::mem::take(&mut self.value);
        value.clear();
        value.resize(self.order.len(), None);
        for l in acts.model() {
            if let Some(Some(a)) = self.atom.get(l.var().idx() as usize)
                && let Some(&p) = self.position.get(a)
            {
                value[p] = Some(l.sign());
            }
        }
        let k = self.cube_length(&mut value);
        let mut key: Vec<(u32, bool)> = self.order[..k]
            .iter()
            .zip(&value)
            .filter_map(|(&a, v)| Some((a, (*v)?)))
            .filter(|&(a, _)| self.ctx.linear(a).is_some())
            .collect();
        self.value = value;
        key.sort_unstable();
        self.checked += 1;
        if !matches!(self.ctx.lp_key(&key), LpResult::Infeasible) {
            return;
        }
        self.refuted += 1;
        let core = self
            .ctx
            .lp_core(&key)
            .unwrap_or_else(|| core(&key, &mut |s| self.ctx.lp_key(s)));
        self.clause.clear();
        for (a, v) in core {
            self.clause.push(Lit::new(self.var[&a], !v));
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

/// The LP's verdict on a sorted set of linear literals.
pub(crate) type LpOf<'l> = dyn FnMut(&[(u32, bool)]) -> LpResult + 'l;

/// An infeasible core of `lits` (sorted, all linear, infeasible together):
/// a subset the LP also finds infeasible, irreducible when the LP is
/// monotone on subsets. By progression: the shortest infeasible prefix is
/// found by bisection, its last literal joins the core (which is put in
/// front), and the rest is searched again, so the cost is about
/// `|core| · log2 |lits|` LPs. A certificate of infeasibility (Farkas
/// multipliers) names its support directly and can replace this where the
/// LP gives one.
pub(crate) fn core(lits: &[(u32, bool)], lp: &mut LpOf<'_>) -> Vec<(u32, bool)> {
    let mut infeasible = |s: &[(u32, bool)]| {
        let mut k = s.to_vec();
        k.sort_unstable();
        matches!(lp(&k), LpResult::Infeasible)
    };
    let mut fixed: Vec<(u32, bool)> = Vec::new();
    let mut rest: Vec<(u32, bool)> = lits.to_vec();
    let mut with = Vec::new();
    loop {
        if !fixed.is_empty() && infeasible(&fixed) {
            return fixed;
        }
        if rest.is_empty() {
            // Only an LP that is not monotone on subsets gets here: the
            // whole set is the core then.
            return lits.to_vec();
        }
        // fixed + rest[..hi] is infeasible, fixed + rest[..lo] is not known to be.
        let (mut lo, mut hi) = (0, rest.len());
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            with.clear();
            with.extend_from_slice(&fixed);
            with.extend_from_slice(&rest[..mid]);
            if infeasible(&with) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        fixed.push(rest[hi - 1]);
        rest.truncate(hi - 1);
    }
}

/// The cubes of `main ∧ relations` (up to `limit`; see the module docs),
/// atoms in first-mention order (`main`'s first).
pub(crate) fn search<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    main: &Formula<'_>,
    relations: &Formula<'_>,
    limit: usize,
) -> Found {
    let mut order = main.atoms();
    for a in relations.atoms() {
        if !order.contains(&a) {
            order.push(a);
        }
    }
    let position: HashMap<u32, usize> = order.iter().enumerate().map(|(p, &a)| (a, p)).collect();
    let mut enc = Encoding::new();
    for &a in &order {
        enc.atom_lit(a);
    }
    for p in main.parts.iter().chain(&relations.parts) {
        let l = enc.encode(p.expr, p.offset);
        enc.clause(&[if p.want { l } else { !l }]);
    }
    let mut th = Lp {
        ctx,
        main,
        relations,
        order: &order,
        position: &position,
        value: Vec::new(),
        atom: enc.atom.clone(),
        var: enc.var.clone(),
        levels: 0,
        checked: 0,
        refuted: 0,
        clause: Vec::new(),
    };
    let mut found = Found {
        atoms: order.len(),
        ..Found::default()
    };
    let limit = limit.max(1);
    let mut solve = |enc: &mut Encoding, th: &mut Lp<'_, '_, '_, Q, X>, assume: &[Lit]| {
        found.solves += 1;
        enc.solver.solve_limited_th(th, assume) == lbool::TRUE
    };
    let mut assume: Vec<Lit> = Vec::new();
    let mut cubes = Vec::new();
    let mut truncated = false;
    while solve(&mut enc, &mut th, &[]) {
        if cubes.len() >= limit {
            truncated = true;
            break;
        }
        // The lexicographically greatest assignment, atom by atom, down to
        // the first prefix on which the formula is true.
        let mut value: Vec<Option<bool>> = vec![None; order.len()];
        let mut model: Vec<Option<bool>> = order.iter().map(|&a| enc.value(a)).collect();
        assume.clear();
        let mut depth = 0;
        loop {
            if kleene_true(main, relations, &position, &value) || depth == order.len() {
                break;
            }
            let a = order[depth];
            let lit = enc.atom_lit(a);
            if model[depth] != Some(true) {
                assume.push(lit);
                if solve(&mut enc, &mut th, &assume) {
                    model = order.iter().map(|&a| enc.value(a)).collect();
                } else {
                    assume.pop();
                    model[depth] = Some(false);
                }
            }
            let v = model[depth] == Some(true);
            if assume.len() == depth {
                assume.push(if v { lit } else { !lit });
            }
            value[depth] = Some(v);
            depth += 1;
        }
        let lits: Vec<(u32, bool)> = order
            .iter()
            .zip(&value)
            .filter_map(|(&a, v)| v.map(|v| (a, v)))
            .collect();
        let lp = ctx.lp_key(&ctx.linear_key(&lits));
        // Block every completion of the cube.
        let block: Vec<Lit> = assume.iter().map(|&l| !l).collect();
        if block.is_empty() || !enc.solver.add_clause_reuse(&mut block.clone()) {
            if !matches!(lp, LpResult::Infeasible) {
                cubes.push(Cube { lits, lp });
            }
            break;
        }
        // A subset of a feasible set that the LP calls infeasible (only
        // through its tolerance) is no case.
        if !matches!(lp, LpResult::Infeasible) {
            cubes.push(Cube { lits, lp });
        }
    }
    found.cubes = cubes;
    found.truncated = truncated;
    found.checked = th.checked;
    found.by_lp = th.refuted;
    found
}
