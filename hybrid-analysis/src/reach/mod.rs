//! Set-based reachability for affine hybrid automata.
//!
//! | module | what it is |
//! |---|---|
//! | [`benchmarks`] | the bouncing ball, the thermostat, a five-variable switched oscillator and a rendezvous with a clock |
//! | [`model`] | the affine hybrid model: flows `x' = A x + b + w`, invariants, guards, resets, initial and forbidden sets |
//! | `rounding` | bounds on floating-point rounding |
//! | `expm` | the matrix exponential with a rigorous error bound (eq. 1, eq. 2) |
//! | `zonotope` | zonotopes and their support function (eq. 3) |
//! | `flowpipe` | the flowpipe of a mode, with its discretisation and rounding errors bounded (eq. 4 - eq. 8a) |
//! | [`import`] | affine models from an imported SpaceEx model (expressions recognised as affine exactly) |
//! | `intersect`, `lp` | a zonotope cut by half-spaces: emptiness and support bounds by weak duality (eq. 9) |
//! | `template` | a guard crossing as a parallelotope template polyhedron and its zonotope (eq. 10) |
//! | `engine` | the analysis: flowpipes, jumps, clustering, verdict ([`analyse`]) |
//! | [`simulate`](mod@simulate) | concrete runs: RK4 with event location |
//! | `counterexample` | the search for a run into the forbidden set |
//! | [`report`] | what an analysis found |
//!
//! The design and its sources are in `docs/design/reachability.md`.
//!
//! ```
//! use hybrid_analysis::reach::{analyse, AffineFlow, AffineModel, Polytope, ReachOptions};
//!
//! // x' = -x from [1, 2]: never below 0.3 within 1 s (e^-1 = 0.37 > 0.3).
//! let mut b = AffineModel::builder("decay", &["x"]);
//! let q = b.mode("q", AffineFlow::new(vec![vec![-1.0]], vec![0.0]), Polytope::everything());
//! b.initial_box(q, vec![1.0], vec![2.0]);
//! b.forbidden(None, Polytope::everything().var_le(1, 0, 0.3));
//! let model = b.build().unwrap();
//! let report = analyse(&model, &ReachOptions::new(1.0, 0.01)).unwrap();
//! assert_eq!(report.verdict.name(), "safe");
//! assert!(report.bounds[0].lo > 0.3 && report.bounds[0].hi >= 2.0);
//! ```

pub mod benchmarks;
mod counterexample;
mod engine;
mod expm;
mod flowpipe;
pub mod import;
mod intersect;
mod lp;
pub mod model;
pub mod report;
mod rounding;
pub mod simulate;
mod template;
mod zonotope;

pub use engine::{LpUse, OptionsError, ReachOptions, SIMULATION_JUMPS, analyse};
pub use model::{
    AffineEdge, AffineFlow, AffineMode, AffineModel, AffineModelBuilder, AffineReset, EdgeId,
    ForbiddenSet, Halfspace, InitialSet, ModeId, ModelError, Polytope,
};
pub use report::{
    AnalysisBound, Counterexample, EntrySet, FlowpipeEnd, FlowpipeRecord, Hit, JumpRecord,
    ReachReport, Segment, VariableBounds, Verdict, projection,
};
pub use simulate::{JumpPolicy, SimEnd, SimJump, SimOptions, SimPoint, Trajectory, simulate};
