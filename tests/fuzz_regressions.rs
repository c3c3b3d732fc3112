//! Every input the fuzz targets found, replayed by `cargo test` (issue 7).
//!
//! Each test pastes the reproducer a target printed on its crash (the
//! `Debug` text of its input, also printed by `cargo fuzz fmt TARGET
//! ARTIFACT`). Findings that are still open in code outside the fuzz
//! harness are `#[ignore]`d with the reason: run them with
//! `cargo test --test fuzz_regressions -- --ignored`, and drop the
//! `#[ignore]` with the fix.

use hybrid_robot::bend::BendSettings;
use hybrid_robot::controller::{
    self, ControllerError, ControllerMode, ControllerParams, PayloadPlan,
};
use hybrid_robot::fuzzing::{
    HARNESS_MAX_STEPS, PathCase, ScenarioCase, ScenarioVerdict, check_random_path,
    check_scenario_text,
};

/// Replays a path case: the run passes every check of the `random_path`
/// target, or the controller refuses the path at the edge with a clean
/// error (one way to fix a finding about absurd coordinates).
fn replay_path(case: PathCase) {
    if let Err(ControllerError::Path(msg)) = controller::run(&case.run_config()) {
        assert!(!msg.is_empty() && !msg.contains('\n'), "{msg:?}");
        return;
    }
    if let Err(e) = check_random_path(&case) {
        panic!("{e}\n{case:?}");
    }
}

/// Replays a scenario case: a clean error or a valid run.
fn replay_scenario(case: ScenarioCase) -> ScenarioVerdict {
    check_scenario_text(&case.text).unwrap_or_else(|e| panic!("{e}\n{case:?}"))
}

/// The paper's parameters, as a reproducer spells them.
fn paper_defaults(mode: ControllerMode, phi_max_rad: f64, weights: [f64; 4]) -> ControllerParams {
    ControllerParams {
        mode,
        r_th_mm: 3.0,
        epsilon_max: 1.5,
        phi_max_rad,
        weights,
        lambda: 2.0,
        probe_rad: 0.005,
        step_far_mm: 3.0,
        step_mid_mm: 1.0,
        step_near_mm: 0.5,
        max_step_mm: 3.0,
        bend_margin_mm: 10.0,
        max_bends_per_target: 3,
        max_estimations_per_target: 25,
        stall_periods: 5,
        stall_progress_mm: 0.5,
        centring_max_rad: 0.002,
        broyden_min_motion_rad: 0.0001,
        damping: 5.0,
        damping_threshold: 0.001,
        bend: BendSettings {
            tolerance_mm: 0.01,
            max_iterations: 100,
            trust_region_rad: 0.1,
            min_trust_region_rad: 1e-7,
            shape_change_weight: 1.0,
        },
    }
}

/// random_path, crash-8e379884777bef08b3eea05a47e902298cc4a9a6 (5 minutes
/// in): a path of about 1.6e27 mm overflows the proportional budget,
/// `(length / 0.5) as u64 * 4` in `RunConfig::default_budget`
/// (src/controller/mod.rs:321): "attempt to multiply with overflow" with
/// overflow checks; without them the budget wraps to a wrong small value.
#[test]
#[ignore = "open finding F1 in src/controller (RunConfig::default_budget overflows on paths longer than ~2e18 mm)"]
fn f1_budget_of_an_absurdly_long_path() {
    replay_path(PathCase {
        targets: vec![
            [-852.6316857408418, 202.6, 197.32288694035714],
            [850.606057144609, 1050.6060571446092, 1216.1220278009087],
            [-7.8125e24, 9.53125e26, 9.53125e26],
        ],
        params: paper_defaults(
            ControllerMode::Default,
            0.46430075532158394,
            [7.098039215686275, 0.0, 2.0, 1.0],
        ),
        camera_noise_mm: 0.0,
        camera_seed: 0,
        payload: None,
    });
}

/// random_path with `RawPiece::Huge` up to 1e308 (found together with F1):
/// a target 1e300 mm away is finite and accepted, the run ends in q6 as it
/// should, but `|x_tar - x_cur|` overflows: `error_mm = inf` in the trace.
#[test]
#[ignore = "open finding F2 in src/controller (a target beyond ~1.3e154 mm gives error_mm = inf in the report)"]
fn f2_target_at_1e300_mm() {
    replay_path(PathCase {
        targets: vec![[1e300, 0.0, 0.0]],
        params: ControllerParams::default(),
        camera_noise_mm: 0.0,
        camera_seed: 0,
        payload: None,
    });
}

/// random_path, oom-59c1fa8009b6c344412232195995b073846d5068 (an
/// out-of-memory after 4 minutes, when the harness still ran the declared
/// budget uncapped), reduced by hand to its two causes:
///
/// 1. a valid parameter set under which no guard out of q2 ever holds while
///    the end effector circles target 1 at 7.4 mm (paper mode with
///    `step_mid_mm` = 8.1 mm, longer than the 5-10 mm band of eq. 13 it
///    serves): only the step budget ends the run (1.6 % of the seeded runs
///    of `tests/random_paths.rs` end so);
/// 2. the proportional budget of `RunConfig::default_budget` counts every
///    leg, also the leg to a target beyond reach that the run can only
///    declare infeasible: one target 1e12 mm out makes it 8e12 steps.
///
/// The fuzz harness caps runs at `HARNESS_MAX_STEPS`; this test asks that
/// the run ends by a guard, or that its declared budget stays within the cap.
#[test]
#[ignore = "open finding F3 in src/controller (a DSM livelock under valid parameters, and a budget counting legs beyond reach)"]
fn f3_livelock_in_dsm_under_an_astronomic_budget() {
    let mut params = paper_defaults(
        ControllerMode::Paper,
        1.3010344600592783,
        [1.0, 1.0, 2.0, 1.0],
    );
    params.epsilon_max = 2.8188926414636652;
    params.lambda = 16.806441534387137;
    params.step_mid_mm = 8.085081178066291;
    params.step_near_mm = 1.6354634222925366;
    params.max_step_mm = 1.2789651729776539;
    params.bend_margin_mm = 6.588756513551653;
    params.max_bends_per_target = 2;
    params.damping_threshold = 0.009227009989050206;
    let case = PathCase {
        targets: vec![
            [-219.96306440023645, 30.149375017951172, 140.93509398348704],
            [1e12, 0.0, 0.0],
        ],
        params,
        camera_noise_mm: 0.0,
        camera_seed: 0,
        payload: None,
    };
    replay_path(case.clone());
    let cfg = case.run_config();
    let out = controller::run(&cfg).unwrap();
    let declared = cfg.default_budget().max_steps;
    assert!(
        out.termination.is_terminal() || declared <= HARNESS_MAX_STEPS,
        "{:?} after {} periods at {:.1} mm from target 1; the declared budget is {declared} steps",
        out.termination,
        out.report.summary.control_periods,
        out.report
            .trace
            .steps
            .last()
            .map_or(f64::NAN, |s| s.error_mm),
    );
}

/// Found by hand while writing `scenario_file` (its generator has since
/// learnt huge finite values; 20 minutes of fuzzing have not reached this
/// combination yet): `noise_sigma_mm = 1e300` passes the scenario's check
/// (finite, not negative) and the camera's, and every measurement is then
/// ~1e300 mm off: `error_mm = inf` in the trace.
#[test]
#[ignore = "open finding F4 in src/scenario.rs / src/arm/camera.rs (no upper bound on the camera noise)"]
fn f4_camera_noise_of_1e300_mm() {
    replay_scenario(ScenarioCase {
        text: "[path]\ntargets = [[-540, 200, 400]]\n[camera]\nnoise_sigma_mm = 1e300\n"
            .to_string(),
    });
}

/// Found by hand with F4: `sphere_radius_mm = 1e300` passes
/// `ArmConfig::validate` (positive, finite) and the arm's points are then
/// ~1e301 mm out: `error_mm = inf` in the trace.
#[test]
#[ignore = "open finding F5 in src/arm/config.rs (no upper bound on sizes such as sphere_radius_mm)"]
fn f5_spheres_of_1e300_mm() {
    replay_scenario(ScenarioCase {
        text: "[path]\ntargets = [[-540, 200, 400]]\n[arm]\nsphere_radius_mm = 1e300\n".to_string(),
    });
}

/// The two shipped scenarios, the seeds of `scenario_file`.
#[test]
fn shipped_scenarios_run() {
    for (text, mode) in [
        (include_str!("../spec/scenarios/type2-long-line.toml"), "q5"),
        (
            include_str!("../spec/scenarios/type1-square-figure8.toml"),
            "q5",
        ),
    ] {
        let case = ScenarioCase {
            text: text.to_string(),
        };
        assert_eq!(replay_scenario(case), ScenarioVerdict::Ran(mode.into()));
    }
}

/// A payload plan from the start of a one-target path, as the fuzzer
/// writes it (keeps the reproducer format compiling).
#[test]
fn payload_from_the_first_target() {
    replay_path(PathCase {
        targets: vec![[-538.3716857408418, 210.0, 387.51288694035713]],
        params: paper_defaults(
            ControllerMode::Paper,
            1.3089969389957472,
            [1.0, 1.0, 2.0, 1.0],
        ),
        camera_noise_mm: 0.2,
        camera_seed: 7,
        payload: Some(PayloadPlan {
            kg: 2.0,
            from_target: 1,
        }),
    });
}
