//! Campaigns: many seeded random paths run in parallel, with a report that
//! says how each kind of path fared, and a comparison of controllers.
//!
//! # Paths
//!
//! A campaign of `N` paths runs the first `N` indices `i = 0, 1, 2, ...`
//! whose kind ([`kind_of`]: half [`PathKind::Inside`], a quarter each of
//! [`PathKind::NeedsBend`] and [`PathKind::Beyond`]) is among the selected
//! kinds (all three by default). Path `i` is generated from its own seed
//! [`path_seed`]`(seed, i)` and its kind alone ([`generate_path`]), so a
//! campaign is reproducible and any run can be replayed from that seed and
//! kind ([`replay`], `hybrid-robot campaign --replay SEED --kind KIND`).
//! Paths are tallied a few thousand at a time as they end, so a campaign's
//! memory does not grow with its number of paths (only with the runs that
//! end other than their kind predicts, which the report lists).
//!
//! # Shards
//!
//! `--shard K/N` runs the `K`-th of `N` contiguous, disjoint slices of the
//! campaign's paths ([`Shard::range`]). A report keeps only integer totals
//! (plus wall times), so [`CampaignReport::merge`] of the `N` shard reports
//! adds them up and recomputes every derived figure: the result equals the
//! unsharded report in every field but the wall-time ones (`wall_time_ms`,
//! `wall_time_s`, `paths_per_second`, the `wall_time_ms` ratio).
//!
//! # Lower bounds (issue 8)
//!
//! Three bounds on the control periods of each path, from loosest to
//! strictest, all for a controller whose desired step is at most `s` (the
//! larger of `step_far_mm` and `max_step_mm`, 3 mm by default), over the
//! targets the run must track (every target of a feasible path; for a
//! [`PathKind::Beyond`] path the targets before the first infeasible one,
//! since the controller declares that one from eq. 2 without moving):
//!
//! - **The bound of issue 8** ([`lower_bound_control_periods`] with no bend
//!   target): the sum of `ceil(max(0, |x_j - x_{j-1}| - r_th) / s)`, with
//!   `x_0` the initial end effector: the distance left after entering each
//!   target's `r_th` ball, each target's motion starting at the previous
//!   target. It depends on the path alone, so every controller is measured
//!   against the same figure. It bounds a run whose end effector moves only
//!   by its control periods; a bend's jump (eq. 11) also moves it, so a run
//!   with bends could in principle beat it.
//! - **The jump bound** (the same function, counting 0 for every target at
//!   which the run bent, since a bend's jump can land anywhere): it holds
//!   for runs with bends too, and it is what the first version of the
//!   report called the lower bound. It gives no credit for the approach to
//!   a target found unreachable, which a kinematic-free controller must make
//!   before Theorem 1 can tell, nor for the walk back after the jump.
//! - **The strict bound** ([`strict_lower_bound_control_periods`]): the jump
//!   bound, but each target after the first may be approached from anywhere
//!   in the previous target's ball, `ceil(max(0, |x_j - x_{j-1}| - 2 r_th) /
//!   s)` for `j >= 2`.
//!
//! Only the strict bound is a theorem for every run: a run reaches a target
//! anywhere inside its ball, and one that stops near the rim on the side of
//! the next target can beat the other two by a period. The report counts the
//! runs below each ([`ControllerTotals::below_lower_bound`],
//! [`ControllerTotals::below_jump_lower_bound`],
//! [`ControllerTotals::below_strict_lower_bound`]; a run below the strict one
//! moved more than `s` in some period). The fewest probe moves are `n = 4`
//! per Jacobian estimation and one estimation per kinematic change:
//! `4 (1 + bends)`.

use crate::arm::{ArmConfig, DeformableArm};
use crate::automaton::{HybridAutomaton, TraceLevel};
use crate::controller::law::N_JOINTS;
use crate::controller::{
    self, ControllerError, ControllerMode, ControllerParams, KfMode, KfState, ModelSpec, RunConfig,
};
use nalgebra::{Vector3, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::ops::Range;
use std::str::FromStr;

/// Errors in setting up a campaign or merging reports.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A setting is out of range.
    #[error("campaign: {0}")]
    Settings(String),
    /// The controller could not be built or run.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// Reports to merge do not make up one campaign.
    #[error("merge: {0}")]
    Merge(String),
}

/// The kinds of random path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathKind {
    /// A random walk of reachable points of the initial workspace: q5, no bend.
    Inside,
    /// A line from near the base (inside the initial workspace's hole) outwards: q5 after bends.
    NeedsBend,
    /// Reachable targets, then one beyond `L_max1 + L_max2`: q6 at that target.
    Beyond,
}

impl PathKind {
    /// All kinds, in the order of the default mix.
    pub const ALL: [PathKind; 3] = [PathKind::Inside, PathKind::NeedsBend, PathKind::Beyond];

    /// Whether a kinematic-free controller can track it.
    pub fn feasible(self) -> bool {
        self != PathKind::Beyond
    }

    /// `inside`, `needs_bend` or `beyond` (as in the JSON report).
    pub fn name(self) -> &'static str {
        match self {
            PathKind::Inside => "inside",
            PathKind::NeedsBend => "needs_bend",
            PathKind::Beyond => "beyond",
        }
    }
}

impl fmt::Display for PathKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PathKind {
    type Err = String;
    fn from_str(s: &str) -> Result<PathKind, String> {
        match s.trim() {
            "inside" => Ok(PathKind::Inside),
            "needs_bend" | "needs-bend" => Ok(PathKind::NeedsBend),
            "beyond" => Ok(PathKind::Beyond),
            other => Err(format!(
                "`{other}` is not a path kind: write inside, needs_bend or beyond"
            )),
        }
    }
}

/// One slice of a campaign: the `index`-th (1-based) of `count` disjoint
/// slices of the same seeded path set (written `K/N` on the command line).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// Which slice, `1..=count`.
    pub index: u64,
    /// How many slices.
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 1, count: 1 }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard: write K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        let shard = Shard { index, count };
        shard.check().map_err(|_| bad())?;
        Ok(shard)
    }
}

impl Shard {
    /// The whole campaign, `1/1`.
    pub fn whole(&self) -> bool {
        self.count == 1
    }

    fn check(&self) -> Result<(), CampaignError> {
        if self.count == 0 || self.index == 0 || self.index > self.count {
            return Err(CampaignError::Settings(format!(
                "shard {self}: need 1 <= K <= N"
            )));
        }
        Ok(())
    }

    /// The path positions (0-based, of `0..paths`) in this slice: contiguous,
    /// disjoint across the `count` slices, together covering every path, and
    /// differing in size by at most one.
    pub fn range(&self, paths: u64) -> Range<u64> {
        let count = self.count.max(1) as u128;
        let slice = |k: u64| -> u64 { ((paths as u128 * k as u128) / count) as u64 };
        let index = self.index.clamp(1, self.count.max(1));
        slice(index - 1)..slice(index)
    }
}

/// One random path and what its kind predicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RandomPath {
    /// Index in the campaign (`None` for a replay from a seed).
    pub index: Option<u64>,
    /// Seed it was generated from.
    pub seed: u64,
    /// Its kind.
    pub kind: PathKind,
    /// The targets, world mm.
    pub targets: Vec<[f64; 3]>,
    /// The predicted final mode (`q5` or `q6`).
    pub expected_mode: String,
    /// For `Beyond`: the first infeasible target (1-based).
    pub expected_infeasible_target: Option<usize>,
}

impl RandomPath {
    /// How many targets the run must track: all of a feasible path, those
    /// before the first infeasible one of a `Beyond` path.
    pub fn tracked_targets(&self) -> usize {
        match self.expected_infeasible_target {
            Some(k) => k.saturating_sub(1).min(self.targets.len()),
            None => self.targets.len(),
        }
    }

    /// The targets as vectors.
    pub fn points(&self) -> Vec<Vector3<f64>> {
        self.targets.iter().map(|p| Vector3::from(*p)).collect()
    }
}

/// The per-path seed: a 64-bit mix of the campaign seed and the index.
pub fn path_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The kind of path `index` in the default mix (half inside, a quarter each of the others).
pub fn kind_of(index: u64) -> PathKind {
    match index % 4 {
        0 | 1 => PathKind::Inside,
        2 => PathKind::NeedsBend,
        _ => PathKind::Beyond,
    }
}

/// The campaign index of position `position` when only `kinds` are run:
/// the `position`-th (0-based) index whose [`kind_of`] is in `kinds`.
/// `None` when `kinds` is empty.
pub fn index_of_position(position: u64, kinds: &[PathKind]) -> Option<u64> {
    let residues: Vec<u64> = (0..4).filter(|r| kinds.contains(&kind_of(*r))).collect();
    let per_block = residues.len() as u64;
    let r = residues.get((position % per_block.max(1)) as usize)?;
    Some((position / per_block) * 4 + r)
}

/// Generates path `index` of a campaign of `targets` targets per path.
pub fn generate_path(arm: &DeformableArm, seed: u64, index: u64, targets: usize) -> RandomPath {
    let mut p = generate_from_seed(arm, kind_of(index), path_seed(seed, index), targets);
    p.index = Some(index);
    p
}

/// Generates the path of `kind` from its own seed (what [`generate_path`]
/// does for index `i` with `path_seed(seed, i)` and `kind_of(i)`).
pub fn generate_from_seed(
    arm: &DeformableArm,
    kind: PathKind,
    path_seed: u64,
    targets: usize,
) -> RandomPath {
    let mut rng = ChaCha8Rng::seed_from_u64(path_seed);
    let targets = targets.max(1);
    let (pts, infeasible) = match kind {
        PathKind::Inside => (random_walk(arm, &mut rng, targets), None),
        PathKind::NeedsBend => (inward_line(arm, &mut rng, targets), None),
        PathKind::Beyond => {
            let k = if targets > 1 {
                rng.random_range(1..targets)
            } else {
                0
            };
            let mut pts = random_walk(arm, &mut rng, k);
            let r0 = arm.points().r0;
            let reach = arm.l_max1() + arm.l_max2();
            let dir = random_unit(&mut rng);
            let d = reach + rng.random_range(50.0..300.0);
            while pts.len() < targets {
                pts.push(r0 + dir * (d + 10.0 * (pts.len() - k) as f64));
            }
            (pts, Some(k + 1))
        }
    };
    RandomPath {
        index: None,
        seed: path_seed,
        kind,
        targets: pts.iter().map(|p| [p.x, p.y, p.z]).collect(),
        expected_mode: if kind.feasible() { "q5" } else { "q6" }.to_string(),
        expected_infeasible_target: infeasible,
    }
}

fn random_unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

/// Targets about 10 mm apart, each the end effector of a joint vector that
/// stays well inside the limits: reachable with the initial link shapes.
fn random_walk(arm: &DeformableArm, rng: &mut ChaCha8Rng, n: usize) -> Vec<Vector3<f64>> {
    let cfg = arm.config();
    let lo = Vector4::from(cfg.theta_min);
    let hi = Vector4::from(cfg.theta_max);
    let mut theta = arm.joints();
    let mut out = Vec::with_capacity(n);
    let mut last = arm.points().end_effector;
    while out.len() < n {
        // A random joint direction scaled to move the tool about 10 mm.
        let dir = Vector4::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let mut step = dir * 0.01;
        for _ in 0..8 {
            let x = arm.end_effector_at(&(theta + step));
            let moved = (x - last).norm();
            if moved > 1e-9 {
                step *= 10.0 / moved;
            }
        }
        let mut next = theta + step;
        // Keep joints in the middle 60 % of their range (pull back towards the start otherwise).
        for i in 0..4 {
            let c = 0.5 * (lo[i] + hi[i]);
            let half = 0.3 * (hi[i] - lo[i]);
            if (next[i] - c).abs() > half {
                next[i] = theta[i] - step[i];
            }
        }
        theta = next;
        last = arm.end_effector_at(&theta);
        out.push(last);
    }
    out
}

/// A line from 150-200 mm from the base (inside the hole of the initial
/// workspace) out to 350-550 mm, in front of the base (within 40 degrees of
/// its z axis), like Type 2.
fn inward_line(arm: &DeformableArm, rng: &mut ChaCha8Rng, n: usize) -> Vec<Vector3<f64>> {
    let base = arm.config().base;
    let z = Vector3::new(base[0][2], base[1][2], base[2][2]);
    let r0 = arm.points().r0;
    let mut dir = || loop {
        let u = random_unit(rng);
        if u.dot(&z) > 40f64.to_radians().cos() {
            return u;
        }
    };
    let (u0, u1) = (dir(), dir());
    let d0 = rng.random_range(150.0..200.0);
    let d1 = rng.random_range(350.0..550.0);
    let (p0, p1) = (r0 + u0 * d0, r0 + u1 * d1);
    (0..n)
        .map(|i| {
            let t = if n > 1 {
                i as f64 / (n - 1) as f64
            } else {
                0.0
            };
            p0 + (p1 - p0) * t
        })
        .collect()
}

/// The fewest control periods of the module docs: over the first `tracked`
/// targets of `path`, `sum ceil(max(0, |x_j - x_{j-1}| - r_th) / step)` with
/// `x_0 = start`, counting 0 for every target (1-based) in `bend_targets`
/// (none for issue 8's bound, the run's bend targets for the jump bound).
pub fn lower_bound_control_periods(
    start: Vector3<f64>,
    path: &[Vector3<f64>],
    tracked: usize,
    r_th: f64,
    step: f64,
    bend_targets: &[usize],
) -> u64 {
    let mut prev = start;
    let mut periods = 0u64;
    for (j, p) in path.iter().take(tracked).enumerate() {
        if !bend_targets.contains(&(j + 1)) && step > 0.0 {
            let left = ((p - prev).norm() - r_th).max(0.0);
            periods += (left / step).ceil() as u64;
        }
        prev = *p;
    }
    periods
}

/// The strict bound of the module docs: as
/// [`lower_bound_control_periods`], but each target after the first may be
/// approached from anywhere in the previous target's `r_th` ball,
/// `ceil(max(0, |x_j - x_{j-1}| - 2 r_th) / step)`.
pub fn strict_lower_bound_control_periods(
    start: Vector3<f64>,
    path: &[Vector3<f64>],
    tracked: usize,
    r_th: f64,
    step: f64,
    bend_targets: &[usize],
) -> u64 {
    let mut prev = start;
    let mut periods = 0u64;
    for (j, p) in path.iter().take(tracked).enumerate() {
        if !bend_targets.contains(&(j + 1)) && step > 0.0 {
            let slack = if j == 0 { r_th } else { 2.0 * r_th };
            let left = ((p - prev).norm() - slack).max(0.0);
            periods += (left / step).ceil() as u64;
        }
        prev = *p;
    }
    periods
}

/// The fewest probe moves: `n` per estimation, one estimation at the start
/// and one after each bend.
pub fn lower_bound_probe_moves(bends: u64) -> u64 {
    N_JOINTS as u64 * (1 + bends)
}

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
    pub final_mode: String,
    /// Termination cause.
    pub termination: String,
    /// Whether the outcome is what the kind predicts (q5 without a bend for
    /// `Inside`, q5 for `NeedsBend`, q6 at the first infeasible target for
    /// `Beyond`).
    pub as_predicted: bool,
    /// The predicted final mode.
    pub expected_mode: String,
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
    /// Fewest DSM periods of a 3 mm-step controller, issue 8's definition (module docs).
    pub lower_bound_control_periods: u64,
    /// The jump bound: issue 8's, counting 0 at every target where this run bent (module docs).
    pub jump_lower_bound_control_periods: u64,
    /// The strict bound on DSM periods (module docs).
    pub strict_lower_bound_control_periods: u64,
    /// Fewest probe moves (n per kinematic change).
    pub lower_bound_probe_moves: u64,
    /// Wall time, ms.
    pub wall_time_ms: f64,
}

impl PathResult {
    /// The command that runs this path again, alone, with its full trace.
    pub fn replay_command(&self) -> String {
        format!(
            "hybrid-robot campaign --replay {} --kind {} --targets {} --controller {}",
            self.seed,
            self.kind,
            self.targets,
            self.controller.name()
        )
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

    fn step_bound(&self) -> f64 {
        self.params.max_step_mm.max(self.params.step_far_mm)
    }
}

/// Runs one path with one controller (no trace).
pub fn run_path(
    aut: &HybridAutomaton<KfMode, KfState>,
    settings: &CampaignSettings,
    start: Vector3<f64>,
    path: &RandomPath,
    mode: ControllerMode,
) -> Result<PathResult, ControllerError> {
    let (out, cfg) = run_one(aut, settings, path, mode, TraceLevel::Off)?;
    Ok(path_result(settings, start, path, &out, &cfg))
}

fn run_one(
    aut: &HybridAutomaton<KfMode, KfState>,
    settings: &CampaignSettings,
    path: &RandomPath,
    mode: ControllerMode,
    trace: TraceLevel,
) -> Result<(controller::Outcome, RunConfig), ControllerError> {
    let mut params = settings.params.clone();
    params.mode = mode;
    let name = match path.index {
        Some(i) => format!("path-{i}"),
        None => format!("replay-{}-{}", path.seed, path.kind),
    };
    let mut cfg = RunConfig::new(&name, path.points());
    cfg.arm = settings.arm.clone();
    cfg.params = params;
    cfg.trace = trace;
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
    let bend_targets: Vec<usize> = s.bends.iter().map(|b| b.target).collect();
    type Bound = fn(Vector3<f64>, &[Vector3<f64>], usize, f64, f64, &[usize]) -> u64;
    let bound = |f: Bound| {
        f(
            start,
            &cfg.path,
            path.tracked_targets(),
            cfg.params.r_th_mm,
            settings.step_bound(),
            &bend_targets,
        )
    };
    let bends = s.bends.len() as u64;
    let as_predicted = s.final_mode == path.expected_mode
        && (path.kind != PathKind::Beyond
            || s.infeasible_target == path.expected_infeasible_target)
        && (path.kind != PathKind::Inside || s.bends.is_empty());
    PathResult {
        index: path.index,
        seed: path.seed,
        kind: path.kind,
        controller: cfg.params.mode,
        final_mode: s.final_mode.clone(),
        termination: s.termination.clone(),
        as_predicted,
        expected_mode: path.expected_mode.clone(),
        expected_infeasible_target: path.expected_infeasible_target,
        targets: path.targets.len(),
        targets_reached: s.targets_reached,
        infeasible_target: s.infeasible_target,
        control_periods: s.control_periods,
        probe_moves: s.probe_moves,
        jacobian_estimations: s.jacobian_estimations,
        bends,
        edges: s.edges.clone(),
        lower_bound_control_periods: lower_bound_control_periods(
            start,
            &cfg.path,
            path.tracked_targets(),
            cfg.params.r_th_mm,
            settings.step_bound(),
            &[],
        ),
        jump_lower_bound_control_periods: bound(lower_bound_control_periods),
        strict_lower_bound_control_periods: bound(strict_lower_bound_control_periods),
        lower_bound_probe_moves: lower_bound_probe_moves(bends),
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
    let mut params = settings.params.clone();
    params.mode = mode;
    params.validate()?;
    let arm = DeformableArm::new(settings.arm.clone()).map_err(ControllerError::from)?;
    let start = arm.points().end_effector;
    let spec = ModelSpec::kinematic_free().map_err(ControllerError::from)?;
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

/// [`run_campaign`], tallying after every `chunk` paths.
fn run_campaign_in_chunks(
    settings: &CampaignSettings,
    progress: &(dyn Fn() + Sync),
    chunk: u64,
) -> Result<CampaignReport, CampaignError> {
    settings.validate()?;
    let kinds = settings.kinds_set();
    let controllers = settings.controllers_list();
    let arm = DeformableArm::new(settings.arm.clone()).map_err(ControllerError::from)?;
    let start = arm.points().end_effector;
    let spec = ModelSpec::kinematic_free().map_err(ControllerError::from)?;
    let automata = controllers
        .iter()
        .map(|&m| {
            let mut p = settings.params.clone();
            p.mode = m;
            controller::build_automaton(&spec, &p, settings.targets).map(|a| (m, a))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let positions = settings.shard.range(settings.paths);
    let started = std::time::Instant::now();
    // Paths run in chunks, each tallied as it ends, so that memory stays flat
    // however many paths a campaign has (a run's edge counts alone take about
    // a kilobyte); the tally adds them in index order, as one pass would.
    let work = || -> Result<Tally, CampaignError> {
        let mut tally = Tally::default();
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
            controllers: controllers.iter().map(|c| c.name().to_string()).collect(),
            shard: (!settings.shard.whole()).then_some(settings.shard),
            paths_run: positions.end - positions.start,
        },
        wall,
    ))
}

/// Paths run between two tallies of a campaign.
const CAMPAIGN_CHUNK: u64 = 4096;

/// A campaign's totals so far, one path at a time.
#[derive(Default)]
struct Tally {
    all: Comparison,
    common: Comparison,
    by_kind: BTreeMap<String, Comparison>,
    unexpected: Vec<Unexpected>,
}

impl Tally {
    /// Adds the runs of one path, one per controller.
    fn add_path<'a>(&mut self, runs: impl IntoIterator<Item = &'a PathResult> + Clone) {
        let all_predicted = runs.clone().into_iter().all(|r| r.as_predicted);
        for r in runs {
            let c = r.controller.name().to_string();
            self.all.controllers.entry(c.clone()).or_default().add(r);
            if all_predicted {
                self.common.controllers.entry(c.clone()).or_default().add(r);
            }
            self.by_kind
                .entry(r.kind.name().to_string())
                .or_default()
                .controllers
                .entry(c)
                .or_default()
                .add(r);
            if !r.as_predicted {
                self.unexpected.push(Unexpected::from(r));
            }
        }
    }

    fn into_report(mut self, header: CampaignHeader, wall_time_s: f64) -> CampaignReport {
        self.unexpected
            .sort_by(|a, b| (a.index, &a.controller).cmp(&(b.index, &b.controller)));
        CampaignReport::assemble(
            header,
            self.all,
            self.common,
            self.by_kind,
            self.unexpected,
            wall_time_s,
        )
    }
}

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
    pub controllers: Vec<String>,
    /// The shard this report covers (`None`: the whole campaign).
    pub shard: Option<Shard>,
    /// Paths this report covers.
    pub paths_run: u64,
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
    /// Total of the per-path period lower bounds (issue 8's definition).
    pub lower_bound_control_periods: u64,
    /// Total of the per-path jump bounds (0 at the targets where a run bent).
    pub jump_lower_bound_control_periods: u64,
    /// Total of the per-path strict period lower bounds.
    pub strict_lower_bound_control_periods: u64,
    /// Total of the per-path probe lower bounds.
    pub lower_bound_probe_moves: u64,
    /// `control_periods / lower_bound_control_periods`.
    pub control_periods_over_lower_bound: Option<f64>,
    /// `control_periods / jump_lower_bound_control_periods`.
    pub control_periods_over_jump_lower_bound: Option<f64>,
    /// `control_periods / strict_lower_bound_control_periods`.
    pub control_periods_over_strict_lower_bound: Option<f64>,
    /// `probe_moves / lower_bound_probe_moves`.
    pub probe_moves_over_lower_bound: Option<f64>,
    /// Runs ended as predicted that used fewer periods than their lower
    /// bound (see the module docs; a run that gave up early is not counted).
    pub below_lower_bound: u64,
    /// Runs ended as predicted that used fewer periods than their jump bound.
    pub below_jump_lower_bound: u64,
    /// Runs ended as predicted that used fewer periods than their strict
    /// lower bound (they moved more than the step bound in some period).
    pub below_strict_lower_bound: u64,
    /// Mean probe moves per path.
    pub probe_moves_per_path: Option<f64>,
    /// Mean control periods per path.
    pub control_periods_per_path: Option<f64>,
    /// Mean bends per path.
    pub bends_per_path: Option<f64>,
    /// Total wall time of the runs, ms.
    pub wall_time_ms: f64,
    /// Final mode to count.
    pub final_modes: BTreeMap<String, u64>,
    /// Termination cause to count.
    pub terminations: BTreeMap<String, u64>,
    /// Edge label to times taken.
    pub edges: BTreeMap<String, u64>,
}

fn ratio(a: f64, b: f64) -> Option<f64> {
    let r = a / b;
    (b != 0.0 && r.is_finite()).then_some(r)
}

impl ControllerTotals {
    fn add(&mut self, r: &PathResult) {
        self.paths += 1;
        if r.kind.feasible() {
            self.feasible_paths += 1;
            if r.final_mode == "q5" {
                self.succeeded += 1;
            }
        }
        self.as_predicted += r.as_predicted as u64;
        self.probe_moves += r.probe_moves;
        self.control_periods += r.control_periods;
        self.jacobian_estimations += r.jacobian_estimations;
        self.bends += r.bends;
        self.wall_time_ms += r.wall_time_ms;
        self.lower_bound_control_periods += r.lower_bound_control_periods;
        self.lower_bound_probe_moves += r.lower_bound_probe_moves;
        self.jump_lower_bound_control_periods += r.jump_lower_bound_control_periods;
        self.strict_lower_bound_control_periods += r.strict_lower_bound_control_periods;
        self.below_lower_bound +=
            (r.as_predicted && r.control_periods < r.lower_bound_control_periods) as u64;
        self.below_jump_lower_bound +=
            (r.as_predicted && r.control_periods < r.jump_lower_bound_control_periods) as u64;
        self.below_strict_lower_bound +=
            (r.as_predicted && r.control_periods < r.strict_lower_bound_control_periods) as u64;
        *self.final_modes.entry(r.final_mode.clone()).or_default() += 1;
        *self.terminations.entry(r.termination.clone()).or_default() += 1;
        for (e, c) in &r.edges {
            *self.edges.entry(e.clone()).or_default() += c;
        }
    }

    fn absorb(&mut self, o: &ControllerTotals) {
        self.paths += o.paths;
        self.feasible_paths += o.feasible_paths;
        self.succeeded += o.succeeded;
        self.as_predicted += o.as_predicted;
        self.probe_moves += o.probe_moves;
        self.control_periods += o.control_periods;
        self.jacobian_estimations += o.jacobian_estimations;
        self.bends += o.bends;
        self.wall_time_ms += o.wall_time_ms;
        self.lower_bound_control_periods += o.lower_bound_control_periods;
        self.lower_bound_probe_moves += o.lower_bound_probe_moves;
        self.jump_lower_bound_control_periods += o.jump_lower_bound_control_periods;
        self.strict_lower_bound_control_periods += o.strict_lower_bound_control_periods;
        self.below_lower_bound += o.below_lower_bound;
        self.below_jump_lower_bound += o.below_jump_lower_bound;
        self.below_strict_lower_bound += o.below_strict_lower_bound;
        for (mine, theirs) in [
            (&mut self.final_modes, &o.final_modes),
            (&mut self.terminations, &o.terminations),
            (&mut self.edges, &o.edges),
        ] {
            for (k, v) in theirs {
                *mine.entry(k.clone()).or_default() += v;
            }
        }
    }

    /// Recomputes the derived figures from the counts.
    fn finish(&mut self) {
        let paths = self.paths as f64;
        self.success_rate = ratio(self.succeeded as f64, self.feasible_paths as f64);
        self.control_periods_over_lower_bound = ratio(
            self.control_periods as f64,
            self.lower_bound_control_periods as f64,
        );
        self.control_periods_over_jump_lower_bound = ratio(
            self.control_periods as f64,
            self.jump_lower_bound_control_periods as f64,
        );
        self.control_periods_over_strict_lower_bound = ratio(
            self.control_periods as f64,
            self.strict_lower_bound_control_periods as f64,
        );
        self.probe_moves_over_lower_bound =
            ratio(self.probe_moves as f64, self.lower_bound_probe_moves as f64);
        self.probe_moves_per_path = ratio(self.probe_moves as f64, paths);
        self.control_periods_per_path = ratio(self.control_periods as f64, paths);
        self.bends_per_path = ratio(self.bends as f64, paths);
    }
}

/// Each controller's totals over a set of paths, and `default / paper` for
/// each total when both ran.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Comparison {
    /// Totals per controller (`paper`, `default`).
    pub controllers: BTreeMap<String, ControllerTotals>,
    /// `default / paper` for `success_rate`, `probe_moves`,
    /// `control_periods`, `bends`, `jacobian_estimations`, `wall_time_ms`
    /// (a ratio whose denominator is 0 is left out).
    pub ratio: BTreeMap<String, f64>,
}

impl Comparison {
    fn finish(&mut self) {
        for t in self.controllers.values_mut() {
            t.finish();
        }
        self.ratio.clear();
        if let (Some(d), Some(p)) = (
            self.controllers.get("default"),
            self.controllers.get("paper"),
        ) {
            let pairs = [
                ("probe_moves", d.probe_moves as f64, p.probe_moves as f64),
                (
                    "control_periods",
                    d.control_periods as f64,
                    p.control_periods as f64,
                ),
                ("bends", d.bends as f64, p.bends as f64),
                (
                    "jacobian_estimations",
                    d.jacobian_estimations as f64,
                    p.jacobian_estimations as f64,
                ),
                ("wall_time_ms", d.wall_time_ms, p.wall_time_ms),
            ];
            let mut out = BTreeMap::new();
            for (k, a, b) in pairs {
                if let Some(r) = ratio(a, b) {
                    out.insert(k.to_string(), r);
                }
            }
            if let Some(r) = d
                .success_rate
                .zip(p.success_rate)
                .and_then(|(a, b)| ratio(a, b))
            {
                out.insert("success_rate".into(), r);
            }
            self.ratio = out;
        }
    }

    fn absorb(&mut self, o: &Comparison) {
        for (name, t) in &o.controllers {
            self.controllers.entry(name.clone()).or_default().absorb(t);
        }
    }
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
    pub controller: String,
    /// Final mode.
    pub final_mode: String,
    /// Termination cause.
    pub termination: String,
    /// The predicted final mode.
    pub expected_mode: String,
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
            controller: r.controller.name().to_string(),
            final_mode: r.final_mode.clone(),
            termination: r.termination.clone(),
            expected_mode: r.expected_mode.clone(),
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

/// A campaign's report (what `campaign --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignReport {
    /// Which campaign.
    pub header: CampaignHeader,
    /// Totals per controller over every path (`paper`, `default`).
    pub controllers: BTreeMap<String, ControllerTotals>,
    /// `default / paper` over every path, when both ran.
    pub ratio: BTreeMap<String, f64>,
    /// The same over the paths on which every controller ended as the
    /// path's kind predicts (a like-for-like comparison: a run that gives
    /// up early costs little).
    pub common: Comparison,
    /// The same per kind of path (`inside`, `needs_bend`, `beyond`).
    pub by_kind: BTreeMap<String, Comparison>,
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
        let mut paths: BTreeMap<(Option<u64>, u64), Vec<&PathResult>> = BTreeMap::new();
        for r in results {
            paths.entry((r.index, r.seed)).or_default().push(r);
        }
        let mut tally = Tally::default();
        for runs in paths.values() {
            tally.add_path(runs.iter().copied());
        }
        tally.into_report(header, wall_time_s)
    }

    fn assemble(
        header: CampaignHeader,
        mut all: Comparison,
        mut common: Comparison,
        mut by_kind: BTreeMap<String, Comparison>,
        unexpected: Vec<Unexpected>,
        wall_time_s: f64,
    ) -> Self {
        all.finish();
        common.finish();
        for c in by_kind.values_mut() {
            c.finish();
        }
        let edges_never_taken = EDGES
            .iter()
            .filter(|e| {
                all.controllers
                    .values()
                    .all(|t| t.edges.get(**e).copied().unwrap_or(0) == 0)
            })
            .map(|e| e.to_string())
            .collect();
        let paths_per_second = if wall_time_s > 0.0 {
            header.paths_run as f64 / wall_time_s
        } else {
            0.0
        };
        CampaignReport {
            header,
            controllers: all.controllers,
            ratio: all.ratio,
            common,
            by_kind,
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
        let mut all = Comparison::default();
        let mut common = Comparison::default();
        let mut by_kind: BTreeMap<String, Comparison> = BTreeMap::new();
        let mut unexpected = Vec::new();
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
            let all_r = Comparison {
                controllers: r.controllers.clone(),
                ratio: BTreeMap::new(),
            };
            all.absorb(&all_r);
            common.absorb(&r.common);
            for (k, c) in &r.by_kind {
                by_kind.entry(k.clone()).or_default().absorb(c);
            }
            unexpected.extend(r.unexpected.iter().cloned());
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
        unexpected.sort_by(|a, b| (a.index, &a.controller).cmp(&(b.index, &b.controller)));
        let header = CampaignHeader {
            paths_run,
            ..header
        };
        Ok(CampaignReport::assemble(
            header, all, common, by_kind, unexpected, wall,
        ))
    }
}

fn describe_header(h: &CampaignHeader) -> String {
    let kinds: Vec<&str> = h.kinds.iter().map(|k| k.name()).collect();
    format!(
        "{} paths of {} targets, seed {}, kinds {}, controllers {}",
        h.paths,
        h.targets,
        h.seed,
        kinds.join(","),
        h.controllers.join(",")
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
            "{:<11} {:<10} {:>6} {:>8} {:>9} {:>9} {:>7} {:>8} {:>8} {:>7} {:>6} {:>10}",
            "kind",
            "controller",
            "paths",
            "success",
            "periods",
            "lb",
            "x lb",
            "probes",
            "lb",
            "x lb",
            "bends",
            "wall ms"
        )?;
        let mut rows: Vec<(&str, &Comparison)> =
            self.by_kind.iter().map(|(k, c)| (k.as_str(), c)).collect();
        let all = Comparison {
            controllers: self.controllers.clone(),
            ratio: self.ratio.clone(),
        };
        rows.push(("all", &all));
        if h.controllers.len() > 1 {
            rows.push(("common", &self.common));
        }
        for (kind, c) in rows {
            for name in &h.controllers {
                let Some(t) = c.controllers.get(name) else {
                    continue;
                };
                writeln!(
                    f,
                    "{:<11} {:<10} {:>6} {:>8} {:>9} {:>9} {:>7} {:>8} {:>8} {:>7} {:>6} {:>10.1}",
                    kind,
                    name,
                    t.paths,
                    pct(t.success_rate),
                    t.control_periods,
                    t.lower_bound_control_periods,
                    times(t.control_periods_over_lower_bound),
                    t.probe_moves,
                    t.lower_bound_probe_moves,
                    times(t.probe_moves_over_lower_bound),
                    t.bends,
                    t.wall_time_ms
                )?;
            }
            if !c.ratio.is_empty() {
                let r = |k: &str| c.ratio.get(k).map_or("-".into(), |v| format!("{v:.3}"));
                writeln!(
                    f,
                    "{:<11} default/paper: success {}, periods {}, probes {}, bends {}, wall {}",
                    kind,
                    r("success_rate"),
                    r("control_periods"),
                    r("probe_moves"),
                    r("bends"),
                    r("wall_time_ms")
                )?;
            }
        }
        if h.controllers.len() > 1 {
            let n = self.common.controllers.values().map(|t| t.paths).max();
            writeln!(
                f,
                "common: the {} paths on which every controller ended as the path's kind predicts",
                n.unwrap_or(0)
            )?;
        }
        for name in &h.controllers {
            let Some(t) = self.controllers.get(name) else {
                continue;
            };
            let list = |m: &BTreeMap<String, u64>| {
                m.iter()
                    .map(|(k, v)| format!("{k}: {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            writeln!(f, "{name}: final modes {}", list(&t.final_modes))?;
            writeln!(f, "{name}: terminations {}", list(&t.terminations))?;
            writeln!(
                f,
                "{name}: per path {:.2} bends, {:.1} probe moves, {:.1} control periods",
                t.bends_per_path.unwrap_or(0.0),
                t.probe_moves_per_path.unwrap_or(0.0),
                t.control_periods_per_path.unwrap_or(0.0),
            )?;
            writeln!(
                f,
                "{name}: periods {} against the jump bound {} ({}) and the strict bound {} ({}); runs below the lower bound {}, the jump bound {}, the strict one {}",
                t.control_periods,
                t.jump_lower_bound_control_periods,
                times(t.control_periods_over_jump_lower_bound),
                t.strict_lower_bound_control_periods,
                times(t.control_periods_over_strict_lower_bound),
                t.below_lower_bound,
                t.below_jump_lower_bound,
                t.below_strict_lower_bound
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
                None => u.expected_mode.clone(),
            };
            let got = match u.infeasible_target {
                Some(t) => format!("{} at target {t}", u.final_mode),
                None => u.final_mode.clone(),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The report with every wall-time field set to 0.
    fn without_wall_times(mut r: CampaignReport) -> CampaignReport {
        fn clear(c: &mut Comparison) {
            c.controllers
                .values_mut()
                .for_each(|t| t.wall_time_ms = 0.0);
            c.ratio.remove("wall_time_ms");
        }
        r.wall_time_s = 0.0;
        r.paths_per_second = 0.0;
        r.controllers
            .values_mut()
            .for_each(|t| t.wall_time_ms = 0.0);
        r.ratio.remove("wall_time_ms");
        clear(&mut r.common);
        r.by_kind.values_mut().for_each(clear);
        r
    }

    #[test]
    fn tallying_in_chunks_gives_the_report_of_one_pass() {
        let settings = CampaignSettings {
            paths: 11,
            targets: 6,
            seed: 3,
            controllers: vec![ControllerMode::Paper, ControllerMode::Default],
            ..CampaignSettings::default()
        };
        let whole = run_campaign_in_chunks(&settings, &|| {}, u64::MAX).unwrap();
        assert_eq!(whole.header.paths_run, 11);
        assert_eq!(whole.controllers["paper"].paths, 11);
        for chunk in [1, 4, 11] {
            let chunked = run_campaign_in_chunks(&settings, &|| {}, chunk).unwrap();
            assert_eq!(
                without_wall_times(chunked),
                without_wall_times(whole.clone()),
                "chunk {chunk}"
            );
        }
    }

    #[test]
    fn shards_partition_the_path_set() {
        for paths in [0u64, 1, 7, 100, 1001] {
            for count in 1..=9u64 {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard { index, count }.range(paths);
                    assert_eq!(r.start, next, "contiguous and disjoint");
                    let len = r.end - r.start;
                    assert!(len == paths / count || len == paths / count + 1);
                    next = r.end;
                }
                assert_eq!(next, paths, "covers every path");
            }
        }
    }

    #[test]
    fn shard_syntax() {
        assert_eq!("2/8".parse::<Shard>(), Ok(Shard { index: 2, count: 8 }));
        assert_eq!(Shard { index: 3, count: 4 }.to_string(), "3/4");
        for bad in ["0/4", "5/4", "1/0", "1", "a/b", "-1/4", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn positions_of_a_kind_subset_enumerate_exactly_those_indices() {
        let subsets: [&[PathKind]; 4] = [
            &PathKind::ALL,
            &[PathKind::Inside],
            &[PathKind::NeedsBend, PathKind::Beyond],
            &[PathKind::Beyond, PathKind::Inside],
        ];
        for kinds in subsets {
            // Brute force: the indices of those kinds, in order.
            let expected: Vec<u64> = (0..200).filter(|i| kinds.contains(&kind_of(*i))).collect();
            let got: Vec<u64> = (0..expected.len() as u64)
                .map(|p| index_of_position(p, kinds).unwrap())
                .collect();
            assert_eq!(got, expected, "{kinds:?}");
        }
        assert_eq!(index_of_position(3, &[]), None);
        assert_eq!(index_of_position(5, &PathKind::ALL), Some(5));
    }

    #[test]
    fn path_kind_names_round_trip() {
        for k in PathKind::ALL {
            assert_eq!(k.name().parse::<PathKind>(), Ok(k));
            let json = serde_json::to_value(k).unwrap();
            assert_eq!(json.as_str(), Some(k.name()));
        }
        assert_eq!("needs-bend".parse::<PathKind>(), Ok(PathKind::NeedsBend));
        assert!("outside".parse::<PathKind>().is_err());
    }

    /// The bound against a brute-force count of 3 mm steps along the
    /// straight segment from the previous target until the ball is entered.
    #[test]
    fn period_lower_bound_counts_straight_steps_into_the_ball() {
        let start = Vector3::new(0.0, 0.0, 0.0);
        let path = vec![
            Vector3::new(10.0, 0.0, 0.0),  // 10 mm: (10 - 3) / 3 -> 3 steps
            Vector3::new(10.0, 2.0, 0.0),  // 2 mm: inside the ball already -> 0
            Vector3::new(10.0, 2.0, 31.0), // 31 mm: 28 / 3 -> 10
            Vector3::new(50.0, 2.0, 31.0), // 40 mm, but a bend happened here -> 0
            Vector3::new(50.0, 2.0, 40.0), // 9 mm: 6 / 3 -> exactly 2
        ];
        let brute = |from: Vector3<f64>, to: Vector3<f64>| -> u64 {
            let dir = (to - from).normalize();
            let mut x = from;
            let mut n = 0;
            while (to - x).norm() > 3.0 + 1e-9 {
                x += dir * 3.0;
                n += 1;
            }
            n
        };
        let mut expected = 0;
        let mut prev = start;
        for (j, p) in path.iter().enumerate() {
            if j + 1 != 4 {
                expected += brute(prev, *p);
            }
            prev = *p;
        }
        assert_eq!(expected, 3 + 10 + 2, "3 + 0 + 10 + 0 + 2");
        assert_eq!(
            lower_bound_control_periods(start, &path, 5, 3.0, 3.0, &[4]),
            expected
        );
        // Only the tracked prefix counts (a beyond path stops before its first infeasible target).
        assert_eq!(
            lower_bound_control_periods(start, &path, 3, 3.0, 3.0, &[]),
            13
        );
        // The strict bound lets targets 2.. start anywhere in the previous ball.
        // 10 -> 7/3 -> 3; 2 -> 0; 31 - 6 = 25 -> 9; bend -> 0; 9 - 6 = 3 -> 1.
        assert_eq!(
            strict_lower_bound_control_periods(start, &path, 5, 3.0, 3.0, &[4]),
            3 + 9 + 1
        );
        assert_eq!(lower_bound_probe_moves(0), 4);
        assert_eq!(lower_bound_probe_moves(3), 16);
    }

    #[test]
    fn a_beyond_path_tracks_only_the_targets_before_the_infeasible_one() {
        let arm = DeformableArm::new(ArmConfig::default()).unwrap();
        for i in 0..40 {
            let p = generate_path(&arm, 7, i, 12);
            assert_eq!(p.targets.len(), 12);
            assert_eq!(p.kind, kind_of(i));
            match p.kind {
                PathKind::Beyond => {
                    let k = p.expected_infeasible_target.unwrap();
                    assert_eq!(p.tracked_targets(), k - 1);
                    let r0 = arm.points().r0;
                    let reach = arm.l_max1() + arm.l_max2();
                    let t = Vector3::from(p.targets[k - 1]);
                    assert!((t - r0).norm() > reach, "target {k} is beyond reach");
                    for q in &p.targets[..k - 1] {
                        assert!((Vector3::from(*q) - r0).norm() <= reach);
                    }
                }
                _ => assert_eq!(p.tracked_targets(), 12),
            }
            // A path is its seed and kind: the replay generator gives the same targets.
            let again = generate_from_seed(&arm, p.kind, p.seed, 12);
            assert_eq!(again.targets, p.targets);
        }
    }
}
