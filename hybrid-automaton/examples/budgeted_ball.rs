//! The bouncing ball with a budget on its bounces: at most `ALLOWED`
//! traversals of `bounce` in one run (`Builder::budget`), and a terminal
//! mode `rest` that a slow impact leads to.
//!
//! State `x = [height, velocity]`, flow `x' = v, v' = -g`. `bounce` is
//! taken on the ground at an impact speed of at least `SETTLE` (guard
//! `GROUND & FAST`, reset `v := -c v`), `settle` below it (guard
//! `GROUND & DOWN & SLOW`); a flight is at most 100000 steps. With `ALLOWED = 5` a run stops before its sixth
//! bounce with `Termination::BudgetExceeded`; the verifier counts the
//! bounce cycle as resolved by the budget. Its model-file twin is
//! `spec/examples/budgeted_ball.toml`.
//!
//! `cargo run -p hybrid-automaton --example budgeted_ball`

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
/// Bounces allowed in one run.
pub const ALLOWED: u64 = 5;
/// Impact speed below which the ball comes to rest, m/s.
pub const SETTLE: f64 = 1.0;

/// The ball's modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Ball {
    /// Falling (or rising) under gravity.
    Fly,
    /// At rest on the ground.
    Rest,
}

/// The automaton, with `allowed` bounces.
pub fn model(allowed: u64) -> HybridAutomaton<Ball, [f64; 2]> {
    let flow = Ode::new(0.01, |x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -G;
    })
    .event_tolerance(1e-9)
    .lands_on_boundary();
    HybridAutomaton::builder("budgeted ball")
        .variables(&["x", "v"])
        .ode_mode(Ball::Fly, flow)
        // The automaton names the modes, as the model-file twin does.
        .named(Ball::Fly, "fly")
        .terminal(Ball::Rest)
        .named(Ball::Rest, "rest")
        .initial(Ball::Fly)
        .linear_atom("GROUND", None, vec![1.0, 0.0], Cmp::Le, 0.0)
        .linear_atom("FAST", None, vec![0.0, -1.0], Cmp::Ge, SETTLE)
        .linear_atom("DOWN", None, vec![0.0, -1.0], Cmp::Gt, 0.0)
        .linear_atom("SLOW", None, vec![0.0, -1.0], Cmp::Lt, SETTLE)
        .edge(
            Edge::new("bounce", Ball::Fly, Ball::Fly)
                .guard(Guard::parse("GROUND & FAST").expect("a valid guard"))
                .reset(Reset::new("v := -c v", |x: &mut [f64; 2]| x[1] *= -C)),
        )
        .edge(
            Edge::new("settle", Ball::Fly, Ball::Rest)
                .guard(Guard::parse("GROUND & DOWN & SLOW").expect("a valid guard")),
        )
        .budget("bounces", &["bounce"], allowed)
        // A flight ends on the ground; the verifier needs a bound on the
        // steps of one visit to know it (1000 s, never reached).
        .dwell_budget(Ball::Fly, 100_000)
        .build()
        .expect("a valid model")
}

/// Drops the ball from `H0` at rest and runs it, at most `max_jumps` jumps.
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

/// The verification report.
pub fn report(h: &HybridAutomaton<Ball, [f64; 2]>) -> Report {
    verify::verify(h, &VerifyOptions::new())
}

#[allow(dead_code)] // also compiled into tests/examples.rs
fn main() {
    let h = model(ALLOWED);
    let run = simulate(&h, 100);
    println!(
        "run: {} after {} jumps, t = {:.6} s",
        run.termination.text(&h),
        run.jumps,
        run.t
    );
    for j in &run.trace.jumps {
        println!(
            "  {} at t = {:.6}: v = {:.6} -> {:.6}",
            j.edge, j.t, j.before[1], j.after[1]
        );
    }
    println!("\n{}", report(&h));
}
