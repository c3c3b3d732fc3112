//! Termination: declared variables and updates, variants proved or refuted
//! by LP, livelocks per strongly connected set, dwell per mode, the
//! three-valued verdicts, and the statement of how every run ends.

use hybrid_automaton::automaton::{
    Builder, Cmp, Edge, Executor, Guard, HybridAutomaton, Limits, Measure, Ode, Reset, Step,
    Termination, Var,
};
use hybrid_automaton::verify::{
    CheckKind, Report, Standing, Subject, Verdict, VerifyOptions, Witness, verify,
};
use hybrid_automaton_testkit::models::{S, fig3, fig3_with, idle};

fn g(s: &str) -> Guard {
    Guard::parse(s).unwrap()
}

fn report(b: Builder<&'static str, S>) -> Report {
    verify(&b.build().unwrap(), &VerifyOptions::new())
}

fn of(report: &Report, kind: CheckKind, subject: &str) -> hybrid_automaton::verify::Check {
    report
        .find(kind, subject)
        .unwrap_or_else(|| panic!("no {kind} check of {subject} in\n{report}"))
        .clone()
}

#[test]
fn the_counters_of_fig3_prove_termination() {
    let r = report(fig3(true, true));
    for v in ["targets_left", "bends_left", "estimations_left"] {
        let b = of(&r, CheckKind::Bounds, &format!("variable `{v}`"));
        assert_eq!(b.verdict, Verdict::Pass, "{b}");
        let c = of(&r, CheckKind::Variant, &format!("variant `{v}`"));
        assert_eq!(c.verdict, Verdict::Pass, "{c}");
    }
    // targets_left is at least 1 wherever q2->q4 pops a target.
    let t = of(&r, CheckKind::Variant, "variant `targets_left`");
    assert!(t.summary.contains("at least 1 wherever"), "{t}");
    let bounds = of(&r, CheckKind::Bounds, "variable `targets_left`");
    assert!(bounds.summary.contains("q2 [1, 3]"), "{bounds}");
    let l = of(&r, CheckKind::Livelock, "{q1, q2, q3, q4}");
    assert_eq!(l.verdict, Verdict::ResolvedByVariant, "{l}");
    for v in [
        "`targets_left` on q2->q4",
        "`bends_left` on q3->q1",
        "`estimations_left` on q2->q1",
    ] {
        assert!(l.summary.contains(v), "{l}");
    }
    assert_eq!(of(&r, CheckKind::Dwell, "mode `q1`").verdict, Verdict::Pass);
    let d = of(&r, CheckKind::Dwell, "mode `q2`");
    assert_eq!(d.verdict, Verdict::ResolvedByBudget, "{d}");
    assert!(d.summary.contains("at most 100 steps per visit"), "{d}");
    assert_eq!(r.termination.verdict, Verdict::Pass, "{r}");
    assert_eq!(
        r.termination.statement,
        "every run ends in q5, q6 or the step budget of q2"
    );
    assert!(
        r.to_string()
            .contains("termination [pass]: every run ends in q5, q6 or the step budget of q2")
    );
}

#[test]
fn a_variant_on_an_edge_that_does_not_decrease_it_fails_with_a_reachable_witness() {
    let r = report(fig3(true, true).variant(
        "targets_left_too",
        &["q2->q4", "q2->q1"],
        Measure::expr("targets_left"),
    ));
    let c = of(&r, CheckKind::Variant, "variant `targets_left_too`");
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    assert!(
        c.summary
            .contains("edge `q2->q1` does not decrease it by 1"),
        "{c}"
    );
    let Witness::Jump {
        edge,
        before,
        after,
        path,
        ids,
    } = &c.witnesses[0]
    else {
        panic!("{c}")
    };
    assert_eq!(edge, "q2->q1");
    let h = fig3(true, true).build().unwrap();
    assert_eq!(
        ids.edge_ids
            .iter()
            .map(|&e| h.edge_label(e).unwrap())
            .collect::<Vec<_>>(),
        ["q2->q1"]
    );
    assert_eq!(before["targets_left"], after["targets_left"]);
    // Reachable: from q1 by q1->q2.
    assert_eq!(path, &["q1 -(q1->q2)->".to_string(), "q2".to_string()]);
    assert_eq!(r.standing(), Standing::Failed);
    assert_eq!(r.termination.verdict, Verdict::Fail);
}

#[test]
fn without_the_reestimation_counter_the_cycle_q1_q2_q1_is_a_livelock() {
    let r = report(fig3(false, true));
    let l = of(&r, CheckKind::Livelock, "{q1, q2, q3, q4}");
    assert_eq!(l.verdict, Verdict::Fail, "{l}");
    assert!(l.summary.contains("the cycle q1 -> q2 -> q1"), "{l}");
    let Witness::Cycle { edges, modes, ids } = &l.witnesses[0] else {
        panic!("{l}")
    };
    assert_eq!(modes, &["q1".to_string(), "q2".to_string()]);
    // The typed IDs are those of the modes and edges named.
    let h = fig3(false, true).build().unwrap();
    let id_modes: Vec<&str> = ids
        .mode_ids
        .iter()
        .map(|&m| h.mode_name(h.mode_at(m).unwrap()).unwrap())
        .collect();
    let id_edges: Vec<&str> = ids
        .edge_ids
        .iter()
        .map(|&e| h.edge_label(e).unwrap())
        .collect();
    assert_eq!(id_modes, *modes);
    assert_eq!(id_edges, *edges);
    assert_eq!(edges, &["q1->q2".to_string(), "q2->q1".to_string()]);
    assert!(
        matches!(&l.witnesses[1], Witness::Lasso { cycle, .. } if cycle.len() == 2),
        "{l}"
    );
    assert_eq!(r.standing(), Standing::Failed);
}

#[test]
fn a_mode_that_may_stay_for_ever_without_a_bound_is_a_possible_livelock() {
    let r = report(fig3(true, false));
    let d = of(&r, CheckKind::Dwell, "mode `q2`");
    assert_eq!(d.verdict, Verdict::Fail, "{d}");
    assert!(
        d.summary.contains("possible livelock inside the mode"),
        "{d}"
    );
    let Witness::Stay { mode, path, .. } = &d.witnesses[0] else {
        panic!("{d}")
    };
    assert_eq!(mode, "q2");
    assert_eq!(path.last().map(String::as_str), Some("q2"));
    assert!(
        !r.termination
            .ends
            .contains(&"the step budget of q2".to_string())
    );
}

#[test]
fn an_update_that_leaves_the_bounds_fails_with_the_jump() {
    // q1->q2 drops three targets whether or not three are left.
    let r = report(fig3(true, true).update("q1->q2", "targets_left := targets_left - 3"));
    let b = of(&r, CheckKind::Bounds, "variable `targets_left`");
    assert_eq!(b.verdict, Verdict::Fail, "{b}");
    let Witness::Jump { after, path, .. } = &b.witnesses[0] else {
        panic!("{b}")
    };
    assert!(after["targets_left"] < 0.0, "{b}");
    assert_eq!(path[0], "q1 -(q1->q2)->", "{b}");
}

#[test]
fn an_opaque_measure_leaves_the_livelock_unverified_and_says_so() {
    let b = fig3(false, true).variant("opaque", &["q2->q1"], |s: &S| s.el as f64);
    let r = report(b);
    let v = of(&r, CheckKind::Variant, "variant `opaque`");
    assert_eq!(v.verdict, Verdict::Unverified);
    let l = of(&r, CheckKind::Livelock, "{q1, q2, q3, q4}");
    assert_eq!(l.verdict, Verdict::Unverified, "{l}");
    assert_eq!(l.rests_on, vec!["variant `opaque`".to_string()]);
    let opaque = fig3(false, true)
        .variant("opaque", &["q2->q1"], |s: &S| s.el as f64)
        .build()
        .unwrap()
        .variant_id("opaque")
        .unwrap();
    assert_eq!(l.rests_on_ids, vec![Subject::Variant(opaque)]);
    assert!(!Verdict::Unverified.ok(), "unverified is not ok");
    assert_eq!(r.standing(), Standing::Unverified);
    assert_eq!(r.termination.verdict, Verdict::Unverified);
}

#[test]
fn the_verifier_finds_a_counter_that_nobody_declared_as_a_variant() {
    // No declared variant but one on the wrong edge: the counters still
    // decrease, and the verifier tries each of them.
    let b = fig3_with(true, true, false).variant(
        "unused",
        &["q4->q5"],
        Measure::expr("0 * targets_left + 1"),
    );
    let r = report(b);
    // The declared one fails (q4->q5 does not decrease a constant) ...
    assert_eq!(
        of(&r, CheckKind::Variant, "variant `unused`").verdict,
        Verdict::Fail
    );
    // ... but the livelock is proved all the same.
    let l = of(&r, CheckKind::Livelock, "{q1, q2, q3, q4}");
    assert!(l.verdict.is_proved(), "{l}");
    assert!(l.summary.contains("found by the verifier"), "{l}");
}

#[test]
fn a_guard_check_that_rests_on_an_unverified_relation_is_unverified_and_names_it() {
    // Two guards that overlap unless the (opaque, unproved) relation holds.
    let h: HybridAutomaton<&str, u32> = HybridAutomaton::builder("relation")
        .mode("a", |_: &mut u32| Step::Advanced { dt: 1.0 })
        .terminal("b")
        .terminal("c")
        .initial("a")
        .atom("P", None, "p", |x: &u32| x & 1 != 0)
        .atom("R", None, "r", |x: &u32| x & 2 != 0)
        .relation("p_excludes_r", g("!P | !R"))
        .edge(Edge::new("to_b", "a", "b").guard(g("P")))
        .edge(Edge::new("to_c", "a", "c").guard(g("R")))
        .edge(Edge::new("neither", "a", "b").guard(g("!P & !R")))
        .stay("a", Guard::False)
        .build()
        .unwrap();
    let r = verify(&h, &VerifyOptions::new());
    let rel = r.of_kind(CheckKind::Relation).next().unwrap();
    assert_eq!(rel.verdict, Verdict::Unverified, "{rel}");
    let d = of(&r, CheckKind::Disjointness, "mode `a`");
    assert_eq!(d.verdict, Verdict::Unverified, "{d}");
    assert_eq!(d.rests_on, vec!["relation `p_excludes_r`".to_string()]);
    // By ID: the relation the relation check is about.
    assert!(matches!(rel.about, Subject::Relation(_)), "{rel}");
    assert_eq!(d.rests_on_ids, vec![rel.about.clone()]);
    assert!(
        d.summary.contains("rests on relation `p_excludes_r`"),
        "{d}"
    );
    assert_eq!(r.standing(), Standing::Unverified);
    // A relation over linear atoms is proved by the LP, and the check with it.
    let h: HybridAutomaton<&str, [f64; 1]> = HybridAutomaton::builder("linear relation")
        .mode("a", |_: &mut [f64; 1]| Step::Advanced { dt: 1.0 })
        .terminal("b")
        .terminal("c")
        .initial("a")
        .linear_atom("P", None, vec![1.0], Cmp::Ge, 1.0)
        .linear_atom("R", None, vec![1.0], Cmp::Le, 0.0)
        .relation("p_excludes_r", g("!P | !R"))
        .edge(Edge::new("to_b", "a", "b").guard(g("P")))
        .edge(Edge::new("to_c", "a", "c").guard(g("R")))
        .stay("a", g("!P & !R"))
        .build()
        .unwrap();
    let r = verify(&h, &VerifyOptions::new());
    let d = of(&r, CheckKind::Disjointness, "mode `a`");
    assert_eq!(d.verdict, Verdict::Pass, "{d}");
    assert!(d.rests_on.is_empty());
}

/// A timer mode: `tau' = 1`, stays while `tau < 60`, leaves at 60.
fn timer(ode: Ode, measure: Option<(Vec<f64>, f64)>) -> Report {
    let mut b = HybridAutomaton::<&str, [f64; 1]>::builder("timer")
        .ode_mode("wait", ode)
        .terminal("done")
        .initial("wait")
        .linear_atom("IN_TIME", None, vec![1.0], Cmp::Lt, 60.0)
        .linear_atom("TIMEOUT", None, vec![1.0], Cmp::Ge, 60.0)
        .stay("wait", g("IN_TIME"))
        .edge(Edge::new("timeout", "wait", "done").guard(g("TIMEOUT")));
    if let Some((c, rate)) = measure {
        b = b.dwell_measure("wait", c, rate);
    }
    verify(&b.build().unwrap(), &VerifyOptions::new())
}

#[test]
fn a_dwell_measure_is_proved_from_an_affine_flow() {
    let affine = || Ode::affine(0.5, vec![vec![0.0]], vec![1.0]);
    // -tau decreases at rate 1 and is > -60 while the mode stays.
    let r = timer(affine(), Some((vec![-1.0], 1.0)));
    let d = of(&r, CheckKind::Dwell, "mode `wait`");
    assert_eq!(d.verdict, Verdict::ResolvedByVariant, "{d}");
    assert_eq!(r.termination.statement, "every run ends in done");
    // The wrong sign: tau increases.
    let d = of(
        &timer(affine(), Some((vec![1.0], 1.0))),
        CheckKind::Dwell,
        "mode `wait`",
    );
    assert_eq!(d.verdict, Verdict::Fail, "{d}");
    // A rate the flow does not reach.
    let d = of(
        &timer(affine(), Some((vec![-1.0], 2.0))),
        CheckKind::Dwell,
        "mode `wait`",
    );
    assert_eq!(d.verdict, Verdict::Fail, "{d}");
    // A flow the verifier cannot see into.
    let opaque = Ode::new(0.5, |_: &[f64], dx: &mut [f64]| dx[0] = 1.0);
    let d = of(
        &timer(opaque, Some((vec![-1.0], 1.0))),
        CheckKind::Dwell,
        "mode `wait`",
    );
    assert_eq!(d.verdict, Verdict::Unverified, "{d}");
    // Nothing declared: the flow's constant rate, bounded where the mode
    // stays, proves each visit ends.
    let d = of(&timer(affine(), None), CheckKind::Dwell, "mode `wait`");
    assert_eq!(d.verdict, Verdict::ResolvedByVariant, "{d}");
}

#[test]
fn the_monitor_checks_declared_updates_flows_and_dwell_budgets() {
    // A reset that forgets the declared update.
    let wrong = fig3(true, true).build().unwrap();
    let start = S {
        tl: 3,
        bl: 2,
        el: 4,
        bits: 1 << 4, // JACOBIAN_BAD: q2 -> q1 without spending an estimation
    };
    let run = Executor::new(&wrong)
        .monitor(true)
        .run("q1", start.clone(), |_| ());
    assert_eq!(
        run.termination,
        Termination::UpdateMismatch {
            edge: wrong.edge("q2->q1").unwrap().id,
            variable: wrong.var_id("estimations_left").unwrap(),
            expected: 3.0,
            found: 4.0,
        }
    );
    // Without the monitor the same run cycles until the jump budget.
    let run = Executor::new(&wrong)
        .monitor(false)
        .limits(Limits {
            max_steps: 1_000,
            max_jumps: 100,
        })
        .run("q1", start.clone(), |_| ());
    assert_eq!(run.termination, Termination::JumpBudget);
    // A start outside the initial range.
    let run = Executor::new(&wrong).monitor(true).run(
        "q1",
        S {
            tl: 2,
            ..start.clone()
        },
        |_| (),
    );
    assert!(
        matches!(
            run.termination,
            Termination::VariableOutOfBounds { after: None, .. }
        ),
        "{:?}",
        run.termination
    );
    // With a reset that spends it, the monitored run ends by the dwell
    // budget of q2 once the estimations are used up.
    let h = HybridAutomaton::<&str, S>::builder("spend")
        .mode("q1", idle)
        .mode("q2", |s: &mut S| {
            s.bits = 0;
            Step::Advanced { dt: 1.0 }
        })
        .terminal("done")
        .initial("q1")
        .atom("DONE", None, "done", |s: &S| s.bits != 0)
        .edge(
            Edge::new("q2->done", "q2", "done")
                .guard(g("DONE"))
                .priority(1),
        )
        .stay("q1", Guard::False)
        .var(Var::int("n", 0, 2).initial(2), |s: &S| s.el as f64)
        .var_atom("LEFT", "n >= 1")
        .edge(Edge::new("q1->q2", "q1", "q2"))
        .edge(
            Edge::new("q2->q1", "q2", "q1")
                .guard(g("LEFT"))
                .reset(Reset::new("n := n - 1", |s: &mut S| s.el -= 1)),
        )
        .update("q2->q1", "n := n - 1")
        .dwell_budget("q2", 5)
        .build()
        .unwrap();
    let run = Executor::new(&h).monitor(true).run(
        "q1",
        S {
            el: 2,
            ..S::default()
        },
        |_| (),
    );
    assert_eq!(
        run.termination,
        Termination::DwellBudget {
            mode: "q2",
            steps: 5
        }
    );
    assert_eq!(run.count("q2->q1"), Some(2));
    let r = verify(&h, &VerifyOptions::new());
    // Every check is proved but the dead-edge checks of guards over opaque
    // atoms: with no search strategy no state shows that such an edge can
    // be taken (`true` needs none); and the time checks, which cannot read
    // a state of opaque reals.
    for c in &r.checks {
        if matches!(
            c.kind,
            CheckKind::DeadEdge | CheckKind::Zeno | CheckKind::Deadlock
        ) {
            assert_ne!(c.verdict, Verdict::Fail, "{c}");
        } else {
            assert!(c.verdict.is_proved(), "{c}");
        }
    }
    assert_eq!(
        r.checks
            .iter()
            .filter(|c| c.kind == CheckKind::DeadEdge && c.verdict == Verdict::Unverified)
            .count(),
        2,
        "{r}"
    );
    assert_eq!(
        r.termination.statement,
        "every run ends in done or the step budget of q2"
    );
    // A flow that changes a declared variable.
    let h = HybridAutomaton::<&str, S>::builder("flow")
        .mode("a", |s: &mut S| {
            s.el += 1;
            Step::Advanced { dt: 1.0 }
        })
        .terminal("b")
        .initial("a")
        .var(Var::int("n", 0, 10).initial(0), |s: &S| s.el as f64)
        .edge(Edge::new("go", "a", "b"))
        .build()
        .unwrap();
    let run = Executor::new(&h)
        .monitor(true)
        .run("a", S::default(), |_| ());
    assert!(
        matches!(run.termination, Termination::FlowChangedVariable { variable, .. } if Some(variable) == h.var_id("n"))
    );
}

#[test]
fn declarations_are_checked_at_build() {
    let e =
        |b: Builder<&'static str, S>| b.build().err().map(|e| e.to_string()).unwrap_or_default();
    assert!(
        e(fig3(true, true).update("q1->q2", "nope := 1"))
            .contains("`nope` is not a declared variable")
    );
    assert!(e(fig3(true, true).update("q9", "targets_left := 1")).contains("unknown edge `q9`"));
    assert!(e(fig3(true, true).update("q2->q4", "targets_left := 0")).contains("declared twice"));
    assert!(e(fig3(true, true).var_atom("X", "targets_left * bends_left >= 1")).contains("affine"));
    assert!(e(fig3(true, true).var(Var::int("k", 3, 1), |_: &S| 0.0)).contains("empty"));
    assert!(
        e(fig3(true, true).var(Var::int("k", 0, 1).initial(2), |_: &S| 0.0))
            .contains("initial range")
    );
    assert!(e(fig3(true, true).var(Var::int("k", 0, 1.5), |_: &S| 0.0)).contains("not an integer"));
    assert!(e(fig3(true, true).dwell_budget("q5", 3)).contains("terminal"));
    assert!(
        e(fig3(true, true).variant("m", &["q2->q4"], Measure::expr("bends_left").step(0.0)))
            .contains("not positive")
    );
    let msg = e(fig3(true, true).update("q1->q2", "targets_left := targets_left +"));
    assert!(
        msg.contains("update of edge `q1->q2`") && msg.contains("column 31"),
        "{msg}"
    );
}
