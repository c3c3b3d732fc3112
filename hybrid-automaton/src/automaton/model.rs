//! The automaton `H = (Q, X, f, I, E, G, R)`: its type and what can be
//! asked of it.
//!
//! Modes are the nodes and edges the arcs of a `petgraph` graph; each edge
//! is one record (label, guard, reset, priority). Guards are compiled at
//! build time to expressions over atom indices, so that running the
//! automaton does no name look-up.

use super::atom::{AtomId, AtomKind, AtomView};
use super::guard::Guard;
pub use super::ids::EdgeId;
use super::ids::{BudgetId, ModeId, RelationId, VarId, VariantId};
use super::invariant::Ending;
use super::records::{
    AtomRec, AtomSem, BudgetRec, EdgeRec, FlowKind, ModeKind, ModeRec, RealAccess, RelationRec,
    VariantRec,
};
use petgraph::graph::{DiGraph, EdgeIndex, NodeIndex};
use std::collections::BTreeMap;
use std::fmt::{self, Debug};
use std::hash::Hash;

/// A discrete state (mode) type: a user enum, usually. Blanket-implemented.
pub trait Mode: Copy + Eq + Ord + Hash + Debug + Send + Sync + 'static {}
impl<T: Copy + Eq + Ord + Hash + Debug + Send + Sync + 'static> Mode for T {}

/// A read-only view of one edge `(q_i, q_j)` with its guard and reset.
///
/// The fields are public; methods of the same names return them too.
#[derive(Debug, Clone, Copy)]
pub struct EdgeView<'a, Q> {
    /// Its index.
    pub id: EdgeId,
    /// Its label (unique in the automaton).
    pub label: &'a str,
    /// Source mode.
    pub source: Q,
    /// Target mode.
    pub target: Q,
    /// Guard `g(q_i, q_j)`.
    pub guard: &'a Guard,
    /// Name of the reset `r(q_i, q_j, x)`.
    pub reset: &'a str,
    /// What the verifier can read of the reset.
    pub reset_kind: super::ResetKind,
    /// Priority (larger wins), if declared.
    pub priority: Option<i32>,
}

impl<'a, Q: Copy> EdgeView<'a, Q> {
    /// Its index.
    pub fn id(&self) -> EdgeId {
        self.id
    }
    /// Its label.
    pub fn label(&self) -> &'a str {
        self.label
    }
    /// Source mode.
    pub fn source(&self) -> Q {
        self.source
    }
    /// Target mode.
    pub fn target(&self) -> Q {
        self.target
    }
    /// Guard.
    pub fn guard(&self) -> &'a Guard {
        self.guard
    }
    /// Name of the reset.
    pub fn reset(&self) -> &'a str {
        self.reset
    }
    /// Priority, if declared.
    pub fn priority(&self) -> Option<i32> {
        self.priority
    }
}

/// A hybrid automaton `H = (Q, X, f, I, E, G, R)`: modes
/// `Q` with their flows `f`, initial modes `I`, edges `E` with guards `G`
/// and resets `R`, over a continuous state `X`. Built with
/// [`HybridAutomaton::builder`]; a value of this type is a valid model.
///
/// It is `Send + Sync`: many threads may run it at once through
/// [`Executor`](super::Executor)s sharing one `&HybridAutomaton`.
pub struct HybridAutomaton<Q, X> {
    pub(crate) name: String,
    pub(crate) graph: DiGraph<ModeRec<Q, X>, EdgeRec<X>>,
    pub(crate) node_of: BTreeMap<Q, NodeIndex>,
    pub(crate) atoms: Vec<AtomRec<X>>,
    pub(crate) relations: Vec<RelationRec>,
    pub(crate) variants: Vec<VariantRec<X>>,
    pub(crate) budgets: Vec<BudgetRec>,
    pub(crate) reals: Option<RealAccess<X>>,
    /// Number of reals the linear atoms expect, if there are any.
    pub(crate) dimension: Option<usize>,
    /// Names of the reals (declared, from the type, or `x0 …`).
    pub(crate) variables: Vec<String>,
    /// How runs are meant to end.
    pub(crate) ending: Ending,
    /// Declared intended zero-time cycles and stops that end a run.
    pub(crate) time: super::invariant::TimeDecl<Q>,
    /// Declared variables, their updates, dwell bounds, affine flows.
    pub(crate) discrete: super::discrete::Discrete<X>,
}

impl<Q: Mode, X> HybridAutomaton<Q, X> {
    /// Its name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The name of mode `q` ([`Builder::named`](super::Builder::named), else its
    /// `Debug` text); `None` when `q` is not a mode of this automaton.
    pub fn mode_name(&self, q: Q) -> Option<&str> {
        self.node_of.get(&q).map(|&n| self.graph[n].name.as_str())
    }

    /// The typed ID of mode `q` (its position in declaration order);
    /// `None` when `q` is not a mode of this automaton.
    pub fn mode_id(&self, q: Q) -> Option<ModeId> {
        self.node_of.get(&q).map(|&n| ModeId { index: n.index() })
    }

    /// The mode whose ID is `id`, if this automaton has one.
    pub fn mode_at(&self, id: ModeId) -> Option<Q> {
        self.graph
            .node_weight(NodeIndex::new(id.index))
            .map(|m| m.q)
    }

    /// The label of edge `id`, if this automaton has one.
    pub fn edge_label(&self, id: EdgeId) -> Option<&str> {
        self.graph
            .edge_weight(EdgeIndex::new(id.index()))
            .map(|e| e.label.as_str())
    }

    /// The declared variable called `name`, if there is one.
    pub fn var_id(&self, name: &str) -> Option<VarId> {
        self.discrete
            .vars
            .iter()
            .position(|r| r.name == name)
            .map(VarId::new)
    }

    /// The name of declared variable `v`, if this automaton has one.
    pub fn var_name(&self, v: VarId) -> Option<&str> {
        self.discrete.vars.get(v.index()).map(|r| r.name.as_str())
    }

    /// The declared variant called `name`, if there is one.
    pub fn variant_id(&self, name: &str) -> Option<VariantId> {
        self.variants
            .iter()
            .position(|r| r.name == name)
            .map(VariantId::new)
    }

    /// The declared budget called `name`, if there is one.
    pub fn budget_id(&self, name: &str) -> Option<BudgetId> {
        self.budgets
            .iter()
            .position(|r| r.name == name)
            .map(BudgetId::new)
    }

    /// The name of declared relation `r`, if this automaton has one.
    pub fn relation_name(&self, r: RelationId) -> Option<&str> {
        self.relations.get(r.index()).map(|r| r.name.as_str())
    }

    /// The name of declared variant `w`, if this automaton has one.
    pub fn variant_name(&self, w: VariantId) -> Option<&str> {
        self.variants.get(w.index()).map(|r| r.name.as_str())
    }

    /// The name of declared budget `b`, if this automaton has one.
    pub fn budget_name(&self, b: BudgetId) -> Option<&str> {
        self.budgets.get(b.index()).map(|r| r.name.as_str())
    }

    /// [`mode_name`](Self::mode_name), or the `Debug` text of a mode that
    /// is not one of this automaton's (for an error about it).
    pub(crate) fn name_of(&self, q: Q) -> String {
        self.mode_name(q)
            .map_or_else(|| super::builder::debug_name(q), str::to_string)
    }

    /// The modes, in declaration order.
    pub fn modes(&self) -> impl Iterator<Item = Q> + '_ {
        self.graph.node_weights().map(|m| m.q)
    }

    /// The initial modes `I`, in declaration order.
    pub fn initial_modes(&self) -> impl Iterator<Item = Q> + '_ {
        self.graph.node_weights().filter(|m| m.initial).map(|m| m.q)
    }

    /// The terminal (absorbing) modes, in declaration order.
    pub fn terminal_modes(&self) -> impl Iterator<Item = Q> + '_ {
        self.graph
            .node_weights()
            .filter(|m| matches!(m.kind, ModeKind::Terminal))
            .map(|m| m.q)
    }

    /// `true` when `q` is a mode of the automaton.
    pub fn contains(&self, q: Q) -> bool {
        self.node_of.contains_key(&q)
    }

    /// `true` when `q` is a terminal mode.
    pub fn is_terminal(&self, q: Q) -> bool {
        self.mode_rec(q)
            .is_some_and(|m| matches!(m.kind, ModeKind::Terminal))
    }

    /// `true` when `q` is an initial mode.
    pub fn is_initial(&self, q: Q) -> bool {
        self.mode_rec(q).is_some_and(|m| m.initial)
    }

    /// The kind of flow of `q` (`None` for an unknown mode).
    pub fn flow_kind(&self, q: Q) -> Option<FlowKind> {
        self.mode_rec(q).map(|m| m.flow_kind())
    }

    /// The condition under which `q` may keep flowing (`true` unless
    /// declared with [`Builder::stay`](super::Builder::stay)); `None` for an unknown mode.
    pub fn stay_guard(&self, q: Q) -> Option<&Guard> {
        self.mode_rec(q).map(|m| &m.stay)
    }

    /// The edges, in declaration order.
    pub fn edges(&self) -> impl Iterator<Item = EdgeView<'_, Q>> {
        (0..self.graph.edge_count()).map(|i| self.edge_view(i as u32))
    }

    /// The edge labelled `label`.
    pub fn edge(&self, label: &str) -> Option<EdgeView<'_, Q>> {
        self.edges().find(|e| e.label == label)
    }

    /// The edge `id`, if this automaton has one.
    pub fn edge_at(&self, id: EdgeId) -> Option<EdgeView<'_, Q>> {
        (id.index() < self.graph.edge_count()).then(|| self.edge_view(id.0))
    }

    /// The edges out of `q`, highest priority first, then in declaration order.
    pub fn edges_from(&self, q: Q) -> impl Iterator<Item = EdgeView<'_, Q>> {
        self.mode_rec(q)
            .map(|m| m.out.as_slice())
            .unwrap_or(&[])
            .iter()
            .map(|&e| self.edge_view(e))
    }

    /// The atom names, in declaration order.
    pub fn atom_names(&self) -> impl Iterator<Item = &str> {
        self.atoms.iter().map(|a| a.name.as_str())
    }

    /// The atoms, in declaration order.
    pub fn atoms(&self) -> impl Iterator<Item = AtomView<'_>> {
        (0..self.atoms.len()).map(|i| self.atom_view(i))
    }

    /// The atom called `name`.
    pub fn atom(&self, name: &str) -> Option<AtomView<'_>> {
        self.atom_index(name).map(|i| self.atom_view(i))
    }

    /// The declared relations: name and the guard that always holds.
    pub fn relations(&self) -> impl Iterator<Item = (&str, &Guard)> {
        self.relations.iter().map(|r| (r.name.as_str(), &r.holds))
    }

    /// The declared variants: name and edge labels.
    pub fn variants(&self) -> impl Iterator<Item = (&str, Vec<&str>)> {
        self.variants
            .iter()
            .map(|v| (v.name.as_str(), self.labels(&v.edges)))
    }

    /// The declared budgets: name, edge labels and the bound on traversals.
    pub fn budgets(&self) -> impl Iterator<Item = (&str, Vec<&str>, u64)> {
        self.budgets
            .iter()
            .map(|b| (b.name.as_str(), self.labels(&b.edges), b.max))
    }

    /// Number of reals the linear atoms constrain, if there are linear atoms.
    pub fn dimension(&self) -> Option<usize> {
        self.dimension
    }

    /// The truth of atom `name` in state `x` (`None` for an unknown atom, or a
    /// linear atom whose state has the wrong number of reals).
    pub fn holds(&self, name: &str, x: &X) -> Option<bool> {
        let i = self.atom_index(name)?;
        let mut reals = Vec::new();
        self.atom_value(i, x, &mut reals)
    }

    /// The truth of `guard` in state `x` (`None` when an atom is unknown or
    /// cannot be evaluated on `x`). The reference for what the executor does.
    pub fn eval_guard(&self, guard: &Guard, x: &X) -> Option<bool> {
        let mut ok = true;
        let v = guard.eval(&mut |name| match self.holds(name, x) {
            Some(v) => v,
            None => {
                ok = false;
                false
            }
        });
        ok.then_some(v)
    }

    pub(crate) fn atom_index(&self, name: &str) -> Option<usize> {
        self.atoms.iter().position(|a| a.name == name)
    }

    /// Evaluates atom `i` on `x`, with `reals` as scratch.
    pub(crate) fn atom_value(&self, i: usize, x: &X, reals: &mut Vec<f64>) -> Option<bool> {
        match &self.atoms.get(i)?.sem {
            AtomSem::Opaque(p) => Some(p(x)),
            AtomSem::Linear(c) => {
                let access = self.reals?;
                (access.get)(x, reals);
                (reals.len() == c.a.len()).then(|| c.holds(reals))
            }
        }
    }

    pub(crate) fn mode_rec(&self, q: Q) -> Option<&ModeRec<Q, X>> {
        self.node_of.get(&q).map(|&n| &self.graph[n])
    }

    pub(crate) fn edge_rec(&self, e: u32) -> &EdgeRec<X> {
        &self.graph[EdgeIndex::new(e as usize)]
    }

    pub(crate) fn edge_ends(&self, e: u32) -> (Q, Q) {
        let (s, t) = self
            .graph
            .edge_endpoints(EdgeIndex::new(e as usize))
            .expect("edge ids are graph edge indices");
        (self.graph[s].q, self.graph[t].q)
    }

    fn labels(&self, edges: &[u32]) -> Vec<&str> {
        edges
            .iter()
            .map(|&e| self.edge_rec(e).label.as_str())
            .collect()
    }

    fn edge_view(&self, e: u32) -> EdgeView<'_, Q> {
        let rec = self.edge_rec(e);
        let (source, target) = self.edge_ends(e);
        EdgeView {
            id: EdgeId(e),
            label: &rec.label,
            source,
            target,
            guard: &rec.guard,
            reset: rec.reset.name(),
            reset_kind: rec.reset.kind(),
            priority: rec.priority,
        }
    }

    fn atom_view(&self, i: usize) -> AtomView<'_> {
        let a = &self.atoms[i];
        AtomView {
            id: AtomId(i as u32),
            name: &a.name,
            reference: a.reference.as_deref(),
            meaning: &a.meaning,
            kind: match &a.sem {
                AtomSem::Opaque(_) => AtomKind::Opaque,
                AtomSem::Linear(c) => AtomKind::Linear(c),
            },
        }
    }
}

impl<Q, X> HybridAutomaton<Q, X> {
    /// The linear ones of `literals` (atom, wanted truth value) as their
    /// constraints; opaque atoms are left out.
    pub(crate) fn linear_of(
        &self,
        literals: &[(u32, bool)],
    ) -> Vec<(&super::LinearConstraint, bool)> {
        literals
            .iter()
            .filter_map(|&(a, want)| match &self.atoms[a as usize].sem {
                super::records::AtomSem::Linear(c) => Some((c, want)),
                super::records::AtomSem::Opaque(_) => None,
            })
            .collect()
    }
}

impl<Q: Mode, X> Debug for HybridAutomaton<Q, X> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("HybridAutomaton")
            .field("name", &self.name)
            .field("modes", &self.modes().collect::<Vec<_>>())
            .field(
                "edges",
                &self
                    .edges()
                    .map(|e| {
                        format!(
                            "{}: {} -> {} [{}]",
                            e.label,
                            self.name_of(e.source),
                            self.name_of(e.target),
                            e.guard
                        )
                    })
                    .collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}
