//! The examples, run as tests: the same code `cargo run -p hybrid-automaton --example` runs,
//! and the budgeted ball beside its model-file twin (`spec/examples/budgeted_ball.toml`).

#[allow(dead_code)]
#[path = "../examples/bouncing_ball.rs"]
mod bouncing_ball;
#[allow(dead_code)]
#[path = "../examples/budgeted_ball.rs"]
mod budgeted_ball;
#[allow(dead_code)]
#[path = "../examples/thermostat.rs"]
mod thermostat;

use hybrid_automaton::automaton::{Executor, Limits, Run, Termination, TraceLevel};
use hybrid_automaton::model_file;
use hybrid_automaton::system::{ModeId, Model, SystemAutomaton};
use hybrid_automaton::verify::{CheckKind, Concrete, Report, Standing, Verdict, Witness};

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
    assert_eq!(first.label, "reached");
    assert_eq!(Some(first.edge), h.edge("reached").map(|e| e.id));
    assert!(
        (first.t - first_switch_off(30.0)).abs() < 1e-6,
        "{}",
        first.t
    );
    for j in &run.trace.jumps {
        match j.label.as_str() {
            "reached" => assert!(j.before[0] >= T_MAX && j.before[0] < T_MAX + 1e-6),
            "cooled" => assert!(j.before[0] <= T_MIN && j.before[0] > T_MIN - 1e-6),
            other => panic!("unexpected edge {other}"),
        }
        assert_eq!(j.after[1], 0.0, "tau reset");
    }
    // The weak heater never reaches T_MAX and times out instead.
    let weak_model = model(21.0);
    let weak = simulate(&weak_model, 3000);
    assert!(weak.count("timeout").unwrap() > 0);
    assert_eq!(weak.count("reached"), Some(0));
    let timeout = weak_model.edge("timeout").unwrap().id;
    for j in weak.trace.jumps.iter().filter(|j| j.edge == timeout) {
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

/// The budgeted ball's model file, with the parameters of `set`.
fn budgeted_twin(set: &[(&str, f64)]) -> Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../spec/examples/budgeted_ball.toml");
    let set: Vec<(String, f64)> = set.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    model_file::load(&path, &set).unwrap_or_else(|e| panic!("{e}"))
}

/// A run of a model file's automaton from the ball's drop, as the Rust
/// twin runs: RK4 with the file's step, jumps located to 1e-9 in time; and
/// the automaton.
fn budgeted_file_run(
    m: &Model,
    max_jumps: u64,
) -> (SystemAutomaton, Run<ModeId, Vec<f64>, Vec<f64>>) {
    let step = m.problem.sampling_time.unwrap();
    let (aut, ids) = m.system.automaton(step, 1e-9).unwrap();
    let run = Executor::new(&aut)
        .limits(Limits {
            max_steps: 1_000_000,
            max_jumps,
        })
        .trace(TraceLevel::Jumps)
        .monitor(true)
        .run(
            ids[m.system.initial[0]],
            vec![budgeted_ball::H0, 0.0],
            |x| x.clone(),
        );
    (aut, run)
}

/// `(edge label, time, state after)` of each jump of a run (twins are two
/// automata: their edges are compared by label).
fn jumps<Q, X: AsRef<[f64]>>(run: &Run<Q, X, X>) -> Vec<(String, f64, Vec<f64>)>
where
    Q: Copy,
{
    run.trace
        .jumps
        .iter()
        .map(|j| (j.label.clone(), j.t, j.after.as_ref().to_vec()))
        .collect()
}

/// The twins' runs take the same edges at the same times (each located to
/// 1e-9 s, so the gaps add up by one tolerance a jump) into the same
/// states, and end the same way.
/// The Rust twin's run and the file's, with the system whose names the
/// file's modes have (each twin names its modes; the endings must read the
/// same).
fn assert_same_runs<Q: hybrid_automaton::automaton::Mode>(
    rust: &Run<Q, [f64; 2], [f64; 2]>,
    rust_aut: &hybrid_automaton::HybridAutomaton<Q, [f64; 2]>,
    file: &Run<ModeId, Vec<f64>, Vec<f64>>,
    file_aut: &SystemAutomaton,
) {
    assert_eq!(
        rust.termination.text(rust_aut),
        file.termination.text(file_aut)
    );
    let (a, b) = (jumps(rust), jumps(file));
    let edges = |j: &[(String, f64, Vec<f64>)]| j.iter().map(|j| j.0.clone()).collect::<Vec<_>>();
    assert_eq!(edges(&a), edges(&b));
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            (x.1 - y.1).abs() <= 1e-8 * (k + 1) as f64,
            "jump {k}: {x:?} {y:?}"
        );
        for (p, q) in x.2.iter().zip(&y.2) {
            assert!((p - q).abs() <= 1e-7, "jump {k}: {x:?} {y:?}");
        }
    }
}

#[test]
fn the_budgeted_ball_twins_stop_at_the_budget_with_the_same_jumps() {
    use budgeted_ball::*;
    let rust_aut = model(ALLOWED);
    let rust = simulate(&rust_aut, 100);
    let m = budgeted_twin(&[]);
    assert_eq!(m.system.budgets.len(), 1);
    assert_eq!(m.system.budgets[0].max, ALLOWED);
    let (file_aut, file) = budgeted_file_run(&m, 100);
    let named = |aut_budget: Option<&str>| aut_budget == Some("bounces");
    assert!(
        matches!(rust.termination, Termination::BudgetExceeded { budget } if named(rust_aut.budget_name(budget)))
    );
    assert!(
        matches!(file.termination, Termination::BudgetExceeded { budget } if named(file_aut.budget_name(budget))),
        "{:?}",
        file.termination
    );
    assert_eq!(
        file.termination.text(&file_aut),
        "budget `bounces` exceeded"
    );
    // Exactly the budget's traversals, then the run stops.
    assert_eq!(file.jumps, ALLOWED);
    assert_eq!(file.count("bounce"), Some(ALLOWED));
    assert_same_runs(&rust, &rust_aut, &file, &file_aut);
    // With a budget of 3 the file's run stops after 3 bounces.
    let (three_aut, three) = budgeted_file_run(&budgeted_twin(&[("allowed", 3.0)]), 100);
    assert!(
        matches!(three.termination, Termination::BudgetExceeded { budget } if named(three_aut.budget_name(budget))),
        "{:?}",
        three.termination
    );
    assert_eq!(three.count("bounce"), Some(3));
    assert_eq!(three.jumps, 3);
    // With a budget the ball does not spend, both twins settle at rest.
    let rust_aut = model(20);
    let rust = simulate(&rust_aut, 100);
    let twenty = budgeted_twin(&[("allowed", 20.0)]);
    let (file_aut, file) = budgeted_file_run(&twenty, 100);
    assert_eq!(rust.termination, Termination::Terminal(Ball::Rest));
    assert_eq!(
        rust.trace.jumps.last().map(|j| j.label.as_str()),
        Some("settle")
    );
    assert_same_runs(&rust, &rust_aut, &file, &file_aut);
}

/// `(kind, subject, verdict)` of every check of a report.
fn verdicts(r: &Report) -> Vec<(CheckKind, String, Verdict)> {
    r.checks
        .iter()
        .map(|c| (c.kind, c.subject.clone(), c.verdict))
        .collect()
}

#[test]
fn the_budgeted_ball_twins_get_the_same_verdicts() {
    use budgeted_ball::*;
    let rust = report(&model(ALLOWED));
    let file = budgeted_twin(&[]).verify().unwrap();
    // The budget resolves the bounce cycle in both.
    for r in [&rust, &file] {
        let live: Vec<_> = r.of_kind(CheckKind::Livelock).collect();
        assert!(!live.is_empty(), "{r}");
        assert!(
            live.iter().all(|c| c.verdict == Verdict::ResolvedByBudget),
            "{r}"
        );
        assert_eq!(r.standing(), Standing::Proved, "{r}");
    }
    // Every check of the Rust twin has the same verdict in the file's report.
    let file_verdicts = verdicts(&file);
    for (kind, subject, verdict) in verdicts(&rust) {
        if let Some((_, _, v)) = file_verdicts
            .iter()
            .find(|(k, s, _)| *k == kind && *s == subject)
        {
            assert_eq!(*v, verdict, "{kind:?} {subject}: {rust}\n{file}");
        }
    }
}

#[test]
fn without_its_budget_the_budgeted_ball_has_a_livelock() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../spec/examples/budgeted_ball.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find("\n[[budget]]").unwrap();
    let end = start + text[start..].find("\n[[initial]]").unwrap();
    let unbudgeted = format!("{}{}", &text[..start], &text[end..]);
    let m = model_file::parse("m.toml", &unbudgeted, &[]).unwrap();
    assert!(m.system.budgets.is_empty());
    let r = m.verify().unwrap();
    let live = r
        .of_kind(CheckKind::Livelock)
        .find(|c| c.verdict == Verdict::Fail);
    let live = live.unwrap_or_else(|| panic!("{r}"));
    assert!(
        live.witnesses
            .iter()
            .any(|w| matches!(w, Witness::Cycle { edges, .. } if edges == &["bounce"])),
        "{live}"
    );
}
