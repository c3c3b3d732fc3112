//! The kinematic-free controller of section III as an instance of the
//! generic [`HybridAutomaton`]: six modes, ten edges (Fig. 3), its guards
//! and resets read from `spec/kinematic-free.toml`, its atoms, flows and
//! resets bound to the Rust functions of [`KfState`] by name.
//!
//! The controller sees the arm only through the camera (r0, r3, r4 and the
//! end effector, Assumptions 3-4) and the joint encoders, and acts on it
//! through joint commands; the one exception is the bending operation, which
//! needs the model of the link it bends (its spheres and their angle limits,
//! eq. 23), as in the paper.

pub mod law;
pub mod oracle;
pub mod params;
pub mod plan;
pub mod report;
pub mod sampling;
pub mod spec;
pub mod state;

pub use params::{ControllerMode, ControllerParams, EpsilonUnit};
pub use report::{
    BendCause, BendRecord, JumpRecord, PeriodRecord, RunReport, Summary, TraceRecord,
};
pub use spec::{MAX_DSM_PERIODS_PER_VISIT, ModelSpec, kinematic_free as kinematic_free_spec};
pub use state::{Counters, KfState, PayloadPlan, Plant};

use crate::arm::{ArmConfig, Camera, DeformableArm};
use crate::automaton::{Executor, HybridAutomaton, Limits, Termination, TraceLevel};
use hybrid_automaton::model_file::ModelFileError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The six modes of Fig. 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KfMode {
    /// JEM: Jacobian estimation mode.
    Q1,
    /// DSM: differential system mode.
    Q2,
    /// BOM: bending operation mode.
    Q3,
    /// A target is reached.
    Q4,
    /// The task is accomplished.
    Q5,
    /// The path is infeasible.
    Q6,
}

impl KfMode {
    /// All modes in order.
    pub const ALL: [KfMode; 6] = [
        KfMode::Q1,
        KfMode::Q2,
        KfMode::Q3,
        KfMode::Q4,
        KfMode::Q5,
        KfMode::Q6,
    ];

    /// The mode of a spec id (`q1` … `q6`).
    pub fn from_id(id: &str) -> Option<KfMode> {
        KfMode::ALL.into_iter().find(|q| q.id() == id)
    }

    /// `q1` … `q6`.
    pub fn id(self) -> &'static str {
        match self {
            KfMode::Q1 => "q1",
            KfMode::Q2 => "q2",
            KfMode::Q3 => "q3",
            KfMode::Q4 => "q4",
            KfMode::Q5 => "q5",
            KfMode::Q6 => "q6",
        }
    }
}

impl std::fmt::Display for KfMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

/// Errors in building or running the controller.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// The model file is wrong, or it and the Rust bindings disagree.
    #[error(transparent)]
    Model(#[from] ModelFileError),
    /// A parameter is out of its range.
    #[error("controller.{field}: {message}")]
    Param {
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The arm or camera configuration is wrong.
    #[error(transparent)]
    Arm(#[from] crate::arm::ArmError),
    /// The path is empty or has a non-finite point.
    #[error("path: {0}")]
    Path(String),
}

/// The kinematic-free automaton: the modes of Fig. 3 over the
/// controller's state.
pub type KfAutomaton = HybridAutomaton<KfMode, KfState>;

/// Builds the kinematic-free automaton of `params.mode` from a
/// specification, for paths of `targets` targets (the size of the
/// re-estimation budget): the spec as written for every controller with the
/// termination bounds ([`ControllerMode::termination_bounds`]), and the
/// paper's automaton as printed ([`ModelSpec::as_printed`]: no counter, no
/// atom or reset the spec marks as ours) for [`ControllerMode::Paper`].
pub fn build_automaton(
    spec: &ModelSpec,
    params: &ControllerParams,
    targets: usize,
) -> Result<KfAutomaton, ControllerError> {
    if params.mode.termination_bounds() {
        Ok(spec.build(&spec::registry(params, targets), KfMode::from_id)?)
    } else {
        let (printed, removed) = spec.as_printed();
        build_automaton_without(&printed, &removed, params, targets)
    }
}

/// [`build_automaton`] for a spec from which `removed` was taken
/// (`ModelSpec::as_printed`): the registry without those bindings.
pub fn build_automaton_without(
    spec: &ModelSpec,
    removed: &hybrid_automaton::model_file::bound::Removed,
    params: &ControllerParams,
    targets: usize,
) -> Result<KfAutomaton, ControllerError> {
    let registry = removed
        .bindings()
        .into_iter()
        .fold(spec::registry(params, targets), |r, (kind, name)| {
            r.without(kind, name)
        });
    Ok(spec.build(&registry, KfMode::from_id)?)
}

/// Everything one run needs.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Name of the run (the scenario's).
    pub name: String,
    /// The arm.
    pub arm: ArmConfig,
    /// The controller.
    pub params: ControllerParams,
    /// The path, world mm.
    pub path: Vec<Vector3<f64>>,
    /// Camera noise sigma, mm (0 = exact).
    pub camera_noise_mm: f64,
    /// Seed of the camera noise.
    pub camera_seed: u64,
    /// An optional payload.
    pub payload: Option<PayloadPlan>,
    /// The executor's limits on steps and jumps; `None` picks limits
    /// proportional to the path ([`RunConfig::default_limits`]).
    pub limits: Option<Limits>,
    /// How much of the execution to record.
    pub trace: TraceLevel,
    /// Run the executor's monitor (at most one edge enabled at the highest
    /// priority, variants decreasing, the declared updates matching the
    /// state's counters at every jump); `None` keeps the executor's default
    /// (on in debug builds, off in release).
    pub monitor: Option<bool>,
}

impl RunConfig {
    /// A run of `path` with the default arm and controller.
    pub fn new(name: &str, path: Vec<Vector3<f64>>) -> RunConfig {
        RunConfig {
            name: name.to_string(),
            arm: ArmConfig::default(),
            params: ControllerParams::default(),
            path,
            camera_noise_mm: 0.0,
            camera_seed: 0,
            payload: None,
            limits: None,
            trace: TraceLevel::Full,
            monitor: None,
        }
    }

    /// The limits used when none are given: generous, but proportional to the
    /// path (each leg, up to [`MAX_TRACKABLE_LEG_MM`], may cost its length in
    /// 0.5 mm steps four times over, plus 200 steps per target for bends and
    /// re-estimations).
    pub fn default_limits(&self) -> Limits {
        let mut length = 0.0;
        let mut prev: Option<Vector3<f64>> = None;
        for p in &self.path {
            if let Some(q) = prev {
                // No leg the arm can track is longer than its reach diameter.
                length += (p - q).norm().min(MAX_TRACKABLE_LEG_MM);
            }
            prev = Some(*p);
        }
        let m = self.path.len() as u64;
        // Saturating: a validated path is at most a few km long, but the
        // limit must not wrap whatever it is given.
        let per_length = ((length / 0.5).min(1e12) as u64).saturating_mul(4);
        let steps = 5_000u64
            .saturating_add(m.saturating_mul(200))
            .saturating_add(per_length);
        Limits {
            max_steps: steps,
            max_jumps: 2_000u64.saturating_add(m.saturating_mul(200)),
        }
    }
}

/// The outcome of a run in the automaton's terms, plus the report.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The final mode.
    pub final_mode: KfMode,
    /// Why the run stopped.
    pub termination: Termination<KfMode>,
    /// The report (summary, path, trace).
    pub report: RunReport,
    /// The final state.
    pub state: KfState,
    /// The name of the budget that stopped the run
    /// ([`Termination::BudgetExceeded`]), from the automaton it ran on.
    pub budget: Option<String>,
}

/// Runs a path with a prebuilt automaton (campaigns reuse one per path length).
pub fn run_with(aut: &KfAutomaton, cfg: &RunConfig) -> Result<Outcome, ControllerError> {
    validate_path(&cfg.path)?;
    cfg.params.validate()?;
    let started = std::time::Instant::now();
    let arm = DeformableArm::new(cfg.arm.clone())?;
    let camera = if cfg.camera_noise_mm != 0.0 {
        Camera::noisy(cfg.camera_noise_mm, cfg.camera_seed)?
    } else {
        Camera::exact()
    };
    let params = Arc::new(cfg.params.clone());
    let path = Arc::new(cfg.path.clone());
    let state = KfState::new(Plant { arm, camera }, params, path, cfg.payload);
    let limits = cfg.limits.unwrap_or_else(|| cfg.default_limits());
    let mut exec = Executor::new(aut).limits(limits).trace(cfg.trace);
    if let Some(on) = cfg.monitor {
        exec = exec.monitor(on);
    }
    let run = exec.run(KfMode::Q1, state, snapshot);
    let wall_time_ms = started.elapsed().as_secs_f64() * 1e3;
    let st = &run.state;
    let c = st.counters();
    let infeasible = (run.final_mode == KfMode::Q6).then(|| st.current_target() + 1);
    let infeasible_reason = infeasible.map(|_| infeasible_reason(st));
    let edges: BTreeMap<String, u64> = run
        .edge_counts
        .iter()
        .map(|c| (c.label.clone(), c.count))
        .collect();
    let summary = Summary {
        scenario: cfg.name.clone(),
        controller_mode: cfg.params.mode,
        final_mode: run.final_mode,
        termination: describe_termination(&run.termination),
        targets_total: cfg.path.len(),
        targets_reached: c.targets_reached,
        infeasible_target: infeasible,
        infeasible_reason,
        control_periods: c.control_periods,
        probe_moves: c.probe_moves,
        jacobian_estimations: c.jacobian_estimations,
        bends: c.bends.clone(),
        sags: c.sags,
        lower_bound_control_periods: c.lower_bound_control_periods,
        lower_bound_probe_moves: c.lower_bound_probe_moves(
            cfg.params.mode,
            matches!(run.final_mode, KfMode::Q1 | KfMode::Q3)
                && !matches!(run.termination, Termination::Terminal(_)),
        ),
        max_period_motion_mm: c.max_period_motion_mm,
        outside_motion_mm: c.outside_motion_mm,
        edges,
        max_error_at_reach_mm: c.max_error_at_reach_mm,
        wall_time_ms,
    };
    let trace = TraceRecord {
        steps: run
            .trace
            .samples
            .iter()
            .map(|s| s.state.with_mode(s.mode, s.t, s.j))
            .collect(),
        jumps: run
            .trace
            .jumps
            .iter()
            .enumerate()
            .map(|(i, jmp)| JumpRecord {
                period: jmp.t as u64,
                jump: i as u64 + 1,
                edge: jmp.label.clone(),
                from: jmp.from,
                to: jmp.to,
                before: jmp.before.with_mode(jmp.from, jmp.t, jmp.j),
                after: jmp.after.with_mode(jmp.to, jmp.t, jmp.j),
            })
            .collect(),
    };
    let report = RunReport {
        summary,
        path: cfg.path.iter().map(|p| [p.x, p.y, p.z]).collect(),
        trace,
    };
    let budget = match run.termination {
        Termination::BudgetExceeded { budget } => aut.budget_name(budget).map(str::to_string),
        _ => None,
    };
    Ok(Outcome {
        final_mode: run.final_mode,
        termination: run.termination,
        report,
        state: run.state,
        budget,
    })
}

/// Builds the automaton from the shipped spec and runs one path.
pub fn run(cfg: &RunConfig) -> Result<Outcome, ControllerError> {
    let spec = spec::kinematic_free()?;
    let aut = build_automaton(&spec, &cfg.params, cfg.path.len())?;
    run_with(&aut, cfg)
}

/// The longest leg between targets that the step limit pays for, mm: twice
/// the default arm's reach (2 x 800 mm), rounded up. A longer leg cannot be
/// tracked, so paying for it would only let a stuck run go on for longer.
pub const MAX_TRACKABLE_LEG_MM: f64 = 2_000.0;

/// The largest coordinate a target may have, mm: a kilometre is far beyond
/// any arm, and it keeps every distance the controller computes finite.
pub const MAX_COORDINATE_MM: f64 = 1e6;

fn validate_path(path: &[Vector3<f64>]) -> Result<(), ControllerError> {
    if path.is_empty() {
        return Err(ControllerError::Path("the path has no target".into()));
    }
    if let Some(i) = path.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(ControllerError::Path(format!(
            "target {} is not finite",
            i + 1
        )));
    }
    if let Some(i) = path
        .iter()
        .position(|p| p.iter().any(|v| v.abs() > MAX_COORDINATE_MM))
    {
        return Err(ControllerError::Path(format!(
            "target {} has a coordinate beyond {MAX_COORDINATE_MM:e} mm",
            i + 1
        )));
    }
    Ok(())
}

fn infeasible_reason(st: &KfState) -> String {
    let k = st.current_target() + 1;
    match st.target() {
        Some(t) if st.far() => format!(
            "target {k} at {:.1} mm from r0 is beyond L_max1 + L_max2 = {:.1} mm (eq. 2)",
            (t - st.seen().r0).norm(),
            st.l_max_sum
        ),
        Some(_) if st.bend_failed => {
            format!("target {k} looks unreachable and the bending optimiser found no shape for it")
        }
        Some(_) => format!(
            "target {k} looks unreachable after {} bending operations (max_bends_per_target; default and oracle semantics)",
            st.bends_this_target()
        ),
        None => "the path ended".to_string(),
    }
}

/// A short human description of a termination cause.
pub fn describe_termination(t: &Termination<KfMode>) -> String {
    match t {
        Termination::Terminal(q) => format!("terminal mode {q} reached"),
        other => format!("{other:?}"),
    }
}

/// What the executor records of the state at each step.
#[derive(Debug, Clone, Serialize)]
pub struct Snapshot {
    target: usize,
    joints: [f64; 4],
    end_effector: [f64; 3],
    target_position: [f64; 3],
    error_mm: f64,
    period: u64,
}

impl Snapshot {
    fn with_mode(&self, mode: KfMode, _t: f64, j: u64) -> PeriodRecord {
        PeriodRecord {
            period: self.period,
            jump: j,
            mode,
            target: self.target,
            joints: self.joints,
            end_effector: self.end_effector,
            target_position: self.target_position,
            error_mm: self.error_mm,
        }
    }
}

fn snapshot(x: &KfState) -> Snapshot {
    let target = x.target();
    Snapshot {
        target: if target.is_some() {
            x.current_target() + 1
        } else {
            0
        },
        joints: x.joints().into(),
        end_effector: x.seen().end_effector.into(),
        target_position: target
            .or_else(|| x.path().last().copied())
            .map_or([0.0; 3], Into::into),
        error_mm: x.error_mm(),
        period: x.counters().control_periods,
    }
}
