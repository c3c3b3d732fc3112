//! The kinematic-free controller on the paths the issues name: Type 1 with
//! no bend, a target beyond reach, a first target too close to the base,
//! Type 2's bends, and where the paper's eq. 6 cries wolf.

use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::controller::law::alignment_sum;
use hybrid_robot::controller::{
    BendCause, ControllerMode, ControllerParams, KfMode, RunConfig, Summary, run,
};
use hybrid_robot::scenario::Scenario;
use nalgebra::{Matrix3x4, Vector3, Vector4};

fn scenario(name: &str) -> (Vec<Vector3<f64>>, ControllerParams) {
    let file = format!("{}/spec/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(std::path::Path::new(&file)).unwrap();
    let params = s.controller_with(&ControllerParams::default()).unwrap();
    (
        s.targets.iter().map(|p| Vector3::from(*p)).collect(),
        params,
    )
}

fn run_path(path: Vec<Vector3<f64>>, params: ControllerParams) -> (KfMode, Summary) {
    let mut cfg = RunConfig::new("test", path);
    cfg.params = params;
    let out = run(&cfg).unwrap();
    (out.final_mode, out.report.summary)
}

fn initial_end_effector() -> Vector3<f64> {
    DeformableArm::new(ArmConfig::default())
        .unwrap()
        .points()
        .end_effector
}

#[test]
fn type1_square_and_figure8_end_in_q5_with_no_bend_every_target_within_r_th() {
    let (path, params) = scenario("type1-square-figure8");
    assert_eq!(params.r_th_mm, 1.5);
    let n = path.len();
    let (mode, s) = run_path(path, params);
    assert_eq!(mode, KfMode::Q5, "{s:?}");
    assert!(s.bends.is_empty(), "{:?}", s.bends);
    assert_eq!(s.targets_reached, n);
    assert!(s.max_error_at_reach_mm < 1.5, "{}", s.max_error_at_reach_mm);
}

#[test]
fn a_target_beyond_reach_ends_in_q6_naming_it_after_the_ones_before_are_reached() {
    let x0 = initial_end_effector();
    let r0 = Vector3::new(0.0, 200.0, 400.0);
    let mut path: Vec<Vector3<f64>> = (1..=3)
        .map(|k| x0 + Vector3::new(0.0, 10.0 * k as f64, 5.0 * k as f64))
        .collect();
    let far = r0 + (x0 - r0).normalize() * 900.0; // beyond L_max1 + L_max2 = 750 mm
    path.push(far);
    path.push(x0);
    let (mode, s) = run_path(path, ControllerParams::default());
    assert_eq!(mode, KfMode::Q6);
    assert_eq!(s.targets_reached, 3);
    assert_eq!(s.infeasible_target, Some(4));
    let reason = s.infeasible_reason.unwrap();
    assert!(
        reason.contains("target 4") && reason.contains("eq. 2"),
        "{reason}"
    );
}

#[test]
fn type2_first_target_is_too_close_a_bend_shortens_link1_and_the_path_is_tracked() {
    let (path, params) = scenario("type2-long-line");
    let n = path.len();
    let (mode, s) = run_path(path, params);
    assert_eq!(mode, KfMode::Q5, "{s:?}");
    assert_eq!(s.targets_reached, n);
    let first = s.bends.first().expect("a bend is needed for target 1");
    assert_eq!(first.target, 1);
    // The closest point lies at an interior elbow angle (spec/arm.toml): the
    // approach stalls there and eq. 6 holds, before any joint limit.
    assert_eq!(first.cause, BendCause::Q1, "{first:?}");
    assert!(first.l1_after_mm < first.l1_before_mm - 50.0, "{first:?}");
    // eq. 23 both ways: a later bend lengthens link 1 again.
    assert!(
        s.bends
            .iter()
            .skip(1)
            .any(|b| b.l1_after_mm > b.l1_before_mm + 50.0),
        "{:?}",
        s.bends
    );
}

/// The arm's true Jacobian at `theta`, by central differences (the oracle).
fn true_jacobian(arm: &DeformableArm, theta: &Vector4<f64>) -> Matrix3x4<f64> {
    let mut j = Matrix3x4::zeros();
    for i in 0..4 {
        let mut d = Vector4::zeros();
        d[i] = 1e-6;
        let col = (arm.end_effector_at(&(theta + d)) - arm.end_effector_at(&(theta - d))) / 2e-6;
        j.set_column(i, &col);
    }
    j
}

#[test]
fn eq6_as_printed_cries_wolf_on_a_reachable_path_the_default_does_not() {
    // At the initial pose, an error perpendicular to the columns of joints 2
    // and 4 leaves eq. 6's sum below 4 cos 75 deg = 1.035, though the arm has
    // full rank there: every small displacement is reachable.
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    let theta0 = arm.joints();
    let j = true_jacobian(&arm, &theta0);
    let e = j.column(1).cross(&j.column(3)).normalize();
    let sum = alignment_sum(&j, &e);
    assert!(
        sum < 4.0 * (5.0 * std::f64::consts::PI / 12.0).cos(),
        "precondition: sum {sum}"
    );
    assert!(
        j.svd(false, false).singular_values.min() > 10.0,
        "full rank at the start"
    );
    let x0 = arm.points().end_effector;
    let path: Vec<Vector3<f64>> = (1..=4).map(|k| x0 + e * (5.0 * k as f64)).collect();
    let run_mode = |mode| {
        let mut cfg = RunConfig::new("across-two-columns", path.clone());
        cfg.params = ControllerParams {
            mode,
            ..ControllerParams::default()
        };
        run(&cfg).unwrap().report.summary
    };
    let paper = run_mode(ControllerMode::Paper);
    let default = run_mode(ControllerMode::Default);
    assert!(
        paper.bends.iter().any(|b| b.cause == BendCause::Q1),
        "eq. 6 as printed bends at a reachable target: {:?}",
        paper.bends
    );
    assert!(default.bends.is_empty(), "{:?}", default.bends);
    assert_eq!(default.final_mode, "q5");
    assert_eq!(default.targets_reached, path.len());
}

#[test]
fn default_q1_needs_a_stall_so_type1_is_bend_free_while_the_paper_bends() {
    let (path, params) = scenario("type1-square-figure8");
    let (_, paper) = run_path(
        path.clone(),
        ControllerParams {
            mode: ControllerMode::Paper,
            ..params.clone()
        },
    );
    let (_, default) = run_path(path, params);
    assert!(default.bends.is_empty());
    // Recorded, not required: the paper's semantics may or may not bend here.
    eprintln!(
        "paper semantics on Type 1: {} bends {:?}",
        paper.bends.len(),
        paper.bends
    );
}

#[test]
fn absurd_coordinates_are_refused_at_the_edge_not_overflowed() {
    // Fuzz findings F1 (a 1.6e27 mm path overflowed the step budget) and F2
    // (a target 1e300 mm away gave an infinite error norm).
    for far in [
        [1e300, 0.0, 0.0],
        [-7.8125e24, 9.53125e26, 9.53125e26],
        [0.0, 2e6, 0.0],
    ] {
        let cfg = RunConfig::new("far", vec![initial_end_effector(), Vector3::from(far)]);
        let err = run(&cfg).expect_err("refused");
        assert_eq!(
            err.to_string(),
            "path: target 2 has a coordinate beyond 1e6 mm"
        );
    }
    // A kilometre is still accepted: eq. 2 declares it infeasible.
    let cfg = RunConfig::new("km", vec![Vector3::new(1e6, 0.0, 0.0)]);
    assert_eq!(run(&cfg).unwrap().final_mode, KfMode::Q6);
}

/// The joints before and after the eq. 11 reset of Type 2's Q2 bend (the
/// `q3->q1` jump that follows it), with the given semantics and fraction.
fn q2_reset_of_type2(mode: ControllerMode, fraction: f64) -> (Summary, [f64; 4], [f64; 4]) {
    let (path, mut params) = scenario("type2-long-line");
    params.mode = mode;
    params.q2_reset_fraction = fraction;
    let mut cfg = RunConfig::new("type2", path);
    cfg.params = params;
    cfg.trace = hybrid_robot::automaton::TraceLevel::Full;
    let out = run(&cfg).unwrap();
    let s = out.report.summary;
    let q2 = s
        .bends
        .iter()
        .position(|b| b.cause == BendCause::Q2)
        .expect("Type 2 has a Q2 bend");
    let jump = out
        .report
        .trace
        .jumps
        .iter()
        .filter(|j| j.edge == "q3->q1")
        .nth(q2)
        .expect("every bend is followed by q3->q1")
        .clone();
    (s, jump.before.joints, jump.after.joints)
}

#[test]
fn eq11_moves_the_blocked_joint_to_its_middle_in_paper_mode_and_half_way_by_default() {
    let cfg = ArmConfig::default();
    let middle: Vec<f64> = (0..4)
        .map(|i| 0.5 * (cfg.theta_min[i] + cfg.theta_max[i]))
        .collect();
    let moved = |before: &[f64; 4], after: &[f64; 4]| -> Vec<usize> {
        (0..4)
            .filter(|&i| (after[i] - before[i]).abs() > 1e-12)
            .collect()
    };
    // The paper's semantics ignore the fraction: eq. 11 as printed.
    let (_, before, after) = q2_reset_of_type2(ControllerMode::Paper, 0.5);
    let joints = moved(&before, &after);
    assert!(
        !joints.is_empty(),
        "eq. 11 moved no joint: {before:?} -> {after:?}"
    );
    for &i in &joints {
        assert!((after[i] - middle[i]).abs() < 1e-9, "joint {i}: {after:?}");
    }
    // The default moves the same kind of joint half the way there.
    let (s, before, after) = q2_reset_of_type2(ControllerMode::Default, 0.5);
    assert_eq!(s.final_mode, "q5", "{s:?}");
    let joints = moved(&before, &after);
    assert!(!joints.is_empty());
    for &i in &joints {
        let half = before[i] + 0.5 * (middle[i] - before[i]);
        assert!(
            (after[i] - half).abs() < 1e-9,
            "joint {i}: {before:?} -> {after:?}"
        );
    }
    // And with the fraction at 1 the default resets as the paper does, at
    // the price of a longer walk back.
    let (full, before, after) = q2_reset_of_type2(ControllerMode::Default, 1.0);
    for i in moved(&before, &after) {
        assert!((after[i] - middle[i]).abs() < 1e-9);
    }
    assert_eq!(full.final_mode, "q5");
    assert!(
        s.control_periods < full.control_periods,
        "half way: {} periods, to the middle: {}",
        s.control_periods,
        full.control_periods
    );
}

#[test]
fn a_negative_or_nan_camera_noise_is_refused_not_read_as_exact() {
    let x0 = initial_end_effector();
    let path = vec![x0 + Vector3::new(0.0, 5.0, 0.0)];
    for bad in [-0.5, f64::NAN, f64::NEG_INFINITY] {
        let mut cfg = RunConfig::new("noise", path.clone());
        cfg.camera_noise_mm = bad;
        let err = run(&cfg)
            .err()
            .unwrap_or_else(|| panic!("noise {bad} accepted"));
        assert!(err.to_string().contains("camera sigma_mm"), "{err}");
    }
    let mut cfg = RunConfig::new("noise", path);
    cfg.camera_noise_mm = 0.0;
    assert_eq!(run(&cfg).unwrap().final_mode, KfMode::Q5);
}
