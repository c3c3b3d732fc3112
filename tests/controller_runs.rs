//! The kinematic-free controller on the paper's two experiments and on the
//! paths that show its behaviour: Type 1 with no bend, a target beyond
//! reach, a first target too close to the base, Type 2's bends, where the
//! paper's eq. 6 cries wolf, what the paper's semantics (`mode = "paper"`)
//! really give, and that they use none of our additions.

use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::campaign::{self, CampaignSettings, PathKind, RunEnd, generate_path};
use hybrid_robot::controller::law::alignment_sum;
use hybrid_robot::controller::oracle::true_jacobian;
use hybrid_robot::controller::{
    BendCause, ControllerMode, ControllerParams, KfMode, RunConfig, Summary, run,
};
use hybrid_robot::scenario::Scenario;
use hybrid_robot_cli::app::{Status, run_status};
use nalgebra::Vector3;

fn scenario(name: &str) -> (Vec<Vector3<f64>>, ControllerParams) {
    let file = format!("{}/spec/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let cfg = Scenario::load(std::path::Path::new(&file))
        .unwrap()
        .run_config()
        .unwrap();
    (cfg.path, cfg.params)
}

fn paper(params: ControllerParams) -> ControllerParams {
    ControllerParams {
        mode: ControllerMode::Paper,
        ..params
    }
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
    // Target 1 lies 141 mm from r0, inside |L1 - L2| - T = 200 mm: the
    // default's shell test (a Q1) bends before the first control period.
    assert_eq!(first.cause, BendCause::Q1, "{first:?}");
    assert_eq!(first.period, 0, "{first:?}");
    assert!(first.l1_after_mm < first.l1_before_mm - 50.0, "{first:?}");
    // eq. 23 both ways: a later bend lengthens link 1 again.
    let longer = s
        .bends
        .iter()
        .skip(1)
        .find(|b| b.made && b.l1_after_mm > b.l1_before_mm + 10.0)
        .unwrap_or_else(|| panic!("no lengthening bend: {:?}", s.bends));
    assert!(s.bends.iter().all(|b| b.made), "{:?}", s.bends);
    // It stops at the least L1 that reaches its target with the spare, so
    // the tool lands near the target; eq. 23's largest L1 (a spare too
    // large to matter) throws it far past.
    let landing = |b: &hybrid_robot::controller::BendRecord, path: &[Vector3<f64>]| {
        (Vector3::from(b.end_effector_after) - path[b.target - 1]).norm()
    };
    let (path, mut params) = scenario("type2-long-line");
    assert!(landing(longer, &path) < 150.0, "{longer:?}");
    params.lengthen_spare_mm = 1e6;
    let (_, far) = run_path(path.clone(), params);
    let thrown = far
        .bends
        .iter()
        .find(|b| b.target == longer.target && b.l1_after_mm > b.l1_before_mm + 10.0)
        .unwrap_or_else(|| panic!("{:?}", far.bends));
    assert!(landing(thrown, &path) > 500.0, "{thrown:?}");
}

/// An eq. 23 result within `min_bend_change_mm` of the current L1 is a
/// visit of q3, not a bend: it is recorded as not made and L1 is kept.
#[test]
fn a_bend_that_changes_nothing_is_recorded_as_not_made() {
    let (path, mut params) = scenario("type2-long-line");
    params.lengthen_spare_mm = 1e6;
    let (mode, s) = run_path(path.clone(), params.clone());
    assert_eq!(mode, KfMode::Q5, "{s:?}");
    let unmade: Vec<_> = s.bends.iter().filter(|b| !b.made).collect();
    assert!(!unmade.is_empty(), "{:?}", s.bends);
    for b in &unmade {
        assert_eq!(b.l1_after_mm, b.l1_before_mm, "{b:?}");
        assert!(b.outcome.starts_with("not made"), "{b:?}");
    }
    // With no smallest change every visit of q3 bends, as in the paper.
    params.min_bend_change_mm = 0.0;
    let (_, all) = run_path(path, params);
    assert!(all.bends.iter().all(|b| b.made), "{:?}", all.bends);
    assert_eq!(all.bends.len(), s.bends.len());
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
    assert_eq!(default.final_mode, KfMode::Q5);
    assert_eq!(default.targets_reached, path.len());
}

#[test]
fn type1_with_the_papers_semantics_bends_once_needlessly_the_default_never() {
    let (path, params) = scenario("type1-square-figure8");
    let n = path.len();
    let (mode, p) = run_path(path.clone(), paper(params.clone()));
    assert_eq!(mode, KfMode::Q5, "{p:?}");
    assert_eq!(p.targets_reached, n);
    // Eq. 6 holds at a reachable target: a Q1 bend whose eq. 23 leaves L1
    // as it is (the target is well inside the cap), then tracking goes on.
    assert_eq!(p.bends.len(), 1, "{:?}", p.bends);
    let b = &p.bends[0];
    assert_eq!((b.target, b.cause), (13, BendCause::Q1), "{b:?}");
    assert!((b.l1_after_mm - b.l1_before_mm).abs() < 1e-6, "{b:?}");
    let (_, default) = run_path(path, params);
    assert!(default.bends.is_empty());
    assert!(default.control_periods < p.control_periods);
}

#[test]
fn type2_with_the_papers_semantics_tracks_every_target_after_three_bends() {
    // What the paper's method as printed gives on Type 2 with this arm: q5,
    // every target reached. Its first bend is caused by Q2 (a joint reaches
    // its limit while the arm approaches target 1, before eq. 6 holds), not
    // by Q1 as the paper reports; eq. 23 then shortens L1 to d + L2. A Q1
    // bend follows at target 1 that changes nothing (the cap is met), and
    // one at target 3 lengthens L1 again.
    let (path, params) = scenario("type2-long-line");
    let n = path.len();
    let (mode, s) = run_path(path, paper(params));
    assert_eq!(mode, KfMode::Q5, "{s:?}");
    assert_eq!(run_status(&s), Status::Ok);
    assert_eq!(s.targets_reached, n);
    let seq: Vec<(usize, BendCause)> = s.bends.iter().map(|b| (b.target, b.cause)).collect();
    assert_eq!(
        seq,
        [(1, BendCause::Q2), (1, BendCause::Q1), (3, BendCause::Q1)],
        "{:?}",
        s.bends
    );
    let [shorten, same, lengthen] = &s.bends[..] else {
        unreachable!()
    };
    assert!(shorten.l1_after_mm < shorten.l1_before_mm - 100.0);
    // Eq. 23 with no margin: L1 = d + L2 exactly (L2 as the camera measures
    // link 2, bent: 213.1 mm), to the optimiser's tolerance.
    let pts = DeformableArm::new(ArmConfig::default()).unwrap().points();
    let l2 = (pts.r4 - pts.r3).norm();
    let d1 = (Vector3::new(-100.0, 200.0, 300.0) - pts.r0).norm();
    assert!((shorten.l1_after_mm - (d1 + l2)).abs() < 0.5, "{shorten:?}");
    assert!((same.l1_after_mm - same.l1_before_mm).abs() < 1e-6);
    assert!(lengthen.l1_after_mm > lengthen.l1_before_mm + 20.0);
}

#[test]
fn the_papers_semantics_use_none_of_our_additions() {
    // Every parameter of an addition of ours, set far from its default:
    // the paper's semantics must give the very same run.
    let (path, params) = scenario("type2-long-line");
    let as_printed = run_path(path.clone(), paper(params.clone())).1;
    let changed = ControllerParams {
        bend_margin_mm: 60.0,
        centring_max_rad: 1e-6,
        max_step_mm: 0.7,
        lookahead_margin_mm: 2.0,
        plan_horizon: 9,
        min_bend_change_mm: 400.0,
        lengthen_spare_mm: 0.0,
        shell_test: false,
        stall_periods: 40,
        stall_progress_mm: 4.0,
        broyden_min_motion_rad: 1e-9,
        damping: 40.0,
        damping_threshold: 0.4,
        q2_reset_fraction: 0.1,
        ..paper(params)
    };
    let mut other = run_path(path, changed).1;
    other.wall_time_ms = as_printed.wall_time_ms;
    assert_eq!(other, as_printed);
}

#[test]
fn with_the_bend_bound_a_target_whose_bends_are_spent_is_approached_by_dsm_alone_and_as_printed_it_bends_until_the_jump_budget()
 {
    // A needs-bend path of the seed-0 campaign on which eq. 6 keeps holding
    // after the bends at target 16: the paper's law has no way into q6 but
    // eq. 2, so with the bend bound, once the target's three bends are spent (bends_left
    // = 0, eqs. 8 and 9 ask for one left) DSM goes on, and here it reaches
    // the target and the rest of the path.
    let settings = CampaignSettings {
        controllers: vec![ControllerMode::PaperBounded],
        ..CampaignSettings::default()
    };
    let r = campaign::replay(
        &settings,
        PathKind::NeedsBend,
        10506952677850197696,
        ControllerMode::PaperBounded,
    )
    .unwrap();
    let s = &r.outcome.report.summary;
    assert_eq!(
        r.result.end,
        RunEnd::Terminal(KfMode::Q5),
        "{}",
        s.termination
    );
    assert_eq!(run_status(s), Status::Ok);
    assert_eq!(s.infeasible_target, None);
    let at_16 = s.bends.iter().filter(|b| b.target == 16).count();
    assert_eq!(
        at_16 as u32,
        ControllerParams::default().max_bends_per_target
    );
    // No target bends more than its allowance.
    for t in 1..=20 {
        assert!(s.bends.iter().filter(|b| b.target == t).count() <= 3);
    }
    // The paper as printed, which has no bend bound, bends at target 16
    // again and again (each bend leaves L1 as it is and eq. 6 holding) until
    // the executor's jump budget stops it, short of the path's end.
    let printed = campaign::replay(
        &settings,
        PathKind::NeedsBend,
        10506952677850197696,
        ControllerMode::Paper,
    )
    .unwrap();
    let p = &printed.outcome.report.summary;
    assert!(
        matches!(printed.result.end, RunEnd::JumpBudget(_)),
        "{:?}",
        printed.result.end
    );
    assert!(p.targets_reached < 20, "{}", p.targets_reached);
    let printed_at_16 = p.bends.iter().filter(|b| b.target == 16).count();
    assert!(printed_at_16 > 1000, "{printed_at_16} bends at target 16");
    // The default tracks the same path.
    let d = campaign::replay(
        &settings,
        PathKind::NeedsBend,
        10506952677850197696,
        ControllerMode::Default,
    )
    .unwrap();
    assert_eq!(d.result.final_mode, KfMode::Q5);
}

#[test]
fn eq8s_q2_branch_never_fires_every_bend_entered_from_q1_is_caused_by_q1() {
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    let settings = CampaignSettings {
        targets: 12,
        seed: 5,
        ..CampaignSettings::default()
    };
    let mut from_q1 = 0;
    for i in 0..24 {
        let path = generate_path(&arm, settings.seed, i, settings.targets);
        for mode in ControllerMode::ALL {
            let r = campaign::replay(&settings, path.kind, path.seed, mode).unwrap();
            let report = &r.outcome.report;
            let mut bends = report.summary.bends.iter();
            for j in &report.trace.jumps {
                if j.to == KfMode::Q3 {
                    let b = bends.next().expect("every entry of q3 bends");
                    if j.from == KfMode::Q1 {
                        from_q1 += 1;
                        assert_eq!(b.cause, BendCause::Q1, "{mode} on path {i}: {b:?}");
                    }
                }
            }
        }
    }
    assert!(from_q1 > 10, "q1 -> q3 taken {from_q1} times");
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
    // With eq. 23's largest L1 for lengthening (the paper's), the default's
    // bend at target 19 is followed by a Q2 visit of q3.
    params.lengthen_spare_mm = 1e6;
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
    assert_eq!(s.final_mode, KfMode::Q5, "{s:?}");
    let joints = moved(&before, &after);
    assert!(!joints.is_empty());
    for &i in &joints {
        let half = before[i] + 0.5 * (middle[i] - before[i]);
        assert!(
            (after[i] - half).abs() < 1e-9,
            "joint {i}: {before:?} -> {after:?}"
        );
    }
    // And with the fraction at 1 the default resets as the paper does.
    let (full, before, after) = q2_reset_of_type2(ControllerMode::Default, 1.0);
    for i in moved(&before, &after) {
        assert!((after[i] - middle[i]).abs() < 1e-9);
    }
    assert_eq!(full.final_mode, KfMode::Q5);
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
