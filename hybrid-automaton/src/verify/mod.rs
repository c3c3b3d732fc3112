//! Verification of a [`HybridAutomaton`] `H = (Q, X, f, I, E, G, R)`: does
//! the graph let every execution end in a terminal mode, are the guards
//! `g(q_i, ·)` of each mode disjoint and, with the stay condition,
//! exhaustive, can every edge be taken, and does every jump land where the
//! system can be?
//!
//! Every check returns a [`Check`] with a [`Verdict`] and witnesses, never a
//! bare bool; [`verify`] runs them all into a [`Report`] (text through
//! `Display`, JSON through `serde`, with a `kind`, `subject`, `verdict`,
//! `summary` and `witnesses` per check).
//!
//! - **Graph** ([`reachability`], [`terminal_reachability`],
//!   [`terminal_absorbing`], [`livelocks`], [`edge_coverage`]): every mode
//!   reachable from `I`; every mode can reach a terminal mode; terminal modes
//!   absorbing; each strongly connected set of non-terminal modes with a
//!   cycle is a possible livelock, resolved when every cycle in it passes
//!   through an edge of a declared variant or budget (checked by removing
//!   those edges and looking for a cycle left); which edges a set of runs
//!   never took; the termination analysis (bounds and variants of declared
//!   variables, livelocks, dwell) summarised in a [`TerminationReport`]. A
//!   model declared to run forever or to a horizon
//!   ([`Ending`](crate::automaton::Ending)) needs no terminal mode, and its
//!   cycles are reported as intended.
//! - **Guards**, per source mode ([`disjointness`], [`exhaustiveness`]),
//!   decided within the mode's invariant (the states the system can be in
//!   there; see [`Builder::invariant`](crate::automaton::Builder::invariant)):
//!   two guards overlap when `I(q) ∧ g_i ∧ g_j` has a state, and a gap is a
//!   state of `I(q) ∧ ¬S(q) ∧ ¬g_1 ∧ …`.
//! - **Dead edges** ([`dead_edges`]): a guard that cannot hold within its
//!   source invariant with no guard of higher priority out of the same mode
//!   holding (the executor takes that one); atoms of a guard that are
//!   constant there are listed.
//! - **Jump consistency** ([`jump_consistency`]): every state of
//!   `g ∧ I(source)` is mapped by the reset into `I(target)`; a failure
//!   gives the state before and after the jump.
//! - **Time** (`zeno`, `deadlock`, `time progress`; see `docs/design/verify.md`):
//!   no simple cycle can be taken for ever with no time passing (unless
//!   declared intended, [`Builder::zeno_intended`](crate::automaton::Builder::zeno_intended));
//!   no mode's flow must leave where it can flow with no edge enabled
//!   (unless the stop is declared an ending,
//!   [`Builder::stop_ending`](crate::automaton::Builder::stop_ending)); and,
//!   for a model that runs to a horizon, time diverges on every run (else
//!   the statement does not name the horizon). Decided by LP on affine
//!   resets and flows and linear atoms, integer counters by branch and
//!   bound; opaque parts are unverified.
//! - **Relations** ([`relations`]): each declared relation is itself checked
//!   (by LP where its atoms are linear, by the concrete search otherwise),
//!   since a false relation would make the guard verdicts unsound.
//!
//! # How the state checks decide
//!
//! Each question is a formula over atoms, with the declared relations
//! linked to its atoms, Tseitin-encoded for a CDCL SAT solver; every full
//! truth assignment it proposes has its linear literals decided by the LP,
//! and an infeasible core of them is learnt as a clause. The cases found
//! are reported as cubes (partial assignments on which the formula is
//! already true). The linear literals are decided
//! exactly: a float LP searches, and an answer stands only with a
//! certificate checked in rational arithmetic by
//! [`certificate::check`](crate::certificate::check) (a rational point for
//! "a state", Farkas or Motzkin multipliers for "none"), so a strict set
//! however thin is not empty; a literal set without a checked certificate
//! is undecided and the check resting on it unverified. For opaque
//! atoms a concrete search over states drawn by the [`Sampler`]s given to
//! [`VerifyOptions::search`] (ranges, boxes, closures over the seeded
//! [`SearchRng`]; proptest strategies through `Proptest` with the crate's
//! `proptest` feature) looks for a state realising each
//! symbolic witness. Jumps through an affine reset into a linear invariant
//! are decided by LP on the invariant pulled back through the reset; other
//! jumps by pushing drawn states through the model's reset, which can
//! refute but never prove ([`Verdict::Unverified`] when nothing is found).
//!
//! # Witnesses
//!
//! Every point printed has been re-evaluated before it is stored. An LP
//! point is exact ([`Realisation::exact`]) only when every linear literal
//! holds at a rational point in exact arithmetic (the LP point taken
//! exactly, or projected exactly onto the closed literals active there);
//! [`Realisation::rational`] holds that point, `point` its nearest doubles.
//! One that still misses is marked `exact: false` with its largest
//! [`Violation`], and the check's summary says so. Points print and
//! serialise by variable name (`x = -100, t = 120`; in JSON an object keyed
//! by name), with Rust's shortest round-trip formatting, so the printed
//! number is the one that was evaluated.
//!
//! # Verdicts
//!
//! - [`Verdict::Fail`]: refuted, with a witness. For linear formulas the
//!   witness is an exact point; a linear overlap, gap or jump that the LP
//!   suggests but that no checked rational point shows is
//!   [`Verdict::Unverified`] instead. For opaque atoms, a symbolic overlap
//!   or gap that the search did not realise is still a failure (only a
//!   relation can rule it out), and its witness says `exact: false`.
//! - [`Verdict::Pass`]: no witness exists (each linear question answered
//!   with checked multipliers);
//!   for dead edges, the guard was shown to hold at a re-evaluated state.
//! - [`Verdict::ResolvedByPriority`]: guards overlap only between edges of
//!   different priorities; the executor takes the higher one.
//! - [`Verdict::Unverified`]: neither shown (opaque resets or atoms the
//!   search could not decide, a linear question without a checked
//!   certificate, too many atoms).
//!
//! Relations prune a search when they share atoms with its formula
//! (directly or through other relations). Linear atoms of unrelated
//! relations still constrain the same reals, which the pruning does not
//! see: that can only add witnesses, never hide one. The cost follows the
//! assignments the SAT solver proposes and the LPs that refute them (a few
//! per learnt clause), not the `2^n` assignments; a formula of more than
//! [`VerifyConfig::max_atoms`] atoms is left unverified, and says so.
//!
//! ```
//! use hybrid_automaton::automaton::*;
//! use hybrid_automaton::verify::{self, CheckKind, Concrete, Verdict, VerifyOptions, Witness};
//!
//! // Two guards out of `idle` that both hold for x in [1, 2].
//! let h: HybridAutomaton<&str, [f64; 1]> = HybridAutomaton::builder("overlap")
//!     .mode("idle", |_: &mut [f64; 1]| Step::Advanced { dt: 1.0 })
//!     .terminal("a")
//!     .terminal("b")
//!     .initial("idle")
//!     .linear_atom("BELOW_2", None, vec![1.0], Cmp::Le, 2.0)
//!     .linear_atom("ABOVE_1", None, vec![1.0], Cmp::Ge, 1.0)
//!     .edge(Edge::new("to_a", "idle", "a").guard(Guard::atom("BELOW_2")))
//!     .edge(Edge::new("to_b", "idle", "b").guard(Guard::atom("ABOVE_1")))
//!     .build()
//!     .unwrap();
//! let report = verify::verify(&h, &VerifyOptions::new());
//! let check = report.find(CheckKind::Disjointness, "mode `idle`").unwrap();
//! assert_eq!(check.verdict, Verdict::Fail);
//! let Witness::Overlap { at, .. } = &check.witnesses[0] else { unreachable!() };
//! assert_eq!(at.concrete, Concrete::Point);
//! let x = at.point.as_ref().unwrap().get("x0").unwrap();
//! assert!((1.0..=2.0).contains(&x));
//! ```

mod assignments;
mod cubes;
mod dead;
mod graph;
mod guards;
mod integer;
mod jumps;
mod lp;
mod sample;
mod sat;
mod simplex;
mod skeleton;
pub mod smtlib;
mod termination;
mod time;
mod witness;

use crate::automaton::{HybridAutomaton, Mode};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::{self, Debug};

pub use graph::{edge_coverage, reachability, terminal_absorbing, terminal_reachability};
pub use guards::{disjointness, exhaustiveness, relations};
#[cfg(feature = "proptest")]
pub use sample::Proptest;
pub use sample::{Sampler, SearchRng};
pub use termination::livelocks;
pub use witness::{Point, Violation};

/// The outcome of one check: proved (pass, or resolved by a proved
/// priority, variant or budget), failed (with a witness), or unverified
/// (neither shown; the summary says why).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The property holds.
    Pass,
    /// The property fails; the witnesses show where.
    Fail,
    /// Guards overlap, but only between edges of different priorities.
    ResolvedByPriority,
    /// Bounded by proved variants (declared, or found by the verifier).
    ResolvedByVariant,
    /// Bounded by a budget (a termination cause: a run that exhausts it
    /// stops), and proved variants.
    ResolvedByBudget,
    /// Nothing contradicted the property, but it could not be shown (an
    /// opaque relation the search did not break, an opaque measure, too
    /// many atoms, a witness not confirmed): at most this for a check that
    /// rests on anything unverified.
    Unverified,
}

/// The three values a verdict reduces to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Standing {
    /// Shown to hold.
    Proved,
    /// Neither shown nor refuted.
    Unverified,
    /// Refuted with a witness.
    Failed,
}

impl Verdict {
    /// `true` only when the property was shown: pass, or resolved by a
    /// priority, a variant or a budget. [`Verdict::Unverified`] is not ok.
    pub fn ok(self) -> bool {
        self.is_proved()
    }

    /// Pass, or resolved by a priority, a variant or a budget.
    pub fn is_proved(self) -> bool {
        self.standing() == Standing::Proved
    }

    /// [`Verdict::Fail`].
    pub fn is_failed(self) -> bool {
        self == Verdict::Fail
    }

    /// [`Verdict::Unverified`].
    pub fn is_unverified(self) -> bool {
        self == Verdict::Unverified
    }

    /// Proved, failed or unverified.
    pub fn standing(self) -> Standing {
        match self {
            Verdict::Fail => Standing::Failed,
            Verdict::Unverified => Standing::Unverified,
            _ => Standing::Proved,
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::ResolvedByPriority => "resolved by priority",
            Verdict::ResolvedByVariant => "resolved by variant",
            Verdict::ResolvedByBudget => "resolved by budget",
            Verdict::Unverified => "unverified",
        })
    }
}

/// Which property a check is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckKind {
    /// Every mode reachable from an initial mode.
    Reachability,
    /// Every mode can reach a terminal mode.
    TerminalReachability,
    /// Terminal modes have no outgoing edge.
    TerminalAbsorbing,
    /// A strongly connected set of non-terminal modes: are its cycles bounded?
    Livelock,
    /// A declared variable stays within its declared bounds.
    Bounds,
    /// A declared variant decreases on each of its edges and is bounded
    /// below there.
    Variant,
    /// How long a mode can stay in one visit.
    Dwell,
    /// Pairwise disjointness of the guards out of one mode.
    Disjointness,
    /// The guards out of one mode plus its stay condition cover every case.
    Exhaustiveness,
    /// A declared relation between atoms holds.
    Relation,
    /// Every state in which an edge can be taken is mapped by its reset
    /// into the target's invariant.
    JumpConsistency,
    /// An edge's guard can hold within its source invariant.
    DeadEdge,
    /// Every edge was taken by some run.
    Coverage,
    /// No cycle of edges can be taken for ever with no time passing.
    Zeno,
    /// No state where the flow must leave the mode with no edge enabled.
    Deadlock,
    /// Time diverges on every run (needed for a horizon to end each run).
    TimeProgress,
}

impl fmt::Display for CheckKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CheckKind::Reachability => "reachability",
            CheckKind::TerminalReachability => "terminal reachability",
            CheckKind::TerminalAbsorbing => "terminal modes absorbing",
            CheckKind::Livelock => "livelock",
            CheckKind::Bounds => "bounds",
            CheckKind::Variant => "variant",
            CheckKind::Dwell => "dwell",
            CheckKind::Disjointness => "disjointness",
            CheckKind::Exhaustiveness => "exhaustiveness",
            CheckKind::Relation => "relation",
            CheckKind::JumpConsistency => "jump consistency",
            CheckKind::DeadEdge => "dead edge",
            CheckKind::Coverage => "edge coverage",
            CheckKind::Zeno => "zeno",
            CheckKind::Deadlock => "deadlock",
            CheckKind::TimeProgress => "time progress",
        })
    }
}

/// Whether and how a symbolic witness was realised by a concrete state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "status")]
pub enum Concrete {
    /// The LP point realises it: every atom involved is linear, and the
    /// point (made exact, see [`Realisation::exact`]) satisfies each as the
    /// model evaluates it.
    Point,
    /// Every atom involved is linear, but no point was found that satisfies
    /// them all in exact arithmetic: the LP's word was not backed by a
    /// checked certificate (an undecided question).
    Inexact,
    /// A state drawn from the search strategies realises it (`Debug` text).
    Found {
        /// The state.
        state: String,
    },
    /// The search drew `cases` states and none realised it.
    NotFound {
        /// States drawn.
        cases: u32,
    },
    /// Opaque atoms are involved and no search strategy was given.
    NotSearched,
}

impl fmt::Display for Concrete {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Concrete::Point => f.write_str("realised by the LP point"),
            Concrete::Inexact => f.write_str("no point satisfies it as evaluated"),
            Concrete::Found { state } => write!(f, "realised by state {state}"),
            Concrete::NotFound { cases } => write!(f, "no state found in {cases} cases"),
            Concrete::NotSearched => f.write_str("not searched (no strategy given)"),
        }
    }
}

/// A truth assignment of atoms and what realises it.
///
/// Every point and state here was re-evaluated with the model's own
/// evaluation of its atoms before it was stored: `exact` says whether it
/// has the property it witnesses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Realisation {
    /// Truth value of each atom involved (`A'` is atom `A` after a jump).
    pub assignment: BTreeMap<String, bool>,
    /// The point of the state's reals, by variable name: the LP point (made
    /// exact where it could be), or the reals of the state found.
    pub point: Option<Point>,
    /// `true` when `point` (or the state found) was re-evaluated and has
    /// the property it is a witness of; `false` for a symbolic witness no
    /// state realised, and for an LP point that misses a constraint.
    pub exact: bool,
    /// For an inexact LP point: the constraint it misses by most.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violation: Option<Violation>,
    /// For an exact LP point: the rational point at which every linear
    /// literal was checked in exact arithmetic (`point` holds its nearest
    /// doubles), by variable name, each value a string such as `"1/3"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rational: Option<BTreeMap<String, String>>,
    /// Whether a concrete state realises the assignment.
    pub concrete: Concrete,
}

impl Realisation {
    /// `true` when a point or a state realises it.
    pub fn realised(&self) -> bool {
        self.exact && matches!(self.concrete, Concrete::Point | Concrete::Found { .. })
    }
}

impl fmt::Display for Realisation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lits: Vec<String> = self
            .assignment
            .iter()
            .map(|(a, v)| if *v { a.clone() } else { format!("!{a}") })
            .collect();
        write!(f, "{{{}}}", lits.join(", "))?;
        if let Some(p) = &self.point {
            write!(f, " at {p}")?;
        }
        write!(f, "; {}", self.concrete)?;
        if let Some(v) = &self.violation {
            write!(f, " (not exact: {v})")?;
        }
        Ok(())
    }
}

/// Evidence attached to a check. Serialised with a `kind` tag; the
/// witnesses about states carry `edges` (the edges concerned), `point` (by
/// variable name) and `exact` at the top level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Witness {
    /// Modes that fail (or are involved in) the property.
    Modes {
        /// The modes.
        modes: Vec<String>,
    },
    /// A set of modes and edges: a strongly connected set, or one cycle in it.
    Cycle {
        /// The modes.
        modes: Vec<String>,
        /// The edges.
        edges: Vec<String>,
    },
    /// Two edges out of one mode whose guards both hold (within the mode's
    /// invariant).
    Overlap {
        /// The two edges.
        edges: Vec<String>,
        /// `true` when their priorities differ, so the executor takes one.
        resolved_by_priority: bool,
        /// Where they overlap.
        #[serde(flatten)]
        at: Realisation,
    },
    /// A case, within the mode's invariant, in which no outgoing guard and
    /// not the stay condition holds.
    Gap {
        /// The mode's outgoing edges (none of which is enabled there).
        edges: Vec<String>,
        /// The case.
        #[serde(flatten)]
        at: Realisation,
    },
    /// A case in which a relation is false.
    Counterexample {
        /// The case.
        #[serde(flatten)]
        at: Realisation,
    },
    /// A jump that lands outside the target's invariant: the state before
    /// (in the guard and the source invariant) and after the reset.
    Landing {
        /// The edge.
        edges: Vec<String>,
        /// The state before the jump.
        #[serde(flatten)]
        at: Realisation,
        /// The reals after the reset, by name (`None` when no state was
        /// found).
        after: Option<Point>,
        /// The state after the reset, when it was a drawn state (`Debug` text).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        after_state: Option<String>,
    },
    /// An edge whose guard cannot hold within its source invariant.
    Dead {
        /// The edge.
        edges: Vec<String>,
    },
    /// A state in which an edge's guard holds within its source invariant.
    Live {
        /// The edge.
        edges: Vec<String>,
        /// The state.
        #[serde(flatten)]
        at: Realisation,
    },
    /// An atom of an edge's guard that is constant within the source
    /// invariant.
    Vacuous {
        /// The edge.
        edges: Vec<String>,
        /// The atom.
        atom: String,
        /// The value it always has there.
        value: bool,
    },
    /// Edges that no run took.
    Untaken {
        /// The edges.
        edges: Vec<String>,
    },
    /// A jump of the discrete skeleton: the declared variables before and
    /// after it, and how it is reached (empty when not confirmed).
    Jump {
        /// The edge.
        edge: String,
        /// Variables before the jump, by name.
        before: BTreeMap<String, f64>,
        /// Variables after the declared update, by name.
        after: BTreeMap<String, f64>,
        /// From an initial mode: `q1 -(q1->q2)->`, …, ending in the source.
        path: Vec<String>,
    },
    /// An infinite run of the discrete skeleton: a path to a state, then a
    /// cycle back to it.
    Lasso {
        /// From an initial mode to the cycle's first state.
        prefix: Vec<String>,
        /// The cycle, move by move.
        cycle: Vec<String>,
        /// The variables on the cycle, by name.
        at: BTreeMap<String, f64>,
    },
    /// A cycle taken for ever at one instant: the state it starts from and
    /// comes back to.
    Zeno {
        /// The cycle's edges, in order.
        edges: Vec<String>,
        /// The state, by variable name.
        point: Point,
    },
    /// A state where the flow of a mode leaves where it can flow with no
    /// edge enabled.
    Deadlock {
        /// The mode.
        mode: String,
        /// Its outgoing edges (none enabled there).
        edges: Vec<String>,
        /// The state, by variable name.
        point: Point,
    },
    /// A mode that can stay: the atoms where it does, and how it is reached.
    Stay {
        /// The mode.
        mode: String,
        /// Truth of the mode's atoms where it stays.
        assignment: BTreeMap<String, bool>,
        /// The declared variables there (or the reals of an LP point).
        at: BTreeMap<String, f64>,
        /// From an initial mode (empty when not confirmed).
        path: Vec<String>,
    },
}

impl Witness {
    /// The state-level part of the witness, if it has one.
    pub fn realisation(&self) -> Option<&Realisation> {
        match self {
            Witness::Overlap { at, .. }
            | Witness::Gap { at, .. }
            | Witness::Counterexample { at }
            | Witness::Landing { at, .. }
            | Witness::Live { at, .. } => Some(at),
            _ => None,
        }
    }
}

fn values(v: &BTreeMap<String, f64>) -> String {
    v.iter()
        .map(|(k, x)| format!("{k} = {x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl fmt::Display for Witness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Witness::Modes { modes } => write!(f, "modes {}", modes.join(", ")),
            Witness::Cycle { modes, edges } => {
                write!(
                    f,
                    "modes {} via edges {}",
                    modes.join(", "),
                    edges.join(", ")
                )
            }
            Witness::Overlap {
                edges,
                resolved_by_priority,
                at,
            } => {
                write!(f, "edges {} both hold at {at}", edges.join(" and "))?;
                if *resolved_by_priority {
                    f.write_str(" (priorities differ)")?;
                }
                Ok(())
            }
            Witness::Gap { at, .. } => write!(f, "nothing holds at {at}"),
            Witness::Counterexample { at } => write!(f, "false at {at}"),
            Witness::Landing {
                edges,
                at,
                after,
                after_state,
            } => {
                write!(f, "edge {} from {at}", edges.join(", "))?;
                match (after, after_state) {
                    (Some(p), _) if !p.coordinates.is_empty() => write!(f, " lands at {p}"),
                    (_, Some(s)) => write!(f, " lands in state {s}"),
                    _ => Ok(()),
                }
            }
            Witness::Dead { edges } => write!(f, "never enabled: {}", edges.join(", ")),
            Witness::Live { edges, at } => write!(f, "edge {} enabled at {at}", edges.join(", ")),
            Witness::Vacuous { atom, value, .. } => {
                write!(f, "atom `{atom}` is always {value} there")
            }
            Witness::Untaken { edges } => write!(f, "never taken: {}", edges.join(", ")),
            Witness::Jump {
                edge,
                before,
                after,
                path,
            } => {
                write!(
                    f,
                    "edge {edge} from {{{}}} to {{{}}}",
                    values(before),
                    values(after)
                )?;
                if !path.is_empty() {
                    write!(f, ", reached by {}", path.join(" "))?;
                }
                Ok(())
            }
            Witness::Lasso { prefix, cycle, at } => write!(
                f,
                "run {} then for ever {} (at {{{}}})",
                prefix.join(" "),
                cycle.join(" "),
                values(at)
            ),
            Witness::Zeno { edges, point } => write!(
                f,
                "from {point}, {} again and again at one instant",
                edges.join(" ")
            ),
            Witness::Deadlock { mode, edges, point } => write!(
                f,
                "{mode} stops at {point}: its flow leaves with none of {} enabled",
                if edges.is_empty() {
                    "its edges (it has none)".to_string()
                } else {
                    edges.join(", ")
                }
            ),
            Witness::Stay {
                mode,
                assignment,
                at,
                path,
            } => {
                let lits: Vec<String> = assignment
                    .iter()
                    .map(|(a, v)| if *v { a.clone() } else { format!("!{a}") })
                    .collect();
                write!(f, "{mode} stays where {{{}}}", lits.join(", "))?;
                if !at.is_empty() {
                    write!(f, " at {{{}}}", values(at))?;
                }
                if !path.is_empty() {
                    write!(f, ", reached by {}", path.join(" "))?;
                }
                Ok(())
            }
        }
    }
}

/// One check and its outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Check {
    /// The property.
    pub kind: CheckKind,
    /// What it is about (a mode, a relation, the whole graph).
    pub subject: String,
    /// The outcome.
    pub verdict: Verdict,
    /// One sentence.
    pub summary: String,
    /// Evidence.
    pub witnesses: Vec<Witness>,
    /// What the verdict rests on that is not itself proved (relations,
    /// variants); a check with any is at most unverified.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rests_on: Vec<String>,
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{}] {}, {}: {}",
            self.verdict, self.kind, self.subject, self.summary
        )?;
        if !self.rests_on.is_empty() {
            write!(f, " [rests on {}]", self.rests_on.join(", "))?;
        }
        for w in &self.witnesses {
            write!(f, "\n      - {w}")?;
        }
        Ok(())
    }
}

/// How every run of the automaton ends, as far as the termination checks
/// (bounds, variants, livelocks, dwell) show.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminationReport {
    /// Pass when every termination check is proved; Fail when one fails;
    /// Unverified otherwise.
    pub verdict: Verdict,
    /// One sentence: `every run ends in q5, q6 or the step budget of q2`.
    pub statement: String,
    /// The causes: terminal modes, dwell and edge budgets, stops with no
    /// edge enabled.
    pub ends: Vec<String>,
    /// Which runs each budget ends, and what lies outside the model.
    pub notes: Vec<String>,
}

/// All checks of one automaton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Report {
    /// The automaton's name.
    pub automaton: String,
    /// What the checks could and could not see in this model (which atoms
    /// are linear, which modes have invariants, which resets are affine).
    #[serde(default)]
    pub notes: Vec<String>,
    /// The checks: graph, termination, then per mode, per edge, relations,
    /// coverage.
    pub checks: Vec<Check>,
    /// How every run ends.
    pub termination: TerminationReport,
    /// Every question decided, with its answer and certificate, when
    /// [`VerifyOptions::collect_questions`] asked for them (not part of the
    /// serialised report).
    #[serde(skip)]
    pub questions: Vec<crate::certificate::Decided>,
}

impl Report {
    /// `true` when every check is proved (none failed, none unverified).
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.verdict.is_proved())
    }

    /// The failed checks.
    pub fn failures(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| c.verdict.is_failed())
    }

    /// The unverified checks.
    pub fn unverified(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| c.verdict.is_unverified())
    }

    /// Failed if any check fails, else unverified if any is, else proved.
    pub fn standing(&self) -> Standing {
        self.checks
            .iter()
            .map(|c| c.verdict.standing())
            .max()
            .unwrap_or(Standing::Proved)
    }

    /// The checks of `kind`.
    pub fn of_kind(&self, kind: CheckKind) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(move |c| c.kind == kind)
    }

    /// The check of `kind` about `subject`, if there is one.
    pub fn find(&self, kind: CheckKind, subject: &str) -> Option<&Check> {
        self.checks
            .iter()
            .find(|c| c.kind == kind && c.subject == subject)
    }

    /// The report as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "verification of `{}`: {} checks, {} failed, {} unverified",
            self.automaton,
            self.checks.len(),
            self.failures().count(),
            self.unverified().count()
        )?;
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        for c in &self.checks {
            writeln!(f, "  {c}")?;
        }
        let t = &self.termination;
        writeln!(f, "termination [{}]: {}", t.verdict, t.statement)?;
        for n in &t.notes {
            writeln!(f, "  - {n}")?;
        }
        Ok(())
    }
}

/// Plain settings of the verifier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerifyConfig {
    /// Most atoms one check's formula may mention; beyond, the check is
    /// [`Verdict::Unverified`] and says so. The SAT search has no blow-up
    /// in the atoms alone, so the default (4096) is a guard against
    /// runaway models, not a working limit. The termination analysis
    /// enumerates a mode's assignments, for at most 16 atoms.
    pub max_atoms: usize,
    /// Most gap or counterexample witnesses listed per check.
    pub max_witnesses: usize,
    /// A hint to the float search only: when the largest margin of the
    /// strict rows is at or below it, multipliers proving "no point" are
    /// looked for before points. It decides nothing: every answer rests on
    /// a certificate checked in exact arithmetic (see the module docs).
    pub lp_tolerance: f64,
    /// Seed of the concrete search.
    pub seed: u64,
    /// Most abstract states `(mode, variables, budgets used)` explored to
    /// confirm a termination witness.
    pub max_states: usize,
}

impl Default for VerifyConfig {
    fn default() -> Self {
        VerifyConfig {
            max_atoms: 4096,
            max_witnesses: 8,
            lp_tolerance: 1e-7,
            seed: 0x5eed,
            max_states: 200_000,
        }
    }
}

/// What [`verify`] needs beyond the automaton: settings, the samplers of
/// the search for opaque atoms, and runs whose edge coverage to report.
pub struct VerifyOptions<X> {
    /// Plain settings.
    pub config: VerifyConfig,
    pub(crate) generators: Vec<(Box<dyn Sampler<X>>, u32)>,
    pub(crate) debug: Option<fn(&X) -> String>,
    pub(crate) clone: Option<fn(&X) -> X>,
    pub(crate) coverage: Option<BTreeMap<String, u64>>,
    pub(crate) collect: bool,
}

impl<X> Default for VerifyOptions<X> {
    fn default() -> Self {
        VerifyOptions {
            config: VerifyConfig::default(),
            generators: Vec::new(),
            debug: None,
            clone: None,
            coverage: None,
            collect: false,
        }
    }
}

fn debug_text<X: Debug>(x: &X) -> String {
    format!("{x:?}")
}

impl<X: 'static> VerifyOptions<X> {
    /// Default settings, no search, no coverage.
    pub fn new() -> Self {
        Self::default()
    }

    /// Replaces the settings.
    pub fn config(mut self, config: VerifyConfig) -> Self {
        self.config = config;
        self
    }

    /// Adds a search: `cases` states drawn from `sampler` (deterministically,
    /// from [`VerifyConfig::seed`], through one [`SearchRng`] that the
    /// samplers draw from in the order they were added) are used to realise
    /// symbolic witnesses and to try to break relations. May be called
    /// several times. A draw of `None` counts as a case with no state.
    pub fn search(mut self, sampler: impl Sampler<X> + 'static, cases: u32) -> Self
    where
        X: Clone + Debug,
    {
        self.generators.push((Box::new(sampler), cases));
        self.debug = Some(debug_text::<X>);
        self.clone = Some(X::clone);
        self
    }

    /// Keeps every question the exact decision procedure was asked, with
    /// its answer and certificate, in [`Report::questions`] (off by
    /// default: a model asks thousands).
    pub fn collect_questions(mut self, on: bool) -> Self {
        self.collect = on;
        self
    }

    /// Adds the edge counts of one run (`Run::edge_counts`) to the coverage
    /// check; with none added, coverage is not checked.
    pub fn coverage<'c>(
        mut self,
        edge_counts: impl IntoIterator<Item = &'c (String, u64)>,
    ) -> Self {
        let map = self.coverage.get_or_insert_with(BTreeMap::new);
        for (label, n) in edge_counts {
            *map.entry(label.clone()).or_insert(0) += n;
        }
        self
    }
}

/// Runs every check: graph, termination (bounds, variants, livelocks,
/// dwell), guards of every non-terminal mode (within its invariant), dead
/// edges, jump consistency, relations, and coverage when runs were given. A guard check that a relation pruned is at most
/// unverified unless that relation is proved; the termination checks use
/// proved relations only.
pub fn verify<Q: Mode, X: 'static>(aut: &HybridAutomaton<Q, X>, opts: &VerifyOptions<X>) -> Report {
    if opts.collect {
        lp::collect_start(aut.variables());
    }
    let ctx = guards::Context::new(aut, opts);
    lp::collect_context("relations");
    let relations = guards::relations_in(&ctx);
    let proved: Vec<usize> = (0..aut.relations.len())
        .filter(|&r| relations.get(r).is_some_and(|c| c.verdict.is_proved()))
        .collect();
    let mut checks = vec![
        reachability(aut),
        terminal_reachability(aut),
        terminal_absorbing(aut),
    ];
    lp::collect_context("termination");
    let analysis = termination::analyse(aut, proved.clone(), &opts.config);
    checks.extend(analysis.checks);
    for q in aut.modes().filter(|&q| !aut.is_terminal(q)) {
        lp::collect_context(&format!("disjointness of mode `{q}`"));
        let disjoint = guards::disjointness_in(&ctx, q);
        lp::collect_context(&format!("exhaustiveness of mode `{q}`"));
        let exhaustive = guards::exhaustiveness_in(&ctx, q);
        for mut c in [disjoint, exhaustive] {
            rest_on_relations(&mut c, aut, &proved);
            checks.push(c);
        }
    }
    lp::collect_context("dead edges");
    checks.extend(dead::dead_edges_in(&ctx));
    lp::collect_context("time");
    let bounded = time::bounded_edges(aut, &checks);
    checks.push(time::zeno(&ctx, &bounded));
    checks.extend(time::deadlocks(&ctx));
    if matches!(aut.ending(), crate::automaton::Ending::Horizon { .. }) {
        checks.push(time::time_progress(&ctx, &bounded));
    }
    let mut termination = analysis.report;
    time::amend_statement(aut, &mut termination, &checks);
    lp::collect_context("jump consistency");
    for mut c in jumps::jumps_in(&ctx) {
        rest_on_relations(&mut c, aut, &proved);
        checks.push(c);
    }
    checks.extend(relations);
    if let Some(cov) = &opts.coverage {
        checks.push(graph::coverage_of(aut, cov));
    }
    Report {
        automaton: aut.name().to_string(),
        notes: notes(aut, &opts.config),
        checks,
        termination,
        questions: if opts.collect {
            lp::collect_take()
        } else {
            Vec::new()
        },
    }
}

/// Downgrades a proved check whose pruning used a relation that is not
/// proved (`rests_on` holds the names of the relations it used).
fn rest_on_relations<Q: Mode, X>(c: &mut Check, aut: &HybridAutomaton<Q, X>, proved: &[usize]) {
    let unproved: Vec<String> = c
        .rests_on
        .iter()
        .filter(|name| {
            !aut.relations
                .iter()
                .enumerate()
                .any(|(i, r)| &r.name == *name && proved.contains(&i))
        })
        .map(|n| format!("relation `{n}`"))
        .collect();
    c.rests_on = unproved;
    if !c.rests_on.is_empty() && c.verdict.is_proved() {
        c.verdict = Verdict::Unverified;
        c.summary = format!(
            "{}; it rests on {}, which is not proved",
            c.summary,
            c.rests_on.join(", ")
        );
    }
}

/// Jump consistency of every edge: each state in which it can be taken
/// (its guard within the source invariant) is mapped by its reset into the
/// target's invariant. Decided by LP for identity and affine resets into a
/// linear invariant; otherwise by pushing drawn states through the reset,
/// [`Verdict::Unverified`] when none lands outside.
pub fn jump_consistency<Q: Mode, X: 'static>(
    aut: &HybridAutomaton<Q, X>,
    opts: &VerifyOptions<X>,
) -> Vec<Check> {
    jumps::jumps_in(&guards::Context::new(aut, opts))
}

/// One check per edge: [`Verdict::Fail`] when its guard cannot hold within
/// the source invariant (the edge is dead), [`Verdict::Pass`] with a
/// witness state where it holds, [`Verdict::Unverified`] otherwise. Guard
/// atoms that are constant within the invariant are listed as
/// [`Witness::Vacuous`].
pub fn dead_edges<Q: Mode, X: 'static>(
    aut: &HybridAutomaton<Q, X>,
    opts: &VerifyOptions<X>,
) -> Vec<Check> {
    dead::dead_edges_in(&guards::Context::new(aut, opts))
}

/// What the checks can see in `aut`: printed at the head of the report.
fn notes<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, _config: &VerifyConfig) -> Vec<String> {
    use crate::automaton::AtomKind;
    let total = aut.atoms.len();
    let linear = aut
        .atoms()
        .filter(|a| matches!(a.kind, AtomKind::Linear(_)))
        .count();
    let mut out = Vec::new();
    if total > 0 && linear == 0 {
        out.push(format!(
            "all {total} atoms are opaque: guards are decided over truth assignments of the atoms \
             (pruned by the declared relations), no LP applies, and witnesses are drawn states"
        ));
    } else if linear > 0 {
        out.push(format!(
            "{linear} of {total} atoms are linear over ({}): searched by LP and decided only by \
             a certificate checked in exact arithmetic (a rational point, or Farkas \
             multipliers); a point printed is exact only when so checked",
            aut.variables().join(", "),
        ));
    }
    let flowing: Vec<Q> = aut.modes().collect();
    let with_inv = flowing
        .iter()
        .filter(|&&q| {
            aut.invariant(q)
                .is_some_and(|g| *g != crate::automaton::Guard::True)
        })
        .count();
    if with_inv == 0 {
        out.push(
            "no mode declares an invariant: the guard checks range over every state, and every \
             jump lands in its target's (trivial) invariant"
                .to_string(),
        );
    } else {
        let count =
            |k: crate::automaton::ResetKind| aut.edges().filter(|e| e.reset_kind == k).count();
        let opaque = count(crate::automaton::ResetKind::Opaque);
        let partly = count(crate::automaton::ResetKind::PartlyAffine);
        let partly = if partly == 0 {
            String::new()
        } else {
            format!(
                " and {partly} affine in some variables only (decided by LP where the target's \
                 invariant reads no other)"
            )
        };
        out.push(format!(
            "{with_inv} of {} modes declare an invariant; {opaque} of {} resets are opaque \
             functions (their jumps are checked on drawn states only){partly}",
            flowing.len(),
            aut.edges().count()
        ));
    }
    let ending = aut.ending();
    if ending.cycles() {
        out.push(format!(
            "the model {ending}: reaching a terminal mode is not required and its cycles are intended"
        ));
    }
    out
}
