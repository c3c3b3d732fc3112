//! The evidence a check carries: its witness and how a concrete state realised it.

use super::witness::{Point, Violation};
use crate::automaton::{EdgeId, ModeId};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::{self, Debug};

/// Whether and how a symbolic witness was realised by a concrete state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "status")]
pub enum Concrete {
    /// The LP point realises it: every atom involved is linear, and the
    /// point (made exact, see [`Realisation::exact`]) satisfies each as the
    /// model evaluates it.
    Point,
    /// Every atom involved is linear, but no point was found that satisfies
    /// them all in exact arithmetic: the LP's word was not backed by a
    /// checked certificate (an undecided question).
    Inexact,
    /// A state drawn from the search strategies realises it (`Debug` text).
    Found {
        /// The state.
        state: String,
    },
    /// The search drew `cases` states and none realised it.
    NotFound {
        /// States drawn.
        cases: u32,
    },
    /// Opaque atoms are involved and no search strategy was given.
    NotSearched,
}

impl fmt::Display for Concrete {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Concrete::Point => f.write_str("realised by the LP point"),
            Concrete::Inexact => f.write_str("no point satisfies it as evaluated"),
            Concrete::Found { state } => write!(f, "realised by state {state}"),
            Concrete::NotFound { cases } => write!(f, "no state found in {cases} cases"),
            Concrete::NotSearched => f.write_str("not searched (no strategy given)"),
        }
    }
}

/// A truth assignment of atoms and what realises it.
///
/// Every point and state here was re-evaluated with the model's own
/// evaluation of its atoms before it was stored: `exact` says whether it
/// has the property it witnesses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Realisation {
    /// Truth value of each atom involved (`A'` is atom `A` after a jump).
    pub assignment: BTreeMap<String, bool>,
    /// The point of the state's reals, by variable name: the LP point (made
    /// exact where it could be), or the reals of the state found.
    pub point: Option<Point>,
    /// `true` when `point` (or the state found) was re-evaluated and has
    /// the property it is a witness of; `false` for a symbolic witness no
    /// state realised, and for an LP point that misses a constraint.
    pub exact: bool,
    /// For an inexact LP point: the constraint it misses by most.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violation: Option<Violation>,
    /// For an exact LP point: the rational point at which every linear
    /// literal was checked in exact arithmetic (`point` holds its nearest
    /// doubles), by variable name, each value a string such as `"1/3"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rational: Option<BTreeMap<String, String>>,
    /// Whether a concrete state realises the assignment.
    pub concrete: Concrete,
}

impl Realisation {
    /// `true` when a point or a state realises it.
    pub fn realised(&self) -> bool {
        self.exact && matches!(self.concrete, Concrete::Point | Concrete::Found { .. })
    }
}

impl fmt::Display for Realisation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lits: Vec<String> = self
            .assignment
            .iter()
            .map(|(a, v)| if *v { a.clone() } else { format!("!{a}") })
            .collect();
        write!(f, "{{{}}}", lits.join(", "))?;
        if let Some(p) = &self.point {
            write!(f, " at {p}")?;
        }
        write!(f, "; {}", self.concrete)?;
        if let Some(v) = &self.violation {
            write!(f, " (not exact: {v})")?;
        }
        Ok(())
    }
}

/// The typed IDs of the modes and edges a witness names: `mode_ids` in
/// the order of its `modes` (or its one `mode`), `edge_ids` in the order of
/// its `edges` (or its one `edge`). Flattened into the witness's JSON;
/// an empty list is left out.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Ids {
    /// The modes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mode_ids: Vec<ModeId>,
    /// The edges.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub edge_ids: Vec<EdgeId>,
}

impl Ids {
    /// The IDs of `modes` and of `edges`.
    pub fn new(modes: Vec<ModeId>, edges: Vec<EdgeId>) -> Ids {
        Ids {
            mode_ids: modes,
            edge_ids: edges,
        }
    }

    /// Edges only.
    pub fn edges(edges: Vec<EdgeId>) -> Ids {
        Ids::new(Vec::new(), edges)
    }

    /// Modes only.
    pub fn modes(modes: Vec<ModeId>) -> Ids {
        Ids::new(modes, Vec::new())
    }
}

/// Evidence attached to a check. Serialised with a `kind` tag; the
/// witnesses about states carry `edges` (the edges concerned), `point` (by
/// variable name) and `exact` at the top level; those that name modes or
/// edges carry their typed IDs too ([`Ids`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Witness {
    /// Modes that fail (or are involved in) the property.
    Modes {
        /// The modes.
        modes: Vec<String>,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// A set of modes and edges: a strongly connected set, or one cycle in it.
    Cycle {
        /// The modes.
        modes: Vec<String>,
        /// The edges.
        edges: Vec<String>,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// Two edges out of one mode whose guards both hold (within the mode's
    /// invariant).
    Overlap {
        /// The two edges.
        edges: Vec<String>,
        /// `true` when their priorities differ, so the executor takes one.
        resolved_by_priority: bool,
        /// Where they overlap.
        #[serde(flatten)]
        at: Realisation,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// A case, within the mode's invariant, in which no outgoing guard and
    /// not the stay condition holds.
    Gap {
        /// The mode's outgoing edges (none of which is enabled there).
        edges: Vec<String>,
        /// The case.
        #[serde(flatten)]
        at: Realisation,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// A case in which a relation is false.
    Counterexample {
        /// The case.
        #[serde(flatten)]
        at: Realisation,
    },
    /// A jump that lands outside the target's invariant: the state before
    /// (in the guard and the source invariant) and after the reset.
    Landing {
        /// The edge.
        edges: Vec<String>,
        /// The state before the jump.
        #[serde(flatten)]
        at: Realisation,
        /// The reals after the reset, by name (`None` when no state was
        /// found).
        after: Option<Point>,
        /// The state after the reset, when it was a drawn state (`Debug` text).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        after_state: Option<String>,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// An edge whose guard cannot hold within its source invariant.
    Dead {
        /// The edge.
        edges: Vec<String>,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// A state in which an edge's guard holds within its source invariant.
    Live {
        /// The edge.
        edges: Vec<String>,
        /// The state.
        #[serde(flatten)]
        at: Realisation,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// An atom of an edge's guard that is constant within the source
    /// invariant.
    Vacuous {
        /// The edge.
        edges: Vec<String>,
        /// The atom.
        atom: String,
        /// The value it always has there.
        value: bool,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// Edges that no run took.
    Untaken {
        /// The edges.
        edges: Vec<String>,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// A jump of the discrete skeleton: the declared variables before and
    /// after it, and how it is reached (empty when not confirmed).
    Jump {
        /// The edge.
        edge: String,
        /// Variables before the jump, by name.
        before: BTreeMap<String, f64>,
        /// Variables after the declared update, by name.
        after: BTreeMap<String, f64>,
        /// From an initial mode: `q1 -(q1->q2)->`, …, ending in the source.
        path: Vec<String>,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// An infinite run of the discrete skeleton: a path to a state, then a
    /// cycle back to it.
    Lasso {
        /// From an initial mode to the cycle's first state.
        prefix: Vec<String>,
        /// The cycle, move by move.
        cycle: Vec<String>,
        /// The variables on the cycle, by name.
        at: BTreeMap<String, f64>,
    },
    /// A cycle taken for ever at one instant: the state it starts from and
    /// comes back to.
    Zeno {
        /// The cycle's edges, in order.
        edges: Vec<String>,
        /// The state, by variable name.
        point: Point,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// A state where the flow of a mode leaves where it can flow with no
    /// edge enabled.
    Deadlock {
        /// The mode.
        mode: String,
        /// Its outgoing edges (none enabled there).
        edges: Vec<String>,
        /// The state, by variable name.
        point: Point,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
    /// A mode that can stay: the atoms where it does, and how it is reached.
    Stay {
        /// The mode.
        mode: String,
        /// Truth of the mode's atoms where it stays.
        assignment: BTreeMap<String, bool>,
        /// The declared variables there (or the reals of an LP point).
        at: BTreeMap<String, f64>,
        /// From an initial mode (empty when not confirmed).
        path: Vec<String>,
        /// Their typed IDs.
        #[serde(flatten)]
        ids: Ids,
    },
}

impl Witness {
    /// The state-level part of the witness, if it has one.
    pub fn realisation(&self) -> Option<&Realisation> {
        match self {
            Witness::Overlap { at, .. }
            | Witness::Gap { at, .. }
            | Witness::Counterexample { at }
            | Witness::Landing { at, .. }
            | Witness::Live { at, .. } => Some(at),
            _ => None,
        }
    }

    /// The typed IDs of the modes and edges the witness names, if it
    /// names any.
    pub fn ids(&self) -> Option<&Ids> {
        match self {
            Witness::Modes { ids, .. }
            | Witness::Cycle { ids, .. }
            | Witness::Overlap { ids, .. }
            | Witness::Gap { ids, .. }
            | Witness::Landing { ids, .. }
            | Witness::Dead { ids, .. }
            | Witness::Live { ids, .. }
            | Witness::Vacuous { ids, .. }
            | Witness::Untaken { ids, .. }
            | Witness::Jump { ids, .. }
            | Witness::Zeno { ids, .. }
            | Witness::Deadlock { ids, .. }
            | Witness::Stay { ids, .. } => Some(ids),
            Witness::Counterexample { .. } | Witness::Lasso { .. } => None,
        }
    }
}

fn values(v: &BTreeMap<String, f64>) -> String {
    v.iter()
        .map(|(k, x)| format!("{k} = {x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl fmt::Display for Witness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Witness::Modes { modes, .. } => write!(f, "modes {}", modes.join(", ")),
            Witness::Cycle { modes, edges, .. } => {
                write!(
                    f,
                    "modes {} via edges {}",
                    modes.join(", "),
                    edges.join(", ")
                )
            }
            Witness::Overlap {
                edges,
                resolved_by_priority,
                at,
                ..
            } => {
                write!(f, "edges {} both hold at {at}", edges.join(" and "))?;
                if *resolved_by_priority {
                    f.write_str(" (priorities differ)")?;
                }
                Ok(())
            }
            Witness::Gap { at, .. } => write!(f, "nothing holds at {at}"),
            Witness::Counterexample { at } => write!(f, "false at {at}"),
            Witness::Landing {
                edges,
                at,
                after,
                after_state,
                ..
            } => {
                write!(f, "edge {} from {at}", edges.join(", "))?;
                match (after, after_state) {
                    (Some(p), _) if !p.coordinates.is_empty() => write!(f, " lands at {p}"),
                    (_, Some(s)) => write!(f, " lands in state {s}"),
                    _ => Ok(()),
                }
            }
            Witness::Dead { edges, .. } => write!(f, "never enabled: {}", edges.join(", ")),
            Witness::Live { edges, at, .. } => {
                write!(f, "edge {} enabled at {at}", edges.join(", "))
            }
            Witness::Vacuous { atom, value, .. } => {
                write!(f, "atom `{atom}` is always {value} there")
            }
            Witness::Untaken { edges, .. } => write!(f, "never taken: {}", edges.join(", ")),
            Witness::Jump {
                edge,
                before,
                after,
                path,
                ..
            } => {
                write!(
                    f,
                    "edge {edge} from {{{}}} to {{{}}}",
                    values(before),
                    values(after)
                )?;
                if !path.is_empty() {
                    write!(f, ", reached by {}", path.join(" "))?;
                }
                Ok(())
            }
            Witness::Lasso { prefix, cycle, at } => write!(
                f,
                "run {} then for ever {} (at {{{}}})",
                prefix.join(" "),
                cycle.join(" "),
                values(at)
            ),
            Witness::Zeno { edges, point, .. } => write!(
                f,
                "from {point}, {} again and again at one instant",
                edges.join(" ")
            ),
            Witness::Deadlock {
                mode, edges, point, ..
            } => write!(
                f,
                "{mode} stops at {point}: its flow leaves with none of {} enabled",
                if edges.is_empty() {
                    "its edges (it has none)".to_string()
                } else {
                    edges.join(", ")
                }
            ),
            Witness::Stay {
                mode,
                assignment,
                at,
                path,
                ..
            } => {
                let lits: Vec<String> = assignment
                    .iter()
                    .map(|(a, v)| if *v { a.clone() } else { format!("!{a}") })
                    .collect();
                write!(f, "{mode} stays where {{{}}}", lits.join(", "))?;
                if !at.is_empty() {
                    write!(f, " at {{{}}}", values(at))?;
                }
                if !path.is_empty() {
                    write!(f, ", reached by {}", path.join(" "))?;
                }
                Ok(())
            }
        }
    }
}
