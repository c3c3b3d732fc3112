//! Running a campaign's paths: the settings, one path's result, replays,
//! and the parallel loop that tallies paths as they end.

use super::bounds::reference_control_periods;
use super::paths::{PathKind, RandomPath, generate_from_seed, generate_path, index_of_position};
use super::report::{CampaignHeader, CampaignReport};
use super::shard::Shard;
use super::tally::Tally;
use super::{CampaignError, RunEnd};
use crate::arm::{ArmConfig, DeformableArm};
use crate::automaton::TraceLevel;
use crate::controller::{
    self, ControllerError, ControllerMode, ControllerParams, KfMode, RunConfig,
};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// What one path's run gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathResult {
    /// Index in the campaign (`None` for a replay).
    pub index: Option<u64>,
    /// Its seed.
    pub seed: u64,
    /// Its kind.
    pub kind: PathKind,
    /// The controller that ran it.
    pub controller: ControllerMode,
    /// Final mode.
    pub final_mode: KfMode,
    /// How the run ended (a terminal mode or which budget stopped it).
    pub end: RunEnd,
    /// Termination cause, in words.
    pub termination: String,
    /// Whether the outcome is what the kind predicts (q5 without a bend for
    /// `Inside`, q5 for `NeedsBend`, q6 at the first infeasible target for
    /// `Beyond`).
    pub as_predicted: bool,
    /// The predicted final mode.
    pub expected_mode: KfMode,
    /// The predicted infeasible target (`Beyond` only).
    pub expected_infeasible_target: Option<usize>,
    /// Targets in the path.
    pub targets: usize,
    /// Targets reached.
    pub targets_reached: usize,
    /// The infeasible target, if any.
    pub infeasible_target: Option<usize>,
    /// DSM periods.
    pub control_periods: u64,
    /// Probe moves.
    pub probe_moves: u64,
    /// Jacobian estimations.
    pub jacobian_estimations: u64,
    /// Bends.
    pub bends: u64,
    /// Edges taken.
    pub edges: BTreeMap<String, u64>,
    /// The path's reference periods ([`reference_control_periods`], not a
    /// bound).
    pub reference_control_periods: u64,
    /// The run's proved lower bound on its periods (the summary's).
    pub lower_bound_control_periods: u64,
    /// The run's proved lower bound on its probe moves (the summary's).
    pub lower_bound_probe_moves: u64,
    /// The largest end-effector motion of one DSM period, mm.
    pub max_period_motion_mm: f64,
    /// Wall time, ms.
    pub wall_time_ms: f64,
}

impl PathResult {
    /// The command that runs this path again, alone, with its full trace.
    pub fn replay_command(&self) -> String {
        format!(
            "hybrid-robot campaign --replay {} --kind {} --targets {} --controller {}",
            self.seed, self.kind, self.targets, self.controller
        )
    }

    /// Whether the run used fewer periods or probe moves than its proved
    /// lower bounds (never, if the proofs and their implementation are right).
    pub fn below_bound(&self) -> bool {
        self.control_periods < self.lower_bound_control_periods
            || self.probe_moves < self.lower_bound_probe_moves
    }
}

/// Settings of a campaign.
#[derive(Debug, Clone)]
pub struct CampaignSettings {
    /// Number of paths (of the selected kinds, before sharding).
    pub paths: u64,
    /// Targets per path.
    pub targets: usize,
    /// Campaign seed.
    pub seed: u64,
    /// The kinds of path to run (all three: the default mix).
    pub kinds: Vec<PathKind>,
    /// Worker threads (`None`: rayon's default, one per core).
    pub jobs: Option<usize>,
    /// Which slice of the paths to run.
    pub shard: Shard,
    /// The controllers to run on every path.
    pub controllers: Vec<ControllerMode>,
    /// The arm.
    pub arm: ArmConfig,
    /// Controller parameters (the mode is overridden per controller).
    pub params: ControllerParams,
    /// Run every path under the executor's monitor (`None`: the
    /// executor's default, on in debug builds only).
    pub monitor: Option<bool>,
}

impl Default for CampaignSettings {
    fn default() -> Self {
        CampaignSettings {
            paths: 1000,
            targets: 20,
            seed: 1,
            kinds: PathKind::ALL.to_vec(),
            jobs: None,
            shard: Shard::default(),
            controllers: vec![ControllerMode::Default],
            arm: ArmConfig::default(),
            params: ControllerParams::default(),
            monitor: None,
        }
    }
}

/// The largest targets per path a campaign accepts.
pub const MAX_TARGETS: usize = 10_000;

impl CampaignSettings {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), CampaignError> {
        let bad = |m: String| Err(CampaignError::Settings(m));
        if self.paths == 0 {
            return bad("paths must be at least 1".into());
        }
        if self.targets == 0 || self.targets > MAX_TARGETS {
            return bad(format!(
                "targets must lie in 1..={MAX_TARGETS}, got {}",
                self.targets
            ));
        }
        if self.kinds.is_empty() {
            return bad("no path kind to run".into());
        }
        if self.controllers.is_empty() {
            return bad("no controller to run".into());
        }
        if self.jobs == Some(0) {
            return bad("jobs must be at least 1".into());
        }
        self.shard.check()?;
        self.params.validate()?;
        self.arm.validate().map_err(ControllerError::from)?;
        Ok(())
    }

    /// The kinds, sorted and without repeats (as the header records them).
    fn kinds_set(&self) -> Vec<PathKind> {
        let set: BTreeSet<PathKind> = self.kinds.iter().copied().collect();
        set.into_iter().collect()
    }

    /// The controllers, in the order given, without repeats.
    fn controllers_list(&self) -> Vec<ControllerMode> {
        let mut out: Vec<ControllerMode> = Vec::new();
        for c in &self.controllers {
            if !out.contains(c) {
                out.push(*c);
            }
        }
        out
    }

    /// The step of the reference walker: the largest desired step of any
    /// controller (3 mm by default).
    fn reference_step(&self) -> f64 {
        self.params.max_step_mm.max(self.params.step_far_mm)
    }

    /// The parameters with `mode` as the controller.
    fn params_for(&self, mode: ControllerMode) -> ControllerParams {
        ControllerParams {
            mode,
            ..self.params.clone()
        }
    }
}

/// Runs one path with one controller (no trace).
pub fn run_path(
    aut: &controller::KfAutomaton,
    settings: &CampaignSettings,
    start: Vector3<f64>,
    path: &RandomPath,
    mode: ControllerMode,
) -> Result<PathResult, ControllerError> {
    let (out, cfg) = run_one(aut, settings, path, mode, TraceLevel::Off)?;
    Ok(path_result(settings, start, path, &out, &cfg))
}

fn run_one(
    aut: &controller::KfAutomaton,
    settings: &CampaignSettings,
    path: &RandomPath,
    mode: ControllerMode,
    trace: TraceLevel,
) -> Result<(controller::Outcome, RunConfig), ControllerError> {
    let name = match path.index {
        Some(i) => format!("path-{i}"),
        None => format!("replay-{}-{}", path.seed, path.kind),
    };
    let mut cfg = RunConfig::new(&name, path.points());
    cfg.arm = settings.arm.clone();
    cfg.params = settings.params_for(mode);
    cfg.trace = trace;
    cfg.monitor = settings.monitor;
    let out = controller::run_with(aut, &cfg)?;
    Ok((out, cfg))
}

fn path_result(
    settings: &CampaignSettings,
    start: Vector3<f64>,
    path: &RandomPath,
    out: &controller::Outcome,
    cfg: &RunConfig,
) -> PathResult {
    let s = &out.report.summary;
    let as_predicted = s.final_mode == path.expected_mode
        && (path.kind != PathKind::Beyond
            || s.infeasible_target == path.expected_infeasible_target)
        && (path.kind != PathKind::Inside || s.bends.is_empty());
    PathResult {
        index: path.index,
        seed: path.seed,
        kind: path.kind,
        controller: cfg.params.mode,
        final_mode: s.final_mode,
        end: RunEnd::of(out.final_mode, &out.termination),
        termination: s.termination.clone(),
        as_predicted,
        expected_mode: path.expected_mode,
        expected_infeasible_target: path.expected_infeasible_target,
        targets: path.targets.len(),
        targets_reached: s.targets_reached,
        infeasible_target: s.infeasible_target,
        control_periods: s.control_periods,
        probe_moves: s.probe_moves,
        jacobian_estimations: s.jacobian_estimations,
        bends: s.bends.len() as u64,
        edges: s.edges.clone(),
        reference_control_periods: reference_control_periods(
            start,
            &cfg.path,
            path.tracked_targets(),
            cfg.params.r_th_mm,
            settings.reference_step(),
        ),
        lower_bound_control_periods: s.lower_bound_control_periods,
        lower_bound_probe_moves: s.lower_bound_probe_moves,
        max_period_motion_mm: s.max_period_motion_mm,
        wall_time_ms: s.wall_time_ms,
    }
}

/// One path run again from its seed and kind, with the full trace.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The path.
    pub path: RandomPath,
    /// What the run gave, in the campaign's terms.
    pub result: PathResult,
    /// The run itself (report with trace, final state).
    pub outcome: controller::Outcome,
}

/// Replays the path of `kind` generated from `path_seed` (as a campaign of
/// `settings.targets` targets per path made it) with the controller `mode`,
/// recording the full trace.
pub fn replay(
    settings: &CampaignSettings,
    kind: PathKind,
    path_seed: u64,
    mode: ControllerMode,
) -> Result<Replay, CampaignError> {
    if settings.targets == 0 || settings.targets > MAX_TARGETS {
        return Err(CampaignError::Settings(format!(
            "targets must lie in 1..={MAX_TARGETS}, got {}",
            settings.targets
        )));
    }
    let params = settings.params_for(mode);
    params.validate()?;
    let arm = DeformableArm::new(settings.arm.clone()).map_err(ControllerError::from)?;
    let start = arm.points().end_effector;
    let spec = crate::controller::kinematic_free_spec().map_err(ControllerError::from)?;
    let aut = controller::build_automaton(&spec, &params, settings.targets)?;
    let path = generate_from_seed(&arm, kind, path_seed, settings.targets);
    let (outcome, cfg) = run_one(&aut, settings, &path, mode, TraceLevel::Full)?;
    let result = path_result(settings, start, &path, &outcome, &cfg);
    Ok(Replay {
        path,
        result,
        outcome,
    })
}

/// Runs a campaign; `progress` is called after each path (for a progress bar).
pub fn run_campaign(
    settings: &CampaignSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<CampaignReport, CampaignError> {
    run_campaign_in_chunks(settings, progress, CAMPAIGN_CHUNK)
}

/// Paths run between two tallies of a campaign.
const CAMPAIGN_CHUNK: u64 = 4096;

/// [`run_campaign`], tallying after every `chunk` paths.
pub(super) fn run_campaign_in_chunks(
    settings: &CampaignSettings,
    progress: &(dyn Fn() + Sync),
    chunk: u64,
) -> Result<CampaignReport, CampaignError> {
    settings.validate()?;
    let kinds = settings.kinds_set();
    let controllers = settings.controllers_list();
    let arm = DeformableArm::new(settings.arm.clone()).map_err(ControllerError::from)?;
    let start = arm.points().end_effector;
    let spec = crate::controller::kinematic_free_spec().map_err(ControllerError::from)?;
    let automata = controllers
        .iter()
        .map(|&m| {
            controller::build_automaton(&spec, &settings.params_for(m), settings.targets)
                .map(|a| (m, a))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let positions = settings.shard.range(settings.paths);
    let started = std::time::Instant::now();
    // Paths run in chunks, each tallied as it ends, so that memory stays flat
    // however many paths a campaign has (a run's edge counts alone take about
    // a kilobyte); the tally adds them in index order, as one pass would.
    let work = || -> Result<Tally, CampaignError> {
        let mut tally = Tally::new(&controllers);
        let mut next = positions.start;
        while next < positions.end {
            let end = positions.end.min(next.saturating_add(chunk.max(1)));
            let chunk = (next..end)
                .into_par_iter()
                .map(|pos| {
                    let index = index_of_position(pos, &kinds).unwrap_or(pos);
                    let path = generate_path(&arm, settings.seed, index, settings.targets);
                    let r = automata
                        .iter()
                        .map(|(m, aut)| run_path(aut, settings, start, &path, *m))
                        .collect::<Result<Vec<_>, _>>();
                    progress();
                    r
                })
                .collect::<Result<Vec<Vec<PathResult>>, _>>()?;
            for runs in &chunk {
                tally.add_path(runs);
            }
            next = end;
        }
        Ok(tally)
    };
    let tally = match settings.jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j.max(1))
            .build()
            .map_err(|e| CampaignError::Settings(e.to_string()))?
            .install(work),
        None => work(),
    }?;
    let wall = started.elapsed().as_secs_f64();
    Ok(tally.into_report(
        CampaignHeader {
            paths: settings.paths,
            targets: settings.targets,
            seed: settings.seed,
            kinds,
            controllers,
            shard: (!settings.shard.whole()).then_some(settings.shard),
            paths_run: positions.end - positions.start,
        },
        wall,
    ))
}
