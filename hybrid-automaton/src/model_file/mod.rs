//! Model files: a hybrid automaton `H = (Q, X, f, I, E, G, R)` written in
//! TOML with expressions, so that a model needs no Rust.
//!
//! ```toml
//! [model]
//! name = "bouncing-ball"
//! variables = ["x", "v"]
//! ending = "forever"          # or "terminal" (the default), or "horizon"
//! horizon = 10.0              # analysis horizon (the run's end with "horizon")
//! step = 0.001                # RK4 step of simulations
//!
//! [parameters]
//! g = 9.81
//! c = 0.8
//!
//! [[mode]]
//! name = "falling"
//! flow = ["x' = v", "v' = -g"]
//! invariant = "x >= 0"
//!
//! [[edge]]
//! name = "bounce"
//! from = "falling"
//! to = "falling"
//! guard = "x <= 0 & v < 0"
//! reset = ["v := -c*v"]
//!
//! [[initial]]
//! modes = ["falling"]
//! set = "x == 10 & v == 0"
//! ```
//!
//! A file is read into the same system and problem as an SpaceEx import
//! ([`Model`]), so that every command that works on an SX model (verify,
//! simulate, export, reach, cycle) works on a model file. Parameters are
//! folded into the expressions when the file is read; [`load`] takes
//! overrides (`--set slope=0.012`). `pi` is a parameter unless the file
//! declares its own.
//!
//! Every error names the file, the line and column, and the field (see
//! [`ModelFileError`]). Modes may be `terminal` (a run ends there; no flow
//! needed); a mode's `invariant` is its stay condition, as in SX imports.
//! A `[[relation]]` (`name`, `holds`) claims a condition on every state:
//! the verifier checks it, and a guard check that needs it says so.
//!
//! Discrete variables (counters) are declared with `[[discrete]]` (`name`,
//! `kind`, `min`, `max`, `initial`), changed by an edge's `update`
//! (`["n := n - 1"]`) and never by a flow; a `[[variant]]` (`name`,
//! `edges`, `measure`, `step`) is a measure over them that the listed edges
//! decrease, and a mode's `dwell_budget` bounds the flow steps of one
//! visit. A mode steps in discrete time with `map = ["x := e", ...]` and
//! `period` instead of a `flow`. The verifier proves bounds, variants and livelocks from them
//! (`spec/examples/counted_ball.toml`).
//!
//! A `[[decision]]` (`hole`, `choice`, `reason`, `applies_to`, `addition`)
//! records a hole of the model's source and how the file fills it, or an
//! addition of the file's authors (`addition = true`); they are kept on the
//! model ([`Model::decisions`]) for reports to print.
//!
//! Time and stops: `[model] zeno = "intended"` declares that cycles of
//! edges taken with no time passing are meant (the verifier's Zeno check
//! fails them otherwise), and a mode's `stop = "ending"` declares that a run
//! may stop there with no edge enabled and its flow unable to continue, as
//! an ending (the deadlock check fails such a stop otherwise).

pub mod bound;
mod raw;

use crate::automaton::{Ending, LinearConstraint};
use crate::expr::{AffineComparison, Assignment, AssignmentKind, Expr, ExprKind, Names};
use crate::expr::{Bound, conjuncts, rebind};
use crate::system::{self, Decision, Model, Problem, Region, System};
pub use crate::toml_file::ModelFileError;
use crate::toml_file::Reader;
use raw::{RawFile, RawRegion};
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

/// Reads the model file at `path`, with the parameters of `overrides`
/// replacing the file's values (each must name a declared parameter).
pub fn load(path: &Path, overrides: &[(String, f64)]) -> Result<Model, ModelFileError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ModelFileError {
        file: name.clone(),
        at: None,
        field: String::new(),
        message: format!("cannot read the file: {e}"),
    })?;
    parse(&name, &text, overrides)
}

/// `true` when `text` looks like a model file (it has a `[model]` table):
/// what tells a model file from other TOML files (scenarios, settings).
pub fn is_model_file(text: &str) -> bool {
    text.lines().any(|l| l.trim() == "[model]")
}

/// Reads a model file's `text` (`file` names it in errors).
pub fn parse(file: &str, text: &str, overrides: &[(String, f64)]) -> Result<Model, ModelFileError> {
    let reader = Reader { file, text };
    let raw: RawFile = toml::from_str(text).map_err(|e| {
        let at = e.span().map(|s| reader.line_col(s.start));
        ModelFileError {
            file: file.to_string(),
            at,
            field: String::new(),
            message: e.message().trim().to_string(),
        }
    })?;
    reader.model(raw, overrides)
}

/// Resolves a mode name written at a place in the file, for a field.
type ModeOf<'a> = dyn Fn(&Spanned<String>, &str) -> Result<usize, ModelFileError> + 'a;

/// The file's names: variables in order, parameters with their values.
struct Scope {
    /// The real variables, then the discrete ones.
    variables: Vec<String>,
    /// How many of `variables` are real.
    reals: usize,
    parameters: BTreeMap<String, f64>,
}

impl Scope {
    fn is_discrete(&self, i: usize) -> bool {
        i >= self.reals
    }
}

impl Reader<'_> {
    fn model(&self, raw: RawFile, overrides: &[(String, f64)]) -> Result<Model, ModelFileError> {
        let field = |f: &str| format!("model: {f}");
        // Variables.
        let mut variables: Vec<String> = Vec::new();
        for v in raw.model.variables.get_ref() {
            let name = v.get_ref();
            if !is_identifier(name) {
                return Err(self.error(
                    v.span().start,
                    &field("variables"),
                    format!("`{name}` is not a name (letters, digits, `_`, not a digit first)"),
                ));
            }
            if variables.contains(name) {
                return Err(self.error(
                    v.span().start,
                    &field("variables"),
                    format!("duplicate variable `{name}`"),
                ));
            }
            variables.push(name.clone());
        }
        if variables.is_empty() {
            return Err(self.error(
                raw.model.variables.span().start,
                &field("variables"),
                "a model needs at least one variable".into(),
            ));
        }
        // Parameters, then the overrides.
        let mut parameters: BTreeMap<String, f64> = BTreeMap::new();
        parameters.insert("pi".into(), std::f64::consts::PI);
        for (name, value) in &raw.parameters {
            let at = value.span().start;
            if !is_identifier(name) {
                return Err(self.error(at, "parameters", format!("`{name}` is not a name")));
            }
            if variables.contains(name) {
                return Err(self.error(
                    at,
                    "parameters",
                    format!("`{name}` is both a variable and a parameter"),
                ));
            }
            if !value.get_ref().is_finite() {
                return Err(self.error(at, "parameters", format!("`{name}` is not finite")));
            }
            parameters.insert(name.clone(), *value.get_ref());
        }
        for (name, value) in overrides {
            if !raw.parameters.contains_key(name) {
                let declared: Vec<&str> = raw.parameters.keys().map(String::as_str).collect();
                return Err(ModelFileError {
                    file: self.file.to_string(),
                    at: None,
                    field: "--set".into(),
                    message: format!(
                        "`{name}` is not a parameter of the model (parameters: {})",
                        if declared.is_empty() {
                            "none".to_string()
                        } else {
                            declared.join(", ")
                        }
                    ),
                });
            }
            if !value.is_finite() {
                return Err(ModelFileError {
                    file: self.file.to_string(),
                    at: None,
                    field: "--set".into(),
                    message: format!("`{name}` = {value} is not finite"),
                });
            }
            parameters.insert(name.clone(), *value);
        }
        // Discrete variables, after the real ones.
        let reals = variables.len();
        let mut discrete_raw = Vec::new();
        for d in &raw.discrete {
            let name = d.name.get_ref();
            let f = format!("discrete {name}");
            if !is_identifier(name) {
                return Err(self.error(d.name.span().start, &f, format!("`{name}` is not a name")));
            }
            if variables.contains(name) || parameters.contains_key(name) {
                return Err(self.error(
                    d.name.span().start,
                    &f,
                    format!("`{name}` is already a variable or a parameter"),
                ));
            }
            variables.push(name.clone());
            discrete_raw.push(d);
        }
        let scope = Scope {
            variables,
            reals,
            parameters,
        };
        let mut discrete = Vec::new();
        for (k, d) in discrete_raw.into_iter().enumerate() {
            let name = d.name.get_ref();
            let f = format!("discrete {name}");
            let integer = match d.kind.as_ref().map(|k| (k.get_ref().as_str(), k)) {
                None | Some(("int", _)) => true,
                Some(("real", _)) => false,
                Some((other, k)) => {
                    return Err(self.error(
                        k.span().start,
                        &format!("{f}: kind"),
                        format!("`{other}` is not a kind (int or real)"),
                    ));
                }
            };
            let min = self.number(&d.min, &format!("{f}: min"), &scope)?;
            let max = self.number(&d.max, &format!("{f}: max"), &scope)?;
            let initial = self.number(&d.initial, &format!("{f}: initial"), &scope)?;
            if min > max {
                return Err(self.error(
                    d.max.span().start,
                    &format!("{f}: max"),
                    format!("max {max} is below min {min}"),
                ));
            }
            for (v, at, key) in [(min, &d.min, "min"), (max, &d.max, "max")] {
                if integer && v.is_finite() && v.fract() != 0.0 {
                    return Err(self.error(
                        at.span().start,
                        &format!("{f}: {key}"),
                        format!("{key} {v} is not an integer, and `{name}` is an integer counter"),
                    ));
                }
            }
            if !(min..=max).contains(&initial) || (integer && initial.fract() != 0.0) {
                return Err(self.error(
                    d.initial.span().start,
                    &format!("{f}: initial"),
                    format!(
                        "initial {initial} is not {} in [{min}, {max}]",
                        if integer { "an integer" } else { "a value" }
                    ),
                ));
            }
            discrete.push(system::Discrete {
                index: reals + k,
                integer,
                min,
                max,
                initial,
                meaning: d.meaning.clone(),
            });
        }
        // Modes.
        let mut modes: Vec<system::Mode> = Vec::new();
        let mut terminal = Vec::new();
        let mut stop_endings = Vec::new();
        for m in &raw.modes {
            let name = m.name.get_ref();
            let f = format!("mode {name}");
            if !is_identifier(name) {
                return Err(self.error(m.name.span().start, &f, "a mode name is a name".into()));
            }
            if modes.iter().any(|o| &o.name == name) {
                return Err(self.error(
                    m.name.span().start,
                    &f,
                    format!("duplicate mode `{name}`"),
                ));
            }
            let invariant = match &m.invariant {
                Some(s) => self.condition(s, &format!("{f}: invariant"), &scope)?,
                None => Expr::new(ExprKind::Bool(true)),
            };
            let flow = match (&m.flow, &m.map) {
                (Some(_), Some(map)) => {
                    return Err(self.error(
                        map.span().start,
                        &format!("{f}: map"),
                        "a mode has a `flow` (an ODE) or a `map` (a step), not both".into(),
                    ));
                }
                (Some(list), None) => {
                    if let Some(p) = &m.period {
                        return Err(self.error(
                            p.span().start,
                            &format!("{f}: period"),
                            "`period` is the time of a `map`'s step; an ODE's RK4 step is `[model] step`".into(),
                        ));
                    }
                    system::Flow::Ode(self.flow(list, &format!("{f}: flow"), &scope)?)
                }
                (None, Some(list)) => {
                    let field = format!("{f}: map");
                    let mut rows: Vec<Expr> =
                        scope.variables.iter().map(|v| Expr::name(v)).collect();
                    for (i, e) in self.reset(list.get_ref(), &field, &scope, false)? {
                        rows[i] = e;
                    }
                    let period = match (&m.period, &raw.model.step) {
                        (Some(p), _) | (None, Some(p)) => p,
                        (None, None) => {
                            return Err(self.error(
                                list.span().start,
                                &field,
                                "a map needs `period = T` (the time one step takes)".into(),
                            ));
                        }
                    };
                    if !(period.get_ref().is_finite() && *period.get_ref() > 0.0) {
                        return Err(self.error(
                            period.span().start,
                            &format!("{f}: period"),
                            format!("{} is not a positive number", period.get_ref()),
                        ));
                    }
                    system::Flow::Map {
                        rows,
                        period: *period.get_ref(),
                    }
                }
                (None, None) if m.terminal => system::Flow::Urgent,
                (None, None) => {
                    return Err(self.error(
                        m.name.span().start,
                        &f,
                        "a mode that is not terminal needs a `flow` or a `map`".into(),
                    ));
                }
            };
            if m.terminal {
                terminal.push(modes.len());
            }
            match m.stop.as_ref().map(|s| (s.get_ref().as_str(), s)) {
                None => {}
                Some(("ending", s)) if m.terminal => {
                    return Err(self.error(
                        s.span().start,
                        &format!("{f}: stop"),
                        "a terminal mode always ends a run: `stop = \"ending\"` is for a mode with a flow".into(),
                    ));
                }
                Some(("ending", _)) => stop_endings.push(modes.len()),
                Some((other, s)) => {
                    return Err(self.error(
                        s.span().start,
                        &format!("{f}: stop"),
                        format!("`{other}` is not a kind of stop (the one kind is `ending`)"),
                    ));
                }
            }
            if let Some(b) = &m.dwell_budget
                && *b.get_ref() == 0
            {
                return Err(self.error(
                    b.span().start,
                    &format!("{f}: dwell_budget"),
                    "a dwell budget is at least one step".into(),
                ));
            }
            modes.push(system::Mode {
                name: name.clone(),
                invariant,
                flow,
                dwell_budget: m.dwell_budget.as_ref().map(|b| *b.get_ref()),
                inputs: Vec::new(),
            });
        }
        if modes.is_empty() {
            return Err(self.error(0, "mode", "a model needs at least one `[[mode]]`".into()));
        }
        let mode_of = |s: &Spanned<String>, f: &str| {
            modes
                .iter()
                .position(|m| &m.name == s.get_ref())
                .ok_or_else(|| {
                    let known: Vec<&str> = modes.iter().map(|m| m.name.as_str()).collect();
                    self.error(
                        s.span().start,
                        f,
                        format!(
                            "unknown mode `{}` (modes: {})",
                            s.get_ref(),
                            known.join(", ")
                        ),
                    )
                })
        };
        // Edges.
        let mut edges: Vec<system::Edge> = Vec::new();
        for e in &raw.edges {
            let name = e.name.get_ref();
            let f = format!("edge {name}");
            if edges.iter().any(|o| &o.name == name) {
                return Err(self.error(
                    e.name.span().start,
                    &f,
                    format!("duplicate edge `{name}`"),
                ));
            }
            let source = mode_of(&e.from, &format!("{f}: from"))?;
            let target = mode_of(&e.to, &format!("{f}: to"))?;
            if terminal.contains(&source) {
                return Err(self.error(
                    e.from.span().start,
                    &format!("{f}: from"),
                    format!("mode `{}` is terminal: no edge leaves it", e.from.get_ref()),
                ));
            }
            let guard = match &e.guard {
                Some(s) => self.condition(s, &format!("{f}: guard"), &scope)?,
                None => Expr::new(ExprKind::Bool(true)),
            };
            let mut reset = self.reset(&e.reset, &format!("{f}: reset"), &scope, false)?;
            let ints: Vec<usize> = discrete
                .iter()
                .filter(|d| d.integer)
                .map(|d| d.index)
                .collect();
            let update = self.reset(&e.update, &format!("{f}: update"), &scope, true)?;
            self.integral_updates(&e.update, &update, &ints, &format!("{f}: update"), &scope)?;
            reset.extend(update);
            reset.sort_by_key(|(i, _)| *i);
            edges.push(system::Edge {
                name: name.clone(),
                label: None,
                source,
                target,
                guard,
                reset,
                asap: false,
                priority: e.priority,
                ranges: Vec::new(),
            });
        }
        // Relations.
        let mut relations: Vec<(String, Expr)> = Vec::new();
        for r in &raw.relations {
            let name = r.name.get_ref();
            let f = format!("relation {name}");
            if !is_identifier(name) || relations.iter().any(|(n, _)| n == name) {
                return Err(self.error(
                    r.name.span().start,
                    &f,
                    format!("`{name}` is not a new name"),
                ));
            }
            let holds = self.condition(&r.holds, &format!("{f}: holds"), &scope)?;
            relations.push((name.clone(), holds));
        }
        // Variants.
        let mut variants = Vec::new();
        for v in &raw.variants {
            let name = v.name.get_ref();
            let f = format!("variant {name}");
            let mut names = Vec::new();
            for e in v.edges.get_ref() {
                if !edges.iter().any(|x| &x.name == e.get_ref()) {
                    return Err(self.error(
                        e.span().start,
                        &format!("{f}: edges"),
                        format!("unknown edge `{}`", e.get_ref()),
                    ));
                }
                names.push(e.get_ref().clone());
            }
            if names.is_empty() {
                return Err(self.error(
                    v.edges.span().start,
                    &format!("{f}: edges"),
                    "a variant needs an edge that decreases it".into(),
                ));
            }
            let field = format!("{f}: measure");
            let measure = self.parse_in(&v.measure, &field, Expr::parse_real)?;
            let start = self.content_start(&v.measure.span());
            let measure = self.bind(&measure, start, &field, &scope)?;
            self.discrete_only(&measure, start, &field, &scope)?;
            let step = match &v.step {
                Some(st) if !(st.get_ref().is_finite() && *st.get_ref() > 0.0) => {
                    return Err(self.error(
                        st.span().start,
                        &format!("{f}: step"),
                        format!("{} is not a positive number", st.get_ref()),
                    ));
                }
                Some(st) => *st.get_ref(),
                None => 1.0,
            };
            variants.push(system::Variant {
                name: name.clone(),
                edges: names,
                measure: measure.to_string(),
                step,
                meaning: v.meaning.clone(),
            });
        }
        // How runs end, and the analysis.
        let ending = match raw.model.ending.as_ref().map(|s| (s.get_ref().as_str(), s)) {
            None | Some(("terminal", _)) => Ending::Terminal,
            Some(("forever", _)) => Ending::Forever,
            Some(("horizon", s)) => match &raw.model.horizon {
                Some(h) => Ending::Horizon { time: *h.get_ref() },
                None => {
                    return Err(self.error(
                        s.span().start,
                        &field("ending"),
                        "`ending = \"horizon\"` needs `horizon = T`".into(),
                    ));
                }
            },
            Some((other, s)) => {
                return Err(self.error(
                    s.span().start,
                    &field("ending"),
                    format!("`{other}` is not an ending (terminal, forever or horizon)"),
                ));
            }
        };
        if ending == Ending::Terminal && terminal.is_empty() {
            let at = match &raw.model.ending {
                Some(e) => e.span().start,
                None => raw.model.name.span().start,
            };
            return Err(self.error(
                at,
                &field("ending"),
                "the model runs until a terminal mode but declares none: mark one \
                 `terminal = true`, or say `ending = \"forever\"` or `\"horizon\"`"
                    .into(),
            ));
        }
        let zeno_intended = match raw.model.zeno.as_ref().map(|s| (s.get_ref().as_str(), s)) {
            None | Some(("refused", _)) => false,
            Some(("intended", _)) => true,
            Some((other, s)) => {
                return Err(self.error(
                    s.span().start,
                    &field("zeno"),
                    format!("`{other}` is not a Zeno declaration (intended or refused)"),
                ));
            }
        };
        for (key, v) in [("horizon", &raw.model.horizon), ("step", &raw.model.step)] {
            if let Some(v) = v
                && !(v.get_ref().is_finite() && *v.get_ref() > 0.0)
            {
                return Err(self.error(
                    v.span().start,
                    &field(key),
                    format!("{} is not a positive number", v.get_ref()),
                ));
            }
        }
        let mut initial_regions = self.regions(&raw.initial, "initial", &scope, &mode_of)?;
        // Every run starts with the discrete variables at their initial values.
        if !discrete.is_empty() && initial_regions.is_empty() {
            initial_regions.push(Region {
                modes: (0..modes.len()).collect(),
                constraints: Vec::new(),
            });
        }
        for r in &mut initial_regions {
            for d in &discrete {
                let mut a = vec![0.0; scope.variables.len()];
                a[d.index] = 1.0;
                r.constraints.push(LinearConstraint {
                    a,
                    cmp: crate::automaton::Cmp::Eq,
                    b: d.initial,
                });
            }
        }
        let forbidden = self.regions(&raw.forbidden, "forbidden", &scope, &mode_of)?;
        let raw_decisions = raw.decisions;
        let mut initial_modes: Vec<usize> = initial_regions
            .iter()
            .flat_map(|r| r.modes.clone())
            .collect();
        initial_modes.sort_unstable();
        initial_modes.dedup();
        if initial_modes.is_empty() {
            initial_modes = (0..modes.len()).collect();
        }
        let n = scope.variables.len();
        let system = System {
            name: raw.model.name.get_ref().clone(),
            variables: scope.variables,
            modes,
            edges,
            initial: initial_modes,
            terminal,
            ending,
            relations,
            jumps_need_target_invariant: false,
            discrete,
            variants,
            time: crate::automaton::TimeDecl {
                zeno_intended,
                stop_endings,
                initial_sets: Vec::new(),
            },
        };
        let problem = Problem {
            initial: if initial_regions.is_empty() {
                vec![Region {
                    modes: (0..system.modes.len()).collect(),
                    constraints: Vec::new(),
                }]
            } else {
                initial_regions
            },
            forbidden,
            time_horizon: raw.model.horizon.map(|h| *h.get_ref()),
            sampling_time: raw.model.step.map(|s| *s.get_ref()),
            iter_max: raw.model.max_jumps.map(|m| *m.get_ref()),
            output_variables: (0..n).collect(),
            ignored: Vec::new(),
        };
        Ok(Model {
            system,
            problem,
            decisions: raw_decisions.into_iter().map(Decision::from).collect(),
        })
    }

    /// Parses the expression in the string at `s` with `parse`, placing its
    /// errors in the file.
    fn parse_in(
        &self,
        s: &Spanned<String>,
        field: &str,
        parse: impl Fn(&str) -> Result<Expr, crate::expr::ParseError>,
    ) -> Result<Expr, ModelFileError> {
        let start = self.content_start(&s.span());
        parse(s.get_ref()).map_err(|e| self.error(start + e.span.start, field, e.to_string()))
    }

    /// `e` with its names bound: variables kept, parameters folded in.
    fn bind(
        &self,
        e: &Expr,
        start: usize,
        field: &str,
        scope: &Scope,
    ) -> Result<Expr, ModelFileError> {
        let bind = |n: &str| {
            if scope.variables.iter().any(|v| v == n) {
                Ok(Bound::Name(n.to_string()))
            } else if let Some(v) = scope.parameters.get(n) {
                Ok(Bound::Value(*v))
            } else {
                Err(format!(
                    "unknown name `{n}` (variables: {}; parameters: {})",
                    scope.variables.join(", "),
                    scope
                        .parameters
                        .keys()
                        .map(String::as_str)
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
        };
        rebind(e, &bind).map_err(|(span, why)| self.error(start + span.start, field, why))
    }

    fn condition(
        &self,
        s: &Spanned<String>,
        field: &str,
        scope: &Scope,
    ) -> Result<Expr, ModelFileError> {
        let e = self.parse_in(s, field, Expr::parse_condition)?;
        self.bind(&e, self.content_start(&s.span()), field, scope)
    }

    /// `x' = e` for every variable, in the variables' order.
    fn flow(
        &self,
        list: &Spanned<Vec<Spanned<String>>>,
        field: &str,
        scope: &Scope,
    ) -> Result<Vec<Expr>, ModelFileError> {
        let mut rates: Vec<Option<Expr>> = vec![None; scope.variables.len()];
        // No flow changes a discrete variable.
        for r in rates.iter_mut().skip(scope.reals) {
            *r = Some(Expr::num(0.0));
        }
        for s in list.get_ref() {
            let (a, start) = self.assignment(s, field)?;
            if a.kind != AssignmentKind::Derivative {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("a flow gives derivatives (`{}' = ...`), not `:=`", a.target),
                ));
            }
            let i = self.variable(&a, start, field, scope)?;
            if scope.is_discrete(i) {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!(
                        "`{}` is discrete: no flow changes it (an edge's `update` does)",
                        a.target
                    ),
                ));
            }
            if rates[i].is_some() {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("two rates for `{}`", a.target),
                ));
            }
            rates[i] = Some(self.bind(&a.value, start, field, scope)?);
        }
        rates
            .into_iter()
            .enumerate()
            .map(|(i, r)| {
                r.ok_or_else(|| {
                    self.error(
                        list.span().start,
                        field,
                        format!(
                            "no rate for `{}` (write `{}' = 0` for a constant)",
                            scope.variables[i], scope.variables[i]
                        ),
                    )
                })
            })
            .collect()
    }

    /// `x := e` assignments, by variable index ascending; each reads the
    /// state before the jump. A `reset` assigns real variables; an
    /// `update` (`discrete`) assigns discrete ones from discrete ones.
    fn reset(
        &self,
        list: &[Spanned<String>],
        field: &str,
        scope: &Scope,
        discrete: bool,
    ) -> Result<Vec<(usize, Expr)>, ModelFileError> {
        let mut out: Vec<(usize, Expr)> = Vec::new();
        for s in list {
            let (a, start) = self.assignment(s, field)?;
            if a.kind != AssignmentKind::Set {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("a reset assigns (`{} := ...`), not a derivative", a.target),
                ));
            }
            let i = self.variable(&a, start, field, scope)?;
            if scope.is_discrete(i) != discrete {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    if discrete {
                        format!("`{}` is a real variable: a `reset` assigns it", a.target)
                    } else {
                        format!("`{}` is discrete: an `update` assigns it", a.target)
                    },
                ));
            }
            if out.iter().any(|(j, _)| *j == i) {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("`{}` is assigned twice", a.target),
                ));
            }
            let value = self.bind(&a.value, start, field, scope)?;
            if discrete {
                self.discrete_only(&value, start, field, scope)?;
            }
            out.push((i, value));
        }
        out.sort_by_key(|(i, _)| *i);
        Ok(out)
    }

    /// `Err` unless each update of an integer counter keeps it integral: its
    /// coefficients on integer counters and its constant are integers, and
    /// it reads no real-valued counter. Reason: a fractional update gives a
    /// counter values the verifier's integer reasoning says it never has.
    fn integral_updates(
        &self,
        list: &[Spanned<String>],
        update: &[(usize, Expr)],
        ints: &[usize],
        field: &str,
        scope: &Scope,
    ) -> Result<(), ModelFileError> {
        let names = Names::new(&scope.variables);
        for (i, value) in update {
            if !ints.contains(i) {
                continue;
            }
            let Ok(Some(a)) = crate::expr::Affine::of(value, &names, scope.variables.len()) else {
                continue;
            };
            let bad = a.constant.fract() != 0.0
                || a.coeffs
                    .iter()
                    .enumerate()
                    .any(|(j, &c)| c != 0.0 && (!ints.contains(&j) || c.fract() != 0.0));
            if !bad {
                continue;
            }
            let target = &scope.variables[*i];
            // The assignment's place: the list entry that assigns the target.
            let s = list
                .iter()
                .find(|s| {
                    s.get_ref()
                        .split(":=")
                        .next()
                        .is_some_and(|l| l.trim() == target)
                })
                .unwrap_or(&list[0]);
            let (a, start) = self.assignment(s, field)?;
            return Err(self.error(
                start + a.value.span.start,
                field,
                format!(
                    "`{target}` is an integer counter: its update `{value}` must have integer coefficients on integer counters and an integer constant"
                ),
            ));
        }
        Ok(())
    }

    /// `Err` unless `e` (bound) reads discrete variables only and is
    /// affine in them: what the verifier's proofs on updates and measures
    /// need.
    fn discrete_only(
        &self,
        e: &Expr,
        start: usize,
        field: &str,
        scope: &Scope,
    ) -> Result<(), ModelFileError> {
        let mut real = None;
        e.visit(&mut |x| {
            if let ExprKind::Name(n) = &x.kind
                && real.is_none()
                && scope.variables[..scope.reals].contains(n)
            {
                real = Some((n.clone(), x.span));
            }
        });
        if let Some((n, span)) = real {
            return Err(self.error(
                start + span.start,
                field,
                format!("`{n}` is a real variable: this reads discrete variables only"),
            ));
        }
        let names = Names::new(&scope.variables);
        match crate::expr::Affine::of(e, &names, scope.variables.len()) {
            Ok(Some(_)) => Ok(()),
            _ => Err(self.error(
                start + e.span.start,
                field,
                format!("`{e}` is not affine in the discrete variables"),
            )),
        }
    }

    /// A number, or an expression over the parameters.
    fn number(
        &self,
        v: &Spanned<raw::RawNumber>,
        field: &str,
        scope: &Scope,
    ) -> Result<f64, ModelFileError> {
        let text = match v.get_ref() {
            raw::RawNumber::Int(i) => return Ok(*i as f64),
            raw::RawNumber::Float(x) if x.is_finite() => return Ok(*x),
            raw::RawNumber::Float(x) => {
                return Err(self.error(v.span().start, field, format!("{x} is not finite")));
            }
            raw::RawNumber::Expr(t) => t,
        };
        let start = self.content_start(&v.span());
        let e = Expr::parse_real(text)
            .map_err(|e| self.error(start + e.span.start, field, e.to_string()))?;
        let only_parameters = Scope {
            variables: Vec::new(),
            reals: 0,
            parameters: scope.parameters.clone(),
        };
        let e = self.bind(&e, start, field, &only_parameters)?;
        let p = crate::expr::Program::compile(&e, &Names::new::<String>(&[]))
            .map_err(|err| self.error(start, field, err.to_string()))?;
        match p.constant() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.error(start, field, format!("`{text}` is not a finite number"))),
        }
    }

    fn assignment(
        &self,
        s: &Spanned<String>,
        field: &str,
    ) -> Result<(Assignment, usize), ModelFileError> {
        let start = self.content_start(&s.span());
        Assignment::parse(s.get_ref())
            .map(|a| (a, start))
            .map_err(|e| self.error(start + e.span.start, field, e.to_string()))
    }

    fn variable(
        &self,
        a: &Assignment,
        start: usize,
        field: &str,
        scope: &Scope,
    ) -> Result<usize, ModelFileError> {
        scope
            .variables
            .iter()
            .position(|v| *v == a.target)
            .ok_or_else(|| {
                self.error(
                    start + a.target_span.start,
                    field,
                    format!(
                        "`{}` is not a variable (variables: {})",
                        a.target,
                        scope.variables.join(", ")
                    ),
                )
            })
    }

    /// `[[initial]]` or `[[forbidden]]`: each a set of modes and a
    /// conjunction of affine comparisons.
    fn regions(
        &self,
        raw: &[RawRegion],
        key: &str,
        scope: &Scope,
        mode_of: &ModeOf,
    ) -> Result<Vec<Region>, ModelFileError> {
        let n = scope.variables.len();
        let names = Names::new(&scope.variables);
        let mut out = Vec::new();
        for r in raw {
            let f = format!("{key}: modes");
            let mut modes = r
                .modes
                .get_ref()
                .iter()
                .map(|m| mode_of(m, &f))
                .collect::<Result<Vec<_>, _>>()?;
            if modes.is_empty() {
                return Err(self.error(r.modes.span().start, &f, "no mode".into()));
            }
            modes.sort_unstable();
            modes.dedup();
            let mut constraints: Vec<LinearConstraint> = Vec::new();
            if let Some(s) = &r.set {
                let f = format!("{key}: set");
                let start = self.content_start(&s.span());
                let e = self.condition(s, &f, scope)?;
                for c in conjuncts(&e) {
                    let not_affine = || {
                        self.error(
                            start + c.span.start,
                            &f,
                            format!(
                                "`{c}` is not an affine comparison (a set is a conjunction \
                                 `&` of affine comparisons of the variables)"
                            ),
                        )
                    };
                    match &c.kind {
                        ExprKind::Bool(true) => continue,
                        ExprKind::Compare(..) => {}
                        _ => return Err(not_affine()),
                    }
                    match AffineComparison::of(c, &names, n) {
                        Ok(Some(AffineComparison::Linear(l))) => constraints.push(l),
                        Ok(Some(AffineComparison::Constant(true))) => {}
                        Ok(Some(AffineComparison::Constant(false))) => {
                            return Err(self.error(
                                start + c.span.start,
                                &f,
                                format!("`{c}` is false: the set is empty"),
                            ));
                        }
                        _ => return Err(not_affine()),
                    }
                }
            }
            out.push(Region { modes, constraints });
        }
        Ok(out)
    }
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}
