//! `[[variant]]` and `[[budget]]`: the declarations over edges that
//! resolve the cycles through them for the verifier. A budget is
//! `Builder::budget`: the executor stops a run that would take its edges
//! once more than `max` in all.

use super::raw::RawFile;
use super::{ModelFileError, Scope};
use crate::expr::Expr;
use crate::system;
use crate::toml_file::Reader;

impl Reader<'_> {
    /// The variants of the file, over its `edges`.
    pub(super) fn variants(
        &self,
        raw: &RawFile,
        edges: &[system::Edge],
        scope: &Scope,
    ) -> Result<Vec<system::Variant>, ModelFileError> {
        // Variants.
        let mut variants = Vec::new();
        for v in &raw.variants {
            let name = v.name.get_ref();
            let f = format!("variant {name}");
            let mut names = Vec::new();
            for e in v.edges.get_ref() {
                if !edges.iter().any(|x| &x.name == e.get_ref()) {
                    return Err(self.error(
                        e.span().start,
                        &format!("{f}: edges"),
                        format!("unknown edge `{}`", e.get_ref()),
                    ));
                }
                names.push(e.get_ref().clone());
            }
            if names.is_empty() {
                return Err(self.error(
                    v.edges.span().start,
                    &format!("{f}: edges"),
                    "a variant needs an edge that decreases it".into(),
                ));
            }
            let field = format!("{f}: measure");
            let measure = self.parse_in(&v.measure, &field, Expr::parse_real)?;
            let start = self.content_start(&v.measure.span());
            let measure = self.bind(&measure, start, &field, scope)?;
            self.discrete_only(&measure, start, &field, scope)?;
            let step = match &v.step {
                Some(st) if !(st.get_ref().is_finite() && *st.get_ref() > 0.0) => {
                    return Err(self.error(
                        st.span().start,
                        &format!("{f}: step"),
                        format!("{} is not a positive number", st.get_ref()),
                    ));
                }
                Some(st) => *st.get_ref(),
                None => 1.0,
            };
            variants.push(system::Variant {
                name: name.clone(),
                edges: names,
                measure: measure.to_string(),
                step,
                meaning: v.meaning.clone(),
            });
        }
        Ok(variants)
    }

    /// The budgets of the file, over its `edges`.
    pub(super) fn budgets(
        &self,
        raw: &RawFile,
        edges: &[system::Edge],
        scope: &Scope,
    ) -> Result<Vec<system::Budget>, ModelFileError> {
        let mut budgets: Vec<system::Budget> = Vec::new();
        for b in &raw.budgets {
            let name = b.name.get_ref();
            let f = format!("budget {name}");
            if budgets.iter().any(|o| &o.name == name) {
                return Err(self.error(
                    b.name.span().start,
                    &f,
                    format!("duplicate budget `{name}`"),
                ));
            }
            let mut ids = Vec::new();
            for e in b.edges.get_ref() {
                let Some(i) = edges.iter().position(|x| &x.name == e.get_ref()) else {
                    let known: Vec<&str> = edges.iter().map(|x| x.name.as_str()).collect();
                    return Err(self.error(
                        e.span().start,
                        &format!("{f}: edges"),
                        format!(
                            "unknown edge `{}` (edges: {})",
                            e.get_ref(),
                            if known.is_empty() {
                                "none".to_string()
                            } else {
                                known.join(", ")
                            }
                        ),
                    ));
                };
                if !ids.contains(&i) {
                    ids.push(i);
                }
            }
            if ids.is_empty() {
                return Err(self.error(
                    b.edges.span().start,
                    &format!("{f}: edges"),
                    "a budget needs an edge that it counts".into(),
                ));
            }
            ids.sort_unstable();
            let field = format!("{f}: max");
            let max = self.number(&b.max, &field, scope)?;
            // Integers up to 2^53 are exact as the f64 a number is read as.
            if !(0.0..=9_007_199_254_740_992.0).contains(&max) || max.fract() != 0.0 {
                return Err(self.error(
                    b.max.span().start,
                    &field,
                    format!("max {max} is not a number of traversals (an integer, at least 0)"),
                ));
            }
            budgets.push(system::Budget {
                name: name.clone(),
                edges: ids,
                max: max as u64,
                meaning: b.meaning.clone(),
            });
        }
        Ok(budgets)
    }
}
