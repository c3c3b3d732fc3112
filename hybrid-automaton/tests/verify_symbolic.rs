//! The symbolic guard checks against brute force and sampling, on random
//! small guard expressions over opaque atoms.

use hybrid_automaton::automaton::{Edge, Guard, HybridAutomaton, Step};
use hybrid_automaton::verify::{
    Concrete, Verdict, VerifyOptions, Witness, disjointness, exhaustiveness,
};
use hybrid_automaton_testkit::{all_valuations, atom_names, eval_under, guard_expr, valuation};
use proptest::prelude::*;
use std::collections::BTreeMap;

const N: usize = 4;

/// One mode `0` with an edge per guard to the terminal mode `1`; the state
/// is a bit mask whose bit `i` is atom `A{i}`.
fn model(
    guards: &[(Guard, Option<i32>)],
    stay: &Guard,
    relation: &Option<Guard>,
) -> HybridAutomaton<u8, u8> {
    let mut b = HybridAutomaton::builder("random")
        .mode(0, |_: &mut u8| Step::Advanced { dt: 1.0 })
        .terminal(1)
        .initial(0)
        .stay(0, stay.clone());
    for (i, name) in atom_names(N).iter().enumerate() {
        b = b.atom(name, None, "bit i", move |x: &u8| (x >> i) & 1 == 1);
    }
    for (i, (g, p)) in guards.iter().enumerate() {
        b = b.edge(
            Edge::new(&format!("e{i}"), 0, 1)
                .guard(g.clone())
                .priority(*p),
        );
    }
    if let Some(r) = relation {
        b = b.relation("r", r.clone());
    }
    b.build().unwrap()
}

fn priority() -> impl Strategy<Value = Option<i32>> {
    prop_oneof![Just(None), Just(Some(0)), Just(Some(1))]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn disjointness_agrees_with_brute_force_and_sampling(
        guards in proptest::collection::vec((guard_expr(atom_names(N), 3), priority()), 2..=3),
        relation in proptest::option::of(guard_expr(atom_names(N), 2)),
        samples in proptest::collection::vec(valuation(atom_names(N)), 32),
    ) {
        let h = model(&guards, &Guard::True, &relation);
        let opts = VerifyOptions::new().search(0u8..16, 400);
        let check = disjointness(&h, 0, &opts);
        let allowed = |v: &BTreeMap<String, bool>| relation.as_ref().is_none_or(|r| eval_under(r, v));
        let all = all_valuations(&atom_names(N));
        let mut overlapping = 0;
        let mut must_fail = false;
        for i in 0..guards.len() {
            for j in i + 1..guards.len() {
                let both = |v: &BTreeMap<String, bool>| {
                    allowed(v) && eval_under(&guards[i].0, v) && eval_under(&guards[j].0, v)
                };
                let brute = all.iter().any(both);
                // Sampling never contradicts the symbolic verdict.
                if samples.iter().any(both) {
                    prop_assert!(brute);
                }
                if brute {
                    overlapping += 1;
                    must_fail |= guards[i].1 == guards[j].1;
                }
            }
        }
        let expected = if overlapping == 0 {
            Verdict::Pass
        } else if must_fail {
            Verdict::Fail
        } else {
            Verdict::ResolvedByPriority
        };
        prop_assert_eq!(check.verdict, expected, "{}", check);
        prop_assert_eq!(check.witnesses.len(), overlapping);
        for w in &check.witnesses {
            let Witness::Overlap { edges, at, .. } = w else {
                prop_assert!(false, "not an overlap witness: {w}");
                unreachable!()
            };
            let i: usize = edges[0][1..].parse().unwrap();
            let j: usize = edges[1][1..].parse().unwrap();
            // The symbolic assignment makes both guards true.
            prop_assert!(eval_under(&guards[i].0, &at.assignment));
            prop_assert!(eval_under(&guards[j].0, &at.assignment));
            // The concrete search found a real state in both guards.
            let Concrete::Found { state } = &at.concrete else {
                prop_assert!(false, "not realised: {w}");
                unreachable!()
            };
            let x: u8 = state.parse().unwrap();
            prop_assert_eq!(h.eval_guard(&guards[i].0, &x), Some(true));
            prop_assert_eq!(h.eval_guard(&guards[j].0, &x), Some(true));
        }
    }

    #[test]
    fn exhaustiveness_agrees_with_brute_force(
        guards in proptest::collection::vec(guard_expr(atom_names(N), 3), 1..=3),
        stay in guard_expr(atom_names(N), 2),
        relation in proptest::option::of(guard_expr(atom_names(N), 2)),
    ) {
        let with_p: Vec<_> = guards.iter().map(|g| (g.clone(), None)).collect();
        let h = model(&with_p, &stay, &relation);
        let check = exhaustiveness(&h, 0, &VerifyOptions::new().search(0u8..16, 400));
        let gaps: Vec<_> = all_valuations(&atom_names(N))
            .into_iter()
            .filter(|v| relation.as_ref().is_none_or(|r| eval_under(r, v)))
            .filter(|v| !guards.iter().any(|g| eval_under(g, v)) && !eval_under(&stay, v))
            .collect();
        prop_assert_eq!(check.verdict == Verdict::Fail, !gaps.is_empty(), "{}", check);
        for w in &check.witnesses {
            let Witness::Gap { at, .. } = w else {
                prop_assert!(false, "not a gap witness: {w}");
                unreachable!()
            };
            // Each witness assignment is a real gap...
            prop_assert!(!guards.iter().any(|g| eval_under(g, &at.assignment)));
            prop_assert!(!eval_under(&stay, &at.assignment));
            // ...realised by a drawn state that lies in it.
            if let Concrete::Found { state } = &at.concrete {
                let x: u8 = state.parse().unwrap();
                prop_assert!(guards.iter().all(|g| h.eval_guard(g, &x) == Some(false)));
                prop_assert_eq!(h.eval_guard(&stay, &x), Some(false));
            }
        }
        // One witness per case found, up to the cap.
        prop_assert!(check.witnesses.len() <= 8);
        prop_assert_eq!(check.witnesses.is_empty(), gaps.is_empty());
    }
}

#[test]
fn relations_prune_assignments() {
    // A0 and A1 may overlap (no state is drawn to show it) unless the
    // relation !A0 | !A1 rules it out.
    let guards = [(Guard::atom("A0"), None), (Guard::atom("A1"), None)];
    let h = model(&guards, &Guard::True, &None);
    assert_eq!(
        disjointness(&h, 0, &VerifyOptions::new()).verdict,
        Verdict::Unverified
    );
    let h = model(
        &guards,
        &Guard::True,
        &Some(Guard::parse("!A0 | !A1").unwrap()),
    );
    let c = disjointness(&h, 0, &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Pass);
    // The pass rests on the relation: it is what excluded the overlap.
    assert_eq!(c.rests_on, vec!["r".to_string()], "{c}");
}
