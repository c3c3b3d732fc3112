//! The two examples, run as tests: the same code `cargo run -p hybrid-automaton --example` runs.

#[allow(dead_code)]
#[path = "../examples/bouncing_ball.rs"]
mod bouncing_ball;
#[allow(dead_code)]
#[path = "../examples/thermostat.rs"]
mod thermostat;

use hybrid_automaton::automaton::Termination;
use hybrid_automaton::verify::{CheckKind, Concrete, Verdict, Witness};

#[test]
fn bouncing_ball_is_zeno_and_stopped_by_the_jump_budget() {
    use bouncing_ball::*;
    let h = model();
    let run = simulate(&h, 200);
    assert_eq!(run.termination, Termination::JumpBudget);
    assert_eq!(run.jumps, 200);
    // The impacts accumulate at the Zeno time: the run ends there, not later.
    assert!(
        (run.t - zeno_time()).abs() < 1e-6,
        "t = {}, Zeno time {}",
        run.t,
        zeno_time()
    );
    // Impact times against the closed form, and each reset against v := -c v.
    for (k, j) in run.trace.jumps.iter().take(12).enumerate() {
        let expected = impact_time(k as u32 + 1);
        assert!(
            (j.t - expected).abs() < 1e-7,
            "impact {}: {} vs {expected}",
            k + 1,
            j.t
        );
        assert!(j.before[0] <= 0.0 && j.before[1] < 0.0, "guard held before");
        assert_eq!(j.after[1], -C * j.before[1]);
    }
    // Intervals between impacts shrink geometrically.
    let ts: Vec<f64> = run.trace.jumps.iter().map(|j| j.t).collect();
    for w in ts.windows(3).take(20) {
        let ratio = (w[2] - w[1]) / (w[1] - w[0]);
        assert!((ratio - C).abs() < 1e-5, "ratio {ratio}");
    }
}

#[test]
fn bouncing_ball_report_flags_the_zeno_loop() {
    use bouncing_ball::*;
    let report = report(&model());
    assert!(!report.passed());
    let live = report.of_kind(CheckKind::Livelock).next().unwrap();
    assert_eq!(live.verdict, Verdict::Fail);
    assert!(matches!(&live.witnesses[0], Witness::Cycle { edges, .. } if edges == &["bounce"]));
    let fly = "mode `fly`";
    assert_eq!(
        report.find(CheckKind::Disjointness, fly).unwrap().verdict,
        Verdict::Pass
    );
    assert_eq!(
        report.find(CheckKind::Exhaustiveness, fly).unwrap().verdict,
        Verdict::Pass
    );
    assert_eq!(
        report
            .find(CheckKind::TerminalReachability, "the graph")
            .unwrap()
            .verdict,
        Verdict::Fail
    );
}

#[test]
fn thermostat_guards_are_disjoint_and_exhaustive_by_lp() {
    use thermostat::*;
    let h = model(30.0);
    let a = simulate(&h, 3000);
    let weak = model(21.0);
    let b = simulate(&weak, 3000);
    let report = report(&h, &[&a, &b]);
    for mode in ["mode `heating`", "mode `idle`"] {
        for kind in [CheckKind::Disjointness, CheckKind::Exhaustiveness] {
            let c = report.find(kind, mode).unwrap();
            assert_eq!(c.verdict, Verdict::Pass, "{c}");
        }
    }
    // The LP did the work: the symbolic overlap HOT & TIMEOUT & BELOW_MAX
    // and the symbolic gaps exist and were refuted.
    let d = report
        .find(CheckKind::Disjointness, "mode `heating`")
        .unwrap();
    assert!(cut_by_lp(&d.summary) >= 1, "{}", d.summary);
    let e = report
        .find(CheckKind::Exhaustiveness, "mode `heating`")
        .unwrap();
    assert!(cut_by_lp(&e.summary) >= 1, "{}", e.summary);
    assert_eq!(
        report
            .find(CheckKind::Coverage, "the runs")
            .unwrap()
            .verdict,
        Verdict::Pass
    );
}

#[test]
fn thermostat_runs_switch_at_the_thresholds() {
    use thermostat::*;
    let h = model(30.0);
    let run = simulate(&h, 3000);
    assert_eq!(run.termination, Termination::StepBudget);
    let first = &run.trace.jumps[0];
    assert_eq!(first.edge, "reached");
    assert!(
        (first.t - first_switch_off(30.0)).abs() < 1e-6,
        "{}",
        first.t
    );
    for j in &run.trace.jumps {
        match j.edge.as_str() {
            "reached" => assert!(j.before[0] >= T_MAX && j.before[0] < T_MAX + 1e-6),
            "cooled" => assert!(j.before[0] <= T_MIN && j.before[0] > T_MIN - 1e-6),
            other => panic!("unexpected edge {other}"),
        }
        assert_eq!(j.after[1], 0.0, "tau reset");
    }
    // The weak heater never reaches T_MAX and times out instead.
    let weak = simulate(&model(21.0), 3000);
    assert!(weak.count("timeout").unwrap() > 0);
    assert_eq!(weak.count("reached"), Some(0));
    for j in weak.trace.jumps.iter().filter(|j| j.edge == "timeout") {
        assert!(j.before[1] >= TIMEOUT && j.before[1] < TIMEOUT + 1e-6);
    }
}

#[test]
fn thermostat_overlap_is_found_when_the_lp_cannot_refute_it() {
    // Dropping `& BELOW_MAX` from the timeout guard makes the guards overlap
    // at T >= 22 and tau >= 60; the LP returns a point there.
    use hybrid_automaton::automaton::{Cmp, Edge, Guard, HybridAutomaton};
    use hybrid_automaton::verify::{VerifyOptions, disjointness};
    use thermostat::Thermo;
    let h: HybridAutomaton<Thermo, [f64; 2]> = HybridAutomaton::builder("t")
        .mode(Thermo::Heating, |_: &mut [f64; 2]| {
            hybrid_automaton::automaton::Step::Advanced { dt: 1.0 }
        })
        .terminal(Thermo::Idle)
        .initial(Thermo::Heating)
        .linear_atom("HOT", None, vec![1.0, 0.0], Cmp::Ge, 22.0)
        .linear_atom("TIMEOUT", None, vec![0.0, 1.0], Cmp::Ge, 60.0)
        .edge(Edge::new("reached", Thermo::Heating, Thermo::Idle).guard(Guard::atom("HOT")))
        .edge(Edge::new("timeout", Thermo::Heating, Thermo::Idle).guard(Guard::atom("TIMEOUT")))
        .build()
        .unwrap();
    let c = disjointness(&h, Thermo::Heating, &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Fail);
    let Witness::Overlap { at, .. } = &c.witnesses[0] else {
        panic!("{c}")
    };
    assert_eq!(at.concrete, Concrete::Point);
    let p = at.point.clone().unwrap();
    let v = p.values();
    assert!(v[0] >= 22.0 && v[1] >= 60.0, "{p:?}");
}

/// The `N` of a check summary's "N ruled out by the LP".
fn cut_by_lp(summary: &str) -> usize {
    let (before, _) = summary
        .split_once(" ruled out by the LP")
        .expect("an LP count");
    before
        .rsplit(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .expect("a count before `by the LP`")
}
