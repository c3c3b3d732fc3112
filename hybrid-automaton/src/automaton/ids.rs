//! Typed IDs: every result names a mode, edge, atom, variable, relation,
//! variant or budget by one of these (its position in declaration order),
//! never by its name matched back as a string. The automaton turns an ID
//! into its name ([`HybridAutomaton::mode_name`](super::HybridAutomaton::mode_name),
//! [`HybridAutomaton::edge_label`](super::HybridAutomaton::edge_label), …).
//!
//! Each serialises as its index (a plain number), so a result's JSON names
//! the same thing the ID does.

use serde::{Deserialize, Serialize};
use std::fmt;

macro_rules! id {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub(crate) u32);

        impl $name {
            /// Its position in declaration order.
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// The ID at position `index` (an ID of no automaton in
            /// particular: look it up in the one it came from).
            ///
            /// # Panics
            ///
            /// When `index` does not fit in a `u32`.
            pub fn new(index: usize) -> Self {
                Self(u32::try_from(index).expect("an index that fits in u32"))
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }
    };
}

id!(
    /// An edge of an automaton (or of a [`System`](crate::system::System),
    /// whose automaton declares its edges in the same order).
    EdgeId,
    "e"
);
id!(
    /// A declared variable of an automaton
    /// ([`Builder::var`](super::Builder::var) and its kin).
    VarId,
    "v"
);
id!(
    /// A declared relation ([`Builder::relation`](super::Builder::relation)).
    RelationId,
    "r"
);
id!(
    /// A declared variant ([`Builder::variant`](super::Builder::variant)).
    VariantId,
    "w"
);
id!(
    /// A declared budget ([`Builder::budget`](super::Builder::budget)).
    BudgetId,
    "b"
);

/// A mode by its position in declaration order. A
/// [`System`](crate::system::System)'s automaton uses it as its mode type
/// (the index among the system's modes); for any automaton,
/// [`HybridAutomaton::mode_id`](super::HybridAutomaton::mode_id) gives a
/// mode's and [`HybridAutomaton::mode_at`](super::HybridAutomaton::mode_at)
/// turns it back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ModeId {
    /// Position in declaration order.
    pub index: usize,
}
