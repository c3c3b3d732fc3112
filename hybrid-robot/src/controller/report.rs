//! What a run of the kinematic-free controller leaves behind: the summary,
//! the per-period trace and the bends, as plain serde data (the command
//! writes them as `summary.json`, `trace.json`, `trace.csv` and the figures).

use super::KfMode;
use super::params::ControllerMode;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Why a bending operation was triggered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BendCause {
    /// The target looked unreachable (eq. 6).
    Q1,
    /// A joint reached its limit (eq. 7).
    Q2,
}

/// One bending operation (mode q3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BendRecord {
    /// The target being tracked, 1-based.
    pub target: usize,
    /// What triggered the bend.
    pub cause: BendCause,
    /// Effective length of link 1 before, mm.
    pub l1_before_mm: f64,
    /// Effective length of link 1 after, mm.
    pub l1_after_mm: f64,
    /// The control period at which it happened.
    pub period: u64,
    /// End-effector position just before (`x_k^-`), world mm.
    pub end_effector_before: [f64; 3],
    /// End-effector position just after (`x_k^+`), world mm.
    pub end_effector_after: [f64; 3],
    /// How the optimiser ended (`converged`, `iteration_bound`, `infeasible: ...`).
    pub outcome: String,
    /// Whether link 1 was bent. Under the default and oracle semantics a
    /// visit of q3 whose eq. 23 result is within `min_bend_change_mm` of the
    /// current `L1` leaves the link as it is and is no bend; it is kept
    /// here, with `made = false`, because the visit (and its eq. 11 reset)
    /// happened. The paper's semantics bend on every visit.
    #[serde(default = "made_by_default")]
    pub made: bool,
}

fn made_by_default() -> bool {
    true
}

impl BendRecord {
    /// The visits of q3 in `records` that bent link 1.
    pub fn made(records: &[BendRecord]) -> impl Iterator<Item = &BendRecord> {
        records.iter().filter(|b| b.made)
    }
}

/// The state of the run after one step of any mode (one row of `trace.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeriodRecord {
    /// Control periods elapsed (hybrid time t).
    pub period: u64,
    /// Jumps taken so far (hybrid time j).
    pub jump: u64,
    /// The mode this step ran in (`q1` … `q6` in files).
    pub mode: KfMode,
    /// The target being tracked, 1-based (0 once the path is done).
    pub target: usize,
    /// Joint values, rad.
    pub joints: [f64; 4],
    /// End-effector position as the camera saw it, world mm.
    pub end_effector: [f64; 3],
    /// Position of the current target, world mm.
    pub target_position: [f64; 3],
    /// `|x_tar - x_cur|`, mm.
    pub error_mm: f64,
}

/// One discrete transition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JumpRecord {
    /// Control periods elapsed at the jump.
    pub period: u64,
    /// Index of this jump (1-based).
    pub jump: u64,
    /// Edge label (e.g. `q2->q4`).
    pub edge: String,
    /// Source mode.
    pub from: KfMode,
    /// Target mode.
    pub to: KfMode,
    /// State before the reset.
    pub before: PeriodRecord,
    /// State after the reset.
    pub after: PeriodRecord,
}

/// The hybrid execution: every step and every jump.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TraceRecord {
    /// One record per step of a mode's flow (DSM periods, JEM, BOM, q4).
    pub steps: Vec<PeriodRecord>,
    /// Every jump in order.
    pub jumps: Vec<JumpRecord>,
}

/// The run's summary (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// `paper`, `default` or `oracle`.
    pub controller_mode: ControllerMode,
    /// Final mode (`q5`, `q6`, …).
    pub final_mode: KfMode,
    /// Termination cause, in words.
    pub termination: String,
    /// Number of targets in the path.
    pub targets_total: usize,
    /// Targets reached within `r_th`.
    pub targets_reached: usize,
    /// The target declared infeasible (1-based), if the run ended in q6.
    pub infeasible_target: Option<usize>,
    /// Why the path was declared infeasible.
    pub infeasible_reason: Option<String>,
    /// Control periods (DSM steps).
    pub control_periods: u64,
    /// Probe moves made by JEM.
    pub probe_moves: u64,
    /// Jacobian estimations (visits of q1).
    pub jacobian_estimations: u64,
    /// Every bending operation.
    pub bends: Vec<BendRecord>,
    /// Times the friction lock gave way under load (link shape changed with no bend).
    pub sags: u64,
    /// A lower bound on this run's control periods, proved for every run:
    /// over the targets reached, `ceil((|P_j - P_{j-1}| - M_j) / s_j)` with
    /// `P_j` the reach points, `M_j` the end effector's motion outside DSM
    /// periods and `s_j` the larger of the step cap and the largest period
    /// motion while target `j` was tracked (proof on `KfState::target_reached`).
    pub lower_bound_control_periods: u64,
    /// A lower bound on this run's probe moves, proved for every run: `n (1 +
    /// bends)` for the kinematic-free semantics, 0 for the oracle (proof on
    /// `Counters::lower_bound_probe_moves`).
    pub lower_bound_probe_moves: u64,
    /// The largest end-effector motion of one DSM period, mm (the step cap
    /// bounds the desired motion only; this is what the camera saw).
    pub max_period_motion_mm: f64,
    /// The end effector's total motion outside DSM periods (probe moves,
    /// bends, eq. 11 resets), mm.
    #[serde(default)]
    pub outside_motion_mm: f64,
    /// Edge label to the number of times it was taken.
    pub edges: BTreeMap<String, u64>,
    /// Largest `|x_tar - x|` at the moment a target counted as reached, mm.
    pub max_error_at_reach_mm: f64,
    /// Wall time of the run, ms.
    pub wall_time_ms: f64,
}

/// Everything a run produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    /// The summary.
    pub summary: Summary,
    /// The path tracked, world mm.
    pub path: Vec<[f64; 3]>,
    /// The hybrid execution (empty when tracing was off).
    pub trace: TraceRecord,
}
