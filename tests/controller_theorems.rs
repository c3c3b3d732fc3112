//! The paper's own claims, checked as properties against the simulated arm:
//! Theorem 1, Theorem 2, and the claim behind eq. 6 that it detects
//! unreachable targets (false: proptest finds a reachable counterexample).

use hybrid_robot::arm::{ArmConfig, Camera, DeformableArm};
use hybrid_robot::controller::law::{alignment_sum, eq6_holds};
use hybrid_robot::controller::{ControllerParams, KfState, Plant};

use nalgebra::{Matrix3x4, Vector3, Vector4};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestError, TestRunner};
use std::sync::Arc;

const PHI_MAX: f64 = 5.0 * std::f64::consts::PI / 12.0;

/// The arm's true Jacobian by central differences (the oracle).
fn true_jacobian(arm: &DeformableArm, theta: &Vector4<f64>) -> Matrix3x4<f64> {
    let mut j = Matrix3x4::zeros();
    for i in 0..4 {
        let mut d = Vector4::zeros();
        d[i] = 1e-6;
        j.set_column(
            i,
            &((arm.end_effector_at(&(theta + d)) - arm.end_effector_at(&(theta - d))) / 2e-6),
        );
    }
    j
}

fn state_at(theta: Vector4<f64>, target: Vector3<f64>) -> KfState {
    let mut arm = DeformableArm::new(ArmConfig::default()).unwrap();
    arm.command(theta);
    KfState::new(
        Plant {
            arm,
            camera: Camera::exact(),
        },
        Arc::new(ControllerParams::default()),
        Arc::new(vec![target]),
        None,
    )
}

/// Damped least squares from `theta` towards `target`, within the limits:
/// an independent check that a target is reachable.
fn ik_reaches(arm: &DeformableArm, mut theta: Vector4<f64>, target: Vector3<f64>) -> bool {
    let cfg = arm.config();
    for _ in 0..400 {
        let err = target - arm.end_effector_at(&theta);
        if err.norm() < 1e-3 {
            return true;
        }
        let j = true_jacobian(arm, &theta);
        let jjt = j * j.transpose() + nalgebra::Matrix3::identity() * 1.0;
        let step = j.transpose() * jjt.try_inverse().unwrap() * err;
        theta += step;
        for i in 0..4 {
            if theta[i] <= cfg.theta_min[i] || theta[i] >= cfg.theta_max[i] {
                return false;
            }
        }
    }
    false
}

fn interior_joints() -> impl Strategy<Value = Vector4<f64>> {
    (-1.5f64..1.5, -1.2f64..0.6, 0.6f64..2.2, -2.0f64..2.0)
        .prop_map(|(a, b, c, d)| Vector4::new(a, b, c, d))
}

fn unit() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-1.0f64..1.0)
        .prop_filter("not tiny", |v| Vector3::from(*v).norm() > 0.2)
        .prop_map(|v| Vector3::from(v).normalize())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Theorem 1: at the point of the workspace closest to an unreachable
    /// target every column of J is perpendicular to the error, so each
    /// passes eq. 6's per-column test |cos(J_i, dx)| < cos(phi_max) and eq. 6
    /// holds. Targets beyond the outer reach, whose closest point lies inside
    /// the joint limits; the closest point is found by damped least squares
    /// run to convergence (the oracle), not by the controller.
    #[test]
    fn theorem1_columns_are_perpendicular_at_the_closest_point_to_an_unreachable_target(
        theta in interior_joints(), u in unit(), far in 850.0f64..1000.0,
    ) {
        let r0 = Vector3::new(0.0, 200.0, 400.0);
        let target = r0 + u * far;
        let arm = DeformableArm::new(ArmConfig::default()).unwrap();
        let cfg = arm.config().clone();
        let mut theta = theta;
        for _ in 0..6000 {
            let j = true_jacobian(&arm, &theta);
            let err = target - arm.end_effector_at(&theta);
            let jjt = j * j.transpose() + nalgebra::Matrix3::identity() * 25.0;
            let step = j.transpose() * jjt.try_inverse().unwrap() * err;
            // A bounded step: near the stretched singularity the damped step is huge.
            theta += step * (0.02 / step.amax().max(0.02));
        }
        prop_assume!((0..4).all(|i| theta[i] > cfg.theta_min[i] + 0.05 && theta[i] < cfg.theta_max[i] - 0.05));
        let j = true_jacobian(&arm, &theta);
        let dx = target - arm.end_effector_at(&theta);
        prop_assert!(dx.norm() > 50.0, "unreachable: the closest point stays away");
        for c in j.column_iter() {
            let cos = (c.dot(&dx) / (c.norm() * dx.norm())).abs();
            prop_assert!(cos < PHI_MAX.cos(), "column {:?} at {:.1} deg to the error {:?} at joints {:?}", c, cos.acos().to_degrees(), dx, theta);
        }
        prop_assert!(eq6_holds(&j, &dx, PHI_MAX));
    }

    /// Theorem 2: in DSM with an accurate J-hat (just estimated) the distance
    /// to the target falls by at least a (1 - epsilon / a) per period, and
    /// epsilon < a, so it falls.
    #[test]
    fn theorem2_distance_falls_by_a_times_one_minus_epsilon(
        theta in interior_joints(), u in unit(), d in 20.0f64..120.0,
    ) {
        let arm = {
            let mut a = DeformableArm::new(ArmConfig::default()).unwrap();
            a.command(theta);
            a
        };
        let start = arm.points().end_effector;
        let target = start + u * d;
        prop_assume!(ik_reaches(&arm, theta, target));
        let mut x = state_at(theta, target);
        x.jacobian_estimate();
        for _ in 0..5 {
            let before = x.error_mm();
            x.differential_motion();
            let after = x.error_mm();
            let m = x.last_period().unwrap();
            // The triangle inequality behind the theorem, on the measured epsilon.
            prop_assert!(before - after >= m.step_length - m.epsilon - 1e-9);
            prop_assert!(m.epsilon < m.step_length, "epsilon {} >= a {}", m.epsilon, m.step_length);
            prop_assert!(before - after >= m.step_length * (1.0 - m.epsilon / m.step_length) - 1e-9);
            prop_assert!(after < before);
        }
    }
}

#[test]
fn eq6_does_not_imply_unreachable_proptest_finds_a_reachable_counterexample() {
    // Property claimed by the use of eq. 6 as the unreachability test Q1:
    // "if eq. 6 holds for the error to a target, the target is unreachable".
    let arm0 = DeformableArm::new(ArmConfig::default()).unwrap();
    let mut runner = TestRunner::new(Config {
        cases: 20_000,
        failure_persistence: None,
        ..Config::default()
    });
    let result = runner.run(
        &(interior_joints(), unit(), 1.0f64..10.0),
        |(theta, e, s)| {
            let j = true_jacobian(&arm0, &theta);
            let target = arm0.end_effector_at(&theta) + e * s;
            let dx = target - arm0.end_effector_at(&theta);
            if eq6_holds(&j, &dx, PHI_MAX) && ik_reaches(&arm0, theta, target) {
                return Err(proptest::test_runner::TestCaseError::fail(
                    "eq. 6 holds at a reachable target",
                ));
            }
            Ok(())
        },
    );
    match result {
        Err(TestError::Fail(_, (theta, e, s))) => {
            let j = true_jacobian(&arm0, &theta);
            let target = arm0.end_effector_at(&theta) + e * s;
            let dx = target - arm0.end_effector_at(&theta);
            let sum = alignment_sum(&j, &dx);
            eprintln!(
                "counterexample: joints {theta:?}, error {dx:?} ({s:.2} mm), eq. 6 sum {sum:.3} < {:.3}",
                4.0 * PHI_MAX.cos()
            );
            assert!(eq6_holds(&j, &dx, PHI_MAX));
            assert!(
                ik_reaches(&arm0, theta, target),
                "the counterexample is reachable"
            );
        }
        other => {
            panic!("no counterexample to 'eq. 6 implies unreachable' in 20000 cases: {other:?}")
        }
    }
}
