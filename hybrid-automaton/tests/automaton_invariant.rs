//! The executor at an invariant's boundary, on entry, and at a horizon:
//! compared with expected mode sequences and closed forms.

use hybrid_automaton::automaton::{
    AffineMap, Cmp, Edge, Ending, Executor, Guard, HybridAutomaton, Ode, Reset, Step, Termination,
};

type State = [f64; 1];

fn g(s: &str) -> Guard {
    Guard::parse(s).unwrap()
}

/// `x` grows by 1 per step in `up` (invariant `x <= 10`); `top` leaves at
/// `x >= top`, into `down` whose invariant is `x >= 0`.
fn counter(top: f64, reset: Reset<State>) -> HybridAutomaton<&'static str, State> {
    HybridAutomaton::builder("counter")
        .variables(&["x"])
        .mode("up", |x: &mut State| {
            x[0] += 1.0;
            Step::Advanced { dt: 1.0 }
        })
        .terminal("down")
        .initial("up")
        .linear_atom("BELOW_10", None, vec![1.0], Cmp::Le, 10.0)
        .linear_atom("NON_NEG", None, vec![1.0], Cmp::Ge, 0.0)
        .linear_atom("TOP", None, vec![1.0], Cmp::Ge, top)
        .invariant("up", g("BELOW_10"))
        .invariant("down", g("NON_NEG"))
        .edge(Edge::new("top", "up", "down").guard(g("TOP")).reset(reset))
        .build()
        .unwrap()
}

#[test]
fn leaving_the_invariant_with_no_edge_enabled_ends_the_run() {
    let h = counter(20.0, Reset::identity());
    let r = Executor::new(&h).run("up", [0.0], |x| x[0]);
    assert_eq!(
        r.termination,
        Termination::InvariantViolated {
            mode: "up",
            entry: false
        }
    );
    assert_eq!((r.steps, r.state), (11, [11.0]));
}

#[test]
fn an_edge_enabled_just_past_the_boundary_is_taken() {
    // The guard x >= 10.5 first holds at x = 11, outside x <= 10: the
    // edge is taken (guards are read before the invariant).
    let h = counter(10.5, Reset::identity());
    let r = Executor::new(&h).run("up", [0.0], |x| x[0]);
    assert_eq!(r.termination, Termination::Terminal("down"));
    assert_eq!(r.trace.mode_sequence(), vec!["up", "down"]);
    assert_eq!(r.trace.jumps[0].before, 11.0);
}

#[test]
fn a_state_outside_the_invariant_on_entry_ends_the_run() {
    let h = counter(5.0, Reset::identity());
    let r = Executor::new(&h).run("up", [12.0], |x| x[0]);
    assert_eq!(
        r.termination,
        Termination::InvariantViolated {
            mode: "up",
            entry: true
        }
    );
    assert_eq!(r.steps, 0, "the flow does not run");
    // A jump whose reset lands outside the target's invariant.
    let h = counter(
        5.0,
        Reset::affine(AffineMap::new(vec![vec![1.0]], vec![-100.0])),
    );
    let r = Executor::new(&h).run("up", [0.0], |x| x[0]);
    assert_eq!(r.trace.mode_sequence(), vec!["up", "down"]);
    assert_eq!(
        r.termination,
        Termination::InvariantViolated {
            mode: "down",
            entry: true
        }
    );
    assert_eq!(r.state, [-95.0]);
}

/// `x' = 1` from `x0` in `flow` with invariant `x <= 10`.
fn ramp(guard: Guard) -> HybridAutomaton<&'static str, Vec<f64>> {
    HybridAutomaton::builder("ramp")
        .variables(&["x"])
        .ode_mode(
            "flow",
            Ode::new(0.3, |_: &[f64], dx: &mut [f64]| dx[0] = 1.0).event_tolerance(1e-9),
        )
        .terminal("done")
        .initial("flow")
        .linear_atom("INSIDE", None, vec![1.0], Cmp::Le, 10.0)
        .linear_atom("AT_TOP", None, vec![1.0], Cmp::Ge, 10.0)
        .invariant("flow", g("INSIDE"))
        .edge(Edge::new("top", "flow", "done").guard(guard))
        .build()
        .unwrap()
}

#[test]
fn an_ode_stops_at_the_invariant_boundary() {
    // No guard: the flow stops at the boundary, within the tolerance.
    let h = ramp(Guard::False);
    let r = Executor::new(&h).run("flow", vec![1.0], |x| x[0]);
    assert_eq!(
        r.termination,
        Termination::InvariantViolated {
            mode: "flow",
            entry: false
        }
    );
    assert!((r.t - 9.0).abs() < 1e-8, "t = {}", r.t);
    // The guard x >= 10 on the boundary of the invariant x <= 10: taken.
    let h = ramp(g("AT_TOP"));
    let r = Executor::new(&h).run("flow", vec![1.0], |x| x[0]);
    assert_eq!(r.termination, Termination::Terminal("done"));
    assert!((r.trace.jumps[0].before - 10.0).abs() < 1e-8);
}

#[test]
fn a_horizon_ends_runs_and_is_declared() {
    let h: HybridAutomaton<&str, State> = HybridAutomaton::builder("clock")
        .mode("tick", |x: &mut State| {
            x[0] += 1.0;
            Step::Advanced { dt: 0.5 }
        })
        .initial("tick")
        .horizon(3.0)
        .build()
        .unwrap();
    assert_eq!(h.ending(), Ending::Horizon { time: 3.0 });
    let r = Executor::new(&h).run("tick", [0.0], |x| x[0]);
    assert_eq!(r.termination, Termination::Horizon);
    assert_eq!((r.steps, r.t), (6, 3.0));
    let bad = HybridAutomaton::<&str, State>::builder("clock")
        .terminal("a")
        .initial("a")
        .horizon(f64::NAN)
        .build();
    assert!(bad.is_err());
}
