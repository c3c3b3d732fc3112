//! Zeno: the simple cycles of the mode graph asked whether they can be taken at one instant.

use super::{
    Cube, MAX_CUBES, MAX_CYCLES, Row, dnf, ends, integer_coordinates, linear, reset_rows, shifted,
    unreached,
};
use crate::automaton::{EdgeId, Expr, LinearConstraint, Mode, ModeId};
use crate::verify::cubes::eval3;
use crate::verify::guards::Context;
use crate::verify::integer;
use crate::verify::lp::LpResult;
use crate::verify::witness::make_exact;
use crate::verify::{Check, CheckKind, Ids, Subject, Verdict, Witness};
use petgraph::graph::NodeIndex;
use std::collections::BTreeSet;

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
pub(super) struct Stack {
    /// Its cases: literals `(block, atom, value)`.
    pub(super) cubes: Vec<Vec<(usize, u32, bool)>>,
    /// The affine rows of the resets, `x_{i+1} = R_i x_i`.
    pub(super) links: Vec<LinearConstraint>,
    /// Some reset row is not affine data.
    pub(super) opaque: bool,
}

pub(super) fn stack<Q: Mode, X>(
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
pub(super) fn reset_links(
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
        out.extend(crate::verify::lp::exactly_equal(a, *off));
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
        fixed.extend(crate::verify::lp::exactly_equal(a, 0.0));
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
        subject: Subject::Graph.text(aut),
        about: Subject::Graph,
        verdict,
        summary,
        witnesses,
        rests_on: Vec::new(),
        rests_on_ids: Vec::new(),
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
            .map(|&e| aut.graph[NodeIndex::new(ends(aut, e).0)].name.clone())
            .collect()
    };
    let ids_of = |c: &[u32], with_modes: bool| -> Ids {
        Ids::new(
            if with_modes {
                c.iter()
                    .map(|&e| ModeId {
                        index: ends(aut, e).0,
                    })
                    .collect()
            } else {
                Vec::new()
            },
            c.iter().map(|&e| EdgeId(e)).collect(),
        )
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
                        ids: ids_of(c, true),
                    },
                    Witness::Zeno {
                        edges: label(c),
                        point: ctx.point(&x0),
                        ids: ids_of(c, false),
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
