//! The `random_path` target: random paths of targets with random controller
//! parameters, run with the monitor on, and the properties every run must have.

use hybrid_robot::arm::{Camera, DeformableArm};
use hybrid_robot::automaton::{Executor, Limits, Termination, TraceLevel};
use hybrid_robot::bend::BendSettings;
use hybrid_robot::controller::{
    self, ControllerMode, ControllerParams, KfMode, KfState, Outcome, PayloadPlan, PeriodRecord,
    Plant, RunConfig, Summary,
};
use nalgebra::{Vector3, Vector4};
use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::sync::Arc;

/// Most targets [`expand_path`] produces (a few hundred).
pub const MAX_PATH_TARGETS: usize = 300;

/// One piece of a random path, turned into targets by [`expand_path`]. The
/// pieces cover reachable targets, targets near the
/// base (inside the hole of the initial workspace), far beyond reach,
/// duplicates and collinear runs.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetPiece {
    /// The end effector of the initial arm at these joint values (clamped
    /// into the joint limits): reachable without a bend.
    Reachable {
        /// Joint values, rad.
        joints: [f64; 4],
    },
    /// The previous target (the initial end effector for the first one)
    /// moved by `delta_mm`: a random walk.
    Step {
        /// The move, world mm.
        delta_mm: [f64; 3],
    },
    /// `r0 + distance_mm * direction / |direction|` (world `+x` for a zero
    /// direction): near the base for small distances, beyond reach past
    /// `L_max1 + L_max2`.
    FromBase {
        /// Direction from the base origin (any length).
        direction: [f64; 3],
        /// Distance from the base origin, mm.
        distance_mm: f64,
    },
    /// A point in world mm, anywhere.
    Absolute {
        /// The point, world mm.
        point_mm: [f64; 3],
    },
    /// The previous target `times` more times (duplicates).
    Repeat {
        /// How many copies.
        times: usize,
    },
    /// `count` targets continuing from the previous one by `step_mm` each
    /// (a collinear run).
    Collinear {
        /// The step between targets, world mm.
        step_mm: [f64; 3],
        /// How many targets.
        count: usize,
    },
}

/// The targets of `pieces` for `arm` (at its initial joints), at most
/// `max_targets` (itself capped at [`MAX_PATH_TARGETS`]) and at least one
/// (the initial end effector when the pieces give none). A point that is not
/// finite (an overflowing collinear run) is left out.
pub fn expand_path(
    arm: &DeformableArm,
    pieces: &[TargetPiece],
    max_targets: usize,
) -> Vec<[f64; 3]> {
    let max = max_targets.clamp(1, MAX_PATH_TARGETS);
    let start = arm.points();
    let cfg = arm.config();
    let mut out: Vec<Vector3<f64>> = Vec::new();
    // The controller refuses coordinates beyond MAX_COORDINATE_MM at the
    // edge (tested in tests/controller_runs.rs and by the F1/F2 replays);
    // points farther out are pulled onto that edge so the run checks apply.
    let edge = hybrid_robot::controller::MAX_COORDINATE_MM;
    let push = |out: &mut Vec<Vector3<f64>>, p: Vector3<f64>| {
        if out.len() < max && p.iter().all(|v| v.is_finite()) {
            out.push(p.map(|v| v.clamp(-edge, edge)));
        }
    };
    for piece in pieces {
        let last = out.last().copied().unwrap_or(start.end_effector);
        match piece {
            TargetPiece::Reachable { joints } => {
                let theta = Vector4::from_fn(|i, _| {
                    let (lo, hi) = (cfg.theta_min[i], cfg.theta_max[i]);
                    if joints[i].is_finite() {
                        joints[i].clamp(lo, hi)
                    } else {
                        0.5 * (lo + hi)
                    }
                });
                push(&mut out, arm.end_effector_at(&theta));
            }
            TargetPiece::Step { delta_mm } => push(&mut out, last + Vector3::from(*delta_mm)),
            TargetPiece::FromBase {
                direction,
                distance_mm,
            } => {
                let d = Vector3::from(*direction);
                let n = d.norm();
                let unit = if n.is_finite() && n > 1e-9 {
                    d / n
                } else {
                    Vector3::x()
                };
                push(&mut out, start.r0 + unit * *distance_mm);
            }
            TargetPiece::Absolute { point_mm } => push(&mut out, Vector3::from(*point_mm)),
            TargetPiece::Repeat { times } => {
                for _ in 0..*times {
                    push(&mut out, last);
                }
            }
            TargetPiece::Collinear { step_mm, count } => {
                let step = Vector3::from(*step_mm);
                for k in 1..=*count {
                    push(&mut out, last + step * k as f64);
                }
            }
        }
        if out.len() >= max {
            break;
        }
    }
    if out.is_empty() {
        out.push(start.end_effector);
    }
    out.into_iter().map(|p| [p.x, p.y, p.z]).collect()
}

/// The controller parameters a random path varies, each over `[lo, hi]`:
/// wide boxes around the paper's values (section IV) inside the ranges that
/// [`ControllerParams::validate`] accepts (`phi_max` below pi/2, `probe_rad`
/// at most 0.5, positive lengths). Step lengths stay at 0.2 mm or more:
/// the proportional budget of [`RunConfig::default_limits`] allows 8
/// periods per mm of path.
pub const PARAM_RANGES: [(&str, f64, f64); 23] = [
    ("r_th_mm", 0.1, 20.0),
    ("epsilon_max", 0.05, 10.0),
    ("phi_max_rad", 0.01, 1.57),
    ("weights[0]", 0.0, 10.0),
    ("weights[1]", 0.0, 10.0),
    ("weights[2]", 0.0, 10.0),
    ("weights[3]", 0.0, 10.0),
    ("lambda", 0.0, 20.0),
    ("probe_rad", 1e-4, 0.5),
    ("step_far_mm", 0.2, 20.0),
    ("step_mid_mm", 0.2, 10.0),
    ("step_near_mm", 0.2, 5.0),
    ("max_step_mm", 0.2, 20.0),
    ("bend_margin_mm", 0.0, 100.0),
    ("max_bends_per_target", 0.0, 8.0),
    ("max_estimations_per_target", 1.0, 60.0),
    ("stall_periods", 1.0, 60.0),
    ("stall_progress_mm", 0.01, 5.0),
    ("centring_max_rad", 1e-5, 0.1),
    ("broyden_min_motion_rad", 1e-7, 1e-2),
    ("damping", 0.0, 50.0),
    ("damping_threshold", 1e-6, 0.5),
    ("q2_reset_fraction", 0.01, 1.0),
];

/// Parameters of `mode` with the varied ones set from `knobs` (one per
/// entry of [`PARAM_RANGES`], in order): a knob in `[0, 1]` sets its
/// parameter to `lo + (hi - lo) knob`, a negative knob keeps the paper's
/// value (the default), a knob above 1 reads 1 and NaN reads 0.5. Integer
/// parameters are rounded. The bending optimiser's settings and
/// `shell_test` keep their defaults.
pub fn params_from_knobs(
    mode: ControllerMode,
    knobs: &[f64; PARAM_RANGES.len()],
) -> ControllerParams {
    let d = ControllerParams::default();
    let defaults = [
        d.r_th_mm,
        d.epsilon_max,
        d.phi_max_rad,
        d.weights[0],
        d.weights[1],
        d.weights[2],
        d.weights[3],
        d.lambda,
        d.probe_rad,
        d.step_far_mm,
        d.step_mid_mm,
        d.step_near_mm,
        d.max_step_mm,
        d.bend_margin_mm,
        f64::from(d.max_bends_per_target),
        f64::from(d.max_estimations_per_target),
        f64::from(d.stall_periods),
        d.stall_progress_mm,
        d.centring_max_rad,
        d.broyden_min_motion_rad,
        d.damping,
        d.damping_threshold,
        d.q2_reset_fraction,
    ];
    let v: Vec<f64> = PARAM_RANGES
        .iter()
        .zip(knobs)
        .zip(defaults)
        .map(|((&(_, lo, hi), &k), default)| {
            if k < 0.0 {
                return default;
            }
            let k = if k.is_nan() { 0.5 } else { k.min(1.0) };
            lo + (hi - lo) * k
        })
        .collect();
    ControllerParams {
        mode,
        r_th_mm: v[0],
        epsilon_max: v[1],
        epsilon_max_unit: d.epsilon_max_unit,
        phi_max_rad: v[2],
        weights: [v[3], v[4], v[5], v[6]],
        lambda: v[7],
        probe_rad: v[8],
        step_far_mm: v[9],
        step_mid_mm: v[10],
        step_near_mm: v[11],
        max_step_mm: v[12],
        lookahead_margin_mm: d.lookahead_margin_mm,
        plan_horizon: d.plan_horizon,
        min_bend_change_mm: d.min_bend_change_mm,
        lengthen_spare_mm: d.lengthen_spare_mm,
        bend_margin_mm: v[13],
        max_bends_per_target: v[14].round() as u32,
        max_estimations_per_target: v[15].round() as u32,
        shell_test: d.shell_test,
        stall_periods: v[16].round() as u32,
        stall_progress_mm: v[17],
        centring_max_rad: v[18],
        broyden_min_motion_rad: v[19],
        damping: v[20],
        damping_threshold: v[21],
        q2_reset_fraction: v[22],
        bend: BendSettings::default(),
    }
}

/// The input of the `random_path` target: a path for the default arm, the
/// controller's parameters, camera noise and a payload. `Debug` prints a
/// Rust expression that rebuilds it.
#[derive(Clone, PartialEq)]
pub struct PathCase {
    /// The targets, world mm.
    pub targets: Vec<[f64; 3]>,
    /// The controller.
    pub params: ControllerParams,
    /// Camera noise sigma, mm (0 = exact).
    pub camera_noise_mm: f64,
    /// Seed of the camera noise.
    pub camera_seed: u64,
    /// An optional payload.
    pub payload: Option<PayloadPlan>,
}

/// Most flow steps one checked run may take: the proportional budget of
/// [`RunConfig::default_limits`] is capped here so that one input stays
/// cheap (about a second in the fuzz build). The declared budget counts the
/// length of every leg of the path, also legs to targets beyond reach, and
/// so can be astronomically large (a case replayed in `tests/fuzz_regressions.rs`).
pub const HARNESS_MAX_STEPS: u64 = 200_000;

/// Most jumps one checked run of the paper as printed may take. Its
/// automaton has no bend bound, so a run whose bend changes nothing bends
/// until the jump budget, each bend one run of the bend optimiser: with the
/// proportional budget (2,000 + 200 per target) one such input took minutes
/// in the fuzz build. 600 jumps still end such a run by the jump budget,
/// which is the behaviour the checks look at.
pub const HARNESS_MAX_PRINTED_JUMPS: u64 = 600;

impl PathCase {
    /// The run this case describes: the default arm, the proportional
    /// default budget ([`RunConfig::default_limits`]) with its steps capped
    /// at [`HARNESS_MAX_STEPS`] (and, for the paper as printed, its jumps
    /// at [`HARNESS_MAX_PRINTED_JUMPS`]), and a full trace.
    pub fn run_config(&self) -> RunConfig {
        let path = self.targets.iter().map(|p| Vector3::from(*p)).collect();
        let mut cfg = RunConfig::new("fuzz-random-path", path);
        cfg.params = self.params.clone();
        cfg.camera_noise_mm = self.camera_noise_mm;
        cfg.camera_seed = self.camera_seed;
        cfg.payload = self.payload;
        let declared = cfg.default_limits();
        cfg.limits = Some(Limits {
            max_steps: declared.max_steps.min(HARNESS_MAX_STEPS),
            max_jumps: if self.params.mode.termination_bounds() {
                declared.max_jumps
            } else {
                declared.max_jumps.min(HARNESS_MAX_PRINTED_JUMPS)
            },
        });
        cfg.trace = TraceLevel::Full;
        cfg
    }
}

fn write_f64s(out: &mut String, v: &[f64]) {
    out.push('[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let _ = write!(out, "{}", rust_f64(*x));
    }
    out.push(']');
}

/// A float as a Rust literal that parses back to the same value.
fn rust_f64(x: f64) -> String {
    if x.is_nan() {
        "f64::NAN".into()
    } else if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        format!("{x:?}")
    }
}

/// `ControllerParams { .. }` as Rust code. The destructuring lists every
/// field, so adding a field to `ControllerParams` breaks the build here
/// instead of silently dropping it from reproducers.
fn rust_params(p: &ControllerParams) -> String {
    let ControllerParams {
        mode,
        r_th_mm,
        epsilon_max,
        epsilon_max_unit,
        phi_max_rad,
        weights,
        lambda,
        probe_rad,
        step_far_mm,
        step_mid_mm,
        step_near_mm,
        max_step_mm,
        lookahead_margin_mm,
        plan_horizon,
        min_bend_change_mm,
        lengthen_spare_mm,
        bend_margin_mm,
        max_bends_per_target,
        max_estimations_per_target,
        shell_test,
        stall_periods,
        stall_progress_mm,
        centring_max_rad,
        broyden_min_motion_rad,
        damping,
        damping_threshold,
        q2_reset_fraction,
        bend,
    } = p;
    let BendSettings {
        tolerance_mm,
        max_iterations,
        trust_region_rad,
        min_trust_region_rad,
        shape_change_weight,
    } = bend;
    let mode = match mode {
        ControllerMode::Paper => "ControllerMode::Paper",
        ControllerMode::PaperBounded => "ControllerMode::PaperBounded",
        ControllerMode::Default => "ControllerMode::Default",
        ControllerMode::Oracle => "ControllerMode::Oracle",
    };
    let mut w = String::new();
    write_f64s(&mut w, weights);
    let f = rust_f64;
    format!(
        "ControllerParams {{\n        mode: {mode},\n        r_th_mm: {},\n        epsilon_max: {},\n        epsilon_max_unit: EpsilonUnit::{epsilon_max_unit:?},\n        \
         phi_max_rad: {},\n        weights: {w},\n        lambda: {},\n        probe_rad: {},\n        \
         step_far_mm: {},\n        step_mid_mm: {},\n        step_near_mm: {},\n        max_step_mm: {},\n        lookahead_margin_mm: {},\n        \
         plan_horizon: {plan_horizon},\n        min_bend_change_mm: {},\n        lengthen_spare_mm: {},\n        bend_margin_mm: {},\n        max_bends_per_target: {max_bends_per_target},\n        \
         max_estimations_per_target: {max_estimations_per_target},\n        shell_test: {shell_test},\n        stall_periods: {stall_periods},\n        \
         stall_progress_mm: {},\n        centring_max_rad: {},\n        broyden_min_motion_rad: {},\n        \
         damping: {},\n        damping_threshold: {},\n        q2_reset_fraction: {},\n        bend: BendSettings {{\n            \
         tolerance_mm: {},\n            max_iterations: {max_iterations},\n            trust_region_rad: {},\n            \
         min_trust_region_rad: {},\n            shape_change_weight: {},\n        }},\n    }}",
        f(*r_th_mm),
        f(*epsilon_max),
        f(*phi_max_rad),
        f(*lambda),
        f(*probe_rad),
        f(*step_far_mm),
        f(*step_mid_mm),
        f(*step_near_mm),
        f(*max_step_mm),
        f(*lookahead_margin_mm),
        f(*min_bend_change_mm),
        f(*lengthen_spare_mm),
        f(*bend_margin_mm),
        f(*stall_progress_mm),
        f(*centring_max_rad),
        f(*broyden_min_motion_rad),
        f(*damping),
        f(*damping_threshold),
        f(*q2_reset_fraction),
        f(*tolerance_mm),
        f(*trust_region_rad),
        f(*min_trust_region_rad),
        f(*shape_change_weight),
    )
}

impl fmt::Debug for PathCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut t = String::from("vec![");
        for (i, p) in self.targets.iter().enumerate() {
            if i > 0 {
                t.push_str(", ");
            }
            write_f64s(&mut t, p);
        }
        t.push(']');
        let payload = match self.payload {
            None => "None".to_string(),
            Some(p) => format!(
                "Some(PayloadPlan {{ kg: {}, from_target: {} }})",
                rust_f64(p.kg),
                p.from_target
            ),
        };
        write!(
            f,
            "PathCase {{\n    targets: {t},\n    params: {},\n    camera_noise_mm: {},\n    \
             camera_seed: {},\n    payload: {payload},\n}}",
            rust_params(&self.params),
            rust_f64(self.camera_noise_mm),
            self.camera_seed
        )
    }
}

/// Checks the fuzzing properties on one run of `case`, with the run-time
/// monitor on (at most one edge enabled after priorities, declared variants
/// decreasing), and returns the run's summary:
///
/// - the run is accepted (the input is valid) and ends in q5 or q6, or by
///   the declared proportional budgets: the step and jump budget of
///   [`RunConfig::default_limits`] (its steps capped at
///   [`HARNESS_MAX_STEPS`]) or the `jacobian_estimations` budget
///   (`max_estimations_per_target` x targets). Any other cause (an overlap
///   of guards, a variant that did not decrease, a blocked flow, no edge
///   enabled) is a failure;
/// - every number in the report (summary, bends, trace) and in the final
///   state is finite, and the joints stay within their limits;
/// - the summary agrees with itself and with the trace: targets reached,
///   the infeasible target, edge counts against the recorded jumps, the
///   jumps chain from q1 along edges of Fig. 3, the counters against the
///   edges taken, the error at a reached target below `r_th`;
/// - against the geometry (the oracle eq. 2 describes): a target farther
///   from `r0` than `L_max1 + L_max2` (plus a margin for camera noise) is
///   never reached, and a run that declares a target beyond reach is right.
///
/// The monitor is on in builds with debug assertions (`cargo test`, and
/// `cargo fuzz`, which enables them by default), where
/// [`controller::run`] turns it on; without them the run is repeated with
/// the monitor on explicitly and the two must agree.
pub fn check_random_path(case: &PathCase) -> Result<Summary, String> {
    let cfg = case.run_config();
    let out = controller::run(&cfg).map_err(|e| format!("the run refused a valid input: {e}"))?;
    if !cfg!(debug_assertions) {
        let monitored = run_monitored(&cfg)?;
        if monitored != out.termination {
            return Err(format!(
                "with the monitor on the run ended with {monitored:?}, without it with {:?}",
                out.termination
            ));
        }
    }
    check_outcome(&cfg, &out)?;
    Ok(out.report.summary)
}

/// The run of `cfg` through an executor with the monitor switched on
/// explicitly (what [`controller::run`] does in debug builds).
fn run_monitored(cfg: &RunConfig) -> Result<Termination<KfMode>, String> {
    let spec = hybrid_robot::controller::kinematic_free_spec().map_err(|e| e.to_string())?;
    let aut = controller::build_automaton(&spec, &cfg.params, cfg.path.len())
        .map_err(|e| e.to_string())?;
    let arm = DeformableArm::new(cfg.arm.clone()).map_err(|e| e.to_string())?;
    let camera = if cfg.camera_noise_mm != 0.0 {
        Camera::noisy(cfg.camera_noise_mm, cfg.camera_seed).map_err(|e| e.to_string())?
    } else {
        Camera::exact()
    };
    let state = KfState::new(
        Plant { arm, camera },
        Arc::new(cfg.params.clone()),
        Arc::new(cfg.path.clone()),
        cfg.payload,
    );
    let run = Executor::new(&aut)
        .monitor(true)
        .limits(cfg.limits.unwrap_or_else(|| cfg.default_limits()))
        .trace(TraceLevel::Off)
        .run(KfMode::Q1, state, |_| ());
    Ok(run.termination)
}

/// The edges of Fig. 3, as labels.
const FIG3_EDGES: [&str; 10] = [
    "q1->q6", "q1->q3", "q1->q2", "q2->q6", "q2->q3", "q2->q4", "q2->q1", "q3->q1", "q4->q2",
    "q4->q5",
];

fn finite_record(what: &str, r: &PeriodRecord) -> Result<(), String> {
    let all = r
        .joints
        .iter()
        .chain(&r.end_effector)
        .chain(&r.target_position)
        .chain(std::iter::once(&r.error_mm));
    if all.into_iter().any(|v| !v.is_finite()) {
        return Err(format!("{what} has a non-finite number: {r:?}"));
    }
    Ok(())
}

/// The checks of [`check_random_path`] on a finished run of `cfg` (also
/// used for the scenario runs of [`check_scenario_text`]).
pub(super) fn check_outcome(cfg: &RunConfig, out: &Outcome) -> Result<(), String> {
    let s = &out.report.summary;
    let m = cfg.path.len();
    let fail = |msg: String| Err(format!("{msg} (termination: {:?})", out.termination));
    // How it ended.
    match &out.termination {
        Termination::Terminal(KfMode::Q5 | KfMode::Q6) => {}
        // Every budget given to a checked run is the declared proportional
        // one (capped at HARNESS_MAX_STEPS for a path, the file's for a
        // scenario): ending by it is allowed.
        Termination::StepBudget | Termination::JumpBudget => {}
        // The model's own dwell budget of q2 is a declared termination cause.
        Termination::DwellBudget {
            mode: KfMode::Q2, ..
        } => {}
        other => {
            return fail(format!(
                "the run ended with {other:?}, which is not allowed"
            ));
        }
    }
    if s.final_mode != out.final_mode {
        return fail(format!(
            "summary says final mode {}, the run {}",
            s.final_mode, out.final_mode
        ));
    }
    // Finite numbers everywhere.
    let mut numbers: Vec<(&str, f64)> = vec![
        ("max_error_at_reach_mm", s.max_error_at_reach_mm),
        ("wall_time_ms", s.wall_time_ms),
    ];
    for b in &s.bends {
        numbers.push(("bend.l1_before_mm", b.l1_before_mm));
        numbers.push(("bend.l1_after_mm", b.l1_after_mm));
        numbers.extend(
            b.end_effector_before
                .iter()
                .map(|v| ("bend.end_effector_before", *v)),
        );
        numbers.extend(
            b.end_effector_after
                .iter()
                .map(|v| ("bend.end_effector_after", *v)),
        );
    }
    let st = &out.state;
    numbers.extend(st.joints().iter().map(|v| ("state.joints", *v)));
    numbers.extend(st.jacobian().iter().map(|v| ("state.jacobian", *v)));
    let seen = st.seen();
    for p in [seen.r0, seen.r3, seen.r4, seen.end_effector] {
        numbers.extend(p.iter().map(|v| ("state.seen", *v)));
    }
    if let Some((name, v)) = numbers.iter().find(|(_, v)| !v.is_finite()) {
        return fail(format!("{name} is not finite: {v}"));
    }
    for (i, r) in out.report.trace.steps.iter().enumerate() {
        finite_record(&format!("trace step {i}"), r)?;
    }
    for (i, j) in out.report.trace.jumps.iter().enumerate() {
        finite_record(&format!("jump {} (before)", i + 1), &j.before)?;
        finite_record(&format!("jump {} (after)", i + 1), &j.after)?;
    }
    // Joints within their limits (the arm clamps every command).
    let (lo, hi) = (cfg.arm.theta_min, cfg.arm.theta_max);
    for r in &out.report.trace.steps {
        for k in 0..4 {
            if r.joints[k] < lo[k] || r.joints[k] > hi[k] {
                return fail(format!(
                    "joint {} = {} outside [{}, {}] at period {}",
                    k + 1,
                    r.joints[k],
                    lo[k],
                    hi[k],
                    r.period
                ));
            }
        }
    }
    // The summary against itself.
    if s.targets_total != m || s.targets_reached > m {
        return fail(format!(
            "{} of {} targets reached, path has {m}",
            s.targets_reached, s.targets_total
        ));
    }
    match out.final_mode {
        KfMode::Q5 if s.targets_reached != m || s.infeasible_target.is_some() => {
            return fail(format!(
                "q5 with {} of {m} targets reached",
                s.targets_reached
            ));
        }
        KfMode::Q6
            if s.infeasible_target != Some(s.targets_reached + 1)
                || s.infeasible_reason.is_none() =>
        {
            return fail(format!(
                "q6 names target {:?} after {} reached",
                s.infeasible_target, s.targets_reached
            ));
        }
        KfMode::Q6 => {}
        _ if s.infeasible_target.is_some() => {
            return fail("an infeasible target outside q6".to_string());
        }
        _ => {}
    }
    if s.targets_reached > 0 && s.max_error_at_reach_mm >= cfg.params.r_th_mm {
        return fail(format!(
            "a target counted as reached at {} mm, r_th is {}",
            s.max_error_at_reach_mm, cfg.params.r_th_mm
        ));
    }
    // Edges against the trace.
    let jumps = &out.report.trace.jumps;
    let count = |label: &str| s.edges.get(label).copied().unwrap_or(0);
    if let Some(bad) = s.edges.keys().find(|l| !FIG3_EDGES.contains(&l.as_str())) {
        return fail(format!("edge `{bad}` is not an edge of Fig. 3"));
    }
    let total: u64 = s.edges.values().sum();
    if total != jumps.len() as u64 {
        return fail(format!(
            "{total} edges counted, {} jumps recorded",
            jumps.len()
        ));
    }
    let mut mode = KfMode::Q1;
    for (i, j) in jumps.iter().enumerate() {
        if j.from != mode || j.edge != format!("{}->{}", j.from, j.to) {
            return fail(format!(
                "jump {} ({}) does not follow from {mode}",
                i + 1,
                j.edge
            ));
        }
        mode = j.to;
    }
    if mode != s.final_mode {
        return fail(format!(
            "the jumps end in {mode}, the run in {}",
            s.final_mode
        ));
    }
    let reached = s.targets_reached as u64;
    let in_mode = |q: KfMode| u64::from(out.final_mode == q);
    // q2->q4 enters q4, whose flow pops the target, then q4 leaves.
    if !(count("q2->q4") - in_mode(KfMode::Q4)..=count("q2->q4")).contains(&reached)
        || count("q4->q2") + count("q4->q5") + in_mode(KfMode::Q4) < reached
        || count("q4->q2") + count("q4->q5") > reached
    {
        return fail(format!("{reached} targets reached, edges {:?}", s.edges));
    }
    // Every entry of q1 estimates J-hat (one probe move per joint, none for
    // the oracle); every entry of q3 bends once; no run is below its proved
    // lower bounds.
    let q1_entries = 1 + count("q2->q1") + count("q3->q1");
    let probes_per_estimation = if cfg.params.mode == ControllerMode::Oracle {
        0
    } else {
        4
    };
    if !(q1_entries - in_mode(KfMode::Q1)..=q1_entries).contains(&s.jacobian_estimations)
        || s.probe_moves != probes_per_estimation * s.jacobian_estimations
        || s.probe_moves < s.lower_bound_probe_moves
        || s.control_periods < s.lower_bound_control_periods
    {
        return fail(format!(
            "{} estimations and {} probe moves after {q1_entries} entries of q1",
            s.jacobian_estimations, s.probe_moves
        ));
    }
    let q3_entries = count("q1->q3") + count("q2->q3");
    if !(q3_entries - in_mode(KfMode::Q3)..=q3_entries).contains(&(s.bends.len() as u64)) {
        return fail(format!(
            "{} bends after {q3_entries} entries of q3",
            s.bends.len()
        ));
    }
    let budget = cfg.limits.unwrap_or_else(|| cfg.default_limits());
    // The re-estimation and bend counters bound every controller but the
    // paper as printed, whose automaton has neither (its loops end by the
    // executor's budgets, checked for every controller).
    let bounded = cfg.params.mode.termination_bounds();
    if bounded
        && count("q2->q1") > u64::from(cfg.params.max_estimations_per_target) * m.max(1) as u64
        || s.control_periods > budget.max_steps
        || total > budget.max_jumps
    {
        return fail(format!(
            "budgets exceeded: {} periods, {total} jumps, {} re-estimations",
            s.control_periods,
            count("q2->q1")
        ));
    }
    // Bends are bounded per target where the automaton has the declared
    // variable `bends_left`.
    let mut per_target: BTreeMap<usize, u32> = BTreeMap::new();
    for b in &s.bends {
        *per_target.entry(b.target).or_default() += 1;
    }
    if let Some((t, n)) = per_target
        .iter()
        .find(|(t, n)| (bounded && **n > cfg.params.max_bends_per_target) || **t == 0 || **t > m)
    {
        return fail(format!("{n} bends for target {t}"));
    }
    // The geometry: eq. 2 against the true base and reach.
    let arm = DeformableArm::new(cfg.arm.clone()).map_err(|e| e.to_string())?;
    let r0 = arm.points().r0;
    let reach = arm.l_max1() + arm.l_max2();
    // The camera sees r0 with noise: leave 8 sigma per coordinate.
    let margin = 8.0 * cfg.camera_noise_mm.max(0.0) * 3f64.sqrt() + 1e-6 * reach;
    let first_far = cfg
        .path
        .iter()
        .position(|t| (t - r0).norm() > reach + margin);
    if let Some(k) = first_far
        && s.targets_reached > k
    {
        return fail(format!(
            "target {} is {:.1} mm from r0, beyond L_max1 + L_max2 = {reach:.1} mm, yet was reached",
            k + 1,
            (cfg.path[k] - r0).norm()
        ));
    }
    if let (Some(t), Some(reason)) = (s.infeasible_target, &s.infeasible_reason)
        && reason.contains("beyond L_max1 + L_max2")
    {
        let d = t
            .checked_sub(1)
            .and_then(|i| cfg.path.get(i))
            .map(|p| (p - r0).norm());
        if d.is_none_or(|d| d <= reach - margin) {
            return fail(format!(
                "target {t} declared beyond reach at {d:?} mm (reach {reach} mm)"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybrid_robot::arm::ArmConfig;
    use hybrid_robot::automaton::{EdgeId, VariantId};
    use hybrid_robot::controller::BendRecord;

    fn short_case() -> PathCase {
        let arm = DeformableArm::new(ArmConfig::default()).unwrap();
        let e = arm.points().end_effector;
        PathCase {
            targets: vec![[e.x + 10.0, e.y, e.z], [e.x + 10.0, e.y + 10.0, e.z]],
            params: ControllerParams::default(),
            camera_noise_mm: 0.0,
            camera_seed: 0,
            payload: None,
        }
    }

    fn run(case: &PathCase) -> (RunConfig, Outcome) {
        let cfg = case.run_config();
        let out = controller::run(&cfg).unwrap();
        (cfg, out)
    }

    #[test]
    fn a_clean_run_passes_and_each_corruption_is_caught() {
        let (cfg, out) = run(&short_case());
        check_outcome(&cfg, &out).unwrap();
        assert_eq!(out.final_mode, KfMode::Q5);
        type Corruption = fn(&mut Outcome);
        let corruptions: [(&str, Corruption); 9] = [
            ("targets reached", |o| o.report.summary.targets_reached += 1),
            ("a NaN in the trace", |o| {
                o.report.trace.steps[1].error_mm = f64::NAN
            }),
            ("an infinite bend record", |o| {
                o.report.summary.bends.push(BendRecord {
                    target: 1,
                    cause: hybrid_robot::controller::BendCause::Q1,
                    l1_before_mm: f64::INFINITY,
                    l1_after_mm: 0.0,
                    period: 0,
                    end_effector_before: [0.0; 3],
                    end_effector_after: [0.0; 3],
                    outcome: String::new(),
                    made: true,
                })
            }),
            ("an overlap", |o| {
                o.termination = Termination::Overlap {
                    mode: KfMode::Q2,
                    edges: vec![EdgeId::new(0), EdgeId::new(1)],
                }
            }),
            ("a variant", |o| {
                o.termination = Termination::VariantViolated {
                    variant: VariantId::new(0),
                    edge: EdgeId::new(0),
                    previous: Some(1.0),
                    value: 1.0,
                }
            }),
            ("an edge count", |o| {
                *o.report.summary.edges.get_mut("q2->q4").unwrap() += 1
            }),
            ("a joint past its limit", |o| {
                o.report.trace.steps[0].joints[2] = 3.0
            }),
            ("the final mode", |o| {
                o.report.summary.final_mode = KfMode::Q6
            }),
            ("a broken jump chain", |o| {
                o.report.trace.jumps[0].from = KfMode::Q2
            }),
        ];
        for (what, corrupt) in corruptions {
            let mut bad = out.clone();
            corrupt(&mut bad);
            assert!(check_outcome(&cfg, &bad).is_err(), "{what} went unnoticed");
        }
    }

    #[test]
    fn the_explicitly_monitored_run_agrees() {
        // What release builds of `check_random_path` compare against.
        let mut case = short_case();
        case.targets.push([2000.0, 200.0, 400.0]);
        let cfg = case.run_config();
        let out = controller::run(&cfg).unwrap();
        assert_eq!(run_monitored(&cfg).unwrap(), out.termination);
        assert_eq!(out.termination, Termination::Terminal(KfMode::Q6));
    }

    #[test]
    fn a_target_beyond_reach_ends_in_q6_and_may_not_be_reached() {
        let mut case = short_case();
        case.targets.push([2000.0, 200.0, 400.0]);
        let (cfg, out) = run(&case);
        check_outcome(&cfg, &out).unwrap();
        assert_eq!(out.report.summary.infeasible_target, Some(3));
        let mut bad = out.clone();
        bad.report.summary.targets_reached = 3;
        bad.report.summary.infeasible_target = Some(4);
        assert!(check_outcome(&cfg, &bad).is_err());
        // And the random-path check agrees, with a reproducer that names the case.
        assert!(check_random_path(&case).is_ok());
        let text = format!("{case:?}");
        assert!(
            text.starts_with("PathCase {") && text.contains("[2000.0, 200.0, 400.0]"),
            "{text}"
        );
    }
}
