//! What the model-based oracle knows and a kinematic-free controller does
//! not: the arm's true Jacobian, from its kinematics.

use crate::arm::DeformableArm;
use nalgebra::{Matrix3x4, Vector4};

/// Central-difference step of [`true_jacobian`], rad: the truncation error
/// is of order `h^2` times the arm's third derivatives (about 1e-9 mm/rad
/// at this arm's reach), far below what a 3 mm step can see.
const JACOBIAN_STEP_RAD: f64 = 1e-5;

/// The arm's Jacobian `dx/dtheta` at `theta` (mm/rad), by central
/// differences of its forward kinematics in the current link shapes.
pub fn true_jacobian(arm: &DeformableArm, theta: &Vector4<f64>) -> Matrix3x4<f64> {
    let mut j = Matrix3x4::zeros();
    for i in 0..4 {
        let mut d = Vector4::zeros();
        d[i] = JACOBIAN_STEP_RAD;
        let column = (arm.end_effector_at(&(theta + d)) - arm.end_effector_at(&(theta - d)))
            / (2.0 * JACOBIAN_STEP_RAD);
        j.set_column(i, &column);
    }
    j
}
