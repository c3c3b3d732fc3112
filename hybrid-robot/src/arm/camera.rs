//! The camera of Assumptions 3-4: it measures r0, r3, r4 and the end
//! effector, exactly or with seeded Gaussian noise. It is the controller's
//! only view of the arm.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ArmError, ArmPoints, DeformableArm};

/// The largest camera noise accepted, mm (a camera a metre off sees nothing).
pub const MAX_NOISE_MM: f64 = 1_000.0;

/// Measures the arm's points.
#[derive(Debug, Clone)]
pub struct Camera {
    noise: Option<Noise>,
}

#[derive(Debug, Clone)]
struct Noise {
    normal: Normal<f64>,
    rng: ChaCha8Rng,
}

impl Default for Camera {
    fn default() -> Self {
        Camera::exact()
    }
}

impl Camera {
    /// A camera that reports the true points.
    pub fn exact() -> Self {
        Camera { noise: None }
    }

    /// A camera that adds independent Gaussian noise of standard deviation
    /// `sigma_mm` to every coordinate of every point, from a ChaCha8 stream
    /// seeded with `seed` (the same seed gives the same measurements).
    /// `sigma_mm = 0` is exact.
    pub fn noisy(sigma_mm: f64, seed: u64) -> Result<Self, ArmError> {
        if !sigma_mm.is_finite() {
            return Err(ArmError::NonFinite {
                field: "camera sigma_mm".into(),
                value: sigma_mm,
            });
        }
        if sigma_mm < 0.0 {
            return Err(ArmError::Negative {
                field: "camera sigma_mm".into(),
                value: sigma_mm,
            });
        }
        if sigma_mm > MAX_NOISE_MM {
            return Err(ArmError::TooLarge {
                field: "camera sigma_mm".into(),
                value: sigma_mm,
                max: MAX_NOISE_MM,
            });
        }
        if sigma_mm == 0.0 {
            return Ok(Camera::exact());
        }
        let normal = Normal::new(0.0, sigma_mm).map_err(|_| ArmError::NotPositive {
            field: "camera sigma_mm".into(),
            value: sigma_mm,
        })?;
        Ok(Camera {
            noise: Some(Noise {
                normal,
                rng: ChaCha8Rng::seed_from_u64(seed),
            }),
        })
    }

    /// The noise standard deviation, mm (0 when exact).
    pub fn sigma_mm(&self) -> f64 {
        self.noise.as_ref().map_or(0.0, |n| n.normal.std_dev())
    }

    /// Measures the arm's points at its current joints and shapes.
    pub fn observe(&mut self, arm: &DeformableArm) -> ArmPoints {
        let p = arm.points();
        match &mut self.noise {
            None => p,
            Some(n) => ArmPoints {
                r0: n.perturb(p.r0),
                r3: n.perturb(p.r3),
                r4: n.perturb(p.r4),
                end_effector: n.perturb(p.end_effector),
            },
        }
    }
}

impl Noise {
    fn perturb(&mut self, v: Vector3<f64>) -> Vector3<f64> {
        let mut d = || self.normal.sample(&mut self.rng);
        v + Vector3::new(d(), d(), d())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::ArmConfig;

    #[test]
    fn exact_camera_sees_the_truth() {
        let arm = DeformableArm::new(ArmConfig::default()).unwrap();
        assert_eq!(Camera::exact().observe(&arm), arm.points());
        assert_eq!(Camera::noisy(0.0, 1).unwrap().observe(&arm), arm.points());
    }

    #[test]
    fn noise_is_seeded_and_has_the_right_spread() {
        let arm = DeformableArm::new(ArmConfig::default()).unwrap();
        let truth = arm.points().end_effector;
        let mut a = Camera::noisy(2.0, 7).unwrap();
        let mut b = Camera::noisy(2.0, 7).unwrap();
        let n = 4000;
        let mut sum_sq = 0.0;
        let mut sum = 0.0;
        for _ in 0..n {
            let pa = a.observe(&arm);
            assert_eq!(pa, b.observe(&arm));
            let d = pa.end_effector - truth;
            sum += d.x;
            sum_sq += d.norm_squared();
        }
        let std = (sum_sq / (3.0 * n as f64)).sqrt();
        assert!((std - 2.0).abs() < 0.1, "std {std}");
        assert!((sum / n as f64).abs() < 0.15, "mean {}", sum / n as f64);
        assert_ne!(
            Camera::noisy(2.0, 8).unwrap().observe(&arm),
            a.observe(&arm)
        );
    }

    #[test]
    fn bad_sigma_is_rejected() {
        assert!(Camera::noisy(-1.0, 0).is_err());
        assert!(Camera::noisy(f64::NAN, 0).is_err());
        assert!(Camera::noisy(f64::INFINITY, 0).is_err());
    }
}
