//! One deformable link as a chain of friction-locked spheres (eq. 1).
//!
//! Sphere `i` sits at `r_i = [0, 0, 2r]` in frame `C(i-1)` and is turned by
//! `R_i = rotz(alpha_i) roty(beta_i) rotz(gamma_i)`, so that the transform
//! from `C_i` to `C_(i-1)` is `[R_i, r_i; 0, 1]`. Frame `C_0` is the joint
//! the link hangs from; the link's far end is the origin of `C_N`.

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Matrix3xX, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The three Euler angles of one sphere (eq. 1), radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereAngles {
    /// First rotation about z.
    pub alpha: f64,
    /// Rotation about the new y.
    pub beta: f64,
    /// Second rotation about the new z.
    pub gamma: f64,
}

impl SphereAngles {
    /// All three angles.
    pub fn new(alpha: f64, beta: f64, gamma: f64) -> Self {
        SphereAngles { alpha, beta, gamma }
    }

    /// `R_i = rotz(alpha) roty(beta) rotz(gamma)` (eq. 1).
    pub fn rotation(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.alpha)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.beta)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), self.gamma)
    }

    /// The angles as `[alpha, beta, gamma]`.
    pub fn to_array(self) -> [f64; 3] {
        [self.alpha, self.beta, self.gamma]
    }

    /// From `[alpha, beta, gamma]`.
    pub fn from_array(a: [f64; 3]) -> Self {
        SphereAngles::new(a[0], a[1], a[2])
    }

    /// `true` when all three angles are finite.
    pub fn is_finite(&self) -> bool {
        self.alpha.is_finite() && self.beta.is_finite() && self.gamma.is_finite()
    }

    /// The z-y-z Euler angles of `rotation` (the inverse of
    /// [`SphereAngles::rotation`]) that lie closest to `near`.
    ///
    /// Every rotation has two z-y-z forms, `(alpha, beta, gamma)` and
    /// `(alpha + pi, -beta, gamma + pi)`, each up to whole turns of `alpha`
    /// and `gamma`; at `beta = 0` (or `pi`) only `alpha + gamma` (or
    /// `alpha - gamma`) is defined. This picks, among all of them, the one
    /// with the least `|d alpha| + |d beta| + |d gamma|` from `near`, so that
    /// a rotation that changes continuously gets angles that change
    /// continuously (the friction model turns spheres this way).
    pub fn from_rotation_near(rotation: &Rotation3<f64>, near: &SphereAngles) -> Self {
        let m = rotation.matrix();
        let sin_beta = m[(0, 2)].hypot(m[(1, 2)]);
        let beta = sin_beta.atan2(m[(2, 2)]);
        let candidates: [SphereAngles; 2] = if sin_beta > 1e-9 {
            let alpha = m[(1, 2)].atan2(m[(0, 2)]);
            let gamma = m[(2, 1)].atan2(-m[(2, 0)]);
            [
                SphereAngles::new(alpha, beta, gamma),
                SphereAngles::new(alpha + PI, -beta, gamma + PI),
            ]
        } else if m[(2, 2)] > 0.0 {
            // beta = 0: R = rotz(alpha + gamma); split the sum like `near`.
            let sum = m[(1, 0)].atan2(m[(0, 0)]);
            let delta = wrap_near(sum, near.alpha + near.gamma) - near.alpha - near.gamma;
            let a = SphereAngles::new(near.alpha + delta / 2.0, 0.0, near.gamma + delta / 2.0);
            [a, a]
        } else {
            // beta = +-pi: R = rotz(alpha - gamma) roty(pi).
            let diff = (-m[(1, 0)]).atan2(-m[(0, 0)]);
            let delta = wrap_near(diff, near.alpha - near.gamma) - near.alpha + near.gamma;
            let b = if near.beta < 0.0 { -PI } else { PI };
            let a = SphereAngles::new(near.alpha + delta / 2.0, b, near.gamma - delta / 2.0);
            [a, a]
        };
        let mut best = candidates[0];
        let mut best_dist = f64::INFINITY;
        for c in candidates {
            let c = SphereAngles::new(
                wrap_near(c.alpha, near.alpha),
                c.beta,
                wrap_near(c.gamma, near.gamma),
            );
            let dist = (c.alpha - near.alpha).abs()
                + (c.beta - near.beta).abs()
                + (c.gamma - near.gamma).abs();
            if dist < best_dist {
                best = c;
                best_dist = dist;
            }
        }
        best
    }
}

/// `angle` shifted by whole turns to lie within half a turn of `reference`.
fn wrap_near(angle: f64, reference: f64) -> f64 {
    let turns = ((reference - angle) / TAU).round();
    angle + turns * TAU
}

/// Symmetric per-sphere angle limits: `|alpha| <= alpha_max` and so on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AngleLimits {
    /// Bound on `|alpha_i|`, radians.
    pub alpha_max: f64,
    /// Bound on `|beta_i|`, radians.
    pub beta_max: f64,
    /// Bound on `|gamma_i|`, radians.
    pub gamma_max: f64,
}

impl AngleLimits {
    /// The limits as `[alpha_max, beta_max, gamma_max]`.
    pub fn to_array(self) -> [f64; 3] {
        [self.alpha_max, self.beta_max, self.gamma_max]
    }

    /// `true` when every angle of `a` is within the limits (with a tolerance
    /// of 1e-9 rad for rounding).
    pub fn admits(&self, a: &SphereAngles) -> bool {
        let tol = 1e-9;
        a.alpha.abs() <= self.alpha_max + tol
            && a.beta.abs() <= self.beta_max + tol
            && a.gamma.abs() <= self.gamma_max + tol
    }
}

/// A deformable link: `N` spheres of radius `r` and their angles, with the
/// composed transform `C_N -> C_0` cached (link shapes change only at bending
/// operations, so the cache is rebuilt only then).
#[derive(Debug, Clone, PartialEq)]
pub struct SphereChain {
    radius: f64,
    angles: Vec<SphereAngles>,
    transform: Isometry3<f64>,
}

impl SphereChain {
    /// A chain of the given sphere angles; `radius` in mm.
    pub fn new(radius: f64, angles: Vec<SphereAngles>) -> Self {
        let mut chain = SphereChain {
            radius,
            angles,
            transform: Isometry3::identity(),
        };
        chain.transform = chain.compose();
        chain
    }

    /// A straight chain of `n` spheres.
    pub fn straight(n: usize, radius: f64) -> Self {
        SphereChain::new(radius, vec![SphereAngles::default(); n])
    }

    /// Sphere radius `r`, mm.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Number of spheres `N`.
    pub fn num_spheres(&self) -> usize {
        self.angles.len()
    }

    /// The sphere angles, proximal first.
    pub fn angles(&self) -> &[SphereAngles] {
        &self.angles
    }

    /// Replaces the sphere angles and rebuilds the cached transform.
    pub fn set_angles(&mut self, angles: Vec<SphereAngles>) {
        self.angles = angles;
        self.transform = self.compose();
    }

    /// The angles flattened as `[alpha_1, beta_1, gamma_1, alpha_2, …]`.
    pub fn flat_angles(&self) -> Vec<f64> {
        self.angles.iter().flat_map(|a| a.to_array()).collect()
    }

    /// Sets the angles from the flat layout of [`SphereChain::flat_angles`];
    /// extra values are ignored, missing ones leave the spheres as they were.
    pub fn set_flat_angles(&mut self, flat: &[f64]) {
        for (a, c) in self.angles.iter_mut().zip(flat.chunks(3)) {
            if c.len() == 3 {
                *a = SphereAngles::new(c[0], c[1], c[2]);
            }
        }
        self.transform = self.compose();
    }

    /// The maximum length of the link, `L_max = 2 r N` (reached when straight).
    pub fn max_length(&self) -> f64 {
        2.0 * self.radius * self.angles.len() as f64
    }

    /// The cached transform from `C_N` to `C_0`.
    pub fn transform(&self) -> &Isometry3<f64> {
        &self.transform
    }

    /// The chord from the link's joint to its far end, in `C_0`.
    pub fn chord(&self) -> Vector3<f64> {
        self.transform.translation.vector
    }

    /// The effective length `|chord|` (`L1` or `L2` of the paper).
    pub fn effective_length(&self) -> f64 {
        self.chord().norm()
    }

    /// `true` when every sphere is within `limits`.
    pub fn within(&self, limits: &AngleLimits) -> bool {
        self.angles.iter().all(|a| limits.admits(a))
    }

    /// The frames `C_0, C_1, …, C_N` expressed in `C_0`.
    pub fn frames(&self) -> Vec<Isometry3<f64>> {
        let step = Translation3::new(0.0, 0.0, 2.0 * self.radius);
        let mut frames = Vec::with_capacity(self.angles.len() + 1);
        let mut t = Isometry3::identity();
        frames.push(t);
        for a in &self.angles {
            t *= Isometry3::from_parts(step, UnitQuaternion::from_rotation_matrix(&a.rotation()));
            frames.push(t);
        }
        frames
    }

    fn compose(&self) -> Isometry3<f64> {
        self.frames().pop().unwrap_or_else(Isometry3::identity)
    }

    /// The derivative of [`SphereChain::chord`] with respect to the flat
    /// angles (3 x 3N), in `C_0`: each angle turns the rest of the chain about
    /// its own axis through the origin of the sphere's frame.
    pub fn chord_jacobian(&self) -> Matrix3xX<f64> {
        let frames = self.frames();
        let n = self.angles.len();
        let end = frames[n].translation.vector;
        let mut jac = Matrix3xX::zeros(3 * n);
        for (k, a) in self.angles.iter().enumerate() {
            // Sphere k+1 turns frame C_k about the origin of C_k.
            let parent = frames[k].rotation;
            let pivot = frames[k + 1].translation.vector;
            let lever = end - pivot;
            let rz_alpha = Rotation3::from_axis_angle(&Vector3::z_axis(), a.alpha);
            let ry_beta = Rotation3::from_axis_angle(&Vector3::y_axis(), a.beta);
            let axis_alpha = parent * Vector3::z();
            let axis_beta = parent * (rz_alpha * Vector3::y());
            let axis_gamma = parent * (rz_alpha * ry_beta * Vector3::z());
            jac.set_column(3 * k, &axis_alpha.cross(&lever));
            jac.set_column(3 * k + 1, &axis_beta.cross(&lever));
            jac.set_column(3 * k + 2, &axis_gamma.cross(&lever));
        }
        jac
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_straight_link_has_length_2rn() {
        let c = SphereChain::straight(10, 25.0);
        assert_relative_eq!(c.effective_length(), 500.0, epsilon = 1e-9);
        assert_relative_eq!(c.max_length(), 500.0);
    }

    #[test]
    fn one_sphere_bent_by_beta_turns_the_rest() {
        // Two spheres, the first bent by 90 deg about y: the second step goes along +x.
        let mut angles = vec![SphereAngles::default(); 2];
        angles[0].beta = std::f64::consts::FRAC_PI_2;
        let c = SphereChain::new(1.0, angles);
        assert_relative_eq!(c.chord(), Vector3::new(2.0, 0.0, 2.0), epsilon = 1e-12);
    }

    #[test]
    fn euler_angles_round_trip_near_a_reference() {
        use proptest::prelude::*;
        let angle = -3.0..3.0f64;
        proptest!(ProptestConfig::with_cases(512), |(
            a in angle.clone(), b in -3.0..3.0f64, g in angle.clone(),
            da in -0.3..0.3f64, db in -0.3..0.3f64, dg in -0.3..0.3f64,
        )| {
            let s = SphereAngles::new(a, b, g);
            let r = s.rotation();
            // Near a perturbed reference, the decomposition is the same
            // rotation, and it is `s` itself unless beta is near 0 or pi
            // (where only a sum or difference of alpha and gamma is defined).
            let near = SphereAngles::new(a + da, b + db, g + dg);
            let back = SphereAngles::from_rotation_near(&r, &near);
            prop_assert!((back.rotation().matrix() - r.matrix()).norm() < 1e-12);
            if b.abs() > 0.35 && (PI - b.abs()) > 0.35 {
                prop_assert!((back.alpha - a).abs() < 1e-9, "{back:?} vs {s:?}");
                prop_assert!((back.beta - b).abs() < 1e-9, "{back:?} vs {s:?}");
                prop_assert!((back.gamma - g).abs() < 1e-9, "{back:?} vs {s:?}");
            }
        });
    }

    #[test]
    fn euler_angles_at_beta_zero_split_like_the_reference() {
        let r = SphereAngles::new(0.3, 0.0, 0.2).rotation();
        let back = SphereAngles::from_rotation_near(&r, &SphereAngles::new(0.1, 0.0, 0.1));
        assert_relative_eq!(back.alpha, 0.25, epsilon = 1e-12);
        assert_relative_eq!(back.gamma, 0.25, epsilon = 1e-12);
        assert_eq!(back.beta, 0.0);
        // A small tilt about an axis in the x-y plane far from y picks the
        // beta < 0 form so alpha stays small.
        let tilt = Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vector3::new(0.2, -1.0, 0.0)),
            0.1,
        );
        let back = SphereAngles::from_rotation_near(&tilt, &SphereAngles::default());
        assert!(back.beta < 0.0 && back.alpha.abs() < 0.3, "{back:?}");
        assert!((back.rotation().matrix() - tilt.matrix()).norm() < 1e-12);
    }

    #[test]
    fn chord_jacobian_matches_finite_differences() {
        let angles = (0..6)
            .map(|i| SphereAngles::new(0.1 * i as f64, 0.2 - 0.05 * i as f64, -0.07 * i as f64))
            .collect();
        let c = SphereChain::new(20.0, angles);
        let jac = c.chord_jacobian();
        let flat = c.flat_angles();
        let h = 1e-6;
        for j in 0..flat.len() {
            let mut plus = c.clone();
            let mut minus = c.clone();
            let mut f = flat.clone();
            f[j] += h;
            plus.set_flat_angles(&f);
            f[j] -= 2.0 * h;
            minus.set_flat_angles(&f);
            let fd = (plus.chord() - minus.chord()) / (2.0 * h);
            assert_relative_eq!(fd, jac.column(j).into_owned(), epsilon = 1e-5);
        }
    }
}
