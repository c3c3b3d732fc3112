//! Every input the fuzz targets found, replayed by `cargo test`.
//!
//! Each test pastes the reproducer a target printed on its crash (the
//! `Debug` text of its input, also printed by `cargo fuzz fmt TARGET
//! ARTIFACT`). Findings that are still open in code outside the fuzz
//! harness are `#[ignore]`d with the reason: run them with
//! `cargo test --test fuzz_regressions -- --ignored`, and drop the
//! `#[ignore]` with the fix.

use hybrid_robot::controller::{
    self, ControllerError, ControllerMode, ControllerParams, PayloadPlan,
};
use hybrid_robot_testkit::fuzzing::{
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

/// Replays a scenario case that must be refused; returns the message.
fn rejected(text: &str) -> String {
    match replay_scenario(ScenarioCase {
        text: text.to_string(),
    }) {
        ScenarioVerdict::Rejected(msg) => msg,
        other => panic!("{text:?} must be refused, got {other:?}"),
    }
}

/// The paper's parameters, as a reproducer spells them.
fn paper_defaults(mode: ControllerMode, phi_max_rad: f64, weights: [f64; 4]) -> ControllerParams {
    ControllerParams {
        mode,
        phi_max_rad,
        weights,
        ..ControllerParams::default()
    }
}

/// random_path, crash-8e379884777bef08b3eea05a47e902298cc4a9a6 (5 minutes
/// in): a path of about 1.6e27 mm overflows the proportional budget,
/// `(length / 0.5) as u64 * 4` in `RunConfig::default_limits`
/// (src/controller/mod.rs:321): "attempt to multiply with overflow" with
/// overflow checks; without them the budget wraps to a wrong small value.
#[test]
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
/// 2. the proportional budget of `RunConfig::default_limits` counts every
///    leg, also the leg to a target beyond reach that the run can only
///    declare infeasible: one target 1e12 mm out makes it 8e12 steps.
///
/// The fuzz harness caps runs at `HARNESS_MAX_STEPS`; this test asks that
/// the run ends by a guard, or that its declared budget stays within the cap.
/// Fixed in the controller: the budget pays for legs up to
/// `MAX_TRACKABLE_LEG_MM` only, and coordinates beyond 1e6 mm are refused at
/// the edge, so the far target is now the farthest one accepted.
#[test]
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
            [1e6, 0.0, 0.0],
        ],
        params,
        camera_noise_mm: 0.0,
        camera_seed: 0,
        payload: None,
    };
    replay_path(case.clone());
    let cfg = case.run_config();
    let out = controller::run(&cfg).unwrap();
    let declared = cfg.default_limits().max_steps;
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
fn f5_camera_noise_of_1e300_mm() {
    replay_scenario(ScenarioCase {
        text: "[path]\ntargets = [[-540, 200, 400]]\n[camera]\nnoise_sigma_mm = 1e300\n"
            .to_string(),
    });
}

/// Found by hand with F4: `sphere_radius_mm = 1e300` passes
/// `ArmConfig::validate` (positive, finite) and the arm's points are then
/// ~1e301 mm out: `error_mm = inf` in the trace.
#[test]
fn f6_spheres_of_1e300_mm() {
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

/// random_path, crash-b9ed852223f0b719aa4ac81b031d9632ddc58467 (the CI smoke
/// run, after F1-F2 were fixed): nine targets 7.1e11 mm out per axis made the
/// controller refuse the path, which the harness took for a failure. The
/// path builder now pulls coordinates onto `MAX_COORDINATE_MM`; the raw
/// path is refused at the edge with a one-line error.
#[test]
fn f4_coordinates_beyond_the_edge_are_refused_cleanly() {
    let mut targets = vec![[-710937500000.0, -710937500000.0, -710937500000.0]; 9];
    targets.push([0.0, 0.0, 0.0]);
    replay_path(PathCase {
        targets,
        params: ControllerParams::default(),
        camera_noise_mm: 0.0,
        camera_seed: 0,
        payload: None,
    });
}

/// scenario_file, crash-64caa82301770044e7d9a973f2fa12e8cc407afe: an empty
/// key (`''=1`) gave an error naming an empty field; it is now spelt `""`.
#[test]
fn f7_an_empty_key_is_named() {
    let msg = rejected("''=1");
    assert!(msg.starts_with("fuzz.toml:1: \"\": unknown key"), "{msg}");
}

/// scenario_file, crash-4170efefe735987f9e4afcdd917d8730bf8ecc88: a string
/// with a newline in it, quoted back by serde's "unknown variant" message,
/// split the error over two lines; control characters are now escaped.
#[test]
fn f8_a_newline_in_a_quoted_string_stays_escaped() {
    let msg = rejected("name = \"line\"\n[[path.generator]]\nshape = \"rr# n\\n\"\n");
    assert!(msg.contains("unknown variant `rr# n\\n`"), "{msg}");
    // The same through a key: `"a\nb" = 1`.
    let msg = rejected("\"a\\nb\" = 1\n");
    assert!(
        msg.starts_with("fuzz.toml:1: \"a\\nb\": unknown key"),
        "{msg}"
    );
}

/// scenario_file, after F8 was fixed: a key of one space (`' '=''`) was
/// named as a blank field. A key that is not a bare key is now named as
/// TOML quotes it: `" "`.
#[test]
fn f9_a_blank_key_is_named_quoted() {
    let msg = rejected("# Type , e in the\n' '=''");
    assert!(msg.starts_with("fuzz.toml:2: \" \": unknown key"), "{msg}");
}
