//! Guard checks per source mode (disjointness, exhaustiveness), decided
//! within the mode's invariant, and the checks of declared relations:
//! symbolic over truth assignments of atoms ([`super::cubes`]), by LP on
//! linear literals, and by a concrete search for opaque atoms. Every point
//! printed is re-evaluated first ([`super::witness`]).

mod checks;

use super::cubes::{Cube, Formula, Found, search};
use super::integer;
use super::lp::LpResult;
use super::skeleton::Lits;
use super::witness::{Point, Violation, literal_text, make_exact_in};
use super::{Concrete, Realisation, SearchRng, VerifyOptions};
use crate::automaton::{AtomSem, HybridAutomaton, LinearConstraint, Mode, RelationId};
use crate::certificate::Rational;
pub use checks::{disjointness, exhaustiveness, relations};
pub(crate) use checks::{
    disjointness_in, exhaustiveness_in, inexact_note, mode_guards, proved_relations, relations_in,
    too_many, valuation,
};
use std::cell::{Cell, RefCell};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// A sorted set of linear literals, as the LP is asked it.
type Key = Vec<(u32, bool)>;

/// A state drawn by the concrete search, with the truth of every atom on it
/// (`None` where an atom cannot be evaluated).
pub(crate) struct Drawn<X> {
    pub(crate) x: X,
    pub(crate) val: Vec<Option<bool>>,
}

/// What every guard check of one automaton shares: the drawn states, the
/// images of target invariants through affine resets, and a cache of LP
/// results.
pub(crate) struct Context<'a, Q, X> {
    pub(crate) aut: &'a HybridAutomaton<Q, X>,
    pub(crate) opts: &'a VerifyOptions<X>,
    pub(crate) drawn: Vec<Drawn<X>>,
    pub(crate) cases: u32,
    lp_cache: RefCell<HashMap<Key, LpResult>>,
    /// The checked rational point of each feasible key of `lp_cache`.
    lp_points: RefCell<HashMap<Key, Vec<Rational>>>,
    /// Of the infeasible keys, the literals the checked multipliers rest on.
    lp_cores: RefCell<HashMap<Lits, Lits>>,
    /// Linear constraints of image atoms (id `n·(1 + edge) + atom`): the
    /// target invariant's linear atoms pulled back through the edge's
    /// affine reset.
    images: HashMap<u32, LinearConstraint>,
    /// Whether the relations can all hold together (`None`: not decided
    /// yet, or too many linked atoms to tell; see `satisfiable_state`).
    satisfiable: Cell<Option<Option<bool>>>,
    /// The reals that are declared integer counters: every question is
    /// decided, and every point checked, with them integral.
    pub(crate) ints: Vec<usize>,
}

/// Most drawn states combined with one LP point.
const POINT_TRIALS: usize = 64;

/// Most cubes of one formula tried for a witness.
const CUBE_TRIALS: usize = 16;

impl<'a, Q: Mode, X: 'static> Context<'a, Q, X> {
    pub(crate) fn new(aut: &'a HybridAutomaton<Q, X>, opts: &'a VerifyOptions<X>) -> Self {
        // One generator for all samplers, in the order they were added.
        let mut rng = SearchRng::new(opts.config.seed);
        let mut drawn = Vec::new();
        let mut cases = 0;
        for (sampler, n) in &opts.generators {
            for _ in 0..*n {
                cases += 1;
                if let Some(x) = sampler.draw(&mut rng) {
                    let val = valuation(aut, &x);
                    drawn.push(Drawn { x, val });
                }
            }
        }
        let images = super::jumps::image_constraints(aut);
        Context {
            aut,
            opts,
            drawn,
            cases,
            lp_cache: RefCell::new(HashMap::new()),
            lp_points: RefCell::new(HashMap::new()),
            lp_cores: RefCell::new(HashMap::new()),
            images,
            satisfiable: Cell::new(None),
            ints: integer::coordinates(aut),
        }
    }

    /// Number of atoms of the automaton: the offset unit of image atoms.
    pub(crate) fn n(&self) -> u32 {
        self.aut.atoms.len() as u32
    }

    /// Whether some assignment satisfies every relation, one group of
    /// relations linked by shared atoms at a time (groups share no atom, so
    /// they are independent, up to linear atoms of different groups
    /// constraining the same reals, which this does not see). Computed once.
    pub(crate) fn relations_satisfiable(&self) -> Option<bool> {
        if let Some(s) = self.satisfiable.get() {
            return s;
        }
        // While deciding, searches must not consult this (they would recurse).
        self.satisfiable.set(Some(Some(true)));
        let rels = &self.aut.relations;
        let atoms_of = |r: usize| {
            let mut s = BTreeSet::new();
            rels[r].expr.atoms(&mut s);
            s
        };
        let mut done = vec![false; rels.len()];
        let mut result = Some(true);
        for start in 0..rels.len() {
            if done[start] {
                continue;
            }
            let mut atoms = atoms_of(start);
            let mut group = vec![start];
            done[start] = true;
            loop {
                let mut grew = false;
                for (r, d) in done.iter_mut().enumerate() {
                    let ra = atoms_of(r);
                    if !*d && !ra.is_disjoint(&atoms) {
                        atoms.extend(ra);
                        group.push(r);
                        *d = true;
                        grew = true;
                    }
                }
                if !grew {
                    break;
                }
            }
            if atoms.len() > self.max_atoms() {
                result = None;
                continue;
            }
            let mut f = Formula::new();
            for &r in &group {
                f = f.and(&rels[r].expr, true);
            }
            if search(self, &f, &Formula::new(), 1).cubes.is_empty() {
                result = Some(false);
                break;
            }
        }
        self.satisfiable.set(Some(result));
        result
    }

    pub(crate) fn max_atoms(&self) -> usize {
        self.opts.config.max_atoms
    }

    pub(crate) fn searched(&self) -> bool {
        !self.opts.generators.is_empty()
    }

    /// The linear constraint of atom (or image atom) `id`.
    pub(crate) fn linear(&self, id: u32) -> Option<&LinearConstraint> {
        if id < self.n() {
            match &self.aut.atoms[id as usize].sem {
                AtomSem::Linear(c) => Some(c),
                AtomSem::Opaque(_) => None,
            }
        } else {
            self.images.get(&id)
        }
    }

    /// The name of atom `id`; image atoms carry a prime (`A'`: `A` after
    /// the jump).
    pub(crate) fn name(&self, id: u32) -> String {
        let n = self.n().max(1);
        let base = &self.aut.atoms[(id % n) as usize].name;
        if id < n {
            base.clone()
        } else {
            format!("{base}'")
        }
    }

    /// The linear literals of `lits`, sorted: the key [`Context::lp_key`]
    /// is asked.
    pub(crate) fn linear_key(&self, lits: &[(u32, bool)]) -> Key {
        let mut key: Key = lits
            .iter()
            .copied()
            .filter(|&(a, _)| self.linear(a).is_some())
            .collect();
        key.sort_unstable();
        key
    }

    /// The LP verdict on the literals `key` (sorted, all linear), the
    /// integer counters integral (branch and bound, [`integer::decide`]).
    pub(crate) fn lp_key(&self, key: &[(u32, bool)]) -> LpResult {
        if key.is_empty() {
            return LpResult::Feasible(Vec::new());
        }
        if let Some(r) = self.lp_cache.borrow().get(key) {
            return r.clone();
        }
        let literals: Vec<(&LinearConstraint, bool)> = key
            .iter()
            .filter_map(|&(a, v)| self.linear(a).map(|c| (c, v)))
            .collect();
        let dim = self.aut.dimension.unwrap_or(0);
        let d = integer::decide_exact(dim, &literals, &self.ints, self.opts.config.lp_tolerance);
        if let Some(p) = d.point.filter(|_| literals.len() == key.len()) {
            self.lp_points.borrow_mut().insert(key.to_vec(), p);
        }
        if let Some(core) = d.core.filter(|_| literals.len() == key.len()) {
            let core = core.iter().map(|&i| key[i]).collect();
            self.lp_cores.borrow_mut().insert(key.to_vec(), core);
        }
        self.lp_cache
            .borrow_mut()
            .insert(key.to_vec(), d.result.clone());
        d.result
    }

    /// An infeasible core of `key` (after [`Context::lp_key`] found it
    /// infeasible) named by the support of its checked multipliers, when
    /// the LP gave one.
    pub(crate) fn lp_core(&self, key: &[(u32, bool)]) -> Option<Vec<(u32, bool)>> {
        self.lp_cores.borrow().get(key).cloned()
    }

    /// `main` plus the relations linked to its atoms (transitively, at each
    /// offset), unless that makes more than `max_atoms`.
    pub(crate) fn relations_for<'e>(&'e self, main: &Formula<'e>) -> Formula<'e> {
        self.linked_relations(main).0
    }

    /// [`Context::relations_for`], with the relation index of each part.
    fn linked_relations<'e>(&'e self, main: &Formula<'e>) -> (Formula<'e>, Vec<usize>) {
        let n = self.n().max(1);
        let mut offsets: Vec<u32> = main.parts.iter().map(|p| p.offset).collect();
        offsets.sort_unstable();
        offsets.dedup();
        let rel_atoms: Vec<BTreeSet<u32>> = self
            .aut
            .relations
            .iter()
            .map(|r| {
                let mut s = BTreeSet::new();
                r.expr.atoms(&mut s);
                s
            })
            .collect();
        let main_atoms: BTreeSet<u32> = main.atoms().into_iter().collect();
        let mut out = Formula::new();
        let mut index = Vec::new();
        let mut total = main_atoms.len();
        for off in offsets {
            let mut set: BTreeSet<u32> = main_atoms
                .iter()
                .filter(|&&a| a >= off && a < off + n)
                .map(|&a| a - off)
                .collect();
            let seed = set.len();
            let mut chosen = BTreeSet::new();
            loop {
                let mut grew = false;
                for (r, ra) in rel_atoms.iter().enumerate() {
                    if !chosen.contains(&r) && !ra.is_disjoint(&set) {
                        set.extend(ra.iter().copied());
                        chosen.insert(r);
                        grew = true;
                    }
                }
                if !grew {
                    break;
                }
            }
            if total + set.len() - seed > self.max_atoms() {
                continue;
            }
            total += set.len() - seed;
            for r in chosen {
                out = out.and_image(&self.aut.relations[r].expr, true, off);
                index.push(r);
            }
        }
        (out, index)
    }

    /// The relations that exclude a witness of `main`: false on a cube of
    /// `main` searched without relations (all of them when they cannot hold
    /// together). A verdict that such a relation made is only as good as
    /// the relation.
    pub(crate) fn rests_on(&self, main: &Formula<'_>) -> Vec<RelationId> {
        let (rel, index) = self.linked_relations(main);
        if rel.parts.is_empty() {
            return Vec::new();
        }
        if self.relations_satisfiable() == Some(false) {
            return (0..self.aut.relations.len()).map(RelationId::new).collect();
        }
        let free = search(self, main, &Formula::new(), CUBE_TRIALS);
        let mut used = BTreeSet::new();
        for cube in &free.cubes {
            let value = |a: u32| cube.lits.iter().find(|l| l.0 == a).map(|l| l.1);
            for (part, &r) in rel.parts.iter().zip(&index) {
                let v = super::cubes::eval3(part.expr, &mut |a| value(a + part.offset));
                if v == Some(false) {
                    used.insert(r);
                }
            }
        }
        used.into_iter().map(RelationId::new).collect()
    }

    /// The cubes of `main` under the linked relations.
    pub(crate) fn cubes(&self, main: &Formula<'_>, limit: usize) -> Found {
        let rel = self.relations_for(main);
        search(self, main, &rel, limit)
    }

    pub(crate) fn assignment(&self, lits: &[(u32, bool)]) -> BTreeMap<String, bool> {
        lits.iter().map(|&(a, v)| (self.name(a), v)).collect()
    }

    pub(crate) fn point(&self, p: &[f64]) -> Point {
        Point::new(self.aut.variables(), p)
    }

    /// The reals of `x`, if the state has them.
    pub(crate) fn reals_of(&self, x: &X) -> Option<Vec<f64>> {
        let access = self.aut.reals?;
        let mut v = Vec::new();
        (access.get)(x, &mut v);
        Some(v)
    }

    /// Whether the integer counters of `x` hold integers (a state that
    /// gives one a fraction is no state of the model).
    pub(crate) fn counters_integral(&self, x: &X) -> bool {
        self.ints.is_empty()
            || self.reals_of(x).is_none_or(|v| {
                self.ints
                    .iter()
                    .all(|&i| v.get(i).is_none_or(|c| c.fract() == 0.0))
            })
    }

    /// The linear literals of `lits` (atom constraint, value).
    pub(crate) fn linear_literals(&self, lits: &[(u32, bool)]) -> Vec<(&LinearConstraint, bool)> {
        lits.iter()
            .filter_map(|&(a, v)| self.linear(a).map(|c| (c, v)))
            .collect()
    }

    /// The LP point of `cube` made exact on its linear literals, and the
    /// violation left if that failed.
    #[allow(clippy::type_complexity)]
    pub(crate) fn exact_point(
        &self,
        cube: &Cube,
    ) -> Option<(Vec<f64>, Option<Violation>, Option<Vec<Rational>>)> {
        let LpResult::Feasible(p) = &cube.lp else {
            return None;
        };
        if p.is_empty() {
            return None;
        }
        let lits = self.linear_literals(&cube.lits);
        // The LP's own rational point, where it answered these literals.
        let known = self
            .lp_points
            .borrow()
            .get(&self.linear_key(&cube.lits))
            .cloned();
        let e = match known {
            Some(r) => super::witness::exact_at(&lits, r, &self.ints),
            None => make_exact_in(&lits, p.clone(), &self.ints),
        };
        let violation = e.worst.map(|(i, by)| Violation {
            constraint: literal_text(lits[i].0, lits[i].1, self.aut.variables()),
            by,
        });
        Some((e.point, violation, e.rational))
    }

    /// The rational point `r` by variable name, for a witness.
    pub(crate) fn rational_point(&self, r: &[Rational]) -> BTreeMap<String, String> {
        let names = self.aut.variables();
        r.iter()
            .enumerate()
            .map(|(i, v)| {
                let n = names.get(i).cloned().unwrap_or_else(|| format!("x{i}"));
                (n, v.to_string())
            })
            .collect()
    }

    /// `true` when every atom of `f` is linear (image atoms included).
    pub(crate) fn all_linear(&self, f: &Formula<'_>) -> bool {
        f.atoms().iter().all(|&a| self.linear(a).is_some())
    }

    /// Looks for a concrete realisation of `main` (offset-0 parts only):
    /// the drawn states first (agreeing with `cubes[0]` when `agree`), then
    /// the LP point of each cube, made exact and evaluated alone when every
    /// atom is linear, else put into drawn states.
    pub(crate) fn realise(&self, main: &Formula<'_>, cubes: &[Cube], agree: bool) -> Realisation {
        let atoms = main.atoms();
        let agrees = |val: &[Option<bool>]| {
            !agree
                || cubes.first().is_none_or(|c| {
                    c.lits
                        .iter()
                        .all(|&(a, v)| (a as usize) < val.len() && val[a as usize] == Some(v))
                })
        };
        let holds_on = |val: &[Option<bool>]| {
            atoms.iter().all(|&a| val[a as usize].is_some())
                && main.eval(&mut |a| val[a as usize].unwrap_or(false))
                && agrees(val)
        };
        let lits_of = |val: &[Option<bool>]| -> Vec<(u32, bool)> {
            atoms
                .iter()
                .map(|&a| (a, val[a as usize].unwrap_or(false)))
                .collect()
        };
        for d in &self.drawn {
            if holds_on(&d.val) && self.counters_integral(&d.x) {
                return Realisation {
                    assignment: self.assignment(&lits_of(&d.val)),
                    point: self.reals_of(&d.x).map(|p| self.point(&p)),
                    exact: true,
                    violation: None,
                    rational: None,
                    concrete: Concrete::Found {
                        state: self.debug(&d.x),
                    },
                };
            }
        }
        let all_linear = self.all_linear(main);
        if atoms.is_empty() && !cubes.is_empty() {
            // A constant formula: any state realises it.
            return Realisation {
                assignment: BTreeMap::new(),
                point: None,
                exact: true,
                violation: None,
                rational: None,
                concrete: Concrete::Point,
            };
        }
        let mut inexact: Option<(Vec<f64>, Option<Violation>, &Cube)> = None;
        for cube in cubes.iter().take(CUBE_TRIALS) {
            let Some((p, violation, rational)) = self.exact_point(cube) else {
                continue;
            };
            if all_linear {
                // Exact only at a rational point, in exact arithmetic.
                if let Some(r) = &rational {
                    let at = |a: u32| {
                        self.linear(a)
                            .is_some_and(|c| super::lp::literal_holds_exactly(c, true, r))
                    };
                    if main.eval(&mut |a| at(a)) {
                        let lits: Vec<(u32, bool)> = atoms.iter().map(|&a| (a, at(a))).collect();
                        return Realisation {
                            assignment: self.assignment(&lits),
                            point: Some(self.point(&p)),
                            exact: true,
                            violation: None,
                            rational: Some(self.rational_point(r)),
                            concrete: Concrete::Point,
                        };
                    }
                }
                let worse = |v: &Option<Violation>, w: &Option<Violation>| match (v, w) {
                    (Some(v), Some(w)) => v.by > w.by,
                    _ => false,
                };
                if inexact.as_ref().is_none_or(|i| worse(&i.1, &violation)) {
                    inexact = Some((p, violation, cube));
                }
                continue;
            }
            if let (Some(access), Some(clone)) = (self.aut.reals, self.opts.clone) {
                for d in self.drawn.iter().take(POINT_TRIALS) {
                    let mut y = clone(&d.x);
                    (access.set)(&mut y, &p);
                    let val = valuation(self.aut, &y);
                    if holds_on(&val) {
                        return Realisation {
                            assignment: self.assignment(&lits_of(&val)),
                            point: Some(self.point(&p)),
                            exact: true,
                            violation: None,
                            rational: None,
                            concrete: Concrete::Found {
                                state: self.debug(&y),
                            },
                        };
                    }
                }
            }
        }
        if let Some((p, violation, cube)) = inexact {
            return Realisation {
                assignment: self.assignment(&cube.lits),
                point: Some(self.point(&p)),
                exact: false,
                violation,
                rational: None,
                concrete: Concrete::Inexact,
            };
        }
        let first = cubes.first();
        let point = first
            .and_then(|c| self.exact_point(c))
            .map(|(p, _, _)| self.point(&p));
        let concrete = if all_linear {
            // Only an undecided LP leaves a linear formula without a point.
            Concrete::Inexact
        } else if self.searched() {
            Concrete::NotFound { cases: self.cases }
        } else {
            Concrete::NotSearched
        };
        Realisation {
            assignment: first.map(|c| self.assignment(&c.lits)).unwrap_or_default(),
            point,
            exact: false,
            violation: None,
            rational: None,
            concrete,
        }
    }

    pub(crate) fn debug(&self, x: &X) -> String {
        self.opts.debug.map(|d| d(x)).unwrap_or_default()
    }
}
