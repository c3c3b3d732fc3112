//! A two-mode thermostat with linear guards, verified disjoint and
//! exhaustive by the LP check.
//!
//! State `x = [T, tau]` (temperature, time in mode). Heating drives `T`
//! towards the heater's temperature, idling towards the room's. Heating
//! stops when `T >= 22` (edge `reached`) or, for a weak heater, after 60 s
//! below 22 and above 18 (edge `timeout`, guard `TIMEOUT & BELOW_MAX &
//! ABOVE_MIN`: idling below 18 would be outside the idle mode's range, so a
//! heater that has not reached 18 keeps heating); heating starts again when
//! `T <= 18`. The guards `HOT` and `TIMEOUT & BELOW_MAX` overlap
//! symbolically (all three atoms true) but not on any state: the LP shows
//! `T >= 22 & T < 22` empty. Likewise the stay conditions cover the gaps.
//!
//! The thermostat is meant to cycle for ever, so the graph checks report
//! that no terminal mode is reachable and that the cycle is a possible
//! livelock: true, and intended.
//!
//! `cargo run -p hybrid-automaton --example thermostat`

use hybrid_automaton::automaton::{
    Edge, Executor, Guard, HybridAutomaton, Limits, Ode, Reset, Run, TraceLevel,
};
use hybrid_automaton::verify::{self, Report, VerifyOptions};

/// Upper switching temperature, °C.
pub const T_MAX: f64 = 22.0;
/// Lower switching temperature, °C.
pub const T_MIN: f64 = 18.0;
/// Heat exchange rate, 1/s.
pub const RATE: f64 = 0.05;
/// Room temperature, °C.
pub const ROOM: f64 = 10.0;
/// Longest heating period, s.
pub const TIMEOUT: f64 = 60.0;

/// The two modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Thermo {
    /// Heater on.
    Heating,
    /// Heater off.
    Idle,
}

fn guard(text: &str) -> Guard {
    Guard::parse(text).expect("a valid guard")
}

/// The thermostat with a heater that drives `T` towards `heater` °C.
pub fn model(heater: f64) -> HybridAutomaton<Thermo, [f64; 2]> {
    let heating = Ode::new(0.1, move |x: &[f64], dx: &mut [f64]| {
        dx[0] = RATE * (heater - x[0]);
        dx[1] = 1.0;
    })
    .event_tolerance(1e-7);
    let idle = Ode::new(0.1, |x: &[f64], dx: &mut [f64]| {
        dx[0] = RATE * (ROOM - x[0]);
        dx[1] = 1.0;
    })
    .event_tolerance(1e-7);
    let restart = || Reset::new("tau := 0", |x: &mut [f64; 2]| x[1] = 0.0);
    HybridAutomaton::builder("thermostat")
        .variables(&["T", "tau"])
        .ode_mode(Thermo::Heating, heating)
        .ode_mode(Thermo::Idle, idle)
        // The automaton names the modes (as the model-file twin does).
        .named(Thermo::Heating, "heating")
        .named(Thermo::Idle, "idle")
        .initial(Thermo::Heating)
        .linear("HOT", &format!("T >= {T_MAX}"))
        .linear("BELOW_MAX", &format!("T < {T_MAX}"))
        .linear("COLD", &format!("T <= {T_MIN}"))
        .linear("ABOVE_MIN", &format!("T > {T_MIN}"))
        .linear("TIMEOUT", &format!("tau >= {TIMEOUT}"))
        .stay(Thermo::Heating, guard("BELOW_MAX"))
        .stay(Thermo::Idle, guard("ABOVE_MIN"))
        .edge(
            Edge::new("reached", Thermo::Heating, Thermo::Idle)
                .guard(guard("HOT"))
                .reset(restart()),
        )
        .edge(
            Edge::new("timeout", Thermo::Heating, Thermo::Idle)
                .guard(guard("TIMEOUT & BELOW_MAX & ABOVE_MIN"))
                .reset(restart()),
        )
        .edge(
            Edge::new("cooled", Thermo::Idle, Thermo::Heating)
                .guard(guard("COLD"))
                .reset(restart()),
        )
        .build()
        .expect("a valid model")
}

/// Runs from `T = 15 °C`, heating, for `steps` RK4 steps.
pub fn simulate(
    h: &HybridAutomaton<Thermo, [f64; 2]>,
    steps: u64,
) -> Run<Thermo, [f64; 2], [f64; 2]> {
    Executor::new(h)
        .limits(Limits {
            max_steps: steps,
            max_jumps: 10_000,
        })
        .trace(TraceLevel::Jumps)
        .monitor(true)
        .run(Thermo::Heating, [15.0, 0.0], |x| *x)
}

/// Time of the first switch-off with a good heater, in closed form:
/// `T(t) = H - (H - 15) e^(-RATE t)` reaches `T_MAX`.
pub fn first_switch_off(heater: f64) -> f64 {
    ((heater - 15.0) / (heater - T_MAX)).ln() / RATE
}

/// The verification report, with the coverage of the given runs.
pub fn report<S>(
    h: &HybridAutomaton<Thermo, [f64; 2]>,
    runs: &[&Run<Thermo, [f64; 2], S>],
) -> Report {
    let mut opts = VerifyOptions::new();
    for r in runs {
        opts = opts.coverage(&r.edge_counts);
    }
    verify::verify(h, &opts)
}

#[allow(dead_code)] // also compiled into tests/automaton_examples.rs
fn main() {
    let good = model(30.0);
    let weak = model(21.0);
    println!("{}", good.to_mermaid());
    let a = simulate(&good, 3000);
    let b = simulate(&weak, 3000);
    for (name, r) in [("good heater", &a), ("weak heater", &b)] {
        // The modes by the names the automaton gives them.
        let end = r.termination.text(&good);
        let edges: Vec<String> = r
            .edge_counts
            .iter()
            .map(|c| format!("{} {}", c.label, c.count))
            .collect();
        println!(
            "{name}: {end} at t = {:.1} s, {} jumps, edges taken: {}",
            r.t,
            r.jumps,
            edges.join(", ")
        );
    }
    println!(
        "first switch-off at {:.6} s (closed form {:.6} s)",
        a.trace.jumps[0].t,
        first_switch_off(30.0)
    );
    println!("\n{}", report(&good, &[&a, &b]));
}
