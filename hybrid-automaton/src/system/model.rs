//! A system with the question asked of it: the problem (initial and
//! forbidden regions, horizon, jump bound, output variables) and the
//! decisions its authors took.

use super::{ModeId, System, SystemAutomaton};
use crate::automaton::{Cmp, LinearConstraint};
use crate::expr::{AffineComparison, ExprKind, Names, conjuncts};
use std::collections::BTreeMap;

/// An SX model imported: its system as one automaton with parsed
/// expressions, and the analysis its `.cfg` asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The system.
    pub system: System,
    /// The `.cfg`'s initial and forbidden sets, horizon, jump bound and
    /// output variables.
    pub problem: Problem,
    /// A model file's `[[decision]]`s: the holes of its source it fills and
    /// the additions of its authors (none in an SX import).
    pub decisions: Vec<Decision>,
}

impl Model {
    /// The system's automaton to verify
    /// ([`System::automaton_to_verify`]), with the analysis's initial
    /// regions declared as the initial modes' initial sets
    /// ([`Builder::initial_set`](crate::automaton::Builder::initial_set)).
    ///
    /// # Errors
    ///
    /// The [`BuildError`](crate::automaton::BuildError) of the system's
    /// automaton.
    pub fn automaton_to_verify(
        &self,
        step: f64,
        event_tolerance: f64,
    ) -> Result<(SystemAutomaton, Vec<ModeId>), crate::automaton::BuildError> {
        let mut system = self.system.clone();
        system.time.initial_sets = self
            .problem
            .initial
            .iter()
            .flat_map(|r| r.modes.iter().map(|&m| (m, r.constraints.clone())))
            .collect();
        system.automaton_to_verify(step, event_tolerance)
    }
}

/// One `[[decision]]` of a model file or a bound model file: a hole of
/// the model's source (a paper) and how it was filled, or an addition of
/// the model's authors.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[non_exhaustive]
pub struct Decision {
    /// What the source leaves open.
    pub hole: String,
    /// What was chosen.
    pub choice: String,
    /// Why, in one line.
    pub reason: String,
    /// The semantics it applies to (empty when the file does not say).
    pub applies_to: Vec<String>,
    /// `true` for something the source does not have, `false` for filling
    /// a hole it leaves.
    pub addition: bool,
}

/// A set of states: a set of modes, and a convex polyhedron (the
/// conjunction of `constraints`) over the variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The modes, by index, ascending.
    pub modes: Vec<usize>,
    /// Linear constraints over the variables (in the system's order).
    pub constraints: Vec<LinearConstraint>,
}

impl Region {
    /// The box the constraints give over `n` variables: for each variable
    /// its lower and upper bound (infinite where none is given). `Err`
    /// with the number of variables of the first constraint that bounds
    /// more than one.
    pub fn bounds(&self, n: usize) -> Result<(Vec<f64>, Vec<f64>), usize> {
        let mut lo = vec![f64::NEG_INFINITY; n];
        let mut hi = vec![f64::INFINITY; n];
        for c in &self.constraints {
            let nz: Vec<usize> = (0..n).filter(|&i| c.a[i] != 0.0).collect();
            let [i] = nz.as_slice() else {
                return Err(nz.len());
            };
            let v = c.b / c.a[*i];
            let flip = c.a[*i] < 0.0;
            match (c.cmp, flip) {
                (Cmp::Eq, _) => {
                    lo[*i] = lo[*i].max(v);
                    hi[*i] = hi[*i].min(v);
                }
                (Cmp::Le | Cmp::Lt, false) | (Cmp::Ge | Cmp::Gt, true) => hi[*i] = hi[*i].min(v),
                (Cmp::Ge | Cmp::Gt, false) | (Cmp::Le | Cmp::Lt, true) => lo[*i] = lo[*i].max(v),
            }
        }
        Ok((lo, hi))
    }
}

/// The analysis the `.cfg` asks for, over a system's modes and variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The initial states, a union of regions. Without `initially`: one
    /// region of every mode and no constraint.
    pub initial: Vec<Region>,
    /// The forbidden states, a union of regions (empty without
    /// `forbidden`).
    pub forbidden: Vec<Region>,
    /// `time-horizon`.
    pub time_horizon: Option<f64>,
    /// `sampling-time`.
    pub sampling_time: Option<f64>,
    /// `iter-max` (`None`: not given, or `-1`).
    pub iter_max: Option<u64>,
    /// `output-variables`, by index; every variable when not given.
    pub output_variables: Vec<usize>,
    /// Options and attributes read but not used, each once, in the order
    /// met (`.cfg` options first).
    pub ignored: Vec<String>,
}

impl Model {
    /// A box to draw states from when the verifier searches for concrete
    /// witnesses: per variable, the hull of the numbers that bound it alone
    /// in the initial set, the invariants, the guards and the forbidden set
    /// (`x <= 10`, `-2 * v > 3`), widened on each side by half its width and
    /// at least 1; `[-10, 10]` for a variable nothing bounds; the declared
    /// bounds of a discrete variable. A heuristic: it says where to look,
    /// and a state found outside it would witness as well.
    pub fn search_box(&self) -> Vec<(f64, f64)> {
        let sys = &self.system;
        let n = sys.variables.len();
        let names = Names::new(&sys.variables);
        let mut marks: Vec<Vec<f64>> = vec![Vec::new(); n];
        let mut mark = |c: &LinearConstraint| {
            let nz: Vec<usize> = (0..n).filter(|&i| c.a[i] != 0.0).collect();
            if let [i] = nz.as_slice() {
                let v = c.b / c.a[*i];
                if v.is_finite() {
                    marks[*i].push(v);
                }
            }
        };
        for r in self.problem.initial.iter().chain(&self.problem.forbidden) {
            r.constraints.iter().for_each(&mut mark);
        }
        let conditions = sys
            .modes
            .iter()
            .map(|m| &m.invariant)
            .chain(sys.edges.iter().map(|e| &e.guard));
        for e in conditions {
            e.visit(&mut |x| {
                if matches!(x.kind, ExprKind::Compare(..))
                    && let Ok(Some(AffineComparison::Linear(c))) =
                        AffineComparison::of(x, &names, n)
                {
                    mark(&c);
                }
            });
        }
        let mut out: Vec<(f64, f64)> = marks
            .iter()
            .map(|m| {
                let lo = m.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if lo > hi {
                    return (-10.0, 10.0);
                }
                let pad = (0.5 * (hi - lo)).max(1.0);
                (lo - pad, hi + pad)
            })
            .collect();
        for d in &sys.discrete {
            out[d.index] = (d.min, d.max);
        }
        out
    }
}

impl Model {
    /// The bounds of the free inputs of mode `mode`
    /// ([`Mode::inputs`](super::Mode::inputs)): for each, `(variable, lo, hi)` from the
    /// comparisons of the mode's invariant that bound it alone; where the
    /// invariant leaves a side open, the hull of the initial regions' bounds
    /// on it (SpaceEx models often bound an input only in `initially`; see
    /// `docs/design/sx.md`); infinite where neither bounds it.
    pub fn input_bounds(&self, mode: usize) -> Vec<(usize, f64, f64)> {
        let sys = &self.system;
        let n = sys.variables.len();
        let names = Names::new(&sys.variables);
        let m = &sys.modes[mode];
        let mut lo = vec![f64::NEG_INFINITY; n];
        let mut hi = vec![f64::INFINITY; n];
        for c in conjuncts(&m.invariant) {
            if let Ok(Some(AffineComparison::Linear(l))) = AffineComparison::of(c, &names, n) {
                let r = Region {
                    modes: Vec::new(),
                    constraints: vec![l],
                };
                if let Ok((a, b)) = r.bounds(n) {
                    for i in 0..n {
                        lo[i] = lo[i].max(a[i]);
                        hi[i] = hi[i].min(b[i]);
                    }
                }
            }
        }
        let mut init_lo = vec![f64::INFINITY; n];
        let mut init_hi = vec![f64::NEG_INFINITY; n];
        for r in &self.problem.initial {
            let single = Region {
                modes: Vec::new(),
                constraints: r
                    .constraints
                    .iter()
                    .filter(|c| c.a.iter().filter(|&&x| x != 0.0).count() == 1)
                    .cloned()
                    .collect(),
            };
            if let Ok((a, b)) = single.bounds(n) {
                for i in 0..n {
                    init_lo[i] = init_lo[i].min(a[i]);
                    init_hi[i] = init_hi[i].max(b[i]);
                }
            }
        }
        m.inputs
            .iter()
            .map(|&i| {
                let l = if lo[i].is_finite() { lo[i] } else { init_lo[i] };
                let h = if hi[i].is_finite() { hi[i] } else { init_hi[i] };
                let l = if l.is_finite() {
                    l + 0.0
                } else {
                    f64::NEG_INFINITY
                };
                let h = if h.is_finite() {
                    h + 0.0
                } else {
                    f64::INFINITY
                };
                (i, l, h)
            })
            .collect()
    }

    /// What the analyses do with the free inputs and nondeterministic
    /// resets of the system, one `note:` line each (none without them).
    pub fn notes(&self) -> Vec<String> {
        let sys = &self.system;
        let mut out = Vec::new();
        let mut by_var: BTreeMap<usize, (Vec<&str>, f64, f64)> = BTreeMap::new();
        for (k, m) in sys.modes.iter().enumerate() {
            for (i, lo, hi) in self.input_bounds(k) {
                let e = by_var.entry(i).or_insert((Vec::new(), lo, hi));
                e.0.push(&m.name);
                e.1 = e.1.min(lo);
                e.2 = e.2.max(hi);
            }
        }
        for (i, (modes, lo, hi)) in by_var {
            out.push(format!(
                "note: `{}` has no flow in {} (a free input, bounded in [{lo}, {hi}]): simulate \
                 holds it at the value each run starts with (drawn in the initial set), verify \
                 takes it as any value, reach as any signal within the bounds",
                sys.variables[i],
                if modes.len() == sys.modes.len() {
                    "any mode".to_string()
                } else {
                    format!("mode {}", modes.join(", "))
                }
            ));
        }
        let ranged: Vec<&str> = sys
            .edges
            .iter()
            .filter(|e| !e.ranges.is_empty())
            .map(|e| e.name.as_str())
            .collect();
        if !ranged.is_empty() {
            out.push(format!(
                "note: edges {} reset nondeterministically: simulate draws each value uniformly \
                 in its bounds (seeded), verify reads those rows as not affine, reach takes \
                 the whole range",
                ranged.join(", ")
            ));
        }
        out
    }
}
