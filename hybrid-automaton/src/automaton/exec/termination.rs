//! Why a run ended: [`Termination`], with every mode, edge, variable,
//! variant and budget by its typed ID, and printed with their names by
//! [`Termination::text`].

use crate::automaton::{BudgetId, EdgeId, HybridAutomaton, Mode, VarId, VariantId};
use serde::{Serialize, Serializer};
use std::fmt::Display;

pub(super) fn display<Q: Display, S: Serializer>(q: &Q, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(q)
}

/// Why a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", bound(serialize = "Q: Display"))]
pub enum Termination<Q> {
    /// A terminal (absorbing) mode was reached.
    Terminal(#[serde(serialize_with = "display")] Q),
    /// [`Limits::max_steps`](super::Limits::max_steps) flow steps were taken.
    StepBudget,
    /// [`Limits::max_jumps`](super::Limits::max_jumps) jumps were taken and another edge was enabled:
    /// how a Zeno execution ends.
    JumpBudget,
    /// The mode's flow could not continue (its own [`Step::Blocked`](crate::automaton::Step::Blocked), a
    /// `dt` that is not finite and non-negative, non-finite reals in an ODE
    /// mode, a state whose number of reals does not fit the linear atoms,
    /// or a start mode that is not a mode of the automaton).
    Blocked {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// Why.
        reason: String,
    },
    /// The state was outside the mode's invariant: on entry (`entry`: at
    /// the start of the run or after a jump's reset), or after a flow step
    /// at which no edge was enabled.
    InvariantViolated {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// `true` when it happened on entering the mode.
        entry: bool,
    },
    /// The model's declared horizon was reached (see
    /// [`Ending::Horizon`](crate::automaton::Ending::Horizon)).
    Horizon,
    /// No edge was enabled and the mode's stay condition was false.
    NoEdgeEnabled {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
    },
    /// Several edges were enabled and no priority separated them (only
    /// detected with the monitor on).
    Overlap {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// The enabled edges that tie at the highest priority.
        edges: Vec<EdgeId>,
    },
    /// A declared variant did not strictly decrease, or left `[0, ∞)`.
    VariantViolated {
        /// The variant.
        variant: VariantId,
        /// The edge whose traversal was checked.
        edge: EdgeId,
        /// The previous reading, if there was one.
        previous: Option<f64>,
        /// The reading now.
        value: f64,
    },
    /// Taking the enabled edge would exceed a declared budget.
    BudgetExceeded {
        /// The budget.
        budget: BudgetId,
    },
    /// A visit of `mode` used its declared dwell budget (`steps` flow steps)
    /// and no edge was enabled: the run stops instead of staying.
    DwellBudget {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// Flow steps taken in the visit.
        steps: u64,
    },
    /// A flow changed a declared variable, which only jumps may change
    /// (monitor only).
    FlowChangedVariable {
        /// The mode whose flow changed it.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// The variable.
        variable: VarId,
        /// Its value when the mode was entered.
        entry: f64,
        /// Its value before the jump out.
        now: f64,
    },
    /// After a jump, a declared variable's value in the state differs from
    /// the edge's declared update (monitor only).
    UpdateMismatch {
        /// The edge.
        edge: EdgeId,
        /// The variable.
        variable: VarId,
        /// The declared update's result.
        expected: f64,
        /// The state's value.
        found: f64,
    },
    /// A declared variable is outside its bounds, or at the start outside
    /// its initial range (monitor only).
    VariableOutOfBounds {
        /// The variable.
        variable: VarId,
        /// Its value.
        value: f64,
        /// The bounds (or the initial range).
        bounds: [f64; 2],
        /// The edge after which it was found (`None`: at the start).
        after: Option<EdgeId>,
    },
}

impl<Q> Termination<Q> {
    /// `true` for [`Termination::Terminal`].
    pub fn is_terminal(&self) -> bool {
        matches!(self, Termination::Terminal(_))
    }
}

impl<Q: Copy> Termination<Q> {
    /// The same ending with each mode replaced by `f` of it (e.g. by its
    /// [`ModeId`](crate::automaton::ModeId)).
    pub fn map_modes<R>(&self, f: impl Fn(Q) -> R) -> Termination<R> {
        match self {
            Termination::Terminal(q) => Termination::Terminal(f(*q)),
            Termination::StepBudget => Termination::StepBudget,
            Termination::JumpBudget => Termination::JumpBudget,
            Termination::Blocked { mode, reason } => Termination::Blocked {
                mode: f(*mode),
                reason: reason.clone(),
            },
            Termination::InvariantViolated { mode, entry } => Termination::InvariantViolated {
                mode: f(*mode),
                entry: *entry,
            },
            Termination::Horizon => Termination::Horizon,
            Termination::NoEdgeEnabled { mode } => Termination::NoEdgeEnabled { mode: f(*mode) },
            Termination::Overlap { mode, edges } => Termination::Overlap {
                mode: f(*mode),
                edges: edges.clone(),
            },
            Termination::VariantViolated {
                variant,
                edge,
                previous,
                value,
            } => Termination::VariantViolated {
                variant: *variant,
                edge: *edge,
                previous: *previous,
                value: *value,
            },
            Termination::BudgetExceeded { budget } => {
                Termination::BudgetExceeded { budget: *budget }
            }
            Termination::DwellBudget { mode, steps } => Termination::DwellBudget {
                mode: f(*mode),
                steps: *steps,
            },
            Termination::FlowChangedVariable {
                mode,
                variable,
                entry,
                now,
            } => Termination::FlowChangedVariable {
                mode: f(*mode),
                variable: *variable,
                entry: *entry,
                now: *now,
            },
            Termination::UpdateMismatch {
                edge,
                variable,
                expected,
                found,
            } => Termination::UpdateMismatch {
                edge: *edge,
                variable: *variable,
                expected: *expected,
                found: *found,
            },
            Termination::VariableOutOfBounds {
                variable,
                value,
                bounds,
                after,
            } => Termination::VariableOutOfBounds {
                variable: *variable,
                value: *value,
                bounds: *bounds,
                after: *after,
            },
        }
    }
}

impl<Q: Mode> Termination<Q> {
    /// The ending in words, every mode, edge, variable, variant and budget
    /// by its name in `aut` (the automaton the run was of).
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::automaton::{Edge, Executor, HybridAutomaton, Step};
    ///
    /// let aut = HybridAutomaton::<&str, [f64; 1]>::builder("count")
    ///     .variables(&["n"])
    ///     .mode("count", |x: &mut [f64; 1]| {
    ///         x[0] += 1.0;
    ///         Step::Advanced { dt: 1.0 }
    ///     })
    ///     .terminal("done")
    ///     .initial("count")
    ///     .linear("THREE", "n >= 3")
    ///     .edge(Edge::new("stop", "count", "done").guard("THREE".parse().unwrap()))
    ///     .build()
    ///     .unwrap();
    /// let run = Executor::new(&aut).run("count", [0.0], |x| x[0]);
    /// assert_eq!(run.termination.text(&aut), "reached terminal mode `done`");
    /// ```
    pub fn text<X>(&self, aut: &HybridAutomaton<Q, X>) -> String {
        let mode = |q: &Q| aut.name_of(*q);
        let edge = |e: &EdgeId| {
            aut.edge_label(*e)
                .map_or_else(|| e.to_string(), str::to_string)
        };
        let var = |v: &VarId| {
            aut.var_name(*v)
                .map_or_else(|| v.to_string(), str::to_string)
        };
        match self {
            Termination::Terminal(q) => format!("reached terminal mode `{}`", mode(q)),
            Termination::StepBudget => "step budget exhausted".to_string(),
            Termination::JumpBudget => "jump budget exhausted (Zeno guard)".to_string(),
            Termination::Blocked { mode: q, reason } => {
                format!("blocked in `{}`: {reason}", mode(q))
            }
            Termination::InvariantViolated {
                mode: q,
                entry: true,
            } => {
                format!("entered `{}` outside its invariant", mode(q))
            }
            Termination::InvariantViolated {
                mode: q,
                entry: false,
            } => {
                format!("left the invariant of `{}` with no edge enabled", mode(q))
            }
            Termination::Horizon => "horizon reached".to_string(),
            Termination::NoEdgeEnabled { mode: q } => {
                format!("no edge enabled in `{}` and it may not stay", mode(q))
            }
            Termination::Overlap { mode: q, edges } => format!(
                "edges {} overlap in `{}`",
                edges.iter().map(edge).collect::<Vec<_>>().join(", "),
                mode(q)
            ),
            Termination::VariantViolated {
                variant,
                edge: e,
                previous,
                value,
            } => {
                let name = aut
                    .variant_name(*variant)
                    .map_or_else(|| variant.to_string(), str::to_string);
                match previous {
                    Some(p) => format!(
                        "variant `{name}` went from {p} to {value} on edge `{}`",
                        edge(e)
                    ),
                    None => format!("variant `{name}` read {value} on edge `{}`", edge(e)),
                }
            }
            Termination::BudgetExceeded { budget } => format!(
                "budget `{}` exceeded",
                aut.budget_name(*budget)
                    .map_or_else(|| budget.to_string(), str::to_string)
            ),
            Termination::DwellBudget { mode: q, steps } => format!(
                "the step budget of `{}` ended the run after {steps} steps in one visit",
                mode(q)
            ),
            Termination::FlowChangedVariable {
                mode: q,
                variable,
                entry,
                now,
            } => format!(
                "the flow of `{}` changed variable `{}` from {entry} to {now}",
                mode(q),
                var(variable)
            ),
            Termination::UpdateMismatch {
                edge: e,
                variable,
                expected,
                found,
            } => format!(
                "after edge `{}`, variable `{}` is {found} but the declared update gives {expected}",
                edge(e),
                var(variable)
            ),
            Termination::VariableOutOfBounds {
                variable,
                value,
                bounds,
                after,
            } => {
                let at = match after {
                    None => "the start".to_string(),
                    Some(e) => format!("after edge `{}`", edge(e)),
                };
                format!(
                    "variable `{}` = {value} is outside [{}, {}] at {at}",
                    var(variable),
                    bounds[0],
                    bounds[1]
                )
            }
        }
    }
}
