//! # hybrid-automaton
//!
//! Generic hybrid automata `H = (Q, X, f, I, E, G, R)` and a verifier for
//! them (a quickstart is the crate's `README.md`; examples are in its
//! `examples/`). Nothing here knows about robots: the `hybrid-robot` crate
//! instantiates it for a deformable manipulator.
//!
//! | module | what it is |
//! |---|---|
//! | [`automaton`] | the generic `HybridAutomaton<Q, X>`: builder, guards over atoms, resets, flows, executor, traces, exports |
//! | [`certificate`] | the trusted kernel: the verifier's questions in exact rationals, their certificates, and the float-free checker every proof passes through |
//! | [`expr`] | the expression language of model files: parsing with spans, printing, compilation to an allocation-free evaluator, exact affine forms |
//! | [`verify`] | graph checks (reachability, livelocks, coverage) and per-mode guard disjointness and exhaustiveness, symbolic, by LP and by concrete search |
//! | [`model_file`] | model files: a hybrid automaton in TOML with expressions (variables, parameters, modes with flows and invariants, edges with guards and resets, initial and forbidden sets), read into a [`system::Model`]; bound model files (`model_file::bound`), whose flows, atoms and resets are Rust functions of a [`Registry`] |
//! | [`system`] | the neutral model every front end compiles into: variables, modes with flows and invariants, edges with guards and resets, the initial and forbidden regions asked about, the authors' decisions; run as a `HybridAutomaton` and simulated from its initial set |
//! | [`sx`] | SpaceEx (SX) interchange: XML models and `.cfg` files read with positions, networks flattened by parallel composition, into a [`system::Model`] and back |
//! | [`text`] | one-line quoting of a user's text in errors |
//! | [`solver`] | the one door to the convex solver (Clarabel): LPs and SOCPs in the crate's own types |

#![deny(missing_docs)]

pub mod automaton;
pub mod certificate;
pub mod expr;
pub mod model_file;
pub mod solver;
pub mod sx;
pub mod system;
pub mod text;
mod toml_file;
pub mod verify;

pub use automaton::{
    Cmp, Ending, Executor, Guard, HybridAutomaton, Limits, Ode, Reset, Step, Termination, Trace,
    TraceLevel,
};
pub use model_file::bound::{BindingKind, BoundModel, Registry};
pub use verify::{Report, Verdict, VerifyOptions};

// The README's quickstart is run as a doc test, so it cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeQuickstart;
