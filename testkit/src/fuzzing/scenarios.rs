//! The `scenario_file` target: any text read as a scenario file is one clean
//! error or a run.

use hybrid_robot::arm::DeformableArm;
use hybrid_robot::automaton::{Limits, TraceLevel};
use hybrid_robot::controller::{self};
use hybrid_robot::scenario::{Scenario, ScenarioError};
use std::fmt;
use std::path::Path;

use super::paths::{HARNESS_MAX_STEPS, check_outcome};

/// The input of the `scenario_file` target: the text of a scenario file
/// (read as `fuzz.toml`).
#[derive(Clone, PartialEq)]
pub struct ScenarioCase {
    /// The TOML text.
    pub text: String,
}

impl fmt::Debug for ScenarioCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ScenarioCase {{ text: {:?}.to_string() }}", self.text)
    }
}

/// Most targets a scenario may have for [`check_scenario_text`] to run it
/// (a longer path is parsed and validated only: one fuzz input must stay cheap).
pub const MAX_RUN_TARGETS: usize = 100;

/// Most spheres per link for [`check_scenario_text`] to build the arm (the
/// arm accepts any count; a billion spheres would exhaust the memory).
pub const MAX_RUN_SPHERES: usize = 200;

/// What [`check_scenario_text`] did with a scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioVerdict {
    /// Rejected with this message.
    Rejected(String),
    /// Valid, but too big to run here (more than [`MAX_RUN_TARGETS`] targets
    /// or [`MAX_RUN_SPHERES`] spheres in a link).
    NotRun,
    /// Valid and run; its final mode.
    Ran(String),
}

/// Checks that `text` as a scenario file is either a clean error or a valid
/// run:
///
/// - parsing never panics; an error is one line that starts with the file
///   name (`fuzz.toml`), points at a line of the text if it names one, and
///   names a field when it has one;
/// - a parsed scenario gives the run it asks for ([`Scenario::run_config`]:
///   controller parameters, an arm and a camera that validate) or is
///   rejected with a clean error naming the file and the field;
/// - a valid scenario of at most [`MAX_RUN_TARGETS`] targets runs and passes
///   the run checks of [`check_random_path`](super::paths::check_random_path). Its budget is the scenario's,
///   capped at the proportional default and at [`HARNESS_MAX_STEPS`] so
///   that one input stays cheap; a run stopped by that budget is accepted.
pub fn check_scenario_text(text: &str) -> Result<ScenarioVerdict, String> {
    let file = Path::new("fuzz.toml");
    let scenario = match Scenario::from_toml_str(text, file) {
        Ok(s) => s,
        Err(e) => return clean_error(text, &e).map(ScenarioVerdict::Rejected),
    };
    if scenario.targets.is_empty() {
        return Err("a valid scenario has no target".into());
    }
    if scenario.targets.iter().flatten().any(|v| !v.is_finite()) {
        return Err("a valid scenario has a non-finite target".into());
    }
    let mut cfg = match scenario.run_config() {
        Ok(cfg) => cfg,
        Err(e) => return clean_error(text, &e).map(ScenarioVerdict::Rejected),
    };
    if cfg.path.len() > MAX_RUN_TARGETS
        || cfg.arm.link1.spheres > MAX_RUN_SPHERES
        || cfg.arm.link2.spheres > MAX_RUN_SPHERES
    {
        return Ok(ScenarioVerdict::NotRun);
    }
    if let Err(e) = DeformableArm::new(cfg.arm.clone()) {
        return clean_message(&e.to_string()).map(ScenarioVerdict::Rejected);
    }
    let cap = cfg.default_limits();
    let asked = cfg.limits.unwrap_or(cap);
    cfg.limits = Some(Limits {
        max_steps: asked.max_steps.min(cap.max_steps).min(HARNESS_MAX_STEPS),
        max_jumps: asked.max_jumps.min(cap.max_jumps),
    });
    cfg.trace = TraceLevel::Full;
    let out = match controller::run(&cfg) {
        Ok(out) => out,
        Err(e) => return clean_message(&e.to_string()).map(ScenarioVerdict::Rejected),
    };
    check_outcome(&cfg, &out)?;
    Ok(ScenarioVerdict::Ran(out.final_mode.id().to_string()))
}

/// A clean message: one non-empty line.
fn clean_message(msg: &str) -> Result<String, String> {
    if msg.trim().is_empty() || msg.contains('\n') {
        return Err(format!("the error message is not one line: {msg:?}"));
    }
    Ok(msg.to_string())
}

/// A clean scenario error: one line, starting with the file name, pointing
/// into the text, naming a non-empty field.
fn clean_error(text: &str, e: &ScenarioError) -> Result<String, String> {
    let msg = clean_message(&e.to_string())?;
    if !msg.starts_with("fuzz.toml") {
        return Err(format!("the error does not name the file: {msg:?}"));
    }
    let lines = text.split('\n').count();
    if let Some(line) = e.location().and_then(|l| l.line)
        && (line == 0 || line > lines)
    {
        return Err(format!(
            "the error points at line {line} of {lines}: {msg:?}"
        ));
    }
    if e.field().is_some_and(|f| f.trim().is_empty()) {
        return Err(format!("the error names an empty field: {msg:?}"));
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn scenario_texts_are_errors_or_runs() {
        let type2 = include_str!("../../../spec/scenarios/type2-long-line.toml");
        assert_eq!(
            check_scenario_text(type2),
            Ok(ScenarioVerdict::Ran("q5".into()))
        );
        let Ok(ScenarioVerdict::Rejected(msg)) = check_scenario_text("[[path") else {
            panic!("malformed TOML must be rejected");
        };
        assert!(msg.starts_with("fuzz.toml:1: "), "{msg}");
        let many = format!(
            "[path]\ntargets = [{}]\n",
            vec!["[-540, 200, 400]"; 101].join(", ")
        );
        assert_eq!(check_scenario_text(&many), Ok(ScenarioVerdict::NotRun));
        let bad = "[path]\ntargets = [[-540, 200, 400]]\n[controller]\nr_th_mm = -1\n";
        assert!(matches!(
            check_scenario_text(bad),
            Ok(ScenarioVerdict::Rejected(_))
        ));
    }

    #[test]
    fn unclean_errors_are_caught() {
        let e = ScenarioError::Invalid {
            at: hybrid_robot::scenario::Location {
                file: "fuzz.toml".into(),
                line: Some(9),
            },
            field: "path".into(),
            message: "two\nlines".into(),
        };
        assert!(clean_error("a\nb", &e).is_err(), "two lines");
        let e = ScenarioError::Invalid {
            at: hybrid_robot::scenario::Location {
                file: "fuzz.toml".into(),
                line: Some(9),
            },
            field: "path".into(),
            message: "one line".into(),
        };
        assert!(clean_error("a\nb", &e).is_err(), "line 9 of 2");
        assert!(clean_error(&"\n".repeat(9), &e).is_ok());
        let e = ScenarioError::Invalid {
            at: hybrid_robot::scenario::Location {
                file: "other.toml".into(),
                line: None,
            },
            field: "path".into(),
            message: "one line".into(),
        };
        assert!(clean_error("", &e).is_err(), "another file");
    }
}
