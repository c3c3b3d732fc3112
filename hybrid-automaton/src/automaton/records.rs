//! The records an automaton is made of: atoms, modes, edges, relations,
//! variants, budgets, and the access to the state's reals.

use super::atom::{LinearConstraint, RealVector};
use super::compiled::Expr;
use super::flow::{Flow, Ode, Reset};
use super::guard::Guard;
use serde::Serialize;
use std::sync::Arc;

/// The semantics of one atom.
pub(crate) enum AtomSem<X> {
    Opaque(Arc<dyn Fn(&X) -> bool + Send + Sync>),
    Linear(LinearConstraint),
}

pub(crate) struct AtomRec<X> {
    pub(crate) name: String,
    pub(crate) reference: Option<String>,
    pub(crate) meaning: String,
    pub(crate) sem: AtomSem<X>,
}

/// How a mode evolves.
pub(crate) enum ModeKind<X> {
    Discrete(Box<dyn Flow<X>>),
    Ode(Ode),
    Terminal,
}

/// What kind of flow a mode has (read-only view).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum FlowKind {
    /// A discrete-time map (one control period per step).
    Discrete,
    /// An ODE integrated by RK4.
    Ode {
        /// RK4 step.
        step: f64,
        /// Time tolerance of jump location.
        event_tolerance: f64,
    },
    /// An absorbing mode without flow.
    Terminal,
}

pub(crate) struct ModeRec<Q, X> {
    pub(crate) q: Q,
    /// Its name in reports, exports and errors ([`Builder::named`](super::Builder::named),
    /// else the mode's `Debug` text).
    pub(crate) name: String,
    pub(crate) kind: ModeKind<X>,
    pub(crate) initial: bool,
    pub(crate) stay: Guard,
    pub(crate) stay_expr: Expr,
    /// The invariant (`true` unless declared with `Builder::invariant`).
    pub(crate) invariant: Guard,
    pub(crate) invariant_expr: Expr,
    /// Outgoing edges, highest priority first (no priority ranks below
    /// every declared one), then in declaration order.
    pub(crate) out: Vec<u32>,
}

pub(crate) struct EdgeRec<X> {
    pub(crate) label: String,
    pub(crate) guard: Guard,
    pub(crate) expr: Expr,
    pub(crate) reset: Reset<X>,
    pub(crate) priority: Option<i32>,
    pub(crate) variants: Vec<usize>,
    pub(crate) budgets: Vec<usize>,
}

pub(crate) struct RelationRec {
    pub(crate) name: String,
    pub(crate) holds: Guard,
    pub(crate) expr: Expr,
}

pub(crate) struct VariantRec<X> {
    pub(crate) name: String,
    pub(crate) edges: Vec<u32>,
    pub(crate) measure: super::discrete::VariantMeasure<X>,
}

pub(crate) struct BudgetRec {
    pub(crate) name: String,
    pub(crate) edges: Vec<u32>,
    pub(crate) max: u64,
}

/// Access to the reals of `X`, captured where `X: RealVector` is known.
pub(crate) struct RealAccess<X> {
    pub(crate) get: fn(&X, &mut Vec<f64>),
    pub(crate) set: fn(&mut X, &[f64]),
    pub(crate) names: fn() -> Option<Vec<String>>,
}

impl<X> Clone for RealAccess<X> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<X> Copy for RealAccess<X> {}

impl<X: RealVector> RealAccess<X> {
    pub(crate) fn of() -> Self {
        RealAccess {
            get: <X as RealVector>::reals_into,
            set: <X as RealVector>::set_reals,
            names: <X as RealVector>::variable_names,
        }
    }
}

impl<Q, X> ModeRec<Q, X> {
    pub(crate) fn flow_kind(&self) -> FlowKind {
        match &self.kind {
            ModeKind::Discrete(_) => FlowKind::Discrete,
            ModeKind::Ode(o) => FlowKind::Ode {
                step: o.step,
                event_tolerance: o.event_tolerance,
            },
            ModeKind::Terminal => FlowKind::Terminal,
        }
    }
}
