//! The discrete skeleton of an automaton, as the termination checks and
//! the Promela export see it: per mode, which edge is taken (after
//! priorities), whether the mode stays, or whether it is blocked, under
//! each truth assignment of its atoms. Atoms over the declared variables
//! are kept as literals (constraints on the variables); every other atom
//! is free, subject to the relations the verifier proved and, for linear
//! atoms, to the LP (an assignment whose linear literals have no common
//! point is dropped).
//!
//! On top of it: polyhedra over the variables (a box and affine
//! half-spaces, minimised in closed form on a box and by LP otherwise),
//! the values the variables can have on entry into each mode (interval
//! inference with widening to thresholds, then narrowing), and an explicit
//! exploration of the abstract states `(mode, values, budgets used)` that
//! confirms witnesses.

mod explore;
mod poly;

use super::assignments::feasible_assignments;
use super::lp::{LpResult, decide_exact};
use crate::automaton::{Affine, AtomSem, Expr, HybridAutomaton, Mode, VarKind};
pub(crate) use explore::{AbsState, Explored, Move};
use poly::literal_halves;
pub(crate) use poly::{Opt, Poly};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// Most feasible truth assignments of one mode (per edge, and where it
/// stays or is blocked) that the skeleton enumerates; a mode with more
/// counts every edge, staying and blocking as possible, and the checks
/// that depend on it are unverified.
const SKELETON_ASSIGNMENTS: usize = 1 << 16;

/// A conjunction of literals over atoms defined on the variables.
pub(crate) type Lits = Vec<(u32, bool)>;

/// What one mode does, by truth assignment of its atoms, projected onto the
/// atoms over variables.
#[derive(Debug, Clone, Default)]
pub(crate) struct ModeCases {
    /// Per outgoing edge id: the literal sets under which it is taken.
    pub(crate) takes: BTreeMap<u32, Vec<Lits>>,
    /// Where no edge is enabled and the stay condition holds.
    pub(crate) stays: Vec<Lits>,
    /// Where no edge is enabled and the stay condition fails.
    pub(crate) blocked: Vec<Lits>,
    /// A witness assignment (all atoms) per stay literal set, for reports.
    pub(crate) stay_witness: Vec<BTreeMap<String, bool>>,
    /// `false` when the mode has too many atoms to enumerate: then every
    /// edge, staying and blocking count as possible everywhere.
    pub(crate) exact: bool,
    /// Per stay literal set, the linear literals of one assignment (for
    /// the dwell measure's LP).
    pub(crate) stay_linear: Vec<Vec<Vec<(u32, bool)>>>,
}

/// The skeleton of every mode, plus what the checks share.
pub(crate) struct Skeleton<'a, Q, X> {
    pub(crate) aut: &'a HybridAutomaton<Q, X>,
    /// Per node index.
    pub(crate) modes: Vec<ModeCases>,
    pub(crate) ints: Vec<bool>,
    pub(crate) bounds: Vec<[f64; 2]>,
    /// Per node index: the box of the variables' values on entry, `None`
    /// when the mode is not reached.
    pub(crate) region: Vec<Option<Vec<[f64; 2]>>>,
    /// The relations used (proved ones), by index.
    pub(crate) relations: Vec<usize>,
    pub(crate) max_states: usize,
    /// Where the LP's search starts (never what decides).
    pub(crate) lp_tolerance: f64,
    /// The termination questions' answers by block
    /// (`termination::ask`).
    pub(crate) asked:
        std::cell::RefCell<std::collections::HashMap<super::termination::AskKey, LpResult>>,
}

impl<'a, Q: Mode, X> Skeleton<'a, Q, X> {
    /// The skeleton, using the relations with the given indices.
    pub(crate) fn new(
        aut: &'a HybridAutomaton<Q, X>,
        relations: Vec<usize>,
        max_atoms: usize,
        max_states: usize,
        lp_tolerance: f64,
    ) -> Self {
        let d = &aut.discrete;
        let ints: Vec<bool> = d.vars.iter().map(|v| v.kind == VarKind::Int).collect();
        let bounds: Vec<[f64; 2]> = d.vars.iter().map(|v| [v.lo, v.hi]).collect();
        let mut s = Skeleton {
            aut,
            modes: Vec::new(),
            ints,
            bounds,
            region: Vec::new(),
            relations,
            max_states,
            lp_tolerance,
            asked: Default::default(),
        };
        s.modes = aut
            .graph
            .node_indices()
            .map(|n| s.cases(n, max_atoms, lp_tolerance))
            .collect();
        s.region = s.infer_regions();
        s
    }

    pub(crate) fn n_vars(&self) -> usize {
        self.bounds.len()
    }

    pub(crate) fn var_name(&self, i: usize) -> &str {
        &self.aut.discrete.names[i]
    }

    fn is_var_atom(&self, a: u32) -> bool {
        self.aut.discrete.atoms.contains_key(&a)
    }

    /// Enumerates the truth assignments of the atoms of node `n`'s guards
    /// and stay condition, and of the relations linked to them.
    fn cases(&self, n: petgraph::graph::NodeIndex, max_atoms: usize, tol: f64) -> ModeCases {
        let aut = self.aut;
        let m = &aut.graph[n];
        let mut out = ModeCases {
            exact: true,
            ..ModeCases::default()
        };
        if matches!(m.flow_kind(), crate::automaton::FlowKind::Terminal) {
            return out;
        }
        let mut atoms = BTreeSet::new();
        for &e in &m.out {
            aut.edge_rec(e).expr.atoms(&mut atoms);
        }
        m.stay_expr.atoms(&mut atoms);
        let rel_atoms = |r: usize| {
            let mut s = BTreeSet::new();
            aut.relations[r].expr.atoms(&mut s);
            s
        };
        loop {
            let before = atoms.len();
            for &r in &self.relations {
                let ra = rel_atoms(r);
                if !ra.is_disjoint(&atoms) {
                    atoms.extend(ra);
                }
            }
            if atoms.len() == before {
                break;
            }
        }
        let rels: Vec<usize> = self
            .relations
            .iter()
            .copied()
            .filter(|&r| rel_atoms(r).is_subset(&atoms))
            .collect();
        let atoms: Vec<u32> = atoms.into_iter().collect();
        if atoms.len() > max_atoms {
            return self.unknown_cases(n);
        }
        let dim = aut.dimension.unwrap_or(0);
        let linear: Vec<bool> = atoms
            .iter()
            .map(|&a| matches!(aut.atoms[a as usize].sem, AtomSem::Linear(_)))
            .collect();
        let shown: Vec<usize> = (0..atoms.len())
            .filter(|&p| self.is_var_atom(atoms[p]))
            .collect();
        // One cache for the mode's enumerations: they ask the same sets.
        type Answer = (LpResult, Option<Vec<(u32, bool)>>);
        let mut lp_cache: HashMap<Vec<(u32, bool)>, Answer> = HashMap::new();
        let mut lp = |key: &[(u32, bool)]| -> Answer {
            if let Some(r) = lp_cache.get(key) {
                return r.clone();
            }
            let lits = aut.linear_of(key);
            let d = decide_exact(dim, &lits, tol);
            let core = d
                .core
                .filter(|_| lits.len() == key.len())
                .map(|c| c.iter().map(|&i| key[i]).collect());
            let r = (d.result, core);
            lp_cache.insert(key.to_vec(), r.clone());
            r
        };
        let mut hold: Vec<&Expr> = rels.iter().map(|&r| &aut.relations[r].expr).collect();
        let n_rels = hold.len();
        // What the executor does, as formulas over the atoms: edge `e` is
        // taken where its guard holds and no edge of higher priority is
        // enabled (`out` is sorted by priority, highest first); the mode
        // stays or is blocked where no edge is enabled.
        let guard = |e: u32| aut.edge_rec(e).expr.clone();
        let any = |es: &[u32]| {
            es.iter().fold(Expr::False, |acc, &e| {
                Expr::Or(Box::new(acc), Box::new(guard(e)))
            })
        };
        let not = |e: Expr| Expr::Not(Box::new(e));
        let and = |a: Expr, b: Expr| Expr::And(Box::new(a), Box::new(b));
        let mut outcomes: Vec<(Option<u32>, Expr)> = Vec::new();
        for (k, &e) in m.out.iter().enumerate() {
            let p = aut.edge_rec(e).priority;
            let higher: Vec<u32> = m.out[..k]
                .iter()
                .copied()
                .filter(|&h| aut.edge_rec(h).priority != p)
                .collect();
            outcomes.push((Some(e), and(guard(e), not(any(&higher)))));
        }
        let none = not(any(&m.out));
        let stay = and(none.clone(), m.stay_expr.clone());
        let blocked = and(none, not(m.stay_expr.clone()));
        let mut complete = true;
        // Which literal sets over the variables each edge is taken under
        // (one enumeration projected onto the variables' atoms per edge).
        for (e, f) in &outcomes {
            hold.truncate(n_rels);
            hold.push(f);
            let found = feasible_assignments(
                &atoms,
                &linear,
                &hold,
                Some(&shown),
                &mut lp,
                SKELETON_ASSIGNMENTS,
            );
            complete &= found.complete;
            if let Some(e) = e
                && !found.found.is_empty()
            {
                let takes = out.takes.entry(*e).or_default();
                for a in &found.found {
                    takes.push(shown.iter().map(|&p| (atoms[p], a.values[p])).collect());
                }
            }
        }
        hold.truncate(n_rels);
        hold.push(&blocked);
        let found = feasible_assignments(
            &atoms,
            &linear,
            &hold,
            Some(&shown),
            &mut lp,
            SKELETON_ASSIGNMENTS,
        );
        complete &= found.complete;
        for a in &found.found {
            out.blocked
                .push(shown.iter().map(|&p| (atoms[p], a.values[p])).collect());
        }
        // Where it stays: every assignment, in counting order, where the
        // mode's flow is affine, since the dwell checks then read the linear
        // literals of each; otherwise one per set of literals over the
        // variables, like the edges (no check reads more of them).
        hold.truncate(n_rels);
        hold.push(&stay);
        let every = aut.discrete.flows[n.index()].is_some();
        let found = feasible_assignments(
            &atoms,
            &linear,
            &hold,
            (!every).then_some(&shown[..]),
            &mut lp,
            SKELETON_ASSIGNMENTS,
        );
        complete &= found.complete;
        for a in &found.found {
            let lits: Lits = shown.iter().map(|&p| (atoms[p], a.values[p])).collect();
            let lin: Vec<(u32, bool)> = (0..atoms.len())
                .filter(|&p| linear[p])
                .map(|p| (atoms[p], a.values[p]))
                .collect();
            if let Some(i) = out.stays.iter().position(|l| *l == lits) {
                out.stay_linear[i].push(lin);
            } else {
                out.stays.push(lits);
                out.stay_witness.push(
                    atoms
                        .iter()
                        .zip(&a.values)
                        .map(|(&at, &v)| (aut.atoms[at as usize].name.clone(), v))
                        .collect(),
                );
                out.stay_linear.push(vec![lin]);
            }
        }
        if !complete {
            return self.unknown_cases(n);
        }
        out
    }

    /// Every edge, staying and blocking possible everywhere in node `n`:
    /// what the checks assume of a mode they cannot enumerate.
    fn unknown_cases(&self, n: petgraph::graph::NodeIndex) -> ModeCases {
        let m = &self.aut.graph[n];
        let mut out = ModeCases::default();
        for &e in &m.out {
            out.takes.insert(e, vec![Vec::new()]);
        }
        if m.stay_expr != Expr::False {
            out.stays.push(Vec::new());
            out.stay_witness.push(BTreeMap::new());
            out.stay_linear.push(Vec::new());
        }
        out.blocked.push(Vec::new());
        out
    }

    /// The polyhedra of `lits` within `base` (several when a literal is a
    /// `!=`); empty ones are dropped.
    pub(crate) fn polys(&self, base: &[[f64; 2]], lits: &Lits) -> Vec<Poly> {
        let mut out = vec![Poly::of_box(base)];
        for &(a, v) in lits {
            let c = &self.aut.discrete.atoms[&a];
            let alts = literal_halves(c, v, &self.ints);
            let mut next = Vec::new();
            for p in &out {
                for conj in &alts {
                    let mut q = p.clone();
                    if conj.iter().all(|h| q.add(h, &self.ints)) {
                        next.push(q);
                    }
                }
            }
            out = next;
        }
        out.retain(|p| !matches!(p.minimize(&Affine::constant(0.0), &self.ints), Opt::Empty));
        out
    }

    /// Whether `lits` hold at the values `v`.
    pub(crate) fn lits_hold(&self, lits: &Lits, v: &[f64]) -> bool {
        lits.iter()
            .all(|&(a, value)| self.aut.discrete.atoms[&a].holds(v) == value)
    }

    /// The initial box of the variables.
    pub(crate) fn initial_box(&self) -> Vec<[f64; 2]> {
        self.aut.discrete.vars.iter().map(|v| v.init).collect()
    }

    /// The box of edge `e`'s update of the points of `p`, clamped to the
    /// bounds; `None` when the solver did not decide.
    fn image(&self, e: u32, p: &Poly) -> Option<Vec<[f64; 2]>> {
        let upd = &self.aut.discrete.updates[e as usize];
        let mut out = Vec::with_capacity(self.n_vars());
        for i in 0..self.n_vars() {
            let f = upd
                .iter()
                .find(|(j, _)| *j == i)
                .map_or_else(|| Affine::var(i), |(_, a)| a.clone());
            let lo = match p.minimize(&f, &self.ints) {
                Opt::Min(v, _) => v,
                Opt::Unbounded => f64::NEG_INFINITY,
                Opt::Empty => return Some(vec![[1.0, 0.0]; self.n_vars()]),
                Opt::Unknown(_) => return None,
            };
            let hi = match p.maximize(&f, &self.ints) {
                Opt::Min(v, _) => v,
                Opt::Unbounded => f64::INFINITY,
                Opt::Empty => return Some(vec![[1.0, 0.0]; self.n_vars()]),
                Opt::Unknown(_) => return None,
            };
            let [blo, bhi] = self.bounds[i];
            out.push([lo.max(blo), hi.min(bhi)]);
        }
        Some(out)
    }

    /// Thresholds of widening per variable: the bounds, initial values and
    /// the constants of single-variable literals (and their neighbours for
    /// integers).
    fn thresholds(&self) -> Vec<Vec<f64>> {
        let mut t: Vec<Vec<f64>> = (0..self.n_vars())
            .map(|i| {
                let v = &self.aut.discrete.vars[i];
                vec![v.lo, v.hi, v.init[0], v.init[1]]
            })
            .collect();
        for c in self.aut.discrete.atoms.values() {
            if let [(i, k)] = c.expr.terms.as_slice() {
                let b = -c.expr.constant / k;
                t[*i].push(b);
                if self.ints[*i] {
                    t[*i].extend([b.floor(), b.ceil(), b.floor() - 1.0, b.ceil() + 1.0]);
                }
            }
        }
        for v in &mut t {
            v.retain(|x| !x.is_nan());
            v.sort_by(f64::total_cmp);
            v.dedup();
        }
        t
    }

    /// Interval inference of the values on entry into each mode.
    fn infer_regions(&self) -> Vec<Option<Vec<[f64; 2]>>> {
        let aut = self.aut;
        let nodes = aut.graph.node_count();
        let init: Vec<Option<Vec<[f64; 2]>>> = aut
            .graph
            .node_indices()
            .map(|n| aut.graph[n].initial.then(|| self.initial_box()))
            .collect();
        let thresholds = self.thresholds();
        let join = |a: &Option<Vec<[f64; 2]>>, b: &[[f64; 2]]| -> Vec<[f64; 2]> {
            match a {
                None => b.to_vec(),
                Some(a) => a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| [x[0].min(y[0]), x[1].max(y[1])])
                    .collect(),
            }
        };
        let empty = |b: &[[f64; 2]]| b.iter().any(|r| r[0] > r[1]);
        let step = |region: &[Option<Vec<[f64; 2]>>]| -> Vec<Option<Vec<[f64; 2]>>> {
            let mut next = init.clone();
            for e in aut.graph.edge_indices() {
                let (s, t) = aut.graph.edge_endpoints(e).expect("graph edge");
                let Some(rs) = &region[s.index()] else {
                    continue;
                };
                let Some(lits) = self.modes[s.index()].takes.get(&(e.index() as u32)) else {
                    continue;
                };
                for l in lits {
                    for p in self.polys(rs, l) {
                        let img = self
                            .image(e.index() as u32, &p)
                            .unwrap_or_else(|| self.bounds.clone());
                        if !empty(&img) {
                            next[t.index()] = Some(join(&next[t.index()], &img));
                        }
                    }
                }
            }
            next
        };
        let mut region = init.clone();
        let mut grew = vec![0usize; nodes];
        for _ in 0..10_000 {
            let next = step(&region);
            let mut changed = false;
            for t in 0..nodes {
                let Some(nb) = &next[t] else { continue };
                let widened = match &region[t] {
                    None => nb.clone(),
                    Some(old) => {
                        let joined = join(&region[t], nb);
                        if &joined == old {
                            continue;
                        }
                        grew[t] += 1;
                        if grew[t] <= 2 {
                            joined
                        } else {
                            joined
                                .iter()
                                .zip(old)
                                .enumerate()
                                .map(|(i, (j, o))| {
                                    let th = &thresholds[i];
                                    let lo = if j[0] < o[0] {
                                        th.iter()
                                            .rev()
                                            .find(|&&x| x <= j[0])
                                            .copied()
                                            .unwrap_or(f64::NEG_INFINITY)
                                    } else {
                                        j[0]
                                    };
                                    let hi = if j[1] > o[1] {
                                        th.iter()
                                            .find(|&&x| x >= j[1])
                                            .copied()
                                            .unwrap_or(f64::INFINITY)
                                    } else {
                                        j[1]
                                    };
                                    [lo.max(self.bounds[i][0]), hi.min(self.bounds[i][1])]
                                })
                                .collect()
                        }
                    }
                };
                region[t] = Some(widened);
                changed = true;
            }
            if !changed {
                break;
            }
        }
        // Narrowing: a few descending steps from the post-fixpoint.
        for _ in 0..3 {
            let next = step(&region);
            let narrowed: Vec<Option<Vec<[f64; 2]>>> = next
                .iter()
                .zip(&region)
                .map(|(n, r)| match (n, r) {
                    (Some(n), Some(r)) => Some(
                        n.iter()
                            .zip(r)
                            .map(|(a, b)| [a[0].max(b[0]), a[1].min(b[1])])
                            .collect(),
                    ),
                    _ => None,
                })
                .collect();
            if narrowed == region {
                break;
            }
            region = narrowed;
        }
        region
    }

    /// Where edge `e` can be taken: the polyhedra of its literal sets within
    /// its source's region.
    pub(crate) fn edge_polys(&self, e: u32) -> Vec<Poly> {
        let (s, _) = self
            .aut
            .graph
            .edge_endpoints(petgraph::graph::EdgeIndex::new(e as usize))
            .expect("edge ids are graph edge indices");
        let Some(r) = &self.region[s.index()] else {
            return Vec::new();
        };
        self.modes[s.index()]
            .takes
            .get(&e)
            .map(|ls| ls.iter().flat_map(|l| self.polys(r, l)).collect())
            .unwrap_or_default()
    }

    /// The values of the variables by name, for witnesses.
    pub(crate) fn named(&self, v: &[f64]) -> BTreeMap<String, f64> {
        v.iter()
            .enumerate()
            .map(|(i, x)| (self.var_name(i).to_string(), *x))
            .collect()
    }
}
