//! The arm at every step of a run, rebuilt from the trace.
//!
//! The trace records the joints of every step but not the link shapes
//! (they change only at bends and sags, so recording them every period
//! would bloat `trace.json`). [`Scene::from_run`] therefore drives a copy of
//! the plant through the recorded joints: it starts from the run's arm
//! configuration, commands each step's joints (so a sag under a payload
//! happens as on the plant), hangs the payload when its target comes up, and
//! at each bend step solves the bend again from the inputs the controller
//! used (link 1's shape, the target's distance from r0, L2, the margin and
//! the optimiser settings; eq. 23). With an exact camera and no payload this
//! is the controller's own computation on the same numbers, so the drawn
//! arm is the plant's; otherwise (a noisy camera feeds the controller's
//! bend other distances, a payload may sag during the probe moves, which
//! the trace does not record) it can depart from it. [`Fidelity`] measures
//! by how much: the largest gap between the drawn tool point and the end
//! effector the camera saw, over every step.

use super::ReplayError;
use crate::arm::{DeformableArm, LinkId};
use crate::bend::{BendOutcome, BendProblem, bend_link};
use crate::controller::report::{BendCause, BendRecord, RunReport};
use crate::controller::{KfMode, RunConfig};
use nalgebra::{Vector3, Vector4};

/// The whole run as the replay draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Scenario name.
    pub name: String,
    /// `paper` or `default`.
    pub controller_mode: String,
    /// Final mode (`q5`, `q6`, ...).
    pub final_mode: String,
    /// Why the run stopped, in words.
    pub termination: String,
    /// Targets reached.
    pub targets_reached: usize,
    /// DSM periods of the run.
    pub control_periods: u64,
    /// Sphere radius, mm.
    pub sphere_radius_mm: f64,
    /// Spheres of link 1 and link 2.
    pub spheres: [usize; 2],
    /// The base origin r0, world mm.
    pub base: [f64; 3],
    /// The targets, world mm.
    pub path: Vec<[f64; 3]>,
    /// One entry per step of the trace.
    pub steps: Vec<SceneStep>,
    /// Every bend, with the step it happened in.
    pub bends: Vec<SceneBend>,
    /// How closely the drawn arm follows the camera.
    pub fidelity: Fidelity,
}

/// One step of the trace (any mode), with the arm drawn at its joints.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneStep {
    /// Control periods elapsed (hybrid time t).
    pub period: u64,
    /// Jumps taken so far (hybrid time j).
    pub jump: u64,
    /// The mode the step ran in.
    pub mode: KfMode,
    /// The target being tracked, 1-based (0 once the path is done).
    pub target: usize,
    /// Joint values, rad.
    pub joints: [f64; 4],
    /// The end effector as the camera saw it, world mm.
    pub seen: [f64; 3],
    /// `|x_tar - x_cur|`, mm (eq. 5).
    pub error_mm: f64,
    /// Sphere centres, link 1 (proximal first) then link 2, world mm.
    pub centres: Vec<[f64; 3]>,
    /// The tool point of the drawn arm, world mm.
    pub tool: [f64; 3],
}

/// One bend: where the end effector jumped from and to.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneBend {
    /// Index of the step (in [`Scene::steps`]) that bent; `None` when the
    /// trace has no q3 step for it.
    pub step: Option<usize>,
    /// The control period it happened at.
    pub period: u64,
    /// The target being tracked, 1-based.
    pub target: usize,
    /// What triggered it.
    pub cause: BendCause,
    /// `x_k^-`, world mm.
    pub before: [f64; 3],
    /// `x_k^+`, world mm.
    pub after: [f64; 3],
    /// `L1` before and after, mm.
    pub l1_mm: [f64; 2],
}

/// How closely the drawn arm follows what the camera saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fidelity {
    /// The largest `|drawn tool point - camera's end effector|` over every
    /// step, mm (0 for an empty trace).
    pub max_tool_gap_mm: f64,
    /// The step where it is largest.
    pub worst_step: Option<usize>,
    /// The camera's noise sigma, mm (0: exact).
    pub camera_noise_mm: f64,
    /// Bends whose shape was solved again and whose `L1` matches the
    /// record within [`L1_MATCH_MM`].
    pub bends_matched: usize,
    /// Bends in the summary.
    pub bends_total: usize,
}

/// How close a rebuilt bend's `L1` must be to the recorded one to count
/// as the same bend, mm.
pub const L1_MATCH_MM: f64 = 1e-6;

impl Fidelity {
    /// The drawn arm is the plant's: every bend matched and the tool within
    /// 1 micrometre of the camera's end effector (a gap no drawing shows).
    pub fn exact(&self) -> bool {
        self.bends_matched == self.bends_total && self.max_tool_gap_mm <= 1e-3
    }
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl Scene {
    /// Rebuilds every step of `report`, a run of `cfg` (see the module docs).
    pub fn from_run(cfg: &RunConfig, report: &RunReport) -> Result<Scene, ReplayError> {
        let mut arm = DeformableArm::new(cfg.arm.clone())?;
        let payload = cfg.payload;
        let hang = |arm: &mut DeformableArm, target: usize| -> Result<(), ReplayError> {
            if let Some(p) = payload.filter(|p| p.from_target == target) {
                arm.set_payload(p.kg)?;
            }
            Ok(())
        };
        hang(&mut arm, 1)?;
        let base = arr(&arm.points().r0);
        let summary = &report.summary;
        let mut records = summary.bends.iter();
        let mut bends = Vec::with_capacity(summary.bends.len());
        let mut matched = 0;
        let mut steps = Vec::with_capacity(report.trace.steps.len());
        let mut worst: (f64, Option<usize>) = (0.0, None);
        let mut target = 1;
        for (i, rec) in report.trace.steps.iter().enumerate() {
            let mode = rec.mode;
            let joints = Vector4::from(rec.joints);
            if !joints.iter().all(|v| v.is_finite()) {
                return Err(ReplayError::Joints { step: i });
            }
            arm.command(joints);
            if mode == KfMode::Q3
                && let Some(b) = records.next()
            {
                if bend_again(&mut arm, cfg, report, b)? {
                    matched += 1;
                }
                bends.push(scene_bend(b, Some(i)));
            }
            if rec.target != target {
                target = rec.target;
                hang(&mut arm, target)?;
            }
            let frames = arm.frames_at(&joints);
            let tool = frames.end_effector;
            let gap = (tool - Vector3::from(rec.end_effector)).norm();
            if gap > worst.0 || gap.is_nan() {
                worst = (gap, Some(i));
            }
            steps.push(SceneStep {
                period: rec.period,
                jump: rec.jump,
                mode,
                target: rec.target,
                joints: rec.joints,
                seen: rec.end_effector,
                error_mm: rec.error_mm,
                centres: frames.sphere_centres().map(|c| arr(&c)).collect(),
                tool: arr(&tool),
            });
        }
        // Bends the trace has no q3 step for (a trace cut short) still mark
        // their jump.
        bends.extend(records.map(|b| scene_bend(b, None)));
        let config = arm.config();
        Ok(Scene {
            name: summary.scenario.clone(),
            controller_mode: summary.controller_mode.to_string(),
            final_mode: summary.final_mode.to_string(),
            termination: summary.termination.clone(),
            targets_reached: summary.targets_reached,
            control_periods: summary.control_periods,
            sphere_radius_mm: config.sphere_radius_mm,
            spheres: [config.link1.spheres, config.link2.spheres],
            base,
            path: report.path.clone(),
            steps,
            bends,
            fidelity: Fidelity {
                max_tool_gap_mm: worst.0,
                worst_step: worst.1,
                camera_noise_mm: cfg.camera_noise_mm,
                bends_matched: matched,
                bends_total: summary.bends.len(),
            },
        })
    }
}

fn scene_bend(b: &BendRecord, step: Option<usize>) -> SceneBend {
    SceneBend {
        step,
        period: b.period,
        target: b.target,
        cause: b.cause,
        before: b.end_effector_before,
        after: b.end_effector_after,
        l1_mm: [b.l1_before_mm, b.l1_after_mm],
    }
}

/// Solves the bend of `b` again on `arm` as the controller did (link 1 to
/// the solution of eq. 23 for the bend's target, from the arm's current
/// shape) and applies it; `true` when the new `L1` matches the record. A
/// bend the record says failed leaves the shape as it is (as it left the
/// plant's), and matches when `L1` is unchanged.
fn bend_again(
    arm: &mut DeformableArm,
    cfg: &RunConfig,
    report: &RunReport,
    b: &BendRecord,
) -> Result<bool, ReplayError> {
    // A visit of q3 that bent nothing (`made = false`) leaves the link.
    let failed = !b.made || !(b.outcome == "converged" || b.outcome == "iteration_bound");
    let target = b
        .target
        .checked_sub(1)
        .and_then(|k| report.path.get(k))
        .map(|p| Vector3::from(*p));
    if let (false, Some(target)) = (failed, target) {
        let seen = arm.points();
        let d = (target - seen.r0).norm();
        let l2 = (seen.r4 - seen.r3).norm();
        let problem = BendProblem {
            link: arm.link(LinkId::Link1),
            limits: arm.config().link1.limits,
            target_distance_mm: d,
            l2_mm: l2,
            margin_mm: cfg.params.bend_margin_mm_for(
                d,
                (seen.r3 - seen.r0).norm(),
                l2,
                (seen.end_effector - seen.r4).norm(),
            ),
        };
        let angles = match bend_link(&problem, &cfg.params.bend) {
            Ok(BendOutcome::Converged(r) | BendOutcome::IterationBound(r)) => Some(r.angles),
            _ => None,
        };
        if let Some(angles) = angles {
            arm.bend_link(LinkId::Link1, angles)?;
        }
    }
    Ok((arm.l1() - b.l1_after_mm).abs() <= L1_MATCH_MM)
}
