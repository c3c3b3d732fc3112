//! # hybrid-robot
//!
//! Model, verify and simulate hybrid automata for robots. The flagship
//! instance is the kinematic-free controller of Li, Sun, Xu, Song and Liu,
//! *A Hybrid Model and Kinematic-free Control Framework for a Low-cost
//! Deformable Manipulator*: a 4-DOF arm whose two links are chains of
//! friction-locked spheres that can be bent, driven with no kinematic model.
//!
//! ## The model
//!
//! A hybrid automaton is `H = (Q, X, f, I, E, G, R)` (section III-A):
//!
//! - `Q`, the discrete states or **modes**: for the paper, q1 JEM (Jacobian
//!   estimation), q2 DSM (differential motion), q3 BOM (bending), q4 target
//!   reached, q5 task done, q6 path infeasible;
//! - `X`, the **continuous state**: the paper takes the end-effector
//!   position; here `X` is any type (for the paper, the camera's view of
//!   the arm plus the controller's memory: J-hat, the target queue);
//! - `f(q, x)`, the **flow** of each mode: one control period of a
//!   discrete-time map, or an ODE integrated by RK4;
//! - `I`, the **initial** states: `{q1} x X` for the paper;
//! - `E`, the **edges**: ten in Fig. 3;
//! - `G`, the **guards** `g(q_i, q_j)`: boolean expressions over named
//!   atoms (`FAR` is eq. 2, `Q1` eq. 6, `Q2` eq. 7, `REACHED` eq. 18, ...);
//! - `R`, the **resets** `r(q_i, q_j, x)`: the identity except after a bend
//!   (eq. 11).
//!
//! ## Example
//!
//! Track the paper's Type 2 path (20 targets on a line that no single shape
//! of the arm covers) with the default controller:
//!
//! ```
//! use hybrid_robot::{KfMode, RunConfig, run};
//! use nalgebra::Vector3;
//!
//! let (a, b) = (Vector3::new(-100.0, 200.0, 300.0), Vector3::new(-500.0, 600.0, 400.0));
//! let path = (0..20).map(|i| a + (b - a) * (i as f64 / 19.0)).collect();
//! let outcome = run(&RunConfig::new("type2", path)).unwrap();
//! assert_eq!(outcome.final_mode, KfMode::Q5);
//! let s = &outcome.report.summary;
//! assert_eq!(s.targets_reached, 20);
//! assert!(!s.bends.is_empty(), "the first target needs a bend");
//! ```
//!
//! ## Module map
//!
//! | module | what it is |
//! |---|---|
//! | [`automaton`] | the generic `HybridAutomaton<Q, X>`: builder, guards over atoms, resets, flows, executor, traces, exports |
//! | [`verify`] | graph checks (reachability, livelocks, coverage) and per-mode guard disjointness and exhaustiveness, symbolic, by LP and by concrete search |
//! | [`solver`] | the one door to the convex solver (Clarabel): LPs and SOCPs in the crate's own types |
//! | [`arm`] | the deformable manipulator: sphere chains (eq. 1), the 4-DOF arm of section IV, friction lock, camera |
//! | [`bend`] | the bending operation (eq. 23) as a sequence of convex problems |
//! | [`controller`] | the kinematic-free controller ([`controller::KfAutomaton`]), built from the bound model file `spec/kinematic-free.toml` and the Rust functions of its registry ([`controller::spec::registry`]) |
//! | [`scenario`], [`output`], [`figures`] | scenario files, run files, SVG figures like Figs. 4 and 5 |
//! | [`replay`] | `replay.html` (the run in 3-D, three.js inlined) and `run.mcap` (for Foxglove) |
//! | [`campaign`] | thousands of seeded random paths in parallel, and controller comparisons |
//! | [`urdf`] | the arm as a URDF document |
//!
//! The command (`hybrid-robot`, its subcommands, `cycle` and `reach`) is the
//! `hybrid-robot-cli` package at the workspace root; this library has no
//! command-line type. The generic core ([`automaton`], [`verify`]) knows nothing of robots;
//! [`arm`] and [`controller`] instantiate it. To model another hybrid
//! robot, start from `hybrid-automaton/examples/bouncing_ball.rs` and `hybrid-automaton/examples/thermostat.rs`.

#![deny(missing_docs)]

pub use hybrid_automaton::{automaton, solver, verify};
pub mod arm;
pub mod bend;
pub mod campaign;
pub mod controller;
pub mod figures;
pub mod output;
pub mod replay;
pub mod scenario;
pub mod urdf;

pub use automaton::{Executor, Guard, HybridAutomaton, Reset, Step, Termination, Trace};
pub use controller::{ControllerMode, ControllerParams, KfMode, ModelSpec, RunConfig, run};
pub use verify::{Report, Verdict, VerifyOptions};
