//! The verifier's settings and the options of one run.

use super::sample::Sampler;
use crate::automaton::{EdgeCount, EdgeId};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Debug;

/// Plain settings of the verifier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerifyConfig {
    /// Most atoms one check's formula may mention; beyond, the check is
    /// [`Verdict::Unverified`] and says so. The SAT search has no blow-up
    /// in the atoms alone, so the default (4096) is a guard against
    /// runaway models, not a working limit. The termination analysis
    /// enumerates a mode's assignments, for at most 16 atoms.
    ///
    /// [`Verdict::Unverified`]: super::Verdict::Unverified
    pub max_atoms: usize,
    /// Most gap or counterexample witnesses listed per check.
    pub max_witnesses: usize,
    /// A hint to the float search only: when the largest margin of the
    /// strict rows is at or below it, multipliers proving "no point" are
    /// looked for before points. It decides nothing: every answer rests on
    /// a certificate checked in exact arithmetic (see the module docs).
    pub lp_tolerance: f64,
    /// Seed of the concrete search.
    pub seed: u64,
    /// Most abstract states `(mode, variables, budgets used)` explored to
    /// confirm a termination witness.
    pub max_states: usize,
}

impl Default for VerifyConfig {
    fn default() -> Self {
        VerifyConfig {
            max_atoms: 4096,
            max_witnesses: 8,
            lp_tolerance: 1e-7,
            seed: 0x5eed,
            max_states: 200_000,
        }
    }
}

/// What [`verify`] needs beyond the automaton: settings, the samplers of
/// the search for opaque atoms, and runs whose edge coverage to report.
///
/// [`verify`]: super::verify()
pub struct VerifyOptions<X> {
    /// Plain settings.
    pub config: VerifyConfig,
    pub(crate) generators: Vec<(Box<dyn Sampler<X>>, u32)>,
    pub(crate) debug: Option<fn(&X) -> String>,
    pub(crate) clone: Option<fn(&X) -> X>,
    pub(crate) coverage: Option<BTreeMap<EdgeId, u64>>,
    pub(crate) collect: bool,
}

impl<X> Default for VerifyOptions<X> {
    fn default() -> Self {
        VerifyOptions {
            config: VerifyConfig::default(),
            generators: Vec::new(),
            debug: None,
            clone: None,
            coverage: None,
            collect: false,
        }
    }
}

fn debug_text<X: Debug>(x: &X) -> String {
    format!("{x:?}")
}

impl<X: 'static> VerifyOptions<X> {
    /// Default settings, no search, no coverage.
    pub fn new() -> Self {
        Self::default()
    }

    /// Replaces the settings.
    pub fn config(mut self, config: VerifyConfig) -> Self {
        self.config = config;
        self
    }

    /// Adds a search: `cases` states drawn from `sampler` (deterministically,
    /// from [`VerifyConfig::seed`], through one [`SearchRng`] that the
    /// samplers draw from in the order they were added) are used to realise
    /// symbolic witnesses and to try to break relations. May be called
    /// several times. A draw of `None` counts as a case with no state.
    ///
    /// [`SearchRng`]: super::SearchRng
    pub fn search(mut self, sampler: impl Sampler<X> + 'static, cases: u32) -> Self
    where
        X: Clone + Debug,
    {
        self.generators.push((Box::new(sampler), cases));
        self.debug = Some(debug_text::<X>);
        self.clone = Some(X::clone);
        self
    }

    /// Keeps every question the exact decision procedure was asked, with
    /// its answer and certificate, in [`Report::questions`] (off by
    /// default: a model asks thousands).
    ///
    /// [`Report::questions`]: super::Report::questions
    pub fn collect_questions(mut self, on: bool) -> Self {
        self.collect = on;
        self
    }

    /// Adds the edge counts of one run (`Run::edge_counts`) to the coverage
    /// check; with none added, coverage is not checked.
    pub fn coverage<'c>(mut self, edge_counts: impl IntoIterator<Item = &'c EdgeCount>) -> Self {
        let map = self.coverage.get_or_insert_with(BTreeMap::new);
        for c in edge_counts {
            *map.entry(c.edge).or_insert(0) += c.count;
        }
        self
    }
}
