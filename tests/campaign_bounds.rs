//! The campaign's bookkeeping checks and its reference:
//!
//! - no run of any controller, on seeded campaigns of every path kind, uses
//!   fewer control periods or probe moves than the lower bounds booked from
//!   its own motion (`consistency.runs_below_bound` is 0), nor fewer than
//!   the path bound proves for it (`runs_below_path_bound` is 0);
//! - the period bound each run reports is recomputed here independently from
//!   the run's full trace (every camera reading, mode by mode), so a motion
//!   the controller forgot to book would show;
//! - the reference is the ideal straight-line walker, and it is not a bound:
//!   a walker that stops at the rim of each ball beats it.

use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::campaign::{
    self, CampaignSettings, PathKind, generate_path, reference_control_periods,
};
use hybrid_robot::controller::report::RunReport;
use hybrid_robot::controller::{ControllerMode, ControllerParams, KfMode};
use nalgebra::Vector3;
use proptest::prelude::*;

const STEP: f64 = 3.0;

#[test]
fn no_run_of_any_controller_is_below_its_proved_bounds_on_any_kind_of_path() {
    for kind in PathKind::ALL {
        for seed in [0, 1, 2] {
            let report = campaign::run_campaign(
                &CampaignSettings {
                    paths: 8,
                    targets: 12,
                    seed,
                    kinds: vec![kind],
                    controllers: ControllerMode::ALL.to_vec(),
                    ..CampaignSettings::default()
                },
                &(),
            )
            .unwrap();
            for (mode, t) in &report.controllers {
                assert_eq!(t.paths, 8);
                let c = &t.consistency;
                assert_eq!(
                    c.runs_below_bound, 0,
                    "{mode} on {kind} paths, seed {seed}: {t:?}"
                );
                assert_eq!(t.runs_below_path_bound, 0, "{mode} on {kind}, seed {seed}");
                assert!(t.control_periods >= c.lower_bound_control_periods);
                assert!(t.probe_moves >= c.lower_bound_probe_moves);
                assert!(t.control_periods >= t.path_bound_for_runs);
            }
            // The oracle's bound on probes is 0 (it never probes); the
            // kinematic-free ones probe 4 times per estimation, at least at
            // the start and after each bend.
            let d = &report.controllers[&ControllerMode::Default];
            assert_eq!(d.consistency.lower_bound_probe_moves, 4 * (8 + d.bends));
        }
    }
}

/// The period bound of a run, recomputed from its trace: every sample is
/// the camera's reading after one step of a mode's flow, so the motion from
/// one sample to the next belongs to a DSM period when the step ran in q2
/// and is motion outside the periods otherwise (a probe, a bend, an eq. 11
/// reset); a step in q4 marks the reach point of the target it pops.
fn bound_from_trace(report: &RunReport, step_cap: f64) -> u64 {
    let steps = &report.trace.steps;
    let mut bound = 0u64;
    let mut from = Vector3::from(steps[0].end_effector);
    let (mut outside, mut period_max) = (0.0f64, 0.0f64);
    for w in steps.windows(2) {
        let (a, b) = (
            Vector3::from(w[0].end_effector),
            Vector3::from(w[1].end_effector),
        );
        let moved = (b - a).norm();
        match w[1].mode {
            KfMode::Q2 => period_max = period_max.max(moved),
            KfMode::Q4 => {
                assert_eq!(moved, 0.0, "q4 does not move the arm");
                let s = step_cap.max(period_max);
                let left = (b - from).norm() - outside;
                if left > 0.0 {
                    bound += (left / s - 1e-9).ceil() as u64;
                }
                from = b;
                outside = 0.0;
                period_max = 0.0;
            }
            _ => outside += moved,
        }
    }
    bound
}

#[test]
fn each_runs_period_bound_is_at_most_what_its_trace_gives_and_both_bound_the_periods() {
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    let settings = CampaignSettings {
        targets: 12,
        seed: 11,
        ..CampaignSettings::default()
    };
    let mut checked = 0;
    for i in 0..12 {
        let path = generate_path(&arm, settings.seed, i, settings.targets);
        for mode in ControllerMode::ALL {
            let r = campaign::replay(&settings, path.kind, path.seed, mode).unwrap();
            let s = &r.outcome.report.summary;
            let cap = ControllerParams {
                mode,
                ..ControllerParams::default()
            }
            .step_cap_mm();
            // The run books the motion outside the periods per camera
            // reading (each probe move apart), the trace per flow step (a
            // visit of q1 as one net move): by the triangle inequality the
            // run's outside motion is the larger, so its bound the smaller,
            // and both bound the periods.
            let from_trace = bound_from_trace(&r.outcome.report, cap);
            assert!(
                s.lower_bound_control_periods <= from_trace,
                "{mode} on path {i} ({}): run {} > trace {from_trace}",
                path.kind,
                s.lower_bound_control_periods
            );
            assert!(
                s.control_periods >= from_trace,
                "{mode} on path {i} ({}): {} periods < trace bound {from_trace}",
                path.kind,
                s.control_periods
            );
            // Not far apart: only probe moves split a flow step's motion.
            assert!(
                from_trace - s.lower_bound_control_periods <= 1 + from_trace / 10,
                "{mode} on path {i} ({}): run {} vs trace {from_trace}",
                path.kind,
                s.lower_bound_control_periods
            );
            checked += u64::from(s.lower_bound_control_periods > 0);
        }
    }
    assert!(checked > 20, "the bound is not trivially 0: {checked} runs");
}

/// A start point and a path of up to 12 targets, each within 40 mm of the last.
fn path() -> impl Strategy<Value = (Vector3<f64>, Vec<Vector3<f64>>)> {
    let v =
        |max: f64| (-max..max, -max..max, -max..max).prop_map(|(x, y, z)| Vector3::new(x, y, z));
    (v(100.0), prop::collection::vec(v(23.0), 1..12)).prop_map(|(start, steps)| {
        let mut p = start;
        let targets = steps
            .into_iter()
            .map(|d| {
                p += d;
                p
            })
            .collect();
        (start, targets)
    })
}

proptest! {
    /// The reference is the ideal walker: the fewest `STEP`-mm steps from
    /// the previous target after which the distance left is at most r_th.
    #[test]
    fn the_reference_is_the_ideal_walker_from_each_previous_target(
        (start, targets) in path(),
        r_th in 0.5f64..5.0,
    ) {
        let mut expected = 0;
        let mut prev = start;
        for t in &targets {
            let d = (t - prev).norm();
            let mut k = 0u64;
            while d - k as f64 * STEP > r_th {
                k += 1;
            }
            expected += k;
            prev = *t;
        }
        let n = targets.len();
        prop_assert_eq!(reference_control_periods(start, &targets, n, r_th, STEP), expected);
    }
}

#[test]
fn the_reference_is_not_a_bound_a_period_may_move_more_than_the_step() {
    // Eq. 19 tolerates a deviation of a epsilon_max = 3 x 1.5 = 4.5 mm from a
    // 3 mm desired step, so a period of an inaccurate J-hat may move the tool
    // 4 mm without a re-estimation. A walker that does so, straight at each
    // target until within r_th = 3 mm, beats the reference on a line of
    // targets 10 mm apart: 12 periods for five targets, where the reference
    // counts ceil(7 / 3) = 3 for each.
    let start = Vector3::zeros();
    let targets: Vec<Vector3<f64>> = (1..=5)
        .map(|k| Vector3::new(10.0 * k as f64, 0.0, 0.0))
        .collect();
    let reference = reference_control_periods(start, &targets, 5, 3.0, STEP);
    assert_eq!(reference, 15);
    let mut x = start;
    let mut used = 0;
    for t in &targets {
        while (t - x).norm() >= 3.0 {
            let d = t - x;
            x += d * (4.0f64.min(d.norm()) / d.norm());
            used += 1;
        }
    }
    assert_eq!(used, 12);
    assert!(used < reference);
}
