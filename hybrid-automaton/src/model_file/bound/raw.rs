//! The TOML layout of a bound model file, as serde reads it: every value an
//! error may point at keeps its byte span.

use serde::Deserialize;
use toml::Spanned;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBound {
    pub(crate) name: Spanned<String>,
    pub(crate) initial: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    pub(crate) terminal: Vec<Spanned<String>>,
    #[serde(rename = "mode")]
    pub(crate) modes: Vec<RawMode>,
    #[serde(rename = "atom", default)]
    pub(crate) atoms: Vec<RawAtom>,
    #[serde(rename = "edge", default)]
    pub(crate) edges: Vec<RawEdge>,
    #[serde(rename = "variable", default)]
    pub(crate) variables: Vec<RawVariable>,
    #[serde(rename = "reset", default)]
    pub(crate) resets: Vec<RawReset>,
    #[serde(rename = "variant", default)]
    pub(crate) variants: Vec<RawCover>,
    #[serde(rename = "budget", default)]
    pub(crate) budgets: Vec<RawCover>,
    #[serde(rename = "decision", default)]
    pub(crate) decisions: Vec<crate::toml_file::RawDecision>,
}

/// `[[mode]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMode {
    pub(crate) id: Spanned<String>,
    #[serde(default)]
    pub(crate) name: String,
    #[serde(default)]
    pub(crate) meaning: String,
    #[serde(default)]
    pub(crate) flow: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) stay: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) dwell_budget: Option<Spanned<String>>,
}

/// `[[atom]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAtom {
    pub(crate) name: Spanned<String>,
    #[serde(default)]
    pub(crate) reference: Option<String>,
    #[serde(default)]
    pub(crate) meaning: String,
    #[serde(default)]
    pub(crate) over: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) as_printed: Option<bool>,
}

/// `[[edge]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEdge {
    pub(crate) source: Spanned<String>,
    pub(crate) target: Spanned<String>,
    #[serde(default)]
    pub(crate) reference: Option<String>,
    pub(crate) guard: Spanned<String>,
    #[serde(default)]
    pub(crate) reset: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) priority: Option<i32>,
    #[serde(default)]
    pub(crate) update: Option<Spanned<String>>,
}

/// `[[variable]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVariable {
    pub(crate) name: Spanned<String>,
    pub(crate) min: Spanned<String>,
    pub(crate) max: Spanned<String>,
    pub(crate) initial: Spanned<String>,
    #[serde(default)]
    pub(crate) meaning: String,
}

/// `[[reset]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawReset {
    pub(crate) name: Spanned<String>,
    #[serde(default)]
    pub(crate) reference: Option<String>,
    #[serde(default)]
    pub(crate) meaning: String,
    #[serde(default)]
    pub(crate) addition: bool,
}

/// `[[variant]]` and `[[budget]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCover {
    pub(crate) name: Spanned<String>,
    pub(crate) edges: Spanned<Vec<Spanned<String>>>,
    #[serde(default)]
    pub(crate) meaning: String,
    #[serde(default)]
    pub(crate) measure: Option<Spanned<String>>,
    #[serde(default)]
    pub(crate) step: Option<f64>,
}
