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

use super::cubes::eval3;
use super::guards::Context;
use super::integer;
use super::lp::LpResult;
use super::witness::make_exact;
use super::{Check, CheckKind, Verdict, Witness};
use crate::automaton::{AffineFlow, AtomSem, Cmp, Expr, LinearConstraint, Mode, VarKind};
use petgraph::graph::{EdgeIndex, NodeIndex};
use std::collections::{BTreeMap, BTreeSet};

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

/// The simple cycles of the graph over non-terminal modes, as edge lists;
/// `None` past [`MAX_CYCLES`].
fn simple_cycles<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
) -> Option<Vec<Vec<u32>>> {
    let n = aut.graph.node_count();
    let mut out_edges: Vec<Vec<u32>> = vec![Vec::new(); n];
    for e in 0..aut.graph.edge_count() as u32 {
        let (s, _) = ends(aut, e);
        out_edges[s].push(e);
    }
    let mut cycles = Vec::new();
    for start in 0..n {
        // Paths from `start` through nodes of larger index only.
        let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
        let mut path: Vec<u32> = Vec::new();
        let mut on: BTreeSet<usize> = BTreeSet::from([start]);
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            if *next >= out_edges[v].len() {
                stack.pop();
                on.remove(&v);
                path.pop();
                continue;
            }
            let e = out_edges[v][*next];
            *next += 1;
            let (_, t) = ends(aut, e);
            if t == start {
                let mut c = path.clone();
                c.push(e);
                cycles.push(c);
                if cycles.len() > MAX_CYCLES {
                    return None;
                }
            } else if t > start && !on.contains(&t) {
                on.insert(t);
                path.push(e);
                stack.push((t, 0));
            }
        }
    }
    Some(cycles)
}

/// The outcome of one cycle's zero-time question.
enum Zero {
    /// The cycle cannot be taken with no time passing.
    Takes,
    /// It can, forever, from the confirmed state.
    Forever(Vec<f64>),
    /// Not decided, and why.
    Open(String),
}

/// Whether cycle `cycle` can be taken at one instant.
/// One traversal of a cycle at one instant, over `k + 1` stacked copies of
/// the state: block `i` in the invariant of edge `i`'s source and its guard,
/// block `i + 1` its reset's image, and block `k` in the first edge's
/// source invariant and guard again (the cycle can start over).
struct Stack {
    /// Its cases: literals `(block, atom, value)`.
    cubes: Vec<Vec<(usize, u32, bool)>>,
    /// The affine rows of the resets, `x_{i+1} = R_i x_i`.
    links: Vec<LinearConstraint>,
    /// Some reset row is not affine data.
    opaque: bool,
}

fn stack<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
    cycle: &[u32],
    d: usize,
) -> Result<Stack, String> {
    let k = cycle.len();
    let blocks = k + 1;
    let mut opaque = false;
    // Per block: the DNFs that must hold there.
    let mut parts: Vec<(usize, Vec<Cube>)> = Vec::new();
    let mut links: Vec<LinearConstraint> = Vec::new();
    for (i, &e) in cycle.iter().enumerate() {
        let (s, t) = ends(aut, e);
        let src = &aut.graph[NodeIndex::new(s)];
        let tgt = &aut.graph[NodeIndex::new(t)];
        let (Some(inv), Some(g), Some(inv_t)) = (
            dnf(&src.invariant_expr, true),
            dnf(&aut.edge_rec(e).expr, true),
            dnf(&tgt.invariant_expr, true),
        ) else {
            return Err("a guard or invariant has too many cases".into());
        };
        if i == 0 {
            parts.push((0, inv));
            // Repeating the cycle at the same instant starts it again.
            parts.push((k, g.clone()));
        }
        parts.push((i, g));
        parts.push((i + 1, inv_t));
        match reset_rows(aut, e, d) {
            None => opaque = true,
            Some(rows) => links.extend(reset_links(&rows, i, i + 1, d, blocks, &mut opaque)),
        }
    }
    // Expand the per-block DNFs into cubes of (block, atom, value).
    let mut acc: Vec<Vec<(usize, u32, bool)>> = vec![Vec::new()];
    for (b, p) in &parts {
        if acc.len().saturating_mul(p.len()) > MAX_CUBES {
            return Err("the guards and invariants of the cycle have too many cases".into());
        }
        let mut next = Vec::new();
        for x in &acc {
            for y in p {
                let mut c = x.clone();
                c.extend(y.iter().map(|&(a, v)| (*b, a, v)));
                next.push(c);
            }
        }
        acc = next;
    }
    Ok(Stack {
        cubes: acc,
        links,
        opaque,
    })
}

/// The rows `x_to[j] - r_j·x_from = off_j` of a reset over `blocks`
/// stacked states; a row that is not affine data sets `opaque`.
fn reset_links(
    rows: &[Row],
    from: usize,
    to: usize,
    d: usize,
    blocks: usize,
    opaque: &mut bool,
) -> Vec<LinearConstraint> {
    let mut out = Vec::new();
    for (j, row) in rows.iter().enumerate() {
        let Some((r, off)) = row else {
            *opaque = true;
            continue;
        };
        let mut a = vec![0.0; d * blocks];
        for (m, v) in r.iter().enumerate() {
            a[from * d + m] = -v;
        }
        a[to * d + j] += 1.0;
        out.extend(super::lp::exactly_equal(a, *off));
    }
    out
}

fn zero_time<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>, cycle: &[u32], ints: &[usize]) -> Zero {
    let aut = ctx.aut;
    let Some(d) = aut.dimension else {
        return Zero::Open("no linear atom: the state's reals are not known".into());
    };
    let k = cycle.len();
    let blocks = k + 1;
    let Stack {
        cubes: acc,
        links,
        opaque,
    } = match stack(aut, cycle, d) {
        Ok(s) => s,
        Err(why) => return Zero::Open(why),
    };
    let mut fixed = Vec::new();
    for j in 0..d {
        let mut a = vec![0.0; d * blocks];
        a[j] = 1.0;
        a[k * d + j] = -1.0;
        fixed.extend(super::lp::exactly_equal(a, 0.0));
    }
    let all_ints: Vec<usize> = (0..blocks)
        .flat_map(|b| ints.iter().map(move |&i| b * d + i))
        .collect();
    let mut once_possible = false;
    let mut why = String::new();
    for cube in &acc {
        let mut owned: Vec<(LinearConstraint, bool)> = Vec::new();
        let mut cube_opaque = false;
        for &(b, a, v) in cube {
            match linear(aut, a) {
                Some(c) => owned.push((shifted(c, b, blocks), v)),
                None => cube_opaque = true,
            }
        }
        let mut lits: Vec<(&LinearConstraint, bool)> = owned.iter().map(|(c, v)| (c, *v)).collect();
        lits.extend(links.iter().map(|c| (c, true)));
        match integer::decide(d * blocks, &lits, &all_ints, ctx.opts.config.lp_tolerance) {
            LpResult::Infeasible => continue,
            LpResult::Undecided(r) => {
                once_possible = true;
                why = format!("the LP did not decide: {r}");
                continue;
            }
            LpResult::Feasible(_) => once_possible = true,
        }
        if cube_opaque || opaque {
            why =
                "opaque atoms or resets on the cycle: a zero-time traversal is not excluded".into();
            continue;
        }
        let mut with_fix = lits.clone();
        with_fix.extend(fixed.iter().map(|c| (c, true)));
        if let LpResult::Feasible(p) = integer::decide(
            d * blocks,
            &with_fix,
            &all_ints,
            ctx.opts.config.lp_tolerance,
        ) {
            // The LP point may sit a rounding off the fixed point: run the
            // cycle from it a few times and keep a state that comes back
            // exactly.
            // It may also sit a rounding off a face: try it made exact too.
            let exact = make_exact(&with_fix, p.clone());
            for start in [p, exact.point] {
                let mut x = start[..d].to_vec();
                for _ in 0..4 {
                    match run_cycle(ctx, cycle, &x, d) {
                        Some(y) if y == x => return Zero::Forever(x),
                        Some(y) => x = y,
                        None => break,
                    }
                }
            }
            why = "the LP sees the cycle return to its state at one instant, but the model's evaluation does not confirm it".into();
        } else if why.is_empty() {
            why = "the cycle can be taken once with no time passing; whether it repeats for ever is not decided".into();
        }
    }
    if once_possible {
        Zero::Open(why)
    } else {
        Zero::Takes
    }
}

/// Whether no run reaches a state from which `cycle` repeats at one
/// instant, shown for each mode `m` of the cycle from `A_m`, the states of
/// `m` from which the cycle (started at `m`) can be taken once and begin
/// again (a [`Stack`]; it holds every state of `m` that repeats the cycle):
///
/// 1. no initial state of `m` is in `A_m` (`m` is not initial, or its
///    declared initial sets miss `A_m`);
/// 2. no flow of `m` arrives in `A_m`: one linear atom `ℓ·x <= c` of the
///    invariant of `m` (a conjunction) is tight on `A_m` and the affine
///    flow has `ℓ·f(x) < 0` there, so just before any state of `A_m` the
///    state was outside the invariant;
/// 3. no edge into `m` but the cycle's own lands in `A_m` (each with an
///    affine reset).
///
/// Then the first state of a run that repeats the cycle would be entered
/// by none of the three ways a state is entered (start, flow, jump), the
/// cycle's own edge landing there only from a state that repeats the cycle
/// already. `Ok` with the reason, `Err` with what was not shown.
fn unreached<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    cycle: &[u32],
    ints: &[usize],
    d: usize,
) -> Result<String, String> {
    let aut = ctx.aut;
    let tol = ctx.opts.config.lp_tolerance;
    let k = cycle.len();
    let mut starts = Vec::new();
    for r in 0..k {
        let rotated: Vec<u32> = cycle[r..].iter().chain(&cycle[..r]).copied().collect();
        let (m, _) = ends(aut, rotated[0]);
        let node = NodeIndex::new(m);
        let rec = &aut.graph[node];
        let name = rec.q.to_string();
        let st = stack(aut, &rotated, d)?;
        if st.opaque {
            return Err(format!(
                "a reset on the cycle through `{name}` is not affine data"
            ));
        }
        // Every case of the stack together with `extra` (over `blocks`
        // stacked states, block 0 the state in `m`) has no point.
        let empty_with = |extra: &[(LinearConstraint, bool)], blocks: usize| -> bool {
            let all_ints: Vec<usize> = (0..blocks)
                .flat_map(|b| ints.iter().map(move |&i| b * d + i))
                .collect();
            st.cubes.iter().all(|cube| {
                let mut owned: Vec<(LinearConstraint, bool)> = Vec::new();
                for &(b, a, v) in cube {
                    let Some(c) = linear(aut, a) else {
                        return false;
                    };
                    owned.push((shifted(c, b, blocks), v));
                }
                let widen = |c: &LinearConstraint| {
                    let mut w = c.clone();
                    w.a.resize(d * blocks, 0.0);
                    w
                };
                owned.extend(st.links.iter().map(|c| (widen(c), true)));
                owned.extend(extra.iter().map(|(c, v)| (widen(c), *v)));
                let lits: Vec<(&LinearConstraint, bool)> =
                    owned.iter().map(|(c, v)| (c, *v)).collect();
                matches!(
                    integer::decide(d * blocks, &lits, &all_ints, tol),
                    LpResult::Infeasible
                )
            })
        };
        let blocks = k + 1;
        // 1. Start.
        if rec.initial {
            let sets = aut.initial_sets(rec.q);
            if sets.is_empty() {
                return Err(format!(
                    "`{name}` is initial with no initial set declared: a run may start there"
                ));
            }
            for set in sets {
                let extra: Vec<(LinearConstraint, bool)> =
                    set.iter().map(|c| (c.clone(), true)).collect();
                if !empty_with(&extra, blocks) {
                    return Err(format!("an initial state of `{name}` may start the cycle"));
                }
            }
        }
        // 2. Flow.
        let Some(flow) = aut.discrete.flows[m].as_ref().filter(|f| f.continuous) else {
            return Err(format!("`{name}` has no affine ODE flow"));
        };
        let inv = dnf(&rec.invariant_expr, true).unwrap_or_default();
        let [cube] = inv.as_slice() else {
            return Err(format!("the invariant of `{name}` is not one conjunction"));
        };
        let barrier = cube.iter().find_map(|&(a, v)| {
            let c = linear(aut, a)?;
            // The atom as `ℓ·x <= c` (or `<`) where it holds.
            let (l, b) = match (c.cmp, v) {
                (Cmp::Le | Cmp::Lt, true) | (Cmp::Ge | Cmp::Gt, false) => (c.a.clone(), c.b),
                (Cmp::Ge | Cmp::Gt, true) | (Cmp::Le | Cmp::Lt, false) => {
                    (c.a.iter().map(|x| -x).collect::<Vec<f64>>(), -c.b)
                }
                (Cmp::Eq, _) => return None,
            };
            let inside = LinearConstraint {
                a: l.clone(),
                cmp: Cmp::Lt,
                b,
            };
            // ℓ·f(x) = (ℓ A) x + ℓ·b_f >= 0.
            let la: Vec<f64> = (0..d)
                .map(|j| l.iter().zip(&flow.a).map(|(li, row)| li * row[j]).sum())
                .collect();
            let lb: f64 = l.iter().zip(&flow.b).map(|(li, bi)| li * bi).sum();
            let rising = LinearConstraint {
                a: la,
                cmp: Cmp::Ge,
                b: -lb,
            };
            (empty_with(&[(inside, true)], blocks) && empty_with(&[(rising, true)], blocks))
                .then(|| c.named(&aut.variables).to_string())
        });
        let Some(barrier) = barrier else {
            return Err(format!(
                "no atom of the invariant of `{name}` shows that no flow arrives there"
            ));
        };
        // 3. Jumps from elsewhere.
        let own = rotated[k - 1];
        for e in aut
            .graph
            .edges_directed(node, petgraph::Direction::Incoming)
            .map(|e| petgraph::visit::EdgeRef::id(&e).index() as u32)
        {
            if e == own {
                continue;
            }
            let label = &aut.edge_rec(e).label;
            let Some(rows) = reset_rows(aut, e, d) else {
                return Err(format!("the reset of `{label}` is opaque"));
            };
            let (src, _) = ends(aut, e);
            let from = Expr::And(
                Box::new(aut.graph[NodeIndex::new(src)].invariant_expr.clone()),
                Box::new(aut.edge_rec(e).expr.clone()),
            );
            let Some(cases) = dnf(&from, true) else {
                return Err(format!("the guard of `{label}` has too many cases"));
            };
            // The source state is block `k + 1`, landing in block 0.
            let wide = k + 2;
            let mut opaque = false;
            let links = reset_links(&rows, k + 1, 0, d, wide, &mut opaque);
            if opaque {
                return Err(format!("the reset of `{label}` is not affine data"));
            }
            for case in &cases {
                let mut extra: Vec<(LinearConstraint, bool)> =
                    links.iter().map(|c| (c.clone(), true)).collect();
                for &(a, v) in case {
                    let Some(c) = linear(aut, a) else {
                        return Err(format!("the guard of `{label}` is opaque"));
                    };
                    extra.push((shifted(c, k + 1, wide), v));
                }
                if !empty_with(&extra, wide) {
                    return Err(format!(
                        "`{label}` may land where `{name}` starts the cycle"
                    ));
                }
            }
        }
        starts.push(format!(
            "`{name}` the face `{barrier}` is tight there and the flow points strictly into it"
        ));
    }
    Ok(format!(
        "no initial state is there, no other edge lands there, and no flow arrives there: in {}",
        starts.join(", ")
    ))
}

/// Runs the cycle from `x0` on floats with the model's own evaluation: the
/// state after it, when each edge is one of the highest-priority enabled
/// ones and each invariant holds; `None` when the cycle cannot be taken.
fn run_cycle<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    cycle: &[u32],
    x0: &[f64],
    d: usize,
) -> Option<Vec<f64>> {
    let aut = ctx.aut;
    let holds = |e: &Expr, x: &[f64]| -> Option<bool> {
        eval3(e, &mut |a| linear(aut, a).map(|c| c.holds(x)))
    };
    let mut x = x0.to_vec();
    for &e in cycle {
        let (s, t) = ends(aut, e);
        let src = &aut.graph[NodeIndex::new(s)];
        if holds(&src.invariant_expr, &x) != Some(true) {
            return None;
        }
        let rec = aut.edge_rec(e);
        if holds(&rec.expr, &x) != Some(true) {
            return None;
        }
        for &o in &src.out {
            let other = aut.edge_rec(o);
            if o != e && other.priority > rec.priority && holds(&other.expr, &x) != Some(false) {
                return None;
            }
        }
        let rows = reset_rows(aut, e, d)?;
        let mut y = vec![0.0; d];
        for (j, row) in rows.iter().enumerate() {
            let Some((r, off)) = row else {
                return None;
            };
            y[j] = r.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>() + off;
        }
        if let Some(map) = rec.reset.affine_rows().map(|m| m.0) {
            // The executor's own arithmetic.
            y = map.apply(&x);
        }
        x = y;
        let tgt = &aut.graph[NodeIndex::new(t)];
        if holds(&tgt.invariant_expr, &x) != Some(true) {
            return None;
        }
    }
    Some(x)
}

/// The Zeno check over every simple cycle.
pub(crate) fn zeno<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>, bounded: &BTreeSet<u32>) -> Check {
    let aut = ctx.aut;
    let mk = |verdict, summary: String, witnesses| Check {
        kind: CheckKind::Zeno,
        subject: "the graph".into(),
        verdict,
        summary,
        witnesses,
        rests_on: Vec::new(),
    };
    let Some(cycles) = simple_cycles(aut) else {
        return mk(
            Verdict::Unverified,
            format!("more than {MAX_CYCLES} simple cycles: not enumerated"),
            Vec::new(),
        );
    };
    let ints = integer_coordinates(aut);
    let label =
        |c: &[u32]| -> Vec<String> { c.iter().map(|&e| aut.edge_rec(e).label.clone()).collect() };
    let modes_of = |c: &[u32]| -> Vec<String> {
        c.iter()
            .map(|&e| aut.graph[NodeIndex::new(ends(aut, e).0)].q.to_string())
            .collect()
    };
    let mut open = Vec::new();
    let mut finite = 0;
    let mut unreached_notes: Vec<String> = Vec::new();
    for c in &cycles {
        if c.iter().any(|e| bounded.contains(e)) {
            finite += 1;
            continue;
        }
        match zero_time(ctx, c, &ints) {
            Zero::Takes => {}
            Zero::Forever(x0) => {
                let w = vec![
                    Witness::Cycle {
                        modes: modes_of(c),
                        edges: label(c),
                    },
                    Witness::Zeno {
                        edges: label(c),
                        point: ctx.point(&x0),
                    },
                ];
                if aut.zeno_intended() {
                    return mk(
                        Verdict::Pass,
                        format!(
                            "the cycle {} can be taken for ever with no time passing, as the model declares intended",
                            label(c).join(" ")
                        ),
                        w,
                    );
                }
                let reached = match aut.dimension.map(|d| unreached(ctx, c, &ints, d)) {
                    Some(Ok(why)) => {
                        unreached_notes.push(format!(
                            "{} repeats at one instant from {}, a state no run reaches: {why}",
                            label(c).join(" "),
                            ctx.point(&x0)
                        ));
                        continue;
                    }
                    Some(Err(why)) => why,
                    None => "the state's reals are not known".to_string(),
                };
                return mk(
                    Verdict::Fail,
                    format!(
                        "the cycle {} can be taken for ever with no time passing (a Zeno run: after each reset the next guard holds at once, and the state comes back; that no run gets there is not shown: {reached})",
                        label(c).join(" ")
                    ),
                    w,
                );
            }
            Zero::Open(why) => open.push(format!("{}: {why}", label(c).join(" "))),
        }
    }
    if cycles.is_empty() {
        return mk(
            Verdict::Pass,
            "no cycle: every run takes finitely many jumps".into(),
            Vec::new(),
        );
    }
    let mut bounded_note = if finite > 0 {
        format!("; {finite} through an edge of a proved variant or budget, taken finitely often")
    } else {
        String::new()
    };
    for n in &unreached_notes {
        bounded_note.push_str("; ");
        bounded_note.push_str(n);
    }
    if open.is_empty() && !unreached_notes.is_empty() {
        mk(
            Verdict::Pass,
            format!(
                "no run takes any of the {} simple cycle(s) for ever with no time passing{bounded_note}",
                cycles.len()
            ),
            Vec::new(),
        )
    } else if open.is_empty() {
        mk(
            Verdict::Pass,
            format!(
                "none of the {} simple cycle(s) can be taken with no time passing{bounded_note}",
                cycles.len()
            ),
            Vec::new(),
        )
    } else if aut.zeno_intended() {
        mk(
            Verdict::Pass,
            format!(
                "zero-time cycles are declared intended; not excluded: {}",
                open.join("; ")
            ),
            Vec::new(),
        )
    } else {
        mk(
            Verdict::Unverified,
            format!("not excluded: {}{bounded_note}", open.join("; ")),
            Vec::new(),
        )
    }
}

/// The rows `ℓ A^j` and constants of the derivatives of `ℓ·x - c` along
/// `x' = A x + b`: `L_0 = ℓ·x - c`, `L_j = ℓ A^j x + ℓ A^{j-1} b`.
fn derivatives(c: &LinearConstraint, f: &AffineFlow) -> Vec<(Vec<f64>, f64)> {
    let d = c.a.len();
    let mut out = vec![(c.a.clone(), -c.b)];
    let mut row = c.a.clone();
    for _ in 0..d {
        let rb: f64 = row.iter().zip(&f.b).map(|(r, b)| r * b).sum();
        let next: Vec<f64> = (0..d)
            .map(|j| (0..d).map(|i| row[i] * f.a[i][j]).sum())
            .collect();
        out.push((next.clone(), rb));
        row = next;
    }
    out
}

/// `L (op) 0` as a constraint.
fn sign_constraint(l: &(Vec<f64>, f64), cmp: Cmp) -> LinearConstraint {
    LinearConstraint {
        a: l.0.clone(),
        cmp,
        b: -l.1,
    }
}

fn truth(cmp: Cmp, sign: i8) -> bool {
    match cmp {
        Cmp::Le => sign <= 0,
        Cmp::Lt => sign < 0,
        Cmp::Ge => sign >= 0,
        Cmp::Gt => sign > 0,
        Cmp::Eq => sign == 0,
    }
}

/// A deadlock search state.
struct Search<'a> {
    atoms: Vec<u32>,
    derivs: Vec<Vec<(Vec<f64>, f64)>>,
    cmps: Vec<Cmp>,
    region: &'a Expr,
    guards: Vec<&'a Expr>,
    dim: usize,
    ints: Vec<usize>,
    tol: f64,
    nodes: usize,
    undecided: Option<String>,
}

/// One atom's case: `(order, sign)`, or `None` for flat (every derivative 0).
type Case = Option<(usize, i8)>;

impl Search<'_> {
    fn signs(&self, case: Case) -> [i8; 3] {
        match case {
            None => [0, 0, 0],
            Some((0, s)) => [s, s, s],
            Some((j, s)) => [if j % 2 == 0 { s } else { -s }, 0, s],
        }
    }

    fn constraints(&self, i: usize, case: Case) -> Vec<LinearConstraint> {
        let l = &self.derivs[i];
        // A derivative that vanishes is zero exactly, not within `==`'s band.
        let zero = |r: &(Vec<f64>, f64)| super::lp::exactly_equal(r.0.clone(), -r.1);
        match case {
            None => l.iter().flat_map(zero).collect(),
            Some((j, s)) => {
                let mut v: Vec<LinearConstraint> = l[..j].iter().flat_map(zero).collect();
                v.push(sign_constraint(
                    &l[j],
                    if s > 0 { Cmp::Gt } else { Cmp::Lt },
                ));
                v
            }
        }
    }

    /// `false` when the assigned cases already rule a deadlock out.
    fn consistent(&self, cases: &[Case]) -> bool {
        let value = |t: usize| {
            move |a: u32| -> Option<bool> {
                let i = self.atoms.iter().position(|&x| x == a)?;
                let c = *cases.get(i)?;
                Some(truth(self.cmps[i], self.signs(c)[t]))
            }
        };
        // Before: in the region, no guard. At: no guard. After: out, no guard.
        if eval3(self.region, &mut value(0)) == Some(false)
            || eval3(self.region, &mut value(2)) == Some(true)
        {
            return false;
        }
        for g in &self.guards {
            for t in 0..3 {
                if eval3(g, &mut value(t)) == Some(true) {
                    return false;
                }
            }
        }
        true
    }

    fn lp(&mut self, cs: &[LinearConstraint]) -> LpResult {
        let lits: Vec<(&LinearConstraint, bool)> = cs.iter().map(|c| (c, true)).collect();
        integer::decide(self.dim, &lits, &self.ints, self.tol)
    }

    /// Depth-first over the atoms' cases; the first deadlock point found.
    fn run(
        &mut self,
        cases: &mut Vec<Case>,
        cs: &mut Vec<LinearConstraint>,
    ) -> Option<(Vec<f64>, Vec<LinearConstraint>)> {
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            self.undecided = Some(format!("the search passed {MAX_NODES} cases"));
            return None;
        }
        let i = cases.len();
        if i == self.atoms.len() {
            return match self.lp(cs) {
                LpResult::Feasible(p) => Some((p, cs.clone())),
                LpResult::Infeasible => None,
                LpResult::Undecided(r) => {
                    self.undecided = Some(r);
                    None
                }
            };
        }
        let mut options: Vec<Case> = vec![None];
        for j in 0..self.derivs[i].len() {
            options.push(Some((j, -1)));
            options.push(Some((j, 1)));
        }
        for case in options {
            // A derivative identically zero cannot be the first non-zero.
            if let Some((j, _)) = case {
                let (r, k) = &self.derivs[i][j];
                if r.iter().all(|&v| v == 0.0) && *k == 0.0 {
                    continue;
                }
            }
            cases.push(case);
            if self.consistent(cases) {
                let added = self.constraints(i, case);
                let n = cs.len();
                cs.extend(added);
                let go = match self.lp(cs) {
                    LpResult::Infeasible => false,
                    LpResult::Undecided(r) => {
                        self.undecided = Some(r);
                        false
                    }
                    LpResult::Feasible(_) => true,
                };
                if go && let Some(found) = self.run(cases, cs) {
                    return Some(found);
                }
                cs.truncate(n);
            }
            cases.pop();
            if self.undecided.is_some() && self.nodes > MAX_NODES {
                return None;
            }
        }
        None
    }
}

/// One deadlock check per non-terminal mode.
pub(crate) fn deadlocks<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>) -> Vec<Check> {
    let aut = ctx.aut;
    let ints = integer_coordinates(aut);
    let mut out = Vec::new();
    for n in aut.graph.node_indices() {
        let m = &aut.graph[n];
        if aut.is_terminal(m.q) {
            continue;
        }
        let subject = format!("mode `{}`", m.q);
        let mk = |verdict, summary: String, witnesses| Check {
            kind: CheckKind::Deadlock,
            subject: subject.clone(),
            verdict,
            summary,
            witnesses,
            rests_on: Vec::new(),
        };
        let declared = aut.stop_is_ending(m.q);
        let region = Expr::And(
            Box::new(m.invariant_expr.clone()),
            Box::new(m.stay_expr.clone()),
        );
        let guards: Vec<&Expr> = m.out.iter().map(|&e| &aut.edge_rec(e).expr).collect();
        let labels: Vec<String> = m
            .out
            .iter()
            .map(|&e| aut.edge_rec(e).label.clone())
            .collect();
        // Whatever the flow: no state outside the region escapes every guard.
        let mut parts = vec![match dnf(&region, false) {
            Some(p) => p,
            None => {
                out.push(mk(
                    Verdict::Unverified,
                    "the region has too many cases".into(),
                    Vec::new(),
                ));
                continue;
            }
        }];
        let mut too_many = false;
        for g in &guards {
            match dnf(g, false) {
                Some(p) => parts.push(p),
                None => too_many = true,
            }
        }
        let outside = if too_many { None } else { conj(parts) };
        let Some(outside) = outside else {
            out.push(mk(
                Verdict::Unverified,
                "the guards have too many cases".into(),
                Vec::new(),
            ));
            continue;
        };
        let dim = aut.dimension.unwrap_or(0);
        let mut escapes = false;
        for cube in &outside {
            let owned: Vec<(&LinearConstraint, bool)> = cube
                .iter()
                .filter_map(|&(a, v)| linear(aut, a).map(|c| (c, v)))
                .collect();
            if owned.len() < cube.len() {
                // An opaque literal: decided by the concrete search, not here.
                let f = super::cubes::Formula::new().and(&region, false);
                let f = guards.iter().fold(f, |f, g| f.and(g, false));
                if !ctx.cubes(&f, 1).cubes.is_empty() {
                    escapes = true;
                }
                break;
            }
            if !matches!(
                integer::decide(dim, &owned, &ints, ctx.opts.config.lp_tolerance),
                LpResult::Infeasible
            ) {
                escapes = true;
                break;
            }
        }
        if !escapes {
            out.push(mk(
                Verdict::Pass,
                if outside.is_empty() || m.invariant == crate::automaton::Guard::True && m.stay == crate::automaton::Guard::True {
                    "the flow never has to stop: wherever the mode cannot flow, an edge is enabled".into()
                } else {
                    let region = if m.stay == crate::automaton::Guard::True || m.stay == m.invariant {
                        format!("`{}`", m.invariant)
                    } else if m.invariant == crate::automaton::Guard::True {
                        format!("`{}`", m.stay)
                    } else {
                        format!("`{}` and `{}`", m.invariant, m.stay)
                    };
                    format!(
                        "wherever the mode cannot flow (outside {region}), an edge of {} is enabled",
                        labels.join(", ")
                    )
                },
                Vec::new(),
            ));
            continue;
        }
        if declared {
            out.push(mk(
                Verdict::Pass,
                "a stop with no edge enabled is declared an ending of the run here".into(),
                Vec::new(),
            ));
            continue;
        }
        let flow = aut.discrete.flows.get(n.index()).and_then(|f| f.as_ref());
        let atoms: BTreeSet<u32> = {
            let mut s = BTreeSet::new();
            region.atoms(&mut s);
            for g in &guards {
                g.atoms(&mut s);
            }
            s
        };
        let all_linear = atoms.iter().all(|&a| linear(aut, a).is_some());
        let Some(flow) = flow.filter(|_| all_linear) else {
            out.push(mk(
                Verdict::Unverified,
                "states where the mode cannot flow escape every guard, and the flow is not known to be affine over linear atoms: whether it reaches them is not decided".into(),
                Vec::new(),
            ));
            continue;
        };
        let found = if flow.continuous {
            let atoms: Vec<u32> = atoms.into_iter().collect();
            let mut search = Search {
                derivs: atoms
                    .iter()
                    .map(|&a| derivatives(linear(aut, a).unwrap(), flow))
                    .collect(),
                cmps: atoms.iter().map(|&a| linear(aut, a).unwrap().cmp).collect(),
                atoms,
                region: &region,
                guards: guards.clone(),
                dim,
                ints: ints.clone(),
                tol: ctx.opts.config.lp_tolerance,
                nodes: 0,
                undecided: None,
            };
            let r = search.run(&mut Vec::new(), &mut Vec::new());
            (r, search.undecided)
        } else {
            map_deadlock(ctx, &region, &guards, flow, &ints)
        };
        match found {
            (Some((p, cs)), _) => {
                let lits: Vec<(&LinearConstraint, bool)> = cs.iter().map(|c| (c, true)).collect();
                let exact = make_exact(&lits, p);
                let verdict = if exact.worst.is_none() { Verdict::Fail } else { Verdict::Unverified };
                let how = if exact.worst.is_none() {
                    ""
                } else {
                    " (seen by the LP only: the point misses a constraint as evaluated)"
                };
                out.push(mk(
                    verdict,
                    format!(
                        "the flow leaves `{}` with no edge enabled, and no stop here is declared an ending{how}",
                        if m.stay == crate::automaton::Guard::True || m.stay == m.invariant {
                            m.invariant.to_string()
                        } else {
                            format!("{} & {}", m.invariant, m.stay)
                        }
                    ),
                    vec![Witness::Deadlock { mode: m.q.to_string(), edges: labels.clone(), point: ctx.point(&exact.point) }],
                ));
            }
            (None, Some(why)) => out.push(mk(Verdict::Unverified, format!("not decided: {why}"), Vec::new())),
            (None, None) => out.push(mk(
                Verdict::Pass,
                if flow.continuous {
                    "the affine flow never leaves where the mode can flow without an edge enabled just after".into()
                } else {
                    "no step of the affine map leaves where the mode can flow with no edge enabled".into()
                },
                Vec::new(),
            )),
        }
    }
    out
}

/// A step of a discrete-time affine map that leaves the region with no
/// guard enabled before or after it.
fn map_deadlock<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    region: &Expr,
    guards: &[&Expr],
    flow: &AffineFlow,
    ints: &[usize],
) -> (Found, Option<String>) {
    let aut = ctx.aut;
    let dim = flow.b.len();
    let mut before = vec![match dnf(region, true) {
        Some(p) => p,
        None => return (None, Some("the region has too many cases".into())),
    }];
    let mut after = vec![match dnf(region, false) {
        Some(p) => p,
        None => return (None, Some("the region has too many cases".into())),
    }];
    for g in guards {
        match dnf(g, false) {
            Some(p) => {
                before.push(p.clone());
                after.push(p);
            }
            None => return (None, Some("the guards have too many cases".into())),
        }
    }
    let (Some(b), Some(a)) = (conj(before), conj(after)) else {
        return (None, Some("too many cases".into()));
    };
    let image = |c: &LinearConstraint| -> LinearConstraint {
        let a: Vec<f64> = (0..dim)
            .map(|j| (0..dim).map(|i| c.a[i] * flow.a[i][j]).sum())
            .collect();
        let shift: f64 = c.a.iter().zip(&flow.b).map(|(x, y)| x * y).sum();
        LinearConstraint {
            a,
            cmp: c.cmp,
            b: c.b - shift,
        }
    };
    if b.len().saturating_mul(a.len()) > MAX_CUBES {
        return (None, Some("too many cases".into()));
    }
    let mut undecided = None;
    for cb in &b {
        for ca in &a {
            let mut cs: Vec<(LinearConstraint, bool)> = Vec::new();
            for &(at, v) in cb {
                cs.push((linear(aut, at).unwrap().clone(), v));
            }
            for &(at, v) in ca {
                cs.push((image(linear(aut, at).unwrap()), v));
            }
            let lits: Vec<(&LinearConstraint, bool)> = cs.iter().map(|(c, v)| (c, *v)).collect();
            match integer::decide(dim, &lits, ints, ctx.opts.config.lp_tolerance) {
                LpResult::Feasible(p) => {
                    // As constraints that hold: negate the false literals.
                    let held: Vec<LinearConstraint> = cs
                        .iter()
                        .map(|(c, v)| if *v { c.clone() } else { negate(c) })
                        .collect();
                    return (Some((p, held)), None);
                }
                LpResult::Infeasible => {}
                LpResult::Undecided(r) => undecided = Some(r),
            }
        }
    }
    (None, undecided)
}

/// The constraint that holds where `c` is false (`==` has no single one:
/// it is kept, which only makes a witness check stricter).
fn negate(c: &LinearConstraint) -> LinearConstraint {
    let cmp = match c.cmp {
        Cmp::Le => Cmp::Gt,
        Cmp::Lt => Cmp::Ge,
        Cmp::Ge => Cmp::Lt,
        Cmp::Gt => Cmp::Le,
        Cmp::Eq => Cmp::Eq,
    };
    LinearConstraint {
        a: c.a.clone(),
        cmp,
        b: c.b,
    }
}

/// Whether time diverges on every run: every cycle of consecutive edge
/// pairs, edges of proved variants and budgets left out, passes through a
/// pair whose visit takes a proved least time.
pub(crate) fn time_progress<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    bounded: &BTreeSet<u32>,
) -> Check {
    let aut = ctx.aut;
    let ints = integer_coordinates(aut);
    let tol = ctx.opts.config.lp_tolerance;
    let mk = |verdict, summary: String| Check {
        kind: CheckKind::TimeProgress,
        subject: "the graph".into(),
        verdict,
        summary,
        witnesses: Vec::new(),
        rests_on: Vec::new(),
    };
    let d = aut.dimension.unwrap_or(0);
    let edges: Vec<u32> = (0..aut.graph.edge_count() as u32)
        .filter(|e| !bounded.contains(e))
        .collect();
    // Arcs (e, e') through a mode; `true` when the visit takes time.
    let mut untimed: petgraph::graph::DiGraph<u32, ()> = petgraph::graph::DiGraph::new();
    let idx: BTreeMap<u32, NodeIndex> = edges.iter().map(|&e| (e, untimed.add_node(e))).collect();
    let mut timed_pairs = 0;
    for &e in &edges {
        let (_, q) = ends(aut, e);
        for &e2 in &edges {
            if ends(aut, e2).0 != q {
                continue;
            }
            if pair_takes_time(ctx, e, e2, q, d, &ints, tol) {
                timed_pairs += 1;
            } else {
                untimed.add_edge(idx[&e], idx[&e2], ());
            }
        }
    }
    let cyclic = petgraph::algo::tarjan_scc(&untimed)
        .into_iter()
        .find(|scc| scc.len() > 1 || untimed.contains_edge(scc[0], scc[0]));
    match cyclic {
        None => mk(
            Verdict::Pass,
            format!(
                "time diverges on every run: every cycle passes through a visit with a least duration ({timed_pairs} timed pair(s) of edges), or through edges taken finitely often"
            ),
        ),
        Some(scc) => {
            let mut labels: Vec<String> = scc
                .iter()
                .map(|&i| aut.edge_rec(untimed[i]).label.clone())
                .collect();
            labels.sort();
            mk(
                Verdict::Unverified,
                format!(
                    "not shown that time diverges: the edges {} follow one another with no visit shown to take a least time",
                    labels.join(", ")
                ),
            )
        }
    }
}

/// Whether a visit of `q` entered by `e` and left by `e2` lasts at least
/// some proved time: a real of constant positive rate in `q`, set by `e`
/// to a constant, that `g_{e2}` needs to have grown.
fn pair_takes_time<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    e: u32,
    e2: u32,
    q: usize,
    d: usize,
    ints: &[usize],
    tol: f64,
) -> bool {
    let aut = ctx.aut;
    let Some(flow) = aut.discrete.flows.get(q).and_then(|f| f.as_ref()) else {
        return false;
    };
    if !flow.continuous {
        return false;
    }
    let Some(rows) = reset_rows(aut, e, d) else {
        return false;
    };
    let m = &aut.graph[NodeIndex::new(q)];
    let (Some(inv), Some(g)) = (
        dnf(&m.invariant_expr, true),
        dnf(&aut.edge_rec(e2).expr, true),
    ) else {
        return false;
    };
    let Some(cubes) = conj(vec![inv, g]) else {
        return false;
    };
    'var: for j in 0..d {
        let rate = flow.b[j];
        if rate.is_nan() || rate <= 0.0 || flow.a[j].iter().any(|&v| v != 0.0) {
            continue;
        }
        let Some(Some((r, c))) = rows.get(j) else {
            continue;
        };
        if r.iter().any(|&v| v != 0.0) {
            continue;
        }
        let delta = 1e-6 * (1.0 + c.abs());
        let mut a = vec![0.0; d];
        a[j] = 1.0;
        let early = LinearConstraint {
            a,
            cmp: Cmp::Le,
            b: c + delta,
        };
        for cube in &cubes {
            let mut lits: Vec<(&LinearConstraint, bool)> = Vec::new();
            for &(at, v) in cube {
                match linear(aut, at) {
                    Some(lc) => lits.push((lc, v)),
                    None => continue 'var,
                }
            }
            lits.push((&early, true));
            if !matches!(integer::decide(d, &lits, ints, tol), LpResult::Infeasible) {
                continue 'var;
            }
        }
        return true;
    }
    false
}

/// The edges taken finitely often on any run: those of proved variants
/// and of budgets.
pub(crate) fn bounded_edges<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
    checks: &[Check],
) -> BTreeSet<u32> {
    let mut out: BTreeSet<u32> = aut
        .budgets
        .iter()
        .flat_map(|b| b.edges.iter().copied())
        .collect();
    for v in &aut.variants {
        let subject = format!("variant `{}`", v.name);
        if checks
            .iter()
            .any(|c| c.kind == CheckKind::Variant && c.subject == subject && c.verdict.is_proved())
        {
            out.extend(v.edges.iter().copied());
        }
    }
    out
}

fn list_or(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// The termination statement with what the time checks showed: a stop with
/// no edge enabled is listed only where it is declared an ending or not
/// excluded, and a horizon ends every run only when time diverges.
pub(crate) fn amend_statement<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
    report: &mut super::TerminationReport,
    checks: &[Check],
) {
    use crate::automaton::Ending;
    let old = report.ends.clone();
    let mut ends = Vec::new();
    let mut deadlocked = Vec::new();
    for end in &old {
        let stop = end
            .strip_prefix("a stop in ")
            .and_then(|r| r.strip_suffix(" with no edge enabled"));
        let Some(q) = stop else {
            ends.push(end.clone());
            continue;
        };
        let declared = aut
            .modes()
            .any(|m| m.to_string() == q && aut.stop_is_ending(m));
        let subject = format!("mode `{q}`");
        let check = checks
            .iter()
            .find(|c| c.kind == CheckKind::Deadlock && c.subject == subject);
        if declared {
            ends.push(format!("a declared stop in {q}"));
        } else if !check.is_some_and(|c| c.verdict == Verdict::Pass) {
            if check.is_some_and(|c| c.verdict.is_failed()) {
                deadlocked.push(q.to_string());
            }
            ends.push(end.clone());
        }
    }
    for q in aut.modes().filter(|&m| aut.stop_is_ending(m)) {
        let t = format!("a declared stop in {q}");
        if !ends.contains(&t) {
            ends.push(t);
        }
    }
    let progress = checks.iter().find(|c| c.kind == CheckKind::TimeProgress);
    let diverges = progress.is_some_and(|c| c.verdict.is_proved());
    if let Some(rest) = report
        .statement
        .find("; if they hold, every run ends in ")
        .map(|i| report.statement[..i].to_string())
    {
        report.statement = format!("{rest}; if they hold, every run ends in {}", list_or(&ends));
    } else if report.verdict == Verdict::Pass {
        report.statement = match aut.ending() {
            Ending::Horizon { time } if diverges => {
                let mut all = ends.clone();
                all.push(format!("the horizon t = {time}"));
                format!("every run ends in {}", list_or(&all))
            }
            Ending::Horizon { time } => {
                report.verdict = Verdict::Unverified;
                let why = progress.map(|c| c.summary.clone()).unwrap_or_default();
                if ends.is_empty() {
                    format!(
                        "a run ends at the horizon t = {time} only if time gets there, which is not shown ({why})"
                    )
                } else {
                    format!(
                        "a run ends in {}, or at the horizon t = {time} only if time gets there, which is not shown ({why})",
                        list_or(&ends)
                    )
                }
            }
            Ending::Forever if ends.is_empty() => "no run ends: the model runs forever".to_string(),
            Ending::Forever => format!(
                "a run ends in {}, or never (the model runs forever)",
                list_or(&ends)
            ),
            Ending::Terminal if ends.is_empty() => {
                if aut
                    .modes()
                    .any(|m| aut.mode_rec(m).is_some_and(|r| r.initial))
                {
                    report.verdict = Verdict::Unverified;
                    "no end of a run is shown: no terminal mode, budget or stop can be reached"
                        .to_string()
                } else {
                    "no run can start: no mode is initial".to_string()
                }
            }
            Ending::Terminal => format!("every run ends in {}", list_or(&ends)),
        };
    }
    if !deadlocked.is_empty() && report.verdict != Verdict::Fail {
        report.verdict = Verdict::Fail;
        report.statement = format!(
            "a run can stop in {} with no edge enabled, which the model does not declare an ending (deadlock); {}",
            list_or(&deadlocked),
            report.statement
        );
    }
    report.ends = ends;
}

#[cfg(test)]
mod tests {
    use crate::automaton::*;
    use crate::verify::{self, CheckKind, Verdict, VerifyOptions, Witness};

    /// `a` and `b` hand over at t >= 1 with no reset; `intended` declares it.
    fn handover(intended: bool) -> HybridAutomaton<&'static str, [f64; 1]> {
        let mut b = HybridAutomaton::builder("handover")
            .horizon(10.0)
            .ode_mode("a", Ode::affine(0.01, vec![vec![0.0]], vec![1.0]))
            .ode_mode("b", Ode::affine(0.01, vec![vec![0.0]], vec![1.0]))
            .initial("a")
            .linear_atom("LATE", None, vec![1.0], Cmp::Ge, 1.0)
            .linear_atom("IN", None, vec![1.0], Cmp::Le, 1.0)
            .invariant("a", Guard::atom("IN"))
            .invariant("b", Guard::atom("IN"))
            .edge(Edge::new("ab", "a", "b").guard(Guard::atom("LATE")))
            .edge(Edge::new("ba", "b", "a").guard(Guard::atom("LATE")));
        if intended {
            b = b.zeno_intended();
        }
        b.build().unwrap()
    }

    #[test]
    fn a_handover_at_one_instant_is_zeno_with_a_state_that_repeats() {
        let r = verify::verify(&handover(false), &VerifyOptions::new());
        let z = r.find(CheckKind::Zeno, "the graph").unwrap();
        assert_eq!(z.verdict, Verdict::Fail, "{z}");
        let Some(Witness::Zeno { point, .. }) = z
            .witnesses
            .iter()
            .find(|w| matches!(w, Witness::Zeno { .. }))
        else {
            panic!("no Zeno witness: {z}");
        };
        assert_eq!(point.get("x0"), Some(1.0));
        let t = r.find(CheckKind::TimeProgress, "the graph").unwrap();
        assert!(!t.verdict.is_proved(), "{t}");
        assert!(
            !r.termination
                .statement
                .contains("every run ends in the horizon")
        );
    }

    #[test]
    fn a_declared_zeno_passes_and_says_so() {
        let r = verify::verify(&handover(true), &VerifyOptions::new());
        let z = r.find(CheckKind::Zeno, "the graph").unwrap();
        assert_eq!(z.verdict, Verdict::Pass);
        assert!(z.summary.contains("declares intended"), "{z}");
    }

    /// `x' = 1` in `x <= 10`; `done` needs `x >= need`.
    fn ramp(need: f64, declared: bool) -> HybridAutomaton<&'static str, [f64; 1]> {
        let mut b = HybridAutomaton::builder("ramp")
            .ode_mode("go", Ode::affine(0.01, vec![vec![0.0]], vec![1.0]))
            .terminal("done")
            .initial("go")
            .linear_atom("IN", None, vec![1.0], Cmp::Le, 10.0)
            .linear_atom("THERE", None, vec![1.0], Cmp::Ge, need)
            .invariant("go", Guard::atom("IN"))
            .stay("go", Guard::atom("IN"))
            .edge(Edge::new("finish", "go", "done").guard(Guard::atom("THERE")));
        if declared {
            b = b.stop_ending("go");
        }
        b.build().unwrap()
    }

    #[test]
    fn a_flow_that_leaves_its_invariant_with_no_guard_is_a_deadlock() {
        let r = verify::verify(&ramp(20.0, false), &VerifyOptions::new());
        let d = r.find(CheckKind::Deadlock, "mode `go`").unwrap();
        assert_eq!(d.verdict, Verdict::Fail, "{d}");
        let Some(Witness::Deadlock { point, .. }) = d.witnesses.first() else {
            panic!("no witness: {d}");
        };
        // On the boundary x = 10 as the model evaluates `==`, inside `x <= 10`.
        let x = point.get("x0").unwrap();
        assert!(x <= 10.0 && (x - 10.0).abs() <= EQ_TOLERANCE * 11.0, "{x}");
        assert_eq!(r.termination.verdict, Verdict::Fail);
    }

    #[test]
    fn a_declared_stop_passes_and_is_listed_as_an_ending() {
        let r = verify::verify(&ramp(20.0, true), &VerifyOptions::new());
        let d = r.find(CheckKind::Deadlock, "mode `go`").unwrap();
        assert_eq!(d.verdict, Verdict::Pass, "{d}");
        assert!(
            r.termination
                .ends
                .iter()
                .any(|e| e == "a declared stop in go")
        );
    }

    #[test]
    fn a_flow_that_reaches_its_guard_has_no_deadlock_and_a_finite_dwell() {
        let r = verify::verify(&ramp(10.0, false), &VerifyOptions::new());
        let d = r.find(CheckKind::Deadlock, "mode `go`").unwrap();
        assert_eq!(d.verdict, Verdict::Pass, "{d}");
        let w = r.find(CheckKind::Dwell, "mode `go`").unwrap();
        assert!(w.verdict.is_proved(), "{w}");
    }
}
