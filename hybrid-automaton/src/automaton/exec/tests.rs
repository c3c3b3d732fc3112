use super::super::{Edge, Guard};
use super::*;

fn counter(limit: f64) -> HybridAutomaton<u8, f64> {
    HybridAutomaton::builder("count")
        .mode(0, |x: &mut f64| {
            *x += 1.0;
            Step::Advanced { dt: 0.5 }
        })
        .terminal(1)
        .initial(0)
        .atom("DONE", None, "x >= limit", move |x: &f64| *x >= limit)
        .edge(Edge::new("finish", 0, 1).guard(Guard::atom("DONE")))
        .build()
        .unwrap()
}

#[test]
fn runs_to_the_terminal_mode() {
    let h = counter(3.0);
    let r = Executor::new(&h)
        .trace(TraceLevel::Full)
        .run(0, 0.0, |x| *x);
    assert_eq!(r.termination, Termination::Terminal(1));
    assert_eq!((r.steps, r.jumps, r.t, r.state), (3, 1, 1.5, 3.0));
    assert_eq!(r.trace.samples.len(), 4);
    assert_eq!(r.trace.jumps[0].before, 3.0);
    assert_eq!(r.count("finish"), Some(1));
    assert_eq!(r.trace.mode_sequence(), vec![0, 1]);
}

#[test]
fn flow_runs_once_before_guards_are_read() {
    // The guard already holds at the start; the flow still runs once.
    let h = counter(-1.0);
    let r = Executor::new(&h).run(0, 0.0, |x| *x);
    assert_eq!((r.steps, r.state), (1, 1.0));
}

#[test]
fn step_budget_and_unknown_start() {
    let h = counter(1e9);
    let r = Executor::new(&h)
        .limits(Limits {
            max_steps: 10,
            max_jumps: 10,
        })
        .trace(TraceLevel::Off)
        .run(0, 0.0, |_| ());
    assert_eq!(r.termination, Termination::StepBudget);
    assert_eq!(r.steps, 10);
    let r = Executor::new(&h).run(7, 0.0, |_| ());
    assert!(matches!(
        r.termination,
        Termination::Blocked { mode: 7, .. }
    ));
}

#[test]
fn non_finite_dt_blocks() {
    let h: HybridAutomaton<u8, f64> = HybridAutomaton::builder("nan")
        .mode(0, |_: &mut f64| Step::Advanced { dt: f64::NAN })
        .initial(0)
        .build()
        .unwrap();
    let r = Executor::new(&h).run(0, 0.0, |_| ());
    assert!(matches!(r.termination, Termination::Blocked { .. }));
}

#[test]
fn termination_serialises_modes_by_display_and_edges_by_id() {
    let t: Termination<u8> = Termination::Overlap {
        mode: 3,
        edges: vec![EdgeId::new(0), EdgeId::new(2)],
    };
    let j = serde_json::to_value(&t).unwrap();
    assert_eq!(j["overlap"]["mode"], "3");
    assert_eq!(j["overlap"]["edges"], serde_json::json!([0, 2]));
    assert_eq!(
        serde_json::to_value(Termination::Terminal(5u8)).unwrap()["terminal"],
        "5"
    );
}

#[test]
fn memo_counts_each_atom_once_per_round() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let calls = Arc::new(AtomicUsize::new(0));
    let c = calls.clone();
    let h: HybridAutomaton<u8, f64> = HybridAutomaton::builder("memo")
        .mode(0, |_: &mut f64| Step::Advanced { dt: 1.0 })
        .initial(0)
        .atom("A", None, "", move |_: &f64| {
            c.fetch_add(1, Ordering::Relaxed);
            false
        })
        .edge(Edge::new("e1", 0, 0).guard(Guard::atom("A")))
        .edge(Edge::new("e2", 0, 0).guard(Guard::atom("A").not().not()))
        .stay(0, Guard::atom("A").or(Guard::True))
        .build()
        .unwrap();
    let r = Executor::new(&h)
        .limits(Limits {
            max_steps: 5,
            max_jumps: 5,
        })
        .run(0, 0.0, |_| ());
    assert_eq!(r.termination, Termination::StepBudget);
    assert_eq!(calls.load(Ordering::Relaxed), 5, "once per step");
}
