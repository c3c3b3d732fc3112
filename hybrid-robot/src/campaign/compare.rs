//! Comparisons of two controllers on the same paths: the numerator's totals
//! over the denominator's, on the paths where both ended as the path's kind
//! predicts (a like-for-like comparison: a run that gives up early costs
//! little), per kind and over all of them.

use super::paths::PathKind;
use super::run::PathResult;
use super::tally::ratio;
use crate::controller::ControllerMode;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What is compared of one controller.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Side {
    /// DSM periods.
    pub control_periods: u64,
    /// Probe moves.
    pub probe_moves: u64,
    /// Bends.
    pub bends: u64,
    /// Jacobian estimations.
    pub jacobian_estimations: u64,
    /// Wall time, ms.
    pub wall_time_ms: f64,
}

impl Side {
    fn add(&mut self, r: &PathResult) {
        self.control_periods += r.control_periods;
        self.probe_moves += r.probe_moves;
        self.bends += r.bends;
        self.jacobian_estimations += r.jacobian_estimations;
        self.wall_time_ms += r.wall_time_ms;
    }

    fn absorb(&mut self, o: &Side) {
        self.control_periods += o.control_periods;
        self.probe_moves += o.probe_moves;
        self.bends += o.bends;
        self.jacobian_estimations += o.jacobian_estimations;
        self.wall_time_ms += o.wall_time_ms;
    }
}

/// Two controllers over a set of paths on which both ended as predicted.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairTotals {
    /// Paths on which both ended as their kind predicts.
    pub paths: u64,
    /// The numerator's totals on them.
    pub numerator: Side,
    /// The denominator's totals on them.
    pub denominator: Side,
    /// Numerator over denominator for `control_periods`, `probe_moves`,
    /// `bends`, `jacobian_estimations` and `wall_time_ms` (a ratio whose
    /// denominator is 0 is left out).
    pub ratio: BTreeMap<String, f64>,
}

impl PairTotals {
    fn absorb(&mut self, o: &PairTotals) {
        self.paths += o.paths;
        self.numerator.absorb(&o.numerator);
        self.denominator.absorb(&o.denominator);
    }

    fn finish(&mut self) {
        let (n, d) = (&self.numerator, &self.denominator);
        let pairs = [
            (
                "control_periods",
                n.control_periods as f64,
                d.control_periods as f64,
            ),
            ("probe_moves", n.probe_moves as f64, d.probe_moves as f64),
            ("bends", n.bends as f64, d.bends as f64),
            (
                "jacobian_estimations",
                n.jacobian_estimations as f64,
                d.jacobian_estimations as f64,
            ),
            ("wall_time_ms", n.wall_time_ms, d.wall_time_ms),
        ];
        self.ratio = pairs
            .into_iter()
            .filter_map(|(k, a, b)| ratio(a, b).map(|r| (k.to_string(), r)))
            .collect();
    }
}

/// One controller against another (`default/oracle`, `default/paper`, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairComparison {
    /// The controller whose totals are divided.
    pub numerator: ControllerMode,
    /// The controller they are divided by.
    pub denominator: ControllerMode,
    /// Over every path on which both ended as predicted.
    pub all: PairTotals,
    /// The same per kind of path.
    pub by_kind: BTreeMap<PathKind, PairTotals>,
}

/// The order of the denominators: every controller is compared with the
/// oracle, the paper with its bounds with the paper as printed, and the
/// default with both.
fn rank(m: ControllerMode) -> u8 {
    match m {
        ControllerMode::Oracle => 0,
        ControllerMode::Paper => 1,
        ControllerMode::PaperBounded => 2,
        ControllerMode::Default => 3,
    }
}

/// The pairs compared in a campaign of `controllers`: each controller over
/// every one ranked before it (oracle, then paper), e.g. `default/oracle`,
/// `paper/oracle` and `default/paper` for all three.
pub fn pairs_of(controllers: &[ControllerMode]) -> Vec<PairComparison> {
    let mut out = Vec::new();
    for &n in controllers {
        for &d in controllers {
            if rank(d) < rank(n) {
                out.push(PairComparison {
                    numerator: n,
                    denominator: d,
                    all: PairTotals::default(),
                    by_kind: BTreeMap::new(),
                });
            }
        }
    }
    out
}

impl PairComparison {
    /// `numerator/denominator`, the key of the JSON report.
    pub fn key(&self) -> String {
        format!("{}/{}", self.numerator, self.denominator)
    }

    /// Adds one path's runs (one per controller) when both of the pair ran
    /// it and ended as predicted.
    pub(super) fn add_path(&mut self, runs: &[PathResult]) {
        let find = |m: ControllerMode| runs.iter().find(|r| r.controller == m);
        let (Some(n), Some(d)) = (find(self.numerator), find(self.denominator)) else {
            return;
        };
        if !(n.as_predicted && d.as_predicted) {
            return;
        }
        for totals in [&mut self.all, self.by_kind.entry(n.kind).or_default()] {
            totals.paths += 1;
            totals.numerator.add(n);
            totals.denominator.add(d);
        }
    }

    pub(super) fn absorb(&mut self, o: &PairComparison) {
        self.all.absorb(&o.all);
        for (k, t) in &o.by_kind {
            self.by_kind.entry(*k).or_default().absorb(t);
        }
    }

    pub(super) fn finish(&mut self) {
        self.all.finish();
        self.by_kind.values_mut().for_each(PairTotals::finish);
    }
}
