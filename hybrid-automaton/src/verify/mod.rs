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
mod evidence;
mod graph;
mod guards;
mod integer;
mod jumps;
mod lp;
mod options;
mod report;
mod sample;
mod sat;
mod simplex;
mod skeleton;
pub mod smtlib;
mod termination;
mod time;
mod witness;

use crate::automaton::{HybridAutomaton, Mode};

pub use evidence::{Concrete, Ids, Realisation, Witness};
pub use graph::{edge_coverage, reachability, terminal_absorbing, terminal_reachability};
pub use guards::{disjointness, exhaustiveness, relations};
pub use options::{VerifyConfig, VerifyOptions};
pub use report::{Check, CheckKind, Report, Standing, Subject, TerminationReport, Verdict};
#[cfg(feature = "proptest")]
pub use sample::Proptest;
pub use sample::{Sampler, SearchRng};
pub use termination::livelocks;
pub use witness::{Point, Violation};

/// Runs every check: graph, termination (bounds, variants, livelocks,
/// dwell), guards of every non-terminal mode (within its invariant), dead
/// edges, jump consistency, relations, and coverage when runs were given. A guard check that a relation pruned is at most
/// unverified unless that relation is proved; the termination checks use
/// proved relations only.
///
/// # Examples
///
/// ```
/// use hybrid_automaton::automaton::{Edge, Guard, HybridAutomaton, Step};
/// use hybrid_automaton::verify::{Standing, VerifyOptions, verify};
///
/// // A lamp switched off by its only edge, whose guard is `true`.
/// let aut = HybridAutomaton::<&str, [f64; 1]>::builder("lamp")
///     .variables(&["t"])
///     .mode("on", |x: &mut [f64; 1]| {
///         x[0] += 1.0;
///         Step::Advanced { dt: 1.0 }
///     })
///     .terminal("off")
///     .initial("on")
///     .edge(Edge::new("switch", "on", "off").guard(Guard::True))
///     .build()
///     .unwrap();
/// let report = verify(&aut, &VerifyOptions::new());
/// assert_eq!(report.standing(), Standing::Proved, "{report}");
/// ```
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
        lp::collect_context(&format!("disjointness of mode `{q}`", q = aut.name_of(q)));
        let disjoint = guards::disjointness_in(&ctx, q);
        lp::collect_context(&format!("exhaustiveness of mode `{q}`", q = aut.name_of(q)));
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
    time::amend_statement(aut, &mut termination, &analysis.ends, &checks);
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
/// proved (`rests_on_ids` holds the relations it used).
fn rest_on_relations<Q: Mode, X>(c: &mut Check, aut: &HybridAutomaton<Q, X>, proved: &[usize]) {
    let used = std::mem::take(&mut c.rests_on_ids);
    c.rests_on.clear();
    for what in used {
        if let Subject::Relation(r) = what
            && !proved.contains(&(r.0 as usize))
        {
            c.rest_on(
                what,
                format!("relation `{}`", aut.relations[r.0 as usize].name),
            );
        }
    }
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
