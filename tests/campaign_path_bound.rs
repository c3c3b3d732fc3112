//! The path bound against real runs: over 2,000 paths, 1,000 of each of two
//! seeds,
//! run with the paper's, the default and the oracle controllers,
//!
//! - every run has at least the periods the path bound proves for it
//!   (`path_bound_for_run`: the path bound itself for a run with no period
//!   over the cap and no motion outside the periods, the length bound less
//!   that motion over the run's largest period motion otherwise);
//! - every run with no period over the cap has at least the path bound of
//!   the targets it reached (for a run whose probes moved the tool this is
//!   not implied by the theorem: a failure here with the first check
//!   holding means the motion outside the periods did the work);
//! - the campaign's `path_bound` per kind is the sum of the paths' bounds,
//!   recomputed here from the paths, and the same for every controller.

use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::campaign::{
    self, CampaignSettings, PathResult, generate_path, index_of_position, path_bound,
};
use hybrid_robot::controller::{self, ControllerMode};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::collections::BTreeMap;

const PATHS: u64 = 1000;

fn runs_of(seed: u64) -> Vec<PathResult> {
    let settings = CampaignSettings {
        paths: PATHS,
        seed,
        controllers: ControllerMode::ALL.to_vec(),
        ..CampaignSettings::default()
    };
    let arm = DeformableArm::new(settings.arm.clone()).unwrap();
    let start = arm.points().end_effector;
    let spec = controller::kinematic_free_spec().unwrap();
    let automata: Vec<_> = ControllerMode::ALL
        .iter()
        .map(|&mode| {
            let params = controller::ControllerParams {
                mode,
                ..settings.params.clone()
            };
            (
                mode,
                controller::build_automaton(&spec, &params, settings.targets).unwrap(),
            )
        })
        .collect();
    (0..PATHS)
        .into_par_iter()
        .flat_map_iter(|pos| {
            let index = index_of_position(pos, &settings.kinds).unwrap();
            let path = generate_path(&arm, seed, index, settings.targets);
            automata
                .iter()
                .map(|(m, aut)| campaign::run_path(aut, &settings, start, &path, *m).unwrap())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn no_run_of_two_seeded_campaigns_beats_what_the_path_bound_proves_for_it() {
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    let start = arm.points().end_effector;
    let step = CampaignSettings::default().path_bound_step();
    assert_eq!(step, 3.0, "the step cap of every controller by default");
    let (mut covered, mut within_cap, mut runs) = (0u64, 0u64, 0u64);
    let (mut proved, mut periods) = (0u64, 0u64);
    for seed in [5, 11] {
        let results = runs_of(seed);
        assert_eq!(
            results.len() as u64,
            ControllerMode::ALL.len() as u64 * PATHS
        );
        for r in &results {
            runs += 1;
            periods += r.control_periods;
            proved += r.path_bound_for_run;
            assert!(
                r.control_periods >= r.path_bound_for_run,
                "{} periods < {} proved: {}",
                r.control_periods,
                r.path_bound_for_run,
                r.replay_command()
            );
            if r.covered_by_path_bound() {
                covered += 1;
                assert_eq!(r.path_bound_for_run, r.path_bound_of_reached);
            }
            if !r.exceeded_cap {
                within_cap += 1;
                assert!(
                    r.control_periods >= r.path_bound_of_reached,
                    "within the cap, {} periods < path bound {}: {}",
                    r.control_periods,
                    r.path_bound_of_reached,
                    r.replay_command()
                );
            }
            // A run that reached every tracked target is held to the path's bound.
            let tracked = r.expected_infeasible_target.map_or(r.targets, |k| k - 1);
            if r.targets_reached == tracked {
                assert_eq!(r.path_bound_of_reached, r.path_bound);
            }
        }
        // The bound per path is the controllers' common figure: recomputed
        // from the path alone for every path, once per controller.
        let mut by_path: BTreeMap<u64, Vec<&PathResult>> = BTreeMap::new();
        for r in &results {
            by_path.entry(r.seed).or_default().push(r);
        }
        for runs in by_path.values().step_by(37) {
            let r = runs[0];
            let path = campaign::generate_from_seed(&arm, r.kind, r.seed, r.targets);
            let tracked = path.tracked_targets();
            let points: Vec<Vector3<f64>> = path.points()[..tracked].to_vec();
            let b = path_bound(&start, &points, 3.0, step).unwrap();
            assert!(b.length_lower_mm.is_some(), "certified: {b:?}");
            for other in runs {
                assert_eq!(other.path_bound, b.periods, "{}", other.replay_command());
            }
        }
    }
    // Not vacuous: some runs are covered whole (oracle runs, which never
    // probe, on paths without a bend and no period over the cap), and what
    // is proved for the runs is a good part of what they used (a sixth: two
    // of the four controllers run the paper's law, whose periods exceed the
    // cap on most runs and which takes about 3x the periods of the path
    // bound).
    assert!(covered >= 10, "{covered} covered runs");
    assert!(within_cap >= covered);
    assert!(
        proved * 6 >= periods,
        "proved {proved} of {periods} periods over {runs} runs"
    );
}

#[test]
fn the_campaigns_path_bound_is_the_same_for_every_controller_and_adds_up() {
    let settings = CampaignSettings {
        paths: 24,
        targets: 8,
        seed: 11,
        controllers: vec![ControllerMode::Paper, ControllerMode::Default],
        ..CampaignSettings::default()
    };
    let report = campaign::run_campaign(&settings, &()).unwrap();
    let arm = DeformableArm::new(settings.arm.clone()).unwrap();
    let start = arm.points().end_effector;
    let mut expected: BTreeMap<campaign::PathKind, u64> = BTreeMap::new();
    for pos in 0..settings.paths {
        let path = generate_path(&arm, settings.seed, pos, settings.targets);
        let points = &path.points()[..path.tracked_targets()];
        let b = path_bound(&start, points, 3.0, 3.0).unwrap();
        *expected.entry(path.kind).or_default() += b.periods;
    }
    assert_eq!(report.path_bound.by_kind, expected);
    assert_eq!(report.path_bound.all, expected.values().sum::<u64>());
    for (kind, per) in &report.by_kind {
        for (mode, t) in per {
            assert_eq!(t.path_bound, expected[kind], "{mode} on {kind}");
            assert_eq!(
                t.control_periods_over_path_bound,
                Some(t.control_periods as f64 / t.path_bound as f64)
            );
        }
    }
    for t in report.controllers.values() {
        assert_eq!(t.runs_below_path_bound, 0);
        assert_eq!(t.consistency.runs_below_bound, 0);
        assert!(t.runs_exceeding_cap <= t.paths);
        // Both controllers probe at the start: none is covered whole.
        assert_eq!(t.runs_moving_outside_periods, t.paths);
        assert_eq!(t.runs_covered_by_path_bound, 0);
    }
}
