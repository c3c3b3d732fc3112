//! The bouncing ball: one ODE mode, one self-loop edge, and Zeno behaviour.
//!
//! State `x = [height, velocity]`, flow `x' = v, v' = -g`, guard
//! `GROUND & DOWN` (`x <= 0 & v < 0`, two linear atoms), reset `v := -c v`.
//! The impacts accumulate at the Zeno time `t_inf = t_1 + 2 c v_1 / (g (1 - c))`;
//! the run is stopped by the jump budget and says so. The verifier flags the
//! self-loop as a possible livelock (no variant or budget resolves it, and
//! there is no terminal mode): that is what Zeno behaviour looks like in the
//! graph.
//!
//! `cargo run -p hybrid-automaton --example bouncing_ball`

use hybrid_automaton::automaton::{
    Cmp, Edge, Executor, Guard, HybridAutomaton, Limits, Ode, Reset, Run, TraceLevel,
};
use hybrid_automaton::verify::{self, Report, VerifyOptions};

/// Gravity, m/s².
pub const G: f64 = 9.81;
/// Coefficient of restitution.
pub const C: f64 = 0.8;
/// Drop height, m.
pub const H0: f64 = 1.0;

/// The ball's only mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Ball {
    /// Falling (or rising) under gravity.
    Fly,
}

/// The automaton.
pub fn model() -> HybridAutomaton<Ball, [f64; 2]> {
    let flow = Ode::new(0.01, |x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -G;
    })
    .event_tolerance(1e-9);
    HybridAutomaton::builder("bouncing ball")
        .ode_mode(Ball::Fly, flow)
        .named(Ball::Fly, "fly")
        .initial(Ball::Fly)
        .linear_atom("GROUND", None, vec![1.0, 0.0], Cmp::Le, 0.0)
        .linear_atom("DOWN", None, vec![0.0, 1.0], Cmp::Lt, 0.0)
        .edge(
            Edge::new("bounce", Ball::Fly, Ball::Fly)
                .guard(Guard::parse("GROUND & DOWN").expect("a valid guard"))
                .reset(Reset::new("v := -c v", |x: &mut [f64; 2]| x[1] *= -C)),
        )
        .build()
        .expect("a valid model")
}

/// Drops the ball from `H0` at rest and runs until `max_jumps` impacts.
pub fn simulate(
    h: &HybridAutomaton<Ball, [f64; 2]>,
    max_jumps: u64,
) -> Run<Ball, [f64; 2], [f64; 2]> {
    Executor::new(h)
        .limits(Limits {
            max_steps: 1_000_000,
            max_jumps,
        })
        .trace(TraceLevel::Jumps)
        .monitor(true)
        .run(Ball::Fly, [H0, 0.0], |x| *x)
}

/// Time of the first impact and speed at it.
pub fn first_impact() -> (f64, f64) {
    let t1 = (2.0 * H0 / G).sqrt();
    (t1, G * t1)
}

/// Time of the k-th impact (k = 1, 2, …) in closed form.
pub fn impact_time(k: u32) -> f64 {
    let (t1, v1) = first_impact();
    t1 + (1..k).map(|i| 2.0 * v1 * C.powi(i as i32) / G).sum::<f64>()
}

/// The Zeno time, where the impacts accumulate.
pub fn zeno_time() -> f64 {
    let (t1, v1) = first_impact();
    t1 + 2.0 * C * v1 / (G * (1.0 - C))
}

/// The verification report.
pub fn report(h: &HybridAutomaton<Ball, [f64; 2]>) -> Report {
    verify::verify(h, &VerifyOptions::new())
}

#[allow(dead_code)] // also compiled into tests/automaton_examples.rs
fn main() {
    let h = model();
    println!("{}", h.to_dot());
    let run = simulate(&h, 200);
    println!(
        "run: {} after {} jumps and {} steps, t = {:.9} s",
        run.termination.text(&h),
        run.jumps,
        run.steps,
        run.t
    );
    println!("Zeno time in closed form: {:.9} s", zeno_time());
    for (k, j) in run.trace.jumps.iter().take(5).enumerate() {
        println!(
            "  impact {}: t = {:.9} (closed form {:.9}), v = {:.6} -> {:.6}",
            k + 1,
            j.t,
            impact_time(k as u32 + 1),
            j.before[1],
            j.after[1]
        );
    }
    println!("\n{}", report(&h));
}
