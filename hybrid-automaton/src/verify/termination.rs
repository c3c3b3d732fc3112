//! Termination of the discrete skeleton ([`super::skeleton`]): the bounds of
//! the declared variables, the declared variants, livelocks per strongly
//! connected set of modes, dwell per mode, and the statement of how every
//! run ends.
//!
//! Each obligation is decided by LP on the polyhedra where an edge can be
//! taken (within the values its source mode can be entered with). A failed
//! obligation is confirmed on the explicit abstract state graph: a fail
//! carries a reachable witness (the path to it, or a lasso for a cycle);
//! when the exploration covered every abstract state and found none, the
//! obligation holds by exhaustion; otherwise it is unverified.

use super::integer;
use super::lp::LpResult;
use super::skeleton::{AbsState, Explored, Lits, Move, Opt, Skeleton};
use super::{Check, CheckKind, TerminationReport, Verdict, VerifyConfig, Witness};
use crate::automaton::{
    Affine, Cmp, Dwell, HybridAutomaton, LinearConstraint, Mode, VariantMeasure,
};
use crate::certificate::{Rational, rational_of_f64};
use crate::solver::{ConvexProblem, SolveStatus};
use petgraph::algo::tarjan_scc;
use petgraph::graph::{DiGraph, EdgeIndex, NodeIndex};
use petgraph::visit::EdgeRef;
use std::cell::OnceCell;
use std::collections::{BTreeMap, BTreeSet};

// ---------------------------------------------------------------------
// Exact questions. Every decision below is a conjunction of linear
// literals decided by `integer::decide` (branch and bound on the exact
// `lp::decide`): "no point" rests on checked multipliers, "a point" on a
// checked rational point, anything else is undecided. The questions are
// over the declared variables `v` (indices `0..n`), their values after an
// edge's update `w` (`n..2n`) and, where a measure's value is bounded, one
// more real `z = m(v)` (index `2n`), so that every row keeps the model's
// doubles as they are: no coefficient is composed in floating point.
// ---------------------------------------------------------------------

/// One literal of an exact question.
type Lit = (LinearConstraint, bool);

/// What an exact question found.
#[derive(Debug, Clone, PartialEq)]
enum Found {
    /// A point, certified: the doubles nearest to the checked rational one.
    Point(Vec<f64>),
    /// No point, certified.
    Nothing,
    /// Not decided, with the reason.
    Undecided(String),
}

/// The row `x_i (cmp) b` over `dim` reals.
fn unit_row(dim: usize, i: usize, cmp: Cmp, b: f64) -> LinearConstraint {
    let mut a = vec![0.0; dim];
    a[i] = 1.0;
    LinearConstraint { a, cmp, b }
}

/// `a·x = b` exactly, as two closed rows: the equalities the analysis
/// writes itself (an update, a measure, a flow, a pinned counter) are not
/// the model's `==` and get no band.
fn exact_eq(a: Vec<f64>, b: f64) -> [Lit; 2] {
    super::lp::exactly_equal(a, b).map(|c| (c, true))
}

/// The row `f(v) (cmp) 0` (`f` over the first variables) as
/// `terms·v (cmp) -constant`: negating a double is exact.
fn affine_row(dim: usize, f: &Affine, cmp: Cmp) -> LinearConstraint {
    let mut a = vec![0.0; dim];
    for &(i, c) in &f.terms {
        a[i] = c;
    }
    LinearConstraint {
        a,
        cmp,
        b: -f.constant,
    }
}

/// The rows of the box `b` on the first variables (finite sides only).
fn box_rows(dim: usize, b: &[[f64; 2]]) -> Vec<Lit> {
    let mut out = Vec::new();
    for (i, r) in b.iter().enumerate() {
        if r[0].is_finite() {
            out.push((unit_row(dim, i, Cmp::Ge, r[0]), true));
        }
        if r[1].is_finite() {
            out.push((unit_row(dim, i, Cmp::Le, r[1]), true));
        }
    }
    out
}

/// The rows of a literal set over the declared variables.
/// A strict literal whose left-hand side is an integer at every point (integer
/// coefficients on integer variables, an integer constant) is tightened
/// by 1 (`e < 0` to `e <= -1`), which removes no integral point and lets
/// the relaxation decide it.
fn lits_rows<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, dim: usize, lits: &Lits) -> Vec<Lit> {
    lits.iter()
        .map(|&(a, value)| {
            let c = &sk.aut.discrete.atoms[&a];
            let e = &c.expr;
            let integral = e
                .terms
                .iter()
                .all(|&(i, k)| sk.ints[i] && k.fract() == 0.0 && k.abs() < 2f64.powi(52))
                && e.constant.fract() == 0.0
                && e.constant.abs() < 2f64.powi(52);
            // The literal as `e (cmp) 0` holding.
            let cmp = match (c.cmp, value) {
                (Cmp::Le, true) | (Cmp::Gt, false) => Cmp::Le,
                (Cmp::Lt, true) | (Cmp::Ge, false) => Cmp::Lt,
                (Cmp::Ge, true) | (Cmp::Lt, false) => Cmp::Ge,
                (Cmp::Gt, true) | (Cmp::Le, false) => Cmp::Gt,
                (Cmp::Eq, v) => return (affine_row(dim, e, Cmp::Eq), v),
            };
            match (integral, cmp) {
                // e < 0 as e + 1 <= 0; e > 0 as e - 1 >= 0 (exact: integers
                // below 2^52 and 1 add exactly).
                (true, Cmp::Lt) => (
                    affine_row(dim, &e.plus(1.0, &Affine::constant(1.0)), Cmp::Le),
                    true,
                ),
                (true, Cmp::Gt) => (
                    affine_row(dim, &e.plus(1.0, &Affine::constant(-1.0)), Cmp::Ge),
                    true,
                ),
                _ => (affine_row(dim, e, cmp), true),
            }
        })
        .collect()
}

/// `w = update_e(v)`, one equality per variable: `w_i - Σ a_ij v_j = c_i`.
fn update_rows<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, e: u32, dim: usize) -> Vec<Lit> {
    let n = sk.n_vars();
    let upd = &sk.aut.discrete.updates[e as usize];
    (0..n)
        .flat_map(|i| {
            let mut a = vec![0.0; dim];
            let b = match upd.iter().find(|(j, _)| *j == i) {
                Some((_, f)) => {
                    for &(j, c) in &f.terms {
                        a[j] = -c;
                    }
                    f.constant
                }
                None => {
                    a[i] = -1.0;
                    0.0
                }
            };
            a[n + i] += 1.0;
            exact_eq(a, b)
        })
        .collect()
}

/// `z = m(v)` (`z` at index `2n`): `z - Σ m_i v_i = m_0`.
fn measure_row(n: usize, m: &Affine) -> [Lit; 2] {
    let dim = 2 * n + 1;
    let mut a = vec![0.0; dim];
    for &(i, c) in &m.terms {
        a[i] = -c;
    }
    a[2 * n] = 1.0;
    exact_eq(a, m.constant)
}

/// `m(w) - m(v) (cmp) b`, the change of `m` along a jump.
fn change_row(n: usize, dim: usize, m: &Affine, cmp: Cmp, b: f64) -> Lit {
    let mut a = vec![0.0; dim];
    for &(i, c) in &m.terms {
        a[i] = -c;
        a[n + i] = c;
    }
    (LinearConstraint { a, cmp, b }, true)
}

/// Decides `rows` over `dim` reals, the declared integer variables (not
/// their images) integral. The rows are split into blocks that share no
/// variable, each decided alone: the conjunction has a point exactly when
/// every block has one (the points combine), and none when one block has
/// none. Reason: branch and bound on a counter that a block does not
/// mention only multiplies its branches. `branch`: whether a relaxation
/// point that is not integral is followed by branch and bound (else the
/// block is undecided).
fn ask<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, dim: usize, rows: &[Lit], branch: bool) -> Found {
    let n = sk.n_vars();
    let name = |i: usize| match i {
        i if i < n => sk.var_name(i).to_string(),
        i if i < 2 * n => format!("{}'", sk.var_name(i - n)),
        _ => "measure".to_string(),
    };
    // Union-find over the variables, joined by every row.
    let mut parent: Vec<usize> = (0..dim).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for (c, _) in rows {
        let mut first = None;
        for (j, &a) in c.a.iter().enumerate() {
            if a != 0.0 {
                match first {
                    None => first = Some(j),
                    Some(f) => {
                        let (x, y) = (root(&mut parent, f), root(&mut parent, j));
                        parent[x] = y;
                    }
                }
            }
        }
    }
    // Blocks by root; a row without a variable goes to a block of its own.
    let mut blocks: BTreeMap<Option<usize>, Vec<&Lit>> = BTreeMap::new();
    for r in rows {
        let key =
            r.0.a
                .iter()
                .position(|&a| a != 0.0)
                .map(|j| root(&mut parent, j));
        blocks.entry(key).or_default().push(r);
    }
    let mut point = vec![0.0; dim];
    let mut undecided = None;
    for (key, block) in blocks {
        let vars: Vec<usize> = match key {
            Some(k) => (0..dim).filter(|&j| root(&mut parent, j) == k).collect(),
            None => Vec::new(),
        };
        let sub = vars.len().max(1);
        let local: Vec<Lit> = block
            .iter()
            .map(|(c, v)| {
                let mut a: Vec<f64> = vars.iter().map(|&j| c.a[j]).collect();
                a.resize(sub, 0.0);
                (
                    LinearConstraint {
                        a,
                        cmp: c.cmp,
                        b: c.b,
                    },
                    *v,
                )
            })
            .collect();
        // Only `v` is declared integral: an image `w` is what the update
        // computes, integral or not.
        let ints: Vec<usize> = vars
            .iter()
            .enumerate()
            .filter(|&(_, &j)| j < n && sk.ints[j])
            .map(|(k, _)| k)
            .collect();
        let mut names: Vec<String> = vars.iter().map(|&j| name(j)).collect();
        if names.is_empty() {
            names.push("unused".into());
        }
        let refs: Vec<(&LinearConstraint, bool)> = local.iter().map(|(c, v)| (c, *v)).collect();
        // The same block is asked again and again (a region's box rows on
        // a variable no other row touches, the same jump from two checks):
        // its answer is a function of its rows, kept by their bits.
        let key: AskKey = (
            local
                .iter()
                .map(|(c, v)| {
                    (
                        c.a.iter().map(|a| a.to_bits()).collect(),
                        c.cmp as u8,
                        c.b.to_bits(),
                        *v,
                    )
                })
                .collect(),
            ints.clone(),
            branch,
        );
        let cached = sk.asked.borrow().get(&key).cloned();
        let r = match cached {
            Some(r) => r,
            None => {
                let r = decide_block(sk, sub, &refs, &ints, &names, branch);
                sk.asked.borrow_mut().insert(key, r.clone());
                r
            }
        };
        match r {
            LpResult::Infeasible => return Found::Nothing,
            LpResult::Undecided(why) => undecided = Some(why),
            LpResult::Feasible(x) => {
                for (k, &j) in vars.iter().enumerate() {
                    point[j] = x[k];
                }
            }
        }
    }
    undecided.map_or(Found::Point(point), Found::Undecided)
}

/// A block of [`ask`]'s rows, by its rows' bits, its integer coordinates
/// and whether it branches.
pub(crate) type AskKey = (Vec<(Vec<u64>, u8, u64, bool)>, Vec<usize>, bool);

/// One block of [`ask`]: the exact relaxation, then (with `branch`) the
/// counters pinned and branch and bound.
fn decide_block<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    sub: usize,
    refs: &[(&LinearConstraint, bool)],
    ints: &[usize],
    names: &[String],
    branch: bool,
) -> LpResult {
    {
        // The relaxation first: no real point is no integral one, and a
        // rational point integral on the counters is one.
        let relaxed = super::lp::with_names(names, || {
            super::lp::decide_exact(sub, refs, sk.lp_tolerance)
        });
        let integral = |x: &[Rational]| ints.iter().all(|&k| x[k].is_integer());
        match relaxed.result {
            LpResult::Feasible(_)
                if !ints.is_empty() && !relaxed.point.as_deref().is_some_and(integral) =>
            {
                if !branch {
                    return LpResult::Undecided(
                        "the relaxation's point is not integral".to_string(),
                    );
                }
                // The relaxation's point with the counters pinned at its
                // floor, nearest integer or ceiling (one LP each), before
                // branch and bound.
                let x = relaxed.point.clone().unwrap_or_default();
                let mut pinned = None;
                for round in [Rational::round, Rational::floor, Rational::ceil] {
                    let pins: Vec<LinearConstraint> = ints
                        .iter()
                        .filter_map(|&k| {
                            let v = crate::certificate::f64_of_rational(&round(x.get(k)?));
                            let mut a = vec![0.0; sub];
                            a[k] = 1.0;
                            Some(super::lp::exactly_equal(a, v))
                        })
                        .flatten()
                        .collect();
                    let mut all = refs.to_vec();
                    all.extend(pins.iter().map(|c| (c, true)));
                    let r = super::lp::with_names(names, || {
                        super::lp::decide(sub, &all, sk.lp_tolerance)
                    });
                    if let LpResult::Feasible(p) = r {
                        pinned = Some(LpResult::Feasible(p));
                        break;
                    }
                }
                match pinned {
                    Some(r) => r,
                    None => super::lp::with_names(names, || {
                        integer::decide(sub, refs, ints, sk.lp_tolerance)
                    }),
                }
            }
            other => other,
        }
    }
}

/// Whether a point of the region of `node` satisfies `lits` and `extra`:
/// the first point found over the literal sets, else undecided if one
/// was, else nothing. `edge`: the update linking `w` to `v`.
fn exists<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    node: usize,
    sets: &[Lits],
    edge: Option<u32>,
    dim: usize,
    extra: &[Lit],
    branch: bool,
) -> Found {
    let Some(r) = &sk.region[node] else {
        return Found::Nothing;
    };
    let mut undecided = None;
    for lits in sets {
        let mut rows = box_rows(dim, r);
        rows.extend(lits_rows(sk, dim, lits));
        if let Some(e) = edge {
            rows.extend(update_rows(sk, e, dim));
        }
        rows.extend(extra.iter().cloned());
        match ask(sk, dim, &rows, branch) {
            Found::Point(x) => return Found::Point(x),
            Found::Nothing => {}
            Found::Undecided(why) => undecided = Some(why),
        }
    }
    undecided.map_or(Found::Nothing, Found::Undecided)
}

/// A point where edge `e` is taken (within its source's region) and the
/// rows `extra` over `(v, w[, z])` hold.
fn on_edge<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, e: u32, dim: usize, extra: &[Lit]) -> Found {
    on_edge_by(sk, e, dim, extra, true)
}

/// [`on_edge`], with or without branch and bound (see [`ask`]).
fn on_edge_by<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    e: u32,
    dim: usize,
    extra: &[Lit],
    branch: bool,
) -> Found {
    let node = source_node(sk.aut, e);
    let Some(sets) = sk.modes[node].takes.get(&e) else {
        return Found::Nothing;
    };
    exists(sk, node, sets, Some(e), dim, extra, branch)
}

/// Whether edge `e` can be taken where its source can be: `false` only
/// when the exact decision finds no point.
fn takeable<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, e: u32) -> bool {
    let n = sk.n_vars();
    on_edge(sk, e, 2 * n, &[]) != Found::Nothing
}

/// The values of `v` after edge `e`'s update, exactly.
fn exact_after<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, e: u32, v: &[f64]) -> Option<Vec<Rational>> {
    let x: Vec<Rational> = v
        .iter()
        .map(|&t| rational_of_f64(t))
        .collect::<Option<_>>()?;
    let mut out = x.clone();
    for (i, f) in &sk.aut.discrete.updates[e as usize] {
        out[*i] = exact_affine(f, &x)?;
    }
    Some(out)
}

/// `f(x)` in rationals.
fn exact_affine(f: &Affine, x: &[Rational]) -> Option<Rational> {
    let mut s = rational_of_f64(f.constant)?;
    for &(i, c) in &f.terms {
        s += rational_of_f64(c)? * &x[i];
    }
    Some(s)
}

/// Whether the literals of a set that takes edge `e` hold at `v` exactly
/// (`v` taken as the rationals its doubles are).
fn lits_hold_exactly<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, lits: &Lits, v: &[f64]) -> bool {
    let Some(x) = v
        .iter()
        .map(|&t| rational_of_f64(t))
        .collect::<Option<Vec<_>>>()
    else {
        return false;
    };
    let n = v.len();
    lits_rows(sk, n, lits)
        .iter()
        .all(|(c, want)| super::lp::literal_holds_exactly(c, *want, &x))
}

/// Whether edge `e` is taken at `v` by one of its literal sets, exactly.
fn taken_exactly<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, e: u32, v: &[f64]) -> bool {
    let node = source_node(sk.aut, e);
    sk.modes[node]
        .takes
        .get(&e)
        .is_some_and(|sets| sets.iter().any(|l| lits_hold_exactly(sk, l, v)))
}

/// `v` rounded down to six significant digits (see [`round_up`]).
fn round_down(v: f64) -> f64 {
    -round_up(-v)
}

/// Makes the regions of the skeleton (the values of the variables on entry
/// into each mode, inferred in floating point and clamped to the declared
/// bounds) an inductive invariant that the exact decision proves: the
/// initial box lies in each initial region, and every edge's update of
/// the points of its source region where it is taken lies in the target's.
/// A side that is not proved is widened (rounded outward, then to the
/// declared bound, then dropped), and a mode that an edge can enter gets a
/// region. So a bound clamps a region only where the update provably keeps
/// to it. Returns the number of sides widened.
fn prove_regions<Q: Mode, X>(sk: &mut Skeleton<'_, Q, X>) -> usize {
    let n = sk.n_vars();
    let dim = 2 * n;
    let aut = sk.aut;
    let init = sk.initial_box();
    for node in aut.graph.node_indices() {
        if !aut.graph[node].initial {
            continue;
        }
        let r = sk.region[node.index()].get_or_insert_with(|| init.clone());
        for (s, b) in r.iter_mut().zip(&init) {
            s[0] = s[0].min(b[0]);
            s[1] = s[1].max(b[1]);
        }
    }
    let mut stage: BTreeMap<(usize, usize, bool), u8> = BTreeMap::new();
    let mut widened = 0;
    // Each round widens at least one side or enters a mode; a side is
    // widened at most three times, so this ends.
    loop {
        let mut grow: BTreeSet<(usize, usize, bool)> = BTreeSet::new();
        let mut enter: BTreeSet<usize> = BTreeSet::new();
        for e in 0..aut.graph.edge_count() as u32 {
            let s = source_node(aut, e);
            if sk.region[s].is_none() {
                continue;
            }
            let (_, tq) = aut.edge_ends(e);
            let t = aut.node_of[&tq].index();
            let Some(rt) = sk.region[t].clone() else {
                if on_edge_by(sk, e, dim, &[], false) != Found::Nothing {
                    enter.insert(t);
                }
                continue;
            };
            for (i, side) in rt.iter().enumerate() {
                for (upper, b) in [(false, side[0]), (true, side[1])] {
                    if !b.is_finite() || grow.contains(&(t, i, upper)) {
                        continue;
                    }
                    let cmp = if upper { Cmp::Gt } else { Cmp::Lt };
                    let beyond = (unit_row(dim, n + i, cmp, b), true);
                    // Without branch and bound: a region not proved by the
                    // relaxation is widened, which costs precision only.
                    if on_edge_by(sk, e, dim, &[beyond], false) != Found::Nothing {
                        grow.insert((t, i, upper));
                    }
                }
            }
        }
        if grow.is_empty() && enter.is_empty() {
            return widened;
        }
        for t in enter {
            sk.region[t] = Some(sk.bounds.clone());
        }
        for (t, i, upper) in grow {
            widened += 1;
            let k = stage.entry((t, i, upper)).or_insert(0);
            let [lo, hi] = sk.bounds[i];
            let r = sk.region[t].as_mut().expect("a grown region exists");
            let side = &mut r[i][usize::from(upper)];
            let cur = *side;
            let int = sk.ints[i];
            *side = if upper {
                match *k {
                    0 if cur < hi && int => hi.min(cur.ceil() + 1.0),
                    0 if cur < hi => hi.min(round_up(cur + cur.abs().max(1.0) * 1e-6)),
                    1 if cur < hi => hi,
                    _ => f64::INFINITY,
                }
            } else {
                match *k {
                    0 if cur > lo && int => lo.max(cur.floor() - 1.0),
                    0 if cur > lo => lo.max(round_down(cur - cur.abs().max(1.0) * 1e-6)),
                    1 if cur > lo => lo,
                    _ => f64::NEG_INFINITY,
                }
            };
            *k += 1;
        }
    }
}

/// Whether `m(update_e(v)) - m(v) > bound`, exactly.
fn change_exceeds<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    e: u32,
    m: &Affine,
    v: &[f64],
    bound: f64,
) -> bool {
    let Some(x) = v
        .iter()
        .map(|&t| rational_of_f64(t))
        .collect::<Option<Vec<_>>>()
    else {
        return false;
    };
    let (Some(w), Some(b)) = (exact_after(sk, e, v), rational_of_f64(bound)) else {
        return false;
    };
    match (exact_affine(m, &w), exact_affine(m, &x)) {
        (Some(after), Some(before)) => after - before > b,
        _ => false,
    }
}

/// A lower bound of `m` wherever an edge of `edges` is taken, proved
/// exactly: `proposal` (the float minimum) rounded down, lowered to a
/// point the exact decision finds below it (three tries).
/// `Ok(INFINITY)` when no edge can be taken at all.
fn lower_bound<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    m: &Affine,
    edges: &[u32],
    proposal: f64,
) -> Result<f64, String> {
    let n = sk.n_vars();
    let dim = 2 * n + 1;
    if !proposal.is_finite() {
        return if edges.iter().any(|&e| takeable(sk, e)) {
            Err("the float LP found no state where an edge is taken, the exact decision did".into())
        } else {
            Ok(f64::INFINITY)
        };
    }
    let mut l = round_down(proposal);
    'tries: for _ in 0..3 {
        for &e in edges {
            let below = (unit_row(dim, 2 * n, Cmp::Lt, l), true);
            let [m0, m1] = measure_row(n, m);
            match on_edge(sk, e, dim, &[m0, m1, below]) {
                Found::Nothing => {}
                Found::Point(x) => {
                    l = round_down(x[2 * n].min(l) - l.abs().max(1.0) * 1e-6);
                    continue 'tries;
                }
                Found::Undecided(r) => return Err(r),
            }
        }
        return Ok(l);
    }
    Err(format!(
        "no lower bound of the measure was proved (last tried: {l})"
    ))
}

/// Whether a point of the box `r` (the region of `node`) satisfies
/// `lits`: `false` only when the exact decision finds none.
fn region_meets<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    node: usize,
    r: &[[f64; 2]],
    lits: &Lits,
) -> bool {
    debug_assert_eq!(sk.region[node].as_deref(), Some(r));
    let n = sk.n_vars();
    exists(sk, node, std::slice::from_ref(lits), None, n, &[], true) != Found::Nothing
}

/// What [`analyse`] returns: the checks and the statement.
pub(crate) struct Analysis {
    pub(crate) checks: Vec<Check>,
    pub(crate) report: TerminationReport,
}

fn check(kind: CheckKind, subject: String, verdict: Verdict, summary: String) -> Check {
    Check {
        kind,
        subject,
        verdict,
        summary,
        witnesses: Vec::new(),
        rests_on: Vec::new(),
    }
}

fn list_or(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

struct Ctx<'s, 'a, Q, X> {
    sk: &'s Skeleton<'a, Q, X>,
    bounded: Vec<bool>,
    explored: OnceCell<Explored>,
}

impl<Q: Mode, X> Ctx<'_, '_, Q, X> {
    fn ex(&self) -> &Explored {
        self.explored.get_or_init(|| self.sk.explore(&self.bounded))
    }

    fn path(&self, i: usize) -> Vec<String> {
        let ex = self.ex();
        let mut p = self.sk.moves_text(ex, &self.sk.path_to(ex, i));
        p.push(self.mode_of(&ex.states[i]).to_string());
        p
    }

    fn mode_of(&self, s: &AbsState) -> Q {
        self.sk.aut.graph[NodeIndex::new(s.node)].q
    }

    /// The explored states at `node` where edge `e` is taken.
    fn taken_at(&self, e: u32, node: usize) -> impl Iterator<Item = usize> + '_ {
        let ex = self.ex();
        let lits = self.sk.modes[node].takes.get(&e);
        (0..ex.states.len()).filter(move |&i| {
            ex.states[i].node == node
                && lits
                    .is_some_and(|ls| ls.iter().any(|l| self.sk.lits_hold(l, &ex.states[i].vals)))
                && ex.succ[i].iter().any(|&(_, m)| m == Move::Edge(e))
        })
    }

    fn exhausted(&self) -> String {
        format!(
            "by exhaustive exploration of the {} abstract states",
            self.ex().states.len()
        )
    }

    fn truncated(&self) -> String {
        format!(
            "not confirmed within {} explored abstract states",
            self.ex().states.len()
        )
    }
}

fn source_node<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, e: u32) -> usize {
    aut.graph
        .edge_endpoints(EdgeIndex::new(e as usize))
        .expect("edge ids are graph edge indices")
        .0
        .index()
}

/// Runs every termination check.
pub(crate) fn analyse<Q: Mode, X>(
    aut: &HybridAutomaton<Q, X>,
    relations: Vec<usize>,
    config: &VerifyConfig,
) -> Analysis {
    let mut sk = Skeleton::new(
        aut,
        relations,
        config.max_atoms,
        config.max_states,
        config.lp_tolerance,
    );
    prove_regions(&mut sk);
    let sk = sk;
    let dwell_proofs: Vec<Option<Check>> = aut
        .graph
        .node_indices()
        .map(|n| dwell_measure(&sk, n).or_else(|| dwell_by_flow(&sk, n)))
        .collect();
    let mut bounded = sk.budgeted();
    for (n, p) in dwell_proofs.iter().enumerate() {
        if p.as_ref().is_some_and(|c| c.verdict.is_proved()) {
            bounded[n] = true;
        }
    }
    let ctx = Ctx {
        sk: &sk,
        bounded,
        explored: OnceCell::new(),
    };
    let mut checks = Vec::new();
    for i in 0..sk.n_vars() {
        checks.push(bounds(&ctx, i));
    }
    let mut proved_variants = Vec::new();
    for (v, rec) in aut.variants.iter().enumerate() {
        let c = variant(&ctx, v);
        if c.verdict.is_proved() && matches!(rec.measure, VariantMeasure::Affine { .. }) {
            proved_variants.push(v);
        }
        checks.push(c);
    }
    checks.extend(livelocks_in(&ctx, &proved_variants));
    let mut dwell_proofs = dwell_proofs;
    for n in aut.graph.node_indices() {
        if aut.is_terminal(aut.graph[n].q) {
            continue;
        }
        checks.push(dwell(&ctx, n, dwell_proofs[n.index()].take()));
    }
    let report = statement(&sk, &checks);
    Analysis { checks, report }
}

/// The declared bounds of variable `i` hold after every jump.
fn bounds<Q: Mode, X>(ctx: &Ctx<'_, '_, Q, X>, i: usize) -> Check {
    let sk = ctx.sk;
    let aut = sk.aut;
    let [lo, hi] = sk.bounds[i];
    let name = sk.var_name(i).to_string();
    let subject = format!("variable `{name}`");
    let n = sk.n_vars();
    let dim = 2 * n;
    let mut violation: Option<(u32, Vec<f64>, f64)> = None;
    let mut undecided = None;
    'edges: for e in 0..aut.graph.edge_count() as u32 {
        if !aut.discrete.updates[e as usize]
            .iter()
            .any(|(j, _)| *j == i)
        {
            continue;
        }
        // A state where the edge is taken and its update leaves the bound.
        for (cmp, b) in [(Cmp::Lt, lo), (Cmp::Gt, hi)] {
            if !b.is_finite() {
                continue;
            }
            match on_edge(sk, e, dim, &[(unit_row(dim, n + i, cmp, b), true)]) {
                Found::Point(x) => {
                    violation = Some((e, x[..n].to_vec(), x[n + i]));
                    break 'edges;
                }
                Found::Undecided(r) => undecided = Some(r),
                Found::Nothing => {}
            }
        }
    }
    let inexact = sk.modes.iter().any(|m| !m.exact);
    let regions: Vec<String> = aut
        .graph
        .node_indices()
        .filter(|&n| !aut.is_terminal(aut.graph[n].q))
        .filter_map(|n| {
            sk.region[n.index()]
                .as_ref()
                .map(|r| format!("{} [{}, {}]", aut.graph[n].q, r[i][0], r[i][1]))
        })
        .collect();
    if violation.is_none() && undecided.is_none() && !inexact {
        return check(
            CheckKind::Bounds,
            subject,
            Verdict::Pass,
            format!(
                "every update keeps it in [{lo}, {hi}] (values on entry: {})",
                regions.join(", ")
            ),
        );
    }
    let ex = ctx.ex();
    // A reachable jump out of the bounds, re-checked exactly: the edge is
    // taken at the state and its update's exact value is outside.
    let reached = ex.out_of_bounds.iter().find(|(s, e2, after)| {
        let before = &ex.states[*s].vals;
        !(after[i] >= lo && after[i] <= hi)
            && taken_exactly(sk, *e2, before)
            && exact_after(sk, *e2, before).is_some_and(|w| {
                let x = &w[i];
                rational_of_f64(lo).is_some_and(|l| *x < l)
                    || rational_of_f64(hi).is_some_and(|h| *x > h)
            })
    });
    if let Some((s, e2, after)) = reached {
        let mut c = check(
            CheckKind::Bounds,
            subject,
            Verdict::Fail,
            format!(
                "edge `{}` takes it to {}, outside [{lo}, {hi}]",
                aut.edge_rec(*e2).label,
                after[i]
            ),
        );
        c.witnesses.push(Witness::Jump {
            edge: aut.edge_rec(*e2).label.clone(),
            before: sk.named(&ex.states[*s].vals),
            after: sk.named(after),
            path: ctx.path(*s),
        });
        return c;
    }
    if ex.complete {
        return check(
            CheckKind::Bounds,
            subject,
            Verdict::Pass,
            format!(
                "stays in [{lo}, {hi}] {} (no reachable jump leaves it)",
                ctx.exhausted()
            ),
        );
    }
    let Some((e, at, value)) = violation else {
        return match undecided {
            Some(r) => check(
                CheckKind::Bounds,
                subject,
                Verdict::Unverified,
                format!("the LP did not decide: {r}; {}", ctx.truncated()),
            ),
            None => check(
                CheckKind::Bounds,
                subject,
                Verdict::Unverified,
                "a mode has too many atoms to enumerate".into(),
            ),
        };
    };
    let label = aut.edge_rec(e).label.clone();
    let mut c = check(
        CheckKind::Bounds,
        subject,
        Verdict::Unverified,
        format!(
            "edge `{label}` may take it to {value}, outside [{lo}, {hi}]; {}",
            ctx.truncated()
        ),
    );
    let mut after = Vec::new();
    aut.discrete.apply(e, &at, &mut after);
    c.witnesses.push(Witness::Jump {
        edge: label,
        before: sk.named(&at),
        after: sk.named(&after),
        path: Vec::new(),
    });
    c
}

/// A declared variant: each of its edges decreases its measure by at least
/// its step wherever the edge can be taken, and the measure is bounded
/// below there.
fn variant<Q: Mode, X>(ctx: &Ctx<'_, '_, Q, X>, v: usize) -> Check {
    let sk = ctx.sk;
    let aut = sk.aut;
    let rec = &aut.variants[v];
    let subject = format!("variant `{}`", rec.name);
    let labels: Vec<String> = rec
        .edges
        .iter()
        .map(|&e| aut.edge_rec(e).label.clone())
        .collect();
    let (expr, text, step) = match &rec.measure {
        VariantMeasure::Opaque(_) => {
            return check(
                CheckKind::Variant,
                subject,
                Verdict::Unverified,
                "its measure is a function of the state: only the monitor checks it".into(),
            );
        }
        VariantMeasure::Affine { expr, text, step } => (expr, text, *step),
    };
    let n = sk.n_vars();
    let dim = 2 * n;
    let mut least = f64::INFINITY;
    let mut bad: Option<(u32, Vec<f64>, &'static str)> = None;
    let mut undecided = None;
    'edges: for &e in &rec.edges {
        // A state where the edge is taken and the measure's change exceeds
        // minus the step.
        match on_edge(sk, e, dim, &[change_row(n, dim, expr, Cmp::Gt, -step)]) {
            Found::Point(x) => {
                bad = Some((e, x[..n].to_vec(), "does not decrease it by"));
                break 'edges;
            }
            Found::Undecided(r) => undecided = Some(r),
            Found::Nothing => {}
        }
        // The float minimum only proposes a lower bound; it is proved below.
        for p in sk.edge_polys(e) {
            match p.minimize(expr, &sk.ints) {
                Opt::Min(m, _) => least = least.min(m),
                Opt::Unbounded => {
                    bad = Some((
                        e,
                        p.lo.clone(),
                        "can be taken where it is not bounded below, so it need not stop",
                    ));
                    break 'edges;
                }
                Opt::Unknown(r) => undecided = Some(r),
                Opt::Empty => {}
            }
        }
    }
    if bad.is_none() && undecided.is_none() {
        match lower_bound(sk, expr, &rec.edges, least) {
            Ok(l) => least = l,
            Err(r) => undecided = Some(r),
        }
    }
    let inexact = rec
        .edges
        .iter()
        .any(|&e| !sk.modes[source_node(aut, e)].exact);
    let Some((e, at, what)) = bad else {
        if let Some(r) = undecided {
            return check(
                CheckKind::Variant,
                subject,
                Verdict::Unverified,
                format!("the LP did not decide: {r}"),
            );
        }
        if inexact {
            return check(
                CheckKind::Variant,
                subject,
                Verdict::Unverified,
                "a source mode has too many atoms to enumerate".into(),
            );
        }
        let low = if least.is_finite() {
            format!("and is at least {least} wherever one is taken")
        } else {
            "(none of them can be taken)".to_string()
        };
        return check(
            CheckKind::Variant,
            subject,
            Verdict::Pass,
            format!(
                "`{text}` decreases by at least {step} on {} {low}",
                labels.join(", ")
            ),
        );
    };
    let label = aut.edge_rec(e).label.clone();
    let node = source_node(aut, e);
    let ex = ctx.ex();
    let mut after = Vec::new();
    let found = ctx.taken_at(e, node).find(|&i| {
        let v = &ex.states[i].vals;
        taken_exactly(sk, e, v) && change_exceeds(sk, e, expr, v, -step)
    });
    if what.starts_with("does")
        && let Some(i) = found
    {
        {
            let before = &ex.states[i].vals;
            aut.discrete.apply(e, before, &mut after);
            let mut c = check(
                CheckKind::Variant,
                subject,
                Verdict::Fail,
                format!(
                    "edge `{label}` {what} {step}: `{text}` goes from {} to {}",
                    expr.eval(before),
                    expr.eval(&after)
                ),
            );
            c.witnesses.push(Witness::Jump {
                edge: label,
                before: sk.named(before),
                after: sk.named(&after),
                path: ctx.path(i),
            });
            return c;
        }
    }
    if ex.complete {
        return check(
            CheckKind::Variant,
            subject,
            Verdict::Pass,
            format!(
                "`{text}` decreases by at least {step} on {} {} (the LP's candidate on `{label}` is not reachable)",
                labels.join(", "),
                ctx.exhausted()
            ),
        );
    }
    aut.discrete.apply(e, &at, &mut after);
    let mut c = check(
        CheckKind::Variant,
        subject,
        Verdict::Unverified,
        format!(
            "edge `{label}` {what} {step} at the LP's point; {}",
            ctx.truncated()
        ),
    );
    c.witnesses.push(Witness::Jump {
        edge: label,
        before: sk.named(&at),
        after: sk.named(&after),
        path: Vec::new(),
    });
    c
}

/// A set of modes and the edges between them still to be shown finite.
#[derive(Debug, Clone)]
struct Part {
    nodes: BTreeSet<usize>,
    edges: BTreeSet<u32>,
}

/// The strongly connected parts of `part` that contain a cycle.
fn cyclic_parts<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, part: &Part) -> Vec<Part> {
    let mut g: DiGraph<usize, u32> = DiGraph::new();
    let idx: BTreeMap<usize, NodeIndex> = part.nodes.iter().map(|&n| (n, g.add_node(n))).collect();
    for &e in &part.edges {
        let (s, t) = aut
            .graph
            .edge_endpoints(EdgeIndex::new(e as usize))
            .expect("graph edge");
        if let (Some(&a), Some(&b)) = (idx.get(&s.index()), idx.get(&t.index())) {
            g.add_edge(a, b, e);
        }
    }
    let mut out = Vec::new();
    for scc in tarjan_scc(&g) {
        let nodes: BTreeSet<usize> = scc.iter().map(|&n| g[n]).collect();
        let edges: BTreeSet<u32> = g
            .edge_references()
            .filter(|er| nodes.contains(&g[er.source()]) && nodes.contains(&g[er.target()]))
            .map(|er| *er.weight())
            .collect();
        if !edges.is_empty() {
            out.push(Part { nodes, edges });
        }
    }
    out.sort_by(|a, b| a.nodes.cmp(&b.nodes));
    out
}

/// `Some` when no edge of `edges` increases `m` where it can be taken
/// (no state where its change is `> 0`, decided exactly), with the edges
/// that decrease it by at least `step` (no state where the change is
/// `> -step`). `None` when an edge may increase it or a question was not
/// decided.
fn monotone<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    m: &Affine,
    edges: &BTreeSet<u32>,
    step: f64,
) -> Option<BTreeSet<u32>> {
    let n = sk.n_vars();
    let dim = 2 * n;
    let mut decreasing = BTreeSet::new();
    for &e in edges {
        if on_edge(sk, e, dim, &[change_row(n, dim, m, Cmp::Gt, 0.0)]) != Found::Nothing {
            return None;
        }
        if on_edge(sk, e, dim, &[change_row(n, dim, m, Cmp::Gt, -step)]) == Found::Nothing {
            decreasing.insert(e);
        }
    }
    Some(decreasing)
}

/// `m` is bounded below where the edges of `edges` can be taken: a bound
/// the float minimum proposes, proved exactly.
fn bounded_below<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, m: &Affine, edges: &BTreeSet<u32>) -> bool {
    let mut least = f64::INFINITY;
    for &e in edges {
        for p in sk.edge_polys(e) {
            match p.minimize(m, &sk.ints) {
                Opt::Min(v, _) => least = least.min(v),
                Opt::Empty => {}
                Opt::Unbounded | Opt::Unknown(_) => return false,
            }
        }
    }
    let edges: Vec<u32> = edges.iter().copied().collect();
    lower_bound(sk, m, &edges, least).is_ok()
}

fn livelocks_in<Q: Mode, X>(ctx: &Ctx<'_, '_, Q, X>, proved: &[usize]) -> Vec<Check> {
    let sk = ctx.sk;
    let aut = sk.aut;
    let label = |e: u32| aut.edge_rec(e).label.clone();
    let names = |nodes: &BTreeSet<usize>| -> Vec<String> {
        nodes
            .iter()
            .map(|&n| aut.graph[NodeIndex::new(n)].q.to_string())
            .collect()
    };
    let all = Part {
        nodes: aut
            .graph
            .node_indices()
            .filter(|&n| !aut.is_terminal(aut.graph[n].q))
            .map(|n| n.index())
            .collect(),
        edges: (0..aut.graph.edge_count() as u32).collect(),
    };
    let mut out = Vec::new();
    for scc in cyclic_parts(aut, &all) {
        let subject = format!("{{{}}}", names(&scc.nodes).join(", "));
        let scc_witness = Witness::Cycle {
            modes: names(&scc.nodes),
            edges: scc.edges.iter().map(|&e| label(e)).collect(),
        };
        let inexact = scc.nodes.iter().any(|&n| !sk.modes[n].exact);
        // Edges that cannot be taken where their source can be are dropped.
        let live: BTreeSet<u32> = scc
            .edges
            .iter()
            .copied()
            .filter(|&e| takeable(sk, e))
            .collect();
        let mut log: Vec<String> = Vec::new();
        let mut rests: Vec<String> = Vec::new();
        let mut used_budget = false;
        let mut stuck: Vec<Part> = Vec::new();
        let mut work = cyclic_parts(
            aut,
            &Part {
                nodes: scc.nodes.clone(),
                edges: live,
            },
        );
        while let Some(part) = work.pop() {
            let mut removed: Option<BTreeSet<u32>> = None;
            for b in &aut.budgets {
                let hit: BTreeSet<u32> = b
                    .edges
                    .iter()
                    .copied()
                    .filter(|e| part.edges.contains(e))
                    .collect();
                if !hit.is_empty() {
                    log.push(format!(
                        "budget `{}` on {}",
                        b.name,
                        hit.iter().map(|&e| label(e)).collect::<Vec<_>>().join(", ")
                    ));
                    used_budget = true;
                    removed = Some(hit);
                    break;
                }
            }
            if removed.is_none() {
                for &v in proved {
                    let rec = &aut.variants[v];
                    let VariantMeasure::Affine { expr, text, step } = &rec.measure else {
                        continue;
                    };
                    let hit: BTreeSet<u32> = rec
                        .edges
                        .iter()
                        .copied()
                        .filter(|e| part.edges.contains(e))
                        .collect();
                    if hit.is_empty() {
                        continue;
                    }
                    if monotone(sk, expr, &part.edges, *step).is_some() {
                        log.push(format!(
                            "`{text}` on {}",
                            hit.iter().map(|&e| label(e)).collect::<Vec<_>>().join(", ")
                        ));
                        removed = Some(hit);
                        break;
                    }
                }
            }
            if removed.is_none() {
                'auto: for i in 0..sk.n_vars() {
                    if !sk.ints[i] {
                        continue;
                    }
                    for sign in [1.0, -1.0] {
                        let m = Affine::var(i).scaled(sign);
                        if let Some(dec) = monotone(sk, &m, &part.edges, 1.0)
                            && !dec.is_empty()
                            && bounded_below(sk, &m, &dec)
                        {
                            let dir = if sign > 0.0 {
                                "decreasing"
                            } else {
                                "increasing"
                            };
                            log.push(format!(
                                "`{}` ({dir}, found by the verifier) on {}",
                                sk.var_name(i),
                                dec.iter().map(|&e| label(e)).collect::<Vec<_>>().join(", ")
                            ));
                            removed = Some(dec);
                            break 'auto;
                        }
                    }
                }
            }
            if removed.is_none() {
                for rec in &aut.variants {
                    let hit: BTreeSet<u32> = rec
                        .edges
                        .iter()
                        .copied()
                        .filter(|e| part.edges.contains(e))
                        .collect();
                    if !hit.is_empty() {
                        log.push(format!(
                            "variant `{}` (not proved) on {}",
                            rec.name,
                            hit.iter().map(|&e| label(e)).collect::<Vec<_>>().join(", ")
                        ));
                        rests.push(format!("variant `{}`", rec.name));
                        removed = Some(hit);
                        break;
                    }
                }
            }
            match removed {
                None => stuck.push(part),
                Some(r) => {
                    let rest = Part {
                        nodes: part.nodes.clone(),
                        edges: part.edges.difference(&r).copied().collect(),
                    };
                    work.extend(cyclic_parts(aut, &rest));
                }
            }
        }
        let mut c = if stuck.is_empty() {
            let (verdict, summary) = if !rests.is_empty() {
                (
                    Verdict::Unverified,
                    format!(
                        "every cycle is bounded only if {} hold: {}",
                        rests.join(", "),
                        log.join(", then ")
                    ),
                )
            } else if inexact {
                (
                    Verdict::Unverified,
                    "a mode has too many atoms to enumerate".to_string(),
                )
            } else if log.is_empty() {
                (
                    Verdict::Pass,
                    "no cycle can be taken where its modes can be".to_string(),
                )
            } else if used_budget {
                (
                    Verdict::ResolvedByBudget,
                    format!("every cycle is bounded: {}", log.join(", then ")),
                )
            } else {
                (
                    Verdict::ResolvedByVariant,
                    format!("every cycle is bounded: {}", log.join(", then ")),
                )
            };
            let mut c = check(CheckKind::Livelock, subject, verdict, summary);
            c.witnesses.push(scc_witness);
            c
        } else if aut.ending().cycles() {
            // A model meant to run forever or to a horizon cycles on purpose.
            let mut c = check(
                CheckKind::Livelock,
                subject,
                Verdict::Pass,
                format!(
                    "cycles intended: the model {} (not a livelock)",
                    aut.ending()
                ),
            );
            c.witnesses.push(scc_witness);
            c
        } else {
            let stuck_edges: BTreeSet<u32> =
                stuck.iter().flat_map(|p| p.edges.iter().copied()).collect();
            let keep =
                |_: &AbsState, mv: Move| matches!(mv, Move::Edge(e) if stuck_edges.contains(&e));
            let ex = ctx.ex();
            match sk.find_cycle(ex, &keep) {
                Some(mut cycle) => {
                    // Start the cycle at its first mode in declaration order.
                    if let Some(k) = (0..cycle.len()).min_by_key(|&k| ex.states[cycle[k].0].node) {
                        cycle.rotate_left(k);
                    }
                    let first = cycle[0].0;
                    let cycle_text = sk.moves_text(ex, &cycle);
                    let modes: Vec<String> = cycle
                        .iter()
                        .map(|&(i, _)| ctx.mode_of(&ex.states[i]).to_string())
                        .collect();
                    let edges: Vec<String> = cycle
                        .iter()
                        .filter_map(|&(_, m)| match m {
                            Move::Edge(e) => Some(label(e)),
                            Move::Stay => None,
                        })
                        .collect();
                    let mut c = check(
                        CheckKind::Livelock,
                        subject,
                        Verdict::Fail,
                        format!(
                            "possible livelock: the cycle {} -> {} passes no proved variant or budget",
                            modes.join(" -> "),
                            modes[0]
                        ),
                    );
                    c.witnesses.push(Witness::Cycle { modes, edges });
                    c.witnesses.push(Witness::Lasso {
                        prefix: ctx.path(first),
                        cycle: cycle_text,
                        at: sk.named(&ex.states[first].vals),
                    });
                    c
                }
                None if ex.complete && !inexact => {
                    let mut c = check(
                        CheckKind::Livelock,
                        subject,
                        Verdict::Pass,
                        format!(
                            "no reachable cycle {}{}",
                            ctx.exhausted(),
                            if log.is_empty() {
                                String::new()
                            } else {
                                format!(" (after {})", log.join(", then "))
                            }
                        ),
                    );
                    c.witnesses.push(scc_witness);
                    c
                }
                None => {
                    let p = &stuck[0];
                    let mut c = check(
                        CheckKind::Livelock,
                        subject,
                        Verdict::Unverified,
                        format!(
                            "possible livelock among {} (edges {}) passing no proved variant or budget; {}",
                            names(&p.nodes).join(", "),
                            p.edges
                                .iter()
                                .map(|&e| label(e))
                                .collect::<Vec<_>>()
                                .join(", "),
                            ctx.truncated()
                        ),
                    );
                    c.witnesses.push(Witness::Cycle {
                        modes: names(&p.nodes),
                        edges: p.edges.iter().map(|&e| label(e)).collect(),
                    });
                    c
                }
            }
        };
        if c.rests_on.is_empty() {
            c.rests_on = rests;
        }
        out.push(c);
    }
    out
}

/// The stay literal sets of node `n` that can hold where it can be.
fn live_stays<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, n: usize) -> Vec<usize> {
    let Some(r) = &sk.region[n] else {
        return Vec::new();
    };
    (0..sk.modes[n].stays.len())
        .filter(|&k| region_meets(sk, n, r, &sk.modes[n].stays[k]))
        .collect()
}

/// A declared dwell measure proved (or not) from the mode's affine flow;
/// `None` when no measure is declared. Each question is exact, over the
/// state `x` and its derivative (or next value) `y = A x + b`, so that no
/// product of the model's doubles is rounded: a state where the mode stays
/// and `c·y > -rate` (`c·y - c·x > -rate` for a map) refutes the rate, and
/// a lower bound of `c·x` there, proposed by the float LP, is proved.
fn dwell_measure<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, n: NodeIndex) -> Option<Check> {
    let aut = sk.aut;
    let Dwell::Measure { c, rate } = &aut.discrete.dwell[n.index()] else {
        return None;
    };
    let rate = *rate;
    let q = aut.graph[n].q;
    let subject = format!("mode `{q}`");
    let Some(flow) = &aut.discrete.flows[n.index()] else {
        return Some(check(
            CheckKind::Dwell,
            subject,
            Verdict::Unverified,
            "a dwell measure is declared but the flow is not known to be affine".into(),
        ));
    };
    let dim = flow.b.len();
    let unverified = |why: String| {
        Some(check(
            CheckKind::Dwell,
            subject.clone(),
            Verdict::Unverified,
            why,
        ))
    };
    if c.len() != dim {
        return unverified(format!(
            "the measure has {} coefficients for a flow over {dim} reals",
            c.len()
        ));
    }
    let pad = |lc: &LinearConstraint, to: usize| {
        let mut a = lc.a.clone();
        a.resize(to, 0.0);
        LinearConstraint {
            a,
            cmp: lc.cmp,
            b: lc.b,
        }
    };
    // y_i - Σ_j a_ij x_j = b_i.
    let flow_rows: Vec<Lit> = (0..dim)
        .flat_map(|i| {
            let mut a = vec![0.0; 2 * dim];
            for (j, &v) in flow.a[i].iter().enumerate() {
                a[j] = -v;
            }
            a[dim + i] += 1.0;
            exact_eq(a, flow.b[i])
        })
        .collect();
    let mut rate_row = vec![0.0; 2 * dim];
    for (i, &ci) in c.iter().enumerate() {
        rate_row[dim + i] = ci;
        if !flow.continuous {
            rate_row[i] = -ci;
        }
    }
    let too_slow = (
        LinearConstraint {
            a: rate_row,
            cmp: Cmp::Gt,
            b: -rate,
        },
        true,
    );
    let obj = c.clone();
    let name = |i: usize| aut.variables.get(i).cloned().unwrap_or(format!("x{i}"));
    let step_name = if flow.continuous { "d/dt " } else { "next " };
    let flow_names: Vec<String> = (0..2 * dim)
        .map(|i| {
            if i < dim {
                name(i)
            } else {
                format!("{step_name}{}", name(i - dim))
            }
        })
        .collect();
    let bound_names: Vec<String> = (0..=dim)
        .map(|i| if i < dim { name(i) } else { "measure".into() })
        .collect();
    let mut least = f64::INFINITY;
    let m = &sk.modes[n.index()];
    for k in live_stays(sk, n.index()) {
        let opaque = m.stay_witness[k].keys().any(|a| {
            aut.atom(a)
                .is_some_and(|v| matches!(v.kind, crate::automaton::AtomKind::Opaque))
                && aut.var_atom_constraint(a).is_none()
        });
        let refuting = if opaque {
            Verdict::Unverified
        } else {
            Verdict::Fail
        };
        for linear in &m.stay_linear[k] {
            // The linear literals of the stay polyhedron; an opaque one
            // is left out, which only adds states.
            let lits = aut.linear_of(linear);
            let mut rows: Vec<Lit> = lits.iter().map(|&(lc, v)| (pad(lc, 2 * dim), v)).collect();
            rows.extend(flow_rows.iter().cloned());
            rows.push(too_slow.clone());
            let refs: Vec<(&LinearConstraint, bool)> = rows.iter().map(|(l, v)| (l, *v)).collect();
            let decided = super::lp::with_names(&flow_names, || {
                super::lp::decide(2 * dim, &refs, sk.lp_tolerance)
            });
            match decided {
                LpResult::Infeasible => {}
                LpResult::Feasible(xy) => {
                    let x = &xy[..dim];
                    let y = &xy[dim..];
                    let change: f64 = c
                        .iter()
                        .enumerate()
                        .map(|(i, ci)| ci * (y[i] - if flow.continuous { 0.0 } else { x[i] }))
                        .sum();
                    let mut ch = check(
                        CheckKind::Dwell,
                        subject,
                        refuting,
                        format!(
                            "the measure does not decrease by {rate} where the mode stays: its rate is {change} at the state shown"
                        ),
                    );
                    ch.witnesses.push(Witness::Stay {
                        mode: q.to_string(),
                        assignment: m.stay_witness[k].clone(),
                        at: x.iter().enumerate().map(|(i, v)| (name(i), *v)).collect(),
                        path: Vec::new(),
                    });
                    return Some(ch);
                }
                LpResult::Undecided(r) => {
                    return unverified(format!("the LP did not decide: {r}"));
                }
            }
            // A lower bound of c·x: proposed by the float LP, proved exactly
            // (`z = c·x`, no state with `z < bound`).
            let proposal = match maximum(dim, &lits, &obj) {
                Some(Some(v)) => -v,
                Some(None) => continue,
                None => {
                    return unverified(
                        "the measure is not shown bounded below where the mode stays".into(),
                    );
                }
            };
            let mut bound = round_down(proposal);
            let mut proved = false;
            for _ in 0..3 {
                let mut rows: Vec<Lit> =
                    lits.iter().map(|&(lc, v)| (pad(lc, dim + 1), v)).collect();
                let mut a: Vec<f64> = c.iter().map(|v| -v).collect();
                a.push(1.0);
                rows.extend(exact_eq(a, 0.0));
                rows.push((unit_row(dim + 1, dim, Cmp::Lt, bound), true));
                let refs: Vec<(&LinearConstraint, bool)> =
                    rows.iter().map(|(l, v)| (l, *v)).collect();
                let decided = super::lp::with_names(&bound_names, || {
                    super::lp::decide(dim + 1, &refs, sk.lp_tolerance)
                });
                match decided {
                    LpResult::Infeasible => {
                        proved = true;
                        break;
                    }
                    LpResult::Feasible(p) => {
                        bound = round_down(p[dim].min(bound) - bound.abs().max(1.0) * 1e-6);
                    }
                    LpResult::Undecided(r) => {
                        return unverified(format!("the LP did not decide: {r}"));
                    }
                }
            }
            if !proved {
                return unverified(format!(
                    "the measure is not shown bounded below where the mode stays (last bound tried: {bound})"
                ));
            }
            least = least.min(bound);
        }
    }
    let unit = if flow.continuous {
        "per unit of time"
    } else {
        "per step"
    };
    Some(check(
        CheckKind::Dwell,
        subject,
        Verdict::ResolvedByVariant,
        format!(
            "the measure decreases by at least {rate} {unit} and is at least {least} where the mode stays: each visit is finite"
        ),
    ))
}

/// A visit of node `n` proved finite from its affine ODE, with no measure
/// declared: a real whose rate is a non-zero constant in the mode is a
/// ranking function when it is bounded, in the direction it moves, on every
/// polyhedron where the mode stays (so the flow reaches a guard, or leaves,
/// within a time the bound gives). `None` when no such real is found.
fn dwell_by_flow<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, n: NodeIndex) -> Option<Check> {
    let aut = sk.aut;
    if !matches!(aut.discrete.dwell[n.index()], Dwell::Undeclared) {
        return None;
    }
    let flow = aut.discrete.flows[n.index()].as_ref()?;
    if !flow.continuous {
        return None;
    }
    let m = &sk.modes[n.index()];
    if !m.exact {
        return None;
    }
    let live = live_stays(sk, n.index());
    if live.is_empty() {
        return None;
    }
    let dim = flow.b.len();
    'var: for j in 0..dim {
        let rate = flow.b[j];
        if rate == 0.0 || !rate.is_finite() || flow.a[j].iter().any(|&v| v != 0.0) {
            continue;
        }
        let sign = rate.signum();
        // The float LP only proposes how far the real gets on the closure
        // of each polyhedron; the bound stands only when the exact decision
        // shows no state of the polyhedron beyond it.
        let mut far = f64::NEG_INFINITY;
        for &k in &live {
            for linear in &m.stay_linear[k] {
                let Some(lits) = linear_literals(aut, linear) else {
                    continue 'var;
                };
                let mut obj = vec![0.0; dim];
                obj[j] = -sign;
                match maximum(dim, &lits, &obj) {
                    Some(Some(v)) => far = far.max(v),
                    Some(None) => {}
                    None => continue 'var,
                }
            }
        }
        if !far.is_finite() {
            continue 'var;
        }
        let proposed = round_up(far);
        let mut unit = vec![0.0; dim];
        unit[j] = sign;
        let beyond = crate::automaton::LinearConstraint {
            a: unit,
            cmp: crate::automaton::Cmp::Gt,
            b: proposed,
        };
        for &k in &live {
            for linear in &m.stay_linear[k] {
                let Some(mut lits) = linear_literals(aut, linear) else {
                    continue 'var;
                };
                lits.push((&beyond, true));
                if !matches!(
                    super::lp::decide(dim, &lits, sk.lp_tolerance),
                    super::lp::LpResult::Infeasible
                ) {
                    continue 'var;
                }
            }
        }
        let far = proposed;
        let name = aut
            .variables
            .get(j)
            .cloned()
            .unwrap_or_else(|| format!("x{j}"));
        let bound = sign * far;
        let (dir, cmp) = if sign > 0.0 {
            ("increases", "at most")
        } else {
            ("decreases", "at least")
        };
        return Some(check(
            CheckKind::Dwell,
            format!("mode `{}`", aut.graph[n].q),
            Verdict::ResolvedByVariant,
            format!(
                "`{name}` {dir} at the constant rate {} and is {cmp} {bound} wherever the mode stays: each visit lasts a bounded time",
                rate.abs()
            ),
        ));
    }
    None
}

/// The linear literals `(constraint, value)` of a stay polyhedron, or
/// `None` when one of its atoms is not linear.
fn linear_literals<'a, Q: Mode, X>(
    aut: &'a HybridAutomaton<Q, X>,
    linear: &[(u32, bool)],
) -> Option<Vec<(&'a crate::automaton::LinearConstraint, bool)>> {
    linear
        .iter()
        .map(|&(a, v)| match &aut.atoms[a as usize].sem {
            crate::automaton::AtomSem::Linear(lc) => Some((lc, v)),
            _ => None,
        })
        .collect()
}

/// The float LP's `max -obj·x` over the closure of `lits` (a search, never
/// a proof): `Some(None)` when it is empty, `None` when the solver fails.
fn maximum(
    dim: usize,
    lits: &[(&crate::automaton::LinearConstraint, bool)],
    obj: &[f64],
) -> Option<Option<f64>> {
    let mut p = ConvexProblem::new(dim);
    let mut build = || -> Result<(), crate::solver::SolverError> {
        for &(lc, v) in lits {
            let row: Vec<(usize, f64)> =
                lc.a.iter()
                    .copied()
                    .enumerate()
                    .filter(|t| t.1 != 0.0)
                    .collect();
            let neg: Vec<(usize, f64)> = row.iter().map(|&(i, x)| (i, -x)).collect();
            use crate::automaton::Cmp::*;
            match (lc.cmp, v) {
                (Le | Lt, true) | (Ge | Gt, false) => {
                    p.less_equal(&row, lc.b)?;
                }
                (Ge | Gt, true) | (Le | Lt, false) => {
                    p.less_equal(&neg, -lc.b)?;
                }
                (Eq, true) => {
                    p.equal(&row, lc.b)?;
                }
                (Eq, false) => {}
            }
        }
        for (i, &o) in obj.iter().enumerate() {
            p.add_linear(i, o)?;
        }
        Ok(())
    };
    build().ok()?;
    let s = p.solve().ok()?;
    match s.status {
        SolveStatus::Infeasible => Some(None),
        st if st.is_solved() => Some(Some(-s.objective)),
        _ => None,
    }
}

/// `v` rounded up to six significant digits: a bound to propose to the
/// exact decision, short to print and clear of the float optimum's error.
fn round_up(v: f64) -> f64 {
    if v == 0.0 {
        return 0.0;
    }
    let inv = 10f64.powi(5 - v.abs().log10().floor() as i32);
    let r = (v * inv).ceil() / inv;
    if r >= v { r } else { v }
}

/// Whether and how long node `n` can stay.
fn dwell<Q: Mode, X>(ctx: &Ctx<'_, '_, Q, X>, n: NodeIndex, proof: Option<Check>) -> Check {
    let sk = ctx.sk;
    let aut = sk.aut;
    let q = aut.graph[n].q;
    let subject = format!("mode `{q}`");
    let m = &sk.modes[n.index()];
    let stay_text = aut.graph[n].stay.to_string();
    if sk.region[n.index()].is_none() {
        return check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            "not reachable".into(),
        );
    }
    let live = live_stays(sk, n.index());
    if live.is_empty() && m.exact {
        return check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            format!(
                "never stays: wherever it can be, an edge is enabled or its stay condition `{stay_text}` is false"
            ),
        );
    }
    match &aut.discrete.dwell[n.index()] {
        Dwell::Budget { max_steps } => {
            return check(
                CheckKind::Dwell,
                subject,
                Verdict::ResolvedByBudget,
                format!(
                    "may stay (stay condition `{stay_text}`), at most {max_steps} steps per visit by its step budget: a visit that reaches {max_steps} steps with no edge enabled ends the run"
                ),
            );
        }
        Dwell::Measure { .. } => {
            if let Some(p) = proof {
                return p;
            }
        }
        Dwell::Undeclared => {
            if let Some(p) = proof {
                return p;
            }
        }
    }
    if !m.exact {
        return check(
            CheckKind::Dwell,
            subject,
            Verdict::Unverified,
            "too many atoms to enumerate; no dwell bound declared".into(),
        );
    }
    let ex = ctx.ex();
    let k = live[0];
    let found = (0..ex.states.len()).find(|&i| {
        ex.states[i].node == n.index()
            && ex.succ[i].iter().any(|&(j, mv)| mv == Move::Stay && j == i)
    });
    match found {
        Some(i) => {
            let assignment = m
                .stay_witness
                .get(
                    live.iter()
                        .copied()
                        .find(|&k| sk.lits_hold(&m.stays[k], &ex.states[i].vals))
                        .unwrap_or(k),
                )
                .cloned()
                .unwrap_or_default();
            let lits: Vec<String> = assignment
                .iter()
                .map(|(a, v)| if *v { a.clone() } else { format!("!{a}") })
                .collect();
            let mut c = if aut.ending().cycles() {
                check(
                    CheckKind::Dwell,
                    subject,
                    Verdict::Pass,
                    format!(
                        "may stay for ever where {{{}}} (stay condition `{stay_text}`, no edge enabled); the model {}, so no dwell bound is required",
                        lits.join(", "),
                        aut.ending()
                    ),
                )
            } else {
                check(
                    CheckKind::Dwell,
                    subject,
                    Verdict::Fail,
                    format!(
                        "possible livelock inside the mode: it may stay for ever where {{{}}} (stay condition `{stay_text}`, no edge enabled), and no step budget or measure bounds a visit",
                        lits.join(", ")
                    ),
                )
            };
            c.witnesses.push(Witness::Stay {
                mode: q.to_string(),
                assignment,
                at: sk.named(&ex.states[i].vals),
                path: ctx.path(i),
            });
            c
        }
        None if ex.complete => check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            format!("never stays {}", ctx.exhausted()),
        ),
        None if aut.ending().cycles() => check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            format!(
                "no dwell bound is required: the model {} (stay condition `{stay_text}`)",
                aut.ending()
            ),
        ),
        None => check(
            CheckKind::Dwell,
            subject,
            Verdict::Unverified,
            format!(
                "may stay for ever (stay condition `{stay_text}`) with no dwell bound; {}",
                ctx.truncated()
            ),
        ),
    }
}

/// How every run ends, from the checks.
fn statement<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, checks: &[Check]) -> TerminationReport {
    let aut = sk.aut;
    let mut ends: Vec<String> = Vec::new();
    let mut notes = Vec::new();
    for n in aut.graph.node_indices() {
        let q = aut.graph[n].q;
        if aut.is_terminal(q) && sk.region[n.index()].is_some() {
            ends.push(q.to_string());
        }
    }
    for n in aut.graph.node_indices() {
        let q = aut.graph[n].q;
        if let Dwell::Budget { max_steps } = aut.discrete.dwell[n.index()]
            && !live_stays(sk, n.index()).is_empty()
        {
            ends.push(format!("the step budget of {q}"));
            notes.push(format!(
                "the step budget of {q} ({max_steps} steps per visit) ends a run whose visit of {q} reaches {max_steps} steps with no edge enabled"
            ));
        }
    }
    for b in &aut.budgets {
        if b.edges.iter().any(|&e| takeable(sk, e)) {
            let labels: Vec<String> = b
                .edges
                .iter()
                .map(|&e| aut.edge_rec(e).label.clone())
                .collect();
            ends.push(format!("budget `{}`", b.name));
            notes.push(format!(
                "budget `{}` ends a run that would take {} more than {} times in all",
                b.name,
                labels.join(", "),
                b.max
            ));
        }
    }
    for n in aut.graph.node_indices() {
        let Some(r) = &sk.region[n.index()] else {
            continue;
        };
        if sk.modes[n.index()]
            .blocked
            .iter()
            .any(|l| region_meets(sk, n.index(), r, l))
        {
            ends.push(format!("a stop in {} with no edge enabled", aut.graph[n].q));
        }
    }
    notes.push(
        "the executor's own limits on steps and jumps (Budget) are outside the model and can end a run before any of these".to_string(),
    );
    let failed = checks.iter().filter(|c| c.verdict.is_failed()).count();
    let unverified = checks.iter().filter(|c| c.verdict.is_unverified()).count();
    let (verdict, statement) = if failed > 0 {
        (
            Verdict::Fail,
            format!("termination is refuted or unproved: {failed} termination check(s) fail"),
        )
    } else if unverified > 0 {
        (
            Verdict::Unverified,
            format!(
                "termination is not proved: {unverified} termination check(s) unverified; if they hold, every run ends in {}",
                list_or(&ends)
            ),
        )
    } else if let crate::automaton::Ending::Horizon { time } = aut.ending() {
        let mut all = ends.clone();
        all.push(format!("the horizon t = {time}"));
        (
            Verdict::Pass,
            format!("every run ends in {}", list_or(&all)),
        )
    } else if aut.ending().cycles() {
        (
            Verdict::Pass,
            if ends.is_empty() {
                "no run ends: the model runs forever".to_string()
            } else {
                format!(
                    "a run ends in {}, or never (the model runs forever)",
                    list_or(&ends)
                )
            },
        )
    } else if ends.is_empty() {
        (Verdict::Pass, "no run can start".to_string())
    } else {
        (
            Verdict::Pass,
            format!("every run ends in {}", list_or(&ends)),
        )
    };
    TerminationReport {
        verdict,
        statement,
        ends,
        notes,
    }
}

/// The livelock checks alone (one per strongly connected set of
/// non-terminal modes with a cycle), with the relations an LP proves.
pub fn livelocks<Q: Mode, X: 'static>(aut: &HybridAutomaton<Q, X>) -> Vec<Check> {
    let opts = super::VerifyOptions::<X>::new();
    let proved = super::guards::proved_relations(aut, &opts);
    analyse(aut, proved, &opts.config)
        .checks
        .into_iter()
        .filter(|c| c.kind == CheckKind::Livelock)
        .collect()
}

#[cfg(test)]
mod tests {
    use crate::automaton::{Cmp, Edge, Guard, HybridAutomaton, Ode};
    use crate::verify::{CheckKind, Report, Verdict, VerifyOptions, verify};

    /// `tau' = rate`, stays while `tau < 60`, leaves at 60; the dwell
    /// measure `-tau` is declared to fall by `declared` per unit of time.
    fn timer(rate: f64, declared: f64) -> Report {
        let h = HybridAutomaton::<&str, [f64; 1]>::builder("timer")
            .ode_mode("wait", Ode::affine(0.5, vec![vec![0.0]], vec![rate]))
            .terminal("done")
            .initial("wait")
            .linear_atom("IN_TIME", None, vec![1.0], Cmp::Lt, 60.0)
            .linear_atom("TIMEOUT", None, vec![1.0], Cmp::Ge, 60.0)
            .stay("wait", Guard::parse("IN_TIME").unwrap())
            .edge(Edge::new("timeout", "wait", "done").guard(Guard::parse("TIMEOUT").unwrap()))
            .dwell_measure("wait", vec![-1.0], declared)
            .build()
            .unwrap();
        verify(&h, &VerifyOptions::new())
    }

    fn dwell(r: &Report) -> Verdict {
        r.find(CheckKind::Dwell, "mode `wait`")
            .unwrap_or_else(|| panic!("no dwell check in\n{r}"))
            .verdict
    }

    #[test]
    fn a_dwell_rate_met_exactly_is_proved() {
        let r0 = timer(1.0, 1.0);
        assert_eq!(dwell(&r0), Verdict::ResolvedByVariant, "{r0}");
        let r = timer(1.0, 1.0);
        let d = r.find(CheckKind::Dwell, "mode `wait`").unwrap();
        assert!(
            d.summary
                .contains("decreases by at least 1 per unit of time")
                && d.summary.contains("is at least -60"),
            "{d}"
        );
    }

    #[test]
    fn a_dwell_rate_missed_by_5e_8_is_refuted_with_the_state() {
        // The flow is 5e-8 slower than declared: a slack of 1e-7 on the
        // float optimum called this proved.
        for (rate, declared) in [(1.0, 1.00000005), (0.99999995, 1.0)] {
            let r = timer(rate, declared);
            assert_eq!(dwell(&r), Verdict::Fail, "{rate} {declared}\n{r}");
            let d = r.find(CheckKind::Dwell, "mode `wait`").unwrap();
            assert_eq!(d.witnesses.len(), 1, "{d}");
        }
    }

    #[test]
    fn six_digit_rounding_proposes_bounds_on_the_safe_side() {
        for v in [1.0, -1.0, 1e-7, -1e-7, 0.3, -0.3, 123456789.0, 0.0] {
            assert!(super::round_up(v) >= v, "{v}");
            assert!(super::round_down(v) <= v, "{v}");
        }
    }
}
