//! Invariants of modes and how runs are meant to end.
//!
//! See [`Builder::invariant`] for how an invariant relates to the stay
//! condition.

use super::atom::LinearConstraint;
use super::builder::Builder;
use super::error::BuildError;
use super::guard::Guard;
use super::model::{HybridAutomaton, Mode};
use serde::{Deserialize, Serialize};
use std::fmt;

/// How the runs of a model are meant to end.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Ending {
    /// In a terminal mode (the default): the verifier asks that every mode
    /// can reach one, and reports cycles that cannot end as livelocks.
    #[default]
    Terminal,
    /// Never (a thermostat, a walker): cycles are intended and reaching a
    /// terminal mode is not required.
    Forever,
    /// At a time horizon: the executor stops at the first sample at or past
    /// `time` with [`Termination::Horizon`](super::Termination::Horizon);
    /// cycles are intended.
    Horizon {
        /// The horizon, in the model's continuous time.
        time: f64,
    },
}

impl Ending {
    /// `true` unless [`Ending::Terminal`]: the model is meant to cycle.
    pub fn cycles(self) -> bool {
        self != Ending::Terminal
    }

    pub(crate) fn check(self) -> Result<(), BuildError> {
        match self {
            Ending::Horizon { time } if !(time.is_finite() && time > 0.0) => {
                Err(BuildError::BadHorizon {
                    time: time.to_string(),
                })
            }
            _ => Ok(()),
        }
    }
}

impl fmt::Display for Ending {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ending::Terminal => f.write_str("runs until a terminal mode"),
            Ending::Forever => f.write_str("runs forever"),
            Ending::Horizon { time } => write!(f, "runs until the horizon t = {time}"),
        }
    }
}

/// What a model declares about time and stops: cycles taken with no time
/// passing that are intended, and modes whose stop (no edge enabled and
/// the flow unable to continue) is a declared ending of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeDecl<Q> {
    /// Zero-time cycles are intended (a model of instantaneous chatter):
    /// the Zeno check then passes them, saying so.
    pub zeno_intended: bool,
    /// Modes where a run may stop with no edge enabled as a declared ending.
    pub stop_endings: Vec<Q>,
    /// Declared initial sets of initial modes, each a conjunction of linear
    /// constraints over the reals; a mode with none starts anywhere.
    pub initial_sets: Vec<(Q, Vec<LinearConstraint>)>,
}

impl<Q> Default for TimeDecl<Q> {
    fn default() -> Self {
        TimeDecl {
            zeno_intended: false,
            stop_endings: Vec::new(),
            initial_sets: Vec::new(),
        }
    }
}

impl<Q: Mode, X: 'static> Builder<Q, X> {
    /// Declares that cycles of edges taken with no time passing are intended:
    /// the verifier's Zeno check passes them, saying so, instead of failing.
    pub fn zeno_intended(mut self) -> Self {
        self.time.zeno_intended = true;
        self
    }

    /// Declares that a run may stop in `q` with no edge enabled and its flow
    /// unable to continue, as an ending of the run: the deadlock check of `q`
    /// then passes, and the termination statement lists the stop.
    pub fn stop_ending(mut self, q: Q) -> Self {
        self.time.stop_endings.push(q);
        self
    }

    /// Declares that runs starting in the initial mode `q` start in the
    /// polyhedron `constraints` (a conjunction); several declarations for
    /// one mode are a union, and a mode with none starts anywhere. The
    /// executor does not read it (a run starts where its caller puts it);
    /// the verifier's Zeno check uses it to show that no run reaches a
    /// state that repeats a cycle at one instant.
    pub fn initial_set(mut self, q: Q, constraints: Vec<LinearConstraint>) -> Self {
        self.time.initial_sets.push((q, constraints));
        self
    }

    /// The invariant of `q`; default `true`, at most one per mode.
    ///
    /// The **invariant** `I(q)` of a mode is the set its state is in while the
    /// system is in `q` (SpaceEx semantics): on entry (after the reset of the
    /// edge that led there, or at the start of a run) and while it flows. The
    /// **stay condition** `S(q)` says when the mode may keep flowing once no
    /// outgoing edge is enabled. After each flow step the executor reads, in
    /// order:
    ///
    /// 1. an outgoing edge enabled (after priorities): take it;
    /// 2. else, the state outside `I(q)`: the run ends with
    ///    [`Termination::InvariantViolated`](super::Termination::InvariantViolated);
    /// 3. else, `S(q)` false: the run ends with
    ///    [`Termination::NoEdgeEnabled`](super::Termination::NoEdgeEnabled);
    /// 4. else keep flowing.
    ///
    /// On entry (the start of a run, or a jump's state after its reset,
    /// terminal modes included) a state outside `I(q)` ends the run with
    /// `InvariantViolated { entry: true, .. }`, before the flow runs: the
    /// verifier's jump-consistency check is what proves that no jump does
    /// this.
    ///
    /// So the mode keeps flowing from `x` exactly when no guard holds at `x`
    /// and `x ∈ I(q) ∩ S(q)`. Both default to `true`. The difference is what
    /// the verifier makes of them: `I(q)` is where the system *can be*, so the
    /// guard checks of `q` are decided within it (two guards that overlap only
    /// outside it are disjoint) and each edge into `q` must land in it (jump
    /// consistency); `S(q)` is a rule of the mode, and exhaustiveness asks that
    /// within `I(q)` some guard or `S(q)` always holds. Which states a flow
    /// reaches is not analysed: a flow that leaves `I(q)` is found by running.
    ///
    /// At the boundary: an ODE mode treats leaving `I(q)` as an event, located
    /// by bisection like a guard, so it stops within its event tolerance of the
    /// boundary; a guard that holds there is taken (rule 1) even when the state
    /// found is just past the boundary, which is how `x <= 10` as invariant and
    /// `x >= 10` as guard behave. A discrete flow is read once per step.
    pub fn invariant(mut self, q: Q, guard: Guard) -> Self {
        self.invariants.push((q, guard));
        self
    }

    /// Declares that the model is meant to run forever: reaching a terminal
    /// mode is not required and its cycles are intended.
    pub fn runs_forever(mut self) -> Self {
        self.ending = Ending::Forever;
        self
    }

    /// Declares that the model is meant to run until time `time` (finite,
    /// positive): runs stop there with `Termination::Horizon`, reaching a
    /// terminal mode is not required and its cycles are intended.
    pub fn horizon(mut self, time: f64) -> Self {
        self.ending = Ending::Horizon { time };
        self
    }
}

impl<Q: Mode, X> HybridAutomaton<Q, X> {
    /// The invariant of `q` (`true` unless declared with
    /// [`Builder::invariant`]); `None` for an unknown mode.
    pub fn invariant(&self, q: Q) -> Option<&Guard> {
        self.mode_rec(q).map(|m| &m.invariant)
    }

    /// How the model's runs are meant to end.
    pub fn ending(&self) -> Ending {
        self.ending
    }

    /// `true` when zero-time cycles are declared intended
    /// ([`Builder::zeno_intended`]).
    pub fn zeno_intended(&self) -> bool {
        self.time.zeno_intended
    }

    /// The declared initial sets of `q` ([`Builder::initial_set`]); empty
    /// when none is declared (the mode, if initial, starts anywhere).
    pub fn initial_sets(&self, q: Q) -> Vec<&[LinearConstraint]> {
        self.time
            .initial_sets
            .iter()
            .filter(|(m, _)| *m == q)
            .map(|(_, c)| c.as_slice())
            .collect()
    }

    /// `true` when a stop in `q` is a declared ending
    /// ([`Builder::stop_ending`]).
    pub fn stop_is_ending(&self, q: Q) -> bool {
        self.time.stop_endings.contains(&q)
    }
}
