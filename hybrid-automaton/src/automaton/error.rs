//! Why a description does not build.

/// Why a model was rejected by [`Builder::build`](super::Builder::build). A model that builds is
/// valid: every name resolves and the structure is that of the tuple `H = (Q, X, f, I, E, G, R)`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A mode was declared twice (with `mode`, `ode_mode` or `terminal`).
    #[error("mode `{mode}` is declared twice")]
    DuplicateMode {
        /// The mode.
        mode: String,
    },
    /// A mode's name ([`Builder::named`](super::Builder::named), or its `Debug`
    /// text) is empty, given twice, or the name of another mode.
    #[error("mode {mode:?} cannot be named `{name}`: a mode's name is unique and not empty")]
    BadModeName {
        /// The mode, as its `Debug` text.
        mode: String,
        /// The name refused.
        name: String,
    },
    /// A mode that was never declared is used.
    #[error("unknown mode `{mode}` {place}")]
    UnknownMode {
        /// The mode.
        mode: String,
        /// Where it is used (`as source of edge `e3``).
        place: String,
    },
    /// No initial mode was declared (`I` is empty).
    #[error("the set of initial modes is empty")]
    NoInitialMode,
    /// An edge label is empty.
    #[error("an edge from `{from}` to `{to}` has an empty label")]
    EmptyLabel {
        /// Its source mode.
        from: String,
        /// Its target mode.
        to: String,
    },
    /// Two edges carry the same label.
    #[error("duplicate edge label `{label}`")]
    DuplicateLabel {
        /// The label.
        label: String,
    },
    /// An edge leaves a terminal (absorbing) mode.
    #[error("edge `{label}` leaves terminal mode `{mode}`")]
    EdgeOutOfTerminal {
        /// The edge.
        label: String,
        /// The terminal mode.
        mode: String,
    },
    /// An atom name is not an identifier of the guard grammar.
    #[error("atom name `{atom}` is not an identifier ([A-Za-z_][A-Za-z0-9_]*, not true/false)")]
    BadAtomName {
        /// The name.
        atom: String,
    },
    /// Two atoms carry the same name.
    #[error("duplicate atom `{atom}`")]
    DuplicateAtom {
        /// The name.
        atom: String,
    },
    /// A guard, stay condition or relation mentions an undeclared atom.
    #[error("unknown atom `{atom}` in {place}")]
    UnknownAtom {
        /// The atom.
        atom: String,
        /// Where (`guard of edge `e3``).
        place: String,
    },
    /// A guard is nested deeper than [`MAX_GUARD_DEPTH`](super::MAX_GUARD_DEPTH).
    #[error("{place} is nested deeper than {max} levels")]
    GuardTooDeep {
        /// Where.
        place: String,
        /// The limit.
        max: usize,
    },
    /// A linear atom written as text ([`Builder::linear`](super::Builder::linear))
    /// is not a comparison affine in the declared variables.
    #[error("linear atom `{atom}`: `{text}`: {reason}")]
    BadLinearAtom {
        /// The atom.
        atom: String,
        /// Its text.
        text: String,
        /// Why it is not a linear atom.
        reason: String,
    },
    /// A linear atom has a non-finite coefficient or bound.
    #[error("linear atom `{atom}` has a non-finite coefficient or bound")]
    NonFiniteAtom {
        /// The atom.
        atom: String,
    },
    /// A linear atom has no non-zero coefficient.
    #[error("linear atom `{atom}` has no non-zero coefficient")]
    ZeroAtom {
        /// The atom.
        atom: String,
    },
    /// Linear atoms disagree on the number of reals of the state.
    #[error("linear atom `{atom}` has {found} coefficients but `{first}` has {expected}")]
    DimensionMismatch {
        /// The atom.
        atom: String,
        /// The first linear atom declared.
        first: String,
        /// Its length.
        expected: usize,
        /// This atom's length.
        found: usize,
    },
    /// A linear atom's length differs from the number of declared variables.
    #[error(
        "linear atom `{atom}` has {found} coefficients but the state has {expected} reals ({variables})"
    )]
    AtomLength {
        /// The atom.
        atom: String,
        /// Its length.
        found: usize,
        /// The number of reals.
        expected: usize,
        /// Their names, comma-separated.
        variables: String,
    },
    /// A variable name is not an identifier, or is declared twice.
    #[error("variable `{name}` {problem}")]
    BadVariable {
        /// The name.
        name: String,
        /// What is wrong (`is declared twice`).
        problem: String,
    },
    /// The declared variables do not match the reals of the state type.
    #[error("{declared} variables are declared but the state type has {expected} reals")]
    VariableCount {
        /// Number declared.
        declared: usize,
        /// Number the type has.
        expected: usize,
    },
    /// An invariant was declared twice for one mode.
    #[error("invariant of mode `{mode}` is declared twice")]
    DuplicateInvariant {
        /// The mode.
        mode: String,
    },
    /// An affine reset does not fit the state.
    #[error("reset of edge `{label}`: {reason}")]
    BadReset {
        /// The edge.
        label: String,
        /// What is wrong.
        reason: String,
    },
    /// The declared horizon is not a finite positive time.
    #[error("horizon {time} is not a finite positive time")]
    BadHorizon {
        /// The time given, as printed.
        time: String,
    },
    /// A relation, variant or budget name is used twice (within its kind).
    #[error("duplicate {kind} `{name}`")]
    DuplicateName {
        /// `relation`, `variant` or `budget`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A variant or budget names an edge label that does not exist.
    #[error("unknown edge `{label}` in {place}")]
    UnknownEdge {
        /// The label.
        label: String,
        /// Where (`variant `targets``).
        place: String,
    },
    /// A variant or budget lists no edge.
    #[error("{place} lists no edge")]
    NoEdges {
        /// Where.
        place: String,
    },
    /// A stay condition was declared twice for one mode.
    #[error("stay condition of mode `{mode}` is declared twice")]
    DuplicateStay {
        /// The mode.
        mode: String,
    },
    /// A stay condition was declared for a terminal mode, which does not flow.
    #[error("terminal mode `{mode}` has a stay condition but does not flow")]
    StayOnTerminal {
        /// The mode.
        mode: String,
    },
    /// An ODE mode has unusable parameters.
    #[error("ode of mode `{mode}`: {reason}")]
    BadOde {
        /// The mode.
        mode: String,
        /// What is wrong.
        reason: String,
    },
    /// A declaration of the discrete part (variable, constant, atom over
    /// variables, update, measure, dwell bound, affine flow) is wrong.
    #[error("{place}: {message}")]
    Declaration {
        /// What is declared (`update of edge `q2->q4``).
        place: String,
        /// What is wrong.
        message: String,
    },
}
