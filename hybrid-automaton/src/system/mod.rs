//! The neutral model every front end compiles into: a [`System`] (its
//! [`Variable`]s, [`Mode`]s with their invariants and [`Flow`]s, [`Edge`]s with
//! guards and resets, discrete counters, variants, [`Budget`]s), the [`Problem`] asked of
//! it (initial and forbidden [`Region`]s, horizon, jump bound), and the
//! [`Decision`]s its authors took, together a [`Model`].
//!
//! Front ends (`sx` for SpaceEx XML and its `.cfg`, `model_file` for
//! TOML model files, `model_file::bound` for bound model files) import
//! from here and never from each other. Expressions are the core's
//! expression language ([`crate::expr`]) over the variables' names.
//!
//! - **Flows** are one right-hand side per variable: an ODE, a
//!   discrete-time map, or urgent (no time may pass). A variable whose
//!   derivative no flow gives is a free input there ([`Mode::inputs`]): it
//!   may follow any signal within the invariant. A constant (derivative 0)
//!   is none.
//! - **Invariants** and **guards** are conditions; a missing one is `true`.
//! - **Resets** assign some variables (`x := e`) or bound them
//!   (`lo <= x' <= hi`, a nondeterministic reset, [`Edge::ranges`]); the
//!   others keep their values.
//!
//! The system runs as a [`HybridAutomaton`](crate::automaton::HybridAutomaton)
//! ([`System::automaton`], [`System::automaton_to_verify`]) and is
//! simulated from its initial set by [`simulate`](mod@simulate); [`Model::verify`]
//! runs every check of the verifier on it, as the command does.

mod automaton;
mod model;
mod service;
pub mod simulate;

pub use crate::automaton::ModeId;
pub use automaton::SystemAutomaton;
pub use model::{Decision, Model, Problem, Region};
pub use service::{SEARCH_CASES, Verification};

use crate::automaton::Ending;
use crate::expr::Expr;

/// A hybrid system as one automaton with parsed expressions over its
/// variables' names.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// The system component's id.
    pub name: String,
    /// The variables, in the order of the state vector.
    pub variables: Vec<String>,
    /// The modes (product locations), in product order.
    pub modes: Vec<Mode>,
    /// The edges (product transitions), by source mode.
    pub edges: Vec<Edge>,
    /// The modes a run may start in.
    pub initial: Vec<usize>,
    /// The terminal modes (a run ends there). An SX import has none.
    pub terminal: Vec<usize>,
    /// How runs are meant to end. An SX import runs forever: SpaceEx
    /// analyses a run up to the `.cfg`'s horizon.
    pub ending: Ending,
    /// Declared relations: conditions claimed to hold on every state, which
    /// the verifier checks and, where it proves them, uses to prune its
    /// guard checks. An SX import has none.
    pub relations: Vec<(String, Expr)>,
    /// `true` when a jump is possible only where the target's invariant
    /// holds after the reset (SpaceEx semantics: an SX import); `false`
    /// when an edge is taken wherever its guard holds and the verifier
    /// checks that it lands in the target's invariant (a model file).
    pub jumps_need_target_invariant: bool,
    /// The variables that are discrete (counters kept in the state, changed
    /// only by edges): a model file's `[[discrete]]`. An SX import has none.
    pub discrete: Vec<Discrete>,
    /// Declared variants over the discrete variables. An SX import has none.
    pub variants: Vec<Variant>,
    /// Declared budgets over edges. An SX import has none.
    pub budgets: Vec<Budget>,
    /// Declared intended zero-time cycles and stops that end a run, by mode
    /// index. An SX import declares none.
    pub time: crate::automaton::TimeDecl<usize>,
}

/// A variable of a system, as [`System::vars`] gives it: its name and
/// position in the state vector, and its declaration as a discrete
/// variable when it is one (else it is continuous).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable<'a> {
    /// Its position in the state vector ([`System::variables`]).
    pub index: usize,
    /// Its name.
    pub name: &'a str,
    /// Its declaration, when it is discrete (changed only by edges).
    pub discrete: Option<&'a Discrete>,
}

/// A discrete variable: the variable at `index`, its kind, bounds and
/// initial value. Every mode's flow leaves it unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// Its index among the variables.
    pub index: usize,
    /// Integer (a counter) or real.
    pub integer: bool,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Its value at the start of every run.
    pub initial: f64,
    /// What it counts, in words.
    pub meaning: String,
}

/// A variant: `measure` (an expression over the discrete variables)
/// decreases by at least `step` along each of `edges`.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Its name.
    pub name: String,
    /// The edges that decrease it, by name.
    pub edges: Vec<String>,
    /// The measure, as text over the discrete variables.
    pub measure: String,
    /// The least decrease per traversal.
    pub step: f64,
    /// Why it decreases, in words.
    pub meaning: String,
}

/// A budget: the edges at `edges` may be taken at most `max` times in
/// all in one run ([`Builder::budget`](crate::automaton::Builder::budget)):
/// a run that would take one more stops (`Termination::BudgetExceeded`),
/// and the verifier counts every cycle through them as resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Budget {
    /// Its name.
    pub name: String,
    /// The edges it counts, by index among [`System::edges`], ascending.
    pub edges: Vec<usize>,
    /// The most traversals of them in one run.
    pub max: u64,
    /// What it bounds, in words.
    pub meaning: String,
}

/// A mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Its name: the location names of the product joined by `.`.
    pub name: String,
    /// Its invariant (`true` if none).
    pub invariant: Expr,
    /// Its flow.
    pub flow: Flow,
    /// The most flow steps of one visit, if declared (a termination cause).
    pub dwell_budget: Option<u64>,
    /// The variables no flow of the mode gives a derivative (SpaceEx's free
    /// inputs there: any signal within the invariant), by index, ascending.
    /// Their entry in an ODE flow is `0`: a run holds the value it has (its
    /// start's, drawn in the initial set); reachability bounds them by the
    /// invariant; the verifier is not given the flow as affine.
    pub inputs: Vec<usize>,
}

/// How a mode evolves.
#[derive(Debug, Clone, PartialEq)]
pub enum Flow {
    /// `<flow>false</flow>`: no time may pass; a run leaves at once.
    Urgent,
    /// `x_i' = f_i(x)`, one right-hand side per variable, in order.
    Ode(Vec<Expr>),
    /// A discrete-time map `x_i := m_i(x)` per step (a model file's `map`),
    /// one right-hand side per variable (`x_i` itself where the file
    /// assigns none), all reading the state before the step; a step takes
    /// `period` of time. SpaceEx's format has no form for it.
    Map {
        /// The right-hand sides, one per variable.
        rows: Vec<Expr>,
        /// Time per step.
        period: f64,
    },
}

/// An edge.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// Its name, unique: the SX label if no other edge has it, else the
    /// label (or `to_<target>` for an unlabelled one) with `_1`, `_2`, ….
    pub name: String,
    /// The SX synchronisation label, if any.
    pub label: Option<String>,
    /// Source mode.
    pub source: usize,
    /// Target mode.
    pub target: usize,
    /// Its guard (`true` if none).
    pub guard: Expr,
    /// `x_i := e`, by variable index, ascending; the others keep their
    /// values.
    pub reset: Vec<(usize, Expr)>,
    /// Nondeterministic assignments `lo <= x' <= hi` (`x' >= x - 1 &
    /// x' <= x`): `x_i` takes any value in `[lo, hi]`, both read in the
    /// state before the jump; by variable index, ascending, none also in
    /// `reset`.
    pub ranges: Vec<(usize, Expr, Expr)>,
    /// `asap` (or `urgent`) in the file.
    pub asap: bool,
    /// The file's priority, if any.
    pub priority: Option<i32>,
}

impl System {
    /// `true` when the variable at `index` is discrete.
    pub fn is_discrete(&self, index: usize) -> bool {
        self.discrete.iter().any(|d| d.index == index)
    }

    /// Index of the mode called `name`.
    pub fn mode(&self, name: &str) -> Option<usize> {
        self.modes.iter().position(|m| m.name == name)
    }

    /// The name of edge `e`, if it is one of this system's (the
    /// automaton built from the system declares its edges in this order).
    pub fn edge_name(&self, e: crate::automaton::EdgeId) -> Option<&str> {
        self.edges.get(e.index()).map(|e| e.name.as_str())
    }

    /// The variables, in the order of the state vector.
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::model_file;
    ///
    /// let text = "[model]\nname = \"count\"\nvariables = [\"t\"]\nhorizon = 1.0\n\
    ///             ending = \"horizon\"\n\n\
    ///             [[discrete]]\nname = \"n\"\nmin = 0\nmax = 3\ninitial = 0\n\
    ///             meaning = \"a counter\"\n\n\
    ///             [[mode]]\nname = \"tick\"\nflow = [\"t' = 1\"]\n\n\
    ///             [[initial]]\nmodes = [\"tick\"]\nset = \"t == 0\"\n";
    /// let model = model_file::parse("count.toml", text, &[]).unwrap();
    /// let kinds: Vec<(&str, bool)> = model
    ///     .system
    ///     .vars()
    ///     .map(|v| (v.name, v.discrete.is_some()))
    ///     .collect();
    /// assert_eq!(kinds, [("t", false), ("n", true)]);
    /// ```
    pub fn vars(&self) -> impl Iterator<Item = Variable<'_>> {
        self.variables
            .iter()
            .enumerate()
            .map(|(index, name)| Variable {
                index,
                name,
                discrete: self.discrete.iter().find(|d| d.index == index),
            })
    }

    /// Index of the variable called `name`.
    pub fn variable(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v == name)
    }
}
