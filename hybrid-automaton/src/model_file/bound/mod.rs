//! Bound model files: a hybrid automaton `H = (Q, X, f, I, E, G, R)` over a
//! state `X` of the caller's own Rust type, written in TOML, whose atoms,
//! flows and resets are Rust functions named in the file and bound through
//! a [`Registry`].
//!
//! A model file with expressions ([`super::parse`]) needs no Rust, but its
//! state is a vector of reals and counters. A system whose modes run a
//! controller (an estimator, an optimiser) keeps that state in a
//! struct; its file names what the expressions cannot say, and the registry
//! says which function each name is. Everything else is data the verifier
//! reads: the guards, written over the atoms (`!`, `&`, `\`, `|`; `g(a,b)`
//! is the guard of the edge from `a` to `b`, in parentheses), the declared
//! counters and their updates, the variants and budgets that bound cycles,
//! the dwell budgets of modes, and the decisions that fill holes of the
//! source the model comes from.
//!
//! ```
//! use hybrid_automaton::{BoundModel, Registry, Step};
//!
//! let text = r#"
//! name = "countdown"
//! initial = ["tick"]
//! terminal = ["done"]
//!
//! [[mode]]
//! id = "tick"
//! flow = "count_down"     # a Rust flow: one step per call
//! stay = "false"          # every step is followed by a jump
//!
//! [[mode]]
//! id = "done"
//!
//! [[atom]]
//! name = "MORE"
//! over = "left >= 1"      # an atom over the declared variables
//!
//! [[variable]]
//! name = "left"           # read from the state by a Rust function
//! min = "0"
//! max = "start"           # a constant of the registry
//! initial = "start"
//!
//! [[edge]]
//! source = "tick"
//! target = "tick"
//! guard = "MORE"
//! reset = "take_one"
//! update = "left := left - 1"
//!
//! [[edge]]
//! source = "tick"
//! target = "done"
//! guard = "!g(tick,tick)"
//!
//! [[reset]]
//! name = "take_one"
//!
//! [[variant]]
//! name = "left"
//! edges = ["tick->tick"]
//! measure = "left"
//! "#;
//! let file = BoundModel::from_toml_str(text, "countdown.toml").unwrap();
//! let registry = Registry::new()
//!     .flow("count_down", |_: &mut u32| Step::Advanced { dt: 0.0 })
//!     .reset("take_one", |x: &mut u32| *x -= 1)
//!     .variable("left", |x: &u32| f64::from(*x))
//!     .constant("start", 3.0);
//! let mode = |id: &str| ["tick", "done"].into_iter().find(|q| *q == id);
//! let h = file.build(&registry, mode).unwrap();
//! let run = hybrid_automaton::Executor::new(&h).monitor(true).run("tick", 3, |x| *x);
//! assert_eq!(run.termination, hybrid_automaton::Termination::Terminal("done"));
//! assert_eq!(run.count("tick->tick"), Some(3));
//! ```
//!
//! | table | keys |
//! |---|---|
//! | top level | `name`, `initial` (mode ids), `terminal` (the modes without a flow) |
//! | `[[mode]]` | `id`, `name`, `meaning`, `flow` (a registry flow), `stay` (a guard, default `true`), `dwell_budget` (a number or an expression over the constants) |
//! | `[[atom]]` | `name`, `reference`, `meaning`, `over` (a comparison over the variables; without it, a registry atom) |
//! | `[[edge]]` | `source`, `target` (its label is `source->target`), `reference`, `guard`, `reset` (a `[[reset]]`), `priority`, `update` (`n := n - 1; m := k`) |
//! | `[[variable]]` | `name` (a registry reader), `min`, `max`, `initial` (numbers or expressions over the constants), `meaning` |
//! | `[[reset]]` | `name` (a registry reset), `reference`, `meaning` |
//! | `[[variant]]` | `name`, `edges`, `measure` (an affine expression over the variables; without it, a registry measure), `step`, `meaning` |
//! | `[[budget]]` | `name` (a registry budget), `edges`, `meaning` |
//! | `[[decision]]` | `hole`, `choice`, `reason`, `applies_to`, `addition` |
//!
//! Every error names the file, the line and column and the field, as
//! [`ModelFileError`] does for model files with expressions.

mod build;
mod guards;
mod printed;
mod raw;
mod registry;

pub use printed::Removed;
pub use registry::{BindingKind, Registry};

use crate::automaton::{Guard, is_identifier};
use crate::system::Decision;
use crate::toml_file::{ModelFileError, Reader};
use raw::RawBound;
use std::collections::{BTreeMap, BTreeSet};
use toml::Spanned;

/// A line and column (from 1) in the file.
pub type At = (usize, usize);

/// A bound model file, read and checked (every name it uses is declared in
/// it); [`BoundModel::build`] binds it to Rust.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BoundModel {
    /// The automaton's name.
    pub name: String,
    /// Initial mode ids.
    pub initial: Vec<String>,
    /// Terminal mode ids (the modes without a flow).
    pub terminal: Vec<String>,
    /// The modes.
    pub modes: Vec<BoundMode>,
    /// The atoms.
    pub atoms: Vec<BoundAtom>,
    /// The edges.
    pub edges: Vec<BoundEdge>,
    /// The declared discrete variables.
    pub variables: Vec<BoundVariable>,
    /// The named resets.
    pub resets: Vec<BoundReset>,
    /// Declared variants (decreasing measures).
    pub variants: Vec<Cover>,
    /// Declared budgets (bounded traversals).
    pub budgets: Vec<Cover>,
    /// The holes of the model's source, decided.
    pub decisions: Vec<Decision>,
    /// The file, as named in errors.
    pub file: String,
    /// Each edge's guard with its `g(a,b)` references expanded, by label.
    guards: BTreeMap<String, Guard>,
}

/// One `[[mode]]`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BoundMode {
    /// Its id, as edges and the initial and terminal lists name it.
    pub id: String,
    /// A short name.
    pub name: String,
    /// What it does.
    pub meaning: String,
    /// The Rust flow; `None` for a terminal mode.
    pub flow: Option<String>,
    /// When the mode may keep flowing while no edge is enabled.
    pub stay: Guard,
    /// The most flow steps of one visit: a number or an expression over
    /// the registry's constants.
    pub dwell_budget: Option<String>,
    pub(crate) at: At,
    pub(crate) flow_at: Option<At>,
    pub(crate) dwell_at: Option<At>,
}

/// One `[[atom]]`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BoundAtom {
    /// The name guards use.
    pub name: String,
    /// Where it comes from (`eq. 6`).
    pub reference: Option<String>,
    /// What it means.
    pub meaning: String,
    /// For an atom over the declared variables, its comparison; `None` for
    /// an atom bound to Rust.
    pub over: Option<String>,
    /// For an atom that is an addition of ours, not of the model's source:
    /// the truth value the source's automaton has in its place
    /// ([`BoundModel::as_printed`]); `None` for an atom of the source.
    pub as_printed: Option<bool>,
    pub(crate) at: At,
    pub(crate) over_at: Option<At>,
}

/// One `[[edge]]`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BoundEdge {
    /// Source mode id.
    pub source: String,
    /// Target mode id.
    pub target: String,
    /// Where its guard comes from.
    pub reference: Option<String>,
    /// The guard as written.
    pub guard: String,
    /// The named reset (identity when `None`).
    pub reset: Option<String>,
    /// Priority among edges enabled together (larger wins).
    pub priority: Option<i32>,
    /// The update of the declared variables (`n := n - 1; m := k`).
    pub update: Option<String>,
    pub(crate) update_at: Option<At>,
}

impl BoundEdge {
    /// The edge's label, `source->target`.
    pub fn label(&self) -> String {
        format!("{}->{}", self.source, self.target)
    }
}

/// One `[[variable]]`: an integer counter kept by the state.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BoundVariable {
    /// Its name (bound to a reader).
    pub name: String,
    /// Least value: a number or an expression over the constants.
    pub min: String,
    /// Greatest value.
    pub max: String,
    /// Value at the start of a run.
    pub initial: String,
    /// What it counts.
    pub meaning: String,
    pub(crate) at: At,
    pub(crate) bounds_at: [At; 3],
}

/// One `[[reset]]`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BoundReset {
    /// Its name.
    pub name: String,
    /// Where it comes from.
    pub reference: Option<String>,
    /// What it does.
    pub meaning: String,
    /// Whether it is an addition of ours: the source's automaton has the
    /// identity in its place ([`BoundModel::as_printed`]).
    pub addition: bool,
    pub(crate) at: At,
}

/// One `[[variant]]` or `[[budget]]`: what bounds the cycles through some
/// edges.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Cover {
    /// Its name (a measure's or budget's binding when it has no `measure`).
    pub name: String,
    /// The labels of the edges it covers.
    pub edges: Vec<String>,
    /// Why it holds.
    pub meaning: String,
    /// A variant's measure over the declared variables; `None` for a
    /// measure bound to Rust (and for budgets).
    pub measure: Option<String>,
    /// The least decrease per traversal (default 1).
    pub step: Option<f64>,
    pub(crate) at: At,
    pub(crate) measure_at: Option<At>,
}

impl BoundModel {
    /// Reads and checks a bound model file's `text`; `file` names it in
    /// errors.
    ///
    /// # Errors
    ///
    /// A [`ModelFileError`] naming the file, the line and the field: not TOML, a
    /// missing or unknown field, a mode id declared twice or not at all, or a
    /// guard, update or measure that does not parse.
    pub fn from_toml_str(text: &str, file: &str) -> Result<BoundModel, ModelFileError> {
        let reader = Reader { file, text };
        let raw: RawBound = toml::from_str(text).map_err(|e| ModelFileError {
            file: file.to_string(),
            at: e.span().map(|s| reader.line_col(s.start)),
            field: String::new(),
            message: e.message().trim().to_string(),
        })?;
        reader.bound(raw)
    }

    /// Every edge's guard with the `g(a,b)` references expanded, by label.
    pub fn guards(&self) -> &BTreeMap<String, Guard> {
        &self.guards
    }
}

/// Atom names that begin with this are the placeholders of `g(a,b)`.
const RESERVED: &str = "__";

/// The most nodes an expanded guard may have: references copy the guards
/// they name, so a chain of edges that each name the one before twice
/// doubles at every edge.
pub const MAX_EXPANDED_GUARD_NODES: usize = 10_000;

impl Reader<'_> {
    /// The place of the first character of the string at `s`.
    fn at(&self, s: &Spanned<String>) -> At {
        self.line_col(self.content_start(&s.span()))
    }

    /// An error placed at the first character of the string at `s`.
    fn error_in(&self, s: &Spanned<String>, field: &str, message: String) -> ModelFileError {
        self.error(self.content_start(&s.span()), field, message)
    }

    fn bound(&self, raw: RawBound) -> Result<BoundModel, ModelFileError> {
        let mode_ids = self.unique(raw.modes.iter().map(|m| &m.id), "mode", "id")?;
        if raw.initial.get_ref().is_empty() {
            return Err(self.error(
                raw.initial.span().start,
                "initial",
                "no initial mode: a run starts in one of these".into(),
            ));
        }
        for (list, field) in [
            (raw.initial.get_ref(), "initial"),
            (&raw.terminal, "terminal"),
        ] {
            for q in list {
                if !mode_ids.contains(q.get_ref().as_str()) {
                    return Err(self.error_in(q, field, format!("unknown mode `{}`", q.get_ref())));
                }
            }
        }
        let terminal: BTreeSet<&str> = raw.terminal.iter().map(|q| q.get_ref().as_str()).collect();
        for m in &raw.modes {
            let id = m.id.get_ref();
            let field = format!("mode {id}");
            match (&m.flow, terminal.contains(id.as_str())) {
                (Some(f), true) => {
                    return Err(self.error_in(
                        f,
                        &format!("{field}: flow"),
                        "a terminal mode has no flow".into(),
                    ));
                }
                (None, false) => {
                    return Err(self.error_in(
                        &m.id,
                        &field,
                        "a mode without a flow must be listed as terminal".into(),
                    ));
                }
                _ => {}
            }
            if let (Some(d), true) = (&m.dwell_budget, m.flow.is_none()) {
                return Err(self.error_in(
                    d,
                    &format!("{field}: dwell_budget"),
                    "a terminal mode does not flow".into(),
                ));
            }
        }
        self.unique(raw.variables.iter().map(|v| &v.name), "variable", "name")?;
        let atoms = self.unique(raw.atoms.iter().map(|a| &a.name), "atom", "name")?;
        for a in &raw.atoms {
            let name = a.name.get_ref();
            if name.starts_with(RESERVED) {
                return Err(self.error_in(
                    &a.name,
                    "atom: name",
                    format!("atom names beginning with `{RESERVED}` are reserved"),
                ));
            }
            if !is_identifier(name) {
                return Err(self.error_in(
                    &a.name,
                    "atom: name",
                    format!("`{name}` is not an identifier"),
                ));
            }
        }
        let resets = self.unique(raw.resets.iter().map(|r| &r.name), "reset", "name")?;
        let mut labels = BTreeSet::new();
        for e in &raw.edges {
            for q in [&e.source, &e.target] {
                if !mode_ids.contains(q.get_ref().as_str()) {
                    return Err(self.error_in(
                        q,
                        "edge",
                        format!("unknown mode `{}`", q.get_ref()),
                    ));
                }
            }
            let label = format!("{}->{}", e.source.get_ref(), e.target.get_ref());
            if terminal.contains(e.source.get_ref().as_str()) {
                return Err(self.error_in(
                    &e.source,
                    &format!("edge {label}"),
                    format!(
                        "leaves the terminal mode `{}`: a run ends there",
                        e.source.get_ref()
                    ),
                ));
            }
            if !labels.insert(label.clone()) {
                return Err(self.error_in(
                    &e.source,
                    &format!("edge {label}"),
                    "declared twice".into(),
                ));
            }
            if let Some(r) = e
                .reset
                .as_ref()
                .filter(|r| !resets.contains(r.get_ref().as_str()))
            {
                return Err(self.error_in(
                    r,
                    &format!("edge {label}: reset"),
                    format!("unknown reset `{}`", r.get_ref()),
                ));
            }
        }
        for (what, list) in [("variant", &raw.variants), ("budget", &raw.budgets)] {
            for c in list {
                if c.edges.get_ref().is_empty() {
                    return Err(self.error(
                        c.edges.span().start,
                        &format!("{what} {}: edges", c.name.get_ref()),
                        "lists no edge".into(),
                    ));
                }
                for l in c.edges.get_ref() {
                    if !labels.contains(l.get_ref()) {
                        return Err(self.error_in(
                            l,
                            &format!("{what} {}: edges", c.name.get_ref()),
                            format!("unknown edge `{}`", l.get_ref()),
                        ));
                    }
                }
            }
        }
        for c in &raw.variants {
            if c.measure.is_none() && c.step.is_some() {
                return Err(self.error_in(
                    &c.name,
                    &format!("variant {}", c.name.get_ref()),
                    "`step` needs a `measure` written in the file (a registry measure is checked by the monitor only)".into(),
                ));
            }
        }
        for c in &raw.budgets {
            if c.measure.is_some() || c.step.is_some() {
                let at = c.measure.as_ref().unwrap_or(&c.name);
                return Err(self.error_in(
                    at,
                    &format!("budget {}", c.name.get_ref()),
                    "a budget counts traversals: `measure` and `step` belong to a variant".into(),
                ));
            }
        }
        let guards = self.guards(&raw, &atoms)?;
        let mut modes = Vec::new();
        for m in raw.modes {
            let field = format!("mode {}: stay", m.id.get_ref());
            let stay = match &m.stay {
                None => Guard::True,
                Some(s) => self.guard(s, &field, &atoms)?,
            };
            modes.push(BoundMode {
                at: self.at(&m.id),
                flow_at: m.flow.as_ref().map(|f| self.at(f)),
                dwell_at: m.dwell_budget.as_ref().map(|d| self.at(d)),
                id: m.id.into_inner(),
                name: m.name,
                meaning: m.meaning,
                flow: m.flow.map(Spanned::into_inner),
                stay,
                dwell_budget: m.dwell_budget.map(Spanned::into_inner),
            });
        }
        Ok(BoundModel {
            name: raw.name.into_inner(),
            initial: raw
                .initial
                .into_inner()
                .into_iter()
                .map(Spanned::into_inner)
                .collect(),
            terminal: raw.terminal.into_iter().map(Spanned::into_inner).collect(),
            modes,
            atoms: raw
                .atoms
                .into_iter()
                .map(|a| BoundAtom {
                    at: self.at(&a.name),
                    over_at: a.over.as_ref().map(|o| self.at(o)),
                    name: a.name.into_inner(),
                    reference: a.reference,
                    meaning: a.meaning,
                    over: a.over.map(Spanned::into_inner),
                    as_printed: a.as_printed,
                })
                .collect(),
            edges: raw
                .edges
                .into_iter()
                .map(|e| BoundEdge {
                    update_at: e.update.as_ref().map(|u| self.at(u)),
                    source: e.source.into_inner(),
                    target: e.target.into_inner(),
                    reference: e.reference,
                    guard: e.guard.into_inner(),
                    reset: e.reset.map(Spanned::into_inner),
                    priority: e.priority,
                    update: e.update.map(Spanned::into_inner),
                })
                .collect(),
            variables: raw
                .variables
                .into_iter()
                .map(|v| BoundVariable {
                    at: self.at(&v.name),
                    bounds_at: [self.at(&v.min), self.at(&v.max), self.at(&v.initial)],
                    name: v.name.into_inner(),
                    min: v.min.into_inner(),
                    max: v.max.into_inner(),
                    initial: v.initial.into_inner(),
                    meaning: v.meaning,
                })
                .collect(),
            resets: raw
                .resets
                .into_iter()
                .map(|r| BoundReset {
                    at: self.at(&r.name),
                    name: r.name.into_inner(),
                    reference: r.reference,
                    meaning: r.meaning,
                    addition: r.addition,
                })
                .collect(),
            variants: raw.variants.into_iter().map(|c| self.cover(c)).collect(),
            budgets: raw.budgets.into_iter().map(|c| self.cover(c)).collect(),
            decisions: raw.decisions.into_iter().map(Decision::from).collect(),
            file: self.file.to_string(),
            guards,
        })
    }

    fn cover(&self, c: raw::RawCover) -> Cover {
        Cover {
            at: self.at(&c.name),
            measure_at: c.measure.as_ref().map(|m| self.at(m)),
            name: c.name.into_inner(),
            edges: c
                .edges
                .into_inner()
                .into_iter()
                .map(Spanned::into_inner)
                .collect(),
            meaning: c.meaning,
            measure: c.measure.map(Spanned::into_inner),
            step: c.step,
        }
    }

    /// The names of `items`, each declared once (`what` and `key` name the
    /// field of an error).
    fn unique<'r>(
        &self,
        items: impl Iterator<Item = &'r Spanned<String>>,
        what: &str,
        key: &str,
    ) -> Result<BTreeSet<&'r str>, ModelFileError> {
        let mut seen = BTreeSet::new();
        for s in items {
            if !seen.insert(s.get_ref().as_str()) {
                return Err(self.error_in(
                    s,
                    &format!("{what}: {key}"),
                    format!("{what} `{}` declared twice", s.get_ref()),
                ));
            }
        }
        Ok(seen)
    }
}
