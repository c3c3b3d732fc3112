//! The builder rejects each kind of invalid model with its own error, on
//! random otherwise-valid models; a model that builds is valid.

use hybrid_automaton::automaton::{
    BuildError, Builder, Cmp, Edge, Guard, HybridAutomaton, Ode, Step,
};
use hybrid_automaton_testkit::{atom_names, guard_expr};
use proptest::prelude::*;

type B = Builder<u8, Vec<f64>>;

#[derive(Debug, Clone)]
struct Desc {
    modes: u8,
    terminal: Vec<bool>,
    initial: Vec<u8>,
    edges: Vec<(u8, u8, Guard)>,
    atoms: usize,
}

fn desc() -> impl Strategy<Value = Desc> {
    (2u8..6, 1usize..4).prop_flat_map(|(modes, atoms)| {
        (
            proptest::collection::vec(any::<bool>(), modes as usize),
            proptest::collection::vec(0..modes, 1..3),
            proptest::collection::vec((0..modes, 0..modes, guard_expr(atom_names(atoms), 2)), 1..6),
        )
            .prop_map(move |(mut terminal, initial, edges)| {
                terminal[0] = false; // mode 0 always flows
                let edges = edges
                    .into_iter()
                    .map(|(s, t, g)| (if terminal[s as usize] { 0 } else { s }, t, g))
                    .collect();
                Desc {
                    modes,
                    terminal,
                    initial,
                    edges,
                    atoms,
                }
            })
    })
}

#[allow(clippy::ptr_arg)] // the flow of a `Vec<f64>` state
fn flow(x: &mut Vec<f64>) -> Step {
    x[0] += 1.0;
    Step::Advanced { dt: 1.0 }
}

/// The valid model of `d`, built up to (not including) the edges.
fn base(d: &Desc) -> B {
    let mut b = HybridAutomaton::builder("random");
    for q in 0..d.modes {
        b = if d.terminal[q as usize] {
            b.terminal(q)
        } else {
            b.mode(q, flow)
        };
    }
    for &q in &d.initial {
        b = b.initial(q);
    }
    for a in atom_names(d.atoms) {
        b = b.atom(&a, Some("eq. 0"), "test atom", |x: &Vec<f64>| x[0] > 0.0);
    }
    b
}

fn with_edges(d: &Desc, mut b: B) -> B {
    for (i, (s, t, g)) in d.edges.iter().enumerate() {
        b = b.edge(Edge::new(&format!("e{i}"), *s, *t).guard(g.clone()));
    }
    b
}

fn valid(d: &Desc) -> B {
    with_edges(d, base(d))
}

fn terminal_of(d: &Desc) -> Option<u8> {
    (0..d.modes).find(|&q| d.terminal[q as usize])
}

#[derive(Debug, Clone, Copy)]
enum Defect {
    DuplicateMode,
    UnknownTarget,
    UnknownSource,
    UnknownInitial,
    NoInitial,
    DuplicateLabel,
    EmptyLabel,
    EdgeOutOfTerminal,
    UnknownAtomInGuard,
    UnknownAtomInStay,
    UnknownAtomInRelation,
    DuplicateAtom,
    BadAtomName,
    UnknownEdgeInVariant,
    UnknownEdgeInBudget,
    EmptyBudget,
    DuplicateVariant,
    DuplicateStay,
    StayOnTerminal,
    BadOde,
    NonFiniteLinear,
    ZeroLinear,
    LinearDimension,
    TooDeep,
}

const DEFECTS: [Defect; 24] = [
    Defect::DuplicateMode,
    Defect::UnknownTarget,
    Defect::UnknownSource,
    Defect::UnknownInitial,
    Defect::NoInitial,
    Defect::DuplicateLabel,
    Defect::EmptyLabel,
    Defect::EdgeOutOfTerminal,
    Defect::UnknownAtomInGuard,
    Defect::UnknownAtomInStay,
    Defect::UnknownAtomInRelation,
    Defect::DuplicateAtom,
    Defect::BadAtomName,
    Defect::UnknownEdgeInVariant,
    Defect::UnknownEdgeInBudget,
    Defect::EmptyBudget,
    Defect::DuplicateVariant,
    Defect::DuplicateStay,
    Defect::StayOnTerminal,
    Defect::BadOde,
    Defect::NonFiniteLinear,
    Defect::ZeroLinear,
    Defect::LinearDimension,
    Defect::TooDeep,
];

/// The model of `d` with `defect`, and whether the error is the expected one.
fn broken(d: &Desc, defect: Defect) -> (B, fn(&BuildError) -> bool) {
    use BuildError as E;
    match defect {
        Defect::DuplicateMode => (valid(d).mode(0, flow), |e| {
            matches!(e, E::DuplicateMode { .. })
        }),
        Defect::UnknownTarget => (
            valid(d).edge(Edge::new("x", 0, 200)),
            |e| matches!(e, E::UnknownMode { place, .. } if place.contains("target")),
        ),
        Defect::UnknownSource => (
            valid(d).edge(Edge::new("x", 200, 0)),
            |e| matches!(e, E::UnknownMode { place, .. } if place.contains("source")),
        ),
        Defect::UnknownInitial => (valid(d).initial(200), |e| {
            matches!(e, E::UnknownMode { .. })
        }),
        Defect::NoInitial => {
            let mut b: B = HybridAutomaton::builder("no initial");
            for q in 0..d.modes {
                b = if d.terminal[q as usize] {
                    b.terminal(q)
                } else {
                    b.mode(q, flow)
                };
            }
            for a in atom_names(d.atoms) {
                b = b.atom(&a, None, "", |_: &Vec<f64>| true);
            }
            (with_edges(d, b), |e| matches!(e, E::NoInitialMode))
        }
        Defect::DuplicateLabel => (
            valid(d).edge(Edge::new("e0", 0, 0)),
            |e| matches!(e, E::DuplicateLabel { label } if label == "e0"),
        ),
        Defect::EmptyLabel => (valid(d).edge(Edge::new("", 0, 0)), |e| {
            matches!(e, E::EmptyLabel { .. })
        }),
        Defect::EdgeOutOfTerminal => {
            let (b, t) = match terminal_of(d) {
                Some(t) => (valid(d), t),
                None => (valid(d).terminal(100), 100),
            };
            (b.edge(Edge::new("out", t, 0)), |e| {
                matches!(e, E::EdgeOutOfTerminal { .. })
            })
        }
        Defect::UnknownAtomInGuard => (
            valid(d).edge(Edge::new("x", 0, 0).guard(Guard::atom("NOPE").and(Guard::atom("A0")))),
            |e| e.to_string() == "unknown atom `NOPE` in guard of edge `x`",
        ),
        Defect::UnknownAtomInStay => (
            valid(d).stay(0, Guard::atom("NOPE")),
            |e| matches!(e, E::UnknownAtom { place, .. } if place.contains("stay")),
        ),
        Defect::UnknownAtomInRelation => (
            valid(d).relation("r", Guard::atom("NOPE").not()),
            |e| matches!(e, E::UnknownAtom { place, .. } if place.contains("relation")),
        ),
        Defect::DuplicateAtom => (valid(d).atom("A0", None, "", |_: &Vec<f64>| true), |e| {
            matches!(e, E::DuplicateAtom { .. })
        }),
        Defect::BadAtomName => (valid(d).atom("true", None, "", |_: &Vec<f64>| true), |e| {
            matches!(e, E::BadAtomName { .. })
        }),
        Defect::UnknownEdgeInVariant => (
            valid(d).variant("v", &["e0", "nope"], |_: &Vec<f64>| 0.0),
            |e| matches!(e, E::UnknownEdge { label, .. } if label == "nope"),
        ),
        Defect::UnknownEdgeInBudget => (valid(d).budget("b", &["nope"], 3), |e| {
            matches!(e, E::UnknownEdge { .. })
        }),
        Defect::EmptyBudget => (valid(d).budget("b", &[], 3), |e| {
            matches!(e, E::NoEdges { .. })
        }),
        Defect::DuplicateVariant => (
            valid(d).variant("v", &["e0"], |_: &Vec<f64>| 0.0).variant(
                "v",
                &["e0"],
                |_: &Vec<f64>| 0.0,
            ),
            |e| {
                matches!(
                    e,
                    E::DuplicateName {
                        kind: "variant",
                        ..
                    }
                )
            },
        ),
        Defect::DuplicateStay => (valid(d).stay(0, Guard::True).stay(0, Guard::False), |e| {
            matches!(e, E::DuplicateStay { .. })
        }),
        Defect::StayOnTerminal => {
            let (b, t) = match terminal_of(d) {
                Some(t) => (valid(d), t),
                None => (valid(d).terminal(100), 100),
            };
            (b.stay(t, Guard::True), |e| {
                matches!(e, E::StayOnTerminal { .. })
            })
        }
        Defect::BadOde => (
            valid(d).ode_mode(100, Ode::new(-1.0, |_: &[f64], _: &mut [f64]| {})),
            |e| matches!(e, E::BadOde { .. }),
        ),
        Defect::NonFiniteLinear => (
            valid(d).linear_atom("L", None, vec![1.0], Cmp::Le, f64::INFINITY),
            |e| matches!(e, E::NonFiniteAtom { .. }),
        ),
        Defect::ZeroLinear => (
            valid(d).linear_atom("L", None, vec![0.0, 0.0], Cmp::Le, 1.0),
            |e| matches!(e, E::ZeroAtom { .. }),
        ),
        Defect::LinearDimension => (
            valid(d)
                .linear_atom("L", None, vec![1.0], Cmp::Le, 1.0)
                .linear_atom("M", None, vec![1.0, 2.0], Cmp::Gt, 1.0),
            |e| {
                matches!(
                    e,
                    E::DimensionMismatch {
                        expected: 1,
                        found: 2,
                        ..
                    }
                )
            },
        ),
        Defect::TooDeep => {
            let mut g = Guard::atom("A0");
            for _ in 0..300 {
                g = g.not();
            }
            (valid(d).edge(Edge::new("deep", 0, 0).guard(g)), |e| {
                matches!(e, E::GuardTooDeep { .. })
            })
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn valid_models_build_and_keep_their_structure(d in desc()) {
        let h = valid(&d).build().unwrap();
        prop_assert_eq!(h.modes().count(), d.modes as usize);
        prop_assert_eq!(h.edges().count(), d.edges.len());
        for (i, e) in h.edges().enumerate() {
            prop_assert_eq!(e.label, format!("e{i}"));
            prop_assert_eq!((e.source, e.target), (d.edges[i].0, d.edges[i].1));
            prop_assert_eq!(e.guard, &d.edges[i].2);
            prop_assert!(!h.is_terminal(e.source));
        }
        for &q in &d.initial {
            prop_assert!(h.is_initial(q));
        }
    }

    #[test]
    fn every_defect_is_rejected_with_its_own_error(d in desc(), k in 0..DEFECTS.len()) {
        let defect = DEFECTS[k];
        let (b, expected) = broken(&d, defect);
        match b.build() {
            Ok(_) => prop_assert!(false, "{defect:?} was accepted"),
            Err(e) => {
                prop_assert!(expected(&e), "{defect:?} gave {e:?}");
                let msg = e.to_string();
                let first = msg.chars().next().unwrap();
                prop_assert!(first.is_lowercase() || first == '`', "message `{msg}`");
            }
        }
    }
}

#[test]
fn every_defect_kind_is_exercised() {
    // The same defects on one fixed model, so that each is seen at least once.
    let d = Desc {
        modes: 3,
        terminal: vec![false, false, true],
        initial: vec![0],
        edges: vec![(0, 1, Guard::atom("A0")), (1, 2, Guard::True)],
        atoms: 2,
    };
    assert!(valid(&d).build().is_ok());
    for defect in DEFECTS {
        let (b, expected) = broken(&d, defect);
        let e = b
            .build()
            .err()
            .unwrap_or_else(|| panic!("{defect:?} accepted"));
        assert!(expected(&e), "{defect:?} gave {e:?}");
    }
}

/// A builder over `x, d_obs` with atom `a` written as `text`.
fn linear(text: &str) -> Result<HybridAutomaton<&'static str, [f64; 2]>, BuildError> {
    HybridAutomaton::builder("linear")
        .variables(&["x", "d_obs"])
        .linear("a", text)
        .mode("go", |_: &mut [f64; 2]| Step::Advanced { dt: 0.1 })
        .initial("go")
        .build()
}

#[test]
fn a_linear_atom_by_name_is_the_atom_of_its_coefficients() {
    use hybrid_automaton::automaton::{AtomKind, LinearConstraint};
    let coeffs = |h: &HybridAutomaton<&'static str, [f64; 2]>| match h.atoms().next().unwrap().kind
    {
        AtomKind::Linear(c) => c.clone(),
        other => panic!("not linear: {other:?}"),
    };
    let by_name = coeffs(&linear("d_obs <= 0.5").unwrap());
    assert_eq!(
        by_name,
        LinearConstraint {
            a: vec![0.0, 1.0],
            cmp: Cmp::Le,
            b: 0.5
        }
    );
    // Both sides, products by constants, every comparison.
    let c = coeffs(&linear("2*x + 1 > d_obs - 3").unwrap());
    assert_eq!(
        c,
        LinearConstraint {
            a: vec![2.0, -1.0],
            cmp: Cmp::Gt,
            b: -4.0
        }
    );
    let c = coeffs(&linear("x == 0").unwrap());
    assert_eq!(c.cmp, Cmp::Eq);
}

#[test]
fn a_linear_atom_that_is_not_one_is_refused_by_build() {
    for (text, says) in [
        ("x*x <= 1", "not one comparison affine in the variables"),
        ("y <= 1", "unknown"),
        ("1 <= 2", "names no variable"),
        ("x <=", "expected"),
        ("x + 1", "condition"),
    ] {
        match linear(text) {
            Err(BuildError::BadLinearAtom {
                atom,
                text: t,
                reason,
            }) => {
                assert_eq!((atom.as_str(), t.as_str()), ("a", text));
                assert!(reason.contains(says), "{text}: {reason}");
            }
            other => panic!("{text}: {other:?}"),
        }
    }
    // Without declared variables.
    let r = HybridAutomaton::<&str, [f64; 2]>::builder("none")
        .linear("a", "x <= 1")
        .mode("go", |_: &mut [f64; 2]| Step::Advanced { dt: 0.1 })
        .initial("go")
        .build();
    assert!(
        matches!(&r, Err(BuildError::BadLinearAtom { reason, .. }) if reason.contains("no variables are declared")),
        "{:?}",
        r.err()
    );
}
