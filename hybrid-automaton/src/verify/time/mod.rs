//! Time and deadlock: cycles of edges taken with no time passing (Zeno),
//! states where the flow must leave the mode's region with no edge enabled
//! (deadlock), and whether time diverges on every run (the condition for a
//! horizon to end every run).
//!
//! - **Zeno.** Each simple cycle `e_1 … e_k` of the mode graph is asked, by
//!   LP over `k + 1` stacked copies of the state, whether it can be taken at
//!   one instant: `I(q_0) ∧ g_1` at `x_0`, `x_i = R_i(x_{i-1})` (the affine
//!   rows of each reset), `I(q_i) ∧ g_{i+1}` at `x_i`. No point: the cycle
//!   takes time. A point with `x_k = x_0` that the model's own evaluation
//!   confirms (every guard, invariant and affine reset re-run on floats,
//!   the edge taken being one of the highest-priority enabled ones) is a
//!   run that jumps forever at one instant: a failure, unless the model
//!   declares zero-time cycles intended or no run reaches such a state
//!   ([`unreached`]: no initial state, no other edge and no flow leads
//!   there). A cycle through an edge of a proved variant or a budget is
//!   taken finitely often and passes.
//!   Anything else (opaque atoms or resets, a point only the LP sees, a
//!   cycle taken once but not shown to repeat) is unverified.
//! - **Deadlock.** Mode `q` flows while `R = I(q) ∧ S(q)` holds and no guard
//!   does. A deadlock is a state where `R` holds just before, no guard holds
//!   before, at or just after, and `R` is false just after. When no state
//!   outside `R` escapes every guard there is none, whatever the flow. For
//!   an affine ODE `x' = A x + b`, the truth of a linear atom `ℓ·x ⋈ c` just
//!   before and after `x` is fixed by the first non-zero of `ℓ·x - c`,
//!   `ℓ·f(x)`, `ℓ·A f(x)`, … (at most `dim` derivatives, by Cayley-Hamilton),
//!   each linear in `x`: a search over those cases with one LP per partial
//!   case decides it, integer counters by branch and bound. For a
//!   discrete-time affine map it is `x` in `R` with no guard and `A x + b`
//!   outside `R` with no guard. The question is decided within the
//!   invariant, like the guard checks (it is where the system can be), not
//!   over reachable states.
//! - **Time progress.** A consecutive pair of edges `(e, e')` through mode
//!   `q` takes time when some real has a constant positive rate `r` in `q`,
//!   `e` resets it to a constant `c`, and `I(q) ∧ g_{e'}` has no state with
//!   it at most `c + δ` (then the visit lasts at least `δ / r`). Time
//!   diverges on every run when, after removing the edges of proved
//!   variants and budgets (taken finitely often), every cycle of the graph
//!   of consecutive edge pairs passes through such a pair.

mod deadlock;
mod progress;
mod statement;
#[cfg(test)]
mod tests;
mod unreached;
mod zeno;

use crate::automaton::{AtomSem, Expr, LinearConstraint, Mode, VarKind};
pub(crate) use deadlock::deadlocks;
use petgraph::graph::EdgeIndex;
pub(crate) use progress::{bounded_edges, time_progress};
pub(crate) use statement::amend_statement;
use unreached::unreached;
pub(crate) use zeno::zeno;
use zeno::{reset_links, stack};

/// Most simple cycles enumerated; beyond, the Zeno check is unverified.
const MAX_CYCLES: usize = 256;
/// Most cubes one conjunction of guards may expand to.
const MAX_CUBES: usize = 4096;
/// Most nodes of one deadlock search.
const MAX_NODES: usize = 20_000;

/// One affine row of a reset, `(coefficients, offset)`, or `None` when the
/// row is not known as affine data.
type Row = Option<(Vec<f64>, f64)>;

/// A deadlock point and the constraints it satisfies.
type Found = Option<(Vec<f64>, Vec<LinearConstraint>)>;

/// A cube: literals `(atom, value)`.
type Cube = Vec<(u32, bool)>;

/// The cubes of `e == want`, or `None` past [`MAX_CUBES`].
fn dnf(e: &Expr, want: bool) -> Option<Vec<Cube>> {
    let and = |a: Vec<Cube>, b: Vec<Cube>| conj(vec![a, b]);
    let or = |mut a: Vec<Cube>, b: Vec<Cube>| -> Option<Vec<Cube>> {
        a.extend(b);
        (a.len() <= MAX_CUBES).then_some(a)
    };
    match (e, want) {
        (Expr::True, true) | (Expr::False, false) => Some(vec![Vec::new()]),
        (Expr::True, false) | (Expr::False, true) => Some(Vec::new()),
        (Expr::Atom(a), v) => Some(vec![vec![(*a, v)]]),
        (Expr::Not(x), v) => dnf(x, !v),
        (Expr::And(a, b), true) => and(dnf(a, true)?, dnf(b, true)?),
        (Expr::And(a, b), false) => or(dnf(a, false)?, dnf(b, false)?),
        (Expr::Or(a, b), true) => or(dnf(a, true)?, dnf(b, true)?),
        (Expr::Or(a, b), false) => and(dnf(a, false)?, dnf(b, false)?),
        (Expr::Diff(a, b), true) => and(dnf(a, true)?, dnf(b, false)?),
        (Expr::Diff(a, b), false) => or(dnf(a, false)?, dnf(b, true)?),
    }
}

/// The conjunction of several DNFs, or `None` past [`MAX_CUBES`].
fn conj(parts: Vec<Vec<Cube>>) -> Option<Vec<Cube>> {
    let mut acc: Vec<Cube> = vec![Vec::new()];
    for p in parts {
        if acc.len().saturating_mul(p.len()) > MAX_CUBES {
            return None;
        }
        let mut next = Vec::new();
        for x in &acc {
            'y: for y in &p {
                let mut c = x.clone();
                for &(atom, v) in y {
                    match c.iter().find(|l| l.0 == atom) {
                        Some(l) if l.1 != v => continue 'y,
                        Some(_) => {}
                        None => c.push((atom, v)),
                    }
                }
                next.push(c);
            }
        }
        acc = next;
    }
    Some(acc)
}

/// The real coordinates that are declared integer counters.
pub(crate) fn integer_coordinates<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
) -> Vec<usize> {
    aut.discrete
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::Int)
        .filter_map(|v| aut.variables.iter().position(|n| *n == v.name))
        .collect()
}

/// `c` read over block `block` of `blocks` stacked copies of the state.
fn shifted(c: &LinearConstraint, block: usize, blocks: usize) -> LinearConstraint {
    let d = c.a.len();
    let mut a = vec![0.0; d * blocks];
    a[block * d..(block + 1) * d].copy_from_slice(&c.a);
    LinearConstraint {
        a,
        cmp: c.cmp,
        b: c.b,
    }
}

/// What the checks need of an edge's reset: its affine rows (`None` for
/// a row not known as affine data), or `None` for an opaque reset.
fn reset_rows<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
    e: u32,
    d: usize,
) -> Option<Vec<Row>> {
    let r = &aut.edge_rec(e).reset;
    if r.is_identity() {
        return Some(
            (0..d)
                .map(|i| {
                    let mut row = vec![0.0; d];
                    row[i] = 1.0;
                    Some((row, 0.0))
                })
                .collect(),
        );
    }
    let (map, known) = r.affine_rows()?;
    Some(
        (0..d)
            .map(|i| {
                if known.is_some_and(|k| !k[i]) {
                    return None;
                }
                Some((
                    map.rows().get(i).cloned().unwrap_or_else(|| vec![0.0; d]),
                    map.offset().get(i).copied().unwrap_or(0.0),
                ))
            })
            .collect(),
    )
}

fn linear<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
    a: u32,
) -> Option<&LinearConstraint> {
    match &aut.atoms[a as usize].sem {
        AtomSem::Linear(c) => Some(c),
        AtomSem::Opaque(_) => None,
    }
}

fn ends<Q: Mode, X>(aut: &crate::automaton::HybridAutomaton<Q, X>, e: u32) -> (usize, usize) {
    let (s, t) = aut
        .graph
        .edge_endpoints(EdgeIndex::new(e as usize))
        .expect("edge ids are graph edge indices");
    (s.index(), t.index())
}
