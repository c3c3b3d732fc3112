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

use super::skeleton::{AbsState, Explored, Move, Opt, Skeleton};
use super::{Check, CheckKind, TerminationReport, Verdict, VerifyConfig, Witness};
use crate::automaton::{Affine, Dwell, HybridAutomaton, Mode, VariantMeasure};
use crate::solver::{ConvexProblem, SolveStatus};
use petgraph::algo::tarjan_scc;
use petgraph::graph::{DiGraph, EdgeIndex, NodeIndex};
use petgraph::visit::EdgeRef;
use std::cell::OnceCell;
use std::collections::{BTreeMap, BTreeSet};

/// Tolerance of the LP decisions on the discrete variables.
const TOL: f64 = 1e-7;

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
    let sk = Skeleton::new(
        aut,
        relations,
        config.max_atoms,
        config.max_states,
        config.lp_tolerance,
    );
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
    let mut violation: Option<(u32, Vec<f64>, f64)> = None;
    let mut undecided = None;
    'edges: for e in 0..aut.graph.edge_count() as u32 {
        let Some((_, f)) = aut.discrete.updates[e as usize]
            .iter()
            .find(|(j, _)| *j == i)
        else {
            continue;
        };
        for p in sk.edge_polys(e) {
            for (opt, below) in [
                (p.minimize(f, &sk.ints), true),
                (p.maximize(f, &sk.ints), false),
            ] {
                match opt {
                    Opt::Min(v, at) => {
                        let out = if below { v < lo - TOL } else { v > hi + TOL };
                        if out {
                            violation = Some((e, at, v));
                            break 'edges;
                        }
                    }
                    Opt::Unbounded => {
                        let unb = if below {
                            lo > f64::NEG_INFINITY
                        } else {
                            hi < f64::INFINITY
                        };
                        if unb {
                            violation = Some((
                                e,
                                p.lo.clone(),
                                if below {
                                    f64::NEG_INFINITY
                                } else {
                                    f64::INFINITY
                                },
                            ));
                            break 'edges;
                        }
                    }
                    Opt::Empty => {}
                    Opt::Unknown(r) => undecided = Some(r),
                }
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
    let Some((e, at, value)) = violation else {
        return match (undecided, inexact) {
            (None, false) => check(
                CheckKind::Bounds,
                subject,
                Verdict::Pass,
                format!(
                    "every update keeps it in [{lo}, {hi}] (values on entry: {})",
                    regions.join(", ")
                ),
            ),
            (Some(r), _) => check(
                CheckKind::Bounds,
                subject,
                Verdict::Unverified,
                format!("the LP did not decide: {r}"),
            ),
            (None, true) => check(
                CheckKind::Bounds,
                subject,
                Verdict::Unverified,
                "a mode has too many atoms to enumerate".into(),
            ),
        };
    };
    let label = aut.edge_rec(e).label.clone();
    let ex = ctx.ex();
    let reached = ex
        .out_of_bounds
        .iter()
        .find(|(_, _, after)| !(after[i] >= lo && after[i] <= hi));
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
                "stays in [{lo}, {hi}] {} (the LP's candidate on `{label}` is not reachable)",
                ctx.exhausted()
            ),
        );
    }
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
    let mut least = f64::INFINITY;
    let mut bad: Option<(u32, Vec<f64>, &'static str)> = None;
    let mut undecided = None;
    'edges: for &e in &rec.edges {
        let change = sk.change(e, expr);
        for p in sk.edge_polys(e) {
            match p.maximize(&change, &sk.ints) {
                Opt::Min(d, at) if d > -step + TOL => {
                    bad = Some((e, at, "does not decrease it by"));
                    break 'edges;
                }
                Opt::Unbounded => {
                    bad = Some((e, p.lo.clone(), "does not decrease it by"));
                    break 'edges;
                }
                Opt::Unknown(r) => undecided = Some(r),
                _ => {}
            }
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
    let change = sk.change(e, expr);
    let ex = ctx.ex();
    let mut after = Vec::new();
    let found = ctx
        .taken_at(e, node)
        .find(|&i| change.eval(&ex.states[i].vals) > -step + TOL);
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

/// `true` when no edge of `edges` increases `m` where it can be taken;
/// `decrease`: the edges that decrease it by at least `step`.
fn monotone<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    m: &Affine,
    edges: &BTreeSet<u32>,
    step: f64,
) -> Option<BTreeSet<u32>> {
    let mut decreasing = BTreeSet::new();
    for &e in edges {
        let change = sk.change(e, m);
        let mut worst = f64::NEG_INFINITY;
        for p in sk.edge_polys(e) {
            match p.maximize(&change, &sk.ints) {
                Opt::Min(d, _) => worst = worst.max(d),
                Opt::Empty => {}
                Opt::Unbounded | Opt::Unknown(_) => return None,
            }
        }
        if worst > TOL {
            return None;
        }
        if worst <= -step + TOL {
            decreasing.insert(e);
        }
    }
    Some(decreasing)
}

/// `m` is bounded below where the edges of `edges` can be taken.
fn bounded_below<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, m: &Affine, edges: &BTreeSet<u32>) -> bool {
    edges.iter().all(|&e| {
        sk.edge_polys(e)
            .iter()
            .all(|p| matches!(p.minimize(m, &sk.ints), Opt::Min(..) | Opt::Empty))
    })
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
            .filter(|&e| !sk.edge_polys(e).is_empty())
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
        .filter(|&k| !sk.polys(r, &sk.modes[n].stays[k]).is_empty())
        .collect()
}

/// A declared dwell measure proved (or not) from the mode's affine flow;
/// `None` when no measure is declared.
fn dwell_measure<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, n: NodeIndex) -> Option<Check> {
    let aut = sk.aut;
    let Dwell::Measure { c, rate } = &aut.discrete.dwell[n.index()] else {
        return None;
    };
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
    // d(c·x) = c·(A x + b) per unit of time, or c·((A - I) x + b) per step.
    let dim = flow.b.len();
    let mut grad: Vec<f64> = (0..dim)
        .map(|j| (0..dim).map(|i| c[i] * flow.a[i][j]).sum())
        .collect();
    if !flow.continuous {
        for (g, ci) in grad.iter_mut().zip(c) {
            *g -= ci;
        }
    }
    let k0: f64 = c.iter().zip(&flow.b).map(|(ci, bi)| ci * bi).sum();
    let mut least = f64::INFINITY;
    let mut greatest_rate = f64::NEG_INFINITY;
    let mut exact_regions = true;
    for k in live_stays(sk, n.index()) {
        for linear in &sk.modes[n.index()].stay_linear[k] {
            let opaque = sk.modes[n.index()].stay_witness[k].keys().any(|a| {
                aut.atom(a)
                    .is_some_and(|v| matches!(v.kind, crate::automaton::AtomKind::Opaque))
                    && aut.var_atom_constraint(a).is_none()
            });
            exact_regions &= !opaque;
            let solve = |obj: &[f64], sign: f64| -> Result<(f64, Vec<f64>), String> {
                let mut p = ConvexProblem::new(dim);
                let mut build = || -> Result<(), crate::solver::SolverError> {
                    for &(a, v) in linear {
                        if let crate::automaton::AtomSem::Linear(lc) = &aut.atoms[a as usize].sem {
                            let row: Vec<(usize, f64)> =
                                lc.a.iter()
                                    .copied()
                                    .enumerate()
                                    .filter(|t| t.1 != 0.0)
                                    .collect();
                            let neg: Vec<(usize, f64)> =
                                row.iter().map(|&(i, x)| (i, -x)).collect();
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
                    }
                    for (i, &o) in obj.iter().enumerate() {
                        p.add_linear(i, sign * o)?;
                    }
                    Ok(())
                };
                build().map_err(|e| e.to_string())?;
                let s = p.solve().map_err(|e| e.to_string())?;
                match s.status {
                    SolveStatus::Unbounded => Ok((f64::NEG_INFINITY, Vec::new())),
                    SolveStatus::Infeasible => Ok((f64::INFINITY, Vec::new())),
                    st if st.is_solved() => Ok((s.objective, s.x)),
                    st => Err(format!("LP status {st:?}")),
                }
            };
            match solve(&grad, -1.0) {
                Ok((neg_max, at)) => {
                    let max_rate = -neg_max + k0;
                    if max_rate > -rate + TOL {
                        let verdict = if exact_regions {
                            Verdict::Fail
                        } else {
                            Verdict::Unverified
                        };
                        let mut ch = check(
                            CheckKind::Dwell,
                            subject,
                            verdict,
                            format!(
                                "the measure does not decrease by {rate} where the mode stays: its rate reaches {}",
                                if max_rate.is_finite() {
                                    max_rate.to_string()
                                } else {
                                    "+inf".into()
                                }
                            ),
                        );
                        if !at.is_empty() {
                            ch.witnesses.push(Witness::Stay {
                                mode: q.to_string(),
                                assignment: sk.modes[n.index()].stay_witness[k].clone(),
                                at: at
                                    .iter()
                                    .enumerate()
                                    .map(|(i, x)| (format!("x{i}"), *x))
                                    .collect(),
                                path: Vec::new(),
                            });
                        }
                        return Some(ch);
                    }
                    greatest_rate = greatest_rate.max(max_rate);
                }
                Err(r) => {
                    return Some(check(
                        CheckKind::Dwell,
                        subject,
                        Verdict::Unverified,
                        format!("the LP did not decide: {r}"),
                    ));
                }
            }
            match solve(c, 1.0) {
                Ok((m, _)) if m == f64::NEG_INFINITY => {
                    return Some(check(
                        CheckKind::Dwell,
                        subject,
                        if exact_regions {
                            Verdict::Fail
                        } else {
                            Verdict::Unverified
                        },
                        "the measure is not bounded below where the mode stays".into(),
                    ));
                }
                Ok((m, _)) => least = least.min(m),
                Err(r) => {
                    return Some(check(
                        CheckKind::Dwell,
                        subject,
                        Verdict::Unverified,
                        format!("the LP did not decide: {r}"),
                    ));
                }
            }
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
            "the measure decreases by at least {} {unit} and is at least {least} where the mode stays: each visit is finite",
            -greatest_rate.max(f64::MIN)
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
        if b.edges.iter().any(|&e| !sk.edge_polys(e).is_empty()) {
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
            .any(|l| !sk.polys(r, l).is_empty())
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
