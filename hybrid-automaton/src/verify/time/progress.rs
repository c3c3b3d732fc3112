//! Time progress: consecutive edge pairs that take time, and the edges taken finitely often.

use super::{conj, dnf, ends, integer_coordinates, linear, reset_rows};
use crate::automaton::{Cmp, LinearConstraint, Mode};
use crate::verify::guards::Context;
use crate::verify::integer;
use crate::verify::lp::LpResult;
use crate::verify::{Check, CheckKind, Subject, Verdict};
use petgraph::graph::NodeIndex;
use std::collections::{BTreeMap, BTreeSet};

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
        subject: Subject::Graph.text(aut),
        about: Subject::Graph,
        verdict,
        summary,
        witnesses: Vec::new(),
        rests_on: Vec::new(),
        rests_on_ids: Vec::new(),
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
    for (i, v) in aut.variants.iter().enumerate() {
        let about = Subject::Variant(crate::automaton::VariantId::new(i));
        if checks
            .iter()
            .any(|c| c.kind == CheckKind::Variant && c.about == about && c.verdict.is_proved())
        {
            out.extend(v.edges.iter().copied());
        }
    }
    out
}
