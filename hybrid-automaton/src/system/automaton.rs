//! An imported system as a runnable [`HybridAutomaton`] over the state
//! `Vec<f64>` (the variables in order), so that the executor and the
//! verifier work on it.
//!
//! - A mode with an ODE flow is an ODE mode (RK4, jumps located by
//!   bisection); an urgent mode flows by a step of length 0, so the run
//!   leaves it at once.
//! - Its invariant is its stay condition: where it would be violated and no
//!   edge is enabled, the run stops (`NoEdgeEnabled`), as a SpaceEx run
//!   cannot continue there. The automaton that runs does not declare it as
//!   the mode's invariant (`Builder::invariant`): the executor checks an
//!   invariant on entry exactly, and a jump located by bisection lands
//!   within the event tolerance past the boundary (the ball's bounce at
//!   x = -1e-10 against `x >= 0`), which would end the run. The automaton
//!   to verify ([`System::automaton_to_verify`]) declares it, so the
//!   verifier decides its checks within the invariants.
//! - The variables keep their names from the file, and the automaton ends
//!   as the system says ([`System::ending`]): an SX import runs forever
//!   (SpaceEx has no terminal location, a run is analysed up to the
//!   `.cfg`'s horizon, so cycles are its behaviour); a model file says.
//! - Each comparison of a guard or invariant is an atom: linear where it is
//!   affine in the variables (decided by the verifier's LP), opaque
//!   otherwise (decided by its concrete search). Equal comparisons share
//!   one atom.
//! - SpaceEx takes a transition whenever its guard holds (may semantics);
//!   the executor takes one as soon as a guard holds, highest priority
//!   first, then in edge order: one of the runs SpaceEx allows. Overlapping
//!   guards are left as they are, so the verifier's disjointness check
//!   reports them as the nondeterminism they are.

use super::System;
use crate::automaton::{
    AffineMap, BuildError, Cmp, Edge, Ending, Guard, HybridAutomaton, Measure, ModeId, Ode, Reset,
    Step, Var,
};
use crate::expr::{AffineComparison, Expr, ExprKind, Names, Program};
use crate::system;
use std::collections::BTreeMap;

/// The automaton of an imported system.
pub type SystemAutomaton = HybridAutomaton<ModeId, Vec<f64>>;

impl System {
    /// The modes as [`ModeId`]s, in declaration order.
    pub fn mode_ids(&self) -> Vec<ModeId> {
        (0..self.modes.len())
            .map(|index| ModeId { index })
            .collect()
    }

    /// The name of mode `q`, if it is one of this system's.
    pub fn mode_name(&self, q: ModeId) -> Option<&str> {
        self.modes.get(q.index).map(|m| m.name.as_str())
    }

    /// The system as an automaton whose ODE modes take RK4 steps of `step`
    /// and locate jumps to `event_tolerance` in time: the one that runs.
    ///
    /// # Errors
    ///
    /// A [`BuildError`] when the system's expressions do not compile into an
    /// automaton (a flow or reset that names what is not declared, an atom
    /// the builder refuses).
    pub fn automaton(
        &self,
        step: f64,
        event_tolerance: f64,
    ) -> Result<(SystemAutomaton, Vec<ModeId>), BuildError> {
        self.build(step, event_tolerance, false)
    }

    /// The automaton of [`System::automaton`] with each location's
    /// invariant also declared as the mode's invariant
    /// ([`Builder::invariant`](crate::automaton::Builder::invariant)): the
    /// one to verify, so that the guard checks are decided where the system
    /// can be and every jump is checked to land in its target's invariant.
    /// Both read the same guards, landings and stay conditions, exactly;
    /// the one to run leaves the invariants undeclared, since every guard
    /// already holds the landing in its target's invariant and each stay
    /// condition is its location's invariant.
    pub fn automaton_to_verify(
        &self,
        step: f64,
        event_tolerance: f64,
    ) -> Result<(SystemAutomaton, Vec<ModeId>), BuildError> {
        self.build(step, event_tolerance, true)
    }

    fn build(
        &self,
        step: f64,
        event_tolerance: f64,
        declare_invariants: bool,
    ) -> Result<(SystemAutomaton, Vec<ModeId>), BuildError> {
        let ids = self.mode_ids();
        let names = Names::new(&self.variables);
        let n = self.variables.len();
        let mut atoms = Atoms::default();
        // SpaceEx semantics asks the invariants, each jump's landing in its
        // target's and the guards to hold exactly; the automaton that runs
        // keeps them exact and lands each located event on the boundary it
        // crossed (`Ode::lands_on_boundary`), so both automata read the
        // same sets.
        let stays: Vec<Guard> = self
            .modes
            .iter()
            .map(|m| atoms.guard(&m.invariant, &names, n))
            .collect();
        // Where the system can be, for the verifier: each mode's invariant
        // and the discrete variables' bounds (which the verifier proves
        // every update keeps).
        let bounds = self
            .discrete
            .iter()
            .flat_map(|d| {
                let v = || Box::new(Expr::name(&self.variables[d.index]));
                [(Cmp::Ge, d.min), (Cmp::Le, d.max)]
                    .map(|(c, k)| Expr::new(ExprKind::Compare(c, v(), Box::new(Expr::num(k)))))
            })
            .reduce(|a, b| Expr::new(ExprKind::And(Box::new(a), Box::new(b))));
        let invariants: Vec<Guard> = self
            .modes
            .iter()
            .map(|m| match &bounds {
                Some(b) if declare_invariants => atoms.guard(
                    &Expr::new(ExprKind::And(
                        Box::new(m.invariant.clone()),
                        Box::new(b.clone()),
                    )),
                    &names,
                    n,
                ),
                _ => atoms.guard(&m.invariant, &names, n),
            })
            .collect();
        let guards: Vec<Guard> = self
            .edges
            .iter()
            .map(|e| {
                let guard = match self.landing(e) {
                    Some(landing) => {
                        Expr::new(ExprKind::And(Box::new(e.guard.clone()), Box::new(landing)))
                    }
                    None => e.guard.clone(),
                };
                atoms.guard(&guard, &names, n)
            })
            .collect();
        let relations: Vec<(&str, Guard)> = self
            .relations
            .iter()
            .map(|(name, e)| (name.as_str(), atoms.guard(e, &names, n)))
            .collect();
        let var_names: Vec<&str> = self.variables.iter().map(String::as_str).collect();
        let mut b = HybridAutomaton::builder(&self.name).variables(&var_names);
        b = match self.ending {
            Ending::Terminal => b,
            Ending::Forever => b.runs_forever(),
            Ending::Horizon { time } => b.horizon(time),
        };
        if self.time.zeno_intended {
            b = b.zeno_intended();
        }
        // The discrete variables, read from their slots of the state, with
        // the constants their bounds were written with already folded in.
        for d in &self.discrete {
            let name = &self.variables[d.index];
            let var = if d.integer {
                Var::int(name, d.min, d.max)
            } else {
                Var::real(name, d.min, d.max)
            };
            let k = d.index;
            b = b.var(
                var.initial(d.initial).meaning(&d.meaning),
                move |x: &Vec<f64>| x[k],
            );
        }
        // A comparison that reads discrete variables only.
        let is_discrete = |e: &Expr| {
            let mut any = false;
            let mut real = false;
            e.visit(&mut |x| {
                if let ExprKind::Name(v) = &x.kind
                    && let Some(i) = self.variables.iter().position(|w| w == v)
                {
                    if self.is_discrete(i) {
                        any = true;
                    } else {
                        real = true;
                    }
                }
            });
            any && !real
        };
        for (name, e) in atoms.defs {
            b = match AffineComparison::of(&e, &names, n) {
                Ok(Some(AffineComparison::Linear(c))) if is_discrete(&e) => b
                    .linear_atom(&name, None, c.a, c.cmp, c.b)
                    .also_var_atom(&e.to_string()),
                Ok(Some(AffineComparison::Linear(c))) => {
                    b.linear_atom(&name, None, c.a, c.cmp, c.b)
                }
                _ => {
                    let text = e.to_string();
                    match Program::compile(&e, &names) {
                        Ok(p) => b.atom(&name, None, &text, move |x: &Vec<f64>| p.holds(x)),
                        Err(err) => {
                            return Err(BuildError::BadOde {
                                mode: self.name.clone(),
                                reason: format!("condition `{text}`: {err}"),
                            });
                        }
                    }
                }
            };
        }
        for (i, (((m, id), stay), invariant)) in self
            .modes
            .iter()
            .zip(&ids)
            .zip(stays)
            .zip(invariants)
            .enumerate()
        {
            b = b.named(*id, &m.name);
            if self.terminal.contains(&i) {
                b = b.terminal(*id);
                continue;
            }
            b = match &m.flow {
                system::Flow::Urgent => b.mode(*id, |_: &mut Vec<f64>| Step::Advanced { dt: 0.0 }),
                system::Flow::Map { rows, period } => {
                    let affine: Option<Vec<crate::expr::Affine>> = rows
                        .iter()
                        .map(|r| crate::expr::Affine::of(r, &names, n).ok().flatten())
                        .collect();
                    match affine {
                        // The verifier reads an affine map (dwell measures).
                        Some(rows) => {
                            let (a, c): (Vec<Vec<f64>>, Vec<f64>) =
                                rows.into_iter().map(|r| (r.coeffs, r.constant)).unzip();
                            b.affine_mode(*id, a, c, *period)
                        }
                        None => {
                            let programs = compiled(rows, &names, &m.name)?;
                            let dt = *period;
                            b.mode(*id, move |x: &mut Vec<f64>| {
                                let next: Vec<f64> = programs.iter().map(|p| p.eval(x)).collect();
                                *x = next;
                                Step::Advanced { dt }
                            })
                        }
                    }
                }
                system::Flow::Ode(rates) => {
                    let programs = compiled(rates, &names, &m.name)?;
                    let mut ode = Ode::new(step, move |x: &[f64], dx: &mut [f64]| {
                        for (d, p) in dx.iter_mut().zip(&programs) {
                            *d = p.eval(x);
                        }
                    })
                    .event_tolerance(event_tolerance)
                    .lands_on_boundary();
                    // The verifier reads an affine ODE (dwell, deadlock, time
                    // progress); the run evaluates the same rates compiled.
                    let affine: Option<Vec<crate::expr::Affine>> = rates
                        .iter()
                        .map(|r| crate::expr::Affine::of(r, &names, n).ok().flatten())
                        .collect();
                    // A mode with free inputs runs them held at their
                    // values, which is not the flow the system has: the
                    // verifier is not told it is affine.
                    if let Some(rows) = affine
                        && rows.len() == n
                        && m.inputs.is_empty()
                    {
                        let (a, c): (Vec<Vec<f64>>, Vec<f64>) =
                            rows.into_iter().map(|r| (r.coeffs, r.constant)).unzip();
                        ode.affine = Some(crate::automaton::AffineFlow {
                            a,
                            b: c,
                            continuous: true,
                        });
                    }
                    b.ode_mode(*id, ode)
                }
            };
            if let Some(steps) = m.dwell_budget {
                b = b.dwell_budget(*id, steps);
            }
            if declare_invariants && invariant != Guard::True {
                b = b.invariant(*id, invariant);
            }
            if stay != Guard::True {
                b = b.stay(*id, stay);
            }
        }
        for &i in &self.initial {
            b = b.initial(ids[i]);
        }
        for &i in &self.time.stop_endings {
            b = b.stop_ending(ids[i]);
        }
        for (i, set) in &self.time.initial_sets {
            b = b.initial_set(ids[*i], set.clone());
        }

        for (name, holds) in relations {
            b = b.relation(name, holds);
        }
        for (e, guard) in self.edges.iter().zip(guards) {
            let reset = self.reset(e, &names)?;
            b = b.edge(
                Edge::new(&e.name, ids[e.source], ids[e.target])
                    .guard(guard)
                    .reset(reset)
                    .priority(e.priority),
            );
        }
        for e in &self.edges {
            let update: Vec<String> = e
                .reset
                .iter()
                .filter(|(i, _)| self.is_discrete(*i))
                .map(|(i, v)| format!("{} := {v}", self.variables[*i]))
                .collect();
            if !update.is_empty() {
                b = b.update(&e.name, &update.join("; "));
            }
        }
        for v in &self.variants {
            let edges: Vec<&str> = v.edges.iter().map(String::as_str).collect();
            b = b.variant(&v.name, &edges, Measure::expr(&v.measure).step(v.step));
        }
        for budget in &self.budgets {
            // An index with no edge gives a name no edge has: the builder
            // refuses it as an unknown edge.
            let edges: Vec<String> = budget
                .edges
                .iter()
                .map(|&i| {
                    self.edges
                        .get(i)
                        .map_or(format!("#{i}"), |e| e.name.clone())
                })
                .collect();
            let edges: Vec<&str> = edges.iter().map(String::as_str).collect();
            b = b.budget(&budget.name, &edges, budget.max);
        }
        Ok((b.build()?, ids))
    }

    /// Where edge `e` lands in its target's invariant, as a condition on
    /// the state before the jump (the invariant with the reset's right-hand
    /// sides substituted), when jumps need it and the target has one.
    fn landing(&self, e: &system::Edge) -> Option<Expr> {
        let inv = &self.modes[e.target].invariant;
        if !self.jumps_need_target_invariant || matches!(inv.kind, ExprKind::Bool(true)) {
            return None;
        }
        // A comparison that reads a variable a nondeterministic reset
        // chooses holds for some choice or none: it is left out (the
        // landing is over-approximated, never under).
        let chosen = |c: &Expr| {
            let mut reads = false;
            c.visit(&mut |x| {
                if let ExprKind::Name(n) = &x.kind {
                    reads |= e.ranges.iter().any(|(i, _, _)| self.variables[*i] == *n);
                }
            });
            reads
        };
        let inv = if e.ranges.is_empty() {
            inv.clone()
        } else {
            crate::expr::and_all(
                crate::expr::conjuncts(inv)
                    .into_iter()
                    .filter(|c| !chosen(c))
                    .cloned()
                    .collect(),
            )
        };
        if matches!(inv.kind, ExprKind::Bool(true)) {
            return None;
        }
        Some(inv.substitute(&|name: &str| {
            let i = self.variables.iter().position(|v| v == name)?;
            e.reset
                .iter()
                .find(|(j, _)| *j == i)
                .map(|(_, rhs)| rhs.clone())
        }))
    }

    fn reset(&self, e: &system::Edge, names: &Names) -> Result<Reset<Vec<f64>>, BuildError> {
        if e.reset.is_empty() && e.ranges.is_empty() {
            return Ok(Reset::identity());
        }
        let text = e
            .reset
            .iter()
            .map(|(i, v)| format!("{} := {v}", self.variables[*i]))
            .chain(
                e.ranges
                    .iter()
                    .map(|(i, lo, hi)| format!("{} := any in [{lo}, {hi}]", self.variables[*i])),
            )
            .collect::<Vec<_>>()
            .join(", ");
        let bad = |err: crate::expr::CompileError| BuildError::BadOde {
            mode: self.modes[e.source].name.clone(),
            reason: format!("reset of edge `{}`: {err}", e.name),
        };
        let programs: Vec<(usize, Program)> = e
            .reset
            .iter()
            .map(|(i, v)| Program::compile(v, names).map(|p| (*i, p)))
            .collect::<Result<_, _>>()
            .map_err(bad)?;
        if !e.ranges.is_empty() {
            // A run chooses each nondeterministic value uniformly in its
            // bounds (SplitMix64 from a fixed seed, a new draw per jump);
            // the verifier reads those rows as not affine.
            let ranges: Vec<(usize, Program, Program)> = e
                .ranges
                .iter()
                .map(|(i, lo, hi)| {
                    Ok((
                        *i,
                        Program::compile(lo, names)?,
                        Program::compile(hi, names)?,
                    ))
                })
                .collect::<Result<_, crate::expr::CompileError>>()
                .map_err(bad)?;
            let n = self.variables.len();
            let mut rows = AffineMap::identity(n).rows().to_vec();
            let mut offset = vec![0.0; n];
            let mut known = vec![true; n];
            for (i, v) in &e.reset {
                match crate::expr::Affine::of(v, names, n) {
                    Ok(Some(a)) => {
                        rows[*i] = a.coeffs;
                        offset[*i] = a.constant;
                    }
                    _ => known[*i] = false,
                }
            }
            for (i, _, _) in &e.ranges {
                known[*i] = false;
            }
            let draws = std::sync::atomic::AtomicU64::new(0x5EED_5EED);
            return Ok(Reset::partly_affine(
                &text,
                AffineMap::new(rows, offset),
                known,
                move |x: &mut Vec<f64>| {
                    let before = x.clone();
                    for (i, p) in &programs {
                        x[*i] = p.eval(&before);
                    }
                    for (i, lo, hi) in &ranges {
                        let (a, b) = (lo.eval(&before), hi.eval(&before));
                        let k = draws
                            .fetch_add(0x9E37_79B9_7F4A_7C15, std::sync::atomic::Ordering::Relaxed);
                        let u = super::simulate::unit_draw(k);
                        x[*i] = if a < b { a + (b - a) * u } else { a };
                    }
                },
            ));
        }
        // The assignments whose right-hand side is affine in the variables
        // are rows of an affine map, for the verifier; the reset computes
        // them from those rows, so that what is checked is what runs. An
        // unassigned variable keeps its value (an identity row).
        let n = self.variables.len();
        let mut rows = AffineMap::identity(n).rows().to_vec();
        let mut offset = vec![0.0; n];
        let mut known = vec![true; n];
        for (i, v) in &e.reset {
            match crate::expr::Affine::of(v, names, n) {
                Ok(Some(a)) => {
                    rows[*i] = a.coeffs;
                    offset[*i] = a.constant;
                }
                _ => known[*i] = false,
            }
        }
        let map = AffineMap::new(rows, offset);
        if known.iter().all(|&k| k) {
            return Ok(Reset::affine(map).named(&text));
        }
        let rows_map = map.clone();
        let known_rows = known.clone();
        // All right-hand sides read the state before the jump.
        Ok(Reset::partly_affine(
            &text,
            map,
            known,
            move |x: &mut Vec<f64>| {
                let values: Vec<f64> = programs
                    .iter()
                    .map(|(i, p)| {
                        if known_rows[*i] {
                            rows_map.apply_row(*i, x)
                        } else {
                            p.eval(x)
                        }
                    })
                    .collect();
                for ((i, _), v) in programs.iter().zip(values) {
                    x[*i] = v;
                }
            },
        ))
    }
}

/// The right-hand sides of mode `mode`, compiled.
fn compiled(exprs: &[Expr], names: &Names, mode: &str) -> Result<Vec<Program>, BuildError> {
    exprs
        .iter()
        .map(|r| Program::compile(r, names))
        .collect::<Result<_, _>>()
        .map_err(|e| BuildError::BadOde {
            mode: mode.to_string(),
            reason: e.to_string(),
        })
}

/// The atoms of the guards and invariants: one per distinct comparison.
#[derive(Default)]
struct Atoms {
    by_text: BTreeMap<String, String>,
    defs: Vec<(String, Expr)>,
}

impl Atoms {
    /// The guard of condition `e`, registering its comparisons as atoms.
    fn guard(&mut self, e: &Expr, names: &Names, n: usize) -> Guard {
        let r: Result<Guard, ()> = e.skeleton(&mut |leaf| {
            Ok(match AffineComparison::of(leaf, names, n) {
                Ok(Some(AffineComparison::Constant(true))) => Guard::True,
                Ok(Some(AffineComparison::Constant(false))) => Guard::False,
                _ => {
                    let text = leaf.to_string();
                    let next = format!("c{}", self.defs.len());
                    let name = self.by_text.entry(text).or_insert_with(|| {
                        self.defs.push((next.clone(), leaf.clone()));
                        next
                    });
                    Guard::atom(name)
                }
            })
        });
        r.unwrap_or(Guard::False)
    }
}
