//! A generic hybrid automaton `H = (Q, X, f, I, E, G, R)`, the tuple of the
//! hybrid-systems literature, which knows nothing about robots.
//!
//! | tuple | here |
//! |---|---|
//! | `Q`, the discrete states (modes) | a user type `Q: `[`Mode`] (usually an enum) |
//! | `X`, the continuous state | any user type `X` ([`RealVector`] where linear atoms or ODEs are used) |
//! | `f(q, x)`, the flow | per mode, a discrete-time [`Flow`] (one control period per step) or an [`Ode`] integrated by RK4 |
//! | `I ⊆ Q × X`, the initial states | the initial modes ([`Builder::initial`]) × all of `X` (a run that starts outside its mode's invariant stops at once) |
//! | `E ⊆ Q × Q`, the edges | one record per edge in a `petgraph` graph ([`EdgeView`]) |
//! | `G = {g(q_i, q_j)}`, the guards | a [`Guard`] per edge: `|`, `&`, `!`, `\` over named atoms |
//! | `R = {r(q_i, q_j, x)}`, the resets | a [`Reset`] per edge, identity by default: an opaque Rust function, or an [`AffineMap`] the verifier can read |
//!
//! Beyond the tuple, a model may name its reals ([`Builder::variables`]),
//! declare terminal (absorbing) modes, each mode's invariant (where its
//! state is, [`Builder::invariant`]) and stay condition (when it may keep
//! flowing; [`Builder::invariant`] says how the two relate),
//! how its runs are meant to end ([`Ending`]), edge priorities,
//! relations between atoms (facts such as `!REACHED | !FAR`), and variants
//! and budgets that bound cycles. The builder checks all names;
//! [`crate::verify`](mod@crate::verify) checks the rest.
//!
//! The [`Executor`] runs a model and records a [`Trace`] in hybrid time
//! `(t, j)`; every run ends with a [`Termination`] cause.
//!
//! ```
//! use hybrid_automaton::automaton::*;
//!
//! let h: HybridAutomaton<&str, f64> = HybridAutomaton::builder("count to 3")
//!     .mode("counting", |x: &mut f64| { *x += 1.0; Step::Advanced { dt: 1.0 } })
//!     .terminal("done")
//!     .initial("counting")
//!     .atom("THREE", None, "x has reached 3", |x: &f64| *x >= 3.0)
//!     .edge(Edge::new("finish", "counting", "done").guard(Guard::parse("THREE").unwrap()))
//!     .build()
//!     .unwrap();
//! let run = Executor::new(&h).run("counting", 0.0, |x| *x);
//! assert_eq!(run.termination, Termination::Terminal("done"));
//! assert_eq!(run.steps, 3);
//! ```

mod affine;
mod affine_reset;
mod atom;
mod builder;
mod compiled;
mod discrete;
mod error;
mod exec;
mod export;
mod flow;
mod guard;
mod ids;
mod invariant;
mod landing;
mod model;
mod records;
mod variables;

pub use affine::{Affine, DiscreteConstraint, ExprError};
pub use affine_reset::{AffineMap, ResetKind};
pub(crate) use atom::compare_exactly;
pub use atom::{
    AtomId, AtomKind, AtomView, Cmp, EQ_TOLERANCE, LinearConstraint, RealVector, eq_margin,
    eq_margin_exact,
};
pub use builder::{Builder, Edge};
pub use discrete::{AffineFlow, Dwell, IntoMeasure, Measure, Value, Var, VarKind, VarView};
pub use error::BuildError;
pub use exec::{EdgeCount, Executor, Jump, Limits, Run, Sample, Termination, Trace, TraceLevel};
pub use export::{PromelaError, PromelaOptions};
pub use flow::{Flow, Ode, Reset, Step, VectorField};
pub use guard::{Guard, GuardParseError, MAX_GUARD_DEPTH, is_identifier};
pub use ids::{BudgetId, EdgeId, ModeId, RelationId, VarId, VariantId};
pub use invariant::{Ending, TimeDecl};
pub use model::{EdgeView, HybridAutomaton, Mode};
pub use records::FlowKind;

pub(crate) use affine::{Name, parse_affine, parse_assignments, parse_constraint};
pub(crate) use compiled::Expr;
pub(crate) use discrete::VariantMeasure;
pub(crate) use records::AtomSem;
