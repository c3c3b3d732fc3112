//! Running an automaton: hybrid executions in hybrid time `(t, j)`.
//!
//! Starting in `q0`, the executor repeats: if the mode is terminal, stop
//! with [`Termination::Terminal`]; otherwise run one step of the mode's flow
//! (`t += dt`; [`Step::Blocked`] stops the run); then read the guards of the
//! edges out of the mode on the new state. If none is enabled, keep flowing
//! in the same mode, unless the state left the mode's invariant
//! ([`Termination::InvariantViolated`]) or the stay condition is false there
//! ([`Termination::NoEdgeEnabled`]). A model with a horizon stops at the
//! first sample at or past it, before reading guards
//! ([`Termination::Horizon`]). On entering a
//! mode (at the start and after each jump) a state outside its invariant
//! ends the run. If one is enabled (after priorities),
//! take it: check the budgets it counts against, apply its reset, `j += 1`,
//! record the jump, count the edge, check its variants. So a mode's flow
//! runs at least once after entering it, before its guards are read.
//!
//! Each atom is evaluated at most once per round of guard reading; atoms are
//! resolved to indices at build time. With [`TraceLevel::Off`] a step does
//! not allocate (apart from what the user's flows and
//! [`RealVector::reals_into`](super::RealVector::reals_into) do).

use super::compiled::Expr;
use super::discrete::{Dwell, VarKind, VariantMeasure};
use super::flow::{Ode, Rk4Scratch, Step};
use super::model::{HybridAutomaton, Mode};
use super::records::{AtomSem, ModeKind, ModeRec};
use petgraph::graph::NodeIndex;
use serde::{Deserialize, Serialize, Serializer};
use std::fmt::{self, Display};

/// Limits of one run. `max_jumps` is the guard against Zeno behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budget {
    /// Flow steps before the run stops with [`Termination::StepBudget`].
    pub max_steps: u64,
    /// Jumps before the run stops with [`Termination::JumpBudget`].
    pub max_jumps: u64,
}

impl Default for Budget {
    /// Generous: 10 000 000 steps, 1 000 000 jumps.
    fn default() -> Self {
        Budget {
            max_steps: 10_000_000,
            max_jumps: 1_000_000,
        }
    }
}

/// How much of a run is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceLevel {
    /// Nothing; the observer is never called and a step does not allocate.
    Off,
    /// Every jump, with the observed state before and after it.
    #[default]
    Jumps,
    /// Every jump, plus a sample at the start and after every flow step.
    Full,
}

fn display<Q: Display, S: Serializer>(q: &Q, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(q)
}

/// Why a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", bound(serialize = "Q: Display"))]
pub enum Termination<Q> {
    /// A terminal (absorbing) mode was reached.
    Terminal(#[serde(serialize_with = "display")] Q),
    /// [`Budget::max_steps`] flow steps were taken.
    StepBudget,
    /// [`Budget::max_jumps`] jumps were taken and another edge was enabled:
    /// how a Zeno execution ends.
    JumpBudget,
    /// The mode's flow could not continue (its own [`Step::Blocked`], a
    /// `dt` that is not finite and non-negative, non-finite reals in an ODE
    /// mode, a state whose number of reals does not fit the linear atoms,
    /// or a start mode that is not a mode of the automaton).
    Blocked {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// Why.
        reason: String,
    },
    /// The state was outside the mode's invariant: on entry (`entry`: at
    /// the start of the run or after a jump's reset), or after a flow step
    /// at which no edge was enabled.
    InvariantViolated {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// `true` when it happened on entering the mode.
        entry: bool,
    },
    /// The model's declared horizon was reached (see
    /// [`Ending::Horizon`](super::Ending::Horizon)).
    Horizon,
    /// No edge was enabled and the mode's stay condition was false.
    NoEdgeEnabled {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
    },
    /// Several edges were enabled and no priority separated them (only
    /// detected with the monitor on).
    Overlap {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// The enabled edges that tie at the highest priority.
        edges: Vec<String>,
    },
    /// A declared variant did not strictly decrease, or left `[0, ∞)`.
    VariantViolated {
        /// The variant.
        variant: String,
        /// The edge whose traversal was checked.
        edge: String,
        /// The previous reading, if there was one.
        previous: Option<f64>,
        /// The reading now.
        value: f64,
    },
    /// Taking the enabled edge would exceed a declared budget.
    BudgetExceeded {
        /// The budget.
        budget: String,
    },
    /// A visit of `mode` used its declared dwell budget (`steps` flow steps)
    /// and no edge was enabled: the run stops instead of staying.
    DwellBudget {
        /// The mode.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// Flow steps taken in the visit.
        steps: u64,
    },
    /// A flow changed a declared variable, which only jumps may change
    /// (monitor only).
    FlowChangedVariable {
        /// The mode whose flow changed it.
        #[serde(serialize_with = "display")]
        mode: Q,
        /// The variable.
        variable: String,
        /// Its value when the mode was entered.
        entry: f64,
        /// Its value before the jump out.
        now: f64,
    },
    /// After a jump, a declared variable's value in the state differs from
    /// the edge's declared update (monitor only).
    UpdateMismatch {
        /// The edge.
        edge: String,
        /// The variable.
        variable: String,
        /// The declared update's result.
        expected: f64,
        /// The state's value.
        found: f64,
    },
    /// A declared variable is outside its bounds, or at the start outside
    /// its initial range (monitor only).
    VariableOutOfBounds {
        /// The variable.
        variable: String,
        /// Its value.
        value: f64,
        /// The bounds (or the initial range).
        bounds: [f64; 2],
        /// Where: `the start` or `after edge `e``.
        at: String,
    },
}

impl<Q> Termination<Q> {
    /// `true` for [`Termination::Terminal`].
    pub fn is_terminal(&self) -> bool {
        matches!(self, Termination::Terminal(_))
    }
}

impl<Q: Copy> Termination<Q> {
    /// The same ending with each mode replaced by `f` of it, e.g. by its
    /// name ([`HybridAutomaton::mode_name`]) to print it.
    pub fn map_modes<R>(&self, f: impl Fn(Q) -> R) -> Termination<R> {
        match self {
            Termination::Terminal(q) => Termination::Terminal(f(*q)),
            Termination::StepBudget => Termination::StepBudget,
            Termination::JumpBudget => Termination::JumpBudget,
            Termination::Blocked { mode, reason } => Termination::Blocked {
                mode: f(*mode),
                reason: reason.clone(),
            },
            Termination::InvariantViolated { mode, entry } => Termination::InvariantViolated {
                mode: f(*mode),
                entry: *entry,
            },
            Termination::Horizon => Termination::Horizon,
            Termination::NoEdgeEnabled { mode } => Termination::NoEdgeEnabled { mode: f(*mode) },
            Termination::Overlap { mode, edges } => Termination::Overlap {
                mode: f(*mode),
                edges: edges.clone(),
            },
            Termination::VariantViolated {
                variant,
                edge,
                previous,
                value,
            } => Termination::VariantViolated {
                variant: variant.clone(),
                edge: edge.clone(),
                previous: *previous,
                value: *value,
            },
            Termination::BudgetExceeded { budget } => Termination::BudgetExceeded {
                budget: budget.clone(),
            },
            Termination::DwellBudget { mode, steps } => Termination::DwellBudget {
                mode: f(*mode),
                steps: *steps,
            },
            Termination::FlowChangedVariable {
                mode,
                variable,
                entry,
                now,
            } => Termination::FlowChangedVariable {
                mode: f(*mode),
                variable: variable.clone(),
                entry: *entry,
                now: *now,
            },
            Termination::UpdateMismatch {
                edge,
                variable,
                expected,
                found,
            } => Termination::UpdateMismatch {
                edge: edge.clone(),
                variable: variable.clone(),
                expected: *expected,
                found: *found,
            },
            Termination::VariableOutOfBounds {
                variable,
                value,
                bounds,
                at,
            } => Termination::VariableOutOfBounds {
                variable: variable.clone(),
                value: *value,
                bounds: *bounds,
                at: at.clone(),
            },
        }
    }
}

impl<Q: Display> Display for Termination<Q> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Termination::Terminal(q) => write!(f, "reached terminal mode `{q}`"),
            Termination::StepBudget => f.write_str("step budget exhausted"),
            Termination::JumpBudget => f.write_str("jump budget exhausted (Zeno guard)"),
            Termination::Blocked { mode, reason } => write!(f, "blocked in `{mode}`: {reason}"),
            Termination::InvariantViolated { mode, entry: true } => {
                write!(f, "entered `{mode}` outside its invariant")
            }
            Termination::InvariantViolated { mode, entry: false } => {
                write!(f, "left the invariant of `{mode}` with no edge enabled")
            }
            Termination::Horizon => f.write_str("horizon reached"),
            Termination::NoEdgeEnabled { mode } => {
                write!(f, "no edge enabled in `{mode}` and it may not stay")
            }
            Termination::Overlap { mode, edges } => {
                write!(f, "edges {} overlap in `{mode}`", edges.join(", "))
            }
            Termination::VariantViolated {
                variant,
                edge,
                previous,
                value,
            } => match previous {
                Some(p) => write!(
                    f,
                    "variant `{variant}` went from {p} to {value} on edge `{edge}`"
                ),
                None => write!(f, "variant `{variant}` read {value} on edge `{edge}`"),
            },
            Termination::BudgetExceeded { budget } => write!(f, "budget `{budget}` exceeded"),
            Termination::DwellBudget { mode, steps } => {
                write!(
                    f,
                    "the step budget of `{mode}` ended the run after {steps} steps in one visit"
                )
            }
            Termination::FlowChangedVariable {
                mode,
                variable,
                entry,
                now,
            } => write!(
                f,
                "the flow of `{mode}` changed variable `{variable}` from {entry} to {now}"
            ),
            Termination::UpdateMismatch {
                edge,
                variable,
                expected,
                found,
            } => write!(
                f,
                "after edge `{edge}`, variable `{variable}` is {found} but the declared update gives {expected}"
            ),
            Termination::VariableOutOfBounds {
                variable,
                value,
                bounds,
                at,
            } => write!(
                f,
                "variable `{variable}` = {value} is outside [{}, {}] at {at}",
                bounds[0], bounds[1]
            ),
        }
    }
}

/// The observed state at hybrid time `(t, j)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "Q: Display, S: Serialize"))]
pub struct Sample<Q, S> {
    /// Continuous time.
    pub t: f64,
    /// Number of jumps so far.
    pub j: u64,
    /// Current mode.
    #[serde(serialize_with = "display")]
    pub mode: Q,
    /// What the observer saw.
    pub state: S,
}

/// One jump, from `(t, j)` to `(t, j + 1)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "Q: Display, S: Serialize"))]
pub struct Jump<Q, S> {
    /// Continuous time of the jump.
    pub t: f64,
    /// Jumps before this one.
    pub j: u64,
    /// Label of the edge taken.
    pub edge: String,
    /// Source mode.
    #[serde(serialize_with = "display")]
    pub from: Q,
    /// Target mode.
    #[serde(serialize_with = "display")]
    pub to: Q,
    /// Observed state before the reset (the guard held here).
    pub before: S,
    /// Observed state after the reset.
    pub after: S,
}

/// What a run recorded (see [`TraceLevel`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "Q: Display, S: Serialize"))]
pub struct Trace<Q, S> {
    /// Samples (only with [`TraceLevel::Full`]).
    pub samples: Vec<Sample<Q, S>>,
    /// Jumps (with [`TraceLevel::Jumps`] and [`TraceLevel::Full`]).
    pub jumps: Vec<Jump<Q, S>>,
}

impl<Q, S> Default for Trace<Q, S> {
    fn default() -> Self {
        Trace {
            samples: Vec::new(),
            jumps: Vec::new(),
        }
    }
}

impl<Q: Copy, S> Trace<Q, S> {
    /// The sequence of modes visited, from the recorded jumps (or the first
    /// sample when there was no jump).
    pub fn mode_sequence(&self) -> Vec<Q> {
        match self.jumps.first() {
            Some(first) => std::iter::once(first.from)
                .chain(self.jumps.iter().map(|j| j.to))
                .collect(),
            None => self.samples.first().map(|s| s.mode).into_iter().collect(),
        }
    }
}

/// The result of one run.
#[derive(Debug, Clone)]
pub struct Run<Q, X, S> {
    /// The mode the run ended in.
    pub final_mode: Q,
    /// The state it ended in.
    pub state: X,
    /// Why it ended.
    pub termination: Termination<Q>,
    /// What was recorded.
    pub trace: Trace<Q, S>,
    /// How often each edge was taken, by label, in declaration order (edges
    /// never taken are listed with 0).
    pub edge_counts: Vec<(String, u64)>,
    /// Flow steps taken.
    pub steps: u64,
    /// Jumps taken.
    pub jumps: u64,
    /// Continuous time at the end.
    pub t: f64,
}

impl<Q, X, S> Run<Q, X, S> {
    /// How often the edge labelled `label` was taken (`None`: no such edge).
    pub fn count(&self, label: &str) -> Option<u64> {
        self.edge_counts
            .iter()
            .find(|(l, _)| l == label)
            .map(|&(_, n)| n)
    }
}

/// Runs an automaton; cheap to create, and `run` takes `&self`, so one
/// executor can run many times.
pub struct Executor<'a, Q, X> {
    aut: &'a HybridAutomaton<Q, X>,
    budget: Budget,
    trace: TraceLevel,
    monitor: bool,
}

/// The evaluation of atoms, memoised per round of guard reading.
pub(crate) struct Evaluator {
    stamp: Vec<u32>,
    value: Vec<bool>,
    round: u32,
    reals: Vec<f64>,
    reals_round: u32,
    /// A linear atom that met a state with the wrong number of reals.
    bad_dimension: Option<(usize, usize)>,
}

impl Evaluator {
    pub(crate) fn new(atoms: usize) -> Self {
        Evaluator {
            stamp: vec![0; atoms],
            value: vec![false; atoms],
            round: 1,
            reals: Vec::new(),
            reals_round: 0,
            bad_dimension: None,
        }
    }

    /// Forgets the memoised values (the state changed).
    pub(crate) fn next_round(&mut self) {
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.stamp.fill(0);
            self.reals_round = 0;
            self.round = 1;
        }
    }

    fn atom<Q, X>(&mut self, aut: &HybridAutomaton<Q, X>, i: u32, x: &X) -> bool {
        let i = i as usize;
        if self.stamp[i] == self.round {
            return self.value[i];
        }
        let v = match &aut.atoms[i].sem {
            AtomSem::Opaque(p) => p(x),
            AtomSem::Linear(c) => match aut.reals {
                Some(access) => {
                    if self.reals_round != self.round {
                        (access.get)(x, &mut self.reals);
                        self.reals_round = self.round;
                    }
                    if self.reals.len() == c.a.len() {
                        c.holds(&self.reals)
                    } else {
                        self.bad_dimension = Some((i, self.reals.len()));
                        false
                    }
                }
                None => false,
            },
        };
        self.stamp[i] = self.round;
        self.value[i] = v;
        v
    }

    pub(crate) fn eval<Q, X>(&mut self, aut: &HybridAutomaton<Q, X>, e: &Expr, x: &X) -> bool {
        e.eval(&mut |i| self.atom(aut, i, x))
    }
}

/// Equal values of a declared variable: exactly for integers, to a
/// relative 1e-9 for reals.
fn same(kind: VarKind, a: f64, b: f64) -> bool {
    match kind {
        VarKind::Int => a == b,
        VarKind::Real => a == b || (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs())),
    }
}

enum Choice {
    None,
    Edge(u32),
    Overlap(Vec<u32>),
}

impl<'a, Q: Mode, X> Executor<'a, Q, X> {
    /// An executor with the default [`Budget`], [`TraceLevel::Jumps`], and
    /// the monitor on in debug builds only.
    pub fn new(aut: &'a HybridAutomaton<Q, X>) -> Self {
        Executor {
            aut,
            budget: Budget::default(),
            trace: TraceLevel::default(),
            monitor: cfg!(debug_assertions),
        }
    }

    /// Sets the limits of each run.
    pub fn budget(mut self, b: Budget) -> Self {
        self.budget = b;
        self
    }

    /// Sets how much is recorded.
    pub fn trace(mut self, level: TraceLevel) -> Self {
        self.trace = level;
        self
    }

    /// Turns the run-time checks on or off. With the monitor on: two enabled
    /// edges that tie at the highest priority stop the run with
    /// [`Termination::Overlap`]; declared variants are checked on each of
    /// their edges ([`Termination::VariantViolated`]); and the declared
    /// variables are read at the start and at every jump: they must start
    /// in their initial range, be left unchanged by flows, equal the edge's
    /// declared update of their values before the jump, and stay in their
    /// bounds ([`Termination::FlowChangedVariable`],
    /// [`Termination::UpdateMismatch`], [`Termination::VariableOutOfBounds`]).
    /// With it off, the first enabled edge in priority order (then
    /// declaration order) is taken and nothing is read. Budgets, edge and
    /// dwell, are always enforced. The monitor is on by default in debug
    /// builds; release builds turn it on with this call.
    pub fn monitor(mut self, on: bool) -> Self {
        self.monitor = on;
        self
    }

    /// Runs from mode `q0` (normally an initial mode; any mode of the
    /// automaton may be used to exercise a fragment, an unknown one ends the
    /// run at once with [`Termination::Blocked`]) and state `x0`. `observe`
    /// maps the state to what the trace records; it is not called with
    /// [`TraceLevel::Off`]. Never panics on its own account (a user's flow,
    /// atom or reset may).
    pub fn run<S: Clone>(&self, q0: Q, x0: X, observe: impl Fn(&X) -> S) -> Run<Q, X, S> {
        let aut = self.aut;
        let mut x = x0;
        let mut trace = Trace::default();
        let mut counts = vec![0u64; aut.graph.edge_count()];
        let (mut t, mut steps, mut jumps) = (0.0f64, 0u64, 0u64);
        let finish = |mode, x, termination, trace, counts: Vec<u64>, steps, jumps, t| Run {
            final_mode: mode,
            state: x,
            termination,
            trace,
            edge_counts: aut
                .graph
                .edge_weights()
                .zip(counts)
                .map(|(e, n)| (e.label.clone(), n))
                .collect(),
            steps,
            jumps,
            t,
        };
        let Some(&start) = aut.node_of.get(&q0) else {
            let termination = Termination::Blocked {
                mode: q0,
                reason: format!("`{q0:?}` is not a mode of automaton `{}`", aut.name),
            };
            return finish(q0, x, termination, trace, counts, 0, 0, 0.0);
        };
        let disc = &aut.discrete;
        // The declared variables on entry into the current mode, before and
        // after the jump, and the declared update's result.
        let (mut entry, mut before_v, mut after_v, mut expected) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        if self.monitor {
            disc.read_into(&x, &mut entry);
            for (i, v) in disc.vars.iter().enumerate() {
                if !(entry[i] >= v.init[0] && entry[i] <= v.init[1]) {
                    let termination = Termination::VariableOutOfBounds {
                        variable: v.name.clone(),
                        value: entry[i],
                        bounds: v.init,
                        at: "the start".to_string(),
                    };
                    return finish(q0, x, termination, trace, counts, 0, 0, 0.0);
                }
            }
        }
        let mut visit_steps = 0u64;
        let mut budget_used = vec![0u64; aut.budgets.len()];
        let mut variant_last: Vec<Option<f64>> = vec![None; aut.variants.len()];
        let mut ev = Evaluator::new(aut.atoms.len());
        let mut rk = Rk4Scratch::default();
        let mut node = start;
        let mut entered = true;
        if self.trace == TraceLevel::Full {
            trace.samples.push(Sample {
                t,
                j: 0,
                mode: q0,
                state: observe(&x),
            });
        }
        let horizon = match aut.ending {
            super::Ending::Horizon { time } => time,
            _ => f64::INFINITY,
        };
        let termination = 'run: loop {
            let m = &aut.graph[node];
            let q = m.q;
            if entered && !matches!(m.invariant_expr, Expr::True) {
                ev.next_round();
                let inside = ev.eval(aut, &m.invariant_expr, &x);
                if let Some(t) = self.bad_dimension(&ev, q) {
                    break t;
                }
                if !inside {
                    break Termination::InvariantViolated {
                        mode: q,
                        entry: true,
                    };
                }
            }
            // Flow.
            let dt = match &m.kind {
                ModeKind::Terminal => break Termination::Terminal(q),
                _ if steps >= self.budget.max_steps => break Termination::StepBudget,
                ModeKind::Discrete(flow) => match flow.step(&mut x) {
                    Step::Advanced { dt } if dt.is_finite() && dt >= 0.0 => dt,
                    Step::Advanced { dt } => {
                        break Termination::Blocked {
                            mode: q,
                            reason: format!(
                                "flow of mode `{}` returned dt = {dt}, which is not finite and non-negative",
                                m.name
                            ),
                        };
                    }
                    Step::Blocked { reason } => break Termination::Blocked { mode: q, reason },
                },
                ModeKind::Ode(ode) => {
                    match self.ode_step(ode, m, &mut x, &mut ev, &mut rk, entered) {
                        Ok(dt) => dt,
                        Err(reason) => break Termination::Blocked { mode: q, reason },
                    }
                }
            };
            entered = false;
            steps += 1;
            visit_steps += 1;
            t += dt;
            if self.trace == TraceLevel::Full {
                trace.samples.push(Sample {
                    t,
                    j: jumps,
                    mode: q,
                    state: observe(&x),
                });
            }
            if t >= horizon {
                break Termination::Horizon;
            }
            // Guards.
            ev.next_round();
            let mut choice = self.choose(m, &x, &mut ev);
            if let ModeKind::Ode(ode) = &m.kind
                && ode.lands_on_boundary
                && !matches!(choice, Choice::Overlap(_))
            {
                let taken = match choice {
                    Choice::Edge(e) => Some(e),
                    _ => None,
                };
                let (settled, moved) = self.settle(m, &mut x, taken, &rk, &mut ev);
                choice = settled.map_or(Choice::None, Choice::Edge);
                if moved
                    && self.trace == TraceLevel::Full
                    && let Some(last) = trace.samples.last_mut()
                {
                    last.state = observe(&x);
                }
                ev.next_round();
            }
            rk.located = false;
            let none = matches!(choice, Choice::None);
            let inside = !none || ev.eval(aut, &m.invariant_expr, &x);
            let stay = none && inside && ev.eval(aut, &m.stay_expr, &x);
            if let Some(t) = self.bad_dimension(&ev, q) {
                break t;
            }
            let e = match choice {
                Choice::None if stay => {
                    if let Dwell::Budget { max_steps } = disc.dwell[node.index()]
                        && visit_steps >= max_steps
                    {
                        break Termination::DwellBudget {
                            mode: q,
                            steps: visit_steps,
                        };
                    }
                    continue;
                }
                Choice::None if !inside => {
                    break Termination::InvariantViolated {
                        mode: q,
                        entry: false,
                    };
                }
                Choice::None => break Termination::NoEdgeEnabled { mode: q },
                Choice::Overlap(edges) => {
                    break Termination::Overlap {
                        mode: q,
                        edges: edges
                            .iter()
                            .map(|&e| aut.edge_rec(e).label.clone())
                            .collect(),
                    };
                }
                Choice::Edge(e) => e,
            };
            // Jump.
            let rec = aut.edge_rec(e);
            if jumps >= self.budget.max_jumps {
                break Termination::JumpBudget;
            }
            for &b in &rec.budgets {
                if budget_used[b] >= aut.budgets[b].max {
                    break 'run Termination::BudgetExceeded {
                        budget: aut.budgets[b].name.clone(),
                    };
                }
            }
            let before = (self.trace != TraceLevel::Off).then(|| observe(&x));
            if self.monitor {
                disc.read_into(&x, &mut before_v);
                if let Some(i) =
                    (0..before_v.len()).find(|&i| !same(disc.vars[i].kind, entry[i], before_v[i]))
                {
                    break Termination::FlowChangedVariable {
                        mode: q,
                        variable: disc.vars[i].name.clone(),
                        entry: entry[i],
                        now: before_v[i],
                    };
                }
            }
            rec.reset.apply(&mut x);
            let (from, to) = aut.edge_ends(e);
            if !self.enter_exactly(aut.node_of[&to], &mut x, &mut ev) {
                break Termination::InvariantViolated {
                    mode: to,
                    entry: true,
                };
            }
            for &b in &rec.budgets {
                budget_used[b] += 1;
            }
            counts[e as usize] += 1;
            if let Some(before) = before {
                trace.jumps.push(Jump {
                    t,
                    j: jumps,
                    edge: rec.label.clone(),
                    from,
                    to,
                    before,
                    after: observe(&x),
                });
            }
            jumps += 1;
            node = aut.node_of[&to];
            entered = true;
            if self.monitor {
                disc.read_into(&x, &mut after_v);
                disc.apply(e, &before_v, &mut expected);
                for (i, v) in disc.vars.iter().enumerate() {
                    if !same(v.kind, expected[i], after_v[i]) {
                        break 'run Termination::UpdateMismatch {
                            edge: rec.label.clone(),
                            variable: v.name.clone(),
                            expected: expected[i],
                            found: after_v[i],
                        };
                    }
                    if !(after_v[i] >= v.lo && after_v[i] <= v.hi) {
                        break 'run Termination::VariableOutOfBounds {
                            variable: v.name.clone(),
                            value: after_v[i],
                            bounds: [v.lo, v.hi],
                            at: format!("after edge `{}`", rec.label),
                        };
                    }
                }
                for &v in &rec.variants {
                    let violated = match &aut.variants[v].measure {
                        VariantMeasure::Affine { expr, step, .. } => {
                            let (b, a) = (expr.eval(&before_v), expr.eval(&after_v));
                            (a > b - step + 1e-9 * (1.0 + b.abs()) || !a.is_finite())
                                .then_some((Some(b), a))
                        }
                        VariantMeasure::Opaque(measure) => {
                            let value = measure(&x);
                            let previous = variant_last[v];
                            let decreased = previous.is_none_or(|p| value < p);
                            variant_last[v] = Some(value);
                            (!(value.is_finite() && value >= 0.0 && decreased))
                                .then_some((previous, value))
                        }
                    };
                    if let Some((previous, value)) = violated {
                        break 'run Termination::VariantViolated {
                            variant: aut.variants[v].name.clone(),
                            edge: rec.label.clone(),
                            previous,
                            value,
                        };
                    }
                }
                std::mem::swap(&mut entry, &mut after_v);
            }
            visit_steps = 0;
        };
        let final_mode = aut.graph[node].q;
        finish(final_mode, x, termination, trace, counts, steps, jumps, t)
    }

    /// The run's end when a linear atom met a state of the wrong length.
    fn bad_dimension(&self, ev: &Evaluator, q: Q) -> Option<Termination<Q>> {
        let (atom, found) = ev.bad_dimension?;
        Some(Termination::Blocked {
            mode: q,
            reason: format!(
                "linear atom `{}` needs {} reals but the state has {found}",
                self.aut.atoms[atom].name,
                self.aut.dimension.unwrap_or(0)
            ),
        })
    }

    /// The enabled edge out of `m`, after priorities.
    #[inline]
    fn choose(&self, m: &ModeRec<Q, X>, x: &X, ev: &mut Evaluator) -> Choice {
        let aut = self.aut;
        for (k, &e) in m.out.iter().enumerate() {
            if !ev.eval(aut, &aut.edge_rec(e).expr, x) {
                continue;
            }
            if !self.monitor {
                return Choice::Edge(e);
            }
            let p = aut.edge_rec(e).priority;
            let mut tied: Option<Vec<u32>> = None;
            for &f in &m.out[k + 1..] {
                let rec = aut.edge_rec(f);
                if rec.priority != p {
                    break; // sorted: the rest rank lower
                }
                if ev.eval(aut, &rec.expr, x) {
                    tied.get_or_insert_with(|| vec![e]).push(f);
                }
            }
            return match tied {
                None => Choice::Edge(e),
                Some(edges) => Choice::Overlap(edges),
            };
        }
        Choice::None
    }

    /// `true` where the flow of `m` must stop: an outgoing guard holds, or
    /// the invariant or the stay condition fails.
    fn event(&self, m: &ModeRec<Q, X>, x: &X, ev: &mut Evaluator) -> bool {
        ev.next_round();
        let aut = self.aut;
        m.out
            .iter()
            .any(|&e| ev.eval(aut, &aut.edge_rec(e).expr, x))
            || !ev.eval(aut, &m.invariant_expr, x)
            || !ev.eval(aut, &m.stay_expr, x)
    }

    /// One RK4 step of an ODE mode, shortened by bisection to the first
    /// instant (within the event tolerance) at which the flow must stop.
    /// If that already holds on entry into the mode, the step is one event
    /// tolerance long, so that the flow still runs once.
    fn ode_step(
        &self,
        ode: &Ode,
        m: &ModeRec<Q, X>,
        x: &mut X,
        ev: &mut Evaluator,
        rk: &mut Rk4Scratch,
        entered: bool,
    ) -> Result<f64, String> {
        let q = m.name.as_str();
        let Some(access) = self.aut.reals else {
            return Err(format!("ode mode `{q}` has no access to the reals"));
        };
        (access.get)(x, &mut rk.x0);
        if rk.x0.iter().any(|v| !v.is_finite()) {
            return Err(format!("state of ode mode `{q}` has non-finite reals"));
        }
        let advance = |x: &mut X, rk: &mut Rk4Scratch, h: f64| -> Result<(), String> {
            rk.step(&*ode.field, h);
            if rk.out.iter().any(|v| !v.is_finite()) {
                return Err(format!("ode of mode `{q}` produced non-finite reals"));
            }
            (access.set)(x, &rk.out);
            Ok(())
        };
        let tol = ode.event_tolerance;
        rk.located = false;
        let h = if entered && self.event(m, x, ev) {
            tol
        } else {
            ode.step
        };
        advance(x, rk, h)?;
        if h <= tol {
            // The flow runs once on entry, one tolerance long: a located
            // event too, where the mode may not stay after it.
            if ode.lands_on_boundary {
                rk.bound = super::landing::bounds(&rk.x0, &rk.out);
                rk.located = true;
            }
            return Ok(h);
        }
        if !self.event(m, x, ev) {
            return Ok(h);
        }
        // The event is false at 0 and true at `hi`: bisect.
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > tol {
            let mid = 0.5 * (lo + hi);
            // A tolerance below the spacing of the doubles near the event
            // ends here: the bracket cannot shrink further.
            if !(mid > lo && mid < hi) {
                break;
            }
            advance(x, rk, mid)?;
            if self.event(m, x, ev) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        if ode.lands_on_boundary {
            advance(x, rk, lo)?;
            std::mem::swap(&mut rk.lo, &mut rk.out);
        }
        advance(x, rk, hi)?;
        if ode.lands_on_boundary {
            rk.bound = super::landing::bounds(&rk.lo, &rk.out);
            rk.located = true;
        }
        Ok(hi)
    }

    /// On entry into a mode that lands on the boundary: `true` where its
    /// stay condition holds exactly at `x`, or holds exactly once `x` moves
    /// by a few units in the last place of each real (the reset's rounding:
    /// `x := x + 0.1` from 1 gives fl(1.1), above 11/10), `x` then moved;
    /// `false` where it does not (the jump would land outside the target).
    /// Other modes: always `true`.
    fn enter_exactly(&self, node: NodeIndex, x: &mut X, ev: &mut Evaluator) -> bool {
        let aut = self.aut;
        let m = &aut.graph[node];
        let ModeKind::Ode(ode) = &m.kind else {
            return true;
        };
        let Some(access) = aut.reals else {
            return true;
        };
        if !ode.lands_on_boundary {
            return true;
        }
        let mut reals = Vec::new();
        (access.get)(x, &mut reals);
        if self.holds_exactly(&m.stay_expr, x, &reals, ev) {
            return true;
        }
        let Some(stays) = disjuncts(&m.stay_expr, true) else {
            return false;
        };
        let bound = super::landing::bounds(&reals, &reals);
        for literals in &stays {
            let linear = aut.linear_of(literals);
            if let Some(p) = super::landing::nearest(&linear, &reals, &bound) {
                (access.set)(x, &p);
                if self.holds_exactly(&m.stay_expr, x, &p, ev) {
                    return true;
                }
                (access.set)(x, &reals);
            }
        }
        // No double within a rounding satisfies it exactly: as read in
        // doubles, the executor's reading.
        ev.next_round();
        ev.eval(aut, &m.stay_expr, x)
    }

    /// Whether `e` holds at `x` as the verifier reads it: linear atoms
    /// exactly (`LinearConstraint::holds_exactly`), opaque ones as
    /// evaluated.
    fn holds_exactly(&self, e: &Expr, x: &X, reals: &[f64], ev: &mut Evaluator) -> bool {
        let aut = self.aut;
        ev.next_round();
        e.eval(&mut |i| match &aut.atoms[i as usize].sem {
            AtomSem::Linear(c) => c.holds_exactly(reals).unwrap_or(false),
            AtomSem::Opaque(_) => ev.eval(aut, &Expr::Atom(i), x),
        })
    }

    /// The edge a mode that lands on the boundary takes from `x`, exactly:
    /// `taken` (the executor's choice in doubles) where its guard and the
    /// mode's stay condition hold there exactly; otherwise, where an event
    /// was located or an edge chosen, the first edge in priority order
    /// whose guard and stay condition, each written as at most
    /// [`MAX_DISJUNCTS`] conjunctions, have a conjunction of linear
    /// literals (opaque ones must hold) with a point within the landing
    /// bounds
    /// ([`landing::nearest`](super::landing::nearest)), `x` moved there
    /// and the edge the first one, in priority order, that holds there
    /// exactly; otherwise `taken` where the stay condition holds in doubles
    /// (the guard and the stay condition meet only where no double lies);
    /// otherwise none, `x` unchanged. Returns the edge and whether `x`
    /// moved.
    fn settle(
        &self,
        m: &ModeRec<Q, X>,
        x: &mut X,
        taken: Option<u32>,
        rk: &Rk4Scratch,
        ev: &mut Evaluator,
    ) -> (Option<u32>, bool) {
        let aut = self.aut;
        let Some(access) = aut.reals else {
            return (taken, false);
        };
        let mut reals = Vec::new();
        (access.get)(x, &mut reals);
        let exact_at = |e: u32, x: &X, reals: &[f64], ev: &mut Evaluator| {
            self.holds_exactly(&aut.edge_rec(e).expr, x, reals, ev)
                && self.holds_exactly(&m.stay_expr, x, reals, ev)
        };
        match taken {
            Some(e) if exact_at(e, x, &reals, ev) => return (taken, false),
            None if !rk.located => return (None, false),
            None => {
                // No edge, and the mode may stay: nothing to land.
                ev.next_round();
                if ev.eval(aut, &m.invariant_expr, x) && ev.eval(aut, &m.stay_expr, x) {
                    return (None, false);
                }
            }
            _ => {}
        }
        let bound = if rk.located && rk.bound.len() == reals.len() {
            rk.bound.clone()
        } else {
            super::landing::bounds(&reals, &reals)
        };
        let Some(stays) = disjuncts(&m.stay_expr, true) else {
            return (None, false);
        };
        // Exactly first; then, where the guard and the stay condition meet
        // only where no double lies exactly (a face `y + k x = 0` with a
        // decimal `k` of 16 digits), as the executor reads them, in doubles.
        for exact in [true, false] {
            for guards in m
                .out
                .iter()
                .filter_map(|&e| disjuncts(&aut.edge_rec(e).expr, true))
            {
                for (g, st) in guards
                    .iter()
                    .flat_map(|g| stays.iter().map(move |st| (g, st)))
                {
                    let literals: Vec<(u32, bool)> = g.iter().chain(st).copied().collect();
                    let mut linear = Vec::new();
                    let mut opaque_hold = true;
                    for &(atom, want) in &literals {
                        match &aut.atoms[atom as usize].sem {
                            AtomSem::Linear(c) => linear.push((c, want)),
                            AtomSem::Opaque(_) => {
                                ev.next_round();
                                opaque_hold &= ev.eval(aut, &Expr::Atom(atom), x) == want;
                            }
                        }
                    }
                    if !opaque_hold {
                        continue;
                    }
                    let Some(p) = super::landing::nearest_in(&linear, &reals, &bound, exact) else {
                        continue;
                    };
                    (access.set)(x, &p);
                    let holds = |f: u32, ev: &mut Evaluator| {
                        if exact {
                            exact_at(f, x, &p, ev)
                        } else {
                            ev.next_round();
                            ev.eval(aut, &aut.edge_rec(f).expr, x) && ev.eval(aut, &m.stay_expr, x)
                        }
                    };
                    if let Some(&f) = m.out.iter().find(|&&f| holds(f, ev)) {
                        return (Some(f), true);
                    }
                    (access.set)(x, &reals);
                }
            }
        }
        // No landing within the bounds: the edge chosen in doubles where
        // the stay condition holds in doubles too (they meet where no
        // double lies: `x >= 99.99` against `x <= 99.99` meet at 9999/100
        // only), the model read in doubles, a rounding of the decimal one.
        if let Some(e) = taken {
            ev.next_round();
            if ev.eval(aut, &m.stay_expr, x) {
                return (Some(e), false);
            }
        }
        (None, false)
    }
}

/// Most conjunctions [`disjuncts`] writes a guard as.
const MAX_DISJUNCTS: usize = 64;

/// Conjunctions of literals (atom, wanted truth value), one per disjunct.
type Dnf = Vec<Vec<(u32, bool)>>;

/// `e` (or its negation, `want = false`) as a disjunction of conjunctions
/// of literals; `None` past [`MAX_DISJUNCTS`].
fn disjuncts(e: &Expr, want: bool) -> Option<Dnf> {
    let union = |mut a: Dnf, b: Dnf| {
        a.extend(b);
        (a.len() <= MAX_DISJUNCTS).then_some(a)
    };
    let cross = |a: Dnf, b: Dnf| {
        if a.len() * b.len() > MAX_DISJUNCTS {
            return None;
        }
        Some(
            a.iter()
                .flat_map(|x| {
                    b.iter().map(move |y| {
                        let mut c = x.clone();
                        c.extend_from_slice(y);
                        c
                    })
                })
                .collect(),
        )
    };
    match (e, want) {
        (Expr::True, true) | (Expr::False, false) => Some(vec![Vec::new()]),
        (Expr::True, false) | (Expr::False, true) => Some(Vec::new()),
        (Expr::Atom(i), w) => Some(vec![vec![(*i, w)]]),
        (Expr::Not(a), w) => disjuncts(a, !w),
        (Expr::And(a, b), true) => cross(disjuncts(a, true)?, disjuncts(b, true)?),
        (Expr::And(a, b), false) => union(disjuncts(a, false)?, disjuncts(b, false)?),
        (Expr::Or(a, b), true) => union(disjuncts(a, true)?, disjuncts(b, true)?),
        (Expr::Or(a, b), false) => cross(disjuncts(a, false)?, disjuncts(b, false)?),
        (Expr::Diff(a, b), true) => cross(disjuncts(a, true)?, disjuncts(b, false)?),
        (Expr::Diff(a, b), false) => union(disjuncts(a, false)?, disjuncts(b, true)?),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Edge, Guard};
    use super::*;

    fn counter(limit: f64) -> HybridAutomaton<u8, f64> {
        HybridAutomaton::builder("count")
            .mode(0, |x: &mut f64| {
                *x += 1.0;
                Step::Advanced { dt: 0.5 }
            })
            .terminal(1)
            .initial(0)
            .atom("DONE", None, "x >= limit", move |x: &f64| *x >= limit)
            .edge(Edge::new("finish", 0, 1).guard(Guard::atom("DONE")))
            .build()
            .unwrap()
    }

    #[test]
    fn runs_to_the_terminal_mode() {
        let h = counter(3.0);
        let r = Executor::new(&h)
            .trace(TraceLevel::Full)
            .run(0, 0.0, |x| *x);
        assert_eq!(r.termination, Termination::Terminal(1));
        assert_eq!((r.steps, r.jumps, r.t, r.state), (3, 1, 1.5, 3.0));
        assert_eq!(r.trace.samples.len(), 4);
        assert_eq!(r.trace.jumps[0].before, 3.0);
        assert_eq!(r.count("finish"), Some(1));
        assert_eq!(r.trace.mode_sequence(), vec![0, 1]);
    }

    #[test]
    fn flow_runs_once_before_guards_are_read() {
        // The guard already holds at the start; the flow still runs once.
        let h = counter(-1.0);
        let r = Executor::new(&h).run(0, 0.0, |x| *x);
        assert_eq!((r.steps, r.state), (1, 1.0));
    }

    #[test]
    fn step_budget_and_unknown_start() {
        let h = counter(1e9);
        let r = Executor::new(&h)
            .budget(Budget {
                max_steps: 10,
                max_jumps: 10,
            })
            .trace(TraceLevel::Off)
            .run(0, 0.0, |_| ());
        assert_eq!(r.termination, Termination::StepBudget);
        assert_eq!(r.steps, 10);
        let r = Executor::new(&h).run(7, 0.0, |_| ());
        assert!(matches!(
            r.termination,
            Termination::Blocked { mode: 7, .. }
        ));
    }

    #[test]
    fn non_finite_dt_blocks() {
        let h: HybridAutomaton<u8, f64> = HybridAutomaton::builder("nan")
            .mode(0, |_: &mut f64| Step::Advanced { dt: f64::NAN })
            .initial(0)
            .build()
            .unwrap();
        let r = Executor::new(&h).run(0, 0.0, |_| ());
        assert!(matches!(r.termination, Termination::Blocked { .. }));
    }

    #[test]
    fn termination_serialises_modes_by_name() {
        let t: Termination<u8> = Termination::Overlap {
            mode: 3,
            edges: vec!["a".into(), "b".into()],
        };
        let j = serde_json::to_value(&t).unwrap();
        assert_eq!(j["overlap"]["mode"], "3");
        assert_eq!(
            serde_json::to_value(Termination::Terminal(5u8)).unwrap()["terminal"],
            "5"
        );
    }

    #[test]
    fn memo_counts_each_atom_once_per_round() {
        use std::sync::Arc;
        use std::sync::atomic::{AtomicUsize, Ordering};
        let calls = Arc::new(AtomicUsize::new(0));
        let c = calls.clone();
        let h: HybridAutomaton<u8, f64> = HybridAutomaton::builder("memo")
            .mode(0, |_: &mut f64| Step::Advanced { dt: 1.0 })
            .initial(0)
            .atom("A", None, "", move |_: &f64| {
                c.fetch_add(1, Ordering::Relaxed);
                false
            })
            .edge(Edge::new("e1", 0, 0).guard(Guard::atom("A")))
            .edge(Edge::new("e2", 0, 0).guard(Guard::atom("A").not().not()))
            .stay(0, Guard::atom("A").or(Guard::True))
            .build()
            .unwrap();
        let r = Executor::new(&h)
            .budget(Budget {
                max_steps: 5,
                max_jumps: 5,
            })
            .run(0, 0.0, |_| ());
        assert_eq!(r.termination, Termination::StepBudget);
        assert_eq!(calls.load(Ordering::Relaxed), 5, "once per step");
    }
}
