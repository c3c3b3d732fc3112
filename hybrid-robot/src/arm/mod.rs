//! The deformable manipulator: sphere-chain links (eq. 1), the 4-DOF arm of
//! section IV, friction lock and camera.
//!
//! This is the plant the kinematic-free controller drives. It knows nothing
//! of the controller: the controller sends joint commands
//! ([`DeformableArm::command`]) and sees the arm through a [`Camera`] only.
//!
//! # Geometry (the paper leaves it open; `spec/arm.toml` is the default)
//!
//! World frame in mm, `z` up, gravity along `-z`. The base frame `T0` is
//! eq. 22: origin `r0 = [0, 200, 400]`, base `x` = world `-z` (vertical),
//! base `y` = world `-y`, base `z` = world `-x`. The kinematic chain is
//!
//! ```text
//! T0 · rotx(theta1) · roty(theta2) · [link 1] · roty(theta3) · [link 2] · rotz(theta4) · tool
//! ```
//!
//! * joint 1 turns about the base `x` axis: a yaw about the vertical;
//! * joint 2 turns about the new `y` axis: the shoulder pitch (`theta2 > 0`
//!   tips the arm down). Joints 1 and 2 share the origin `r0`, so
//!   `L1 = |r3 - r0|` is the chord of link 1 whatever the joints;
//! * link 1: 10 spheres of radius 25 mm growing along the local `z`
//!   (`L_max1 = 500 mm`); its far end (the centre of its last sphere) is the
//!   elbow `r3`;
//! * joint 3 turns about the local `y` at the elbow (elbow pitch, the same
//!   axis as a `beta` bend, so a `beta > 0` bend of link 1 adds to a
//!   `theta3 > 0` fold);
//! * link 2: 5 spheres (`L_max2 = 250 mm`), by default each bent by
//!   `beta = pi/8` in the sense of a `theta3 > 0` fold, so that its chord
//!   (`L2 = 213.1 mm`) leaves the elbow 45 degrees off its base tangent; its
//!   far end is the wrist `r4`;
//! * joint 4 turns about link 2's end `z` axis (wrist roll);
//! * the end effector is the tool point `[-40, 0, 30]` mm in the frame after
//!   joint 4: 40 mm off the roll axis, so joint 4 moves it (point (d)), on
//!   the outside of link 2's curve at `theta4 = 0`.
//!
//! With all joints zero and straight links the arm points along base `z`,
//! which is world `-x`. The default initial joints `[0, -pi/6, pi/4, 0]`
//! raise link 1 by 30 degrees and bend the elbow by 45 degrees, which puts
//! link 2's chord at right angles to link 1 (far from the stretched elbow
//! singularity at `theta3 = -0.833` and the folded one at `2.309`, which
//! the bend of link 2 puts 0.38 rad inside the elbow limit `6 pi / 7`, so
//! that the inner boundary of the workspace is met at an interior elbow
//! angle). `spec/arm.toml` gives the reasons and the measurements.
//!
//! # Friction lock (Assumptions 1-2, Properties 1-2)
//!
//! Quasi-static, with torques in SI (N m) from the mm geometry: the gravity
//! torque of everything distal to a sphere (later spheres, link 2, the
//! payload at the end effector) about the sphere's centre is compared with
//! `tau_s,max = f_s,max r`; a sphere above it turns purely about the torque
//! direction, against `tau_d = f_d r`, until its torque falls to `tau_d` or
//! an angle limit stops it. The exact rule is on [`DeformableArm::command`].
//! The default arm holds its shape under its own weight in every pose (its
//! worst-case torque is 5.15 N m against 12.5 N m); a 2 kg payload makes
//! link 1 sag at the initial pose.
//!
//! # Camera (Assumptions 3-4)
//!
//! [`Camera`] reports r0, r3, r4 and the end effector, exactly or with
//! seeded Gaussian noise.

pub mod camera;
pub mod chain;
pub mod config;
mod friction;
pub mod manipulator;

pub use camera::Camera;
pub use chain::{AngleLimits, SphereAngles, SphereChain};
pub use config::{ArmConfig, DEFAULT_ARM_TOML, FrictionConfig, LinkConfig};
pub use manipulator::{
    Actuation, ArmDescription, ArmFrames, ArmPoints, BendReport, DeformableArm, GravityTorques,
};

use serde::{Deserialize, Serialize};

/// One of the two deformable links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinkId {
    /// Shoulder to elbow (10 spheres by default).
    Link1,
    /// Elbow to wrist (5 spheres by default).
    Link2,
}

impl LinkId {
    /// Both links, proximal first.
    pub const ALL: [LinkId; 2] = [LinkId::Link1, LinkId::Link2];
}

impl std::fmt::Display for LinkId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LinkId::Link1 => "link1",
            LinkId::Link2 => "link2",
        })
    }
}

/// Misuse of the arm or a bad configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// A number that must be finite is not.
    #[error("`{field}` is {value}, not a finite number")]
    NonFinite {
        /// The field, as written in `spec/arm.toml` (or the argument).
        field: String,
        /// Its value.
        value: f64,
    },
    /// A number that must be positive is not.
    #[error("`{field}` is {value}, it must be positive")]
    NotPositive {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A number is larger than the largest accepted value.
    #[error("`{field}` is {value}, above the largest accepted {max}")]
    TooLarge {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
        /// The largest accepted value.
        max: f64,
    },
    /// A number is negative where it must not be.
    #[error("`{field}` is {value}, it must not be negative")]
    Negative {
        /// The field.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A link without spheres.
    #[error("link `{link}` has no spheres")]
    NoSpheres {
        /// The link.
        link: LinkId,
    },
    /// A link shape with the wrong number of spheres.
    #[error("link `{link}` has {expected} spheres but {got} angle triples were given")]
    ShapeCount {
        /// The link.
        link: LinkId,
        /// Its number of spheres.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A sphere angle beyond its limit.
    #[error(
        "sphere {sphere} of link `{link}` has angles {angles:?} outside the limits {limits:?} \
         (alpha_max, beta_max, gamma_max)"
    )]
    AngleOutsideLimits {
        /// The link.
        link: LinkId,
        /// Index of the sphere, 0-based, proximal first.
        sphere: usize,
        /// `[alpha, beta, gamma]`.
        angles: [f64; 3],
        /// `[alpha_max, beta_max, gamma_max]`.
        limits: [f64; 3],
    },
    /// `theta_min[k] >= theta_max[k]`.
    #[error("theta_min[{joint}] = {min} is not below theta_max[{joint}] = {max}")]
    JointRange {
        /// Joint index, 0-based.
        joint: usize,
        /// `theta_min[k]`.
        min: f64,
        /// `theta_max[k]`.
        max: f64,
    },
    /// `theta_initial[k]` outside its limits.
    #[error("theta_initial[{joint}] = {value} is outside [{min}, {max}]")]
    InitialJointOutside {
        /// Joint index, 0-based.
        joint: usize,
        /// `theta_initial[k]`.
        value: f64,
        /// `theta_min[k]`.
        min: f64,
        /// `theta_max[k]`.
        max: f64,
    },
    /// `f_d >= f_s,max` (Assumption 1 wants `tau_s,max > tau_d`).
    #[error(
        "friction.dynamic_friction_n = {dynamic} is not below friction.static_friction_n = {stat}"
    )]
    FrictionOrder {
        /// `f_d`.
        dynamic: f64,
        /// `f_s,max`.
        stat: f64,
    },
    /// `T0` is not a rigid transform.
    #[error("the base transform T0 (`base`) is not rigid: {reason}")]
    NotRigid {
        /// What is wrong with it.
        reason: String,
    },
    /// The TOML text does not parse into an arm configuration.
    #[error("the arm configuration does not parse: {0}")]
    Toml(String),
}
