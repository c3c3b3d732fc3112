//! Overrides of a struct's defaults by a TOML table, checked against the
//! default's own shape.

use super::error::ScenarioError;
use super::source::{Source, join_key, shown_key};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::Path;

/// `default` with the keys of `table` replaced, checked against `default`'s
/// own shape: `default` is serialised to a TOML table; every key of `table`
/// must exist in it (recursively: nested tables are merged key by key, an
/// array is replaced whole and its elements checked against the default's
/// elements); an integer is accepted where the default has a float; any other
/// change of type is an error. The result is deserialised back into `T`.
///
/// Errors name `section.key` (e.g. `controller.r_th`) and, through `source`,
/// the line where the key is written. Keys whose default is `None` are not
/// serialised and so cannot be overridden (they read as unknown).
/// Validation of the values themselves (e.g. `theta_min` below `theta_max`)
/// is left to `T`'s own `validate()`; wrap its message with
/// [`Source::invalid`].
pub fn apply_overrides<T: Serialize + DeserializeOwned>(
    default: &T,
    table: &toml::Table,
    section: &str,
    source: &Source,
) -> Result<T, ScenarioError> {
    let base = toml::Table::try_from(default).map_err(|e| {
        source.invalid(
            section,
            format!("the default cannot be written as a TOML table: {e}"),
        )
    })?;
    let merged = merge_table(&base, table, section, source)?;
    let text = toml::to_string(&merged).map_err(|e| {
        source.invalid(
            section,
            format!("the overridden values cannot be written as TOML: {e}"),
        )
    })?;
    let generated = Source::parse_checked(Path::new(section), &text, false)?;
    toml::from_str(&text).map_err(|e| generated.serde_error(&e, section, source))
}

fn key_list(t: &toml::Table) -> String {
    t.keys()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a datetime",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

fn merge_table(
    base: &toml::Table,
    over: &toml::Table,
    path: &str,
    source: &Source,
) -> Result<toml::Table, ScenarioError> {
    let mut out = base.clone();
    for (key, value) in over {
        let field = join_key(path, key);
        let Some(template) = base.get(key) else {
            let expected = key_list(base);
            return Err(ScenarioError::UnknownKey {
                at: source.locate(&field),
                field: shown_key(field),
                expected,
            });
        };
        let merged = coerce(template, value, &field, source, true)?;
        out.insert(key.clone(), merged);
    }
    Ok(out)
}

/// `over` checked against the type of `template` (tables merged when
/// `merge`, else checked key by key).
fn coerce(
    template: &toml::Value,
    over: &toml::Value,
    field: &str,
    source: &Source,
    merge: bool,
) -> Result<toml::Value, ScenarioError> {
    use toml::Value as V;
    let wrong = || ScenarioError::WrongType {
        at: source.locate(field),
        field: field.to_string(),
        message: format!(
            "expected {}, found {}",
            type_name(template),
            type_name(over)
        ),
    };
    Ok(match (template, over) {
        (V::Table(t), V::Table(o)) => {
            if merge {
                V::Table(merge_table(t, o, field, source)?)
            } else {
                let mut checked = toml::Table::new();
                for (k, v) in o {
                    let f = join_key(field, k);
                    let Some(tv) = t.get(k) else {
                        let expected = key_list(t);
                        return Err(ScenarioError::UnknownKey {
                            at: source.locate(&f),
                            field: f,
                            expected,
                        });
                    };
                    checked.insert(k.clone(), coerce(tv, v, &f, source, false)?);
                }
                V::Table(checked)
            }
        }
        (V::Array(t), V::Array(o)) => {
            let mut items = Vec::with_capacity(o.len());
            for (i, item) in o.iter().enumerate() {
                let f = format!("{field}[{}]", i + 1);
                match t.get(i).or(t.first()) {
                    Some(tt) => items.push(coerce(tt, item, &f, source, false)?),
                    None => items.push(item.clone()),
                }
            }
            V::Array(items)
        }
        (V::Float(_), V::Integer(i)) => V::Float(*i as f64),
        (V::Float(_), V::Float(f)) if !f.is_finite() => {
            return Err(ScenarioError::NonFinite {
                at: source.locate(field),
                field: field.to_string(),
                value: f.to_string(),
            });
        }
        (V::Float(_), V::Float(_))
        | (V::Integer(_), V::Integer(_))
        | (V::String(_), V::String(_))
        | (V::Boolean(_), V::Boolean(_))
        | (V::Datetime(_), V::Datetime(_)) => over.clone(),
        _ => return Err(wrong()),
    })
}
