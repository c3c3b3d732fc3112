//! Running a campaign's paths: the settings, one path's result, replays,
//! and the parallel loop that tallies paths as they end.

use super::bounds::reference_control_periods;
use super::path_bound::path_bound;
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
    /// The path's bound on control periods over its tracked targets
    /// ([`path_bound`](super::path_bound()); from the path alone, the same
    /// for every controller).
    pub path_bound: u64,
    /// The path bound of the targets this run reached (the first
    /// `targets_reached`), what the run's periods are checked against.
    pub path_bound_of_reached: u64,
    /// Whether the path bound's length certificate was accepted (otherwise
    /// only the leg-by-leg count stands).
    pub path_bound_certified: bool,
    /// Whether some DSM period moved the tool more than the step cap of the
    /// path bound, which the bound does not cover.
    pub exceeded_cap: bool,
    /// The end effector's total motion outside DSM periods (probe moves,
    /// bends, eq. 11 resets), mm, which the bound does not cover either.
    pub outside_motion_mm: f64,
    /// What the path bound proves for this run's periods
    /// ([`bound_for_run`]): `path_bound_of_reached` when the run is covered
    /// (no period over the cap, no motion outside the periods), otherwise
    /// the length bound of the reached targets less the outside motion,
    /// over the run's largest period motion.
    pub path_bound_for_run: u64,
    /// The run's booked lower bound on its periods (the summary's), a
    /// bookkeeping check.
    pub lower_bound_control_periods: u64,
    /// The run's booked lower bound on its probe moves (the summary's), a
    /// bookkeeping check.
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

    /// Whether the run used fewer periods or probe moves than the lower
    /// bounds booked from its own motion (never, if the bookkeeping and its
    /// proofs are right).
    pub fn below_bound(&self) -> bool {
        self.control_periods < self.lower_bound_control_periods
            || self.probe_moves < self.lower_bound_probe_moves
    }

    /// Whether the path bound covers the run as it stands: no period moved
    /// the tool more than the cap and nothing moved it outside the periods.
    pub fn covered_by_path_bound(&self) -> bool {
        !self.exceeded_cap && self.outside_motion_mm == 0.0
    }

    /// Whether the run used fewer periods than the path bound proves for it
    /// (never, if the bound and the run's bookkeeping are right).
    pub fn below_path_bound(&self) -> bool {
        self.control_periods < self.path_bound_for_run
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

    /// The step cap of the path bound: the largest step cap any controller
    /// commands under these parameters (3 mm by default), whichever
    /// controllers the campaign runs, so that the bound depends on the path
    /// and the parameters alone.
    pub fn path_bound_step(&self) -> f64 {
        ControllerMode::ALL
            .iter()
            .map(|&m| self.params_for(m).step_cap_mm())
            .fold(0.0, f64::max)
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
    let bound = PathBoundOf::new(settings, start, path)?;
    run_path_bounded(aut, settings, start, path, mode, &bound)
}

/// [`run_path`] with the path's bound computed once for all controllers.
fn run_path_bounded(
    aut: &controller::KfAutomaton,
    settings: &CampaignSettings,
    start: Vector3<f64>,
    path: &RandomPath,
    mode: ControllerMode,
    bound: &PathBoundOf,
) -> Result<PathResult, ControllerError> {
    let (out, cfg) = run_one(aut, settings, path, mode, TraceLevel::Off)?;
    path_result(settings, start, path, &out, &cfg, bound)
}

/// A path's bound over its tracked targets, and how to get the bound of a
/// shorter prefix (a run that stopped early).
struct PathBoundOf {
    tracked: usize,
    periods: u64,
    length_mm: f64,
    certified: bool,
}

/// What the path bound proves for one run that reached targets whose path
/// bound is `periods` and whose visiting paths are all at least `length_mm`
/// long, given the run's largest period motion `m` and its motion outside
/// the periods `outside`, with `step` the bound's cap.
///
/// A covered run (`m <= step`, `outside == 0`) needs `periods`. Otherwise
/// the camera's readings from the start to the last reach point are a
/// chain of `n` period moves of at most `max(step, m)` each and other moves
/// of total `outside`, so `length_mm <= n max(step, m) + outside` by the
/// triangle inequality, and `n >= (length_mm - outside) / max(step, m)`.
/// `outside` and `m` are float sums and norms (relative error far below
/// 1e-12 for runs of this size), so they are taken 1e-12 larger and 1e-9 mm
/// more is subtracted before rounding up: the result can only be lower.
pub fn bound_for_run(periods: u64, length_mm: f64, step: f64, m: f64, outside: f64) -> u64 {
    if m <= step && outside == 0.0 {
        return periods;
    }
    let s = step.max(m) * (1.0 + 1e-12);
    let left = length_mm - outside * (1.0 + 1e-12) - 1e-9;
    if !(left > 0.0 && s > 0.0) {
        return 0;
    }
    let q = (left / s).ceil();
    if q.is_finite() { q as u64 } else { 0 }
}

fn bound_error(e: super::path_bound::PathBoundError) -> ControllerError {
    ControllerError::Path(e.to_string())
}

impl PathBoundOf {
    fn new(
        settings: &CampaignSettings,
        start: Vector3<f64>,
        path: &RandomPath,
    ) -> Result<PathBoundOf, ControllerError> {
        let tracked = path.tracked_targets();
        let b = path_bound(
            &start,
            &path.points()[..tracked],
            settings.params.r_th_mm,
            settings.path_bound_step(),
        )
        .map_err(bound_error)?;
        Ok(PathBoundOf {
            tracked,
            periods: b.periods,
            length_mm: b.length_lower_bound_mm(),
            certified: b.length_lower_mm.is_some(),
        })
    }

    /// The bound and the length bound of the first `reached` targets.
    fn of_prefix(
        &self,
        settings: &CampaignSettings,
        start: Vector3<f64>,
        targets: &[Vector3<f64>],
        reached: usize,
    ) -> Result<(u64, f64), ControllerError> {
        if reached == self.tracked {
            return Ok((self.periods, self.length_mm));
        }
        let reached = reached.min(targets.len());
        path_bound(
            &start,
            &targets[..reached],
            settings.params.r_th_mm,
            settings.path_bound_step(),
        )
        .map(|b| (b.periods, b.length_lower_bound_mm()))
        .map_err(bound_error)
    }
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
    bound: &PathBoundOf,
) -> Result<PathResult, ControllerError> {
    let s = &out.report.summary;
    let as_predicted = s.final_mode == path.expected_mode
        && (path.kind != PathKind::Beyond
            || s.infeasible_target == path.expected_infeasible_target)
        && (path.kind != PathKind::Inside
            || crate::controller::BendRecord::made(&s.bends)
                .next()
                .is_none());
    let (path_bound_of_reached, length_of_reached) =
        bound.of_prefix(settings, start, &cfg.path, s.targets_reached)?;
    let step = settings.path_bound_step();
    Ok(PathResult {
        index: path.index,
        seed: path.seed,
        kind: path.kind,
        controller: cfg.params.mode,
        final_mode: s.final_mode,
        end: RunEnd::of(out),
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
        bends: crate::controller::BendRecord::made(&s.bends).count() as u64,
        edges: s.edges.clone(),
        reference_control_periods: reference_control_periods(
            start,
            &cfg.path,
            path.tracked_targets(),
            cfg.params.r_th_mm,
            settings.reference_step(),
        ),
        path_bound: bound.periods,
        path_bound_of_reached,
        path_bound_certified: bound.certified,
        exceeded_cap: s.max_period_motion_mm.is_nan() || s.max_period_motion_mm > step,
        outside_motion_mm: s.outside_motion_mm,
        path_bound_for_run: bound_for_run(
            path_bound_of_reached,
            length_of_reached,
            step,
            s.max_period_motion_mm,
            s.outside_motion_mm,
        ),
        lower_bound_control_periods: s.lower_bound_control_periods,
        lower_bound_probe_moves: s.lower_bound_probe_moves,
        max_period_motion_mm: s.max_period_motion_mm,
        wall_time_ms: s.wall_time_ms,
    })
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
    let bound = PathBoundOf::new(settings, start, &path)?;
    let (outcome, cfg) = run_one(&aut, settings, &path, mode, TraceLevel::Full)?;
    let result = path_result(settings, start, &path, &outcome, &cfg, &bound)?;
    Ok(Replay {
        path,
        result,
        outcome,
    })
}

/// Told of a campaign's progress, path by path (a progress bar, a log line):
/// the library reports, the caller decides how to show it. `Sync` because
/// paths run in parallel; `()` observes nothing.
pub trait Progress: Sync {
    /// One more path has run (all its controllers).
    fn path_done(&self);
}

impl Progress for () {
    fn path_done(&self) {}
}

/// Runs a campaign, telling `progress` after each path.
///
/// # Errors
///
/// [`CampaignError`] when the settings are invalid (checked before any path
/// runs) or a run fails.
pub fn run_campaign(
    settings: &CampaignSettings,
    progress: &dyn Progress,
) -> Result<CampaignReport, CampaignError> {
    run_campaign_in_chunks(settings, progress, CAMPAIGN_CHUNK)
}

/// Paths run between two tallies of a campaign.
const CAMPAIGN_CHUNK: u64 = 4096;

/// [`run_campaign`], tallying after every `chunk` paths.
pub(super) fn run_campaign_in_chunks(
    settings: &CampaignSettings,
    progress: &dyn Progress,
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
                    let r = PathBoundOf::new(settings, start, &path).and_then(|bound| {
                        automata
                            .iter()
                            .map(|(m, aut)| {
                                run_path_bounded(aut, settings, start, &path, *m, &bound)
                            })
                            .collect::<Result<Vec<_>, _>>()
                    });
                    progress.path_done();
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
            path_bound_step_mm: settings.path_bound_step(),
            r_th_mm: settings.params.r_th_mm,
            shard: (!settings.shard.whole()).then_some(settings.shard),
            paths_run: positions.end - positions.start,
        },
        wall,
    ))
}
