//! `apply_overrides`: the `[controller]` and `[arm]` tables of a scenario
//! applied to a default struct, with errors naming `section.key` and the line.

use hybrid_robot::scenario::{Scenario, ScenarioError, Source, apply_overrides};
use proptest::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Semantics {
    Paper,
    Default,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Probe {
    size_rad: f64,
    count: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    r_th: f64,
    epsilon_max: f64,
    theta_min: [f64; 4],
    semantics: Semantics,
    probe: Probe,
    weights: Vec<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            r_th: 3.0,
            epsilon_max: 1.5,
            theta_min: [-1.0, -2.0, -3.0, -4.0],
            semantics: Semantics::Default,
            probe: Probe {
                size_rad: 0.01,
                count: 4,
            },
            weights: vec![1.0, 1.0, 2.0, 1.0],
        }
    }
}

fn scenario(overrides: &str) -> Scenario {
    let text = format!("[path]\ntargets = [[1, 2, 3]]\n\n{overrides}");
    Scenario::from_toml_str(&text, Path::new("spec/x.toml")).unwrap()
}

fn apply(overrides: &str) -> Result<Params, ScenarioError> {
    scenario(overrides).controller_with(&Params::default())
}

#[test]
fn no_table_gives_the_default() {
    assert_eq!(apply("").unwrap(), Params::default());
    assert_eq!(apply("[controller]\n").unwrap(), Params::default());
}

#[test]
fn values_replace_the_defaults_and_integers_widen_to_floats() {
    let p = apply("[controller]\nr_th = 2\nsemantics = \"paper\"\nweights = [1, 2]\n").unwrap();
    assert_eq!(p.r_th, 2.0);
    assert_eq!(p.semantics, Semantics::Paper);
    assert_eq!(p.weights, vec![1.0, 2.0]);
    assert_eq!(p.epsilon_max, 1.5, "untouched");
}

#[test]
fn nested_tables_merge_key_by_key() {
    let p = apply("[controller.probe]\nsize_rad = 0.02\n").unwrap();
    assert_eq!(
        p.probe,
        Probe {
            size_rad: 0.02,
            count: 4
        }
    );
}

#[test]
fn unknown_keys_name_the_field_path_and_line() {
    let e = apply("[controller]\nr_th = 1.5\nr_thh = 2\n").unwrap_err();
    assert!(matches!(e, ScenarioError::UnknownKey { .. }));
    let msg = e.to_string();
    assert!(
        msg.starts_with("spec/x.toml:6: controller.r_thh: unknown key"),
        "{msg}"
    );
    assert!(msg.contains("`r_th`"), "lists the allowed keys: {msg}");
    let e = apply("[controller.probe]\nsize = 1\n").unwrap_err();
    assert_eq!(e.field(), Some("controller.probe.size"));
    assert_eq!(e.location().unwrap().line, Some(5));
}

#[test]
fn type_errors_name_the_field_and_line() {
    let e = apply("[controller]\nr_th = \"small\"\n").unwrap_err();
    assert!(matches!(e, ScenarioError::WrongType { .. }));
    assert_eq!(
        e.to_string(),
        "spec/x.toml:5: controller.r_th: expected a float, found a string"
    );
    let e = apply("[controller]\nprobe = 3\n").unwrap_err();
    assert_eq!(e.field(), Some("controller.probe"));
    let e = apply("[controller.probe]\ncount = 1.5\n").unwrap_err();
    assert_eq!(e.field(), Some("controller.probe.count"));
    let e = apply("[controller]\ntheta_min = [1, 2, \"x\", 4]\n").unwrap_err();
    assert_eq!(e.field(), Some("controller.theta_min[3]"));
    assert_eq!(e.location().unwrap().line, Some(5));
}

#[test]
fn errors_found_when_deserialising_back_name_the_field_too() {
    let e = apply("[controller]\n\nsemantics = \"fast\"\n").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("spec/x.toml:6: controller.semantics: unknown variant `fast`"),
        "{msg}"
    );
    let e = apply("[controller]\ntheta_min = [1, 2, 3]\n").unwrap_err();
    assert_eq!(e.field(), Some("controller.theta_min"), "{e}");
    assert_eq!(e.location().unwrap().line, Some(5));
    let e = apply("[controller.probe]\ncount = -1\n").unwrap_err();
    assert_eq!(e.field(), Some("controller.probe.count"), "{e}");
}

#[test]
fn the_owners_validation_messages_are_wrapped_with_file_and_line() {
    let s = scenario("[arm]\ntheta_min = [4, 0, 0, 0]\n");
    let e = s.source.invalid(
        "arm.theta_min",
        "theta_min[1] = 4 is above theta_max[1] = 3.14",
    );
    assert_eq!(
        e.to_string(),
        "spec/x.toml:5: arm.theta_min: theta_min[1] = 4 is above theta_max[1] = 3.14"
    );
    // a field not written in the file falls back to its table's line
    let e = s.source.invalid("arm.theta_max", "below theta_min");
    assert_eq!(e.location().unwrap().line, Some(4));
    // and to no line at all when even the table is absent
    let e = s.source.invalid("controller.r_th", "must be positive");
    assert_eq!(
        e.to_string(),
        "spec/x.toml: controller.r_th: must be positive"
    );
}

#[test]
fn inline_sources_have_no_line() {
    let mut t = toml::Table::new();
    t.insert("nope".into(), toml::Value::Integer(1));
    let e = apply_overrides(
        &Params::default(),
        &t,
        "controller",
        &Source::inline("<code>"),
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "<code>: controller.nope: unknown key (expected one of: {})",
            "`epsilon_max`, `probe`, `r_th`, `semantics`, `theta_min`, `weights`"
        )
    );
}

proptest! {
    /// Oracle: overriding one field changes exactly that field.
    #[test]
    fn one_override_changes_exactly_one_field(r_th in -1e6..1e6f64, count in 0u32..1000, i in 0usize..4, th in -10.0..10.0f64) {
        let mut theta = Params::default().theta_min;
        theta[i] = th;
        let text = format!(
            "[controller]\nr_th = {r_th:?}\ntheta_min = [{:?}, {:?}, {:?}, {:?}]\n[controller.probe]\ncount = {count}\n",
            theta[0], theta[1], theta[2], theta[3]
        );
        let p = apply(&text).unwrap();
        let mut want = Params {
            r_th,
            theta_min: theta,
            ..Params::default()
        };
        want.probe.count = count;
        prop_assert_eq!(p, want);
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Limits {
    max_step_mm: f64,
    bound: f64,
}

#[test]
fn an_infinite_default_is_kept_and_a_non_finite_override_from_code_is_refused() {
    let default = Limits {
        max_step_mm: 3.0,
        bound: f64::INFINITY,
    };
    let mut t = toml::Table::new();
    t.insert("max_step_mm".into(), toml::Value::Float(2.0));
    let got = apply_overrides(&default, &t, "controller", &Source::inline("<code>")).unwrap();
    assert_eq!(
        got,
        Limits {
            max_step_mm: 2.0,
            bound: f64::INFINITY
        }
    );
    t.insert("max_step_mm".into(), toml::Value::Float(f64::NAN));
    let e = apply_overrides(&default, &t, "controller", &Source::inline("<code>")).unwrap_err();
    assert!(matches!(e, ScenarioError::NonFinite { .. }), "{e}");
    assert_eq!(e.field(), Some("controller.max_step_mm"));
}
