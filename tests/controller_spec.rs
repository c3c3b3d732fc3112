//! The controller's model as specified in `spec/kinematic-free.toml`: the
//! ten edges of Fig. 3 and nothing else, and the spec and the Rust bindings
//! agree (a name either side does not know is an error).

use hybrid_robot::automaton::Guard;
use hybrid_robot::controller::{
    ControllerError, ControllerMode, ControllerParams, KfMode, MAX_DSM_PERIODS_PER_VISIT,
    ModelSpec, build_automaton,
};
use hybrid_robot::verify::{
    CheckKind, Proptest, Standing, Verdict, VerifyOptions, Witness, verify,
};
use std::collections::BTreeSet;

fn shipped() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/spec/kinematic-free.toml"
    ))
    .unwrap()
}

#[test]
fn the_automaton_has_the_ten_edges_of_fig3_and_nothing_else() {
    let spec = hybrid_robot::controller::kinematic_free_spec().unwrap();
    let aut = build_automaton(&spec, &ControllerParams::default(), 20).unwrap();
    let edges: BTreeSet<(KfMode, KfMode)> = aut.edges().map(|e| (e.source, e.target)).collect();
    use KfMode::*;
    let fig3: BTreeSet<(KfMode, KfMode)> = [
        (Q1, Q2),
        (Q1, Q3),
        (Q1, Q6), // eqs. 10, 8, 2
        (Q2, Q1),
        (Q2, Q3),
        (Q2, Q4),
        (Q2, Q6), // eqs. 19, 9, 18, 2
        (Q3, Q1), // eq. 12
        (Q4, Q2),
        (Q4, Q5), // eqs. 20, 21
    ]
    .into_iter()
    .collect();
    assert_eq!(edges, fig3);
    assert_eq!(aut.edges().count(), 10);
    let modes: Vec<KfMode> = aut.modes().collect();
    assert_eq!(modes.len(), 6);
    assert_eq!(aut.initial_modes().collect::<Vec<_>>(), vec![Q1]);
    assert_eq!(
        aut.terminal_modes().collect::<BTreeSet<_>>(),
        [Q5, Q6].into_iter().collect()
    );
    // Eq. 11's edge resets the joints; the others that reset change only
    // the counters (and the queue), as their declared updates say.
    for e in aut.edges() {
        let expect = match (e.source, e.target) {
            (Q3, Q1) => "centre_blocked_joints",
            (Q4, Q2) | (Q4, Q5) => "pop_target",
            (Q2, Q1) => "spend_estimation",
            _ => "id",
        };
        assert_eq!(e.reset, expect, "reset of {}", e.label);
    }
}

#[test]
fn guards_read_as_the_paper_prints_them() {
    let spec = hybrid_robot::controller::kinematic_free_spec().unwrap();
    let g = spec.guards();
    let atoms = |l: &str| g[l].atoms().into_iter().collect::<Vec<_>>();
    // eq. 19, with a re-estimation left
    assert_eq!(atoms("q2->q1"), vec!["ESTIMATION_LEFT", "JACOBIAN_BAD"]);
    assert_eq!(atoms("q4->q2"), vec!["TARGETS_LEFT"]); // eq. 20
    assert_eq!(g["q3->q1"], Guard::True); // eq. 12
    // eq. 10 is the complement of eqs. 8 and 2 in q1: check by brute force.
    let names = ["FAR", "Q1", "Q2", "NO_BEND_LEFT", "BEND_LEFT"];
    for bits in 0..32u32 {
        let mut val = |n: &str| {
            names
                .iter()
                .position(|m| *m == n)
                .is_some_and(|i| bits >> i & 1 == 1)
        };
        let held: Vec<bool> = ["q1->q2", "q1->q3", "q1->q6"]
            .iter()
            .map(|l| g[*l].eval(&mut val))
            .collect();
        assert_eq!(
            held.iter().filter(|b| **b).count(),
            1,
            "exactly one q1 edge at {bits:05b}"
        );
    }
}

#[test]
fn an_unknown_atom_in_the_spec_is_an_error() {
    let text = shipped().replace(
        "guard = \"JACOBIAN_BAD & ESTIMATION_LEFT\"",
        "guard = \"JACOBIAN_WORSE\"",
    );
    let err = ModelSpec::from_toml_str(&text, "k.toml").unwrap_err();
    assert!(
        err.to_string().contains("unknown atom `JACOBIAN_WORSE`"),
        "{err}"
    );
}

#[test]
fn a_spec_atom_without_a_rust_binding_is_an_error() {
    let text = shipped()
        .replace("name = \"NO_BEND_LEFT\"", "name = \"NO_BEND_LEFT_EITHER\"")
        .replace("& NO_BEND_LEFT)", "& NO_BEND_LEFT_EITHER)")
        .replace("| NO_BEND_LEFT)", "| NO_BEND_LEFT_EITHER)");
    let spec = ModelSpec::from_toml_str(&text, "k.toml").unwrap();
    let err = build_automaton(&spec, &ControllerParams::default(), 5)
        .err()
        .unwrap();
    assert!(matches!(err, ControllerError::Model(_)), "{err}");
    assert!(err.to_string().contains("NO_BEND_LEFT_EITHER"), "{err}");
}

#[test]
fn a_rust_atom_the_spec_never_uses_is_an_error() {
    // Drop the declaration of NO_BEND_LEFT and every use of it.
    let text = shipped();
    let start = text.find("[[atom]]\nname = \"NO_BEND_LEFT\"").unwrap();
    let end = start + text[start..].find("\n\n").unwrap();
    let text = format!("{}{}", &text[..start], &text[end..])
        .replace("FAR | ((Q1 | Q2) & NO_BEND_LEFT)", "FAR");
    let spec = ModelSpec::from_toml_str(&text, "k.toml").unwrap();
    let err = build_automaton(&spec, &ControllerParams::default(), 5)
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "k.toml: bindings: the registry binds atom `NO_BEND_LEFT`, which the file never uses"
    );
}

#[test]
fn guard_references_in_a_cycle_are_an_error() {
    let text = shipped().replace(
        "guard = \"JACOBIAN_BAD & ESTIMATION_LEFT\"",
        "guard = \"g(q2,q1)\"",
    );
    let err = ModelSpec::from_toml_str(&text, "k.toml").unwrap_err();
    assert!(err.to_string().contains("cycle"), "{err}");
}

#[test]
fn every_hole_of_the_paper_is_decided_with_a_reason() {
    let spec = hybrid_robot::controller::kinematic_free_spec().unwrap();
    let holes: Vec<&str> = spec.decisions.iter().map(|d| d.hole.as_str()).collect();
    for needle in [
        "|dx| = 10",
        "beta = 2",
        "REACHED and JACOBIAN_BAD",
        "zero Jacobian column",
        "probe size",
        "bend bound:",
        "estimation bound:",
        "a bound on DSM periods",
        "eq. 8's Q2 branch",
        "one-sided angle limits",
        "rows of J",
        "epsilon_max = 1.5",
    ] {
        assert!(
            holes.iter().any(|h| h.contains(needle)),
            "no decision on {needle}"
        );
    }
    assert!(
        spec.decisions
            .iter()
            .all(|d| !d.choice.is_empty() && !d.reason.is_empty())
    );
}

/// Every decision says which controllers use it; the paper's semantics use
/// no addition of ours, and every addition the code has is declared.
#[test]
fn every_decision_names_its_modes_and_the_paper_uses_no_addition() {
    let spec = hybrid_robot::controller::kinematic_free_spec().unwrap();
    for d in &spec.decisions {
        assert!(!d.applies_to.is_empty(), "`{}` names no controller", d.hole);
        for m in &d.applies_to {
            assert!(
                ControllerMode::from_name(m).is_some(),
                "`{}`: `{m}` is not a controller",
                d.hole
            );
        }
        if d.addition {
            assert!(
                !d.applies_to.iter().any(|m| m == "paper"),
                "the addition `{}` applies to the paper's semantics",
                d.hole
            );
        }
    }
    // Each addition is named before the colon of its `hole`.
    let additions: BTreeSet<&str> = spec
        .decisions
        .iter()
        .filter(|d| d.addition)
        .filter_map(|d| d.hole.split_once(':').map(|(name, _)| name))
        .collect();
    let expected: BTreeSet<&str> = [
        "bend bound",
        "estimation bound",
        "bend cap",
        "bend margin",
        "eq. 11 fraction",
        "stall",
        "shell",
        "centring cap",
        "aimed step",
        "lookahead step",
        "whole-period planner",
        "no-op bend",
        "lengthening spare",
        "damped pseudo-inverse",
        "Broyden update",
        "oracle",
    ]
    .into_iter()
    .collect();
    assert_eq!(additions, expected);
}

#[test]
fn verify_passes_on_the_shipped_model_and_finds_the_q2_overlaps_the_paper_calls_disjoint() {
    let spec = hybrid_robot::controller::kinematic_free_spec().unwrap();
    let aut = build_automaton(&spec, &ControllerParams::default(), 20).unwrap();
    let opts = VerifyOptions::new().search(
        Proptest(hybrid_robot::controller::sampling::kf_state()),
        400,
    );
    let report = verify(&aut, &opts);
    // Proved: nothing failed and nothing unverified.
    assert_eq!(report.standing(), Standing::Proved, "{report}");
    let q2 = report
        .find(CheckKind::Disjointness, "mode `q2`")
        .expect("q2 disjointness checked");
    assert_eq!(q2.verdict, Verdict::ResolvedByPriority, "{report}");
    assert_eq!(
        q2.witnesses.len(),
        3,
        "eq. 19 overlaps eqs. 2, 9 and 18: {report}"
    );
    // The counters bound every cycle: each declared variant is proved.
    for v in ["targets_left", "bends_left", "estimations_left"] {
        let c = report
            .find(CheckKind::Variant, &format!("variant `{v}`"))
            .unwrap_or_else(|| panic!("no variant `{v}` in\n{report}"));
        assert_eq!(c.verdict, Verdict::Pass, "{c}");
        let b = report
            .find(CheckKind::Bounds, &format!("variable `{v}`"))
            .unwrap_or_else(|| panic!("no bounds of `{v}` in\n{report}"));
        assert_eq!(b.verdict, Verdict::Pass, "{b}");
    }
    let cycles: Vec<_> = report.of_kind(CheckKind::Livelock).collect();
    assert!(
        !cycles.is_empty()
            && cycles
                .iter()
                .all(|c| c.verdict == Verdict::ResolvedByVariant),
        "{report}"
    );
    // q2 may stay, and its dwell budget bounds each visit.
    let dwell = report.find(CheckKind::Dwell, "mode `q2`").unwrap();
    assert_eq!(dwell.verdict, Verdict::ResolvedByBudget, "{dwell}");
    assert!(
        dwell.summary.contains(&format!(
            "at most {MAX_DSM_PERIODS_PER_VISIT} steps per visit"
        )),
        "{dwell}"
    );
    assert_eq!(report.termination.verdict, Verdict::Pass, "{report}");
    assert_eq!(
        report.termination.statement,
        "every run ends in q5, q6 or the step budget of q2"
    );
}

/// The verifier's report on a mutated copy of the shipped spec.
fn verify_mutant(edit: impl Fn(String) -> String) -> hybrid_robot::verify::Report {
    let text = edit(shipped());
    assert_ne!(text, shipped(), "the mutation changed nothing");
    let spec = ModelSpec::from_toml_str(&text, "mutant.toml").unwrap();
    let aut = build_automaton(&spec, &ControllerParams::default(), 20).unwrap();
    let opts = VerifyOptions::new().search(
        Proptest(hybrid_robot::controller::sampling::kf_state()),
        100,
    );
    verify(&aut, &opts)
}

#[test]
fn a_variant_declared_on_an_edge_that_does_not_decrease_it_fails_with_a_witness() {
    // targets_left also declared on q2->q1, which pops no target.
    let r = verify_mutant(|t| {
        t.replace(
            "edges = [\"q4->q2\"]\nmeasure = \"targets_left\"",
            "edges = [\"q4->q2\", \"q2->q1\"]\nmeasure = \"targets_left\"",
        )
    });
    let c = r
        .find(CheckKind::Variant, "variant `targets_left`")
        .unwrap();
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    assert!(
        c.summary
            .contains("edge `q2->q1` does not decrease it by 1"),
        "{c}"
    );
    assert!(!c.witnesses.is_empty(), "{c}");
    assert_eq!(r.standing(), Standing::Failed, "{r}");
}

#[test]
fn without_the_reestimation_allowance_the_cycle_q1_q2_q1_is_a_livelock_with_a_witness() {
    // eq. 19 as printed, with no counter: nothing bounds q1 -> q2 -> q1.
    let r = verify_mutant(|t| {
        let t = t.replace(
            "guard = \"JACOBIAN_BAD & ESTIMATION_LEFT\"",
            "guard = \"JACOBIAN_BAD\"",
        );
        let t = t.replace(
            "update = \"estimations_left := estimations_left - 1\"\n",
            "",
        );
        let start = t.find("[[variant]]\nname = \"estimations_left\"").unwrap();
        let end = start + t[start..].find("\n\n").unwrap() + 2;
        format!("{}{}", &t[..start], &t[end..])
    });
    let l = r
        .of_kind(CheckKind::Livelock)
        .next()
        .expect("a livelock check");
    assert_eq!(l.verdict, Verdict::Fail, "{l}");
    assert!(l.summary.contains("the cycle q1 -> q2 -> q1"), "{l}");
    let Witness::Cycle { edges, .. } = &l.witnesses[0] else {
        panic!("{l}")
    };
    assert_eq!(edges, &["q1->q2".to_string(), "q2->q1".to_string()]);
    assert_eq!(r.standing(), Standing::Failed, "{r}");
}

#[test]
fn without_its_priorities_the_printed_model_fails_disjointness_in_q2() {
    // The paper: "Obviously, g(q_i, .) is disjoint for all i". As printed it is not.
    let text: String = shipped()
        .lines()
        .filter(|l| !l.trim_start().starts_with("priority"))
        .map(|l| format!("{l}\n"))
        .collect();
    let spec = ModelSpec::from_toml_str(&text, "as-printed.toml").unwrap();
    let aut = build_automaton(&spec, &ControllerParams::default(), 20).unwrap();
    let opts = VerifyOptions::new().search(
        Proptest(hybrid_robot::controller::sampling::kf_state()),
        400,
    );
    let report = verify(&aut, &opts);
    let q2 = report.find(CheckKind::Disjointness, "mode `q2`").unwrap();
    assert_eq!(q2.verdict, Verdict::Fail, "{report}");
    assert!(!report.passed());
}

#[test]
#[ignore = "needs spin and gcc (Debian: spin); .ci/run runs it, step spin"]
fn spin_agrees_on_the_promela_export_of_the_shipped_model_and_of_the_mutant_without_the_allowance()
{
    use hybrid_automaton_testkit::spin;
    // Two targets keep spin's state space small; the counters' bounds
    // scale with the path and the graph does not.
    let spec = hybrid_robot::controller::kinematic_free_spec().unwrap();
    let aut = build_automaton(&spec, &ControllerParams::default(), 2).unwrap();
    let out = spin::check(&aut.to_promela().unwrap());
    assert_eq!(out.safety_errors, 0, "{}", out.log);
    assert_eq!(out.cycle_errors, 0, "{}", out.log);
    assert!(out.complete, "{}", out.log);
    // eq. 19 with no counter: spin finds the cycle q1 -> q2 -> q1, as verify does.
    let text = shipped()
        .replace(
            "guard = \"JACOBIAN_BAD & ESTIMATION_LEFT\"",
            "guard = \"JACOBIAN_BAD\"",
        )
        .replace(
            "update = \"estimations_left := estimations_left - 1\"\n",
            "",
        );
    let start = text
        .find("[[variant]]\nname = \"estimations_left\"")
        .unwrap();
    let end = start + text[start..].find("\n\n").unwrap() + 2;
    let text = format!("{}{}", &text[..start], &text[end..]);
    let spec = ModelSpec::from_toml_str(&text, "mutant.toml").unwrap();
    let aut = build_automaton(&spec, &ControllerParams::default(), 2).unwrap();
    let out = spin::check(&aut.to_promela().unwrap());
    assert_eq!(out.cycle_errors, 1, "{}", out.log);
    let mut modes = out.cycle_modes.clone();
    modes.sort();
    modes.dedup();
    assert_eq!(modes, ["q1", "q2"], "{}", out.log);
}

/// The livelock check of the spec's automaton as printed with the atoms in
/// `keep` left in (their `as_printed` mark taken off the spec's text first).
fn livelock_as_printed(keep: &[&str]) -> (Verdict, String, String) {
    let mut text = shipped();
    for atom in keep {
        let at = text.find(&format!("name = \"{atom}\"")).unwrap();
        let mark = text[at..].find("as_printed = ").unwrap() + at;
        let end = text[mark..].find('\n').unwrap() + mark;
        text.replace_range(mark..=end, "");
    }
    let spec = ModelSpec::from_toml_str(&text, "kinematic-free.toml").unwrap();
    let (printed, removed) = spec.as_printed();
    let params = ControllerParams {
        mode: ControllerMode::Paper,
        ..ControllerParams::default()
    };
    let aut =
        hybrid_robot::controller::build_automaton_without(&printed, &removed, &params, 20).unwrap();
    let report = verify(&aut, &VerifyOptions::new());
    let l = report
        .checks
        .iter()
        .find(|c| c.kind == CheckKind::Livelock)
        .unwrap();
    let guards = printed
        .edges
        .iter()
        .map(|e| format!("{}: {}", e.label(), e.guard))
        .collect::<Vec<_>>()
        .join("; ");
    (l.verdict, l.summary.clone(), guards)
}

/// The paper's automaton as printed (no bend or re-estimation counter, the
/// guards of eqs. 2, 8, 9 and 19 as the paper prints them) does not
/// terminate: its livelock check fails on the bend cycle. Each counter is
/// needed: with only the bend counter the re-estimation cycle q1 -> q2 ->
/// q1 remains, with only the re-estimation counter the bend cycle q1 -> q3
/// -> q1, and with both (the shipped automaton) no livelock is left.
#[test]
fn the_papers_automaton_as_printed_does_not_terminate_and_each_counter_is_needed() {
    let (v, summary, guards) = livelock_as_printed(&[]);
    assert_eq!(v, Verdict::Fail, "{summary}");
    assert!(summary.contains("q1 -> q3 -> q1"), "{summary}");
    for printed in [
        "q1->q6: FAR;",
        "q2->q6: FAR;",
        "q1->q3: (Q1 | Q2) \\ FAR;",
        "q2->q1: JACOBIAN_BAD;",
    ] {
        assert!(guards.contains(printed), "{printed} in {guards}");
    }
    assert!(!guards.contains("BEND_LEFT") && !guards.contains("ESTIMATION_LEFT"));
    let (v, summary, _) = livelock_as_printed(&["BEND_LEFT"]);
    assert_eq!(v, Verdict::Fail, "{summary}");
    assert!(summary.contains("q1 -> q2 -> q1"), "{summary}");
    let (v, summary, _) = livelock_as_printed(&["ESTIMATION_LEFT"]);
    assert_eq!(v, Verdict::Fail, "{summary}");
    assert!(summary.contains("q1 -> q3 -> q1"), "{summary}");
    let (v, summary, _) = livelock_as_printed(&["BEND_LEFT", "ESTIMATION_LEFT"]);
    assert_eq!(v, Verdict::ResolvedByVariant, "{summary}");
}
