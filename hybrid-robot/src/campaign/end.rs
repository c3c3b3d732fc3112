//! How a run ended, as a typed key of the campaign's counts: a terminal
//! mode, or which budget stopped it and in which mode.

use crate::automaton::Termination;
use crate::controller::{KfMode, Outcome};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// How a run ended. As a key of the JSON report it is written `q5`, `q6`,
/// `dwell_budget_in_q2`, `step_budget_in_q2`, `jump_budget_in_q1`,
/// `budget_NAME` or `other_in_q3`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RunEnd {
    /// A terminal mode: q5 (task done) or q6 (path infeasible).
    Terminal(KfMode),
    /// The model's dwell budget of this mode ended a visit (q2's
    /// `max_dsm_periods`): a termination cause the model declares.
    DwellBudget(KfMode),
    /// The executor's step budget ran out while in this mode.
    StepBudget(KfMode),
    /// The executor's jump budget (the Zeno guard) ran out while in this mode.
    JumpBudget(KfMode),
    /// A traversal budget of the spec would have been exceeded by the next
    /// jump (the shipped spec declares none).
    Budget(String),
    /// Anything else (a blocked flow, no edge enabled, an overlap, a variant
    /// that did not decrease), in this mode: a defect of the model.
    Other(KfMode),
}

impl RunEnd {
    /// The end of a run.
    pub fn of(out: &Outcome) -> RunEnd {
        let mode = out.final_mode;
        match &out.termination {
            Termination::Terminal(q) => RunEnd::Terminal(*q),
            Termination::DwellBudget { mode: q, .. } => RunEnd::DwellBudget(*q),
            Termination::StepBudget => RunEnd::StepBudget(mode),
            Termination::JumpBudget => RunEnd::JumpBudget(mode),
            Termination::BudgetExceeded { budget } => {
                RunEnd::Budget(out.budget.clone().unwrap_or_else(|| budget.to_string()))
            }
            _ => RunEnd::Other(mode),
        }
    }

    /// Whether a budget stopped the run (exit 4 for `run`).
    pub fn is_budget(&self) -> bool {
        matches!(
            self,
            RunEnd::DwellBudget(_)
                | RunEnd::StepBudget(_)
                | RunEnd::JumpBudget(_)
                | RunEnd::Budget(_)
        )
    }
}

impl fmt::Display for RunEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunEnd::Terminal(q) => write!(f, "{q}"),
            RunEnd::DwellBudget(q) => write!(f, "dwell_budget_in_{q}"),
            RunEnd::StepBudget(q) => write!(f, "step_budget_in_{q}"),
            RunEnd::JumpBudget(q) => write!(f, "jump_budget_in_{q}"),
            RunEnd::Budget(name) => write!(f, "budget_{name}"),
            RunEnd::Other(q) => write!(f, "other_in_{q}"),
        }
    }
}

impl FromStr for RunEnd {
    type Err = String;
    fn from_str(s: &str) -> Result<RunEnd, String> {
        let mode = |id: &str| {
            KfMode::from_id(id).ok_or_else(|| format!("`{s}` names no mode of the automaton"))
        };
        if let Some(q) = s.strip_prefix("dwell_budget_in_") {
            return Ok(RunEnd::DwellBudget(mode(q)?));
        }
        if let Some(q) = s.strip_prefix("step_budget_in_") {
            return Ok(RunEnd::StepBudget(mode(q)?));
        }
        if let Some(q) = s.strip_prefix("jump_budget_in_") {
            return Ok(RunEnd::JumpBudget(mode(q)?));
        }
        if let Some(q) = s.strip_prefix("other_in_") {
            return Ok(RunEnd::Other(mode(q)?));
        }
        if let Some(name) = s.strip_prefix("budget_")
            && !name.is_empty()
        {
            return Ok(RunEnd::Budget(name.to_string()));
        }
        match KfMode::from_id(s) {
            Some(q @ (KfMode::Q5 | KfMode::Q6)) => Ok(RunEnd::Terminal(q)),
            _ => Err(format!("`{s}` is not how a run ends")),
        }
    }
}

impl Serialize for RunEnd {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for RunEnd {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<RunEnd, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_round_trip_through_their_keys() {
        let ends = [
            RunEnd::Terminal(KfMode::Q5),
            RunEnd::Terminal(KfMode::Q6),
            RunEnd::DwellBudget(KfMode::Q2),
            RunEnd::StepBudget(KfMode::Q2),
            RunEnd::JumpBudget(KfMode::Q1),
            RunEnd::Budget("bends".into()),
            RunEnd::Budget("jacobian_estimations".into()),
            RunEnd::Other(KfMode::Q3),
        ];
        for e in ends {
            let key = e.to_string();
            assert_eq!(key.parse::<RunEnd>(), Ok(e.clone()), "{key}");
            let json = serde_json::to_string(&e).unwrap();
            assert_eq!(serde_json::from_str::<RunEnd>(&json).unwrap(), e);
        }
        assert_eq!(
            RunEnd::StepBudget(KfMode::Q2).to_string(),
            "step_budget_in_q2"
        );
        assert_eq!(
            RunEnd::DwellBudget(KfMode::Q2).to_string(),
            "dwell_budget_in_q2"
        );
        assert!(RunEnd::DwellBudget(KfMode::Q2).is_budget());
        for bad in ["q2", "budget_", "step_budget_in_q9", ""] {
            assert!(bad.parse::<RunEnd>().is_err(), "{bad}");
        }
        assert!(RunEnd::Budget("bends".into()).is_budget());
        assert!(!RunEnd::Terminal(KfMode::Q6).is_budget());
    }
}
