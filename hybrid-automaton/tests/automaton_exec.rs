//! The executor: random automata whose traces are checked against the
//! guards (every jump's guard held in the state before it), the priority
//! rule, and the termination causes.

use hybrid_automaton::automaton::{
    Edge, Executor, Guard, HybridAutomaton, Limits, Reset, Step, Termination, TraceLevel,
};
use hybrid_automaton_testkit::{atom_names, guard_expr};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(Debug, Clone)]
struct Spec {
    modes: u8,
    terminal: bool,
    flows: Vec<(i64, i64)>,
    atoms: Vec<(i64, i64)>,
    edges: Vec<(u8, u8, Guard, Option<i32>, i64)>,
    stays: Vec<Option<Guard>>,
}

fn spec() -> impl Strategy<Value = Spec> {
    (2u8..=5, any::<bool>()).prop_flat_map(|(modes, terminal)| {
        let sources = if terminal { modes - 1 } else { modes };
        let guard = guard_expr(atom_names(4), 2);
        (
            proptest::collection::vec((1i64..7, 0i64..11), modes as usize),
            proptest::collection::vec((2i64..9, 1i64..8), 4),
            proptest::collection::vec(
                (
                    0..sources,
                    0..modes,
                    guard.clone(),
                    prop_oneof![Just(None), Just(Some(0)), Just(Some(1))],
                    -3i64..4,
                ),
                1..9,
            ),
            proptest::collection::vec(proptest::option::of(guard), modes as usize),
        )
            .prop_map(move |(flows, atoms, edges, stays)| Spec {
                modes,
                terminal,
                flows,
                atoms,
                edges,
                stays,
            })
    })
}

fn build(s: &Spec) -> HybridAutomaton<u8, i64> {
    let mut b = HybridAutomaton::builder("random");
    for q in 0..s.modes {
        if s.terminal && q == s.modes - 1 {
            b = b.terminal(q);
        } else {
            let (a, c) = s.flows[q as usize];
            b = b.mode(q, move |x: &mut i64| {
                *x = (*x * a + c).rem_euclid(97);
                Step::Advanced { dt: 0.5 }
            });
            if let Some(g) = &s.stays[q as usize] {
                b = b.stay(q, g.clone());
            }
        }
    }
    b = b.initial(0);
    for (name, &(m, k)) in atom_names(4).iter().zip(&s.atoms) {
        b = b.atom(name, None, "x mod m < k", move |x: &i64| {
            x.rem_euclid(m) < k
        });
    }
    for (i, (src, dst, g, p, r)) in s.edges.iter().enumerate() {
        let r = *r;
        b = b.edge(
            Edge::new(&format!("e{i}"), *src, *dst)
                .guard(g.clone())
                .reset(Reset::new(&format!("x += {r}"), move |x: &mut i64| *x += r))
                .priority(*p),
        );
    }
    b.build().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn traces_agree_with_guards_priorities_and_terminations(
        s in spec(),
        x0 in 0i64..97,
        monitor in any::<bool>(),
    ) {
        let h = build(&s);
        let budget = Limits { max_steps: 150, max_jumps: 60 };
        let run = Executor::new(&h)
            .limits(budget)
            .trace(TraceLevel::Full)
            .monitor(monitor)
            .run(0, x0, |x| *x);
        let resets: BTreeMap<String, i64> =
            s.edges.iter().enumerate().map(|(i, e)| (format!("e{i}"), e.4)).collect();
        let enabled = |q: u8, x: &i64| -> Vec<(String, Option<i32>)> {
            h.edges_from(q)
                .filter(|e| h.eval_guard(e.guard, x) == Some(true))
                .map(|e| (e.label.to_string(), e.priority))
                .collect()
        };
        prop_assert_eq!(run.trace.jumps.len() as u64, run.jumps);
        prop_assert_eq!(run.trace.samples.len() as u64, run.steps + 1);
        prop_assert_eq!(run.edge_counts.iter().map(|c| c.count).sum::<u64>(), run.jumps);
        let mut last_t = 0.0;
        for (k, j) in run.trace.jumps.iter().enumerate() {
            prop_assert_eq!(j.j, k as u64);
            prop_assert!(j.t >= last_t);
            last_t = j.t;
            let e = h.edge_at(j.edge).unwrap();
            prop_assert_eq!(e.label, j.label.as_str());
            prop_assert_eq!((e.source, e.target), (j.from, j.to));
            // The guard held in the state before the jump.
            prop_assert_eq!(h.eval_guard(e.guard, &j.before), Some(true), "{}", j.edge);
            prop_assert_eq!(j.after, j.before + resets[&j.label]);
            // The priority rule.
            let on = enabled(j.from, &j.before);
            let first = &on[0];
            prop_assert_eq!(&first.0, &j.label, "first enabled in priority order");
            if monitor {
                prop_assert!(on.iter().skip(1).all(|o| o.1 < first.1), "no tie");
            }
        }
        match &run.termination {
            Termination::Terminal(q) => {
                prop_assert!(h.is_terminal(*q));
                prop_assert_eq!(*q, run.final_mode);
            }
            Termination::StepBudget => prop_assert_eq!(run.steps, budget.max_steps),
            Termination::JumpBudget => {
                prop_assert_eq!(run.jumps, budget.max_jumps);
                prop_assert!(!enabled(run.final_mode, &run.state).is_empty());
            }
            Termination::NoEdgeEnabled { mode } => {
                prop_assert!(enabled(*mode, &run.state).is_empty());
                prop_assert_eq!(h.eval_guard(h.stay_guard(*mode).unwrap(), &run.state), Some(false));
            }
            Termination::Overlap { mode, edges } => {
                prop_assert!(monitor);
                let on = enabled(*mode, &run.state);
                let top = on[0].1;
                let tied: Vec<String> = on.iter().filter(|o| o.1 == top).map(|o| o.0.clone()).collect();
                let labels: Vec<String> = edges
                    .iter()
                    .map(|&e| h.edge_label(e).unwrap().to_string())
                    .collect();
                prop_assert_eq!(&tied, &labels);
                prop_assert!(tied.len() >= 2);
            }
            other => prop_assert!(false, "unexpected termination {other:?}"),
        }
    }
}

fn looping(variant_start: f64) -> HybridAutomaton<&'static str, f64> {
    HybridAutomaton::builder("loop")
        .mode("work", |x: &mut f64| {
            *x -= 1.0;
            Step::Advanced { dt: 1.0 }
        })
        .terminal("done")
        .initial("work")
        .atom("ZERO", None, "x <= 0", |x: &f64| *x <= 0.0)
        .edge(Edge::new("again", "work", "work").guard(Guard::atom("ZERO").not()))
        .edge(Edge::new("finish", "work", "done").guard(Guard::atom("ZERO")))
        .variant("left", &["again"], move |x: &f64| *x + variant_start)
        .budget("laps", &["again"], 6)
        .build()
        .unwrap()
}

#[test]
fn a_decreasing_variant_passes_and_the_budget_stops_long_runs() {
    let h = looping(0.0);
    let run = Executor::new(&h).monitor(true).run("work", 5.0, |x| *x);
    assert_eq!(run.termination, Termination::Terminal("done"));
    assert_eq!(run.count("again"), Some(4));
    let run = Executor::new(&h).monitor(true).run("work", 50.0, |x| *x);
    assert_eq!(
        run.termination,
        Termination::BudgetExceeded {
            budget: h.budget_id("laps").unwrap()
        }
    );
    assert_eq!(run.count("again"), Some(6));
    assert_eq!(run.final_mode, "work");
}

#[test]
fn a_variant_that_does_not_decrease_stops_the_run() {
    let h: HybridAutomaton<&str, f64> = HybridAutomaton::builder("bad")
        .mode("work", |x: &mut f64| {
            *x += 1.0;
            Step::Advanced { dt: 1.0 }
        })
        .initial("work")
        .edge(Edge::new("again", "work", "work"))
        .variant("grows", &["again"], |x: &f64| *x)
        .build()
        .unwrap();
    let run = Executor::new(&h).monitor(true).run("work", 0.0, |x| *x);
    assert_eq!(
        run.termination,
        Termination::VariantViolated {
            variant: h.variant_id("grows").unwrap(),
            edge: h.edge("again").unwrap().id,
            previous: Some(1.0),
            value: 2.0
        }
    );
    // With the monitor off the variant is not read.
    let run = Executor::new(&h)
        .monitor(false)
        .limits(Limits {
            max_steps: 10,
            max_jumps: 100,
        })
        .run("work", 0.0, |x| *x);
    assert_eq!(run.termination, Termination::StepBudget);
    // A negative reading violates it too.
    let h = looping(-10.0);
    let run = Executor::new(&h).monitor(true).run("work", 5.0, |x| *x);
    assert!(matches!(
        run.termination,
        Termination::VariantViolated { previous: None, .. }
    ));
}

#[test]
fn a_blocked_flow_and_a_false_stay_end_the_run() {
    let h: HybridAutomaton<&str, f64> = HybridAutomaton::builder("b")
        .mode("a", |x: &mut f64| {
            if *x > 2.0 {
                Step::Blocked {
                    reason: "too far".into(),
                }
            } else {
                *x += 1.0;
                Step::Advanced { dt: 1.0 }
            }
        })
        .initial("a")
        .build()
        .unwrap();
    let run = Executor::new(&h).run("a", 0.0, |x| *x);
    assert_eq!(
        run.termination,
        Termination::Blocked {
            mode: "a",
            reason: "too far".into()
        }
    );
    assert_eq!(run.steps, 3);
    let h: HybridAutomaton<&str, f64> = HybridAutomaton::builder("s")
        .mode("a", |x: &mut f64| {
            *x += 1.0;
            Step::Advanced { dt: 1.0 }
        })
        .initial("a")
        .atom("SMALL", None, "x < 3", |x: &f64| *x < 3.0)
        .stay("a", Guard::atom("SMALL"))
        .build()
        .unwrap();
    let run = Executor::new(&h).run("a", 0.0, |x| *x);
    assert_eq!(run.termination, Termination::NoEdgeEnabled { mode: "a" });
    assert_eq!(run.state, 3.0);
}

#[test]
fn trace_off_never_observes() {
    let calls = Arc::new(AtomicUsize::new(0));
    let h = looping(0.0);
    let c = calls.clone();
    let run = Executor::new(&h)
        .trace(TraceLevel::Off)
        .run("work", 5.0, move |x| {
            c.fetch_add(1, Ordering::Relaxed);
            *x
        });
    assert_eq!(run.termination, Termination::Terminal("done"));
    assert!(run.trace.jumps.is_empty() && run.trace.samples.is_empty());
    assert_eq!(calls.load(Ordering::Relaxed), 0);
    assert_eq!(run.jumps, 5);
}

#[test]
fn many_threads_share_one_automaton() {
    let h = looping(0.0);
    let ends: Vec<u64> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..64)
            .map(|i| {
                let h = &h;
                scope.spawn(move || {
                    Executor::new(h)
                        .trace(TraceLevel::Off)
                        .run("work", (i % 6) as f64, |_| ())
                        .jumps
                })
            })
            .collect();
        handles.into_iter().map(|t| t.join().unwrap()).collect()
    });
    assert_eq!(ends[5], 5);
    assert_eq!(ends[0], 1);
}

#[test]
fn the_trace_serialises_with_hybrid_time() {
    let h = looping(0.0);
    let run = Executor::new(&h)
        .trace(TraceLevel::Full)
        .run("work", 2.0, |x| *x);
    let j = serde_json::to_value(&run.trace).unwrap();
    assert_eq!(j["jumps"][0]["edge"], "again");
    assert_eq!(j["jumps"][0]["from"], "work");
    assert_eq!(j["jumps"][0]["j"], 0);
    assert_eq!(j["samples"][0]["t"], 0.0);
    assert_eq!(run.trace.mode_sequence(), vec!["work", "work", "done"]);
    let t = serde_json::to_value(&run.termination).unwrap();
    assert_eq!(t["terminal"], "done");
}
