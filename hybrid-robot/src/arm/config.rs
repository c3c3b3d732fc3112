//! The arm's configuration: geometry, joint limits and friction, loaded with
//! serde from TOML; the default is `spec/arm.toml`, compiled in.

use nalgebra::{Matrix3, Matrix4};
use serde::{Deserialize, Serialize};

use super::{AngleLimits, ArmError, LinkId, SphereAngles};

/// The default geometry, `spec/arm.toml` (every choice is explained there).
pub const DEFAULT_ARM_TOML: &str = include_str!("../../../spec/arm.toml");

/// One deformable link: how many spheres, its shape before any bending
/// operation, and the per-sphere angle limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkConfig {
    /// Number of spheres `N` (eq. 1).
    pub spheres: usize,
    /// The initial sphere angles, proximal first. Shorthands: an empty list
    /// (or the key left out) means a straight link, and a list of one entry
    /// gives every sphere that entry's angles (a uniform bend); otherwise it
    /// must hold exactly `spheres` entries.
    #[serde(default)]
    pub initial: Vec<SphereAngles>,
    /// Per-sphere angle limits.
    pub limits: AngleLimits,
}

impl LinkConfig {
    /// The initial angles with the shorthand expanded: `spheres` entries.
    pub fn initial_angles(&self) -> Vec<SphereAngles> {
        if self.initial.is_empty() {
            vec![SphereAngles::default(); self.spheres]
        } else if self.initial.len() == 1 {
            vec![self.initial[0]; self.spheres]
        } else {
            self.initial.clone()
        }
    }
}

/// The quasi-static friction lock (Assumptions 1-2, Properties 1-2).
///
/// Forces in newtons and masses in kilograms: torques are computed in SI
/// (N m) from the mm geometry, `tau_s,max = f_s,max r` and `tau_d = f_d r`
/// with `r` in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    /// Mass of one sphere, kg (its weight acts at its centre).
    pub sphere_mass_kg: f64,
    /// Maximum static friction force between adjacent spheres, `f_s,max`, N.
    pub static_friction_n: f64,
    /// Dynamic friction force `f_d`, N; must be below `f_s,max`.
    pub dynamic_friction_n: f64,
    /// Gravitational acceleration, m/s^2, along world `-z`.
    pub gravity_m_s2: f64,
    /// Payload held at the end effector, kg.
    #[serde(default)]
    pub payload_kg: f64,
}

/// Everything that defines the simulated arm. `Default` is `spec/arm.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Sphere radius `r`, mm (eq. 1: spheres are `2r` apart).
    pub sphere_radius_mm: f64,
    /// Link 1, shoulder to elbow.
    pub link1: LinkConfig,
    /// Link 2, elbow to wrist.
    pub link2: LinkConfig,
    /// The base frame `T0` (eq. 22), row-major, world mm.
    pub base: [[f64; 4]; 4],
    /// The end-effector point in the frame after joint 4, mm.
    pub tool_offset_mm: [f64; 3],
    /// Lower joint limits, rad.
    pub theta_min: [f64; 4],
    /// Upper joint limits, rad.
    pub theta_max: [f64; 4],
    /// Joint values at start, rad.
    pub theta_initial: [f64; 4],
    /// Masses and friction.
    pub friction: FrictionConfig,
}

impl Default for ArmConfig {
    fn default() -> Self {
        // The shipped file is checked by a unit test, so this cannot fail.
        ArmConfig::from_toml_str(DEFAULT_ARM_TOML).expect("spec/arm.toml is a valid arm")
    }
}

/// Tolerance for `T0` being a rigid transform.
const RIGID_TOL: f64 = 1e-6;

impl ArmConfig {
    /// Parses a TOML document (unknown keys rejected) and validates it.
    pub fn from_toml_str(s: &str) -> Result<Self, ArmError> {
        let config: ArmConfig = toml::from_str(s).map_err(|e| ArmError::Toml(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// The configuration of one link.
    pub fn link(&self, id: LinkId) -> &LinkConfig {
        match id {
            LinkId::Link1 => &self.link1,
            LinkId::Link2 => &self.link2,
        }
    }

    /// The base frame `T0` as a matrix.
    pub fn base_matrix(&self) -> Matrix4<f64> {
        Matrix4::from_fn(|i, j| self.base[i][j])
    }

    /// Checks every number; each error names the offending field.
    pub fn validate(&self) -> Result<(), ArmError> {
        positive("sphere_radius_mm", self.sphere_radius_mm)?;
        // A sphere of a metre is no link of an arm; bounding sizes keeps every
        // distance the simulator and the controller compute finite.
        at_most("sphere_radius_mm", self.sphere_radius_mm, MAX_SIZE_MM)?;
        for id in [LinkId::Link1, LinkId::Link2] {
            validate_link(id, self.link(id))?;
        }
        self.validate_base()?;
        for (k, v) in self.tool_offset_mm.iter().enumerate() {
            finite(&format!("tool_offset_mm[{k}]"), *v)?;
            at_most(&format!("tool_offset_mm[{k}]"), v.abs(), MAX_SIZE_MM)?;
        }
        for k in 0..4 {
            let (lo, hi, init) = (self.theta_min[k], self.theta_max[k], self.theta_initial[k]);
            finite(&format!("theta_min[{k}]"), lo)?;
            finite(&format!("theta_max[{k}]"), hi)?;
            finite(&format!("theta_initial[{k}]"), init)?;
            if lo >= hi {
                return Err(ArmError::JointRange {
                    joint: k,
                    min: lo,
                    max: hi,
                });
            }
            if init < lo || init > hi {
                return Err(ArmError::InitialJointOutside {
                    joint: k,
                    value: init,
                    min: lo,
                    max: hi,
                });
            }
        }
        validate_friction(&self.friction)
    }

    fn validate_base(&self) -> Result<(), ArmError> {
        for (i, row) in self.base.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                finite(&format!("base[{i}][{j}]"), *v)?;
            }
        }
        let last = self.base[3];
        if last
            .iter()
            .zip([0.0, 0.0, 0.0, 1.0])
            .any(|(a, b)| (a - b).abs() > RIGID_TOL)
        {
            return Err(ArmError::NotRigid {
                reason: format!("its last row is {last:?}, not [0, 0, 0, 1]"),
            });
        }
        let r = Matrix3::from_fn(|i, j| self.base[i][j]);
        let off = (r.transpose() * r - Matrix3::identity()).abs().max();
        if off > RIGID_TOL {
            return Err(ArmError::NotRigid {
                reason: format!("its rotation block is not orthonormal (R^T R - I up to {off:e})"),
            });
        }
        let det = r.determinant();
        if det < 0.0 {
            return Err(ArmError::NotRigid {
                reason: format!("its rotation block has determinant {det}, a reflection"),
            });
        }
        Ok(())
    }
}

fn finite(field: &str, v: f64) -> Result<(), ArmError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ArmError::NonFinite {
            field: field.to_string(),
            value: v,
        })
    }
}

/// The largest sphere radius or tool offset component accepted, mm.
pub const MAX_SIZE_MM: f64 = 1_000.0;

/// The most spheres a link may have. The paper's links have 10 and 5; the
/// bound keeps every shape the simulator allocates, and every bending solve,
/// small, whatever a file says.
pub const MAX_SPHERES: usize = 100;

fn at_most(field: &str, v: f64, max: f64) -> Result<(), ArmError> {
    if v <= max {
        Ok(())
    } else {
        Err(ArmError::TooLarge {
            field: field.to_string(),
            value: v,
            max,
        })
    }
}

fn positive(field: &str, v: f64) -> Result<(), ArmError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ArmError::NotPositive {
            field: field.to_string(),
            value: v,
        })
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), ArmError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ArmError::Negative {
            field: field.to_string(),
            value: v,
        })
    }
}

fn validate_link(id: LinkId, link: &LinkConfig) -> Result<(), ArmError> {
    if link.spheres == 0 {
        return Err(ArmError::NoSpheres { link: id });
    }
    at_most(
        &format!("{id}.spheres"),
        link.spheres as f64,
        MAX_SPHERES as f64,
    )?;
    let l = link.limits;
    non_negative(&format!("{id}.limits.alpha_max"), l.alpha_max)?;
    non_negative(&format!("{id}.limits.beta_max"), l.beta_max)?;
    non_negative(&format!("{id}.limits.gamma_max"), l.gamma_max)?;
    match link.initial.len() {
        0 => {}
        // One entry for every sphere: its errors name that entry.
        1 => validate_shape(id, 1, &link.limits, &link.initial, "initial")?,
        _ => validate_shape(id, link.spheres, &link.limits, &link.initial, "initial")?,
    }
    Ok(())
}

/// Checks a link shape: the sphere count, finite angles within the limits.
/// `what` names the shape in errors (`initial` or `bend`).
pub(crate) fn validate_shape(
    id: LinkId,
    spheres: usize,
    limits: &AngleLimits,
    angles: &[SphereAngles],
    what: &str,
) -> Result<(), ArmError> {
    if angles.len() != spheres {
        return Err(ArmError::ShapeCount {
            link: id,
            expected: spheres,
            got: angles.len(),
        });
    }
    for (k, a) in angles.iter().enumerate() {
        finite(&format!("{id}.{what}[{k}].alpha"), a.alpha)?;
        finite(&format!("{id}.{what}[{k}].beta"), a.beta)?;
        finite(&format!("{id}.{what}[{k}].gamma"), a.gamma)?;
        if !limits.admits(a) {
            return Err(ArmError::AngleOutsideLimits {
                link: id,
                sphere: k,
                angles: a.to_array(),
                limits: limits.to_array(),
            });
        }
    }
    Ok(())
}

fn validate_friction(f: &FrictionConfig) -> Result<(), ArmError> {
    non_negative("friction.sphere_mass_kg", f.sphere_mass_kg)?;
    positive("friction.static_friction_n", f.static_friction_n)?;
    non_negative("friction.dynamic_friction_n", f.dynamic_friction_n)?;
    non_negative("friction.gravity_m_s2", f.gravity_m_s2)?;
    non_negative("friction.payload_kg", f.payload_kg)?;
    if f.dynamic_friction_n >= f.static_friction_n {
        return Err(ArmError::FrictionOrder {
            dynamic: f.dynamic_friction_n,
            stat: f.static_friction_n,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_spec_parses_and_validates() {
        let c = ArmConfig::from_toml_str(DEFAULT_ARM_TOML).unwrap();
        assert_eq!(c.link1.spheres, 10);
        assert_eq!(c.link2.spheres, 5);
        assert_eq!(c, ArmConfig::default());
    }

    #[test]
    fn the_spec_keeps_the_paper_values() {
        let c = ArmConfig::default();
        let pi = std::f64::consts::PI;
        assert_eq!(c.theta_min, [-pi, -pi, -6.0 * pi / 7.0, -2.0 * pi]);
        assert_eq!(c.theta_max, [pi, pi, 6.0 * pi / 7.0, 2.0 * pi]);
        // eq. 22
        let t0 = [
            [0.0, 0.0, -1.0, 0.0],
            [0.0, -1.0, 0.0, 200.0],
            [-1.0, 0.0, 0.0, 400.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        assert_eq!(c.base, t0);
    }

    #[test]
    fn integers_are_accepted_for_reals() {
        let s = DEFAULT_ARM_TOML.replace("sphere_radius_mm = 25.0", "sphere_radius_mm = 20");
        assert_eq!(ArmConfig::from_toml_str(&s).unwrap().sphere_radius_mm, 20.0);
    }

    #[test]
    fn a_config_survives_a_toml_round_trip() {
        let c = ArmConfig::default();
        let text = toml::to_string(&c).unwrap();
        assert_eq!(ArmConfig::from_toml_str(&text).unwrap(), c);
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let s = format!("{DEFAULT_ARM_TOML}\nspeed = 3\n");
        assert!(matches!(
            ArmConfig::from_toml_str(&s),
            Err(ArmError::Toml(_))
        ));
    }

    #[test]
    fn each_bad_field_is_named() {
        let base = ArmConfig::default();
        type Edit = Box<dyn Fn(&mut ArmConfig)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|c| c.sphere_radius_mm = 0.0), "sphere_radius_mm"),
            (
                Box::new(|c| c.sphere_radius_mm = f64::NAN),
                "sphere_radius_mm",
            ),
            (Box::new(|c| c.link2.spheres = 0), "link2"),
            (
                Box::new(|c| c.link1.spheres = MAX_SPHERES + 1),
                "link1.spheres",
            ),
            (
                Box::new(|c| c.link1.limits.beta_max = -0.1),
                "link1.limits.beta_max",
            ),
            (
                Box::new(|c| c.link1.initial = vec![SphereAngles::default(); 3]),
                "link1",
            ),
            (
                Box::new(|c| {
                    let mut a = vec![SphereAngles::default(); 5];
                    a[2].beta = 1.0;
                    c.link2.initial = a;
                }),
                "sphere 2 of link `link2`",
            ),
            (
                Box::new(|c| {
                    let mut a = vec![SphereAngles::default(); 5];
                    a[4].gamma = f64::INFINITY;
                    c.link2.initial = a;
                }),
                "link2.initial[4].gamma",
            ),
            (Box::new(|c| c.base[1][3] = f64::NAN), "base[1][3]"),
            (Box::new(|c| c.base[0][0] = 0.5), "base transform"),
            (Box::new(|c| c.base[3][0] = 1.0), "base transform"),
            (
                Box::new(|c| {
                    c.base[0][2] = 1.0;
                }),
                "determinant",
            ),
            (
                Box::new(|c| c.tool_offset_mm[1] = f64::NAN),
                "tool_offset_mm[1]",
            ),
            (Box::new(|c| c.theta_min[2] = 3.0), "theta_min[2]"),
            (Box::new(|c| c.theta_initial[3] = 7.0), "theta_initial[3]"),
            (Box::new(|c| c.theta_max[0] = f64::NAN), "theta_max[0]"),
            (
                Box::new(|c| c.friction.sphere_mass_kg = -1.0),
                "friction.sphere_mass_kg",
            ),
            (
                Box::new(|c| c.friction.payload_kg = -1.0),
                "friction.payload_kg",
            ),
            (
                Box::new(|c| c.friction.static_friction_n = 0.0),
                "friction.static_friction_n",
            ),
            (
                Box::new(|c| c.friction.dynamic_friction_n = c.friction.static_friction_n),
                "dynamic_friction_n",
            ),
        ];
        for (edit, field) in cases {
            let mut c = base.clone();
            edit(&mut c);
            let err = c.validate().expect_err(field).to_string();
            assert!(err.contains(field), "`{err}` does not name `{field}`");
        }
    }

    #[test]
    fn straight_shorthand_expands_to_the_sphere_count() {
        let c = ArmConfig::default();
        assert_eq!(c.link2.initial_angles().len(), 5);
        // One entry bends every sphere alike; an out-of-limit one is refused.
        let mut u = c.clone();
        u.link2.initial = vec![SphereAngles::new(0.0, 0.3, 0.0)];
        assert_eq!(
            u.link2.initial_angles(),
            vec![SphereAngles::new(0.0, 0.3, 0.0); 5]
        );
        assert!(u.validate().is_ok());
        u.link2.initial = vec![SphereAngles::new(0.0, 1.0, 0.0)];
        assert!(u.validate().is_err());
    }
}
