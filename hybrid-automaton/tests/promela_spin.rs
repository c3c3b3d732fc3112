//! The Promela export, checked by spin: on the counters of Fig. 3 (proved,
//! then without the re-estimation counter, then without the dwell budget),
//! and on random small automata, where the verifier's livelock verdict and
//! spin's must agree.
//!
//! spin and gcc must be installed, so `cargo test` leaves these tests
//! ignored (the two README commands need nothing but the Rust toolchain);
//! `.ci/run` installs spin and runs them (step spin), and
//! `cargo test -p hybrid-automaton --test promela_spin -- --include-ignored`
//! runs them by hand; without spin they fail and say what to install.

use hybrid_automaton::automaton::{Edge, Guard, HybridAutomaton, Step, Var};
use hybrid_automaton::verify::{CheckKind, Report, Verdict, VerifyOptions, verify};
use hybrid_automaton_testkit::models::{S, fig3};
use hybrid_automaton_testkit::spin;
use proptest::prelude::*;

fn livelock_verdicts(r: &Report) -> Vec<Verdict> {
    r.checks
        .iter()
        .filter(|c| matches!(c.kind, CheckKind::Livelock | CheckKind::Dwell))
        .map(|c| c.verdict)
        .collect()
}

#[test]
#[ignore = "needs spin and gcc (Debian: spin); .ci/run runs it, step spin"]
fn spin_agrees_that_the_counters_of_fig3_terminate() {
    let h = fig3(true, true).build().unwrap();
    let pml = h.to_promela().unwrap();
    assert!(
        pml.contains("#define A_TARGETS_LEFT ((-1 + v_targets_left) >= 0)"),
        "{pml}"
    );
    assert!(
        pml.contains("assert(v_targets_left >= 0 && v_targets_left <= 3);"),
        "{pml}"
    );
    let out = spin::check(&pml);
    assert_eq!(out.safety_errors, 0, "{}", out.log);
    assert_eq!(out.cycle_errors, 0, "{}", out.log);
    assert!(out.complete && out.states > 10, "{}", out.log);
    let r = verify(&h, &VerifyOptions::new());
    assert_eq!(r.termination.verdict, Verdict::Pass, "{r}");
}

#[test]
#[ignore = "needs spin and gcc (Debian: spin); .ci/run runs it, step spin"]
fn spin_and_the_verifier_find_the_cycle_q1_q2_q1_without_the_reestimation_counter() {
    let h = fig3(false, true).build().unwrap();
    let out = spin::check(&h.to_promela().unwrap());
    assert_eq!(out.cycle_errors, 1, "{}", out.log);
    let mut modes = out.cycle_modes.clone();
    modes.sort();
    modes.dedup();
    assert_eq!(modes, ["q1", "q2"], "{}", out.log);
    let r = verify(&h, &VerifyOptions::new());
    let l = r.find(CheckKind::Livelock, "{q1, q2, q3, q4}").unwrap();
    assert_eq!(l.verdict, Verdict::Fail, "{l}");
    assert!(l.summary.contains("q1 -> q2 -> q1"), "{l}");
}

#[test]
#[ignore = "needs spin and gcc (Debian: spin); .ci/run runs it, step spin"]
fn spin_and_the_verifier_find_the_stay_loop_of_q2_without_its_step_budget() {
    let h = fig3(true, false).build().unwrap();
    let out = spin::cycles(&h.to_promela().unwrap());
    assert_eq!(out.cycle_errors, 1, "{}", out.log);
    assert!(out.cycle_modes.iter().all(|m| m == "q2"), "{}", out.log);
    let r = verify(&h, &VerifyOptions::new());
    let d = r.find(CheckKind::Dwell, "mode `q2`").unwrap();
    assert_eq!(d.verdict, Verdict::Fail, "{d}");
}

/// A random small automaton: `modes` non-terminal modes and one terminal
/// one, integer counters with bounds, two free atoms and atoms over the
/// counters, edges with priorities and updates that respect the bounds.
#[derive(Debug, Clone)]
struct Skel {
    modes: usize,
    his: Vec<i64>,
    inits: Vec<i64>,
    /// (source, target (== modes: the terminal one), guard, priority, update)
    edges: Vec<(usize, usize, u8, Option<i32>, u8)>,
    stays: Vec<u8>,
    dwell: Vec<Option<u64>>,
}

fn skel() -> impl Strategy<Value = Skel> {
    (2usize..=4, 1usize..=2).prop_flat_map(|(modes, vars)| {
        let his = proptest::collection::vec(1i64..=3, vars);
        (Just(modes), his).prop_flat_map(move |(modes, his)| {
            let inits = his.iter().map(|&h| 0..=h).collect::<Vec<_>>();
            let edge = (
                0..modes,
                0..=modes,
                0u8..8,
                prop_oneof![Just(None), (0i32..2).prop_map(Some)],
                0u8..(1 + 3 * his.len() as u8),
            );
            (
                Just(modes),
                Just(his.clone()),
                inits,
                proptest::collection::vec(edge, 2..=6),
                proptest::collection::vec(0u8..3, modes),
                proptest::collection::vec(
                    prop_oneof![3 => Just(None), 1 => (0u64..3).prop_map(Some)],
                    modes,
                ),
            )
                .prop_map(|(modes, his, inits, edges, stays, dwell)| Skel {
                    modes,
                    his,
                    inits,
                    edges,
                    stays,
                    dwell,
                })
        })
    })
}

fn guard_text(k: u8) -> &'static str {
    [
        "true",
        "P0",
        "!P0",
        "P1",
        "P0 & P1",
        "V0_POS",
        "!V0_POS",
        "P1 | V0_POS",
    ][k as usize]
}

fn build(s: &Skel) -> HybridAutomaton<usize, S> {
    let term = s.modes;
    let mut b = HybridAutomaton::<usize, S>::builder("random skeleton").initial(0);
    for q in 0..s.modes {
        b = b.mode(q, |_: &mut S| Step::Advanced { dt: 1.0 });
        b = b.stay(
            q,
            Guard::parse(["true", "false", "P1"][s.stays[q] as usize]).unwrap(),
        );
        if let Some(d) = s.dwell[q] {
            b = b.dwell_budget(q, d);
        }
    }
    b = b.terminal(term);
    b = b
        .atom("P0", None, "p0", |x: &S| x.bits & 1 != 0)
        .atom("P1", None, "p1", |x: &S| x.bits & 2 != 0);
    for (i, (&hi, &init)) in s.his.iter().zip(&s.inits).enumerate() {
        let reader: fn(&S) -> f64 = if i == 0 {
            |x: &S| x.tl as f64
        } else {
            |x: &S| x.bl as f64
        };
        b = b
            .var(Var::int(&format!("v{i}"), 0, hi).initial(init), reader)
            .var_atom(&format!("V{i}_POS"), &format!("v{i} >= 1"))
            .var_atom(&format!("V{i}_LOW"), &format!("v{i} <= {}", hi - 1));
    }
    for (k, &(src, tgt, gk, prio, upd)) in s.edges.iter().enumerate() {
        let label = format!("e{k}");
        let mut guard = format!("({})", guard_text(gk));
        // Update 0: none; 3i+1: v_i - 1; 3i+2: v_i + 1; 3i+3: v_i := hi.
        let update = if upd == 0 {
            None
        } else {
            let i = ((upd - 1) / 3) as usize;
            let hi = s.his[i];
            Some(match (upd - 1) % 3 {
                0 => {
                    guard += &format!(" & V{i}_POS");
                    format!("v{i} := v{i} - 1")
                }
                1 => {
                    guard += &format!(" & V{i}_LOW");
                    format!("v{i} := v{i} + 1")
                }
                _ => format!("v{i} := {hi}"),
            })
        };
        b = b.edge(
            Edge::new(&label, src, tgt.min(term))
                .guard(Guard::parse(&guard).unwrap())
                .priority(prio),
        );
        if let Some(u) = update {
            b = b.update(&label, &u);
        }
    }
    b.build().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    #[ignore = "needs spin and gcc (Debian: spin); .ci/run runs it, step spin"]
    fn the_verifiers_livelock_verdict_agrees_with_spin(s in skel()) {
        let h = build(&s);
        let r = verify(&h, &VerifyOptions::new());
        let verdicts = livelock_verdicts(&r);
        prop_assert!(!verdicts.contains(&Verdict::Unverified), "{r}");
        let verifier_livelock = verdicts.contains(&Verdict::Fail);
        let pml = h.to_promela().unwrap();
        let out = spin::cycles(&pml);
        prop_assert!(out.complete, "{}", out.log);
        prop_assert_eq!(
            verifier_livelock,
            out.cycle_errors > 0,
            "verifier:\n{}\npromela:\n{}\nspin:\n{}",
            r,
            pml,
            out.log
        );
    }
}
