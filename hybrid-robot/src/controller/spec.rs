//! The controller's model as data: `spec/kinematic-free.toml`, a bound
//! model file of the core ([`BoundModel`]), and the [`Registry`] that binds
//! its names to the Rust functions of [`KfState`].

use super::KfState;
use super::params::ControllerParams;
use hybrid_automaton::model_file::ModelFileError;
use hybrid_automaton::{BoundModel, Registry};

/// The text of the shipped model, `spec/kinematic-free.toml`.
pub const KINEMATIC_FREE_TOML: &str = include_str!("../../../spec/kinematic-free.toml");

/// The controller's model file, read and checked.
pub type ModelSpec = BoundModel;

/// The shipped model, `spec/kinematic-free.toml`.
pub fn kinematic_free() -> Result<ModelSpec, ModelFileError> {
    ModelSpec::from_toml_str(KINEMATIC_FREE_TOML, "spec/kinematic-free.toml")
}

/// The most DSM periods of one visit of q2: the constant
/// `max_dsm_periods` of the spec's dwell budget. Three times the periods
/// of the longest leg a run pays for
/// ([`MAX_TRACKABLE_LEG_MM`](super::MAX_TRACKABLE_LEG_MM) at the 3 mm
/// step); a visit ends when a target is reached, a bend starts or J-hat is
/// estimated again, so a visit this long has stalled.
pub const MAX_DSM_PERIODS_PER_VISIT: u64 = 2_000;

/// The Rust side of every name the spec binds, for paths of `targets`
/// targets: its atoms, flows, resets and variable readers, and the
/// constants its bounds, updates and dwell budget use (`targets`,
/// `max_bends`, `max_estimations`, `max_dsm_periods`).
pub fn registry(params: &ControllerParams, targets: usize) -> Registry<KfState> {
    let m = targets.max(1) as f64;
    Registry::new()
        .atom("FAR", KfState::far)
        .atom("Q1", KfState::q1)
        .atom("Q2", KfState::q2)
        .atom("REACHED", KfState::reached)
        .atom("JACOBIAN_BAD", KfState::jacobian_bad)
        .atom("NO_BEND_LEFT", KfState::no_bend_left)
        .flow("jacobian_estimate", KfState::jacobian_estimate)
        .flow("differential_motion", KfState::differential_motion)
        .flow("bending_operation", KfState::bending_operation)
        .flow("target_reached", KfState::target_reached)
        .reset("centre_blocked_joints", KfState::centre_blocked_joints)
        .reset("pop_target", KfState::pop_target)
        .reset("spend_estimation", KfState::spend_estimation)
        .variable("targets_left", KfState::targets_left_var)
        .variable("bends_left", KfState::bends_left_var)
        .variable("estimations_left", KfState::estimations_left_var)
        .constant("targets", m)
        .constant("max_bends", f64::from(params.max_bends_per_target))
        .constant(
            "max_estimations",
            f64::from(params.max_estimations_per_target) * m,
        )
        .constant("max_dsm_periods", MAX_DSM_PERIODS_PER_VISIT as f64)
}
