//! Verdicts, the kinds of check, a check and the report of a verification.

use super::Witness;
use crate::automaton::{EdgeId, HybridAutomaton, Mode, ModeId, RelationId, VarId, VariantId};
use serde::{Deserialize, Serialize};
use std::fmt::{self, Debug};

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
/// What a check is about, by typed ID; [`Subject::text`] names it as the
/// report prints it (`mode `q2``, `edge `q2->q1``, `the graph`, a relation
/// as `` `name` (its condition)``, …).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Subject {
    /// The whole graph of modes and edges.
    Graph,
    /// One mode.
    Mode(ModeId),
    /// A set of modes (a strongly connected set), in declaration order.
    Modes(Vec<ModeId>),
    /// One edge.
    Edge(EdgeId),
    /// A declared variable.
    Variable(VarId),
    /// A declared variant.
    Variant(VariantId),
    /// A declared relation.
    Relation(RelationId),
    /// All declared relations together.
    Relations,
    /// The runs given (edge coverage).
    Runs,
    /// A mode asked about that is not the automaton's (its `Debug` text,
    /// without a string's quotes): it has no ID.
    Foreign(String),
}

impl Subject {
    /// How the report names it, by the names in `aut` (the automaton
    /// verified).
    pub fn text<Q: Mode, X>(&self, aut: &HybridAutomaton<Q, X>) -> String {
        let mode = |m: &ModeId| {
            aut.mode_at(*m)
                .map_or_else(|| format!("#{}", m.index), |q| aut.name_of(q))
        };
        match self {
            Subject::Graph => "the graph".to_string(),
            Subject::Mode(m) => format!("mode `{}`", mode(m)),
            Subject::Modes(ms) => {
                format!("{{{}}}", ms.iter().map(mode).collect::<Vec<_>>().join(", "))
            }
            Subject::Edge(e) => format!(
                "edge `{}`",
                aut.edge_label(*e)
                    .map_or_else(|| e.to_string(), str::to_string)
            ),
            Subject::Variable(v) => format!(
                "variable `{}`",
                aut.var_name(*v)
                    .map_or_else(|| v.to_string(), str::to_string)
            ),
            Subject::Variant(w) => format!(
                "variant `{}`",
                aut.variant_name(*w)
                    .map_or_else(|| w.to_string(), str::to_string)
            ),
            Subject::Relation(r) => match aut.relations.get(r.index()) {
                Some(rec) => format!("`{}` ({})", rec.name, rec.holds),
                None => r.to_string(),
            },
            Subject::Relations => "all relations together".to_string(),
            Subject::Runs => "the runs".to_string(),
            Subject::Foreign(debug) => format!("mode `{debug}`"),
        }
    }
}

/// A subject with its printed name, as the checks are built.
#[derive(Debug, Clone)]
pub(crate) struct Named {
    pub(crate) about: Subject,
    pub(crate) text: String,
}

impl Named {
    pub(crate) fn new<Q: Mode, X>(about: Subject, aut: &HybridAutomaton<Q, X>) -> Named {
        let text = about.text(aut);
        Named { about, text }
    }
}

impl Check {
    /// A check with no witness and resting on nothing.
    pub(crate) fn of(kind: CheckKind, subject: Named, verdict: Verdict, summary: String) -> Check {
        Check {
            kind,
            subject: subject.text,
            about: subject.about,
            verdict,
            summary,
            witnesses: Vec::new(),
            rests_on: Vec::new(),
            rests_on_ids: Vec::new(),
        }
    }

    /// Records that the verdict rests on `what` (a relation or a variant
    /// not itself proved), by ID and in words.
    pub(crate) fn rest_on(&mut self, what: Subject, text: String) {
        self.rests_on_ids.push(what);
        self.rests_on.push(text);
    }
}

/// One check and its outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Check {
    /// The property.
    pub kind: CheckKind,
    /// What it is about, as the report prints it ([`Subject::text`] of
    /// `about`).
    pub subject: String,
    /// What it is about, by typed ID.
    pub about: Subject,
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
    /// The same, by typed ID (`Subject::Relation` or `Subject::Variant`), in
    /// the order of `rests_on`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rests_on_ids: Vec<Subject>,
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
    ///
    /// [`VerifyOptions::collect_questions`]: super::VerifyOptions::collect_questions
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

    /// The check of `kind` about `about`, if there is one.
    pub fn check(&self, kind: CheckKind, about: &Subject) -> Option<&Check> {
        self.checks
            .iter()
            .find(|c| c.kind == kind && &c.about == about)
    }

    /// The check of `kind` whose subject prints as `subject` (`mode `q2``),
    /// if there is one: a look-up by what a reader sees, for tests and
    /// scripts; code that has the ID uses [`check`](Self::check).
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
