//! Graph checks: reachability, termination, livelocks resolved (or not) by
//! variants and budgets, coverage; and the report's text and JSON.

use hybrid_automaton::automaton::{Builder, Edge, Executor, Guard, HybridAutomaton, Step};
use hybrid_automaton::verify::{
    CheckKind, Ids, Report, Verdict, VerifyOptions, Witness, edge_coverage, livelocks,
    reachability, terminal_reachability, verify,
};

fn g(s: &str) -> Guard {
    Guard::parse(s).unwrap()
}

fn idle(_: &mut u32) -> Step {
    Step::Advanced { dt: 1.0 }
}

/// The shape of the paper's Fig. 3: six modes, ten edges, with the
/// guards of eqs. 2, 8, 10, 12, 18-21 over opaque atoms. Only the graph
/// and the guard algebra matter here.
fn fig3() -> Builder<&'static str, u32> {
    let mut b = HybridAutomaton::builder("fig. 3")
        .mode("q1", idle)
        .mode("q2", idle)
        .mode("q3", idle)
        .mode("q4", idle)
        .terminal("q5")
        .terminal("q6")
        .initial("q1");
    for (bit, (a, eq)) in [
        ("FAR", "eq. 2"),
        ("Q1", "eq. 6"),
        ("Q2", "eq. 7"),
        ("REACHED", "eq. 18"),
        ("BAD_J", "eq. 19"),
        ("MORE", "eq. 20"),
    ]
    .into_iter()
    .enumerate()
    {
        b = b.atom(a, Some(eq), a, move |x: &u32| x & (1 << bit) != 0);
    }
    b.edge(Edge::new("g12", "q1", "q2").guard(g("true \\ ((Q1 | Q2) \\ FAR) \\ FAR")))
        .edge(Edge::new("g13", "q1", "q3").guard(g("(Q1 | Q2) \\ FAR")))
        .edge(Edge::new("g16", "q1", "q6").guard(g("FAR")))
        .edge(Edge::new("g21", "q2", "q1").guard(g("BAD_J")))
        .edge(Edge::new("g23", "q2", "q3").guard(g("(Q1 | Q2) \\ FAR")))
        .edge(Edge::new("g24", "q2", "q4").guard(g("REACHED \\ ((Q1 | Q2) \\ FAR) \\ FAR")))
        .edge(Edge::new("g26", "q2", "q6").guard(g("FAR")))
        .edge(Edge::new("g31", "q3", "q1").guard(g("true")))
        .edge(Edge::new("g42", "q4", "q2").guard(g("MORE")))
        .edge(Edge::new("g45", "q4", "q5").guard(g("!MORE")))
}

#[test]
fn fig3_livelock_needs_every_cycle_covered() {
    // Targets left decreases on g42; bends are budgeted on g31. The
    // re-estimation loop q1 -> q2 -> q1 is still uncovered.
    let h = fig3()
        .variant("targets", &["g42"], |_: &u32| 0.0)
        .budget("bends", &["g31"], 10)
        .build()
        .unwrap();
    let checks = livelocks(&h);
    assert_eq!(checks.len(), 1);
    let c = &checks[0];
    assert_eq!(c.subject, "{q1, q2, q3, q4}");
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    let Witness::Cycle { edges, modes, .. } = &c.witnesses[0] else {
        panic!("{c}")
    };
    assert_eq!(edges.len(), 2, "{c}");
    assert!(edges.contains(&"g12".to_string()) && edges.contains(&"g21".to_string()));
    assert_eq!(modes.len(), 2);
    // A budget on re-estimations covers the last cycle, but the variant's
    // measure is an opaque closure, so the verdict rests on it: unverified.
    let h = fig3()
        .variant("targets", &["g42"], |_: &u32| 0.0)
        .budget("bends", &["g31"], 10)
        .budget("re-estimations", &["g21"], 100)
        .build()
        .unwrap();
    let c = &livelocks(&h)[0];
    assert_eq!(c.verdict, Verdict::Unverified, "{c}");
    assert!(c.summary.contains("variant `targets`") && c.summary.contains("budget `bends`"));
    // Opaque variants alone cover every cycle, and are not proved either.
    let h = fig3()
        .variant("lexicographic", &["g42", "g31", "g21"], |_: &u32| 0.0)
        .build()
        .unwrap();
    assert_eq!(livelocks(&h)[0].verdict, Verdict::Unverified);
}

#[test]
fn fig3_graph_and_q1_guards() {
    let h = fig3().build().unwrap();
    assert_eq!(reachability(&h).verdict, Verdict::Pass);
    assert_eq!(terminal_reachability(&h).verdict, Verdict::Pass);
    // The states are the atoms' bits: drawing them shows every overlap.
    let report = verify(&h, &VerifyOptions::new().search(0u32..64, 256));
    // eqs. 8 and 10 make q1's guards disjoint and exhaustive by construction.
    for kind in [CheckKind::Disjointness, CheckKind::Exhaustiveness] {
        assert_eq!(
            report.find(kind, "mode `q1`").unwrap().verdict,
            Verdict::Pass
        );
    }
    // q3 and q4 too.
    for q in ["mode `q3`", "mode `q4`"] {
        assert_eq!(
            report.find(CheckKind::Disjointness, q).unwrap().verdict,
            Verdict::Pass
        );
        assert_eq!(
            report.find(CheckKind::Exhaustiveness, q).unwrap().verdict,
            Verdict::Pass
        );
    }
    // Eq. 19 is not differenced with the others, so in q2 it overlaps them.
    let d = report.find(CheckKind::Disjointness, "mode `q2`").unwrap();
    assert_eq!(d.verdict, Verdict::Fail);
    let pairs: Vec<&Vec<String>> = d
        .witnesses
        .iter()
        .filter_map(|w| match w {
            Witness::Overlap { edges, .. } => Some(edges),
            _ => None,
        })
        .collect();
    assert_eq!(pairs.len(), 3, "{d}");
    assert!(pairs.iter().all(|e| e.contains(&"g21".to_string())));
}

#[test]
fn unreachable_and_stuck_modes_are_named() {
    let h: HybridAutomaton<&str, u32> = HybridAutomaton::builder("bad graph")
        .mode("a", idle)
        .mode("b", idle)
        .mode("island", idle)
        .terminal("end")
        .initial("a")
        .edge(Edge::new("ab", "a", "b"))
        .edge(Edge::new("ba", "b", "a"))
        .edge(Edge::new("ie", "island", "end"))
        .build()
        .unwrap();
    let r = reachability(&h);
    assert_eq!(r.verdict, Verdict::Fail);
    assert_eq!(
        r.witnesses,
        vec![Witness::Modes {
            modes: vec!["island".into(), "end".into()],
            ids: Ids::modes(vec![
                h.mode_id("island").unwrap(),
                h.mode_id("end").unwrap()
            ]),
        }]
    );
    let t = terminal_reachability(&h);
    assert_eq!(t.verdict, Verdict::Fail);
    assert_eq!(
        t.witnesses,
        vec![Witness::Modes {
            modes: vec!["a".into(), "b".into()],
            ids: Ids::modes(vec![h.mode_id("a").unwrap(), h.mode_id("b").unwrap()]),
        }]
    );
}

#[test]
fn coverage_lists_the_edges_never_taken() {
    let h = fig3().build().unwrap();
    // A run that goes q1 -> q6 at once (FAR is bit 0).
    let run = Executor::new(&h).run("q1", 1, |_| ());
    assert_eq!(run.count("g16"), Some(1));
    let c = edge_coverage(&h, [run.edge_counts.as_slice()]);
    assert_eq!(c.verdict, Verdict::Fail);
    let Witness::Untaken { edges, ids } = &c.witnesses[0] else {
        panic!()
    };
    assert_eq!(edges.len(), 9);
    // The IDs name the same edges as the labels, in the same order.
    let by_id: Vec<&str> = ids
        .edge_ids
        .iter()
        .map(|&id| h.edge_label(id).unwrap())
        .collect();
    assert_eq!(by_id, *edges);
    assert!(!edges.contains(&"g16".to_string()));
    let report = verify(&h, &VerifyOptions::new().coverage(&run.edge_counts));
    assert_eq!(
        report
            .find(CheckKind::Coverage, "the runs")
            .unwrap()
            .verdict,
        Verdict::Fail
    );
}

#[test]
fn the_report_reads_as_text_and_round_trips_as_json() {
    let h = fig3()
        .relation("reached is near", g("!REACHED | !FAR"))
        .build()
        .unwrap();
    // No search: q2's overlaps are symbolic only, and the relation is
    // neither proved nor broken.
    let report = verify(&h, &VerifyOptions::new());
    let text = report.to_string();
    assert!(text.starts_with("verification of `fig. 3`:"), "{text}");
    assert!(
        text.contains("[unverified] disjointness, mode `q2`"),
        "{text}"
    );
    assert!(
        text.contains("[unverified] relation, `reached is near` (!REACHED | !FAR)"),
        "{text}"
    );
    let json = serde_json::to_string(&report).unwrap();
    let back: Report = serde_json::from_str(&json).unwrap();
    assert_eq!(back, report);
    assert!(!report.passed());
    assert!(report.failures().all(|c| c.verdict == Verdict::Fail));
}
