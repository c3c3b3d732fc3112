//! A scenario as the run it asks for: the one conversion from a
//! [`Scenario`] to a [`RunConfig`], used by `run`, the campaign's replays
//! and the fuzz harness alike.

use super::error::ScenarioError;
use super::file::Scenario;
use crate::arm::{ArmConfig, ArmError};
use crate::automaton::Limits;
use crate::controller::{ControllerError, ControllerParams, PayloadPlan, RunConfig};
use nalgebra::Vector3;

impl Scenario {
    /// The run this scenario asks for: the default controller and arm with
    /// the scenario's `[controller]` and `[arm]` overrides, both validated
    /// (an error names the file, the field and the line of its key), the
    /// camera, the payload and the executor's limits from the file's
    /// `[budget]` table (a key left out keeps the default for the path,
    /// [`RunConfig::default_limits`]).
    pub fn run_config(&self) -> Result<RunConfig, ScenarioError> {
        let params: ControllerParams = self.controller_with(&ControllerParams::default())?;
        params.validate().map_err(|e| match e {
            ControllerError::Param { field, message } => {
                self.source.invalid(&format!("controller.{field}"), message)
            }
            other => self.source.invalid("controller", other),
        })?;
        let arm: ArmConfig = self.arm_with(&ArmConfig::default())?;
        arm.validate().map_err(|e| {
            let (field, message) = arm_error_field(&e, &self.arm);
            self.source.invalid(&field, message)
        })?;
        let path: Vec<Vector3<f64>> = self.targets.iter().map(|p| Vector3::from(*p)).collect();
        let mut cfg = RunConfig::new(&self.name, path);
        cfg.arm = arm;
        cfg.params = params;
        cfg.camera_noise_mm = self.camera.noise_sigma_mm;
        cfg.camera_seed = self.camera.seed;
        cfg.payload = self.payload.as_ref().map(|p| PayloadPlan {
            kg: p.kg,
            from_target: p.from_target,
        });
        let b = &self.budget;
        if b.max_steps.is_some() || b.max_jumps.is_some() {
            let default = cfg.default_limits();
            cfg.limits = Some(Limits {
                max_steps: b.max_steps.unwrap_or(default.max_steps),
                max_jumps: b.max_jumps.unwrap_or(default.max_jumps),
            });
        }
        Ok(cfg)
    }
}

/// The scenario field (`arm.…`, indices 1-based as in scenario messages)
/// and the message for an error of [`ArmConfig::validate`]; `overrides` is
/// the scenario's `[arm]` table, used to point at the key the file wrote
/// when two keys contradict each other.
pub fn arm_error_field(e: &ArmError, overrides: &toml::Table) -> (String, String) {
    let written = |a: &str, b: &str| {
        if overrides.contains_key(a) || !overrides.contains_key(b) {
            a.to_string()
        } else {
            b.to_string()
        }
    };
    match e {
        ArmError::NonFinite { field, value } => (
            format!("arm.{}", one_based(field)),
            format!("must be a finite number, got {value}"),
        ),
        ArmError::NotPositive { field, value } => (
            format!("arm.{}", one_based(field)),
            format!("must be positive, got {value}"),
        ),
        ArmError::Negative { field, value } => (
            format!("arm.{}", one_based(field)),
            format!("must not be negative, got {value}"),
        ),
        ArmError::TooLarge { field, value, max } => (
            format!("arm.{}", one_based(field)),
            format!("must be at most {max}, got {value}"),
        ),
        ArmError::NoSpheres { link } => (
            format!("arm.{link}.spheres"),
            "must be positive, got 0".into(),
        ),
        ArmError::ShapeCount {
            link,
            expected,
            got,
        } => (
            format!("arm.{link}.initial"),
            format!("link `{link}` has {expected} spheres but {got} angle triples were given"),
        ),
        ArmError::AngleOutsideLimits {
            link,
            sphere,
            angles,
            limits,
        } => (
            format!("arm.{link}.initial[{}]", sphere + 1),
            format!(
                "angles {angles:?} are outside the limits {limits:?} (alpha_max, beta_max, gamma_max)"
            ),
        ),
        ArmError::JointRange { joint, min, max } => {
            let k = joint + 1;
            let key = written("theta_min", "theta_max");
            (
                format!("arm.{key}[{k}]"),
                format!("theta_min[{k}] = {min} is not below theta_max[{k}] = {max}"),
            )
        }
        ArmError::InitialJointOutside {
            joint,
            value,
            min,
            max,
        } => {
            let k = joint + 1;
            let key = if overrides.contains_key("theta_initial") {
                "theta_initial".to_string()
            } else {
                written("theta_min", "theta_max")
            };
            (
                format!("arm.{key}[{k}]"),
                format!("theta_initial[{k}] = {value} is outside [{min}, {max}]"),
            )
        }
        ArmError::FrictionOrder { dynamic, stat } => {
            let f = overrides.get("friction").and_then(|v| v.as_table());
            let key = match f {
                Some(t)
                    if t.contains_key("static_friction_n")
                        && !t.contains_key("dynamic_friction_n") =>
                {
                    "static_friction_n"
                }
                _ => "dynamic_friction_n",
            };
            (
                format!("arm.friction.{key}"),
                format!(
                    "dynamic_friction_n = {dynamic} is not below static_friction_n = {stat} (Assumption 1)"
                ),
            )
        }
        ArmError::NotRigid { reason } => (
            "arm.base".into(),
            format!("the base transform T0 is not rigid: {reason}"),
        ),
        other => ("arm".into(), other.to_string()),
    }
}

/// `theta_min[0]` → `theta_min[1]`, `base[1][2]` → `base[2][3]`: the arm's
/// 0-based indices as the 1-based ones of scenario messages.
fn one_based(field: &str) -> String {
    let mut out = String::with_capacity(field.len() + 2);
    let mut rest = field;
    while let Some(open) = rest.find('[') {
        out.push_str(&rest[..=open]);
        rest = &rest[open + 1..];
        let close = rest.find(']').unwrap_or(rest.len());
        match rest[..close].parse::<usize>() {
            Ok(i) => out.push_str(&(i + 1).to_string()),
            Err(_) => out.push_str(&rest[..close]),
        }
        rest = &rest[close..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::LinkId;

    #[test]
    fn arm_fields_become_one_based_scenario_fields() {
        assert_eq!(one_based("theta_min[0]"), "theta_min[1]");
        assert_eq!(one_based("base[1][2]"), "base[2][3]");
        assert_eq!(
            one_based("link1.initial[3].alpha"),
            "link1.initial[4].alpha"
        );
        assert_eq!(one_based("sphere_radius_mm"), "sphere_radius_mm");
        assert_eq!(one_based("odd[x]"), "odd[x]");
    }

    #[test]
    fn every_arm_error_names_an_arm_field() {
        let none = toml::Table::new();
        let errors = [
            ArmError::NotPositive {
                field: "sphere_radius_mm".into(),
                value: 0.0,
            },
            ArmError::JointRange {
                joint: 2,
                min: 3.0,
                max: 1.0,
            },
            ArmError::FrictionOrder {
                dynamic: 5.0,
                stat: 4.0,
            },
            ArmError::NoSpheres {
                link: LinkId::Link2,
            },
        ];
        let fields: Vec<String> = errors.iter().map(|e| arm_error_field(e, &none).0).collect();
        assert_eq!(
            fields,
            [
                "arm.sphere_radius_mm",
                "arm.theta_min[3]",
                "arm.friction.dynamic_friction_n",
                "arm.link2.spheres"
            ]
        );
        // The key the file wrote is the one named.
        let mut only_max = toml::Table::new();
        only_max.insert("theta_max".into(), toml::Value::Array(vec![]));
        assert_eq!(arm_error_field(&errors[1], &only_max).0, "arm.theta_max[3]");
    }
}
