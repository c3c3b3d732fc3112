//! `[[variant]]`: the declarations over edges that resolve the cycles
//! through them for the verifier.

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
}
