//! The discrete part of a model: declared variables (counters such as
//! targets left), the affine updates edges apply to them, atoms defined
//! over them, variants measured on them, and how long a mode may dwell.
//!
//! Semantics. The variables are part of the state `X`: the user's code
//! keeps them, and each one is read through a function given at
//! declaration. Flows leave them unchanged; a jump along an edge sets them
//! to the edge's declared update of their values before the jump (a
//! variable the update does not assign keeps its value). The model states
//! this; the executor's monitor checks it at every jump, and the verifier
//! reasons on it: with affine updates and bounds, it decides by LP whether a
//! measure decreases along an edge, and whether the bounds hold.
//!
//! ```
//! use hybrid_automaton::automaton::*;
//!
//! // Count down from 3; the counter lives in the state and is read back.
//! let h: HybridAutomaton<&str, i64> = HybridAutomaton::builder("countdown")
//!     .mode("tick", |_: &mut i64| Step::Advanced { dt: 1.0 })
//!     .terminal("done")
//!     .initial("tick")
//!     .var(Var::int("n", 0, 3).initial(3), |x: &i64| *x as f64)
//!     .var_atom("MORE", "n >= 1")
//!     .edge(Edge::new("dec", "tick", "tick").guard(Guard::atom("MORE")).reset(Reset::new("n := n - 1", |x: &mut i64| *x -= 1)))
//!     .edge(Edge::new("end", "tick", "done").guard(Guard::parse("!MORE").unwrap()))
//!     .update("dec", "n := n - 1")
//!     .variant("n", &["dec"], Measure::expr("n"))
//!     .build()
//!     .unwrap();
//! let run = Executor::new(&h).monitor(true).run("tick", 3, |x| *x);
//! assert_eq!(run.termination, Termination::Terminal("done"));
//! assert_eq!(run.count("dec"), Some(3));
//! ```

use super::affine::{
    Affine, DiscreteConstraint, ExprError, Name, parse_affine, parse_assignments, parse_constraint,
};
use super::atom::RealVector;
use super::builder::Builder;
use super::error::BuildError;
use super::flow::{Ode, Step};
use super::guard::is_identifier;
use super::model::{HybridAutomaton, Mode};
use super::records::{AtomRec, AtomSem};
use petgraph::graph::NodeIndex;
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::sync::Arc;

/// Whether a variable takes integer or real values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VarKind {
    /// Integers (counters). Strict comparisons tighten by 1 in the verifier.
    Int,
    /// Reals.
    Real,
}

impl fmt::Display for VarKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VarKind::Int => "int",
            VarKind::Real => "real",
        })
    }
}

/// A number, or an expression over named constants resolved at build time
/// (`"targets"`, `"max_bends - 1"`).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number.
    Number(f64),
    /// An expression over [`Builder::constant`]s.
    Expr(String),
}

impl From<f64> for Value {
    fn from(v: f64) -> Value {
        Value::Number(v)
    }
}
impl From<i64> for Value {
    fn from(v: i64) -> Value {
        Value::Number(v as f64)
    }
}
impl From<i32> for Value {
    fn from(v: i32) -> Value {
        Value::Number(v as f64)
    }
}
impl From<u32> for Value {
    fn from(v: u32) -> Value {
        Value::Number(v as f64)
    }
}
impl From<u64> for Value {
    fn from(v: u64) -> Value {
        Value::Number(v as f64)
    }
}
impl From<&str> for Value {
    fn from(v: &str) -> Value {
        Value::Expr(v.to_string())
    }
}
impl From<String> for Value {
    fn from(v: String) -> Value {
        Value::Expr(v)
    }
}

/// The declaration of a discrete variable: name, kind, bounds, initial
/// values (all of the bounds unless given) and meaning.
#[derive(Debug, Clone, PartialEq)]
#[must_use]
pub struct Var {
    name: String,
    kind: VarKind,
    lo: Value,
    hi: Value,
    initial: Option<(Value, Value)>,
    meaning: String,
}

impl Var {
    /// An integer variable in `[lo, hi]`.
    pub fn int(name: &str, lo: impl Into<Value>, hi: impl Into<Value>) -> Var {
        Var::new(name, VarKind::Int, lo.into(), hi.into())
    }

    /// A real variable in `[lo, hi]` (infinite bounds allowed).
    pub fn real(name: &str, lo: impl Into<Value>, hi: impl Into<Value>) -> Var {
        Var::new(name, VarKind::Real, lo.into(), hi.into())
    }

    fn new(name: &str, kind: VarKind, lo: Value, hi: Value) -> Var {
        Var {
            name: name.to_string(),
            kind,
            lo,
            hi,
            initial: None,
            meaning: String::new(),
        }
    }

    /// Its value at the start of every run.
    pub fn initial(self, v: impl Into<Value>) -> Var {
        let v = v.into();
        Var {
            initial: Some((v.clone(), v)),
            ..self
        }
    }

    /// Its value at the start of a run lies in `[lo, hi]`.
    pub fn initial_range(self, lo: impl Into<Value>, hi: impl Into<Value>) -> Var {
        Var {
            initial: Some((lo.into(), hi.into())),
            ..self
        }
    }

    /// What it counts, in words.
    pub fn meaning(self, text: &str) -> Var {
        Var {
            meaning: text.to_string(),
            ..self
        }
    }
}

type ReadFn<X> = Arc<dyn Fn(&X) -> f64 + Send + Sync>;

/// A measure of a variant: an expression over the declared variables (which
/// the verifier can prove), or a function of the state (which only the
/// monitor can check).
pub struct Measure<X> {
    kind: MeasureKind<X>,
}

enum MeasureKind<X> {
    Opaque(ReadFn<X>),
    Expr { text: String, step: f64 },
}

impl<X> Measure<X> {
    /// The affine expression `text` over the declared variables, which each
    /// of the variant's edges must decrease by at least 1 (see
    /// [`Measure::step`]).
    pub fn expr(text: &str) -> Measure<X> {
        Measure {
            kind: MeasureKind::Expr {
                text: text.to_string(),
                step: 1.0,
            },
        }
    }

    /// The least decrease per traversal of an edge of the variant (default
    /// 1; must be positive). Only for [`Measure::expr`].
    #[must_use]
    pub fn step(self, step: f64) -> Measure<X> {
        match self.kind {
            MeasureKind::Expr { text, .. } => Measure {
                kind: MeasureKind::Expr { text, step },
            },
            opaque => Measure { kind: opaque },
        }
    }

    /// A function of the state: checked by the monitor only, so a livelock
    /// resolved by it is at most unverified.
    pub fn opaque(f: impl Fn(&X) -> f64 + Send + Sync + 'static) -> Measure<X> {
        Measure {
            kind: MeasureKind::Opaque(Arc::new(f)),
        }
    }
}

/// What [`Builder::variant`] accepts as a measure: a [`Measure`], or a
/// closure `Fn(&X) -> f64` (an opaque measure).
pub trait IntoMeasure<X> {
    /// The measure.
    fn into_measure(self) -> Measure<X>;
}

impl<X> IntoMeasure<X> for Measure<X> {
    fn into_measure(self) -> Measure<X> {
        self
    }
}

impl<X, F: Fn(&X) -> f64 + Send + Sync + 'static> IntoMeasure<X> for F {
    fn into_measure(self) -> Measure<X> {
        Measure::opaque(self)
    }
}

/// A variant's measure after build.
pub(crate) enum VariantMeasure<X> {
    Opaque(ReadFn<X>),
    Affine {
        expr: Affine,
        text: String,
        step: f64,
    },
}

/// How long a mode may stay (flow without jumping) in one visit.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Dwell {
    /// Nothing declared: the verifier reports whether the mode can stay
    /// for ever.
    Undeclared,
    /// At most `max_steps` flow steps per visit; a run that would stay
    /// longer stops with `Termination::DwellBudget`.
    Budget {
        /// Flow steps per visit.
        max_steps: u64,
    },
    /// `c · x` (on the state's reals) decreases by at least `rate` per unit
    /// of time (ODE modes) or per step (discrete modes) wherever the mode
    /// stays; the verifier proves it from the mode's affine flow.
    Measure {
        /// Coefficients on the state's reals.
        c: Vec<f64>,
        /// Least decrease per unit of time or per step.
        rate: f64,
    },
}

/// A flow declared affine: `x' = A x + b` per step (discrete) or
/// `dx/dt = A x + b` (ODE), on the state's reals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AffineFlow {
    /// `A`, row by row.
    pub a: Vec<Vec<f64>>,
    /// `b`.
    pub b: Vec<f64>,
    /// `true` for an ODE, `false` for a discrete-time map.
    pub continuous: bool,
}

impl AffineFlow {
    fn problem(&self) -> Option<String> {
        let n = self.b.len();
        if self.a.len() != n || self.a.iter().any(|r| r.len() != n) {
            return Some(format!("A must be {n} x {n} to match b"));
        }
        if self
            .a
            .iter()
            .flatten()
            .chain(&self.b)
            .any(|v| !v.is_finite())
        {
            return Some("A and b must be finite".into());
        }
        None
    }
}

/// One declared variable after build.
pub(crate) struct VarRec<X> {
    pub(crate) name: String,
    pub(crate) kind: VarKind,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) init: [f64; 2],
    pub(crate) meaning: String,
    pub(crate) read: ReadFn<X>,
}

/// A read-only view of a declared variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarView<'a> {
    /// Its index (declaration order), as used in [`Affine`] terms.
    pub index: usize,
    /// Its name.
    pub name: &'a str,
    /// Integer or real.
    pub kind: VarKind,
    /// `[lo, hi]`.
    pub bounds: [f64; 2],
    /// The range of its value at the start of a run.
    pub initial: [f64; 2],
    /// What it counts.
    pub meaning: &'a str,
}

/// The discrete part of a built automaton.
pub(crate) struct Discrete<X> {
    pub(crate) vars: Vec<VarRec<X>>,
    pub(crate) names: Vec<String>,
    /// Atoms defined over the variables, by atom index.
    pub(crate) atoms: BTreeMap<u32, DiscreteConstraint>,
    /// Per edge id: the assignments of its update, sorted by variable.
    pub(crate) updates: Vec<Vec<(usize, Affine)>>,
    /// Per node index.
    pub(crate) dwell: Vec<Dwell>,
    /// Per node index.
    pub(crate) flows: Vec<Option<AffineFlow>>,
    constants: Vec<(String, f64)>,
}

impl<X> Discrete<X> {
    fn resolver(&self) -> impl Fn(&str) -> Option<Name> + '_ {
        |n: &str| {
            if let Some(i) = self.names.iter().position(|v| v == n) {
                Some(Name::Var(i))
            } else {
                self.constants
                    .iter()
                    .find(|c| c.0 == n)
                    .map(|c| Name::Const(c.1))
            }
        }
    }

    /// Reads every variable of `x` into `out`.
    pub(crate) fn read_into(&self, x: &X, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.vars.iter().map(|v| (v.read)(x)));
    }

    /// The values after edge `e`'s update of `v`.
    pub(crate) fn apply(&self, e: u32, v: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(v);
        for (i, a) in &self.updates[e as usize] {
            out[*i] = a.eval(v);
        }
    }
}

/// Declarations collected by the builder, resolved by `build`.
pub(crate) struct DiscreteDecl<Q, X> {
    vars: Vec<(Var, ReadFn<X>)>,
    constants: Vec<(String, f64)>,
    var_atoms: Vec<(usize, String)>,
    updates: Vec<(String, String)>,
    dwell: Vec<(Q, Dwell)>,
    flows: Vec<(Q, AffineFlow)>,
}

impl<Q, X> Default for DiscreteDecl<Q, X> {
    fn default() -> Self {
        DiscreteDecl {
            vars: Vec::new(),
            constants: Vec::new(),
            var_atoms: Vec::new(),
            updates: Vec::new(),
            dwell: Vec::new(),
            flows: Vec::new(),
        }
    }
}

fn declaration(place: impl Into<String>, message: impl Into<String>) -> BuildError {
    BuildError::Declaration {
        place: place.into(),
        message: message.into(),
    }
}

fn expr_error(place: &str, text: &str, e: ExprError) -> BuildError {
    declaration(place, format!("`{text}`: {e}"))
}

impl<Q: Mode, X: 'static> DiscreteDecl<Q, X> {
    /// Resolves every declaration: variables, then atoms over them (whose
    /// placeholder semantics in `atoms` are replaced), updates per edge,
    /// dwell bounds and affine flows per mode.
    pub(crate) fn resolve(
        self,
        atoms: &mut [AtomRec<X>],
        labels: &HashMap<String, u32>,
        edges: usize,
        node_of: &BTreeMap<Q, NodeIndex>,
        terminal: &dyn Fn(NodeIndex) -> bool,
        name: &dyn Fn(Q) -> String,
    ) -> Result<Discrete<X>, BuildError> {
        let mut d = Discrete {
            vars: Vec::new(),
            names: Vec::new(),
            atoms: BTreeMap::new(),
            updates: vec![Vec::new(); edges],
            dwell: vec![Dwell::Undeclared; node_of.len()],
            flows: vec![None; node_of.len()],
            constants: Vec::new(),
        };
        for (name, v) in self.constants {
            if !is_identifier(&name) {
                return Err(declaration(
                    format!("constant `{name}`"),
                    "not an identifier",
                ));
            }
            if d.constants.iter().any(|c| c.0 == name) {
                return Err(BuildError::DuplicateName {
                    kind: "constant",
                    name,
                });
            }
            if !v.is_finite() {
                return Err(declaration(format!("constant `{name}`"), "not finite"));
            }
            d.constants.push((name, v));
        }
        for (var, _) in &self.vars {
            if !is_identifier(&var.name) {
                return Err(declaration(
                    format!("variable `{}`", var.name),
                    "not an identifier",
                ));
            }
            if d.names.contains(&var.name) || d.constants.iter().any(|c| c.0 == var.name) {
                return Err(BuildError::DuplicateName {
                    kind: "variable",
                    name: var.name.clone(),
                });
            }
            d.names.push(var.name.clone());
        }
        for (var, read) in self.vars {
            let place = format!("variable `{}`", var.name);
            let value = |v: &Value, what: &str| -> Result<f64, BuildError> {
                let x = match v {
                    Value::Number(x) => *x,
                    Value::Expr(t) => {
                        let resolve = |n: &str| {
                            d.constants
                                .iter()
                                .find(|c| c.0 == n)
                                .map(|c| Name::Const(c.1))
                        };
                        let a = parse_affine(t, &resolve)
                            .map_err(|e| expr_error(&format!("{place}, {what}"), t, e))?;
                        a.constant
                    }
                };
                if x.is_nan() {
                    return Err(declaration(&place, format!("{what} is NaN")));
                }
                if var.kind == VarKind::Int && x.is_finite() && x.fract() != 0.0 {
                    return Err(declaration(&place, format!("{what} {x} is not an integer")));
                }
                Ok(x)
            };
            let lo = value(&var.lo, "lower bound")?;
            let hi = value(&var.hi, "upper bound")?;
            if lo > hi {
                return Err(declaration(
                    &place,
                    format!("bounds [{lo}, {hi}] are empty"),
                ));
            }
            let init = match &var.initial {
                None => [lo, hi],
                Some((a, b)) => [value(a, "initial value")?, value(b, "initial value")?],
            };
            if init[0] > init[1] || init[0] < lo || init[1] > hi {
                return Err(declaration(
                    &place,
                    format!(
                        "initial range [{}, {}] is not inside the bounds [{lo}, {hi}]",
                        init[0], init[1]
                    ),
                ));
            }
            d.vars.push(VarRec {
                name: var.name,
                kind: var.kind,
                lo,
                hi,
                init,
                meaning: var.meaning,
                read,
            });
        }
        for (atom, text) in self.var_atoms {
            let place = format!("atom `{}`", atoms[atom].name);
            let c =
                parse_constraint(&text, &d.resolver()).map_err(|e| expr_error(&place, &text, e))?;
            let reads: Vec<(ReadFn<X>, f64)> = c
                .expr
                .terms
                .iter()
                .map(|&(i, k)| (d.vars[i].read.clone(), k))
                .collect();
            let (k0, cmp) = (c.expr.constant, c.cmp);
            // A linear atom stays linear: its variables are reals of the
            // state too, and the guard checks' LP reads it.
            if !matches!(atoms[atom].sem, AtomSem::Linear(_)) {
                atoms[atom].sem = AtomSem::Opaque(Arc::new(move |x: &X| {
                    let l = k0 + reads.iter().map(|(r, k)| k * r(x)).sum::<f64>();
                    super::affine::cmp_zero(l, cmp, k0)
                }));
            }
            if atoms[atom].meaning.is_empty() {
                atoms[atom].meaning = c.text.clone();
            }
            d.atoms.insert(atom as u32, c);
        }
        for (label, text) in self.updates {
            let place = format!("update of edge `{label}`");
            let e = *labels.get(&label).ok_or_else(|| BuildError::UnknownEdge {
                label: label.clone(),
                place: "an update".to_string(),
            })?;
            if !d.updates[e as usize].is_empty() {
                return Err(declaration(&place, "declared twice"));
            }
            let a = parse_assignments(&text, &d.resolver())
                .map_err(|err| expr_error(&place, &text, err))?;
            d.updates[e as usize] = a;
        }
        for (q, dwell) in self.dwell {
            let place = format!("dwell bound of mode `{}`", name(q));
            let n = *node_of.get(&q).ok_or_else(|| BuildError::UnknownMode {
                mode: name(q),
                place: "in a dwell bound".to_string(),
            })?;
            if terminal(n) {
                return Err(declaration(&place, "a terminal mode does not flow"));
            }
            if d.dwell[n.index()] != Dwell::Undeclared {
                return Err(declaration(&place, "declared twice"));
            }
            if let Dwell::Measure { c, rate } = &dwell
                && !(rate.is_finite() && *rate > 0.0 && c.iter().all(|v| v.is_finite()))
            {
                return Err(declaration(
                    &place,
                    "the rate must be finite and positive, the coefficients finite",
                ));
            }
            d.dwell[n.index()] = dwell;
        }
        for (q, flow) in self.flows {
            let n = node_of[&q];
            if let Some(p) = flow.problem() {
                return Err(declaration(format!("affine flow of mode `{}`", name(q)), p));
            }
            d.flows[n.index()] = Some(flow);
        }
        for (n, dwell) in d.dwell.iter().enumerate() {
            if let (Dwell::Measure { c, .. }, Some(f)) = (dwell, &d.flows[n])
                && c.len() != f.b.len()
            {
                return Err(declaration(
                    "a dwell measure",
                    format!("{} coefficients for a flow on {} reals", c.len(), f.b.len()),
                ));
            }
        }
        Ok(d)
    }

    /// Resolves a variant's measure.
    pub(crate) fn measure(
        d: &Discrete<X>,
        m: Measure<X>,
        place: &str,
    ) -> Result<VariantMeasure<X>, BuildError> {
        match m.kind {
            MeasureKind::Opaque(f) => Ok(VariantMeasure::Opaque(f)),
            MeasureKind::Expr { text, step } => {
                if !(step.is_finite() && step > 0.0) {
                    return Err(declaration(place, format!("step {step} is not positive")));
                }
                let expr =
                    parse_affine(&text, &d.resolver()).map_err(|e| expr_error(place, &text, e))?;
                Ok(VariantMeasure::Affine { expr, text, step })
            }
        }
    }
}

impl<Q: Mode, X: 'static> Builder<Q, X> {
    /// A named constant for the discrete expressions (bounds, updates,
    /// atoms over variables, measures): `max_bends`, `targets`.
    pub fn constant(mut self, name: &str, value: f64) -> Self {
        self.discrete.constants.push((name.to_string(), value));
        self
    }

    /// A discrete variable, kept by the state and read by `read`. Flows
    /// must leave it unchanged; edges change it by their declared
    /// [`update`](Builder::update) (the monitor checks both).
    pub fn var(mut self, var: Var, read: impl Fn(&X) -> f64 + Send + Sync + 'static) -> Self {
        self.discrete.vars.push((var, Arc::new(read)));
        self
    }

    /// An atom defined by a comparison over the declared variables
    /// (`"targets_left >= 1"`): evaluated on the values read from the
    /// state, and known exactly to the verifier.
    pub fn var_atom(mut self, name: &str, constraint: &str) -> Self {
        self.discrete
            .var_atoms
            .push((self.atoms.len(), constraint.to_string()));
        self.atoms.push(AtomRec {
            name: name.to_string(),
            reference: None,
            meaning: String::new(),
            sem: AtomSem::Opaque(Arc::new(|_: &X| false)),
        });
        self
    }

    /// Declares the last atom added (a [`Builder::linear_atom`] over reals
    /// that are also declared variables, as a model file keeps its
    /// counters) to be `constraint` over the declared variables as well:
    /// linear for the guard checks, exact for the termination analysis.
    pub(crate) fn also_var_atom(mut self, constraint: &str) -> Self {
        let last = self.atoms.len() - 1;
        self.discrete.var_atoms.push((last, constraint.to_string()));
        self
    }

    /// The update the edge labelled `edge` applies to the declared
    /// variables: `"targets_left := targets_left - 1; bends_left :=
    /// max_bends"`, affine right-hand sides read before the update.
    pub fn update(mut self, edge: &str, assignments: &str) -> Self {
        self.discrete
            .updates
            .push((edge.to_string(), assignments.to_string()));
        self
    }

    /// At most `max_steps` flow steps per visit of `q`: a run that would
    /// stay longer stops with `Termination::DwellBudget`. A termination
    /// cause the verifier names.
    pub fn dwell_budget(mut self, q: Q, max_steps: u64) -> Self {
        self.discrete.dwell.push((q, Dwell::Budget { max_steps }));
        self
    }

    /// The measure `c · x` decreases by at least `rate` per unit of time
    /// (ODE) or per step (discrete) while `q` stays; the verifier proves it
    /// from the mode's affine flow ([`Builder::affine_mode`],
    /// [`Ode::affine`]), else reports it unverified.
    pub fn dwell_measure(mut self, q: Q, c: Vec<f64>, rate: f64) -> Self {
        self.discrete.dwell.push((q, Dwell::Measure { c, rate }));
        self
    }

    /// A mode whose flow is the discrete-time affine map `x := A x + b` on
    /// the state's reals, taking `dt` of time per step. The verifier knows
    /// the map.
    pub fn affine_mode(mut self, q: Q, a: Vec<Vec<f64>>, b: Vec<f64>, dt: f64) -> Self
    where
        X: RealVector,
    {
        let flow = AffineFlow {
            a,
            b,
            continuous: false,
        };
        let map = flow.clone();
        self = self.mode(q, move |x: &mut X| {
            let v = x.reals();
            if v.len() != map.b.len() {
                return Step::Blocked {
                    reason: format!(
                        "affine flow on {} reals, state has {}",
                        map.b.len(),
                        v.len()
                    ),
                };
            }
            let out: Vec<f64> = map
                .a
                .iter()
                .zip(&map.b)
                .map(|(row, b)| b + row.iter().zip(&v).map(|(a, x)| a * x).sum::<f64>())
                .collect();
            x.set_reals(&out);
            Step::Advanced { dt }
        });
        self.discrete.flows.push((q, flow));
        self
    }

    /// A mode whose flow is the ODE `ode`, which the verifier knows when it
    /// was made by [`Ode::affine`].
    pub(crate) fn record_affine_ode(&mut self, q: Q, ode: &Ode) {
        if let Some(f) = &ode.affine {
            self.discrete.flows.push((q, f.clone()));
        }
    }
}

impl<Q: Mode, X> HybridAutomaton<Q, X> {
    /// The declared discrete variables, in declaration order.
    pub fn vars(&self) -> impl Iterator<Item = VarView<'_>> {
        self.discrete
            .vars
            .iter()
            .enumerate()
            .map(|(index, v)| VarView {
                index,
                name: &v.name,
                kind: v.kind,
                bounds: [v.lo, v.hi],
                initial: v.init,
                meaning: &v.meaning,
            })
    }

    /// The values of the declared variables in state `x`.
    pub fn var_values(&self, x: &X) -> Vec<f64> {
        let mut v = Vec::new();
        self.discrete.read_into(x, &mut v);
        v
    }

    /// The update of the edge labelled `label` (`None` for an unknown edge;
    /// empty for an edge that changes no variable).
    pub fn update_of(&self, label: &str) -> Option<&[(usize, Affine)]> {
        let e = self.edges().find(|e| e.label == label)?.id.index();
        Some(&self.discrete.updates[e])
    }

    /// The update of the edge labelled `label` as text, e.g.
    /// `targets_left := targets_left - 1` (`None`: unknown edge or no update).
    pub fn update_text(&self, label: &str) -> Option<String> {
        let u = self.update_of(label)?;
        if u.is_empty() {
            return None;
        }
        Some(
            u.iter()
                .map(|(i, a)| {
                    format!(
                        "{} := {}",
                        self.discrete.names[*i],
                        a.display(&self.discrete.names)
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
        )
    }

    /// The constraint of an atom defined over the variables.
    pub fn var_atom_constraint(&self, name: &str) -> Option<&DiscreteConstraint> {
        let i = self.atom_index(name)? as u32;
        self.discrete.atoms.get(&i)
    }

    /// The declared dwell bound of `q`.
    pub fn dwell(&self, q: Q) -> Option<&Dwell> {
        self.node_of
            .get(&q)
            .map(|n| &self.discrete.dwell[n.index()])
    }

    /// The affine flow of `q`, when declared.
    pub fn affine_flow(&self, q: Q) -> Option<&AffineFlow> {
        self.node_of
            .get(&q)
            .and_then(|n| self.discrete.flows[n.index()].as_ref())
    }

    /// Names of the declared variables, by index.
    pub fn var_names(&self) -> &[String] {
        &self.discrete.names
    }
}

impl Ode {
    /// The affine ODE `dx/dt = A x + b`, integrated by RK4 with step
    /// `step`; the verifier knows `A` and `b` (for dwell measures).
    pub fn affine(step: f64, a: Vec<Vec<f64>>, b: Vec<f64>) -> Ode {
        let flow = AffineFlow {
            a: a.clone(),
            b: b.clone(),
            continuous: true,
        };
        let mut ode = Ode::new(step, move |x: &[f64], dx: &mut [f64]| {
            for (i, (row, bi)) in a.iter().zip(&b).enumerate() {
                if i < dx.len() {
                    dx[i] = bi + row.iter().zip(x).map(|(a, x)| a * x).sum::<f64>();
                }
            }
        });
        ode.affine = Some(flow);
        ode
    }
}
