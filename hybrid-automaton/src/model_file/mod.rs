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
//! A `[[budget]]` (`name`, `edges`, `max`, `meaning`) is
//! [`Builder::budget`](crate::automaton::Builder::budget): the listed edges
//! may be taken at most `max` times in all in one run (the run stops with
//! `Termination::BudgetExceeded` before one more), and the verifier counts
//! every cycle through them as resolved (`spec/examples/budgeted_ball.toml`).
//!
//! A `[[let]]` (`name`, `value`, `meaning`) names a real expression over
//! the parameters, the variables and the lets before it; every expression
//! of the file may use the name, and the file is read with the let's tree
//! substituted for it, so the system has no lets left.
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
mod budget;
mod expressions;
mod lets;
mod modes;
mod raw;
mod scope;

use crate::automaton::{Ending, LinearConstraint};
use crate::expr::Expr;
use crate::system::{Decision, Model, Problem, Region, System};
pub use crate::toml_file::ModelFileError;
use crate::toml_file::Reader;
pub use lets::MAX_EXPANDED_NODES;
use raw::RawFile;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

/// Reads the model file at `path`, with the parameters of `overrides`
/// replacing the file's values (each must name a declared parameter).
///
/// # Examples
///
/// ```
/// use hybrid_automaton::model_file;
/// use std::path::Path;
///
/// let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../spec/examples/counted_ball.toml"));
/// let model = model_file::load(path, &[("bounces".to_string(), 3.0)]).unwrap();
/// assert_eq!(model.system.name, "counted-ball");
/// assert_eq!(model.system.variables, ["x", "v", "bounces_left"]);
/// ```
///
/// # Errors
///
/// A [`ModelFileError`] naming the file, the line and column and the field:
/// the file cannot be read, is not TOML, misses or misnames a field, has an
/// expression that does not parse or names what is not declared, or an
/// override names no parameter.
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
///
/// # Examples
///
/// ```
/// use hybrid_automaton::model_file;
///
/// let text = "[model]\nname = \"clock\"\nvariables = [\"t\"]\nending = \"forever\"\n\n\
///             [[mode]]\nname = \"tick\"\nflow = [\"t' = 1\"]\n\n\
///             [[initial]]\nmodes = [\"tick\"]\nset = \"t == 0\"\n";
/// let model = model_file::parse("clock.toml", text, &[]).unwrap();
/// assert_eq!(model.system.modes[0].name, "tick");
///
/// // An error names the file, the line and the field.
/// let bad = text.replace("t' = 1", "t' = ");
/// let e = model_file::parse("clock.toml", &bad, &[]).unwrap_err();
/// assert!(e.to_string().starts_with("clock.toml:8:"), "{e}");
/// ```
///
/// # Errors
///
/// As [`load`], but for the reading of the file.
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

/// The file's names: variables in order, parameters with their values,
/// and the lets read so far.
struct Scope {
    /// The real variables, then the discrete ones.
    variables: Vec<String>,
    /// How many of `variables` are real.
    reals: usize,
    parameters: BTreeMap<String, f64>,
    /// The lets, in the file's order, each with its tree bound and its
    /// own lets substituted.
    lets: Vec<(String, Expr)>,
    /// While a let is read: its name and the names of the lets after it,
    /// which it may not use.
    later: Vec<String>,
}

impl Scope {
    fn is_discrete(&self, i: usize) -> bool {
        i >= self.reals
    }
}

impl Reader<'_> {
    fn model(&self, raw: RawFile, overrides: &[(String, f64)]) -> Result<Model, ModelFileError> {
        let field = |f: &str| format!("model: {f}");
        let (scope, discrete) = self.scope(&raw, overrides)?;
        let (modes, terminal, stop_endings) = self.modes(&raw, &scope)?;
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
        let edges = self.edges(&raw, &scope, &discrete, &terminal, &mode_of)?;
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
        let variants = self.variants(&raw, &edges, &scope)?;
        let budgets = self.budgets(&raw, &edges, &scope)?;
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
            budgets,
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
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}
