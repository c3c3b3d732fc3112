use super::*;

type B = Builder<u8, f64>;

fn ok() -> B {
    HybridAutomaton::builder("t")
        .mode(0, |x: &mut f64| {
            *x += 1.0;
            super::super::Step::Advanced { dt: 1.0 }
        })
        .terminal(1)
        .initial(0)
        .atom("BIG", None, "x > 3", |x: &f64| *x > 3.0)
        .edge(Edge::new("done", 0, 1).guard(Guard::atom("BIG")))
}

#[test]
fn a_valid_model_builds() {
    let h = ok().build().unwrap();
    assert_eq!(h.modes().collect::<Vec<_>>(), vec![0, 1]);
    assert_eq!(h.initial_modes().collect::<Vec<_>>(), vec![0]);
    assert_eq!(h.terminal_modes().collect::<Vec<_>>(), vec![1]);
    assert_eq!(h.holds("BIG", &4.0), Some(true));
    assert_eq!(h.holds("NOPE", &4.0), None);
    let e = h.edge("done").unwrap();
    assert_eq!((e.source, e.target, e.label()), (0, 1, "done"));
}

#[test]
fn the_automaton_is_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<HybridAutomaton<u8, f64>>();
    check::<HybridAutomaton<u8, std::rc::Rc<f64>>>();
}

#[test]
fn outgoing_edges_are_sorted_by_priority() {
    let h = ok()
        .edge(Edge::new("a", 0, 1).priority(1))
        .edge(Edge::new("b", 0, 1).priority(5))
        .build()
        .unwrap();
    let order: Vec<_> = h.edges_from(0).map(|e| e.label).collect();
    assert_eq!(order, vec!["b", "a", "done"]);
}

#[test]
fn each_defect_has_its_error() {
    let e = |b: B| b.build().unwrap_err();
    assert!(matches!(
        e(ok().terminal(0)),
        BuildError::DuplicateMode { .. }
    ));
    assert!(matches!(e(ok().initial(7)), BuildError::UnknownMode { .. }));
    assert!(matches!(
        e(ok().edge(Edge::new("x", 0, 9))),
        BuildError::UnknownMode { .. }
    ));
    assert!(matches!(
        e(ok().edge(Edge::new("done", 0, 0))),
        BuildError::DuplicateLabel { .. }
    ));
    assert!(matches!(
        e(ok().edge(Edge::new("", 0, 0))),
        BuildError::EmptyLabel { .. }
    ));
    assert!(matches!(
        e(ok().edge(Edge::new("back", 1, 0))),
        BuildError::EdgeOutOfTerminal { .. }
    ));
    let err = e(ok().edge(Edge::new("y", 0, 0).guard(Guard::atom("FOO"))));
    assert_eq!(err.to_string(), "unknown atom `FOO` in guard of edge `y`");
    assert!(matches!(
        e(ok().atom("BIG", None, "", |_: &f64| true)),
        BuildError::DuplicateAtom { .. }
    ));
    assert!(matches!(
        e(ok().atom("1x", None, "", |_: &f64| true)),
        BuildError::BadAtomName { .. }
    ));
    assert!(matches!(
        e(ok().relation("r", Guard::atom("NO"))),
        BuildError::UnknownAtom { .. }
    ));
    assert!(matches!(
        e(ok().variant("v", &["nope"], |_: &f64| 0.0)),
        BuildError::UnknownEdge { .. }
    ));
    assert!(matches!(
        e(ok().budget("b", &[], 3)),
        BuildError::NoEdges { .. }
    ));
    assert!(matches!(
        e(ok().stay(1, Guard::True)),
        BuildError::StayOnTerminal { .. }
    ));
    let no_initial: B = HybridAutomaton::builder("t").terminal(0);
    assert_eq!(e(no_initial), BuildError::NoInitialMode);
}

#[test]
fn linear_atoms_are_checked() {
    let base = || {
        HybridAutomaton::<u8, Vec<f64>>::builder("l")
            .terminal(0)
            .initial(0)
    };
    let err = base()
        .linear_atom("A", None, vec![1.0, 0.0], Cmp::Le, 0.0)
        .linear_atom("B", None, vec![1.0], Cmp::Le, 0.0)
        .build()
        .unwrap_err();
    assert!(matches!(err, BuildError::DimensionMismatch { .. }), "{err}");
    let err = base()
        .linear_atom("A", None, vec![f64::NAN], Cmp::Le, 0.0)
        .build()
        .unwrap_err();
    assert!(matches!(err, BuildError::NonFiniteAtom { .. }));
    let err = base()
        .linear_atom("A", None, vec![0.0], Cmp::Le, 0.0)
        .build()
        .unwrap_err();
    assert!(matches!(err, BuildError::ZeroAtom { .. }));
    let h = base()
        .linear_atom("A", Some("eq. 2"), vec![1.0, 2.0], Cmp::Gt, 1.0)
        .build()
        .unwrap();
    assert_eq!(h.dimension(), Some(2));
    assert_eq!(h.holds("A", &vec![1.0, 1.0]), Some(true));
    assert_eq!(h.holds("A", &vec![1.0]), None, "wrong length");
    assert_eq!(h.atom("A").unwrap().reference, Some("eq. 2"));
}
