//! The examples written in Rust and their model-file twins
//! (`spec/examples/*.toml`) build the same automaton: the same modes and
//! edges, and runs from the same state that take the same edges at the same
//! times and land in the same states. The bouncing ball also has an SX twin
//! (`spec/sx/bouncing_ball.xml`), run beside them; the other examples have
//! none: the thermostat's timeout and the balls' counters and budgets are
//! discrete variables, which SX does not have.

#[allow(dead_code)]
#[path = "../hybrid-automaton/examples/bouncing_ball.rs"]
mod bouncing_ball;
#[allow(dead_code)]
#[path = "../hybrid-automaton/examples/thermostat.rs"]
mod thermostat;

use hybrid_automaton::model_file;
use hybrid_automaton::system::Model;
use hybrid_robot::automaton::{Executor, Limits, TraceLevel};
use std::path::Path;

fn twin(name: &str, set: &[(&str, f64)]) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("spec/examples")
        .join(name);
    let set: Vec<(String, f64)> = set.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    model_file::load(&path, &set).unwrap_or_else(|e| panic!("{e}"))
}

/// `(edge label, time, state after)` of each jump: the twins are two
/// automata, so their edges are compared by label.
type Jumps = Vec<(String, f64, Vec<f64>)>;

/// The jumps of a run of an example (its state an array).
fn jumps_of<Q, const N: usize>(jumps: &[hybrid_robot::automaton::Jump<Q, [f64; N]>]) -> Jumps {
    jumps
        .iter()
        .map(|j| (j.label.clone(), j.t, j.after.to_vec()))
        .collect()
}

/// The twin's run from `x0` in its first initial mode, with the budget.
fn twin_run(m: &Model, x0: Vec<f64>, budget: Limits) -> Jumps {
    let step = m.problem.sampling_time.unwrap();
    let (aut, ids) = m.system.automaton(step, step * 1e-7).unwrap();
    let run = Executor::new(&aut)
        .limits(budget)
        .trace(TraceLevel::Jumps)
        .monitor(true)
        .run(ids[m.system.initial[0]], x0, |x: &Vec<f64>| x.clone());
    run.trace
        .jumps
        .iter()
        .map(|j| (j.label.clone(), j.t, j.after.clone()))
        .collect()
}

fn assert_same(what: &str, rust: &Jumps, file: &Jumps, time_tol: f64, state_tol: f64) {
    assert_eq!(rust.len(), file.len(), "{what}: jump counts");
    assert!(!rust.is_empty(), "{what}: no jump to compare");
    for (k, (a, b)) in rust.iter().zip(file).enumerate() {
        assert_eq!(a.0, b.0, "{what}: jump {k} takes another edge");
        // Each jump's time is located to the tolerance, and the next flow
        // starts from it: the gaps add up, one tolerance per jump.
        assert!(
            (a.1 - b.1).abs() <= time_tol * (k + 1) as f64,
            "{what}: jump {k} at t = {} and {}",
            a.1,
            b.1
        );
        for (x, y) in a.2.iter().zip(&b.2) {
            assert!(
                (x - y).abs() <= state_tol,
                "{what}: jump {k} lands in {:?} and {:?}",
                a.2,
                b.2
            );
        }
    }
}

#[test]
fn the_bouncing_ball_file_builds_the_examples_automaton() {
    let m = twin("bouncing_ball.toml", &[]);
    assert_eq!(m.system.variables, ["x", "v"]);
    assert_eq!(m.system.modes.len(), 1);
    assert_eq!(m.system.modes[0].name, "fly");
    let h = bouncing_ball::model();
    let rust = jumps_of(&bouncing_ball::simulate(&h, 30).trace.jumps);
    let file = twin_run(
        &m,
        vec![bouncing_ball::H0, 0.0],
        Limits {
            max_steps: 1_000_000,
            max_jumps: 30,
        },
    );
    // Both locate each impact by bisection to 1e-9 in time with the same
    // RK4 step: the same impacts, to the tolerance.
    assert_same("bouncing ball", &rust, &file, 1e-8, 1e-7);
    // And both against the closed form.
    for (k, (_, t, _)) in file.iter().take(10).enumerate() {
        assert!((t - bouncing_ball::impact_time(k as u32 + 1)).abs() < 1e-7);
    }
}

#[test]
fn the_sx_bouncing_ball_runs_as_the_example_and_its_model_file() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/sx");
    let sx = Model::load(
        &root.join("bouncing_ball.xml"),
        Some(&root.join("bouncing_ball.cfg")),
        None,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sx.system.variables, ["x", "v"]);
    let edges: Vec<&str> = sx.system.edges.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(edges, ["bounce"]);
    let limits = Limits {
        max_steps: 1_000_000,
        max_jumps: 30,
    };
    let x0 = vec![bouncing_ball::H0, 0.0];
    let from_sx = twin_run(&sx, x0.clone(), limits);
    let from_file = twin_run(&twin("bouncing_ball.toml", &[]), x0, limits);
    let h = bouncing_ball::model();
    let rust = jumps_of(&bouncing_ball::simulate(&h, 30).trace.jumps);
    assert_same("SX ball against Rust", &rust, &from_sx, 1e-8, 1e-7);
    assert_same(
        "SX ball against the model file",
        &from_file,
        &from_sx,
        1e-8,
        1e-7,
    );
}

#[test]
fn the_thermostat_file_builds_the_examples_automaton() {
    for heater in [30.0, 21.0] {
        let m = twin("thermostat.toml", &[("heater", heater)]);
        assert_eq!(m.system.variables, ["T", "tau"]);
        let names: Vec<&str> = m.system.edges.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["reached", "timeout", "cooled"]);
        let h = thermostat::model(heater);
        let rust = jumps_of(&thermostat::simulate(&h, 3000).trace.jumps);
        let file = twin_run(
            &m,
            vec![15.0, 0.0],
            Limits {
                max_steps: 3000,
                max_jumps: 10_000,
            },
        );
        // The example locates jumps to 1e-7 s, the file's automaton to
        // 1e-8 s (its step times 1e-7).
        assert_same(
            &format!("thermostat, heater {heater}"),
            &rust,
            &file,
            2e-7,
            1e-5,
        );
        let edges: Vec<&str> = file.iter().map(|j| j.0.as_str()).collect();
        if heater < thermostat::T_MAX {
            assert!(edges.contains(&"timeout"), "{edges:?}");
        } else {
            assert!(
                edges.contains(&"reached") && !edges.contains(&"timeout"),
                "{edges:?}"
            );
        }
    }
}
