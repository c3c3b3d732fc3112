//! The continuous state X of the controller's automaton: the plant (arm and
//! camera, which the controller reaches only through `observe` and `command`)
//! and the controller's memory (J-hat, the target queue, counters).

use super::law;
use super::oracle;
use super::params::{ControllerMode, ControllerParams};
use super::plan::PeriodPlanner;
use super::report::{BendCause, BendRecord};
use crate::arm::{ArmPoints, Camera, DeformableArm, LinkId};
use crate::automaton::Step;
use crate::bend::{BendOutcome, BendProblem, bend_link};
use nalgebra::{Matrix3x4, Vector3, Vector4};
use std::sync::Arc;

/// The plant: what the controller drives. It sees it through the camera and
/// the joint encoders, and acts on it through joint commands and bends.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The simulated arm.
    pub arm: DeformableArm,
    /// The camera that measures r0, r3, r4 and the end effector.
    pub camera: Camera,
}

/// A payload put on the end effector when the run reaches a given target.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PayloadPlan {
    /// Mass, kg.
    pub kg: f64,
    /// Applied when tracking of this target (1-based) begins.
    pub from_target: usize,
}

/// What the last DSM period left for eq. 19.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodMemory {
    /// Step length `a` (eq. 13).
    pub step_length: f64,
    /// `epsilon` of eq. 17.
    pub epsilon: f64,
}

/// Counters kept on every run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Counters {
    /// DSM periods.
    pub control_periods: u64,
    /// JEM probe moves.
    pub probe_moves: u64,
    /// Visits of JEM.
    pub jacobian_estimations: u64,
    /// Every bend.
    pub bends: Vec<BendRecord>,
    /// Targets reached.
    pub targets_reached: usize,
    /// Largest error at the moment a target counted as reached, mm.
    pub max_error_at_reach_mm: f64,
    /// Times the friction lock gave way (a kinematic change no bend caused).
    pub sags: u64,
    /// A lower bound on this run's control periods, a theorem for every
    /// run: the sum over the targets reached of `ceil((|P_j - P_{j-1}| -
    /// M_j) / s_j)` (definitions and proof on [`KfState::target_reached`]).
    pub lower_bound_control_periods: u64,
    /// The largest end-effector motion of one DSM period so far, mm (as the
    /// camera saw it).
    pub max_period_motion_mm: f64,
    /// The end effector's total motion outside DSM periods so far (probe
    /// moves, bends, eq. 11 resets), mm, as the camera saw it.
    pub outside_motion_mm: f64,
}

impl Counters {
    /// A lower bound on this run's probe moves, a theorem for the
    /// kinematic-free semantics: `n (1 + bends)`, less `n` when a budget
    /// stopped the run in q1 or q3 (`cut_in_q1_or_q3`), and 0 for the
    /// oracle, which never probes.
    ///
    /// Proof: every run starts in q1 (I = {q1} x X) and every bend is
    /// followed by `q3 -> q1` (eq. 12, whose guard is `true`), so q1 is
    /// entered at least `1 + bends` times, and each visit of q1 under the
    /// paper's and the default semantics probes each of the `n` joints once
    /// ([`KfState::jacobian_estimate`]) before it can be left. A budget can
    /// cut one of those visits short: a run stopped in q1 may have entered
    /// it without probing, and one stopped in q3 has made its last bend
    /// without the `q3 -> q1` that follows; `bends` counts only bends that
    /// ran, so at most one visit is lost.
    pub fn lower_bound_probe_moves(&self, mode: ControllerMode, cut_in_q1_or_q3: bool) -> u64 {
        match mode {
            ControllerMode::Oracle => 0,
            ControllerMode::Paper | ControllerMode::PaperBounded | ControllerMode::Default => {
                let visits =
                    (1 + self.bends.len() as u64).saturating_sub(u64::from(cut_in_q1_or_q3));
                law::N_JOINTS as u64 * visits
            }
        }
    }
}

/// Where a change of the camera's reading came from, for the lower bound
/// on control periods: a DSM period, or anything else (a probe move, a
/// bend, an eq. 11 reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Motion {
    Period,
    Outside,
}

pub(crate) const STALL_WINDOW: usize = 64;

/// The state X of the kinematic-free automaton.
///
/// Its `Debug` prints what the atoms read (a verifier witness stays one
/// readable line), not the whole plant.
#[derive(Clone)]
pub struct KfState {
    pub(crate) plant: Plant,
    pub(crate) params: Arc<ControllerParams>,
    pub(crate) theta_min: Vector4<f64>,
    pub(crate) theta_max: Vector4<f64>,
    /// `L_max1 + L_max2` (Assumption 3).
    pub(crate) l_max_sum: f64,
    pub(crate) path: Arc<Vec<Vector3<f64>>>,
    pub(crate) current: usize,
    /// Joint values as the encoders read them.
    pub(crate) theta: Vector4<f64>,
    /// The last camera measurement.
    pub(crate) seen: ArmPoints,
    pub(crate) jacobian: Matrix3x4<f64>,
    pub(crate) last: Option<PeriodMemory>,
    pub(crate) commanded_past_limit: [bool; 4],
    pub(crate) last_bend_cause: Option<BendCause>,
    pub(crate) distances: [f64; STALL_WINDOW],
    pub(crate) distance_count: usize,
    /// The declared variable `bends_left`: bends this target may still
    /// use (`max_bends_per_target` when tracking of a target begins).
    pub(crate) bends_left: u32,
    /// The declared variable `estimations_left`: `q2 -> q1` jumps the run
    /// may still take (`max_estimations_per_target` x the targets at the
    /// start).
    pub(crate) estimations_left: u64,
    pub(crate) bend_failed: bool,
    pub(crate) payload: Option<PayloadPlan>,
    pub(crate) counters: Counters,
    /// Where tracking of the current target began (the reach point of the
    /// previous one, or the start), for the lower bound.
    pub(crate) tracking_from: Vector3<f64>,
    /// The end-effector motion outside DSM periods since tracking of the
    /// current target began, mm (the `M_j` of the lower bound).
    pub(crate) outside_motion_mm: f64,
    /// The largest end-effector motion of one DSM period since tracking of
    /// the current target began, mm.
    pub(crate) target_period_motion_mm: f64,
}

impl std::fmt::Debug for KfState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = |x: &Vector3<f64>| format!("[{:.1}, {:.1}, {:.1}]", x.x, x.y, x.z);
        let last = self.last.map(|m| (m.step_length, m.epsilon));
        write!(
            f,
            "KfState {{ mode: {}, target: {}/{} at {}, end_effector: {}, r0: {}, joints: [{:.3}, {:.3}, {:.3}, {:.3}], \
             jacobian: {:.1?}, last (a, epsilon): {:?}, commanded_past_limit: {:?}, bends_left: {}, estimations_left: {}, bend_failed: {}, stalled: {} }}",
            self.params.mode.name(),
            self.current + 1,
            self.path.len(),
            self.target().map_or("none".to_string(), |t| v(&t)),
            v(&self.seen.end_effector),
            v(&self.seen.r0),
            self.theta[0],
            self.theta[1],
            self.theta[2],
            self.theta[3],
            self.jacobian.as_slice(),
            last,
            self.commanded_past_limit,
            self.bends_left,
            self.estimations_left,
            self.bend_failed,
            self.stalled(),
        )
    }
}

impl KfState {
    /// A fresh state: the arm at its initial joints, the first target current.
    pub fn new(
        plant: Plant,
        params: Arc<ControllerParams>,
        path: Arc<Vec<Vector3<f64>>>,
        payload: Option<PayloadPlan>,
    ) -> KfState {
        let mut plant = plant;
        let cfg = plant.arm.config();
        let theta_min = Vector4::from(cfg.theta_min);
        let theta_max = Vector4::from(cfg.theta_max);
        let l_max_sum = plant.arm.l_max1() + plant.arm.l_max2();
        let bends_left = params.max_bends_per_target;
        let estimations_left =
            u64::from(params.max_estimations_per_target).saturating_mul(path.len() as u64);
        let theta = plant.arm.joints();
        let seen = plant.camera.observe(&plant.arm);
        let mut state = KfState {
            plant,
            params,
            theta_min,
            theta_max,
            l_max_sum,
            path,
            current: 0,
            theta,
            seen,
            jacobian: Matrix3x4::zeros(),
            last: None,
            commanded_past_limit: [false; 4],
            last_bend_cause: None,
            distances: [0.0; STALL_WINDOW],
            distance_count: 0,
            bends_left,
            estimations_left,
            bend_failed: false,
            payload,
            counters: Counters::default(),
            tracking_from: seen.end_effector,
            outside_motion_mm: 0.0,
            target_period_motion_mm: 0.0,
        };
        state.apply_payload_plan();
        state
    }

    /// The counters so far.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The plant (for inspection after a run).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// J-hat as last estimated or updated.
    pub fn jacobian(&self) -> &Matrix3x4<f64> {
        &self.jacobian
    }

    /// Joint values as the encoders read them.
    pub fn joints(&self) -> Vector4<f64> {
        self.theta
    }

    /// The last camera measurement.
    pub fn seen(&self) -> &ArmPoints {
        &self.seen
    }

    /// Index (0-based) of the current target; equals the path length when done.
    pub fn current_target(&self) -> usize {
        self.current
    }

    /// The path.
    pub fn path(&self) -> &[Vector3<f64>] {
        &self.path
    }

    /// The current target, if any is left.
    pub fn target(&self) -> Option<Vector3<f64>> {
        self.path.get(self.current).copied()
    }

    /// What the last DSM period left for eq. 19 (`None` after JEM, BOM or q4).
    pub fn last_period(&self) -> Option<PeriodMemory> {
        self.last
    }

    /// `|x_tar - x_cur|`, 0 when the path is done.
    pub fn error_mm(&self) -> f64 {
        self.target()
            .map_or(0.0, |t| (t - self.seen.end_effector).norm())
    }

    fn apply_payload_plan(&mut self) {
        if let Some(p) = self.payload.filter(|p| p.from_target == self.current + 1) {
            let before = (self.plant.arm.l1(), self.plant.arm.l2());
            // A validated plan never fails here; a failure leaves the arm as it was.
            let _ = self.plant.arm.set_payload(p.kg);
            if (self.plant.arm.l1(), self.plant.arm.l2()) != before {
                self.counters.sags += 1;
            }
        }
    }

    /// Reads the camera, and books the end effector's motion since the
    /// last reading as a DSM period's or as motion outside the periods (every
    /// change of `seen` goes through here, which the lower bound on control
    /// periods relies on).
    fn observe(&mut self, motion: Motion) {
        let before = self.seen.end_effector;
        self.seen = self.plant.camera.observe(&self.plant.arm);
        let moved = (self.seen.end_effector - before).norm();
        match motion {
            Motion::Period => {
                self.target_period_motion_mm = self.target_period_motion_mm.max(moved);
                self.counters.max_period_motion_mm = self.counters.max_period_motion_mm.max(moved);
            }
            Motion::Outside => {
                self.outside_motion_mm += moved;
                self.counters.outside_motion_mm += moved;
            }
        }
    }

    fn command(&mut self, theta: Vector4<f64>, motion: Motion) -> crate::arm::Actuation {
        let act = self.plant.arm.command(theta);
        self.counters.sags += act.sagged as u64;
        self.theta = act.applied;
        self.observe(motion);
        act
    }

    fn push_distance(&mut self, d: f64) {
        self.distances[self.distance_count % STALL_WINDOW] = d;
        self.distance_count += 1;
    }

    fn clear_progress(&mut self) {
        self.distance_count = 0;
    }

    /// Default Q1's extra condition: over the last `stall_periods` DSM periods
    /// the distance to the target fell by less than `stall_progress_mm`.
    pub fn stalled(&self) -> bool {
        let k = (self.params.stall_periods as usize).clamp(1, STALL_WINDOW - 1);
        if self.distance_count <= k {
            return false;
        }
        let newest = self.distances[(self.distance_count - 1) % STALL_WINDOW];
        let oldest = self.distances[(self.distance_count - 1 - k) % STALL_WINDOW];
        oldest - newest < self.params.stall_progress_mm
    }

    // ------------------------------------------------------------ flows (f)

    /// q1, JEM (eqs. 3-4): probe each actuator once by `probe_rad`, away from
    /// its nearer limit, and build J-hat column by column. The oracle
    /// instead takes the arm's true Jacobian (no probe move).
    pub fn jacobian_estimate(&mut self) -> Step {
        self.counters.jacobian_estimations += 1;
        if self.params.mode == ControllerMode::Oracle {
            self.jacobian = oracle::true_jacobian(&self.plant.arm, &self.theta);
            self.commanded_past_limit = [false; 4];
            self.last = None;
            return Step::Advanced { dt: 0.0 };
        }
        let probe = self.params.probe_rad;
        for i in 0..4 {
            let before_x = self.seen.end_effector;
            let before_theta = self.theta[i];
            let towards_max =
                self.theta_max[i] - self.theta[i] >= self.theta[i] - self.theta_min[i];
            let mut cmd = self.theta;
            cmd[i] += if towards_max { probe } else { -probe };
            self.command(cmd, Motion::Outside);
            self.counters.probe_moves += 1;
            let column = law::jacobian_column(
                &(self.seen.end_effector - before_x),
                self.theta[i] - before_theta,
            );
            self.jacobian.set_column(i, &column);
        }
        self.commanded_past_limit = [false; 4];
        self.last = None;
        Step::Advanced { dt: 0.0 }
    }

    /// q2, DSM: one control period of eqs. 13-17.
    ///
    /// - paper: the step of eq. 13, the pseudo-inverse of eq. 14 (the SVD's
    ///   when `J J^T` is singular), and eq. 14's null-space term whole;
    /// - default: the step to the whole-period planner's next entry point
    ///   ([`PeriodPlanner`], or the one-target lookahead step with
    ///   `plan_horizon = 0`; at most `max_step_mm`), the damped
    ///   pseudo-inverse, the null-space
    ///   term scaled to at most `centring_max_rad`, and a Broyden update of
    ///   J-hat from the motion seen;
    /// - oracle: as the default, with J-hat the arm's true Jacobian at the
    ///   current joints instead of a Broyden update.
    pub fn differential_motion(&mut self) -> Step {
        let Some(target) = self.target() else {
            return Step::Blocked {
                reason: "no target left in DSM".into(),
            };
        };
        let p = Arc::clone(&self.params);
        if p.mode == ControllerMode::Oracle {
            self.jacobian = oracle::true_jacobian(&self.plant.arm, &self.theta);
        }
        let x_cur = self.seen.end_effector;
        let dx = target - x_cur;
        let distance = dx.norm();
        let (a, dx_desired) = match p.mode {
            ControllerMode::Paper | ControllerMode::PaperBounded => {
                let a =
                    law::step_length_paper(distance, p.step_far_mm, p.step_mid_mm, p.step_near_mm);
                (a, law::desired_displacement(&dx, a))
            }
            ControllerMode::Default | ControllerMode::Oracle => {
                let radius = (p.r_th_mm - p.lookahead_margin_mm).max(0.0);
                let step = if p.plan_horizon == 0 {
                    let next = self.path.get(self.current + 1);
                    law::lookahead_step(&x_cur, &target, next, radius, p.max_step_mm)
                } else {
                    PeriodPlanner::new(p.plan_horizon as usize).step(
                        &x_cur,
                        &self.path[self.current..],
                        radius,
                        p.max_step_mm,
                    )
                };
                (step.norm(), step)
            }
        };
        let pinv = match p.mode {
            ControllerMode::Paper | ControllerMode::PaperBounded => {
                law::pseudo_inverse(&self.jacobian)
                    .or_else(|| self.jacobian.pseudo_inverse(1e-9).ok())
            }
            ControllerMode::Default | ControllerMode::Oracle => {
                law::damped_pseudo_inverse(&self.jacobian, p.damping, p.damping_threshold)
            }
        };
        let Some(pinv) = pinv.filter(|m| m.iter().all(|v| v.is_finite())) else {
            // No usable J-hat: do not move, and let eq. 19 send us back to JEM.
            self.last = Some(PeriodMemory {
                step_length: a,
                epsilon: f64::INFINITY,
            });
            return Step::Advanced { dt: 0.0 };
        };
        let nu = law::centring_task(
            &self.theta,
            &self.theta_min,
            &self.theta_max,
            &p.weights,
            p.lambda,
        );
        let dtheta = match p.mode {
            // Eq. 14 as printed.
            ControllerMode::Paper | ControllerMode::PaperBounded => {
                law::control_signal(&self.jacobian, &pinv, &dx_desired, &nu)
            }
            ControllerMode::Default | ControllerMode::Oracle => {
                let mut centring =
                    law::control_signal(&self.jacobian, &pinv, &Vector3::zeros(), &nu);
                let biggest = centring.amax();
                if biggest > p.centring_max_rad && biggest > 0.0 {
                    centring *= p.centring_max_rad / biggest;
                }
                pinv * dx_desired + centring
            }
        };
        let cmd = self.theta + dtheta;
        let mut past = [false; 4];
        for (i, flag) in past.iter_mut().enumerate() {
            *flag = cmd[i] > self.theta_max[i] || cmd[i] < self.theta_min[i];
        }
        let theta_before = self.theta;
        self.command(cmd, Motion::Period);
        let dx_actual = self.seen.end_effector - x_cur;
        let epsilon = law::jacobian_deviation(&dx_actual, &dx_desired);
        if p.mode == ControllerMode::Default {
            let dtheta = self.theta - theta_before;
            if dtheta.norm() > p.broyden_min_motion_rad {
                self.jacobian = law::broyden_update(&self.jacobian, &dtheta, &dx_actual);
            }
        }
        self.last = Some(PeriodMemory {
            step_length: a,
            epsilon,
        });
        self.commanded_past_limit = past;
        self.counters.control_periods += 1;
        let d = (target - self.seen.end_effector).norm();
        self.push_distance(d);
        Step::Advanced { dt: 1.0 }
    }

    /// q3, BOM: bend link 1 to the solution of eq. 23 for the current target.
    pub fn bending_operation(&mut self) -> Step {
        let Some(target) = self.target() else {
            return Step::Blocked {
                reason: "no target left in BOM".into(),
            };
        };
        let cause = if self.commanded_past_limit.iter().any(|&b| b) {
            BendCause::Q2
        } else {
            BendCause::Q1
        };
        let seen = self.seen;
        let d = (target - seen.r0).norm();
        let l2 = (seen.r4 - seen.r3).norm();
        let l1_before = (seen.r3 - seen.r0).norm();
        let limits = self.plant.arm.config().link1.limits;
        let problem = BendProblem {
            link: self.plant.arm.link(LinkId::Link1),
            limits,
            target_distance_mm: d,
            l2_mm: l2,
            margin_mm: self.params.bend_margin_mm_for(
                d,
                l1_before,
                l2,
                (seen.end_effector - seen.r4).norm(),
            ),
        };
        let outcome = bend_link(&problem, &self.params.bend);
        let (result, outcome_text) = match outcome {
            Ok(BendOutcome::Converged(r)) => (Some(r), "converged".to_string()),
            Ok(BendOutcome::IterationBound(r)) => (Some(r), "iteration_bound".to_string()),
            Ok(BendOutcome::Infeasible { reason }) => (None, format!("infeasible: {reason}")),
            Err(e) => (None, format!("error: {e}")),
        };
        let mut outcome_text = outcome_text;
        let min_change = self.params.effective_min_bend_change_mm();
        let mut made = true;
        match result {
            Some(r) if min_change > 0.0 && (r.l1_mm - l1_before).abs() < min_change => {
                made = false;
                outcome_text = format!(
                    "not made: eq. 23 gives L1 {:.2} mm, within {min_change} mm of the current {:.2} mm",
                    r.l1_mm, l1_before
                );
            }
            Some(r) => {
                if let Err(e) = self.plant.arm.bend_link(LinkId::Link1, r.angles) {
                    self.bend_failed = true;
                    outcome_text = format!("error: {e}");
                }
            }
            None => self.bend_failed = true,
        }
        self.observe(Motion::Outside);
        self.counters.bends.push(BendRecord {
            target: self.current + 1,
            cause,
            l1_before_mm: l1_before,
            l1_after_mm: (self.seen.r3 - self.seen.r0).norm(),
            period: self.counters.control_periods,
            end_effector_before: seen.end_effector.into(),
            end_effector_after: self.seen.end_effector.into(),
            outcome: outcome_text,
            made,
        });
        self.last_bend_cause = Some(cause);
        self.last = None;
        self.clear_progress();
        Step::Advanced { dt: 0.0 }
    }

    /// q4: the target is reached; pop it from the queue.
    ///
    /// It also adds the target's term to the lower bound on control
    /// periods, `ceil((|P_j - P_{j-1}| - M_j) / s_j)` (0 when negative),
    /// where `P_j` is where the camera saw the end effector when target `j`
    /// counted as reached (`P_0` the start), `M_j` the end effector's motion
    /// outside DSM periods while target `j` was tracked (probe moves, bends,
    /// eq. 11 resets), and `s_j` the larger of the step cap
    /// ([`ControllerParams::step_cap_mm`]) and the largest motion of one of
    /// those DSM periods.
    ///
    /// Proof that it bounds the `n_j` DSM periods of target `j`: every
    /// change of the camera's reading is booked as a period's motion or as
    /// motion outside the periods (`KfState::observe`), so the readings from
    /// `P_{j-1}` to `P_j` are a chain of `n_j` period moves, each of length
    /// at most `s_j`, and other moves of total length `M_j`; by the triangle
    /// inequality `|P_j - P_{j-1}| <= n_j s_j + M_j`. Summing over the
    /// targets reached bounds the run's periods, which include them (the
    /// periods spent on a target never reached only add). The quotient is
    /// taken less 1e-9 before rounding up, so that rounding cannot lift an
    /// exact integer by one.
    pub fn target_reached(&mut self) -> Step {
        let err = self.error_mm();
        self.counters.max_error_at_reach_mm = self.counters.max_error_at_reach_mm.max(err);
        let reach_point = self.seen.end_effector;
        let step = self.params.step_cap_mm().max(self.target_period_motion_mm);
        let left = (reach_point - self.tracking_from).norm() - self.outside_motion_mm;
        if left > 0.0 && step > 0.0 {
            self.counters.lower_bound_control_periods +=
                (left / step - 1e-9).ceil().max(0.0) as u64;
        }
        self.tracking_from = reach_point;
        self.outside_motion_mm = 0.0;
        self.target_period_motion_mm = 0.0;
        self.counters.targets_reached += 1;
        Step::Advanced { dt: 0.0 }
    }

    // ------------------------------------------------------------ resets (R)

    /// Leaving q4 (eqs. 20-21): the reached target leaves the queue `P_tar`
    /// and the next one starts with all its bends (the declared update
    /// `targets_left := targets_left - 1; bends_left := max_bends`).
    pub fn pop_target(&mut self) {
        self.current += 1;
        self.bends_left = self.params.max_bends_per_target;
        self.bend_failed = false;
        self.last = None;
        self.clear_progress();
        self.apply_payload_plan();
    }

    /// `q2 -> q1` (eq. 19): one re-estimation of the run's allowance is
    /// spent (the declared update `estimations_left := estimations_left -
    /// 1`; the guard asks for one left, so it cannot wrap).
    pub fn spend_estimation(&mut self) {
        self.estimations_left = self.estimations_left.saturating_sub(1);
    }

    /// eq. 11: after a bend caused by Q2, the joints commanded past a limit
    /// go to their middle value (the paper), or under the default semantics
    /// the fraction `q2_reset_fraction` of the way there; otherwise x' is
    /// only measured. The bend just made is spent from this target's
    /// allowance (the declared update `bends_left := bends_left - 1`).
    pub fn centre_blocked_joints(&mut self) {
        self.bends_left = self.bends_left.saturating_sub(1);
        if self.last_bend_cause == Some(BendCause::Q2) {
            let fraction = match self.params.mode {
                ControllerMode::Paper | ControllerMode::PaperBounded => 1.0,
                ControllerMode::Default | ControllerMode::Oracle => self.params.q2_reset_fraction,
            };
            let mut cmd = self.theta;
            for i in 0..4 {
                if self.commanded_past_limit[i] {
                    let middle = 0.5 * (self.theta_min[i] + self.theta_max[i]);
                    cmd[i] += fraction * (middle - cmd[i]);
                }
            }
            self.command(cmd, Motion::Outside);
        }
        self.commanded_past_limit = [false; 4];
    }

    // ------------------------------------------------------------ atoms

    /// eq. 2.
    pub fn far(&self) -> bool {
        self.target()
            .is_some_and(|t| (t - self.seen.r0).norm() > self.l_max_sum)
    }

    /// Q1: the target looks unreachable.
    ///
    /// - paper: eq. 6 as printed;
    /// - default and oracle: eq. 6 once progress has stalled, or (with
    ///   `shell_test`) at once when the measured lengths cannot reach the
    ///   target ([`KfState::outside_shell`]); the oracle's J-hat is the true
    ///   Jacobian.
    pub fn q1(&self) -> bool {
        let Some(t) = self.target() else { return false };
        let dx = t - self.seen.end_effector;
        let eq6 = law::eq6_holds(&self.jacobian, &dx, self.params.phi_max_rad);
        match self.params.mode {
            ControllerMode::Paper | ControllerMode::PaperBounded => eq6,
            ControllerMode::Default | ControllerMode::Oracle => {
                (self.params.shell_test && self.outside_shell()) || (eq6 && self.stalled())
            }
        }
    }

    /// The default's geometric test for an unreachable target: its distance
    /// from `r0` lies outside `[|L1 - L2| - T, L1 + L2 + T]`, with `L1 =
    /// |r3 - r0|`, `L2 = |r4 - r3|` and the tool's length `T = |x - r4|` as
    /// the camera measures them (Assumption 3). No joint motion changes these
    /// three lengths (link 1 hangs from the shoulder joints at `r0`, link 2
    /// from the elbow at `r3`, the tool turns about the wrist at `r4`), so by
    /// the triangle inequality no joint values reach a target outside the
    /// shell: a sufficient condition for unreachability that needs no
    /// kinematic model. A small allowance of 1 % of `L1 + L2 + T` keeps
    /// camera noise from firing it on the shell itself.
    pub fn outside_shell(&self) -> bool {
        let Some(t) = self.target() else { return false };
        let s = &self.seen;
        let (l1, l2, tool) = (
            (s.r3 - s.r0).norm(),
            (s.r4 - s.r3).norm(),
            (s.end_effector - s.r4).norm(),
        );
        let d = (t - s.r0).norm();
        let slack = 0.01 * (l1 + l2 + tool);
        d < (l1 - l2).abs() - tool - slack || d > l1 + l2 + tool + slack
    }

    /// eq. 7, read on the last command.
    pub fn q2(&self) -> bool {
        self.commanded_past_limit.iter().any(|&b| b)
    }

    /// eq. 18.
    pub fn reached(&self) -> bool {
        self.target()
            .is_some_and(|t| (t - self.seen.end_effector).norm() < self.params.r_th_mm)
    }

    /// eq. 19.
    pub fn jacobian_bad(&self) -> bool {
        self.last.is_some_and(|m| {
            m.epsilon
                > self
                    .params
                    .epsilon_max_unit
                    .threshold_mm(self.params.epsilon_max, m.step_length)
        })
    }

    /// Default and oracle: this target has used its `max_bends_per_target`
    /// bends, or the last bend found no shape (the spec's bend cap); never
    /// under the paper's semantics, whose only way into q6 is eq. 2.
    pub fn no_bend_left(&self) -> bool {
        !self.params.mode.papers_law() && (self.bend_failed || self.bends_left == 0)
    }

    // ------------------------------------------------------------ declared variables

    /// The declared variable `targets_left`: the targets still in the queue
    /// `P_tar`, the current one included (it leaves when q4 is left).
    pub fn targets_left_var(&self) -> f64 {
        (self.path.len() - self.current.min(self.path.len())) as f64
    }

    /// The declared variable `bends_left`.
    pub fn bends_left_var(&self) -> f64 {
        f64::from(self.bends_left)
    }

    /// The declared variable `estimations_left`.
    pub fn estimations_left_var(&self) -> f64 {
        self.estimations_left as f64
    }

    /// Bends made on the current target so far.
    pub fn bends_this_target(&self) -> u32 {
        self.params
            .max_bends_per_target
            .saturating_sub(self.bends_left)
    }
}
