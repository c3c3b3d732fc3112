//! ODE modes: RK4 flow, jumps located by bisection against closed forms,
//! and the ways an ODE run can stop.

use hybrid_automaton::automaton::{
    Cmp, Edge, Executor, Guard, HybridAutomaton, Ode, Termination, TraceLevel,
};
use proptest::prelude::*;

/// `x' = -k x` until `x <= theta`, then a terminal mode.
fn decay(k: f64, theta: f64, h: f64, tol: f64) -> HybridAutomaton<u8, Vec<f64>> {
    HybridAutomaton::builder("decay")
        .ode_mode(
            0,
            Ode::new(h, move |x: &[f64], dx: &mut [f64]| dx[0] = -k * x[0]).event_tolerance(tol),
        )
        .terminal(1)
        .initial(0)
        .linear_atom("LOW", None, vec![1.0], Cmp::Le, theta)
        .edge(Edge::new("low", 0, 1).guard(Guard::atom("LOW")))
        .build()
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn the_jump_is_located_at_the_crossing_time(
        k in 0.2f64..3.0,
        x0 in 2.0f64..10.0,
        theta in 0.2f64..1.9,
    ) {
        let h = decay(k, theta, 0.01, 1e-10);
        let run = Executor::new(&h).trace(TraceLevel::Jumps).run(0, vec![x0], |x| x[0]);
        prop_assert_eq!(&run.termination, &Termination::Terminal(1));
        let t_star = (x0 / theta).ln() / k;
        let j = &run.trace.jumps[0];
        // Bisection returns the first instant (within tolerance) where the
        // guard holds: just after the crossing, never before.
        prop_assert!(j.before <= theta);
        prop_assert!((j.t - t_star).abs() < 1e-8, "t = {}, closed form {t_star}", j.t);
        prop_assert!(theta - j.before < 1e-8 * k * x0);
    }
}

#[test]
fn a_guard_true_on_entry_costs_one_tolerance_step() {
    let h = decay(1.0, 5.0, 0.1, 1e-6);
    let run = Executor::new(&h).run(0, vec![1.0], |x| x[0]);
    assert_eq!(run.termination, Termination::Terminal(1));
    assert_eq!(run.steps, 1);
    assert!((run.t - 1e-6).abs() < 1e-15, "{}", run.t);
}

#[test]
fn a_failing_stay_condition_is_located_too() {
    let h: HybridAutomaton<u8, Vec<f64>> = HybridAutomaton::builder("ramp")
        .ode_mode(
            0,
            Ode::new(0.3, |_: &[f64], dx: &mut [f64]| dx[0] = -1.0).event_tolerance(1e-9),
        )
        .initial(0)
        .linear_atom("POSITIVE", None, vec![1.0], Cmp::Gt, 0.0)
        .stay(0, Guard::atom("POSITIVE"))
        .build()
        .unwrap();
    let run = Executor::new(&h).run(0, vec![1.0], |x| x[0]);
    assert_eq!(run.termination, Termination::NoEdgeEnabled { mode: 0 });
    assert!((run.t - 1.0).abs() < 2e-9, "{}", run.t);
    assert!(run.state[0] <= 0.0 && run.state[0] > -2e-9);
}

#[test]
fn wrong_dimension_and_non_finite_states_block() {
    let h: HybridAutomaton<u8, Vec<f64>> = HybridAutomaton::builder("dims")
        .ode_mode(0, Ode::new(0.1, |_: &[f64], dx: &mut [f64]| dx.fill(1.0)))
        .initial(0)
        .linear_atom("A", None, vec![1.0, 1.0], Cmp::Le, 0.0)
        .edge(Edge::new("a", 0, 0).guard(Guard::atom("A")))
        .build()
        .unwrap();
    let run = Executor::new(&h).run(0, vec![1.0], |_| ());
    let Termination::Blocked { reason, .. } = &run.termination else {
        panic!("{:?}", run.termination)
    };
    assert!(
        reason.contains("needs 2 reals but the state has 1"),
        "{reason}"
    );
    let run = Executor::new(&h).run(0, vec![f64::NAN, 0.0], |_| ());
    assert!(matches!(run.termination, Termination::Blocked { .. }));
    let h: HybridAutomaton<u8, Vec<f64>> = HybridAutomaton::builder("blow up")
        .ode_mode(
            0,
            Ode::new(0.1, |x: &[f64], dx: &mut [f64]| dx[0] = x[0] * x[0] * 1e200),
        )
        .initial(0)
        .build()
        .unwrap();
    let run = Executor::new(&h).run(0, vec![1e200], |_| ());
    let Termination::Blocked { reason, .. } = &run.termination else {
        panic!("{:?}", run.termination)
    };
    assert!(reason.contains("non-finite"), "{reason}");
}
