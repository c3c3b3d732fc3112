//! Checks of the graph `(Q, E)`: reachability, terminal modes, coverage.
//! Livelocks, which need the discrete variables, are in `termination`.

use super::report::Named;
use super::{Check, CheckKind, Ids, Subject, Verdict, Witness};
use crate::automaton::{EdgeCount, EdgeId, HybridAutomaton, Mode, ModeId};
use petgraph::graph::NodeIndex;
use petgraph::visit::{Bfs, Reversed};
use std::collections::{BTreeMap, HashSet};

/// The modes `nodes`, by name and by typed ID.
fn modes_witness<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, nodes: &[NodeIndex]) -> Witness {
    Witness::Modes {
        modes: nodes.iter().map(|&n| aut.graph[n].name.clone()).collect(),
        ids: Ids::modes(nodes.iter().map(|n| ModeId { index: n.index() }).collect()),
    }
}

fn check(kind: CheckKind, subject: Named, verdict: Verdict, summary: String) -> Check {
    Check::of(kind, subject, verdict, summary)
}

/// Every mode is reachable from an initial mode (witness: the modes that
/// are not).
pub fn reachability<Q: Mode, X>(aut: &HybridAutomaton<Q, X>) -> Check {
    let g = &aut.graph;
    let mut seen = HashSet::new();
    for start in g.node_indices().filter(|&n| g[n].initial) {
        let mut bfs = Bfs::new(g, start);
        while let Some(n) = bfs.next(g) {
            seen.insert(n);
        }
    }
    let missing: Vec<NodeIndex> = g.node_indices().filter(|n| !seen.contains(n)).collect();
    if missing.is_empty() {
        check(
            CheckKind::Reachability,
            Named::new(Subject::Graph, aut),
            Verdict::Pass,
            "every mode is reachable from an initial mode".into(),
        )
    } else {
        let mut c = check(
            CheckKind::Reachability,
            Named::new(Subject::Graph, aut),
            Verdict::Fail,
            format!(
                "{} mode(s) cannot be reached from an initial mode",
                missing.len()
            ),
        );
        c.witnesses.push(modes_witness(aut, &missing));
        c
    }
}

/// Every mode can reach a terminal mode (witness: the modes that cannot).
/// A model declared to run forever or to a horizon
/// ([`Ending`](crate::automaton::Ending)) passes: it need not end in one.
pub fn terminal_reachability<Q: Mode, X>(aut: &HybridAutomaton<Q, X>) -> Check {
    let g = &aut.graph;
    let rev = Reversed(g);
    let mut seen = HashSet::new();
    for end in g.node_indices().filter(|&n| aut.is_terminal(g[n].q)) {
        let mut bfs = Bfs::new(rev, end);
        while let Some(n) = bfs.next(rev) {
            seen.insert(n);
        }
    }
    let stuck: Vec<NodeIndex> = g.node_indices().filter(|n| !seen.contains(n)).collect();
    let ending = aut.ending();
    if ending.cycles() {
        let summary = if stuck.is_empty() {
            format!("the model {ending}; every mode can reach a terminal mode all the same")
        } else {
            format!(
                "the model {ending}: a terminal mode is not required ({} mode(s) cannot reach one)",
                stuck.len()
            )
        };
        return check(
            CheckKind::TerminalReachability,
            Named::new(Subject::Graph, aut),
            Verdict::Pass,
            summary,
        );
    }
    if stuck.is_empty() {
        check(
            CheckKind::TerminalReachability,
            Named::new(Subject::Graph, aut),
            Verdict::Pass,
            "every mode can reach a terminal mode".into(),
        )
    } else {
        let summary = if aut.terminal_modes().next().is_none() {
            "the automaton has no terminal mode".to_string()
        } else {
            format!("{} mode(s) cannot reach a terminal mode", stuck.len())
        };
        let mut c = check(
            CheckKind::TerminalReachability,
            Named::new(Subject::Graph, aut),
            Verdict::Fail,
            summary,
        );
        c.witnesses.push(modes_witness(aut, &stuck));
        c
    }
}

/// Terminal modes have no outgoing edge. The builder already rejects such
/// edges, so this passes for every built automaton; it is listed so that the
/// report states the property.
pub fn terminal_absorbing<Q: Mode, X>(aut: &HybridAutomaton<Q, X>) -> Check {
    let g = &aut.graph;
    let leaking: Vec<NodeIndex> = g
        .node_indices()
        .filter(|&n| aut.is_terminal(g[n].q) && g.edges(n).next().is_some())
        .collect();
    let terminals: Vec<String> = aut.terminal_modes().map(|q| aut.name_of(q)).collect();
    if leaking.is_empty() {
        let summary = if terminals.is_empty() {
            "there is no terminal mode".to_string()
        } else {
            format!("{} have no outgoing edge", terminals.join(", "))
        };
        check(
            CheckKind::TerminalAbsorbing,
            Named::new(Subject::Graph, aut),
            Verdict::Pass,
            summary,
        )
    } else {
        let mut c = check(
            CheckKind::TerminalAbsorbing,
            Named::new(Subject::Graph, aut),
            Verdict::Fail,
            "terminal modes with outgoing edges".into(),
        );
        c.witnesses.push(modes_witness(aut, &leaking));
        c
    }
}

/// Which edges the given runs never took (`Run::edge_counts` of each run).
pub fn edge_coverage<'c, Q: Mode, X>(
    aut: &HybridAutomaton<Q, X>,
    runs: impl IntoIterator<Item = &'c [EdgeCount]>,
) -> Check {
    let mut map = BTreeMap::new();
    for counts in runs {
        for c in counts {
            *map.entry(c.edge).or_insert(0) += c.count;
        }
    }
    coverage_of(aut, &map)
}

pub(crate) fn coverage_of<Q: Mode, X>(
    aut: &HybridAutomaton<Q, X>,
    counts: &BTreeMap<EdgeId, u64>,
) -> Check {
    let (untaken, ids): (Vec<String>, Vec<EdgeId>) = aut
        .edges()
        .filter(|e| counts.get(&e.id).copied().unwrap_or(0) == 0)
        .map(|e| (e.label.to_string(), e.id))
        .unzip();
    let total = aut.edges().count();
    if untaken.is_empty() {
        check(
            CheckKind::Coverage,
            Named::new(Subject::Runs, aut),
            Verdict::Pass,
            format!("all {total} edges were taken"),
        )
    } else {
        let mut c = check(
            CheckKind::Coverage,
            Named::new(Subject::Runs, aut),
            Verdict::Fail,
            format!("{} of {total} edges were never taken", untaken.len()),
        );
        c.witnesses.push(Witness::Untaken {
            edges: untaken,
            ids: Ids::edges(ids),
        });
        c
    }
}
