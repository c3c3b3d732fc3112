//! Small models shared by the tests of the termination checks and of the
//! Promela export.

use hybrid_automaton::automaton::{Builder, Edge, Guard, HybridAutomaton, Measure, Step, Var};

fn g(s: &str) -> Guard {
    Guard::parse(s).expect("a valid guard")
}

/// The counters of Fig. 3 and the truth of its opaque atoms.
#[derive(Debug, Clone, Default)]
pub struct S {
    /// Targets left.
    pub tl: i64,
    /// Bends left for this target.
    pub bl: i64,
    /// Re-estimations left.
    pub el: i64,
    /// Bit `i`: the `i`-th opaque atom holds.
    pub bits: u32,
}

/// A flow that only takes time.
pub fn idle(_: &mut S) -> Step {
    Step::Advanced { dt: 1.0 }
}

/// The guard of q1->q6 and q2->q6 (eq. 2, with the bend cap).
pub const G16: &str = "FAR | ((Q1 | Q2) & (NO_BEND_LEFT | BEND_FAILED))";

/// The graph of the paper's Fig. 3 with the counters as declared
/// variables; `q2->q1` spends a re-estimation when `estimations` is set.
pub fn fig3(estimations: bool, dwell: bool) -> Builder<&'static str, S> {
    fig3_with(estimations, dwell, true)
}

/// [`fig3`], with or without the declared variants.
pub fn fig3_with(estimations: bool, dwell: bool, variants: bool) -> Builder<&'static str, S> {
    let mut b = HybridAutomaton::builder("fig. 3 with counters")
        .mode("q1", idle)
        .mode("q2", idle)
        .mode("q3", idle)
        .mode("q4", idle)
        .terminal("q5")
        .terminal("q6")
        .initial("q1")
        .stay("q1", Guard::False)
        .stay("q2", Guard::True)
        .stay("q3", Guard::False)
        .stay("q4", Guard::False)
        .constant("targets", 3.0)
        .constant("max_bends", 2.0)
        .constant("max_estimations", 4.0)
        .var(
            Var::int("targets_left", 0, "targets").initial("targets"),
            |s: &S| s.tl as f64,
        )
        .var(
            Var::int("bends_left", 0, "max_bends").initial("max_bends"),
            |s: &S| s.bl as f64,
        )
        .var(
            Var::int("estimations_left", 0, "max_estimations").initial("max_estimations"),
            |s: &S| s.el as f64,
        )
        .var_atom("TARGETS_LEFT", "targets_left >= 1")
        .var_atom("NO_BEND_LEFT", "bends_left <= 0")
        .var_atom("ESTIMATIONS_LEFT", "estimations_left >= 1");
    for (bit, a) in ["FAR", "Q1", "Q2", "REACHED", "JACOBIAN_BAD", "BEND_FAILED"]
        .into_iter()
        .enumerate()
    {
        b = b.atom(a, None, a, move |s: &S| s.bits & (1 << bit) != 0);
    }
    let bad_j = if estimations {
        "JACOBIAN_BAD & ESTIMATIONS_LEFT"
    } else {
        "JACOBIAN_BAD"
    };
    b = b
        .edge(Edge::new("q1->q6", "q1", "q6").guard(g(G16)))
        .edge(Edge::new("q1->q3", "q1", "q3").guard(g(&format!("(Q1 | Q2) \\ ({G16})"))))
        .edge(Edge::new("q1->q2", "q1", "q2").guard(g(&format!("!(Q1 | Q2) \\ ({G16})"))))
        .edge(Edge::new("q2->q6", "q2", "q6").guard(g(G16)).priority(3))
        .edge(
            Edge::new("q2->q3", "q2", "q3")
                .guard(g(&format!("(Q1 | Q2) \\ ({G16})")))
                .priority(2),
        )
        .edge(
            Edge::new("q2->q4", "q2", "q4")
                .guard(g(&format!("REACHED \\ ({G16} | Q1 | Q2)")))
                .priority(1),
        )
        .edge(Edge::new("q2->q1", "q2", "q1").guard(g(bad_j)).priority(0))
        .edge(Edge::new("q3->q1", "q3", "q1"))
        .edge(Edge::new("q4->q2", "q4", "q2").guard(g("TARGETS_LEFT")))
        .edge(Edge::new("q4->q5", "q4", "q5").guard(g("!TARGETS_LEFT")))
        .update(
            "q2->q4",
            "targets_left := targets_left - 1; bends_left := max_bends",
        )
        .update("q3->q1", "bends_left := bends_left - 1");
    if variants {
        b = b
            .variant("targets_left", &["q2->q4"], Measure::expr("targets_left"))
            .variant("bends_left", &["q3->q1"], Measure::expr("bends_left"));
    }
    if estimations {
        b = b.update("q2->q1", "estimations_left := estimations_left - 1");
        if variants {
            b = b.variant(
                "estimations_left",
                &["q2->q1"],
                Measure::expr("estimations_left"),
            );
        }
    }
    if dwell {
        b = b.dwell_budget("q2", 100);
    }
    b
}
