//! The LP check of linear guards: its witness point lies in both guards,
//! and where it says "disjoint", sampling finds no common point.

use hybrid_automaton::automaton::{Cmp, Edge, Guard, HybridAutomaton, LinearConstraint, Step};
use hybrid_automaton::verify::{
    Concrete, Verdict, VerifyOptions, Witness, disjointness, exhaustiveness,
};
use hybrid_automaton_testkit::{atom_names, guard_expr, linear_constraint};
use proptest::prelude::*;

const DIM: usize = 2;
const ATOMS: usize = 4;

fn model(atoms: &[LinearConstraint], g1: &Guard, g2: &Guard) -> HybridAutomaton<u8, Vec<f64>> {
    let mut b = HybridAutomaton::builder("linear")
        .mode(0, |_: &mut Vec<f64>| Step::Advanced { dt: 1.0 })
        .terminal(1)
        .initial(0)
        .stay(0, Guard::False);
    for (name, c) in atom_names(ATOMS).iter().zip(atoms) {
        b = b.linear_atom(name, None, c.a.clone(), c.cmp, c.b);
    }
    b.edge(Edge::new("g1", 0, 1).guard(g1.clone()))
        .edge(Edge::new("g2", 0, 1).guard(g2.clone()))
        .build()
        .unwrap()
}

/// Each literal of `assignment` holds at `p` up to `tol` (strict ones as
/// non-strict), the check for a point on a boundary.
fn near(
    atoms: &[LinearConstraint],
    assignment: &std::collections::BTreeMap<String, bool>,
    p: &[f64],
    tol: f64,
) -> bool {
    atom_names(ATOMS).iter().zip(atoms).all(|(name, c)| {
        let Some(&v) = assignment.get(name) else {
            return true;
        };
        let l = c.lhs(p) - c.b;
        match (c.cmp, v) {
            (Cmp::Le | Cmp::Lt, true) | (Cmp::Ge | Cmp::Gt, false) => l <= tol,
            (Cmp::Ge | Cmp::Gt, true) | (Cmp::Le | Cmp::Lt, false) => l >= -tol,
            (Cmp::Eq, true) => l.abs() <= tol,
            (Cmp::Eq, false) => true,
        }
    })
}

fn grid() -> Vec<Vec<f64>> {
    let mut pts = Vec::new();
    for i in -40..=40 {
        for j in -40..=40 {
            pts.push(vec![i as f64 * 0.25 + 0.013, j as f64 * 0.25 - 0.007]);
        }
    }
    pts
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(120))]

    #[test]
    fn the_lp_witness_lies_in_both_guards(
        atoms in proptest::collection::vec(linear_constraint(DIM, true), ATOMS),
        g1 in guard_expr(atom_names(ATOMS), 2),
        g2 in guard_expr(atom_names(ATOMS), 2),
        extra in proptest::collection::vec(proptest::collection::vec(-12.0f64..12.0, DIM), 64),
    ) {
        let h = model(&atoms, &g1, &g2);
        let c = disjointness(&h, 0, &VerifyOptions::new());
        let both = |p: &Vec<f64>| {
            h.eval_guard(&g1, p) == Some(true) && h.eval_guard(&g2, p) == Some(true)
        };
        match c.verdict {
            Verdict::Fail | Verdict::Unverified => {
                let Witness::Overlap { at, .. } = &c.witnesses[0] else {
                    prop_assert!(false, "{c}");
                    unreachable!()
                };
                if at.assignment.is_empty() {
                    // Constant guards: every point is in both.
                    prop_assert!(both(&vec![0.0; DIM]));
                    return Ok(());
                }
                let p = at.point.clone().map(|p| p.values()).unwrap_or_default();
                prop_assert_eq!(p.len(), DIM, "{}", c);
                if c.verdict == Verdict::Fail {
                    // A failure shows a point in both guards, as evaluated.
                    prop_assert_eq!(&at.concrete, &Concrete::Point, "{}", c);
                    prop_assert!(at.exact && both(&p), "{c}");
                } else {
                    // Unverified: the LP saw an overlap within its tolerance
                    // only; the point is on it up to rounding, and says so.
                    prop_assert_eq!(&at.concrete, &Concrete::Inexact, "{}", c);
                    prop_assert!(!at.exact && at.violation.is_some(), "{c}");
                    prop_assert!(near(&atoms, &at.assignment, &p, 1e-6), "{c}");
                    prop_assert!(c.summary.contains("not exact"), "{}", c.summary);
                }
                // And the assignment it reports makes both guards true.
                let mut v = |a: &str| at.assignment.get(a).copied().unwrap_or(false);
                prop_assert!(g1.eval(&mut v) && g2.eval(&mut v));
            }
            Verdict::Pass => {
                // Disjoint: no sampled point lies in both.
                for p in grid().iter().chain(&extra) {
                    prop_assert!(!both(p), "{c}\nboth hold at {p:?}");
                }
            }
            other => prop_assert!(false, "unexpected {other:?}: {c}"),
        }
    }

    #[test]
    fn gaps_found_by_the_lp_are_real(
        atoms in proptest::collection::vec(linear_constraint(DIM, false), ATOMS),
        g1 in guard_expr(atom_names(ATOMS), 2),
        g2 in guard_expr(atom_names(ATOMS), 2),
    ) {
        // Stay is `false`: a gap is a point where neither guard holds.
        let h = model(&atoms, &g1, &g2);
        let c = exhaustiveness(&h, 0, &VerifyOptions::new());
        let neither = |p: &Vec<f64>| {
            h.eval_guard(&g1, p) == Some(false) && h.eval_guard(&g2, p) == Some(false)
        };
        if c.verdict == Verdict::Pass {
            for p in grid() {
                prop_assert!(!neither(&p), "{c}\nneither holds at {p:?}");
            }
        } else {
            prop_assert!(matches!(c.verdict, Verdict::Fail | Verdict::Unverified), "{c}");
            for w in &c.witnesses {
                let Witness::Gap { at, .. } = w else { unreachable!() };
                if at.assignment.is_empty() {
                    prop_assert!(neither(&vec![0.0; DIM]));
                    continue;
                }
                let p = at.point.clone().unwrap().values();
                match at.concrete {
                    Concrete::Point => prop_assert!(at.exact && neither(&p), "{c}"),
                    Concrete::Inexact => {
                        prop_assert!(!at.exact, "{c}");
                        prop_assert!(near(&atoms, &at.assignment, &p, 1e-6), "{c}")
                    }
                    _ => prop_assert!(false, "{c}"),
                }
            }
            // Fail exactly when some gap is shown by an exact point.
            let shown = c.witnesses.iter().any(|w| w.realisation().is_some_and(|a| a.exact));
            prop_assert_eq!(c.verdict == Verdict::Fail, shown, "{}", c);
        }
    }
}

#[test]
fn constant_guards_overlap_everywhere() {
    let atoms = vec![
        LinearConstraint {
            a: vec![1.0, 0.0],
            cmp: Cmp::Le,
            b: 0.0,
        };
        ATOMS
    ];
    let h = model(&atoms, &Guard::True, &Guard::parse("!false").unwrap());
    let c = disjointness(&h, 0, &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Fail);
    let Witness::Overlap { at, .. } = &c.witnesses[0] else {
        panic!("{c}")
    };
    assert_eq!(at.concrete, Concrete::Point);
    assert!(at.assignment.is_empty() && at.point.is_none());
    // And a mode with stay `false` and guards `false` has a gap everywhere.
    let h = model(&atoms, &Guard::False, &Guard::False);
    let c = exhaustiveness(&h, 0, &VerifyOptions::new());
    assert_eq!(c.verdict, Verdict::Fail);
    assert_eq!(c.witnesses.len(), 1);
}
