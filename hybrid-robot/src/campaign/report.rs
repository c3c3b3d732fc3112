//! A campaign's report: what `campaign --json` prints, how shard reports
//! merge into the unsharded one, and the text form.

use super::CampaignError;
use super::compare::PairComparison;
use super::paths::PathKind;
use super::run::PathResult;
use super::shard::Shard;
use super::tally::{ControllerTotals, PerController, Tally};
use crate::controller::{ControllerMode, KfMode};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

/// What identifies a campaign (the shards of one campaign share it but for
/// `shard` and `paths_run`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignHeader {
    /// Paths in the whole campaign.
    pub paths: u64,
    /// Targets per path.
    pub targets: usize,
    /// Seed.
    pub seed: u64,
    /// The kinds of path run.
    pub kinds: Vec<PathKind>,
    /// The controllers run on every path.
    pub controllers: Vec<ControllerMode>,
    /// The step cap of the path bound, mm: the largest any controller
    /// commands under the campaign's parameters.
    pub path_bound_step_mm: f64,
    /// The radius of each target's ball, mm.
    pub r_th_mm: f64,
    /// The shard this report covers (`None`: the whole campaign).
    pub shard: Option<Shard>,
    /// Paths this report covers.
    pub paths_run: u64,
}

/// A run that ended other than as its kind predicts, and how to replay it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Unexpected {
    /// Index in the campaign.
    pub index: Option<u64>,
    /// The path's seed.
    pub seed: u64,
    /// Its kind.
    pub kind: PathKind,
    /// The controller.
    pub controller: ControllerMode,
    /// Final mode.
    pub final_mode: KfMode,
    /// How it ended.
    pub end: super::RunEnd,
    /// Termination cause, in words.
    pub termination: String,
    /// The predicted final mode.
    pub expected_mode: KfMode,
    /// The infeasible target, if any.
    pub infeasible_target: Option<usize>,
    /// The predicted infeasible target.
    pub expected_infeasible_target: Option<usize>,
    /// Targets reached.
    pub targets_reached: usize,
    /// Bends.
    pub bends: u64,
    /// The command that replays this run with its full trace.
    pub replay: String,
}

impl From<&PathResult> for Unexpected {
    fn from(r: &PathResult) -> Unexpected {
        Unexpected {
            index: r.index,
            seed: r.seed,
            kind: r.kind,
            controller: r.controller,
            final_mode: r.final_mode,
            end: r.end.clone(),
            termination: r.termination.clone(),
            expected_mode: r.expected_mode,
            infeasible_target: r.infeasible_target,
            expected_infeasible_target: r.expected_infeasible_target,
            targets_reached: r.targets_reached,
            bends: r.bends,
            replay: r.replay_command(),
        }
    }
}

/// The ten edges of Fig. 3.
pub const EDGES: [&str; 10] = [
    "q1->q2", "q1->q3", "q1->q6", "q2->q1", "q2->q3", "q2->q4", "q2->q6", "q3->q1", "q4->q2",
    "q4->q5",
];

/// The path bound of a campaign's paths: the fewest control periods any
/// tool that moves at most `header.path_bound_step_mm` per period, and only
/// in periods, needs to enter every target's ball in order, summed over the
/// paths (it depends on the paths alone, so every controller's totals carry
/// the same figure).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathBoundTotals {
    /// Over every path.
    pub all: u64,
    /// Per kind of path.
    pub by_kind: BTreeMap<PathKind, u64>,
}

/// A campaign's report (what `campaign --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignReport {
    /// Which campaign.
    pub header: CampaignHeader,
    /// Totals per controller over every path.
    pub controllers: PerController,
    /// The same per kind of path (`inside`, `needs_bend`, `beyond`).
    pub by_kind: BTreeMap<PathKind, PerController>,
    /// The paths' bound on control periods, per kind and over all.
    pub path_bound: PathBoundTotals,
    /// Each controller against those ranked before it (`default/oracle`,
    /// `paper/oracle`, `default/paper`), on the paths where both ended as
    /// predicted.
    pub pairs: BTreeMap<String, PairComparison>,
    /// Edges of Fig. 3 never taken by any run.
    pub edges_never_taken: Vec<String>,
    /// Runs that ended other than as their kind predicts, by index.
    pub unexpected: Vec<Unexpected>,
    /// Wall time of the campaign, s (merged: the sum of the shards').
    pub wall_time_s: f64,
    /// Paths per second (each path counted once, however many controllers ran it).
    pub paths_per_second: f64,
}

impl CampaignReport {
    /// Aggregates a set of per-path results.
    pub fn from_results(header: CampaignHeader, results: &[PathResult], wall_time_s: f64) -> Self {
        // The runs of each path (by index and seed), in the order given.
        let mut paths: BTreeMap<(Option<u64>, u64), Vec<PathResult>> = BTreeMap::new();
        for r in results {
            paths.entry((r.index, r.seed)).or_default().push(r.clone());
        }
        let mut tally = Tally::new(&header.controllers);
        for runs in paths.values() {
            tally.add_path(runs);
        }
        tally.into_report(header, wall_time_s)
    }

    pub(super) fn assemble(header: CampaignHeader, tally: Tally, wall_time_s: f64) -> Self {
        let Tally {
            mut all,
            mut by_kind,
            mut pairs,
            unexpected,
        } = tally;
        all.values_mut().for_each(ControllerTotals::finish);
        for per in by_kind.values_mut() {
            per.values_mut().for_each(ControllerTotals::finish);
        }
        pairs.values_mut().for_each(PairComparison::finish);
        let edges_never_taken = EDGES
            .iter()
            .filter(|e| {
                all.values()
                    .all(|t| t.edges.get(**e).copied().unwrap_or(0) == 0)
            })
            .map(|e| e.to_string())
            .collect();
        // The bound is each path's, so any controller's totals carry it.
        let first = header.controllers.first();
        let bound_of =
            |per: &PerController| first.and_then(|m| per.get(m)).map_or(0, |t| t.path_bound);
        let path_bound = PathBoundTotals {
            all: bound_of(&all),
            by_kind: by_kind.iter().map(|(k, per)| (*k, bound_of(per))).collect(),
        };
        let paths_per_second = if wall_time_s > 0.0 {
            header.paths_run as f64 / wall_time_s
        } else {
            0.0
        };
        CampaignReport {
            header,
            controllers: all,
            by_kind,
            path_bound,
            pairs,
            edges_never_taken,
            unexpected,
            wall_time_s,
            paths_per_second,
        }
    }

    /// Merges the reports of the `N` shards of one campaign (each exactly
    /// once) into the report an unsharded run gives; the wall time is the
    /// sum of the shards'. An unsharded report merges alone.
    pub fn merge(reports: &[CampaignReport]) -> Result<CampaignReport, CampaignError> {
        let first = reports
            .first()
            .ok_or_else(|| CampaignError::Merge("no report given".into()))?;
        let key = |h: &CampaignHeader| CampaignHeader {
            shard: None,
            paths_run: 0,
            ..h.clone()
        };
        let header = key(&first.header);
        let count = first.header.shard.unwrap_or_default().count;
        let mut seen = BTreeSet::new();
        let mut tally = Tally::new(&header.controllers);
        let mut wall = 0.0;
        let mut paths_run = 0;
        for r in reports {
            if key(&r.header) != header {
                return Err(CampaignError::Merge(format!(
                    "reports of different campaigns: {} and {}",
                    describe_header(&header),
                    describe_header(&r.header)
                )));
            }
            let shard = r.header.shard.unwrap_or_default();
            if shard.count != count {
                return Err(CampaignError::Merge(format!(
                    "shards of different splits: {} and {shard}",
                    first.header.shard.unwrap_or_default()
                )));
            }
            if !seen.insert(shard.index) {
                return Err(CampaignError::Merge(format!(
                    "shard {shard} is given twice"
                )));
            }
            for (m, t) in &r.controllers {
                tally.all.entry(*m).or_default().absorb(t);
            }
            for (k, per) in &r.by_kind {
                let mine = tally.by_kind.entry(*k).or_default();
                for (m, t) in per {
                    mine.entry(*m).or_default().absorb(t);
                }
            }
            for (k, p) in &r.pairs {
                match tally.pairs.get_mut(k) {
                    Some(mine) => mine.absorb(p),
                    None => {
                        return Err(CampaignError::Merge(format!(
                            "comparison `{k}` does not belong to a campaign of {}",
                            describe_header(&header)
                        )));
                    }
                }
            }
            tally.unexpected.extend(r.unexpected.iter().cloned());
            wall += r.wall_time_s;
            paths_run += r.header.paths_run;
        }
        let missing: Vec<String> = (1..=count)
            .filter(|k| !seen.contains(k))
            .map(|k| format!("{k}/{count}"))
            .collect();
        if !missing.is_empty() {
            return Err(CampaignError::Merge(format!(
                "shards missing: {}",
                missing.join(", ")
            )));
        }
        let header = CampaignHeader {
            paths_run,
            ..header
        };
        Ok(tally.into_report(header, wall))
    }
}

fn describe_header(h: &CampaignHeader) -> String {
    let kinds: Vec<&str> = h.kinds.iter().map(|k| k.name()).collect();
    let controllers: Vec<&str> = h.controllers.iter().map(|c| c.name()).collect();
    format!(
        "{} paths of {} targets, seed {}, kinds {}, controllers {}",
        h.paths,
        h.targets,
        h.seed,
        kinds.join(","),
        controllers.join(",")
    )
}

fn pct(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{:.1}%", 100.0 * v))
}

fn times(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.2}x"))
}

impl fmt::Display for CampaignReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let h = &self.header;
        write!(f, "campaign: {}", describe_header(h))?;
        match h.shard {
            Some(s) => writeln!(f, ", shard {s} ({} paths)", h.paths_run)?,
            None => writeln!(f)?,
        }
        writeln!(
            f,
            "{:<11} {:<10} {:>6} {:>8} {:>9} {:>9} {:>7} {:>6} {:>6} {:>9} {:>7} {:>8} {:>6}",
            "kind",
            "controller",
            "paths",
            "success",
            "periods",
            "path bnd",
            "x path",
            "below",
            "> cap",
            "reference",
            "x ref",
            "probes",
            "bends"
        )?;
        let mut rows: Vec<(String, &PerController)> = self
            .by_kind
            .iter()
            .map(|(k, c)| (k.name().to_string(), c))
            .collect();
        rows.push(("all".to_string(), &self.controllers));
        for (kind, per) in rows {
            for name in &h.controllers {
                let Some(t) = per.get(name) else {
                    continue;
                };
                writeln!(
                    f,
                    "{:<11} {:<10} {:>6} {:>8} {:>9} {:>9} {:>7} {:>6} {:>6} {:>9} {:>7} {:>8} {:>6}",
                    kind,
                    name.name(),
                    t.paths,
                    pct(t.success_rate),
                    t.control_periods,
                    t.path_bound,
                    times(t.control_periods_over_path_bound),
                    t.runs_below_path_bound,
                    t.runs_exceeding_cap,
                    t.reference_control_periods,
                    times(t.control_periods_over_reference),
                    t.probe_moves,
                    t.bends
                )?;
            }
        }
        writeln!(
            f,
            "(path bnd: the fewest periods of {} mm to enter every {} mm ball in order, from the paths alone; \
             below: runs within the cap under it; > cap: runs with a period over {} mm, which it does not cover; \
             reference: the ideal walker from each previous target, not a bound)",
            h.path_bound_step_mm, h.r_th_mm, h.path_bound_step_mm
        )?;
        let consistency: Vec<String> = h
            .controllers
            .iter()
            .filter_map(|m| {
                self.controllers.get(m).map(|t| {
                    format!(
                        "{m} {} of {} runs (periods {}, probes {})",
                        t.consistency.runs_below_bound,
                        t.paths,
                        times(t.consistency.control_periods_over_lower_bound),
                        times(t.consistency.probe_moves_over_lower_bound)
                    )
                })
            })
            .collect();
        writeln!(
            f,
            "consistency: runs below the counts booked from their own motion: {}",
            consistency.join(", ")
        )?;
        for (key, p) in &self.pairs {
            let r = |t: &super::compare::PairTotals, k: &str| {
                t.ratio.get(k).map_or("-".into(), |v| format!("{v:.3}"))
            };
            let mut kinds: Vec<String> = p
                .by_kind
                .iter()
                .map(|(k, t)| format!("{k} {}", r(t, "control_periods")))
                .collect();
            if kinds.is_empty() {
                kinds.push("-".into());
            }
            writeln!(
                f,
                "{key}: on the {} paths where both ended as predicted: periods {}, probes {}, bends {}, wall {}; periods by kind: {}",
                p.all.paths,
                r(&p.all, "control_periods"),
                r(&p.all, "probe_moves"),
                r(&p.all, "bends"),
                r(&p.all, "wall_time_ms"),
                kinds.join(", ")
            )?;
        }
        for name in &h.controllers {
            let Some(t) = self.controllers.get(name) else {
                continue;
            };
            let ended: Vec<String> = t.ended.iter().map(|(k, v)| format!("{k}: {v}")).collect();
            writeln!(f, "{name}: ended {}", ended.join(", "))?;
            writeln!(
                f,
                "{name}: per path {:.2} bends, {:.1} probe moves, {:.1} control periods; largest period motion {:.2} mm",
                t.bends_per_path.unwrap_or(0.0),
                t.probe_moves_per_path.unwrap_or(0.0),
                t.control_periods_per_path.unwrap_or(0.0),
                t.max_period_motion_mm
            )?;
            let cover: Vec<String> = EDGES
                .iter()
                .map(|e| format!("{e} {}", t.edges.get(*e).copied().unwrap_or(0)))
                .collect();
            writeln!(f, "{name}: edges {}", cover.join(", "))?;
        }
        let taken = EDGES.len() - self.edges_never_taken.len();
        if self.edges_never_taken.is_empty() {
            writeln!(f, "edge coverage: {taken} of {} edges taken", EDGES.len())?;
        } else {
            writeln!(
                f,
                "edge coverage: {taken} of {} edges taken; never: {}",
                EDGES.len(),
                self.edges_never_taken.join(", ")
            )?;
        }
        writeln!(
            f,
            "unexpected: {} runs ended other than as their kind predicts",
            self.unexpected.len()
        )?;
        const LISTED: usize = 20;
        for u in self.unexpected.iter().take(LISTED) {
            let expected = match u.expected_infeasible_target {
                Some(t) => format!("{} at target {t}", u.expected_mode),
                None => u.expected_mode.to_string(),
            };
            let got = match u.infeasible_target {
                Some(t) => format!("{} at target {t}", u.final_mode),
                None => u.final_mode.to_string(),
            };
            let index = u.index.map_or("-".into(), |i| i.to_string());
            writeln!(
                f,
                "  path {index} ({}, seed {}, {}): ended {got} ({}), expected {expected}, {} bends; replay: {}",
                u.kind, u.seed, u.controller, u.termination, u.bends, u.replay
            )?;
        }
        if self.unexpected.len() > LISTED {
            writeln!(
                f,
                "  ... and {} more (all of them in the JSON report)",
                self.unexpected.len() - LISTED
            )?;
        }
        writeln!(
            f,
            "throughput: {} paths in {:.3} s, {:.0} paths/s",
            h.paths_run, self.wall_time_s, self.paths_per_second
        )
    }
}
