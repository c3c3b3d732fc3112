//! The deformable manipulator: sphere-chain links (eq. 1), the 4-DOF arm of
//! section IV, friction lock and camera.

pub mod chain;

pub use chain::{AngleLimits, SphereAngles, SphereChain};
