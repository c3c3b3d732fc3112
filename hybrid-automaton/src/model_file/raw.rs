//! The TOML layout of a model file, as serde reads it: every value that an
//! error may have to point at keeps its byte span ([`toml::Spanned`]).

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFile {
    pub(crate) model: RawModel,
    #[serde(default)]
    pub(crate) parameters: BTreeMap<String, Spanned<f64>>,
    #[serde(default, rename = "mode")]
    pub(crate) modes: Vec<RawMode>,
    #[serde(default, rename = "edge")]
    pub(crate) edges: Vec<RawEdge>,
    #[serde(default, rename = "relation")]
    pub(crate) relations: Vec<RawRelation>,
    #[serde(default)]
    pub(crate) discrete: Vec<RawDiscrete>,
    #[serde(default, rename = "variant")]
    pub(crate) variants: Vec<RawVariant>,
    #[serde(default, rename = "budget")]
    pub(crate) budgets: Vec<RawBudget>,
    #[serde(default, rename = "let")]
    pub(crate) lets: Vec<RawLet>,
    #[serde(default)]
    pub(crate) initial: Vec<RawRegion>,
    #[serde(default)]
    pub(crate) forbidden: Vec<RawRegion>,
    #[serde(default, rename = "decision")]
    pub(crate) decisions: Vec<crate::toml_file::RawDecision>,
}

/// `[model]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawModel {
    pub(crate) name: Spanned<String>,
    pub(crate) variables: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    pub(crate) ending: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) horizon: Option<Spanned<f64>>,
    #[serde(default)]
    pub(crate) step: Option<Spanned<f64>>,
    #[serde(default)]
    pub(crate) max_jumps: Option<Spanned<u64>>,
    #[serde(default)]
    pub(crate) zeno: Option<Spanned<String>>,
}

/// `[[mode]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMode {
    pub(crate) name: Spanned<String>,
    #[serde(default)]
    pub(crate) flow: Option<Spanned<Vec<Spanned<String>>>>,
    #[serde(default)]
    pub(crate) map: Option<Spanned<Vec<Spanned<String>>>>,
    #[serde(default)]
    pub(crate) period: Option<Spanned<f64>>,
    #[serde(default)]
    pub(crate) invariant: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) terminal: bool,
    #[serde(default)]
    pub(crate) dwell_budget: Option<Spanned<u64>>,
    #[serde(default)]
    pub(crate) stop: Option<Spanned<String>>,
}

/// `[[edge]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEdge {
    pub(crate) name: Spanned<String>,
    pub(crate) from: Spanned<String>,
    pub(crate) to: Spanned<String>,
    #[serde(default)]
    pub(crate) guard: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) reset: Vec<Spanned<String>>,
    #[serde(default)]
    pub(crate) update: Vec<Spanned<String>>,
    #[serde(default)]
    pub(crate) priority: Option<i32>,
}

/// `[[initial]]` and `[[forbidden]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRegion {
    pub(crate) modes: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    pub(crate) set: Option<Spanned<String>>,
}

/// `[[relation]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRelation {
    pub(crate) name: Spanned<String>,
    pub(crate) holds: Spanned<String>,
}

/// A number written as a number or as an expression over the parameters.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawNumber {
    Int(i64),
    Float(f64),
    Expr(String),
}

/// `[[discrete]]`: a discrete variable (a counter).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDiscrete {
    pub(crate) name: Spanned<String>,
    #[serde(default)]
    pub(crate) kind: Option<Spanned<String>>,
    pub(crate) min: Spanned<RawNumber>,
    pub(crate) max: Spanned<RawNumber>,
    pub(crate) initial: Spanned<RawNumber>,
    #[serde(default)]
    pub(crate) meaning: String,
}

/// `[[variant]]`: a measure over the discrete variables that the listed
/// edges decrease.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVariant {
    pub(crate) name: Spanned<String>,
    pub(crate) edges: Spanned<Vec<Spanned<String>>>,
    pub(crate) measure: Spanned<String>,
    #[serde(default)]
    pub(crate) step: Option<Spanned<f64>>,
    #[serde(default)]
    pub(crate) meaning: String,
}

/// `[[budget]]`: the listed edges may be taken at most `max` times in all
/// in one run.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBudget {
    pub(crate) name: Spanned<String>,
    pub(crate) edges: Spanned<Vec<Spanned<String>>>,
    pub(crate) max: Spanned<RawNumber>,
    #[serde(default)]
    pub(crate) meaning: String,
}

/// `[[let]]`: a name for a real expression, substituted where it is used.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLet {
    pub(crate) name: Spanned<String>,
    pub(crate) value: Spanned<String>,
    /// What it stands for, in words: for the file's readers only, since
    /// nothing of a let is left once it is substituted.
    #[serde(default)]
    #[allow(dead_code)]
    pub(crate) meaning: String,
}
