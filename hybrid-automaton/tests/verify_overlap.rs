//! A deliberately overlapping model: a tank whose `refill` and `shutdown`
//! guards both hold when the level is very low. The verifier reports the
//! overlap with a concrete witness; removing the overlap, or giving
//! `shutdown` a priority, makes the check pass.

use hybrid_automaton::automaton::{Builder, Cmp, Edge, Guard, HybridAutomaton, Step};
use hybrid_automaton::verify::{
    CheckKind, Concrete, Sampler, SearchRng, Verdict, VerifyOptions, Witness, disjointness,
    relations, verify,
};
use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Tank {
    Drain,
    Refill,
    Off,
}

impl fmt::Display for Tank {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// The state: the level in the tank (opaque atoms read it).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Level(f64);

fn g(s: &str) -> Guard {
    Guard::parse(s).unwrap()
}

/// `refill` when LOW, `shutdown` when EMPTY: EMPTY implies LOW, so they
/// overlap below 0.5.
fn tank(refill: &str, shutdown_priority: Option<i32>) -> Builder<Tank, Level> {
    HybridAutomaton::builder("tank")
        .mode(Tank::Drain, |x: &mut Level| {
            x.0 -= 0.3;
            Step::Advanced { dt: 1.0 }
        })
        .mode(Tank::Refill, |x: &mut Level| {
            x.0 += 1.0;
            Step::Advanced { dt: 1.0 }
        })
        .terminal(Tank::Off)
        .initial(Tank::Drain)
        .atom("LOW", None, "level below 2", |x: &Level| x.0 < 2.0)
        .atom("EMPTY", None, "level below 0.5", |x: &Level| x.0 < 0.5)
        .atom("FULL", None, "level above 8", |x: &Level| x.0 > 8.0)
        .edge(Edge::new("refill", Tank::Drain, Tank::Refill).guard(g(refill)))
        .edge(
            Edge::new("shutdown", Tank::Drain, Tank::Off)
                .guard(g("EMPTY"))
                .priority(shutdown_priority),
        )
        .edge(Edge::new("stop", Tank::Refill, Tank::Drain).guard(g("FULL")))
}

fn levels() -> impl Sampler<Level> {
    |rng: &mut SearchRng| Some(Level(rng.uniform(-1.0, 10.0)))
}

fn opts() -> VerifyOptions<Level> {
    VerifyOptions::new().search(levels(), 500)
}

#[test]
fn the_overlap_is_reported_with_a_concrete_witness() {
    let h = tank("LOW", None).build().unwrap();
    let c = disjointness(&h, Tank::Drain, &opts());
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    assert_eq!(c.witnesses.len(), 1);
    let Witness::Overlap {
        edges,
        resolved_by_priority,
        at,
        ids,
    } = &c.witnesses[0]
    else {
        panic!("{c}");
    };
    assert_eq!(edges, &["refill", "shutdown"]);
    // The typed IDs are the mode's and the two edges', in the same order.
    assert_eq!(ids.mode_ids, [h.mode_id(Tank::Drain).unwrap()]);
    let by_id: Vec<&str> = ids
        .edge_ids
        .iter()
        .map(|&e| h.edge_label(e).unwrap())
        .collect();
    assert_eq!(by_id, *edges);
    assert!(!resolved_by_priority);
    assert!(at.assignment["LOW"]);
    assert!(at.assignment["EMPTY"]);
    // The witness is a real state in both guards.
    let Concrete::Found { state } = &at.concrete else {
        panic!("{c}");
    };
    let level: f64 = state
        .trim_start_matches("Level(")
        .trim_end_matches(')')
        .parse()
        .unwrap();
    assert!(level < 0.5, "{state}");
    let x = Level(level);
    assert_eq!(h.eval_guard(&g("LOW"), &x), Some(true));
    assert_eq!(h.eval_guard(&g("EMPTY"), &x), Some(true));
    // The whole report fails because of it, and says so in text and JSON.
    let report = verify(&h, &opts());
    assert!(!report.passed());
    assert!(
        report
            .to_string()
            .contains("edges refill and shutdown both hold")
    );
    let j = report.to_json();
    assert!(
        j["checks"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["kind"] == "disjointness" && c["verdict"] == "fail")
    );
}

#[test]
fn without_a_search_the_overlap_is_reported_but_not_a_refutation() {
    // The truth values allow the overlap, but no state shows it: not a
    // fail (the atoms might be impossible together), not a pass either.
    let h = tank("LOW", None).build().unwrap();
    let c = disjointness(&h, Tank::Drain, &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Unverified, "{c}");
    assert!(c.summary.contains("no state was found"), "{c}");
    let Witness::Overlap { at, .. } = &c.witnesses[0] else {
        panic!()
    };
    assert_eq!(at.concrete, Concrete::NotSearched);
}

#[test]
fn removing_the_overlap_makes_the_check_pass() {
    // eq. 8 style: refill = LOW \ EMPTY.
    let h = tank("LOW \\ EMPTY", None).build().unwrap();
    let c = disjointness(&h, Tank::Drain, &opts());
    assert_eq!(c.verdict, Verdict::Pass, "{c}");
    assert!(c.witnesses.is_empty());
    let report = verify(&h, &opts());
    let d = report
        .find(CheckKind::Disjointness, "mode `Drain`")
        .unwrap();
    assert_eq!(d.verdict, Verdict::Pass);
}

#[test]
fn adding_a_priority_makes_the_check_pass() {
    let h = tank("LOW", Some(10)).build().unwrap();
    let c = disjointness(&h, Tank::Drain, &opts());
    assert_eq!(c.verdict, Verdict::ResolvedByPriority, "{c}");
    assert!(c.verdict.ok());
    let Witness::Overlap {
        resolved_by_priority,
        at,
        ..
    } = &c.witnesses[0]
    else {
        panic!()
    };
    assert!(resolved_by_priority);
    assert!(
        at.realised(),
        "the overlap is still shown, with its witness"
    );
    // And the executor takes the higher-priority edge there.
    let run = hybrid_automaton::automaton::Executor::new(&h)
        .monitor(true)
        .run(Tank::Drain, Level(0.4), |x| x.0);
    assert_eq!(run.trace.jumps[0].edge, h.edge("shutdown").unwrap().id);
    assert_eq!(run.trace.jumps[0].label, "shutdown");
    // Without the priority the run stops with an overlap instead.
    let h = tank("LOW", None).build().unwrap();
    let run = hybrid_automaton::automaton::Executor::new(&h)
        .monitor(true)
        .run(Tank::Drain, Level(0.4), |x| x.0);
    assert_eq!(
        run.termination,
        hybrid_automaton::automaton::Termination::Overlap {
            mode: Tank::Drain,
            edges: vec![h.edge("refill").unwrap().id, h.edge("shutdown").unwrap().id]
        }
    );
}

#[test]
fn a_false_relation_hides_the_overlap_but_is_itself_broken() {
    // Claiming EMPTY and LOW never hold together prunes the overlap...
    let h = tank("LOW", None)
        .relation("bogus", g("!EMPTY | !LOW"))
        .build()
        .unwrap();
    let c = disjointness(&h, Tank::Drain, &opts());
    assert_eq!(c.verdict, Verdict::Pass);
    // ...but the search breaks the relation, so the report fails.
    let r = relations(&h, &opts());
    assert_eq!(r[0].verdict, Verdict::Fail, "{}", r[0]);
    assert!(!verify(&h, &opts()).passed());
    // A true relation (EMPTY => LOW) is not broken: unverified, not failed.
    let h = tank("LOW \\ EMPTY", None)
        .relation("empty is low", g("!EMPTY | LOW"))
        .build()
        .unwrap();
    let r = relations(&h, &opts());
    assert_eq!(r[0].verdict, Verdict::Unverified, "{}", r[0]);
    let report = verify(&h, &opts());
    let d = report
        .find(CheckKind::Disjointness, "mode `Drain`")
        .unwrap();
    assert_eq!(d.verdict, Verdict::Pass);
    // The drain/refill cycle has no variant: a possible livelock.
    assert_eq!(
        report.of_kind(CheckKind::Livelock).next().unwrap().verdict,
        Verdict::Fail
    );
}

#[test]
fn the_linear_version_gets_an_lp_point() {
    let h: HybridAutomaton<Tank, [f64; 1]> = HybridAutomaton::builder("linear tank")
        .mode(Tank::Drain, |x: &mut [f64; 1]| {
            x[0] -= 0.3;
            Step::Advanced { dt: 1.0 }
        })
        .terminal(Tank::Off)
        .terminal(Tank::Refill)
        .initial(Tank::Drain)
        .linear_atom("LOW", None, vec![1.0], Cmp::Lt, 2.0)
        .linear_atom("EMPTY", None, vec![1.0], Cmp::Lt, 0.5)
        .edge(Edge::new("refill", Tank::Drain, Tank::Refill).guard(g("LOW")))
        .edge(Edge::new("shutdown", Tank::Drain, Tank::Off).guard(g("EMPTY")))
        .build()
        .unwrap();
    let c = disjointness(&h, Tank::Drain, &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Fail);
    let Witness::Overlap { at, .. } = &c.witnesses[0] else {
        panic!()
    };
    assert_eq!(at.concrete, Concrete::Point);
    let p = at.point.clone().unwrap().values();
    assert!(p[0] < 0.5, "{p:?}");
    assert_eq!(h.eval_guard(&g("LOW & EMPTY"), &[p[0]]), Some(true));
    // Fixed by the relative complement, decided by the LP alone.
    let h2: HybridAutomaton<Tank, [f64; 1]> = HybridAutomaton::builder("fixed")
        .mode(Tank::Drain, |_: &mut [f64; 1]| Step::Advanced { dt: 1.0 })
        .terminal(Tank::Off)
        .initial(Tank::Drain)
        .linear_atom("LOW", None, vec![1.0], Cmp::Lt, 2.0)
        .linear_atom("NOT_EMPTY", None, vec![1.0], Cmp::Ge, 0.5)
        .linear_atom("EMPTY", None, vec![1.0], Cmp::Lt, 0.5)
        .edge(Edge::new("refill", Tank::Drain, Tank::Off).guard(g("LOW & NOT_EMPTY")))
        .edge(Edge::new("shutdown", Tank::Drain, Tank::Off).guard(g("EMPTY")))
        .build()
        .unwrap();
    let c = disjointness(&h2, Tank::Drain, &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Pass, "{c}");
    assert!(c.summary.contains("by the LP"), "{}", c.summary);
}
