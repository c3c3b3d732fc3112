//! Simulation of an imported model from its initial set: one run from each
//! vertex of each initial region and from `samples` random points of it,
//! until the time horizon or `iter-max` jumps, each with its mode sequence
//! and jump times.
//!
//! The initial regions must be boxes (every constraint bounds one
//! variable, as the `.cfg`s of SpaceEx's examples write them); their
//! vertices are the corners over the variables whose bounds differ (at most
//! [`MAX_VERTICES`], the first ones in binary order). Random points are
//! uniform in the box, from a seeded generator (SplitMix64), so a run is
//! reproducible. A point outside its location's invariant is not a start:
//! SpaceEx's initial states are the initial set within the invariant.

use super::Model;
use crate::automaton::{EdgeId, ModeId};
use crate::automaton::{Executor, Limits, Termination, TraceLevel};

/// At most this many vertices per initial region.
pub const MAX_VERTICES: usize = 64;

/// The most memory the runs' samples may take, in bytes (4 GiB): a sample
/// count whose traces would not fit is refused before any run starts.
pub const MAX_TRACE_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

/// The memory one sample takes: the time, the mode, the state's vector
/// (its header and `n` doubles) and the allocator's overhead.
fn sample_bytes(n: usize) -> f64 {
    (8 + 8 + 24 + 16 + 8 * n) as f64
}

/// One simulated run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Run {
    /// `vertex` or `random`.
    pub start_kind: &'static str,
    /// The initial state.
    pub start: Vec<f64>,
    /// The modes visited, in order (the initial one first); their names
    /// are [`System::mode_name`](super::System::mode_name)'s.
    pub modes: Vec<ModeId>,
    /// The time of each jump, with the edge taken (its name:
    /// [`System::edge_name`](super::System::edge_name)).
    pub jumps: Vec<(f64, EdgeId)>,
    /// Samples `(t, mode, state)` after every flow step.
    pub samples: Vec<(f64, ModeId, Vec<f64>)>,
    /// Why the run ended, as printed (its modes by name).
    #[serde(rename = "end")]
    pub end_text: String,
    /// Why the run ended.
    #[serde(skip)]
    pub end: RunEnd,
}

impl Run {
    /// The modes visited, by their names in `sys` (the system it ran).
    pub fn mode_names<'a>(&self, sys: &'a super::System) -> Vec<&'a str> {
        self.modes
            .iter()
            .map(|&q| sys.mode_name(q).unwrap_or_default())
            .collect()
    }

    /// The edges taken, by their names in `sys`.
    pub fn edge_names<'a>(&self, sys: &'a super::System) -> Vec<&'a str> {
        self.jumps
            .iter()
            .map(|&(_, e)| sys.edge_name(e).unwrap_or_default())
            .collect()
    }
}

/// Why a simulated run ended.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RunEnd {
    /// It reached the time horizon (printed `horizon`).
    Horizon,
    /// It took the jump bound's number of jumps, `iter-max` (printed so).
    JumpBound,
    /// A mode's dwell budget ended it at time `t` (printed
    /// `step budget at t = ...`).
    StepBudget {
        /// The time it stopped.
        t: f64,
    },
    /// The executor stopped it for a cause of the model's (a terminal
    /// mode, no edge enabled, a blocked flow, ...), printed as the
    /// executor says it.
    Stopped(Termination<ModeId>),
}

impl RunEnd {
    /// How the ending is printed, modes, edges and the rest by their names
    /// in `aut` ([`Termination::text`]).
    pub fn text(&self, aut: &super::SystemAutomaton) -> String {
        match self {
            RunEnd::Horizon => "horizon".to_string(),
            RunEnd::JumpBound => "iter-max".to_string(),
            RunEnd::StepBudget { t } => format!("step budget at t = {t:.6}"),
            RunEnd::Stopped(why) => why.text(aut),
        }
    }
}

/// The settings of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Random points per initial region (besides its vertices).
    pub samples: usize,
    /// Seed of the random points.
    pub seed: u64,
}

/// A number in `[0, 1)` from the SplitMix64 state `k` (after its step).
pub(crate) fn unit_draw(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The RK4 step of a simulation: the `.cfg`'s sampling time, else a
/// thousandth of the horizon.
pub fn step_of(model: &Model) -> f64 {
    model
        .problem
        .sampling_time
        .unwrap_or_else(|| horizon_of(model) / 1000.0)
}

/// The horizon: the `.cfg`'s, else 10.
pub fn horizon_of(model: &Model) -> f64 {
    model.problem.time_horizon.unwrap_or(10.0)
}

/// Why [`simulate`] could not start its runs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimulateError {
    /// The system does not build into an automaton.
    #[error("the model does not build: {0}")]
    Build(#[from] crate::automaton::BuildError),
    /// The runs' traces would not fit in [`MAX_TRACE_BYTES`].
    #[error(
        "{samples} random samples would take about {gib:.0} GiB of traces ({per_run} samples of \
         {variables} variables per run, horizon {horizon} at step {step}); at most {fit} fit in \
         {limit_gib} GiB"
    )]
    TooManySamples {
        /// The random samples asked for per region.
        samples: usize,
        /// What the traces would take, GiB.
        gib: f64,
        /// Samples of the state per run.
        per_run: u64,
        /// Variables of the state.
        variables: usize,
        /// The horizon.
        horizon: f64,
        /// The RK4 step.
        step: f64,
        /// The most random samples per region that fit.
        fit: usize,
        /// [`MAX_TRACE_BYTES`] in GiB.
        limit_gib: f64,
    },
    /// An initial region's constraints are not bounds on single variables.
    #[error("initial region {region} is not a box: a constraint bounds {variables} variables")]
    NotABox {
        /// The region, 1-based.
        region: usize,
        /// How many variables the constraint bounds.
        variables: usize,
    },
    /// The initial set leaves a variable unbounded.
    #[error("the initial set does not bound `{variable}` (give it bounds in `initially`)")]
    Unbounded {
        /// The variable.
        variable: String,
    },
    /// An initial region is empty.
    #[error("initial region {region} is empty")]
    EmptyRegion {
        /// The region, 1-based.
        region: usize,
    },
    /// A mode's invariant does not compile.
    #[error("the invariant of `{mode}`: {reason}")]
    Invariant {
        /// The mode's name.
        mode: String,
        /// Why.
        reason: String,
    },
    /// No start lies in its location's invariant.
    #[error("no vertex or drawn point of the initial set lies in its location's invariant")]
    NoStart,
}

/// Runs the model from the vertices and `settings.samples` random points
/// of each initial region.
///
/// # Examples
///
/// ```
/// use hybrid_automaton::model_file;
/// use hybrid_automaton::system::simulate::{RunEnd, SimSettings, simulate};
///
/// let text = "[model]\nname = \"clock\"\nvariables = [\"t\"]\nhorizon = 1.0\nending = \"horizon\"\n\n\
///             [[mode]]\nname = \"tick\"\nflow = [\"t' = 1\"]\n\n\
///             [[initial]]\nmodes = [\"tick\"]\nset = \"t == 0\"\n";
/// let model = model_file::parse("clock.toml", text, &[]).unwrap();
/// let runs = simulate(&model, SimSettings { samples: 0, seed: 0 }).unwrap();
/// assert_eq!(runs.len(), 1);
/// assert_eq!(runs[0].end, RunEnd::Horizon);
/// assert_eq!(runs[0].mode_names(&model.system), ["tick"]);
/// ```
///
/// # Errors
///
/// A [`SimulateError`] before any run: the system does not build, the
/// traces would not fit in memory, or the initial set is not a bounded,
/// non-empty box within its locations' invariants.
pub fn simulate(model: &Model, settings: SimSettings) -> Result<Vec<Run>, SimulateError> {
    let sys = &model.system;
    let n = sys.variables.len();
    let step = step_of(model);
    let horizon = horizon_of(model);
    let max_jumps = model.problem.iter_max.unwrap_or(1000);
    let (h, ids) = sys.automaton(step, step * 1e-7)?;
    let names = crate::expr::Names::new(&sys.variables);
    // What the traces will take, from the number of runs (at most every
    // vertex and sample in every initial mode) and the samples of each.
    let starts: f64 = model
        .problem
        .initial
        .iter()
        .map(|r| (MAX_VERTICES + settings.samples) as f64 * r.modes.len() as f64)
        .sum();
    let samples_per_run = (horizon / step).ceil() + 2.0 * max_jumps as f64 + 3.0;
    let per_run = samples_per_run * sample_bytes(n);
    if starts * per_run > MAX_TRACE_BYTES {
        let fit = (MAX_TRACE_BYTES / per_run / model.problem.initial.len().max(1) as f64).floor()
            as usize;
        return Err(SimulateError::TooManySamples {
            samples: settings.samples,
            gib: starts * per_run / 1024f64.powi(3),
            per_run: samples_per_run as u64,
            variables: n,
            horizon,
            step,
            fit: fit.saturating_sub(MAX_VERTICES),
            limit_gib: MAX_TRACE_BYTES / 1024f64.powi(3),
        });
    }
    let mut rng = settings.seed;
    let mut runs = Vec::new();
    for (k, region) in model.problem.initial.iter().enumerate() {
        let (lo, hi) = region.bounds(n).map_err(|vars| SimulateError::NotABox {
            region: k + 1,
            variables: vars,
        })?;
        let (mut lo, mut hi) = (lo, hi);
        // A free input the initial set leaves open starts anywhere within
        // the bounds its invariant gives it.
        for &m in &region.modes {
            for (i, a, b) in model.input_bounds(m) {
                if !lo[i].is_finite() {
                    lo[i] = a;
                }
                if !hi[i].is_finite() {
                    hi[i] = b;
                }
            }
        }
        for i in 0..n {
            if !(lo[i].is_finite() && hi[i].is_finite()) {
                return Err(SimulateError::Unbounded {
                    variable: sys.variables[i].clone(),
                });
            }
            if lo[i] > hi[i] {
                return Err(SimulateError::EmptyRegion { region: k + 1 });
            }
        }
        let free: Vec<usize> = (0..n).filter(|&i| lo[i] < hi[i]).collect();
        let corners = 1usize << free.len().min(6);
        let mut starts: Vec<(&'static str, Vec<f64>)> = Vec::new();
        for c in 0..corners.min(MAX_VERTICES) {
            let mut x = lo.clone();
            for (bit, &i) in free.iter().enumerate() {
                if bit < 6 && c & (1 << bit) != 0 {
                    x[i] = hi[i];
                }
            }
            starts.push(("vertex", x));
        }
        for _ in 0..settings.samples {
            let x = (0..n)
                .map(|i| lo[i] + (hi[i] - lo[i]) * splitmix(&mut rng))
                .collect();
            starts.push(("random", x));
        }
        for &m in &region.modes {
            let inv =
                crate::expr::Program::compile(&sys.modes[m].invariant, &names).map_err(|e| {
                    SimulateError::Invariant {
                        mode: sys.modes[m].name.clone(),
                        reason: e.to_string(),
                    }
                })?;
            for (kind, x0) in &starts {
                if !inv.holds(x0) {
                    continue;
                }
                runs.push(run_one(
                    &h,
                    ids[m],
                    x0.clone(),
                    kind,
                    step,
                    horizon,
                    max_jumps,
                ));
            }
        }
    }
    if runs.is_empty() {
        return Err(SimulateError::NoStart);
    }
    Ok(runs)
}

#[allow(clippy::too_many_arguments)]
fn run_one(
    h: &super::SystemAutomaton,
    q0: ModeId,
    x0: Vec<f64>,
    kind: &'static str,
    step: f64,
    horizon: f64,
    max_jumps: u64,
) -> Run {
    // A step per `step` of time, and per jump the located step and the
    // one the flow runs on entry (one event tolerance long).
    let steps = (horizon / step).ceil() as u64 + 2 * max_jumps + 2;
    let run = Executor::new(h)
        .limits(Limits {
            max_steps: steps,
            max_jumps,
        })
        .trace(TraceLevel::Full)
        .monitor(false)
        .run(q0, x0.clone(), |x| x.clone());
    let within = |t: f64| t <= horizon + step * 1e-9;
    let jumps: Vec<(f64, EdgeId)> = run
        .trace
        .jumps
        .iter()
        .filter(|j| within(j.t))
        .map(|j| (j.t, j.edge))
        .collect();
    let mut modes = vec![q0];
    modes.extend(run.trace.jumps.iter().filter(|j| within(j.t)).map(|j| j.to));
    let samples: Vec<(f64, ModeId, Vec<f64>)> = run
        .trace
        .samples
        .iter()
        .filter(|s| within(s.t))
        .map(|s| (s.t, s.mode, s.state.clone()))
        .collect();
    let end = if run.t > horizon || (run.t - horizon).abs() <= step * 1e-9 {
        RunEnd::Horizon
    } else {
        match &run.termination {
            Termination::JumpBudget => RunEnd::JumpBound,
            Termination::StepBudget => RunEnd::StepBudget { t: run.t },
            other => RunEnd::Stopped(other.clone()),
        }
    };
    Run {
        start_kind: kind,
        start: x0,
        modes,
        jumps,
        samples,
        end_text: end.text(h),
        end,
    }
}
