//! The paper's theorems as stated, checked against the simulated arm, and
//! what holds of them and what does not:
//!
//! - Theorem 1 ("each J_i is perpendicular to the error at the point closest
//!   to an unreachable target"): at targets beyond the outer reach and at
//!   targets inside the inner hole of the workspace (Type 2's first target),
//!   with the true Jacobian and with J-hat as the controller estimates it
//!   there; and that its premise (an interior closest point) holds on this
//!   arm at every seeded target in the hole: the elbow folds least inside
//!   its limits.
//! - Theorem 2 ("the distance decreases at a rate no slower than
//!   |a (1 - epsilon_max)|, where epsilon_max < 1"), on the paper's law
//!   (eq. 13's schedule, eq. 14 with its null-space term whole) and the
//!   paper's parameters: the paper's epsilon_max = 1.5 does not meet the
//!   premise, and runs show the distance growing in periods that eq. 19
//!   accepts; with the premise met (epsilon_max = 0.5) the law reaches the
//!   ball of radius a. The rate itself, in a period that eq. 19 accepts, is
//!   the triangle inequality and is not asserted.
//! - The use of eq. 6 as a test for unreachability (Q1): a reachable
//!   counterexample, found by a seeded search
//!   (`hybrid_robot_testkit::theorems`; the README prints it).

use hybrid_robot::arm::{ArmConfig, Camera, DeformableArm, LinkId, SphereAngles};
use hybrid_robot::controller::law::{alignment_sum, eq6_holds};
use hybrid_robot::controller::oracle::true_jacobian;
use hybrid_robot::controller::{ControllerMode, ControllerParams, KfState, Plant};

use hybrid_robot_testkit::theorems::{self, PHI_MAX, unit};
use nalgebra::{Matrix3x4, Vector3, Vector4};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::sync::Arc;

fn arm() -> DeformableArm {
    DeformableArm::new(ArmConfig::default()).unwrap()
}

/// The arm after Type 2's first bend: link 1 shortened to a uniform planar
/// arc of about 380 mm (what eq. 23 gives for target 1 with the default margin).
fn shortened_arm() -> DeformableArm {
    let mut a = arm();
    let n = a.config().link1.spheres;
    let beta = 0.115;
    a.bend_link(LinkId::Link1, vec![SphereAngles::new(0.0, beta, 0.0); n])
        .unwrap();
    a
}

/// The state of a controller of `params` with `arm` at `theta`, tracking `target`.
fn state_at(
    arm: &DeformableArm,
    theta: Vector4<f64>,
    target: Vector3<f64>,
    params: ControllerParams,
) -> KfState {
    let mut arm = arm.clone();
    arm.command(theta);
    KfState::new(
        Plant {
            arm,
            camera: Camera::exact(),
        },
        Arc::new(params),
        Arc::new(vec![target]),
        None,
    )
}

fn paper() -> ControllerParams {
    ControllerParams {
        mode: ControllerMode::Paper,
        ..ControllerParams::default()
    }
}

/// The point of the workspace closest to `target` (joint values within the
/// limits): Levenberg-Marquardt on `|target - fk(theta)|^2` projected onto
/// the joint box (a joint at a limit whose gradient points outward is held
/// there), from each of `starts`, run until the step vanishes; the best end.
/// The independent oracle of the closest point, not the controller. (A
/// damped pseudo-inverse with a fixed damping stalled at |cos| 0.01-0.03:
/// near the optimum of an unreachable target its step shrinks with the
/// gradient, so it never arrived.)
fn closest_point(
    arm: &DeformableArm,
    target: Vector3<f64>,
    starts: &[Vector4<f64>],
) -> Vector4<f64> {
    let cfg = arm.config();
    let lo = Vector4::from(cfg.theta_min);
    let hi = Vector4::from(cfg.theta_max);
    let cost = |t: &Vector4<f64>| (target - arm.end_effector_at(t)).norm_squared();
    let mut best = (f64::INFINITY, starts[0]);
    for &start in starts {
        let mut theta = start;
        let mut f = cost(&theta);
        let mut mu = 1e-3;
        'descent: for _ in 0..2000 {
            let j = true_jacobian(arm, &theta);
            let g = j.transpose() * (target - arm.end_effector_at(&theta));
            let held: Vec<bool> = (0..4)
                .map(|i| (theta[i] <= lo[i] && g[i] < 0.0) || (theta[i] >= hi[i] && g[i] > 0.0))
                .collect();
            let mut h = j.transpose() * j;
            let mut rhs = g;
            for i in 0..4 {
                if held[i] {
                    for k in 0..4 {
                        h[(i, k)] = 0.0;
                        h[(k, i)] = 0.0;
                    }
                    h[(i, i)] = 1.0;
                    rhs[i] = 0.0;
                }
            }
            loop {
                let mut a = h;
                for i in 0..4 {
                    a[(i, i)] += mu * h[(i, i)].max(1e-9);
                }
                let Some(step) = a.lu().solve(&rhs) else {
                    break 'descent;
                };
                let next = (theta + step).zip_zip_map(&lo, &hi, |t, l, h| t.clamp(l, h));
                let fn_ = cost(&next);
                if fn_ < f {
                    let moved = (next - theta).amax();
                    theta = next;
                    f = fn_;
                    mu = (mu / 3.0).max(1e-12);
                    if moved < 1e-13 {
                        break 'descent;
                    }
                    break;
                }
                mu *= 4.0;
                if mu > 1e12 {
                    break 'descent;
                }
            }
        }
        if f < best.0 {
            best = (f, theta);
        }
    }
    best.1
}

/// The largest `|cos|` of the angle between a column of `j` and `dx`. A
/// column shorter than a thousandth of the longest is skipped: its joint
/// does not move the end effector there (the base joint with the arm along
/// its axis), so it is perpendicular to every error, and the cosine of a
/// probed column of noise says nothing.
fn largest_cos(j: &Matrix3x4<f64>, dx: &Vector3<f64>) -> f64 {
    let longest = j.column_iter().map(|c| c.norm()).fold(0.0, f64::max);
    j.column_iter()
        .filter(|c| c.norm() > 1e-3 * longest)
        .map(|c| (c.dot(dx) / (c.norm() * dx.norm())).abs())
        .fold(0.0, f64::max)
}

/// Whether every joint is at least `margin` rad inside its limits.
fn interior(arm: &DeformableArm, theta: &Vector4<f64>, margin: f64) -> bool {
    let cfg = arm.config();
    (0..4).all(|i| theta[i] > cfg.theta_min[i] + margin && theta[i] < cfg.theta_max[i] - margin)
}

/// Theorem 1 at a closest point with interior joints: every column of the
/// true J is perpendicular to the error (to the optimiser's tolerance), every
/// column of J-hat as JEM estimates it there is as close to perpendicular as
/// its probe moves allow, and eq. 6 holds with both. Returns the largest `|cos|` with
/// J and with J-hat.
fn check_theorem1(
    arm: &DeformableArm,
    theta: Vector4<f64>,
    target: Vector3<f64>,
) -> Result<(f64, f64), TestCaseError> {
    let dx = target - arm.end_effector_at(&theta);
    prop_assert!(
        dx.norm() > 20.0,
        "the target is unreachable: {:.1} mm",
        dx.norm()
    );
    let j = true_jacobian(arm, &theta);
    let cos_true = largest_cos(&j, &dx);
    prop_assert!(
        cos_true < 1e-3,
        "true J: |cos| {cos_true} at joints {theta:?}"
    );
    prop_assert!(eq6_holds(&j, &dx, PHI_MAX));
    // J-hat as the controller has it there: four probe moves of 0.005 rad.
    let mut x = state_at(arm, theta, target, paper());
    x.jacobian_estimate();
    let dx_seen = target - x.seen().end_effector;
    let cos_hat = largest_cos(x.jacobian(), &dx_seen);
    // The probe moves leave the arm `shift` from the closest point, which
    // tilts the error the controller sees by up to shift / |dx|; moving the
    // four joints by 0.005 rad each in turn turns each column by at most
    // their sum, 0.02 rad (a forward difference adds half a move).
    let shift = (x.seen().end_effector - arm.end_effector_at(&theta)).norm();
    let allowed = shift / dx_seen.norm() + 0.02;
    prop_assert!(
        cos_hat < allowed,
        "J-hat: |cos| {cos_hat} (allowed {allowed}) at joints {theta:?}"
    );
    prop_assert!(x.q1(), "eq. 6 holds with J-hat");
    Ok((cos_true, cos_hat))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Theorem 1 beyond the outer reach, where the closest point has the arm
    /// stretched towards the target.
    #[test]
    fn theorem1_holds_beyond_the_outer_reach_with_j_and_with_j_hat(
        u in unit(), far in 850.0f64..1000.0,
    ) {
        let a = arm();
        let target = a.points().r0 + u * far;
        let theta = closest_point(&a, target, &[a.joints()]);
        prop_assume!(interior(&a, &theta, 0.05));
        check_theorem1(&a, theta, target)?;
    }

    /// Theorem 1 at the inner boundary: targets inside the hole of the
    /// workspace around the base, as Type 2's first target is, for the
    /// initial arm and for the arm with link 1 shortened by a bend.
    #[test]
    fn theorem1_holds_at_the_inner_boundary_with_j_and_with_j_hat(
        u in unit(), near in 60.0f64..180.0, shortened in any::<bool>(),
    ) {
        let a = if shortened { shortened_arm() } else { arm() };
        let target = a.points().r0 + u * near;
        let theta = closest_point(&a, target, &[a.joints()]);
        prop_assume!(interior(&a, &theta, 0.05));
        prop_assume!((target - a.end_effector_at(&theta)).norm() > 20.0);
        check_theorem1(&a, theta, target)?;
    }
}

#[test]
fn theorem1_at_type2s_first_target_the_closest_point_is_interior_and_eq6_holds() {
    // Type 2's x_tar1 = [-100, 200, 300], 141 mm from r0: inside the hole.
    let a = arm();
    let target = Vector3::new(-100.0, 200.0, 300.0);
    let theta = closest_point(&a, target, &[a.joints()]);
    assert!(interior(&a, &theta, 0.05), "{theta:?}");
    let (cos_true, cos_hat) = check_theorem1(&a, theta, target).unwrap();
    eprintln!("Type 2 target 1: largest |cos| {cos_true:.2e} with J, {cos_hat:.4} with J-hat");
}

#[test]
fn theorem1_holds_at_every_seeded_inner_target_limits_included() {
    // Theorem 1 assumes the closest point is interior; a joint held at a
    // limit need not be perpendicular to the error. On this arm the elbow
    // (the one joint whose limits, +-2.69 rad, are not a full turn) folds
    // least at 2.31 rad for targets in the inner hole, inside its limits,
    // and a joint that stops at +-pi or +-2 pi (a full turn, so no limit of
    // the workspace) is perpendicular as well: at 64 seeded targets in the
    // hole, every column of the true J is perpendicular to the error.
    let a = arm();
    let cfg = a.config().clone();
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[3; 32]),
    );
    let (mut tried, mut elbow_interior, mut at_turn) = (0, 0, 0);
    for _ in 0..64 {
        let u = unit().new_tree(&mut runner).unwrap().current();
        let near = (0.0f64..250.0).new_tree(&mut runner).unwrap().current();
        let target = a.points().r0 + u * near;
        let theta = closest_point(&a, target, &[a.joints()]);
        let dx = target - a.end_effector_at(&theta);
        if dx.norm() < 20.0 {
            continue;
        }
        tried += 1;
        let elbow = 2;
        if theta[elbow] > cfg.theta_min[elbow] + 0.05 && theta[elbow] < cfg.theta_max[elbow] - 0.05
        {
            elbow_interior += 1;
        }
        at_turn +=
            usize::from((0..4).any(|i| {
                theta[i] <= cfg.theta_min[i] + 1e-9 || theta[i] >= cfg.theta_max[i] - 1e-9
            }));
        let cos = largest_cos(&true_jacobian(&a, &theta), &dx);
        assert!(
            cos < 1e-3,
            "|cos| {cos} at joints {theta:?}, target {target:?}"
        );
    }
    assert!(tried >= 40, "{tried} unreachable targets of 64");
    assert_eq!(elbow_interior, tried, "the elbow is inside its limits");
    assert!(
        at_turn > 0,
        "some closest point stops a joint at a full turn"
    );
}

// ------------------------------------------------------------------ Theorem 2

/// What one DSM period of the paper's law did.
#[derive(Debug, Clone, Copy)]
struct Period {
    before: f64,
    after: f64,
    a: f64,
    epsilon: f64,
}

/// Drives the paper's law (eq. 13, eq. 14 whole, the SVD pseudo-inverse)
/// with `epsilon_max` from `theta` towards `target`, re-estimating J-hat
/// whenever eq. 19 fires, for at most `periods` DSM periods or until the end
/// effector is within the last step length `a` of the target (Theorem 2's
/// ball); returns every period.
fn drive(
    theta: Vector4<f64>,
    target: Vector3<f64>,
    epsilon_max: f64,
    periods: usize,
) -> Vec<Period> {
    let params = ControllerParams {
        epsilon_max,
        ..paper()
    };
    let mut x = state_at(&arm(), theta, target, params);
    x.jacobian_estimate();
    let mut out = Vec::new();
    for _ in 0..periods {
        let before = x.error_mm();
        x.differential_motion();
        let m = x.last_period().expect("a DSM period leaves its memory");
        let after = x.error_mm();
        out.push(Period {
            before,
            after,
            a: m.step_length,
            epsilon: m.epsilon,
        });
        if after <= m.step_length {
            break;
        }
        if x.jacobian_bad() {
            x.jacobian_estimate();
        }
    }
    out
}

/// Reachable targets 20-120 mm from a random interior start, seeded.
fn theorem2_cases(n: usize) -> Vec<(Vector4<f64>, Vector3<f64>)> {
    let a = arm();
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[2; 32]),
    );
    let joints = theorems::interior_joints();
    let mut out = Vec::new();
    while out.len() < n {
        let theta = joints.new_tree(&mut runner).unwrap().current();
        let u = unit().new_tree(&mut runner).unwrap().current();
        let d = (20.0f64..120.0).new_tree(&mut runner).unwrap().current();
        let target = a.end_effector_at(&theta) + u * d;
        let goal = closest_point(&a, target, &[theta]);
        if (target - a.end_effector_at(&goal)).norm() < 1e-3 && interior(&a, &theta, 0.05) {
            out.push((theta, target));
        }
    }
    out
}

#[test]
fn theorem2_the_papers_epsilon_max_misses_the_premise_and_eq19_accepts_periods_that_move_away() {
    let p = paper();
    assert!(
        p.epsilon_max >= 1.0,
        "the paper's epsilon_max = {}",
        p.epsilon_max
    );
    // With epsilon_max = 1.5 the guaranteed rate a (1 - epsilon_max) is
    // negative: eq. 19 accepts a period that moves the end effector up to
    // a / 2 away. Runs of the paper's law show such periods.
    let cases = theorem2_cases(24);
    let mut accepted_away = 0;
    let mut periods = 0;
    let mut reached = 0;
    for (theta, target) in &cases {
        let run = drive(*theta, *target, p.epsilon_max, 400);
        periods += run.len();
        reached += usize::from(run.last().is_some_and(|q| q.after <= q.a));
        accepted_away += run
            .iter()
            .filter(|q| q.after > q.before && q.epsilon <= q.a * p.epsilon_max)
            .count();
    }
    eprintln!(
        "paper's law, epsilon_max 1.5: {reached} of {} runs within a of the target, \
         {periods} periods, {accepted_away} periods moved away and were accepted by eq. 19",
        cases.len()
    );
    assert!(accepted_away > 0, "no accepted period moved away");
}

#[test]
fn theorem2_with_its_premise_met_the_papers_law_reaches_the_ball_of_radius_a() {
    // epsilon_max = 0.5 < 1: every period that eq. 19 accepts brings the end
    // effector at least a / 2 closer, and a fresh J-hat keeps the next period
    // accurate, so the law reaches the ball of radius a.
    let cases = theorem2_cases(24);
    let mut longest = 0;
    for (theta, target) in &cases {
        let run = drive(*theta, *target, 0.5, 2000);
        let last = run.last().unwrap();
        assert!(
            last.after <= last.a,
            "from {theta:?} to {target:?}: {:.2} mm left after {} periods",
            last.after,
            run.len()
        );
        longest = longest.max(run.len());
    }
    eprintln!(
        "epsilon_max 0.5: every run reached the ball of radius a, the longest in {longest} periods"
    );
}

// ------------------------------------------------------------------ eq. 6

#[test]
fn eq6_does_not_imply_unreachable_a_seeded_proptest_finds_a_reachable_counterexample() {
    // Property claimed by the use of eq. 6 as the unreachability test Q1:
    // "if eq. 6 holds for the error to a target, the target is unreachable".
    let c = theorems::eq6_counterexample().expect("a counterexample in the seeded search");
    eprintln!("{c}");
    let a = arm();
    let j = true_jacobian(&a, &c.joints);
    assert!(eq6_holds(&j, &c.error, PHI_MAX));
    assert!(c.sum < c.threshold);
    assert!((alignment_sum(&j, &c.error) - c.sum).abs() < 1e-12);
    let target = a.end_effector_at(&c.joints) + c.error;
    assert!(
        theorems::ik_reaches(&a, c.joints, target),
        "the counterexample is reachable"
    );
}
