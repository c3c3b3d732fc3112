//! Samplers (proptest strategies) for the controller's state X: the verifier's concrete search
//! draws from [`kf_state`] to realise the symbolic witnesses of
//! `hybrid-robot verify` (an overlap at `{FAR, JACOBIAN_BAD, ...}` is only
//! a real flaw if some state has those atom values).

use crate::arm::{ArmConfig, Camera, DeformableArm};
use crate::controller::state::{PeriodMemory, STALL_WINDOW};
use crate::controller::{ControllerMode, ControllerParams, KfState, Plant};
use nalgebra::{Matrix3x4, Vector3, Vector4};
use proptest::prelude::*;
use std::sync::Arc;

/// Joint values uniform within `[min, max]` (each `min[k] <= max[k]`).
pub fn joints_within(min: [f64; 4], max: [f64; 4]) -> impl Strategy<Value = Vector4<f64>> {
    (
        min[0]..=max[0],
        min[1]..=max[1],
        min[2]..=max[2],
        min[3]..=max[3],
    )
        .prop_map(|(a, b, c, d)| Vector4::new(a, b, c, d))
}

/// A target anywhere from the base out to well beyond reach (world mm).
pub fn target() -> impl Strategy<Value = Vector3<f64>> {
    (
        prop::array::uniform3(-1.0f64..1.0),
        prop_oneof![0.0f64..300.0, 300.0f64..800.0, 750.0f64..1200.0],
    )
        .prop_map(|(d, r)| {
            let d = Vector3::from(d);
            let u = if d.norm() < 1e-6 {
                Vector3::x()
            } else {
                d.normalize()
            };
            Vector3::new(0.0, 200.0, 400.0) + u * r
        })
}

/// A J-hat: either a real estimate at the state's joints (probe moves) or
/// a random matrix (which realises unusual alignments of eq. 6).
fn jacobian_choice() -> impl Strategy<Value = Option<[f64; 12]>> {
    prop_oneof![
        Just(None),
        prop::array::uniform12(-500.0f64..500.0).prop_map(Some),
    ]
}

/// A controller state drawn over everything the atoms read: joints within
/// the limits, the target, J-hat, the last period's step and deviation
/// (eq. 19), the joints commanded past a limit (eq. 7), the bends used on
/// this target and the re-estimations left, the progress history (default Q1), the queue position.
/// Half the states are the paper's controller's, half the default's.
pub fn kf_state() -> impl Strategy<Value = KfState> {
    kf_state_of(None)
}

/// [`kf_state`] with every state of controller `only` when given (the
/// verifier's search for the paper's automaton as printed draws the
/// paper's states alone, so that its witnesses are states of the paper's
/// controller); the same draws otherwise, so that the sequence of joints,
/// targets and the rest does not depend on `only`.
pub fn kf_state_of(only: Option<ControllerMode>) -> impl Strategy<Value = KfState> {
    let cfg = ArmConfig::default();
    let joints = joints_within(cfg.theta_min, cfg.theta_max);
    (
        joints,
        prop::collection::vec(target(), 1..4),
        0usize..4,
        jacobian_choice(),
        prop::option::of((prop_oneof![Just(0.5), Just(1.0), Just(3.0)], 0.0f64..10.0)),
        prop::array::uniform4(any::<bool>()),
        (0u32..5, any::<bool>(), 0u64..4),
        prop::collection::vec(0.0f64..50.0, 0..8),
        any::<bool>(),
        prop::option::of(prop::array::uniform3(-2.0f64..2.0)),
    )
        .prop_map(
            move |(
                theta,
                mut path,
                current,
                j,
                last,
                past,
                (bends, failed, estimations),
                history,
                paper,
                near,
            )| {
                let mut arm = DeformableArm::new(cfg.clone()).expect("the default arm is valid");
                arm.command(theta);
                // Sometimes put the current target within reach of REACHED (eq. 18).
                if let Some(o) = near {
                    let k = current.min(path.len() - 1);
                    path[k] = arm.points().end_effector + Vector3::from(o);
                }
                let params = ControllerParams {
                    mode: only.unwrap_or(if paper {
                        ControllerMode::Paper
                    } else {
                        ControllerMode::Default
                    }),
                    ..ControllerParams::default()
                };
                let n = path.len();
                let mut x = KfState::new(
                    Plant {
                        arm,
                        camera: Camera::exact(),
                    },
                    Arc::new(params),
                    Arc::new(path),
                    None,
                );
                match j {
                    None => {
                        x.jacobian_estimate();
                    }
                    Some(v) => x.jacobian = Matrix3x4::from_row_slice(&v),
                }
                x.current = current.min(n);
                x.last = last.map(|(a, e)| PeriodMemory {
                    step_length: a,
                    epsilon: e,
                });
                x.commanded_past_limit = past;
                x.bends_left = x.params.max_bends_per_target.saturating_sub(bends);
                x.estimations_left = estimations.min(x.estimations_left);
                x.bend_failed = failed;
                for (k, d) in history.iter().take(STALL_WINDOW).enumerate() {
                    x.distances[k] = *d;
                }
                x.distance_count = history.len().min(STALL_WINDOW);
                x
            },
        )
}
