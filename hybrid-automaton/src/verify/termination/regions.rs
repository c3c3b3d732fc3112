//! The regions proved an inductive invariant, the bounds proposed in them and their rounding.

use super::{
    Found, exact_affine, exact_after, exists, measure_row, on_edge, on_edge_by, source_node,
    takeable, unit_row,
};
use crate::automaton::{Affine, Cmp, Mode};
use crate::certificate::rational_of_f64;
use crate::verify::skeleton::{Lits, Skeleton};
use std::collections::{BTreeMap, BTreeSet};

/// `v` rounded down to six significant digits (see [`round_up`]).
pub(super) fn round_down(v: f64) -> f64 {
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
pub(super) fn prove_regions<Q: Mode, X>(sk: &mut Skeleton<'_, Q, X>) -> usize {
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
pub(super) fn change_exceeds<Q: Mode, X>(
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
pub(super) fn lower_bound<Q: Mode, X>(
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
pub(super) fn region_meets<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    node: usize,
    r: &[[f64; 2]],
    lits: &Lits,
) -> bool {
    debug_assert_eq!(sk.region[node].as_deref(), Some(r));
    let n = sk.n_vars();
    exists(sk, node, std::slice::from_ref(lits), None, n, &[], true) != Found::Nothing
}
/// The stay literal sets of node `n` that can hold where it can be.
pub(super) fn live_stays<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, n: usize) -> Vec<usize> {
    let Some(r) = &sk.region[n] else {
        return Vec::new();
    };
    (0..sk.modes[n].stays.len())
        .filter(|&k| region_meets(sk, n, r, &sk.modes[n].stays[k]))
        .collect()
}
/// `v` rounded up to six significant digits: a bound to propose to the
/// exact decision, short to print and clear of the float optimum's error.
pub(super) fn round_up(v: f64) -> f64 {
    if v == 0.0 {
        return 0.0;
    }
    let inv = 10f64.powi(5 - v.abs().log10().floor() as i32);
    let r = (v * inv).ceil() / inv;
    if r >= v { r } else { v }
}
