//! What a run is and what it is given: its limits, how much of it is recorded,
//! and its trace and result.

use super::Termination;
use super::termination::display;
use crate::automaton::EdgeId;
use serde::{Deserialize, Serialize};
use std::fmt::Display;

/// Limits of one run. `max_jumps` is the guard against Zeno behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Flow steps before the run stops with [`Termination::StepBudget`].
    pub max_steps: u64,
    /// Jumps before the run stops with [`Termination::JumpBudget`].
    pub max_jumps: u64,
}

impl Default for Limits {
    /// Generous: 10 000 000 steps, 1 000 000 jumps.
    fn default() -> Self {
        Limits {
            max_steps: 10_000_000,
            max_jumps: 1_000_000,
        }
    }
}

/// How much of a run is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceLevel {
    /// Nothing; the observer is never called and a step does not allocate.
    Off,
    /// Every jump, with the observed state before and after it.
    #[default]
    Jumps,
    /// Every jump, plus a sample at the start and after every flow step.
    Full,
}

/// The observed state at hybrid time `(t, j)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "Q: Display, S: Serialize"))]
pub struct Sample<Q, S> {
    /// Continuous time.
    pub t: f64,
    /// Number of jumps so far.
    pub j: u64,
    /// Current mode.
    #[serde(serialize_with = "display")]
    pub mode: Q,
    /// What the observer saw.
    pub state: S,
}

/// One jump, from `(t, j)` to `(t, j + 1)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "Q: Display, S: Serialize"))]
pub struct Jump<Q, S> {
    /// Continuous time of the jump.
    pub t: f64,
    /// Jumps before this one.
    pub j: u64,
    /// The edge taken.
    #[serde(skip)]
    pub edge: EdgeId,
    /// Its label (serialised as `edge`).
    #[serde(rename = "edge")]
    pub label: String,
    /// Source mode.
    #[serde(serialize_with = "display")]
    pub from: Q,
    /// Target mode.
    #[serde(serialize_with = "display")]
    pub to: Q,
    /// Observed state before the reset (the guard held here).
    pub before: S,
    /// Observed state after the reset.
    pub after: S,
}

/// What a run recorded (see [`TraceLevel`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "Q: Display, S: Serialize"))]
pub struct Trace<Q, S> {
    /// Samples (only with [`TraceLevel::Full`]).
    pub samples: Vec<Sample<Q, S>>,
    /// Jumps (with [`TraceLevel::Jumps`] and [`TraceLevel::Full`]).
    pub jumps: Vec<Jump<Q, S>>,
}

impl<Q, S> Default for Trace<Q, S> {
    fn default() -> Self {
        Trace {
            samples: Vec::new(),
            jumps: Vec::new(),
        }
    }
}

impl<Q: Copy, S> Trace<Q, S> {
    /// The sequence of modes visited, from the recorded jumps (or the first
    /// sample when there was no jump).
    pub fn mode_sequence(&self) -> Vec<Q> {
        match self.jumps.first() {
            Some(first) => std::iter::once(first.from)
                .chain(self.jumps.iter().map(|j| j.to))
                .collect(),
            None => self.samples.first().map(|s| s.mode).into_iter().collect(),
        }
    }
}

/// The result of one run.
#[derive(Debug, Clone)]
pub struct Run<Q, X, S> {
    /// The mode the run ended in.
    pub final_mode: Q,
    /// The state it ended in.
    pub state: X,
    /// Why it ended.
    pub termination: Termination<Q>,
    /// What was recorded.
    pub trace: Trace<Q, S>,
    /// How often each edge was taken, in declaration order (edges never
    /// taken are listed with 0).
    pub edge_counts: Vec<EdgeCount>,
    /// Flow steps taken.
    pub steps: u64,
    /// Jumps taken.
    pub jumps: u64,
    /// Continuous time at the end.
    pub t: f64,
}

/// How often a run took one edge.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EdgeCount {
    /// The edge.
    pub edge: EdgeId,
    /// Its label, for a person reading the count.
    pub label: String,
    /// Times taken.
    pub count: u64,
}

impl<Q, X, S> Run<Q, X, S> {
    /// How often the edge labelled `label` was taken (`None`: no such edge).
    pub fn count(&self, label: &str) -> Option<u64> {
        self.edge_counts
            .iter()
            .find(|c| c.label == label)
            .map(|c| c.count)
    }

    /// How often edge `edge` was taken (`None`: no such edge).
    pub fn count_of(&self, edge: EdgeId) -> Option<u64> {
        self.edge_counts
            .iter()
            .find(|c| c.edge == edge)
            .map(|c| c.count)
    }
}
