//! The source's automaton as printed: a bound model without the additions
//! of ours.
//!
//! A bound model file may mark what its source (a paper) does not have:
//! an atom with `as_printed = true|false` (the truth value the source's
//! guards have in its place) and a reset with `addition = true` (the
//! source's edge has the identity there). [`BoundModel::as_printed`]
//! takes them out, with the counters only they read, the updates of those
//! counters and the variants over them, so that what is left is the
//! source's automaton, to verify on its own (does it terminate?).

use super::{BindingKind, BoundModel};
use std::collections::BTreeSet;

/// The names [`BoundModel::as_printed`] took out, by the kind of binding a
/// registry has for them: take them out of the registry too
/// (`Registry::without`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct Removed {
    /// Atoms of ours: name and the value the source has in their place.
    pub atoms: Vec<(String, bool)>,
    /// Counters that only those atoms read.
    pub variables: Vec<String>,
    /// Resets of ours (the source has the identity).
    pub resets: Vec<String>,
    /// Variants over the removed counters.
    pub variants: Vec<String>,
    /// The removed atoms that a registry binds (those with no `over`).
    pub rust_atoms: Vec<String>,
}

impl Removed {
    /// The registry bindings of what was removed (atoms bound to Rust,
    /// variable readers, resets), for `Registry::without`.
    pub fn bindings(&self) -> Vec<(BindingKind, &str)> {
        self.rust_atoms
            .iter()
            .map(|a| (BindingKind::Atom, a.as_str()))
            .chain(
                self.variables
                    .iter()
                    .map(|v| (BindingKind::Variable, v.as_str())),
            )
            .chain(self.resets.iter().map(|r| (BindingKind::Reset, r.as_str())))
            .collect()
    }
}

/// The identifiers of an expression's text (`bends_left >= 1` reads
/// `bends_left`).
fn names_in(text: &str) -> BTreeSet<&str> {
    text.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| {
            w.chars()
                .next()
                .is_some_and(|c| c.is_alphabetic() || c == '_')
        })
        .collect()
}

impl BoundModel {
    /// The model without the additions it marks: every atom with
    /// `as_printed` replaced in the guards and stay conditions by that
    /// value (constants folded: `FAR | (Q1 & NO_BEND_LEFT)` with
    /// `NO_BEND_LEFT = false` is `FAR`), every reset with `addition = true`
    /// replaced by the identity, the counters that only the removed atoms
    /// read dropped with their updates and the variants over them. The
    /// name gains ` (as printed)`. Returns what it removed, which a
    /// registry for the model must not bind.
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::BoundModel;
    /// let text = r#"
    /// name = "loop"
    /// initial = ["a"]
    /// terminal = ["b"]
    /// [[mode]]
    /// id = "a"
    /// flow = "tick"
    /// [[mode]]
    /// id = "b"
    /// [[atom]]
    /// name = "DONE"
    /// [[atom]]
    /// name = "LEFT"
    /// over = "left >= 1"
    /// as_printed = true
    /// [[variable]]
    /// name = "left"
    /// min = "0"
    /// max = "3"
    /// initial = "3"
    /// [[edge]]
    /// source = "a"
    /// target = "a"
    /// guard = "!DONE & LEFT"
    /// update = "left := left - 1"
    /// [[edge]]
    /// source = "a"
    /// target = "b"
    /// guard = "DONE"
    /// [[variant]]
    /// name = "left"
    /// edges = ["a->a"]
    /// measure = "left"
    /// "#;
    /// let model = BoundModel::from_toml_str(text, "loop.toml").unwrap();
    /// let (printed, removed) = model.as_printed();
    /// assert_eq!(printed.guards()["a->a"].to_string(), "!DONE");
    /// assert!(printed.variables.is_empty() && printed.variants.is_empty());
    /// assert_eq!(removed.variables, ["left"]);
    /// ```
    pub fn as_printed(&self) -> (BoundModel, Removed) {
        let mut removed = Removed::default();
        let values: Vec<(String, bool)> = self
            .atoms
            .iter()
            .filter_map(|a| a.as_printed.map(|v| (a.name.clone(), v)))
            .collect();
        let value = |name: &str| values.iter().find(|(n, _)| n == name).map(|&(_, v)| v);
        let mut out = self.clone();
        out.name = format!("{} (as printed)", self.name);
        for g in out.guards.values_mut() {
            *g = g.with_atoms(&value);
        }
        for e in &mut out.edges {
            if let Some(g) = out.guards.get(&e.label()) {
                e.guard = g.to_string();
            }
        }
        for m in &mut out.modes {
            m.stay = m.stay.with_atoms(&value);
        }
        // Counters read by a removed atom and by nothing that stays.
        let kept_reads: BTreeSet<&str> = self
            .atoms
            .iter()
            .filter(|a| a.as_printed.is_none())
            .filter_map(|a| a.over.as_deref())
            .flat_map(names_in)
            .collect();
        let dropped: BTreeSet<String> = self
            .atoms
            .iter()
            .filter(|a| a.as_printed.is_some())
            .filter_map(|a| a.over.as_deref())
            .flat_map(names_in)
            .filter(|n| !kept_reads.contains(n) && self.variables.iter().any(|v| v.name == *n))
            .map(str::to_string)
            .collect();
        removed.rust_atoms = self
            .atoms
            .iter()
            .filter(|a| a.as_printed.is_some() && a.over.is_none())
            .map(|a| a.name.clone())
            .collect();
        out.atoms.retain(|a| a.as_printed.is_none());
        removed.atoms = values.clone();
        out.variables.retain(|v| !dropped.contains(&v.name));
        removed.variables = dropped.iter().cloned().collect();
        let resets: BTreeSet<String> = self
            .resets
            .iter()
            .filter(|r| r.addition)
            .map(|r| r.name.clone())
            .collect();
        out.resets.retain(|r| !r.addition);
        removed.resets = resets.iter().cloned().collect();
        for e in &mut out.edges {
            if e.reset.as_ref().is_some_and(|r| resets.contains(r)) {
                e.reset = None;
            }
            if let Some(update) = &e.update {
                let kept: Vec<&str> = update
                    .split(';')
                    .map(str::trim)
                    .filter(|a| {
                        let target = a.split(":=").next().unwrap_or("").trim();
                        !a.is_empty() && !dropped.contains(target)
                    })
                    .collect();
                e.update = (!kept.is_empty()).then(|| kept.join("; "));
                if e.update.is_none() {
                    e.update_at = None;
                }
            }
        }
        removed.variants = out
            .variants
            .iter()
            .filter(|c| {
                c.measure
                    .as_deref()
                    .is_some_and(|m| names_in(m).iter().any(|n| dropped.contains(*n)))
            })
            .map(|c| c.name.clone())
            .collect();
        out.variants.retain(|c| !removed.variants.contains(&c.name));
        (out, removed)
    }
}
