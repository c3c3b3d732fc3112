//! Why a run ended: [`Termination`], printed and mapped to mode names.

use serde::{Serialize, Serializer};
use std::fmt::{self, Display};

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
        edges: Vec<String>,
    },
    /// A declared variant did not strictly decrease, or left `[0, ∞)`.
    VariantViolated {
        /// The variant.
        variant: String,
        /// The edge whose traversal was checked.
        edge: String,
        /// The previous reading, if there was one.
        previous: Option<f64>,
        /// The reading now.
        value: f64,
    },
    /// Taking the enabled edge would exceed a declared budget.
    BudgetExceeded {
        /// The budget.
        budget: String,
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
        variable: String,
        /// Its value when the mode was entered.
        entry: f64,
        /// Its value before the jump out.
        now: f64,
    },
    /// After a jump, a declared variable's value in the state differs from
    /// the edge's declared update (monitor only).
    UpdateMismatch {
        /// The edge.
        edge: String,
        /// The variable.
        variable: String,
        /// The declared update's result.
        expected: f64,
        /// The state's value.
        found: f64,
    },
    /// A declared variable is outside its bounds, or at the start outside
    /// its initial range (monitor only).
    VariableOutOfBounds {
        /// The variable.
        variable: String,
        /// Its value.
        value: f64,
        /// The bounds (or the initial range).
        bounds: [f64; 2],
        /// Where: `the start` or `after edge `e``.
        at: String,
    },
}

impl<Q> Termination<Q> {
    /// `true` for [`Termination::Terminal`].
    pub fn is_terminal(&self) -> bool {
        matches!(self, Termination::Terminal(_))
    }
}

impl<Q: Copy> Termination<Q> {
    /// The same ending with each mode replaced by `f` of it, e.g. by its
    /// name ([`HybridAutomaton::mode_name`](crate::automaton::HybridAutomaton::mode_name)) to print it.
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
                variant: variant.clone(),
                edge: edge.clone(),
                previous: *previous,
                value: *value,
            },
            Termination::BudgetExceeded { budget } => Termination::BudgetExceeded {
                budget: budget.clone(),
            },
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
                variable: variable.clone(),
                entry: *entry,
                now: *now,
            },
            Termination::UpdateMismatch {
                edge,
                variable,
                expected,
                found,
            } => Termination::UpdateMismatch {
                edge: edge.clone(),
                variable: variable.clone(),
                expected: *expected,
                found: *found,
            },
            Termination::VariableOutOfBounds {
                variable,
                value,
                bounds,
                at,
            } => Termination::VariableOutOfBounds {
                variable: variable.clone(),
                value: *value,
                bounds: *bounds,
                at: at.clone(),
            },
        }
    }
}

impl<Q: Display> Display for Termination<Q> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Termination::Terminal(q) => write!(f, "reached terminal mode `{q}`"),
            Termination::StepBudget => f.write_str("step budget exhausted"),
            Termination::JumpBudget => f.write_str("jump budget exhausted (Zeno guard)"),
            Termination::Blocked { mode, reason } => write!(f, "blocked in `{mode}`: {reason}"),
            Termination::InvariantViolated { mode, entry: true } => {
                write!(f, "entered `{mode}` outside its invariant")
            }
            Termination::InvariantViolated { mode, entry: false } => {
                write!(f, "left the invariant of `{mode}` with no edge enabled")
            }
            Termination::Horizon => f.write_str("horizon reached"),
            Termination::NoEdgeEnabled { mode } => {
                write!(f, "no edge enabled in `{mode}` and it may not stay")
            }
            Termination::Overlap { mode, edges } => {
                write!(f, "edges {} overlap in `{mode}`", edges.join(", "))
            }
            Termination::VariantViolated {
                variant,
                edge,
                previous,
                value,
            } => match previous {
                Some(p) => write!(
                    f,
                    "variant `{variant}` went from {p} to {value} on edge `{edge}`"
                ),
                None => write!(f, "variant `{variant}` read {value} on edge `{edge}`"),
            },
            Termination::BudgetExceeded { budget } => write!(f, "budget `{budget}` exceeded"),
            Termination::DwellBudget { mode, steps } => {
                write!(
                    f,
                    "the step budget of `{mode}` ended the run after {steps} steps in one visit"
                )
            }
            Termination::FlowChangedVariable {
                mode,
                variable,
                entry,
                now,
            } => write!(
                f,
                "the flow of `{mode}` changed variable `{variable}` from {entry} to {now}"
            ),
            Termination::UpdateMismatch {
                edge,
                variable,
                expected,
                found,
            } => write!(
                f,
                "after edge `{edge}`, variable `{variable}` is {found} but the declared update gives {expected}"
            ),
            Termination::VariableOutOfBounds {
                variable,
                value,
                bounds,
                at,
            } => write!(
                f,
                "variable `{variable}` = {value} is outside [{}, {}] at {at}",
                bounds[0], bounds[1]
            ),
        }
    }
}
