//! Tests of the dwell proofs: a rate met exactly, one missed by a hair, and six-digit rounding.

use crate::automaton::{Cmp, Edge, Guard, HybridAutomaton, Ode};
use crate::verify::{CheckKind, Report, Verdict, VerifyOptions, verify};

/// `tau' = rate`, stays while `tau < 60`, leaves at 60; the dwell
/// measure `-tau` is declared to fall by `declared` per unit of time.
fn timer(rate: f64, declared: f64) -> Report {
    let h = HybridAutomaton::<&str, [f64; 1]>::builder("timer")
        .ode_mode("wait", Ode::affine(0.5, vec![vec![0.0]], vec![rate]))
        .terminal("done")
        .initial("wait")
        .linear_atom("IN_TIME", None, vec![1.0], Cmp::Lt, 60.0)
        .linear_atom("TIMEOUT", None, vec![1.0], Cmp::Ge, 60.0)
        .stay("wait", Guard::parse("IN_TIME").unwrap())
        .edge(Edge::new("timeout", "wait", "done").guard(Guard::parse("TIMEOUT").unwrap()))
        .dwell_measure("wait", vec![-1.0], declared)
        .build()
        .unwrap();
    verify(&h, &VerifyOptions::new())
}

fn dwell(r: &Report) -> Verdict {
    r.find(CheckKind::Dwell, "mode `wait`")
        .unwrap_or_else(|| panic!("no dwell check in\n{r}"))
        .verdict
}

#[test]
fn a_dwell_rate_met_exactly_is_proved() {
    let r0 = timer(1.0, 1.0);
    assert_eq!(dwell(&r0), Verdict::ResolvedByVariant, "{r0}");
    let r = timer(1.0, 1.0);
    let d = r.find(CheckKind::Dwell, "mode `wait`").unwrap();
    assert!(
        d.summary
            .contains("decreases by at least 1 per unit of time")
            && d.summary.contains("is at least -60"),
        "{d}"
    );
}

#[test]
fn a_dwell_rate_missed_by_5e_8_is_refuted_with_the_state() {
    // The flow is 5e-8 slower than declared: a slack of 1e-7 on the
    // float optimum called this proved.
    for (rate, declared) in [(1.0, 1.00000005), (0.99999995, 1.0)] {
        let r = timer(rate, declared);
        assert_eq!(dwell(&r), Verdict::Fail, "{rate} {declared}\n{r}");
        let d = r.find(CheckKind::Dwell, "mode `wait`").unwrap();
        assert_eq!(d.witnesses.len(), 1, "{d}");
    }
}

#[test]
fn six_digit_rounding_proposes_bounds_on_the_safe_side() {
    for v in [1.0, -1.0, 1e-7, -1e-7, 0.3, -0.3, 123456789.0, 0.0] {
        assert!(super::round_up(v) >= v, "{v}");
        assert!(super::round_down(v) <= v, "{v}");
    }
}
