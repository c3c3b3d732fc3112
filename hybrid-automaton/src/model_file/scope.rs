//! The names of a model file: its real variables, its parameters (with the
//! overrides of `--set`) and its discrete variables, the [`Scope`] every
//! expression of the file is bound in.

use super::raw::RawFile;
use super::{ModelFileError, Scope, is_identifier};
use crate::system;
use crate::toml_file::Reader;
use std::collections::BTreeMap;

impl Reader<'_> {
    /// The file's names, and its discrete variables.
    pub(super) fn scope(
        &self,
        raw: &RawFile,
        overrides: &[(String, f64)],
    ) -> Result<(Scope, Vec<system::Discrete>), ModelFileError> {
        let field = |f: &str| format!("model: {f}");
        // Variables.
        let mut variables: Vec<String> = Vec::new();
        for v in raw.model.variables.get_ref() {
            let name = v.get_ref();
            if !is_identifier(name) {
                return Err(self.error(
                    v.span().start,
                    &field("variables"),
                    format!("`{name}` is not a name (letters, digits, `_`, not a digit first)"),
                ));
            }
            if variables.contains(name) {
                return Err(self.error(
                    v.span().start,
                    &field("variables"),
                    format!("duplicate variable `{name}`"),
                ));
            }
            variables.push(name.clone());
        }
        if variables.is_empty() {
            return Err(self.error(
                raw.model.variables.span().start,
                &field("variables"),
                "a model needs at least one variable".into(),
            ));
        }
        // Parameters, then the overrides.
        let mut parameters: BTreeMap<String, f64> = BTreeMap::new();
        parameters.insert("pi".into(), std::f64::consts::PI);
        for (name, value) in &raw.parameters {
            let at = value.span().start;
            if !is_identifier(name) {
                return Err(self.error(at, "parameters", format!("`{name}` is not a name")));
            }
            if variables.contains(name) {
                return Err(self.error(
                    at,
                    "parameters",
                    format!("`{name}` is both a variable and a parameter"),
                ));
            }
            if !value.get_ref().is_finite() {
                return Err(self.error(at, "parameters", format!("`{name}` is not finite")));
            }
            parameters.insert(name.clone(), *value.get_ref());
        }
        for (name, value) in overrides {
            if !raw.parameters.contains_key(name) {
                let declared: Vec<&str> = raw.parameters.keys().map(String::as_str).collect();
                return Err(ModelFileError {
                    file: self.file.to_string(),
                    at: None,
                    field: "--set".into(),
                    message: format!(
                        "`{name}` is not a parameter of the model (parameters: {})",
                        if declared.is_empty() {
                            "none".to_string()
                        } else {
                            declared.join(", ")
                        }
                    ),
                });
            }
            if !value.is_finite() {
                return Err(ModelFileError {
                    file: self.file.to_string(),
                    at: None,
                    field: "--set".into(),
                    message: format!("`{name}` = {value} is not finite"),
                });
            }
            parameters.insert(name.clone(), *value);
        }
        // Discrete variables, after the real ones.
        let reals = variables.len();
        let mut discrete_raw = Vec::new();
        for d in &raw.discrete {
            let name = d.name.get_ref();
            let f = format!("discrete {name}");
            if !is_identifier(name) {
                return Err(self.error(d.name.span().start, &f, format!("`{name}` is not a name")));
            }
            if variables.contains(name) || parameters.contains_key(name) {
                return Err(self.error(
                    d.name.span().start,
                    &f,
                    format!("`{name}` is already a variable or a parameter"),
                ));
            }
            variables.push(name.clone());
            discrete_raw.push(d);
        }
        let mut scope = Scope {
            variables,
            reals,
            parameters,
            lets: Vec::new(),
            later: Vec::new(),
        };
        self.lets(raw, &mut scope)?;
        let mut discrete = Vec::new();
        for (k, d) in discrete_raw.into_iter().enumerate() {
            let name = d.name.get_ref();
            let f = format!("discrete {name}");
            let integer = match d.kind.as_ref().map(|k| (k.get_ref().as_str(), k)) {
                None | Some(("int", _)) => true,
                Some(("real", _)) => false,
                Some((other, k)) => {
                    return Err(self.error(
                        k.span().start,
                        &format!("{f}: kind"),
                        format!("`{other}` is not a kind (int or real)"),
                    ));
                }
            };
            let min = self.number(&d.min, &format!("{f}: min"), &scope)?;
            let max = self.number(&d.max, &format!("{f}: max"), &scope)?;
            let initial = self.number(&d.initial, &format!("{f}: initial"), &scope)?;
            if min > max {
                return Err(self.error(
                    d.max.span().start,
                    &format!("{f}: max"),
                    format!("max {max} is below min {min}"),
                ));
            }
            for (v, at, key) in [(min, &d.min, "min"), (max, &d.max, "max")] {
                if integer && v.is_finite() && v.fract() != 0.0 {
                    return Err(self.error(
                        at.span().start,
                        &format!("{f}: {key}"),
                        format!("{key} {v} is not an integer, and `{name}` is an integer counter"),
                    ));
                }
            }
            if !(min..=max).contains(&initial) || (integer && initial.fract() != 0.0) {
                return Err(self.error(
                    d.initial.span().start,
                    &format!("{f}: initial"),
                    format!(
                        "initial {initial} is not {} in [{min}, {max}]",
                        if integer { "an integer" } else { "a value" }
                    ),
                ));
            }
            discrete.push(system::Discrete {
                index: reals + k,
                integer,
                min,
                max,
                initial,
                meaning: d.meaning.clone(),
            });
        }
        Ok((scope, discrete))
    }
}
