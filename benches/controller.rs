//! The controller's per-period costs, on the first target of Type 1 (the
//! square's corner [-540, 100, 300] mm, about 140 mm from the initial end
//! effector, so that every period is a full 3 mm step):
//!
//! - one JEM estimation (`jacobian_estimate`: four probe moves, each a joint
//!   command and a camera measurement, eqs. 3-4);
//! - one DSM control period (`differential_motion`: step length, pseudo-
//!   inverse, null-space term, command, measurement, epsilon; eqs. 13-17),
//!   for both controllers;
//! - the guards of q2's four edges, through `HybridAutomaton::eval_guard`
//!   (atoms looked up by name) and as the five atoms called directly (what
//!   the executor evaluates once per round);
//! - a period and its guards together.
//!
//! Every iteration starts from a clone of the same state made outside the
//! timed region (`iter_batched_ref`), so all iterations measure the same
//! period.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use hybrid_robot::arm::{ArmConfig, Camera, DeformableArm};
use hybrid_robot::automaton::{Guard, Step};
use hybrid_robot::controller::{
    ControllerMode, ControllerParams, KfMode, KfState, Plant, build_automaton,
};
use hybrid_robot::scenario::Scenario;
use nalgebra::Vector3;

/// The state after one JEM estimation at the start of Type 1, for `mode`.
fn estimated_state(mode: ControllerMode) -> (KfState, ControllerParams) {
    let scenario = Scenario::load(Path::new("spec/scenarios/type1-square-figure8.toml"))
        .expect("spec/scenarios/type1-square-figure8.toml loads");
    let mut params = scenario
        .controller_with(&ControllerParams::default())
        .expect("controller overrides apply");
    params.mode = mode;
    let arm_cfg = scenario
        .arm_with(&ArmConfig::default())
        .expect("arm overrides apply");
    let arm = DeformableArm::new(arm_cfg).expect("the default arm builds");
    let path: Vec<Vector3<f64>> = scenario.targets.iter().map(|p| Vector3::from(*p)).collect();
    let mut st = KfState::new(
        Plant {
            arm,
            camera: Camera::exact(),
        },
        Arc::new(params.clone()),
        Arc::new(path),
        None,
    );
    st.jacobian_estimate();
    (st, params)
}

/// The five atoms that q2's guards read.
fn atoms(st: &KfState) -> [bool; 5] {
    [st.far(), st.q1(), st.q2(), st.reached(), st.jacobian_bad()]
}

fn q2_guards(aut: &hybrid_robot::controller::KfAutomaton) -> Vec<Guard> {
    aut.edges_from(KfMode::Q2)
        .map(|e| e.guard().clone())
        .collect()
}

fn eval_all(aut: &hybrid_robot::controller::KfAutomaton, guards: &[Guard], st: &KfState) -> usize {
    guards
        .iter()
        .filter(|g| aut.eval_guard(g, st) == Some(true))
        .count()
}

fn controller(c: &mut Criterion) {
    let spec =
        hybrid_robot::controller::kinematic_free_spec().expect("spec/kinematic-free.toml loads");
    let (paper, paper_params) = estimated_state(ControllerMode::Paper);
    let (default, default_params) = estimated_state(ControllerMode::Default);
    let aut =
        build_automaton(&spec, &default_params, paper.path().len()).expect("automaton builds");
    let guards = q2_guards(&aut);
    assert_eq!(guards.len(), 4, "q2 has the four edges of Fig. 3");

    // What the measured period does, printed once for the record.
    for (name, st, p) in [
        ("paper", &paper, &paper_params),
        ("default", &default, &default_params),
    ] {
        let mut s = st.clone();
        let before = s.error_mm();
        let step = s.differential_motion();
        assert!(
            matches!(step, Step::Advanced { dt } if dt > 0.0),
            "{name}: the period moved"
        );
        println!(
            "DSM period ({name}, r_th {} mm): error {before:.2} -> {:.2} mm, atoms \
             [far, q1, q2, reached, jacobian_bad] = {:?}, q2 guards true: {}",
            p.r_th_mm,
            s.error_mm(),
            atoms(&s),
            eval_all(&aut, &guards, &s),
        );
    }

    let mut group = c.benchmark_group("controller");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));

    group.bench_function("jacobian_estimate (JEM, 4 probe moves)", |b| {
        b.iter_batched_ref(
            || paper.clone(),
            |st| st.jacobian_estimate(),
            BatchSize::SmallInput,
        )
    });
    for (name, st) in [("paper", &paper), ("default", &default)] {
        group.bench_function(format!("differential_motion (DSM period, {name})"), |b| {
            b.iter_batched_ref(
                || st.clone(),
                |st| st.differential_motion(),
                BatchSize::SmallInput,
            )
        });
    }

    // Guards on the state after one period (no edge enabled: DSM stays).
    let mut moved = default.clone();
    moved.differential_motion();
    group.bench_function("q2 guards via eval_guard (4 edges)", |b| {
        b.iter(|| eval_all(&aut, &guards, black_box(&moved)))
    });
    group.bench_function(
        "q2 atoms direct (far, q1, q2, reached, jacobian_bad)",
        |b| b.iter(|| atoms(black_box(&moved))),
    );
    group.bench_function("DSM period + q2 atoms (default)", |b| {
        b.iter_batched_ref(
            || default.clone(),
            |st| {
                st.differential_motion();
                atoms(st)
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group!(benches, controller);
criterion_main!(benches);
