//! Livelocks: the strongly connected sets of modes shown finite by measures that only decrease.

use super::{Ctx, Found, change_row, check, lower_bound, on_edge, takeable};
use crate::automaton::{
    Affine, Cmp, EdgeId, HybridAutomaton, Mode, ModeId, VariantId, VariantMeasure,
};
use crate::verify::report::Named;
use crate::verify::skeleton::{AbsState, Move, Opt, Skeleton};
use crate::verify::{Check, CheckKind, Ids, Subject, Verdict, Witness};
use petgraph::algo::tarjan_scc;
use petgraph::graph::{DiGraph, EdgeIndex, NodeIndex};
use petgraph::visit::EdgeRef;
use std::collections::{BTreeMap, BTreeSet};

/// A set of modes and the edges between them still to be shown finite.
#[derive(Debug, Clone)]
struct Part {
    nodes: BTreeSet<usize>,
    edges: BTreeSet<u32>,
}

/// The typed IDs of a part's modes and edges, in the order of their names.
fn part_ids(p: &Part) -> Ids {
    Ids::new(
        p.nodes.iter().map(|&n| ModeId { index: n }).collect(),
        p.edges.iter().map(|&e| EdgeId(e)).collect(),
    )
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

pub(super) fn livelocks_in<Q: Mode, X>(ctx: &Ctx<'_, '_, Q, X>, proved: &[usize]) -> Vec<Check> {
    let sk = ctx.sk;
    let aut = sk.aut;
    let label = |e: u32| aut.edge_rec(e).label.clone();
    let names = |nodes: &BTreeSet<usize>| -> Vec<String> {
        nodes
            .iter()
            .map(|&n| aut.graph[NodeIndex::new(n)].name.clone())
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
        let subject = Named::new(
            Subject::Modes(scc.nodes.iter().map(|&n| ModeId { index: n }).collect()),
            aut,
        );
        let scc_witness = Witness::Cycle {
            modes: names(&scc.nodes),
            edges: scc.edges.iter().map(|&e| label(e)).collect(),
            ids: part_ids(&scc),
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
        let mut rests: Vec<(Subject, String)> = Vec::new();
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
                for (v, rec) in aut.variants.iter().enumerate() {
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
                        rests.push((
                            Subject::Variant(VariantId::new(v)),
                            format!("variant `{}`", rec.name),
                        ));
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
                        rests
                            .iter()
                            .map(|(_, text)| text.as_str())
                            .collect::<Vec<_>>()
                            .join(", "),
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
                        .map(|&(i, _)| sk.aut.name_of(ctx.mode_of(&ex.states[i])))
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
                    let ids = Ids::new(
                        cycle
                            .iter()
                            .map(|&(i, _)| ModeId {
                                index: ex.states[i].node,
                            })
                            .collect(),
                        cycle
                            .iter()
                            .filter_map(|&(_, m)| match m {
                                Move::Edge(e) => Some(EdgeId(e)),
                                Move::Stay => None,
                            })
                            .collect(),
                    );
                    c.witnesses.push(Witness::Cycle { modes, edges, ids });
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
                        ids: part_ids(p),
                    });
                    c
                }
            }
        };
        if c.rests_on.is_empty() {
            for (what, text) in rests {
                c.rest_on(what, text);
            }
        }
        out.push(c);
    }
    out
}
