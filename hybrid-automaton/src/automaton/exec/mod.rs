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
use super::ids::{BudgetId, EdgeId, VarId, VariantId};
use super::model::{HybridAutomaton, Mode};
use super::records::{AtomSem, ModeKind, ModeRec};
use petgraph::graph::NodeIndex;

mod eval;
mod run;
mod step;
mod termination;
#[cfg(test)]
mod tests;

pub(crate) use eval::Evaluator;
use eval::{Choice, same};
pub use run::{EdgeCount, Jump, Limits, Run, Sample, Trace, TraceLevel};
pub use termination::Termination;

/// Runs an automaton; cheap to create, and `run` takes `&self`, so one
/// executor can run many times.
pub struct Executor<'a, Q, X> {
    aut: &'a HybridAutomaton<Q, X>,
    limits: Limits,
    trace: TraceLevel,
    monitor: bool,
}

impl<'a, Q: Mode, X> Executor<'a, Q, X> {
    /// An executor with the default [`Limits`], [`TraceLevel::Jumps`], and
    /// the monitor on in debug builds only.
    pub fn new(aut: &'a HybridAutomaton<Q, X>) -> Self {
        Executor {
            aut,
            limits: Limits::default(),
            trace: TraceLevel::default(),
            monitor: cfg!(debug_assertions),
        }
    }

    /// Sets the limits of each run.
    pub fn limits(mut self, b: Limits) -> Self {
        self.limits = b;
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
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::automaton::{Edge, Executor, HybridAutomaton, Step, Termination};
    ///
    /// // Counts to 3, then stops in `done`.
    /// let aut = HybridAutomaton::<&str, [f64; 1]>::builder("count")
    ///     .variables(&["n"])
    ///     .mode("count", |x: &mut [f64; 1]| {
    ///         x[0] += 1.0;
    ///         Step::Advanced { dt: 1.0 }
    ///     })
    ///     .terminal("done")
    ///     .initial("count")
    ///     .linear("THREE", "n >= 3")
    ///     .edge(Edge::new("stop", "count", "done").guard("THREE".parse().unwrap()))
    ///     .build()
    ///     .unwrap();
    /// let run = Executor::new(&aut).run("count", [0.0], |x| x[0]);
    /// assert_eq!(run.termination, Termination::Terminal("done"));
    /// assert_eq!(run.state, [3.0]);
    /// ```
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
                .enumerate()
                .map(|(i, (e, count))| EdgeCount {
                    edge: EdgeId::new(i),
                    label: e.label.clone(),
                    count,
                })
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
                        variable: VarId::new(i),
                        value: entry[i],
                        bounds: v.init,
                        after: None,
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
                _ if steps >= self.limits.max_steps => break Termination::StepBudget,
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
                        edges: edges.iter().map(|&e| EdgeId(e)).collect(),
                    };
                }
                Choice::Edge(e) => e,
            };
            // Jump.
            let rec = aut.edge_rec(e);
            if jumps >= self.limits.max_jumps {
                break Termination::JumpBudget;
            }
            for &b in &rec.budgets {
                if budget_used[b] >= aut.budgets[b].max {
                    break 'run Termination::BudgetExceeded {
                        budget: BudgetId::new(b),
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
                        variable: VarId::new(i),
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
                    edge: EdgeId(e),
                    label: rec.label.clone(),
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
                            edge: EdgeId(e),
                            variable: VarId::new(i),
                            expected: expected[i],
                            found: after_v[i],
                        };
                    }
                    if !(after_v[i] >= v.lo && after_v[i] <= v.hi) {
                        break 'run Termination::VariableOutOfBounds {
                            variable: VarId::new(i),
                            value: after_v[i],
                            bounds: [v.lo, v.hi],
                            after: Some(EdgeId(e)),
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
                            variant: VariantId::new(v),
                            edge: EdgeId(e),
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
}
