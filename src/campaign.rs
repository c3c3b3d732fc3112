//! Campaigns: many seeded random paths run in parallel, with a report that
//! says how each kind of path fared, and a comparison of controllers.
//!
//! Every path is generated from `(seed, index)` alone, so a campaign is
//! reproducible, any path can be replayed from its seed, and `--shard K/N`
//! runs the indices `i` with `i % N == K - 1`: the shards are disjoint and
//! their merged report equals the unsharded one (all aggregates are computed
//! from the per-path records, which the JSON report keeps).

use crate::arm::{ArmConfig, DeformableArm};
use crate::automaton::TraceLevel;
use crate::controller::{
    self, ControllerError, ControllerMode, ControllerParams, KfMode, ModelSpec, RunConfig,
};
use nalgebra::{Vector3, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Errors in setting up a campaign or merging reports.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A setting is out of range.
    #[error("campaign: {0}")]
    Settings(String),
    /// The controller could not be built.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// Reports to merge do not belong to one campaign.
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
}

/// One random path and what its kind predicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RandomPath {
    /// Index in the campaign.
    pub index: u64,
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

/// Generates path `index` of a campaign of `targets` targets per path.
pub fn generate_path(arm: &DeformableArm, seed: u64, index: u64, targets: usize) -> RandomPath {
    let kind = kind_of(index);
    let s = path_seed(seed, index);
    let mut rng = ChaCha8Rng::seed_from_u64(s);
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
        index,
        seed: s,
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

/// What one path's run gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathResult {
    /// Index in the campaign.
    pub index: u64,
    /// Its seed (replay with `hybrid-robot campaign --replay SEED` or the library).
    pub seed: u64,
    /// Its kind.
    pub kind: PathKind,
    /// The controller that ran it.
    pub controller: ControllerMode,
    /// Final mode.
    pub final_mode: String,
    /// Termination cause.
    pub termination: String,
    /// Whether the outcome is what the kind predicts.
    pub as_predicted: bool,
    /// Targets reached.
    pub targets_reached: usize,
    /// The infeasible target, if any.
    pub infeasible_target: Option<usize>,
    /// DSM periods.
    pub control_periods: u64,
    /// Probe moves.
    pub probe_moves: u64,
    /// Bends.
    pub bends: u64,
    /// Edges taken.
    pub edges: BTreeMap<String, u64>,
    /// Fewest DSM periods any 3 mm-step controller could use.
    pub lower_bound_control_periods: u64,
    /// Fewest probe moves (n per kinematic change).
    pub lower_bound_probe_moves: u64,
    /// Wall time, ms.
    pub wall_time_ms: f64,
}

/// Settings of a campaign.
#[derive(Debug, Clone)]
pub struct CampaignSettings {
    /// Number of paths.
    pub paths: u64,
    /// Targets per path.
    pub targets: usize,
    /// Campaign seed.
    pub seed: u64,
    /// Worker threads (None: rayon's default).
    pub jobs: Option<usize>,
    /// Run only shard `k` of `n` (1-based k).
    pub shard: Option<(u64, u64)>,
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
            jobs: None,
            shard: None,
            controllers: vec![ControllerMode::Default],
            arm: ArmConfig::default(),
            params: ControllerParams::default(),
        }
    }
}

/// The lower bounds of issue 8 for one path run from `start`.
pub fn lower_bounds(
    start: Vector3<f64>,
    path: &[Vector3<f64>],
    r_th: f64,
    bends: u64,
) -> (u64, u64) {
    let mut prev = start;
    let mut periods = 0u64;
    for p in path {
        let left = ((p - prev).norm() - r_th).max(0.0);
        periods += (left / 3.0).ceil() as u64;
        prev = *p;
    }
    (periods, 4 * (1 + bends))
}

/// Runs one path with one controller.
pub fn run_path(
    aut: &crate::automaton::HybridAutomaton<KfMode, controller::KfState>,
    settings: &CampaignSettings,
    path: &RandomPath,
    mode: ControllerMode,
) -> Result<PathResult, ControllerError> {
    let targets: Vec<Vector3<f64>> = path.targets.iter().map(|p| Vector3::from(*p)).collect();
    let mut params = settings.params.clone();
    params.mode = mode;
    let mut cfg = RunConfig::new(&format!("path-{}", path.index), targets.clone());
    cfg.arm = settings.arm.clone();
    cfg.params = params;
    cfg.trace = TraceLevel::Off;
    let out = controller::run_with(aut, &cfg)?;
    let s = &out.report.summary;
    let start = DeformableArm::new(settings.arm.clone())?
        .points()
        .end_effector;
    let (lb_periods, lb_probes) =
        lower_bounds(start, &targets, cfg.params.r_th_mm, s.bends.len() as u64);
    let as_predicted = s.final_mode == path.expected_mode
        && (path.kind != PathKind::Beyond
            || s.infeasible_target == path.expected_infeasible_target)
        && (path.kind != PathKind::Inside || s.bends.is_empty());
    Ok(PathResult {
        index: path.index,
        seed: path.seed,
        kind: path.kind,
        controller: mode,
        final_mode: s.final_mode.clone(),
        termination: s.termination.clone(),
        as_predicted,
        targets_reached: s.targets_reached,
        infeasible_target: s.infeasible_target,
        control_periods: s.control_periods,
        probe_moves: s.probe_moves,
        bends: s.bends.len() as u64,
        edges: s.edges.clone(),
        lower_bound_control_periods: lb_periods,
        lower_bound_probe_moves: lb_probes,
        wall_time_ms: s.wall_time_ms,
    })
}

/// Runs a campaign; `progress` is called after each path (for a progress bar).
pub fn run_campaign(
    settings: &CampaignSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<CampaignReport, CampaignError> {
    if settings.targets == 0 || settings.targets > 10_000 {
        return Err(CampaignError::Settings(format!(
            "targets must lie in 1..=10000, got {}",
            settings.targets
        )));
    }
    if let Some((k, n)) = settings.shard.filter(|&(k, n)| n == 0 || k == 0 || k > n) {
        return Err(CampaignError::Settings(format!(
            "shard {k}/{n}: need 1 <= K <= N"
        )));
    }
    if settings.controllers.is_empty() {
        return Err(CampaignError::Settings("no controller to run".into()));
    }
    settings.params.validate()?;
    let arm = DeformableArm::new(settings.arm.clone()).map_err(ControllerError::from)?;
    let spec = ModelSpec::kinematic_free().map_err(ControllerError::from)?;
    let automata = settings
        .controllers
        .iter()
        .map(|&m| {
            let mut p = settings.params.clone();
            p.mode = m;
            controller::build_automaton(&spec, &p, settings.targets).map(|a| (m, a))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let indices: Vec<u64> = (0..settings.paths)
        .filter(|i| settings.shard.is_none_or(|(k, n)| i % n == k - 1))
        .collect();
    let started = std::time::Instant::now();
    let work = || {
        indices
            .par_iter()
            .map(|&i| {
                let path = generate_path(&arm, settings.seed, i, settings.targets);
                let r = automata
                    .iter()
                    .map(|(m, aut)| run_path(aut, settings, &path, *m))
                    .collect::<Result<Vec<_>, _>>();
                progress();
                r
            })
            .collect::<Result<Vec<Vec<PathResult>>, _>>()
    };
    let results = match settings.jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j.max(1))
            .build()
            .map_err(|e| CampaignError::Settings(e.to_string()))?
            .install(work),
        None => work(),
    }?;
    let wall = started.elapsed().as_secs_f64();
    let mut results: Vec<PathResult> = results.into_iter().flatten().collect();
    results.sort_by_key(|r| (r.index, r.controller as u8));
    Ok(CampaignReport::from_results(
        CampaignHeader {
            paths: settings.paths,
            targets: settings.targets,
            seed: settings.seed,
            shard: settings.shard,
        },
        results,
        wall,
    ))
}

/// What identifies a campaign (shards of one campaign share it but the shard).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignHeader {
    /// Paths in the whole campaign.
    pub paths: u64,
    /// Targets per path.
    pub targets: usize,
    /// Seed.
    pub seed: u64,
    /// The shard this report covers, if any.
    pub shard: Option<(u64, u64)>,
}

/// Aggregates for one controller over a set of paths.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ControllerTotals {
    /// Paths run.
    pub paths: u64,
    /// Feasible paths (inside + needs-bend).
    pub feasible_paths: u64,
    /// Feasible paths that ended in q5.
    pub succeeded: u64,
    /// `succeeded / feasible_paths`.
    pub success_rate: f64,
    /// Runs that ended as their kind predicts.
    pub as_predicted: u64,
    /// Total probe moves.
    pub probe_moves: u64,
    /// Total DSM periods.
    pub control_periods: u64,
    /// Total bends.
    pub bends: u64,
    /// Total wall time of the runs, ms.
    pub wall_time_ms: f64,
    /// Total of the per-path period lower bounds.
    pub lower_bound_control_periods: u64,
    /// Total of the per-path probe lower bounds.
    pub lower_bound_probe_moves: u64,
    /// Final mode to count.
    pub final_modes: BTreeMap<String, u64>,
    /// Termination cause to count.
    pub terminations: BTreeMap<String, u64>,
    /// Edge label to times taken.
    pub edges: BTreeMap<String, u64>,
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
        self.bends += r.bends;
        self.wall_time_ms += r.wall_time_ms;
        self.lower_bound_control_periods += r.lower_bound_control_periods;
        self.lower_bound_probe_moves += r.lower_bound_probe_moves;
        *self.final_modes.entry(r.final_mode.clone()).or_default() += 1;
        *self.terminations.entry(r.termination.clone()).or_default() += 1;
        for (e, c) in &r.edges {
            *self.edges.entry(e.clone()).or_default() += c;
        }
        self.success_rate = if self.feasible_paths == 0 {
            1.0
        } else {
            self.succeeded as f64 / self.feasible_paths as f64
        };
    }
}

/// A campaign's report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignReport {
    /// Which campaign.
    pub header: CampaignHeader,
    /// Totals per controller (`paper`, `default`).
    pub controllers: BTreeMap<String, ControllerTotals>,
    /// Totals per kind, then per controller.
    pub by_kind: BTreeMap<String, BTreeMap<String, ControllerTotals>>,
    /// default / paper for each total, when both ran.
    pub ratio: BTreeMap<String, f64>,
    /// Edges of the automaton never taken in the whole campaign.
    pub edges_never_taken: Vec<String>,
    /// Runs that ended other than as their kind predicts.
    pub unexpected: Vec<PathResult>,
    /// Wall time of the campaign, s.
    pub wall_time_s: f64,
    /// Paths per second (all controllers counted as one pass each).
    pub paths_per_second: f64,
    /// Every path's result (what `merge` recomputes the aggregates from).
    pub results: Vec<PathResult>,
}

impl CampaignReport {
    /// Aggregates a set of per-path results.
    pub fn from_results(
        header: CampaignHeader,
        results: Vec<PathResult>,
        wall_time_s: f64,
    ) -> Self {
        let mut controllers: BTreeMap<String, ControllerTotals> = BTreeMap::new();
        let mut by_kind: BTreeMap<String, BTreeMap<String, ControllerTotals>> = BTreeMap::new();
        for r in &results {
            let c = r.controller.name().to_string();
            controllers.entry(c.clone()).or_default().add(r);
            let kind = serde_json::to_value(r.kind)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default();
            by_kind
                .entry(kind)
                .or_default()
                .entry(c)
                .or_default()
                .add(r);
        }
        let mut ratio = BTreeMap::new();
        if let (Some(d), Some(p)) = (controllers.get("default"), controllers.get("paper")) {
            let div = |a: f64, b: f64| if b == 0.0 { f64::NAN } else { a / b };
            ratio.insert(
                "probe_moves".into(),
                div(d.probe_moves as f64, p.probe_moves as f64),
            );
            ratio.insert(
                "control_periods".into(),
                div(d.control_periods as f64, p.control_periods as f64),
            );
            ratio.insert("bends".into(), div(d.bends as f64, p.bends as f64));
            ratio.insert("wall_time_ms".into(), div(d.wall_time_ms, p.wall_time_ms));
            ratio.insert("success_rate".into(), div(d.success_rate, p.success_rate));
            ratio.retain(|_, v| v.is_finite());
        }
        let all_edges = [
            "q1->q2", "q1->q3", "q1->q6", "q2->q1", "q2->q3", "q2->q4", "q2->q6", "q3->q1",
            "q4->q2", "q4->q5",
        ];
        let edges_never_taken = all_edges
            .iter()
            .filter(|e| {
                controllers
                    .values()
                    .all(|t| t.edges.get(**e).copied().unwrap_or(0) == 0)
            })
            .map(|e| e.to_string())
            .collect();
        let unexpected = results
            .iter()
            .filter(|r| !r.as_predicted)
            .cloned()
            .collect();
        let distinct_paths = {
            let mut v: Vec<u64> = results.iter().map(|r| r.index).collect();
            v.dedup();
            v.len()
        };
        CampaignReport {
            header,
            controllers,
            by_kind,
            ratio,
            edges_never_taken,
            unexpected,
            wall_time_s,
            paths_per_second: if wall_time_s > 0.0 {
                distinct_paths as f64 / wall_time_s
            } else {
                0.0
            },
            results,
        }
    }

    /// Merges the reports of the shards of one campaign into the report an
    /// unsharded run gives (wall time: the sum of the shards').
    pub fn merge(reports: Vec<CampaignReport>) -> Result<CampaignReport, CampaignError> {
        let first = reports
            .first()
            .ok_or_else(|| CampaignError::Merge("no report given".into()))?;
        let header = CampaignHeader {
            shard: None,
            ..first.header.clone()
        };
        let mut seen = std::collections::BTreeSet::new();
        let mut results = Vec::new();
        let mut wall = 0.0;
        for r in &reports {
            let h = CampaignHeader {
                shard: None,
                ..r.header.clone()
            };
            if h != header {
                return Err(CampaignError::Merge(format!(
                    "reports are of different campaigns ({:?} and {:?})",
                    header, h
                )));
            }
            wall += r.wall_time_s;
            for p in &r.results {
                if !seen.insert((p.index, p.controller as u8)) {
                    return Err(CampaignError::Merge(format!(
                        "path {} appears in two reports (overlapping shards?)",
                        p.index
                    )));
                }
                results.push(p.clone());
            }
        }
        results.sort_by_key(|r| (r.index, r.controller as u8));
        Ok(CampaignReport::from_results(header, results, wall))
    }
}
