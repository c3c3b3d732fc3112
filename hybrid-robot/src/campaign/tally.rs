//! A campaign's totals: per controller over a set of paths, added up one
//! path at a time (and over shards), with the derived rates and ratios
//! recomputed from the counts.

use super::RunEnd;
use super::compare::{PairComparison, pairs_of};
use super::paths::PathKind;
use super::report::{CampaignHeader, CampaignReport, Unexpected};
use super::run::PathResult;
use crate::controller::{ControllerMode, KfMode};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The runs' own bookkeeping against their counts: each run's lower bounds
/// built from its reach points, its motion outside DSM periods and its
/// largest period motion (proofs on `KfState::target_reached` and
/// `Counters::lower_bound_probe_moves`). A run below them means its motion
/// was booked wrong; they depend on the run, so they compare no controllers.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Consistency {
    /// Total of the runs' booked lower bounds on control periods.
    pub lower_bound_control_periods: u64,
    /// Total of the runs' booked lower bounds on probe moves.
    pub lower_bound_probe_moves: u64,
    /// `control_periods / lower_bound_control_periods`.
    pub control_periods_over_lower_bound: Option<f64>,
    /// `probe_moves / lower_bound_probe_moves`.
    pub probe_moves_over_lower_bound: Option<f64>,
    /// Runs that used fewer control periods or probe moves than their
    /// booked lower bounds: 0 unless the bookkeeping or a proof is wrong.
    pub runs_below_bound: u64,
}

impl Consistency {
    fn add(&mut self, r: &PathResult) {
        self.lower_bound_control_periods += r.lower_bound_control_periods;
        self.lower_bound_probe_moves += r.lower_bound_probe_moves;
        self.runs_below_bound += u64::from(r.below_bound());
    }

    fn absorb(&mut self, o: &Consistency) {
        self.lower_bound_control_periods += o.lower_bound_control_periods;
        self.lower_bound_probe_moves += o.lower_bound_probe_moves;
        self.runs_below_bound += o.runs_below_bound;
    }

    fn finish(&mut self, control_periods: u64, probe_moves: u64) {
        self.control_periods_over_lower_bound = ratio(
            control_periods as f64,
            self.lower_bound_control_periods as f64,
        );
        self.probe_moves_over_lower_bound =
            ratio(probe_moves as f64, self.lower_bound_probe_moves as f64);
    }
}

/// Aggregates for one controller over a set of paths. The counts add up
/// over disjoint sets of paths; the rates and ratios are derived from them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerTotals {
    /// Paths run.
    pub paths: u64,
    /// Feasible paths (inside + needs-bend).
    pub feasible_paths: u64,
    /// Feasible paths that ended in q5.
    pub succeeded: u64,
    /// `succeeded / feasible_paths` (`None` without a feasible path).
    pub success_rate: Option<f64>,
    /// Runs that ended as their kind predicts.
    pub as_predicted: u64,
    /// Total probe moves.
    pub probe_moves: u64,
    /// Total DSM periods.
    pub control_periods: u64,
    /// Total Jacobian estimations.
    pub jacobian_estimations: u64,
    /// Total bends.
    pub bends: u64,
    /// Total of the paths' bounds on control periods (`path_bound`, from
    /// each path alone: the same for every controller on the same paths).
    pub path_bound: u64,
    /// `control_periods / path_bound`.
    pub control_periods_over_path_bound: Option<f64>,
    /// Runs with a DSM period that moved the tool more than the path
    /// bound's step cap (which the bound does not cover).
    pub runs_exceeding_cap: u64,
    /// Total of what the path bound proves for each run
    /// (`PathResult::path_bound_for_run`).
    pub path_bound_for_runs: u64,
    /// Runs the path bound covers as they stand: no period over the cap
    /// and no motion outside the periods.
    pub runs_covered_by_path_bound: u64,
    /// Runs whose tool moved outside the periods (probes, bends, resets),
    /// which the path bound does not cover.
    pub runs_moving_outside_periods: u64,
    /// Runs that used fewer control periods than the path bound proves for
    /// them (`PathResult::path_bound_for_run`): 0 unless the bound or the
    /// run's bookkeeping is wrong.
    pub runs_below_path_bound: u64,
    /// Paths whose bound rests on the leg-by-leg count alone: the solve gave
    /// no dual point the exact check accepted.
    pub paths_without_length_certificate: u64,
    /// Total of the paths' reference periods (the ideal walker of
    /// `reference_control_periods`; not a bound).
    pub reference_control_periods: u64,
    /// `control_periods / reference_control_periods`.
    pub control_periods_over_reference: Option<f64>,
    /// Runs ended as predicted that used fewer control periods than the
    /// path's reference (possible: the reference is not a bound).
    pub runs_below_reference: u64,
    /// Checks of the runs' own bookkeeping: figures built from each run's
    /// reach points and motion, not yardsticks of performance.
    pub consistency: Consistency,
    /// The largest end-effector motion of one DSM period in any run, mm.
    pub max_period_motion_mm: f64,
    /// Mean probe moves per path.
    pub probe_moves_per_path: Option<f64>,
    /// Mean control periods per path.
    pub control_periods_per_path: Option<f64>,
    /// Mean bends per path.
    pub bends_per_path: Option<f64>,
    /// Total wall time of the runs, ms.
    pub wall_time_ms: f64,
    /// Final mode to count.
    pub final_modes: BTreeMap<KfMode, u64>,
    /// How the runs ended (`q5`, `q6`, `budget_bends`, `step_budget_in_q2`,
    /// ...) to count.
    pub ended: BTreeMap<RunEnd, u64>,
    /// Edge label to times taken.
    pub edges: BTreeMap<String, u64>,
}

/// `a / b`, `None` when `b` is 0 or the quotient is not finite.
pub(super) fn ratio(a: f64, b: f64) -> Option<f64> {
    let r = a / b;
    (b != 0.0 && r.is_finite()).then_some(r)
}

impl ControllerTotals {
    pub(super) fn add(&mut self, r: &PathResult) {
        self.paths += 1;
        if r.kind.feasible() {
            self.feasible_paths += 1;
            if r.final_mode == KfMode::Q5 {
                self.succeeded += 1;
            }
        }
        self.as_predicted += u64::from(r.as_predicted);
        self.probe_moves += r.probe_moves;
        self.control_periods += r.control_periods;
        self.jacobian_estimations += r.jacobian_estimations;
        self.bends += r.bends;
        self.wall_time_ms += r.wall_time_ms;
        self.path_bound += r.path_bound;
        self.runs_exceeding_cap += u64::from(r.exceeded_cap);
        self.path_bound_for_runs += r.path_bound_for_run;
        self.runs_covered_by_path_bound += u64::from(r.covered_by_path_bound());
        self.runs_moving_outside_periods += u64::from(r.outside_motion_mm > 0.0);
        self.runs_below_path_bound += u64::from(r.below_path_bound());
        self.paths_without_length_certificate += u64::from(!r.path_bound_certified);
        self.reference_control_periods += r.reference_control_periods;
        self.consistency.add(r);
        self.runs_below_reference +=
            u64::from(r.as_predicted && r.control_periods < r.reference_control_periods);
        self.max_period_motion_mm = self.max_period_motion_mm.max(r.max_period_motion_mm);
        *self.final_modes.entry(r.final_mode).or_default() += 1;
        *self.ended.entry(r.end.clone()).or_default() += 1;
        for (e, c) in &r.edges {
            *self.edges.entry(e.clone()).or_default() += c;
        }
    }

    pub(super) fn absorb(&mut self, o: &ControllerTotals) {
        self.paths += o.paths;
        self.feasible_paths += o.feasible_paths;
        self.succeeded += o.succeeded;
        self.as_predicted += o.as_predicted;
        self.probe_moves += o.probe_moves;
        self.control_periods += o.control_periods;
        self.jacobian_estimations += o.jacobian_estimations;
        self.bends += o.bends;
        self.wall_time_ms += o.wall_time_ms;
        self.path_bound += o.path_bound;
        self.runs_exceeding_cap += o.runs_exceeding_cap;
        self.path_bound_for_runs += o.path_bound_for_runs;
        self.runs_covered_by_path_bound += o.runs_covered_by_path_bound;
        self.runs_moving_outside_periods += o.runs_moving_outside_periods;
        self.runs_below_path_bound += o.runs_below_path_bound;
        self.paths_without_length_certificate += o.paths_without_length_certificate;
        self.reference_control_periods += o.reference_control_periods;
        self.consistency.absorb(&o.consistency);
        self.runs_below_reference += o.runs_below_reference;
        self.max_period_motion_mm = self.max_period_motion_mm.max(o.max_period_motion_mm);
        for (q, v) in &o.final_modes {
            *self.final_modes.entry(*q).or_default() += v;
        }
        for (e, v) in &o.ended {
            *self.ended.entry(e.clone()).or_default() += v;
        }
        for (k, v) in &o.edges {
            *self.edges.entry(k.clone()).or_default() += v;
        }
    }

    /// Recomputes the derived figures from the counts.
    pub(super) fn finish(&mut self) {
        let paths = self.paths as f64;
        self.success_rate = ratio(self.succeeded as f64, self.feasible_paths as f64);
        self.control_periods_over_reference = ratio(
            self.control_periods as f64,
            self.reference_control_periods as f64,
        );
        self.control_periods_over_path_bound =
            ratio(self.control_periods as f64, self.path_bound as f64);
        self.consistency
            .finish(self.control_periods, self.probe_moves);
        self.probe_moves_per_path = ratio(self.probe_moves as f64, paths);
        self.control_periods_per_path = ratio(self.control_periods as f64, paths);
        self.bends_per_path = ratio(self.bends as f64, paths);
    }
}

/// Totals per controller.
pub type PerController = BTreeMap<ControllerMode, ControllerTotals>;

/// A campaign's totals so far, one path at a time.
pub(super) struct Tally {
    pub(super) all: PerController,
    pub(super) by_kind: BTreeMap<PathKind, PerController>,
    pub(super) pairs: BTreeMap<String, PairComparison>,
    pub(super) unexpected: Vec<Unexpected>,
}

impl Tally {
    /// An empty tally for campaigns of these controllers.
    pub(super) fn new(controllers: &[ControllerMode]) -> Tally {
        Tally {
            all: BTreeMap::new(),
            by_kind: BTreeMap::new(),
            pairs: pairs_of(controllers)
                .into_iter()
                .map(|p| (p.key(), p))
                .collect(),
            unexpected: Vec::new(),
        }
    }

    /// Adds the runs of one path, one per controller.
    pub(super) fn add_path(&mut self, runs: &[PathResult]) {
        for r in runs {
            self.all.entry(r.controller).or_default().add(r);
            self.by_kind
                .entry(r.kind)
                .or_default()
                .entry(r.controller)
                .or_default()
                .add(r);
            if !r.as_predicted {
                self.unexpected.push(Unexpected::from(r));
            }
        }
        for pair in self.pairs.values_mut() {
            pair.add_path(runs);
        }
    }

    pub(super) fn into_report(
        mut self,
        header: CampaignHeader,
        wall_time_s: f64,
    ) -> CampaignReport {
        self.unexpected.sort_by_key(|a| (a.index, a.controller));
        CampaignReport::assemble(header, self, wall_time_s)
    }
}
