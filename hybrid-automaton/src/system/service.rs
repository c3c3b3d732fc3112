//! The model service: a [`Model`] verified the way `hybrid-robot verify
//! MODEL` verifies it, so that a library user gets the command's report
//! from the model alone.

use super::{Model, SystemAutomaton};
use crate::automaton::{AtomKind, BuildError, ResetKind};
use crate::verify::{self, Report, VerifyOptions};

/// States the concrete search draws when a model has opaque atoms or
/// resets (what the command draws).
pub const SEARCH_CASES: u32 = 2_000;

/// A model made ready to verify: its automaton at the model's own step, and
/// the box the concrete search draws in when the LP cannot decide
/// everything.
pub struct Verification {
    /// The automaton to verify ([`Model::automaton_to_verify`] at
    /// [`step_of`](super::simulate::step_of)). Its event tolerance, a
    /// ten-millionth of the step, is how closely the executor locates a
    /// jump in a simulated run; no check of the verifier reads it.
    pub automaton: SystemAutomaton,
    /// Per variable, where the search draws (`None` when every atom is
    /// linear and every reset affine: the LP decides them all).
    pub search_box: Option<Vec<(f64, f64)>>,
}

impl Verification {
    /// The options the command verifies with: the search over
    /// [`search_box`](Self::search_box) with `cases` states (seeded, so the
    /// report is reproducible), the questions kept when `collect`.
    pub fn options(&self, cases: u32, collect: bool) -> VerifyOptions<Vec<f64>> {
        let mut opts = VerifyOptions::new();
        if let Some(b) = &self.search_box {
            let ranges: Vec<std::ops::RangeInclusive<f64>> =
                b.iter().map(|&(lo, hi)| lo..=hi).collect();
            opts = opts.search(ranges, cases);
        }
        opts.collect_questions(collect)
    }
}

impl Model {
    /// The model made ready to verify (see [`Verification`]).
    ///
    /// # Errors
    ///
    /// The [`BuildError`] of the system's automaton (a flow, guard or reset
    /// the executor cannot compile).
    pub fn verification(&self) -> Result<Verification, BuildError> {
        let step = super::simulate::step_of(self);
        let (automaton, _) = self.automaton_to_verify(step, step * 1e-7)?;
        // What the LP cannot decide (a nonlinear comparison, a reset that is
        // not affine where the target's invariant reads it) is searched on
        // states drawn in a box around the model's own numbers.
        let opaque = automaton
            .atoms()
            .any(|a| matches!(a.kind, AtomKind::Opaque))
            || automaton.edges().any(|e| e.reset_kind == ResetKind::Opaque);
        Ok(Verification {
            automaton,
            search_box: opaque.then(|| self.search_box()),
        })
    }

    /// Every check of the verifier on the model, as `hybrid-robot verify
    /// MODEL` runs them ([`SEARCH_CASES`] states for the search where one
    /// is needed).
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::model_file;
    /// use hybrid_automaton::verify::Standing;
    ///
    /// let text = r#"
    /// [model]
    /// name = "tank"
    /// variables = ["h"]
    /// ending = "forever"
    ///
    /// [[mode]]
    /// name = "fill"
    /// flow = ["h' = 1"]
    /// invariant = "h <= 2"
    ///
    /// [[mode]]
    /// name = "drain"
    /// flow = ["h' = -1"]
    /// invariant = "h >= 1"
    ///
    /// [[edge]]
    /// name = "full"
    /// from = "fill"
    /// to = "drain"
    /// guard = "h >= 2"
    ///
    /// [[edge]]
    /// name = "low"
    /// from = "drain"
    /// to = "fill"
    /// guard = "h <= 1"
    ///
    /// [[initial]]
    /// modes = ["fill"]
    /// set = "h == 1"
    /// "#;
    /// let model = model_file::parse("tank.toml", text, &[]).unwrap();
    /// let report = model.verify().unwrap();
    /// assert_eq!(report.standing(), Standing::Proved, "{report}");
    /// ```
    ///
    /// # Errors
    ///
    /// The [`BuildError`] of the system's automaton.
    pub fn verify(&self) -> Result<Report, BuildError> {
        let v = self.verification()?;
        Ok(verify::verify(
            &v.automaton,
            &v.options(SEARCH_CASES, false),
        ))
    }
}
