//! Tests of the Zeno and deadlock checks on a handover and a ramp.

use crate::automaton::*;
use crate::verify::{self, CheckKind, Verdict, VerifyOptions, Witness};

/// `a` and `b` hand over at t >= 1 with no reset; `intended` declares it.
fn handover(intended: bool) -> HybridAutomaton<&'static str, [f64; 1]> {
    let mut b = HybridAutomaton::builder("handover")
        .horizon(10.0)
        .ode_mode("a", Ode::affine(0.01, vec![vec![0.0]], vec![1.0]))
        .ode_mode("b", Ode::affine(0.01, vec![vec![0.0]], vec![1.0]))
        .initial("a")
        .linear_atom("LATE", None, vec![1.0], Cmp::Ge, 1.0)
        .linear_atom("IN", None, vec![1.0], Cmp::Le, 1.0)
        .invariant("a", Guard::atom("IN"))
        .invariant("b", Guard::atom("IN"))
        .edge(Edge::new("ab", "a", "b").guard(Guard::atom("LATE")))
        .edge(Edge::new("ba", "b", "a").guard(Guard::atom("LATE")));
    if intended {
        b = b.zeno_intended();
    }
    b.build().unwrap()
}

#[test]
fn a_handover_at_one_instant_is_zeno_with_a_state_that_repeats() {
    let r = verify::verify(&handover(false), &VerifyOptions::new());
    let z = r.find(CheckKind::Zeno, "the graph").unwrap();
    assert_eq!(z.verdict, Verdict::Fail, "{z}");
    let Some(Witness::Zeno { point, .. }) = z
        .witnesses
        .iter()
        .find(|w| matches!(w, Witness::Zeno { .. }))
    else {
        panic!("no Zeno witness: {z}");
    };
    assert_eq!(point.get("x0"), Some(1.0));
    let t = r.find(CheckKind::TimeProgress, "the graph").unwrap();
    assert!(!t.verdict.is_proved(), "{t}");
    assert!(
        !r.termination
            .statement
            .contains("every run ends in the horizon")
    );
}

#[test]
fn a_declared_zeno_passes_and_says_so() {
    let r = verify::verify(&handover(true), &VerifyOptions::new());
    let z = r.find(CheckKind::Zeno, "the graph").unwrap();
    assert_eq!(z.verdict, Verdict::Pass);
    assert!(z.summary.contains("declares intended"), "{z}");
}

/// `x' = 1` in `x <= 10`; `done` needs `x >= need`.
fn ramp(need: f64, declared: bool) -> HybridAutomaton<&'static str, [f64; 1]> {
    let mut b = HybridAutomaton::builder("ramp")
        .ode_mode("go", Ode::affine(0.01, vec![vec![0.0]], vec![1.0]))
        .terminal("done")
        .initial("go")
        .linear_atom("IN", None, vec![1.0], Cmp::Le, 10.0)
        .linear_atom("THERE", None, vec![1.0], Cmp::Ge, need)
        .invariant("go", Guard::atom("IN"))
        .stay("go", Guard::atom("IN"))
        .edge(Edge::new("finish", "go", "done").guard(Guard::atom("THERE")));
    if declared {
        b = b.stop_ending("go");
    }
    b.build().unwrap()
}

#[test]
fn a_flow_that_leaves_its_invariant_with_no_guard_is_a_deadlock() {
    let r = verify::verify(&ramp(20.0, false), &VerifyOptions::new());
    let d = r.find(CheckKind::Deadlock, "mode `go`").unwrap();
    assert_eq!(d.verdict, Verdict::Fail, "{d}");
    let Some(Witness::Deadlock { point, .. }) = d.witnesses.first() else {
        panic!("no witness: {d}");
    };
    // On the boundary x = 10 as the model evaluates `==`, inside `x <= 10`.
    let x = point.get("x0").unwrap();
    assert!(x <= 10.0 && (x - 10.0).abs() <= EQ_TOLERANCE * 11.0, "{x}");
    assert_eq!(r.termination.verdict, Verdict::Fail);
}

#[test]
fn a_declared_stop_passes_and_is_listed_as_an_ending() {
    let r = verify::verify(&ramp(20.0, true), &VerifyOptions::new());
    let d = r.find(CheckKind::Deadlock, "mode `go`").unwrap();
    assert_eq!(d.verdict, Verdict::Pass, "{d}");
    assert!(
        r.termination
            .ends
            .iter()
            .any(|e| e == "a declared stop in go")
    );
}

#[test]
fn a_flow_that_reaches_its_guard_has_no_deadlock_and_a_finite_dwell() {
    let r = verify::verify(&ramp(10.0, false), &VerifyOptions::new());
    let d = r.find(CheckKind::Deadlock, "mode `go`").unwrap();
    assert_eq!(d.verdict, Verdict::Pass, "{d}");
    let w = r.find(CheckKind::Dwell, "mode `go`").unwrap();
    assert!(w.verdict.is_proved(), "{w}");
}
