//! Where the system can be: guard checks decided within the source mode's
//! invariant, jump consistency, dead edges and vacuous atoms, on small
//! models written for each verdict. Every witness point is checked by
//! evaluating the model's own guards, invariants and resets on it.

use hybrid_automaton::automaton::{
    AffineMap, BuildError, Builder, Cmp, Edge, Guard, HybridAutomaton, Reset, Step,
};
use hybrid_automaton::verify::{
    self, CheckKind, Concrete, Sampler, SearchRng, Verdict, VerifyOptions, Witness, dead_edges,
    disjointness, exhaustiveness, jump_consistency,
};
use proptest::prelude::*;

type State = [f64; 2];

fn g(s: &str) -> Guard {
    Guard::parse(s).unwrap()
}

fn idle(_: &mut State) -> Step {
    Step::Advanced { dt: 1.0 }
}

/// A rendezvous-like model over `x` (range) and `t` (time): `approach`
/// may attempt docking once `x >= -100` and aborts once `t >= 125`. The
/// two guards overlap where both hold, which is only after `t = 120`: with
/// the invariant `t <= 120` they are disjoint where the system can be.
fn approach(with_invariant: bool) -> HybridAutomaton<&'static str, State> {
    let mut b: Builder<&str, State> = HybridAutomaton::builder("approach")
        .variables(&["x", "t"])
        .mode("approach", idle)
        .terminal("docked")
        .terminal("passive")
        .initial("approach")
        .linear_atom("NEAR", None, vec![1.0, 0.0], Cmp::Ge, -100.0)
        .linear_atom("LATE", None, vec![0.0, 1.0], Cmp::Ge, 125.0)
        .linear_atom("IN_TIME", None, vec![0.0, 1.0], Cmp::Le, 120.0)
        .edge(Edge::new("attempt", "approach", "docked").guard(g("NEAR")))
        .edge(Edge::new("abort", "approach", "passive").guard(g("LATE")));
    if with_invariant {
        b = b.invariant("approach", g("IN_TIME"));
    }
    b.build().unwrap()
}

#[test]
fn guards_that_overlap_only_outside_the_invariant_are_disjoint_there() {
    let h = approach(true);
    let c = disjointness(&h, "approach", &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Pass, "{c}");
    assert!(c.summary.contains("within the invariant `IN_TIME`"), "{c}");
    // Without the invariant the same guards overlap, and the witness is a
    // state after t = 120, named by variable.
    let h = approach(false);
    let c = disjointness(&h, "approach", &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    let at = c.witnesses[0].realisation().unwrap();
    assert!(at.exact);
    let p = at.point.as_ref().unwrap();
    assert!(
        p.get("t").unwrap() >= 125.0 && p.get("x").unwrap() >= -100.0,
        "{p}"
    );
    let x = [p.get("x").unwrap(), p.get("t").unwrap()];
    assert_eq!(h.eval_guard(&g("NEAR & LATE"), &x), Some(true));
    assert!(c.to_string().contains(&format!("at {p}")), "{c}");
}

#[test]
fn a_gap_outside_the_invariant_is_no_gap() {
    // Stay false: within t <= 120 and x < -100 neither guard holds, a gap;
    // with the invariant x >= -100 too, the attempt guard always holds.
    let h: HybridAutomaton<&str, State> = HybridAutomaton::builder("gap")
        .variables(&["x", "t"])
        .mode("approach", idle)
        .terminal("docked")
        .initial("approach")
        .stay("approach", Guard::False)
        .linear_atom("NEAR", None, vec![1.0, 0.0], Cmp::Ge, -100.0)
        .edge(Edge::new("attempt", "approach", "docked").guard(g("NEAR")))
        .invariant("approach", g("NEAR"))
        .build()
        .unwrap();
    let c = exhaustiveness(&h, "approach", &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Pass, "{c}");
}

/// Two closed half-planes `0.1 x + 0.2 y <= 0.3` and `>= 0.3` meet on a
/// line; within the box invariant `0 <= x, y <= 3` that is a segment, a
/// face of lower dimension, where both guards hold.
fn face() -> HybridAutomaton<&'static str, State> {
    HybridAutomaton::builder("face")
        .variables(&["x", "y"])
        .mode("m", idle)
        .terminal("a")
        .terminal("b")
        .initial("m")
        .linear_atom("BELOW", None, vec![0.1, 0.2], Cmp::Le, 0.3)
        .linear_atom("ABOVE", None, vec![0.1, 0.2], Cmp::Ge, 0.3)
        .linear_atom("X_LO", None, vec![1.0, 0.0], Cmp::Ge, 0.0)
        .linear_atom("X_HI", None, vec![1.0, 0.0], Cmp::Le, 3.0)
        .linear_atom("Y_LO", None, vec![0.0, 1.0], Cmp::Ge, 0.0)
        .linear_atom("Y_HI", None, vec![0.0, 1.0], Cmp::Le, 3.0)
        .invariant("m", g("X_LO & X_HI & Y_LO & Y_HI"))
        .edge(Edge::new("down", "m", "a").guard(g("BELOW")))
        .edge(Edge::new("up", "m", "b").guard(g("ABOVE")))
        .build()
        .unwrap()
}

#[test]
fn an_overlap_on_a_face_has_a_witness_in_both_guards_and_the_invariant() {
    let h = face();
    let c = disjointness(&h, "m", &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    let Witness::Overlap { edges, at, .. } = &c.witnesses[0] else {
        panic!("{c}")
    };
    assert_eq!(edges, &["down", "up"]);
    assert!(at.exact, "{c}");
    assert_eq!(at.concrete, Concrete::Point);
    let p = at.point.as_ref().unwrap();
    let x = [p.get("x").unwrap(), p.get("y").unwrap()];
    // By direct evaluation: both guards and the invariant hold.
    assert_eq!(h.eval_guard(&g("BELOW"), &x), Some(true), "{p}");
    assert_eq!(h.eval_guard(&g("ABOVE"), &x), Some(true), "{p}");
    assert_eq!(
        h.eval_guard(h.invariant("m").unwrap(), &x),
        Some(true),
        "{p}"
    );
    // The constraints print by name.
    assert_eq!(h.atom("BELOW").unwrap().meaning, "0.1 x + 0.2 y <= 0.3");
    // JSON: kind, subject, verdict, and the witness's edges, point by name
    // and exact at the top level.
    let report = verify::verify(&h, &VerifyOptions::new());
    let j = report.to_json();
    let check = j["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "disjointness")
        .unwrap();
    assert_eq!(check["subject"], "mode `m`");
    assert_eq!(check["verdict"], "fail");
    let w = &check["witnesses"][0];
    assert_eq!(w["edges"], serde_json::json!(["down", "up"]));
    assert_eq!(w["exact"], true);
    assert_eq!(w["point"]["x"].as_f64(), Some(x[0]));
    assert_eq!(w["point"]["y"].as_f64(), Some(x[1]));
}

/// A ball falling in `falling` (invariant `y >= 0`) bounces back into it.
fn ball(reset: Reset<State>) -> HybridAutomaton<&'static str, State> {
    HybridAutomaton::builder("ball")
        .variables(&["y", "v"])
        .mode("falling", idle)
        .initial("falling")
        .runs_forever()
        .linear_atom("ABOVE", None, vec![1.0, 0.0], Cmp::Ge, 0.0)
        .linear_atom("DOWN", None, vec![1.0, 0.0], Cmp::Le, 0.0)
        .linear_atom("SINKING", None, vec![0.0, 1.0], Cmp::Le, 0.0)
        .invariant("falling", g("ABOVE"))
        .edge(
            Edge::new("bounce", "falling", "falling")
                .guard(g("DOWN & SINKING"))
                .reset(reset),
        )
        .build()
        .unwrap()
}

fn bounce() -> AffineMap {
    AffineMap::new(vec![vec![1.0, 0.0], vec![0.0, -0.8]], vec![0.0, 0.0])
}

fn sink() -> AffineMap {
    // y := y - 1: lands below the floor.
    AffineMap::new(vec![vec![1.0, 0.0], vec![0.0, -0.8]], vec![-1.0, 0.0])
}

#[test]
fn an_affine_jump_into_the_invariant_is_proved_by_lp() {
    let h = ball(Reset::affine(bounce()));
    assert_eq!(h.edge("bounce").unwrap().reset, "v := -0.8 v");
    let c = &jump_consistency(&h, &VerifyOptions::new())[0];
    assert_eq!(c.kind, CheckKind::JumpConsistency);
    assert_eq!(c.verdict, Verdict::Pass, "{c}");
}

#[test]
fn an_inconsistent_jump_fails_with_the_state_before_and_after() {
    let h = ball(Reset::affine(sink()));
    let c = &jump_consistency(&h, &VerifyOptions::new())[0];
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    let Witness::Landing {
        edges, at, after, ..
    } = &c.witnesses[0]
    else {
        panic!("{c}")
    };
    assert_eq!(edges, &["bounce"]);
    assert!(at.exact, "{c}");
    let before = at.point.as_ref().unwrap().values();
    let x = [before[0], before[1]];
    // Before: in the guard and the source invariant.
    assert_eq!(h.eval_guard(&g("DOWN & SINKING & ABOVE"), &x), Some(true));
    // After: the model's own reset of that state, outside the invariant.
    let mut y = x;
    Reset::affine(sink()).apply(&mut y);
    assert_eq!(after.as_ref().unwrap().values(), y.to_vec());
    assert_eq!(h.eval_guard(&g("ABOVE"), &y), Some(false));
    assert!(c.to_string().contains("lands at y = -1"), "{c}");
}

fn states() -> impl Sampler<State> {
    |rng: &mut SearchRng| Some([rng.uniform(-2.0, 2.0), rng.uniform(-5.0, 5.0)])
}

#[test]
fn an_opaque_reset_is_searched_and_never_passes() {
    // The same inconsistent map as a Rust closure: found by the search.
    let opaque = || {
        Reset::new("sink", |x: &mut State| {
            x[0] -= 1.0;
            x[1] *= -0.8;
        })
    };
    let h = ball(opaque());
    let opts = VerifyOptions::new().search(states(), 400);
    let c = &jump_consistency(&h, &opts)[0];
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    let Witness::Landing { at, after, .. } = &c.witnesses[0] else {
        panic!("{c}")
    };
    let before = at.point.as_ref().unwrap().values();
    let after = after.as_ref().unwrap().values();
    assert_eq!(
        h.eval_guard(&g("DOWN & SINKING & ABOVE"), &[before[0], before[1]]),
        Some(true)
    );
    assert_eq!(
        h.eval_guard(&g("ABOVE"), &[after[0], after[1]]),
        Some(false)
    );
    // A consistent opaque reset: nothing found, so unverified, not pass.
    let h = ball(Reset::new("bounce", |x: &mut State| x[1] *= -0.8));
    let c = &jump_consistency(&h, &opts)[0];
    assert_eq!(c.verdict, Verdict::Unverified, "{c}");
    let c = &jump_consistency(&h, &VerifyOptions::new())[0];
    assert_eq!(c.verdict, Verdict::Unverified, "{c}");
}

#[test]
fn a_model_meant_to_run_forever_has_intended_cycles() {
    let h = ball(Reset::affine(bounce()));
    let report = verify::verify(&h, &VerifyOptions::new());
    let t = report
        .find(CheckKind::TerminalReachability, "the graph")
        .unwrap();
    assert_eq!(t.verdict, Verdict::Pass, "{t}");
    assert!(t.summary.contains("runs forever"), "{t}");
    let l = report.of_kind(CheckKind::Livelock).next().unwrap();
    assert_eq!(l.verdict, Verdict::Pass, "{l}");
    assert!(l.summary.contains("cycles intended"), "{l}");
    // The guard and jump checks all hold (the dwell and deadlock checks ask
    // where the flow goes, and this flow is a Rust function they cannot read).
    assert!(
        report
            .checks
            .iter()
            .filter(|c| !matches!(
                c.kind,
                CheckKind::Dwell | CheckKind::Deadlock | CheckKind::Zeno
            ))
            .all(|c| c.verdict.is_proved()),
        "{report}"
    );
    // "Runs forever" says cycles are meant, not that time may stop: at
    // y = 0, v = 0 the bounce's guard holds again right after `v := -0.8 v`,
    // the classic Zeno state of a bouncing ball.
    let z = report.of_kind(CheckKind::Zeno).next().unwrap();
    assert_eq!(z.verdict, Verdict::Fail, "{z}");
    assert!(z.summary.contains("no time passing"), "{z}");
}

#[test]
fn a_dead_edge_and_a_vacuous_atom_are_reported() {
    let h: HybridAutomaton<&str, State> = HybridAutomaton::builder("dead")
        .variables(&["x", "t"])
        .mode("m", idle)
        .terminal("a")
        .terminal("b")
        .initial("m")
        .linear_atom("SMALL", None, vec![1.0, 0.0], Cmp::Le, 5.0)
        .linear_atom("HUGE", None, vec![1.0, 0.0], Cmp::Ge, 10.0)
        .linear_atom("EARLY", None, vec![0.0, 1.0], Cmp::Le, 120.0)
        .linear_atom("BEFORE_END", None, vec![0.0, 1.0], Cmp::Le, 200.0)
        .linear_atom("POSITIVE", None, vec![1.0, 0.0], Cmp::Gt, 0.0)
        .invariant("m", g("SMALL & EARLY"))
        .edge(Edge::new("never", "m", "a").guard(g("HUGE")))
        .edge(Edge::new("go", "m", "b").guard(g("POSITIVE & BEFORE_END")))
        .build()
        .unwrap();
    let checks = dead_edges(&h, &VerifyOptions::new());
    let never = &checks[0];
    assert_eq!(never.kind, CheckKind::DeadEdge);
    assert_eq!(never.subject, "edge `never`");
    assert_eq!(never.verdict, Verdict::Fail, "{never}");
    assert!(matches!(never.witnesses[0], Witness::Dead { .. }));
    let go = &checks[1];
    assert_eq!(go.verdict, Verdict::Pass, "{go}");
    let Witness::Live { at, .. } = &go.witnesses[0] else {
        panic!("{go}")
    };
    let p = at.point.as_ref().unwrap().values();
    assert_eq!(
        h.eval_guard(&g("POSITIVE & BEFORE_END & SMALL & EARLY"), &[p[0], p[1]]),
        Some(true)
    );
    // `t <= 200` always holds within `t <= 120`.
    assert!(
        go.witnesses.iter().any(|w| matches!(
            w,
            Witness::Vacuous { atom, value: true, .. } if atom == "BEFORE_END"
        )),
        "{go}"
    );
    assert!(
        !go.witnesses.iter().any(|w| matches!(
            w,
            Witness::Vacuous { atom, .. } if atom == "POSITIVE"
        )),
        "{go}"
    );
    let j = serde_json::to_value(never).unwrap();
    assert_eq!(j["kind"], "dead_edge");
}

#[test]
fn a_linear_atom_of_the_wrong_length_is_a_build_error() {
    let err = HybridAutomaton::<&str, Vec<f64>>::builder("len")
        .variables(&["x", "y", "t"])
        .terminal("a")
        .initial("a")
        .linear_atom("A", None, vec![1.0, 2.0], Cmp::Le, 0.0)
        .build()
        .unwrap_err();
    assert!(
        matches!(
            err,
            BuildError::AtomLength {
                found: 2,
                expected: 3,
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        "linear atom `A` has 2 coefficients but the state has 3 reals (x, y, t)"
    );
    // The array type fixes the length without declared names.
    let err = HybridAutomaton::<&str, [f64; 2]>::builder("len")
        .terminal("a")
        .initial("a")
        .linear_atom("A", None, vec![1.0], Cmp::Le, 0.0)
        .build()
        .unwrap_err();
    assert!(matches!(err, BuildError::AtomLength { .. }), "{err}");
    // Declared names must fit the type, be identifiers and distinct.
    let err = HybridAutomaton::<&str, [f64; 2]>::builder("len")
        .variables(&["x"])
        .terminal("a")
        .initial("a")
        .build()
        .unwrap_err();
    assert!(matches!(err, BuildError::VariableCount { .. }), "{err}");
    let err = HybridAutomaton::<&str, Vec<f64>>::builder("len")
        .variables(&["x", "x"])
        .terminal("a")
        .initial("a")
        .build()
        .unwrap_err();
    assert!(matches!(err, BuildError::BadVariable { .. }), "{err}");
    // An affine reset must fit too.
    let err = HybridAutomaton::<&str, Vec<f64>>::builder("len")
        .variables(&["x", "y"])
        .mode("m", |_: &mut Vec<f64>| Step::Advanced { dt: 1.0 })
        .initial("m")
        .edge(Edge::new("e", "m", "m").reset(Reset::affine(AffineMap::identity(3))))
        .build()
        .unwrap_err();
    assert!(matches!(err, BuildError::BadReset { .. }), "{err}");
}

// ---------------------------------------------------------------- random models

/// A random small linear model: two reals, `ATOMS` linear atoms, a source
/// mode with an invariant, a stay condition and three edges to a target
/// mode with an invariant, each with an affine reset.
#[derive(Debug, Clone)]
struct Random {
    atoms: Vec<(Vec<f64>, Cmp, f64)>,
    invariant: Guard,
    target_invariant: Guard,
    stay: Guard,
    guards: Vec<Guard>,
    resets: Vec<(Vec<Vec<f64>>, Vec<f64>)>,
}

const ATOMS: usize = 5;

fn names() -> Vec<String> {
    (0..ATOMS).map(|i| format!("A{i}")).collect()
}

fn cmp() -> impl Strategy<Value = Cmp> {
    prop_oneof![Just(Cmp::Le), Just(Cmp::Lt), Just(Cmp::Ge), Just(Cmp::Gt)]
}

/// Small integer and decimal coefficients, so that faces and vertices
/// (where rounding matters) come up often.
fn coefficient() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-3i32..=3).prop_map(f64::from),
        (-30i32..=30).prop_map(|k| f64::from(k) / 10.0),
    ]
}

fn atom() -> impl Strategy<Value = (Vec<f64>, Cmp, f64)> {
    (
        proptest::collection::vec(coefficient(), 2)
            .prop_filter("a non-zero coefficient", |a| a.iter().any(|&v| v != 0.0)),
        cmp(),
        coefficient(),
    )
}

fn guard() -> BoxedStrategy<Guard> {
    hybrid_automaton_testkit::guard_expr(names(), 2)
}

fn reset() -> impl Strategy<Value = (Vec<Vec<f64>>, Vec<f64>)> {
    (
        proptest::collection::vec(proptest::collection::vec(coefficient(), 2), 2),
        proptest::collection::vec(coefficient(), 2),
    )
}

fn random() -> impl Strategy<Value = Random> {
    (
        proptest::collection::vec(atom(), ATOMS),
        guard(),
        guard(),
        guard(),
        proptest::collection::vec(guard(), 3),
        proptest::collection::vec(reset(), 3),
    )
        .prop_map(
            |(atoms, invariant, target_invariant, stay, guards, resets)| Random {
                atoms,
                invariant,
                target_invariant,
                stay,
                guards,
                resets,
            },
        )
}

fn build(r: &Random) -> HybridAutomaton<u8, State> {
    let mut b = HybridAutomaton::builder("random")
        .variables(&["x", "y"])
        .mode(0, idle)
        .mode(1, idle)
        .initial(0)
        .runs_forever()
        .invariant(0, r.invariant.clone())
        .invariant(1, r.target_invariant.clone())
        .stay(0, r.stay.clone());
    for (name, (a, c, k)) in names().iter().zip(&r.atoms) {
        b = b.linear_atom(name, None, a.clone(), *c, *k);
    }
    for (i, (gd, (m, o))) in r.guards.iter().zip(&r.resets).enumerate() {
        let map = AffineMap::new(m.clone(), o.clone());
        b = b.edge(
            Edge::new(&format!("e{i}"), 0, 1)
                .guard(gd.clone())
                .reset(Reset::affine(map)),
        );
    }
    b.build().unwrap()
}

fn holds(h: &HybridAutomaton<u8, State>, gd: &Guard, p: &[f64]) -> bool {
    h.eval_guard(gd, &[p[0], p[1]]) == Some(true)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn every_printed_witness_is_re_evaluated(r in random()) {
        let h = build(&r);
        let report = verify::verify(&h, &VerifyOptions::new());
        let guard_of = |label: &str| r.guards[label[1..].parse::<usize>().unwrap()].clone();
        for c in &report.checks {
            let mut exact_shown = false;
            for w in &c.witnesses {
                let Some(at) = w.realisation() else { continue };
                if !at.exact {
                    // Said so: not a point, or a point with its violation,
                    // and the summary mentions it.
                    prop_assert!(
                        at.concrete != Concrete::Point,
                        "{c}"
                    );
                    prop_assert!(c.summary.contains("not exact") || c.summary.contains("not realised"), "{c}");
                    continue;
                }
                exact_shown = true;
                let Some(p) = at.point.as_ref().map(|p| p.values()) else {
                    // A constant formula: realised by any state.
                    prop_assert!(at.assignment.is_empty(), "{c}");
                    continue;
                };
                let inv = &r.invariant;
                match w {
                    Witness::Overlap { edges, .. } => {
                        prop_assert!(holds(&h, inv, &p), "{c}");
                        prop_assert!(holds(&h, &guard_of(&edges[0]), &p), "{c}");
                        prop_assert!(holds(&h, &guard_of(&edges[1]), &p), "{c}");
                    }
                    Witness::Gap { .. } => {
                        prop_assert!(holds(&h, inv, &p), "{c}");
                        prop_assert!(!holds(&h, &r.stay, &p), "{c}");
                        for gd in &r.guards {
                            prop_assert!(!holds(&h, gd, &p), "{c}");
                        }
                    }
                    Witness::Live { edges, .. } => {
                        prop_assert!(holds(&h, inv, &p), "{c}");
                        prop_assert!(holds(&h, &guard_of(&edges[0]), &p), "{c}");
                    }
                    Witness::Landing { edges, after, .. } => {
                        prop_assert!(holds(&h, inv, &p), "{c}");
                        prop_assert!(holds(&h, &guard_of(&edges[0]), &p), "{c}");
                        let i: usize = edges[0][1..].parse().unwrap();
                        let map = AffineMap::new(r.resets[i].0.clone(), r.resets[i].1.clone());
                        let mut y = [p[0], p[1]];
                        Reset::affine(map).apply(&mut y);
                        prop_assert_eq!(after.as_ref().unwrap().values(), y.to_vec());
                        prop_assert!(!holds(&h, &r.target_invariant, &y), "{c}");
                    }
                    other => prop_assert!(false, "unexpected witness {other} in {c}"),
                }
            }
            // A failure of a guard, jump or dead-edge check rests on an
            // exact witness (a dead edge is shown by the search itself).
            let state_check = matches!(
                c.kind,
                CheckKind::Disjointness | CheckKind::Exhaustiveness | CheckKind::JumpConsistency
            );
            if state_check && c.verdict == Verdict::Fail {
                prop_assert!(exact_shown, "{c}");
            }
            if c.kind == CheckKind::DeadEdge && c.verdict == Verdict::Pass {
                prop_assert!(exact_shown, "{c}");
            }
        }
    }
}
