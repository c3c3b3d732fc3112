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

mod declared;
mod dwell;
mod exact;
mod livelock;
mod regions;
#[cfg(test)]
mod tests;

use super::report::Named;
use super::skeleton::{AbsState, Explored, Move, Skeleton};
use super::{Check, CheckKind, TerminationReport, Verdict, VerifyConfig};
use crate::automaton::{BudgetId, Dwell, HybridAutomaton, Mode, ModeId, VariantMeasure};
use declared::{bounds, variant};
use dwell::{dwell, dwell_by_flow, dwell_measure};
pub(crate) use exact::AskKey;
use exact::{
    Found, Lit, change_row, exact_affine, exact_after, exact_eq, exists, measure_row, on_edge,
    on_edge_by, takeable, taken_exactly, unit_row,
};
use livelock::livelocks_in;
use petgraph::graph::{EdgeIndex, NodeIndex};
use regions::{
    change_exceeds, live_stays, lower_bound, prove_regions, region_meets, round_down, round_up,
};
use std::cell::OnceCell;

/// What [`analyse`] returns: the checks and the statement.
pub(crate) struct Analysis {
    pub(crate) checks: Vec<Check>,
    pub(crate) report: TerminationReport,
    /// The report's `ends`, typed.
    pub(crate) ends: Vec<End>,
}

/// One way a run can end, by typed ID ([`TerminationReport::ends`] prints
/// them with [`End::text`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum End {
    /// In a terminal mode.
    Terminal(ModeId),
    /// By the dwell (step) budget of a mode.
    DwellBudget(ModeId),
    /// By a declared budget over edges.
    Budget(BudgetId),
    /// In a mode where no edge is enabled and the flow cannot continue.
    Stop(ModeId),
    /// In a mode where such a stop is declared an ending.
    DeclaredStop(ModeId),
}

impl End {
    pub(crate) fn text<Q: Mode, X>(self, aut: &HybridAutomaton<Q, X>) -> String {
        let name = |m: ModeId| aut.mode_at(m).map_or_else(String::new, |q| aut.name_of(q));
        match self {
            End::Terminal(m) => name(m),
            End::DwellBudget(m) => format!("the step budget of {}", name(m)),
            End::Budget(b) => format!("budget `{}`", aut.budget_name(b).unwrap_or_default()),
            End::Stop(m) => format!("a stop in {} with no edge enabled", name(m)),
            End::DeclaredStop(m) => format!("a declared stop in {}", name(m)),
        }
    }
}

fn check(kind: CheckKind, subject: Named, verdict: Verdict, summary: String) -> Check {
    Check::of(kind, subject, verdict, summary)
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
        p.push(self.sk.aut.name_of(self.mode_of(&ex.states[i])));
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
    let (report, ends) = statement(&sk, &checks);
    Analysis {
        checks,
        report,
        ends,
    }
}

/// How every run ends, from the checks.
fn statement<Q: Mode, X>(
    sk: &Skeleton<'_, Q, X>,
    checks: &[Check],
) -> (TerminationReport, Vec<End>) {
    let aut = sk.aut;
    let mut typed: Vec<End> = Vec::new();
    let mut notes = Vec::new();
    let id = |n: NodeIndex| ModeId { index: n.index() };
    for n in aut.graph.node_indices() {
        let q = aut.graph[n].q;
        if aut.is_terminal(q) && sk.region[n.index()].is_some() {
            typed.push(End::Terminal(id(n)));
        }
    }
    for n in aut.graph.node_indices() {
        let q = aut.graph[n].q;
        if let Dwell::Budget { max_steps } = aut.discrete.dwell[n.index()]
            && !live_stays(sk, n.index()).is_empty()
        {
            typed.push(End::DwellBudget(id(n)));
            notes.push(format!(
                "the step budget of {q} ({max_steps} steps per visit) ends a run whose visit of {q} reaches {max_steps} steps with no edge enabled",
                q = aut.name_of(q)
            ));
        }
    }
    for (i, b) in aut.budgets.iter().enumerate() {
        if b.edges.iter().any(|&e| takeable(sk, e)) {
            let labels: Vec<String> = b
                .edges
                .iter()
                .map(|&e| aut.edge_rec(e).label.clone())
                .collect();
            typed.push(End::Budget(BudgetId::new(i)));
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
            typed.push(End::Stop(id(n)));
        }
    }
    let ends: Vec<String> = typed.iter().map(|e| e.text(aut)).collect();
    notes.push(
        "the executor's own limits on steps and jumps (Limits) are outside the model and can end a run before any of these".to_string(),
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
    let report = TerminationReport {
        verdict,
        statement,
        ends,
        notes,
    };
    (report, typed)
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
