//! Linear questions are decided exactly: thin sets are not empty, and a
//! relation false only on a thin strip is refuted by a rational point.

use hybrid_automaton::automaton::{Cmp, Edge, Guard, HybridAutomaton, Step};
use hybrid_automaton::certificate::{Answer, check};
use hybrid_automaton::verify::{self, CheckKind, Verdict, VerifyOptions, relations};

fn g(s: &str) -> Guard {
    Guard::parse(s).unwrap()
}

/// A relation "POS and B never hold together" over `x > 0` and `b`.
fn claimed(b: (Cmp, f64)) -> HybridAutomaton<&'static str, [f64; 1]> {
    HybridAutomaton::builder("relation")
        .variables(&["x"])
        .mode("idle", |_: &mut [f64; 1]| Step::Advanced { dt: 1.0 })
        .terminal("done")
        .initial("idle")
        .linear_atom("POS", None, vec![1.0], Cmp::Gt, 0.0)
        .linear_atom("B", None, vec![1.0], b.0, b.1)
        .relation("apart", g("!POS | !B"))
        .edge(Edge::new("go", "idle", "done").guard(g("POS")))
        .build()
        .unwrap()
}

#[test]
fn a_relation_false_only_on_a_thin_strip_is_refuted() {
    // x > 0 and x < 5e-8 hold together on (0, 5e-8).
    let h = claimed((Cmp::Lt, 5e-8));
    let r = relations(&h, &VerifyOptions::new());
    assert_eq!(r[0].verdict, Verdict::Fail, "{}", r[0]);
    // Control: x > 0 and x <= 0 never hold together.
    let h = claimed((Cmp::Le, 0.0));
    let r = relations(&h, &VerifyOptions::new());
    assert_eq!(r[0].verdict, Verdict::Pass, "{}", r[0]);
}

#[test]
fn every_collected_question_carries_a_certificate_that_checks() {
    let h = claimed((Cmp::Le, 0.0));
    let report = verify::verify(&h, &VerifyOptions::new().collect_questions(true));
    assert_eq!(
        report
            .of_kind(CheckKind::Relation)
            .next()
            .map(|c| c.verdict),
        Some(Verdict::Pass)
    );
    assert!(!report.questions.is_empty());
    for d in &report.questions {
        let cert = d
            .certificate
            .as_ref()
            .expect("decided questions carry a certificate");
        assert_eq!(check(&d.question, cert), Ok(d.answer), "{}", d.context);
        assert_ne!(d.answer, Answer::Unknown);
        assert_eq!(d.question.vars, vec!["x".to_string()]);
    }
    // Not collected unless asked.
    let report = verify::verify(&h, &VerifyOptions::new());
    assert!(report.questions.is_empty());
}
