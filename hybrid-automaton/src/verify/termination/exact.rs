//! Exact questions over the variables, their images after an edge and a measure, certified.

use super::source_node;
use crate::automaton::{Affine, Cmp, LinearConstraint, Mode};
use crate::certificate::{Rational, rational_of_f64};
use crate::verify::integer;
use crate::verify::lp::LpResult;
use crate::verify::skeleton::{Lits, Skeleton};
use std::collections::BTreeMap;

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
pub(super) type Lit = (LinearConstraint, bool);

/// What an exact question found.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Found {
    /// A point, certified: the doubles nearest to the checked rational one.
    Point(Vec<f64>),
    /// No point, certified.
    Nothing,
    /// Not decided, with the reason.
    Undecided(String),
}

/// The row `x_i (cmp) b` over `dim` reals.
pub(super) fn unit_row(dim: usize, i: usize, cmp: Cmp, b: f64) -> LinearConstraint {
    let mut a = vec![0.0; dim];
    a[i] = 1.0;
    LinearConstraint { a, cmp, b }
}

/// `a·x = b` exactly, as two closed rows: the equalities the analysis
/// writes itself (an update, a measure, a flow, a pinned counter) are not
/// the model's `==` and get no band.
pub(super) fn exact_eq(a: Vec<f64>, b: f64) -> [Lit; 2] {
    crate::verify::lp::exactly_equal(a, b).map(|c| (c, true))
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
pub(super) fn measure_row(n: usize, m: &Affine) -> [Lit; 2] {
    let dim = 2 * n + 1;
    let mut a = vec![0.0; dim];
    for &(i, c) in &m.terms {
        a[i] = -c;
    }
    a[2 * n] = 1.0;
    exact_eq(a, m.constant)
}

/// `m(w) - m(v) (cmp) b`, the change of `m` along a jump.
pub(super) fn change_row(n: usize, dim: usize, m: &Affine, cmp: Cmp, b: f64) -> Lit {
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
        let relaxed = crate::verify::lp::with_names(names, || {
            crate::verify::lp::decide_exact(sub, refs, sk.lp_tolerance)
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
                            Some(crate::verify::lp::exactly_equal(a, v))
                        })
                        .flatten()
                        .collect();
                    let mut all = refs.to_vec();
                    all.extend(pins.iter().map(|c| (c, true)));
                    let r = crate::verify::lp::with_names(names, || {
                        crate::verify::lp::decide(sub, &all, sk.lp_tolerance)
                    });
                    if let LpResult::Feasible(p) = r {
                        pinned = Some(LpResult::Feasible(p));
                        break;
                    }
                }
                match pinned {
                    Some(r) => r,
                    None => crate::verify::lp::with_names(names, || {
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
pub(super) fn exists<Q: Mode, X>(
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
pub(super) fn on_edge<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    e: u32,
    dim: usize,
    extra: &[Lit],
) -> Found {
    on_edge_by(sk, e, dim, extra, true)
}

/// [`on_edge`], with or without branch and bound (see [`ask`]).
pub(super) fn on_edge_by<Q: Mode, X>(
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
pub(super) fn takeable<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, e: u32) -> bool {
    let n = sk.n_vars();
    on_edge(sk, e, 2 * n, &[]) != Found::Nothing
}

/// The values of `v` after edge `e`'s update, exactly.
pub(super) fn exact_after<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    e: u32,
    v: &[f64],
) -> Option<Vec<Rational>> {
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
pub(super) fn exact_affine(f: &Affine, x: &[Rational]) -> Option<Rational> {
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
        .all(|(c, want)| crate::verify::lp::literal_holds_exactly(c, *want, &x))
}

/// Whether edge `e` is taken at `v` by one of its literal sets, exactly.
pub(super) fn taken_exactly<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, e: u32, v: &[f64]) -> bool {
    let node = source_node(sk.aut, e);
    sk.modes[node]
        .takes
        .get(&e)
        .is_some_and(|sets| sets.iter().any(|l| lits_hold_exactly(sk, l, v)))
}
