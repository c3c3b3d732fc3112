//! The controller's parameters: the paper's values by default (section IV),
//! with every hole the paper leaves decided in `spec/kinematic-free.toml`.

use crate::bend::BendSettings;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which controller runs inside the (unchanged) automaton. Which of the
/// spec's `[[decision]]`s each one uses is written in the decision itself
/// (`modes = [...]`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum ControllerMode {
    /// The paper as printed: eqs. 3-23 and the automaton of Fig. 3 with
    /// its guards as printed (no bend or re-estimation counter), the holes
    /// the paper leaves decided as in the spec, none of our additions (no
    /// bend margin, no bend cap leading to q6, no cap on eq. 14's
    /// null-space term). The printed automaton does not terminate (`verify
    /// --controller paper`): a run that keeps bending or re-estimating ends
    /// by the executor's jump budget, and one that stalls in DSM by q2's
    /// dwell budget.
    Paper,
    /// The paper's law (as [`ControllerMode::Paper`]) in the automaton with
    /// the two termination bounds of ours, the smallest change that makes
    /// the printed automaton terminate: at most `max_bends_per_target`
    /// bends per target (`BEND_LEFT` in eqs. 8 and 9) and
    /// `max_estimations_per_target` x the targets re-estimations per run
    /// (`ESTIMATION_LEFT` in eq. 19).
    #[serde(rename = "paper-bounded")]
    PaperBounded,
    /// Our improved kinematic-free controller: Broyden updates of J-hat, a
    /// step aimed at the target, a damped pseudo-inverse, and an
    /// unreachability test (Q1) that also asks that progress has stalled or
    /// that the measured link lengths cannot reach the target.
    #[default]
    Default,
    /// A model-based reference, not a kinematic-free controller: the default
    /// controller given the arm's true Jacobian (from its kinematics) at
    /// every period, with no probe move and no Broyden update; everything
    /// else (step cap, pseudo-inverse, Q1, bending operation, eq. 11) is the
    /// default's. What the default would do with a perfect J-hat.
    Oracle,
}

impl ControllerMode {
    /// Every controller, in the order of `--compare`'s help.
    pub const ALL: [ControllerMode; 4] = [
        ControllerMode::Paper,
        ControllerMode::PaperBounded,
        ControllerMode::Default,
        ControllerMode::Oracle,
    ];

    /// `paper`, `paper-bounded`, `default` or `oracle`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerMode::Paper => "paper",
            ControllerMode::PaperBounded => "paper-bounded",
            ControllerMode::Default => "default",
            ControllerMode::Oracle => "oracle",
        }
    }

    /// The controller of a name (`paper`, `paper-bounded`, `default`, `oracle`).
    pub fn from_name(name: &str) -> Option<ControllerMode> {
        ControllerMode::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether this controller runs the paper's law (eqs. 3-23 as printed,
    /// none of our additions to the continuous part): `paper` and
    /// `paper-bounded`, which differ only in the automaton's guards.
    pub fn papers_law(self) -> bool {
        matches!(self, ControllerMode::Paper | ControllerMode::PaperBounded)
    }

    /// Whether the automaton has the bend and re-estimation counters
    /// (`BEND_LEFT`, `ESTIMATION_LEFT`): every controller but the paper as
    /// printed.
    pub fn termination_bounds(self) -> bool {
        self != ControllerMode::Paper
    }
}

impl std::fmt::Display for ControllerMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How eq. 19 reads its threshold `epsilon_max`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EpsilonUnit {
    /// `epsilon > a epsilon_max`: mm of deviation per mm of step, the
    /// comparison as printed (Theorem 2's premise `epsilon_max < 1` is a
    /// ratio).
    #[default]
    Ratio,
    /// `epsilon > epsilon_max`: the printed unit, millimetres, whatever the
    /// step.
    Mm,
}

impl EpsilonUnit {
    /// The largest tolerated deviation of a period whose step is `a` mm.
    pub fn threshold_mm(self, epsilon_max: f64, a: f64) -> f64 {
        match self {
            EpsilonUnit::Ratio => a * epsilon_max,
            EpsilonUnit::Mm => epsilon_max,
        }
    }
}

/// Every parameter of the kinematic-free controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerParams {
    /// `paper` or `default`.
    pub mode: ControllerMode,
    /// Radius of the ball around a target that counts as reached, mm (eq. 18; 3.0 in Type 2, 1.5 in Type 1).
    pub r_th_mm: f64,
    /// Tolerable inaccuracy of J-hat (eq. 19): mm per mm of step, or mm,
    /// as `epsilon_max_unit` reads it.
    pub epsilon_max: f64,
    /// How eq. 19 reads `epsilon_max` (printed "1.5 mm" in a comparison
    /// `epsilon > a epsilon_max` whose right side is then mm^2): as a ratio
    /// (the default), or as millimetres (`epsilon > epsilon_max`).
    pub epsilon_max_unit: EpsilonUnit,
    /// Largest tolerated angle between a Jacobian column and the error (eq. 6), rad.
    pub phi_max_rad: f64,
    /// Weights of the joint-centring task (eq. 15).
    pub weights: [f64; 4],
    /// Gain of the joint-centring task, lambda of eq. 15 (the paper's undefined "beta = 2").
    pub lambda: f64,
    /// Probe increment of JEM, rad (eq. 3).
    pub probe_rad: f64,
    /// Step length of eq. 13 far from the target (`|dx| > 10`), mm.
    pub step_far_mm: f64,
    /// Step length of eq. 13 for `5 < |dx| <= 10`, mm.
    pub step_mid_mm: f64,
    /// Step length of eq. 13 for `|dx| <= 5`, mm.
    pub step_near_mm: f64,
    /// Default and oracle: the largest aimed step, mm.
    pub max_step_mm: f64,
    /// Default and oracle: the lookahead step aims at a point of the ball
    /// of radius `r_th_mm - lookahead_margin_mm` around the target, chosen
    /// towards the next target ([`super::law::lookahead_step`]); a margin of
    /// `r_th_mm` or more aims at the target itself.
    pub lookahead_margin_mm: f64,
    /// Default and oracle: how many targets ahead the whole-period planner
    /// ([`super::plan::PeriodPlanner`]) chooses where to enter their balls
    /// (of the same radius as the lookahead's); 0 takes the one-target
    /// lookahead step instead. At most 32.
    pub plan_horizon: u32,
    /// Default and oracle only: an eq. 23 result whose `L1` is within this
    /// of the current `L1` is not a bend: link 1 is left as it is (the visit
    /// of q3 and its eq. 11 reset still happen), mm. 0.05 mm is the change
    /// the bends table counts as none, a sixtieth of `r_th`.
    pub min_bend_change_mm: f64,
    /// Default and oracle only: a bend that must lengthen link 1 stops at
    /// the least `L1` that reaches the target with this to spare (mm), not
    /// at eq. 23's largest `L1` under its cap ([`Self::bend_margin_mm_for`]).
    /// The largest `L1` throws the tool far past its target; the README's
    /// sensitivity of the default shows Type 2 at 20 and 40 mm.
    pub lengthen_spare_mm: f64,
    /// Default and oracle only: safety margin of the bending constraint
    /// `L1 - L2 <= d - m`, mm (the paper's semantics use 0, eq. 23 exactly).
    pub bend_margin_mm: f64,
    /// Bending operations per target: the bound of the spec's declared
    /// variable `bends_left` (every mode: eqs. 8 and 9 ask for one left, so
    /// a run of the paper's semantics goes on in DSM once they are spent),
    /// and under the default and oracle semantics a target that has used
    /// this many and still needs a bend ends the run in q6 (`NO_BEND_LEFT`).
    pub max_bends_per_target: u32,
    /// Re-estimations (q2 -> q1) per target: a run may take this many times
    /// its number of targets (the spec's declared variable
    /// `estimations_left`; eq. 19 asks for one left).
    pub max_estimations_per_target: u32,
    /// Default and oracle Q1: also hold at once when the target's distance
    /// from `r0` is outside what the measured link and tool lengths can reach
    /// (`KfState::outside_shell`).
    pub shell_test: bool,
    /// Default and oracle Q1: the periods over which progress is measured.
    pub stall_periods: u32,
    /// Default and oracle Q1: progress below this over `stall_periods` counts as stalled, mm.
    pub stall_progress_mm: f64,
    /// Default and oracle only: the largest joint motion the joint-centring
    /// task of eqs. 14-15 may add in one period, rad (the paper's semantics
    /// apply eq. 14's null-space term whole).
    pub centring_max_rad: f64,
    /// Default only: the smallest joint motion that feeds a Broyden update, rad.
    pub broyden_min_motion_rad: f64,
    /// Default and oracle: damping of the pseudo-inverse near a singular J-hat, mm/rad.
    pub damping: f64,
    /// Default and oracle: the conditioning of J-hat (`det / (trace/3)^3` of `J J^T`) below which damping starts.
    pub damping_threshold: f64,
    /// Default and oracle: after a bend caused by Q2, how far each joint that
    /// crossed a limit moves towards its middle, as a fraction of the way
    /// (1 is eq. 11 as printed; the paper's semantics always use 1).
    pub q2_reset_fraction: f64,
    /// Settings of the bending optimiser (eq. 23).
    pub bend: BendSettings,
}

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams {
            mode: ControllerMode::Default,
            r_th_mm: 3.0,
            epsilon_max: 1.5,
            epsilon_max_unit: EpsilonUnit::Ratio,
            phi_max_rad: 5.0 * PI / 12.0,
            weights: [1.0, 1.0, 2.0, 1.0],
            lambda: 2.0,
            probe_rad: 0.005,
            step_far_mm: 3.0,
            step_mid_mm: 1.0,
            step_near_mm: 0.5,
            max_step_mm: 3.0,
            lookahead_margin_mm: 0.1,
            plan_horizon: 4,
            min_bend_change_mm: 0.05,
            lengthen_spare_mm: 30.0,
            bend_margin_mm: 10.0,
            max_bends_per_target: 3,
            max_estimations_per_target: 25,
            shell_test: true,
            stall_periods: 5,
            stall_progress_mm: 0.5,
            centring_max_rad: 0.002,
            broyden_min_motion_rad: 1e-4,
            damping: 5.0,
            damping_threshold: 1e-3,
            q2_reset_fraction: 0.5,
            bend: BendSettings::default(),
        }
    }
}

impl ControllerParams {
    /// The largest desired displacement of one DSM period, mm: the largest
    /// step of eq. 13 under the paper's semantics, `max_step_mm` otherwise.
    pub fn step_cap_mm(&self) -> f64 {
        match self.mode {
            ControllerMode::Paper | ControllerMode::PaperBounded => self
                .step_far_mm
                .max(self.step_mid_mm)
                .max(self.step_near_mm),
            ControllerMode::Default | ControllerMode::Oracle => self.max_step_mm,
        }
    }

    /// The smallest change of `L1` that counts as a bend in this mode, mm
    /// (0 for the paper, which bends on every visit of q3).
    pub fn effective_min_bend_change_mm(&self) -> f64 {
        match self.mode {
            ControllerMode::Paper | ControllerMode::PaperBounded => 0.0,
            ControllerMode::Default | ControllerMode::Oracle => self.min_bend_change_mm,
        }
    }

    /// The spare of a lengthening bend in this mode, mm (`None` for the
    /// paper, whose eq. 23 takes the largest `L1` under its cap).
    pub fn effective_lengthen_spare_mm(&self) -> Option<f64> {
        match self.mode {
            ControllerMode::Paper | ControllerMode::PaperBounded => None,
            ControllerMode::Default | ControllerMode::Oracle => Some(self.lengthen_spare_mm),
        }
    }

    /// The margin `m` of eq. 23's cap `L1 <= d + L2 - m` for a bend to a
    /// target at distance `d` from `r0`, with link lengths `l1`, `l2` and
    /// the tool's length `tool` as the camera measures them, mm. Under the
    /// paper's semantics 0. Under the default and oracle semantics
    /// `bend_margin_mm`, except for a bend that must lengthen link 1 (`d >
    /// L1 + L2 + T`): there the cap is the least `L1` that reaches the
    /// target with `lengthen_spare_mm` to spare, `d - L2 - T + spare` (never
    /// above eq. 23's own cap), so that the bend changes the link no more
    /// than it must and the tool lands near where it was instead of where
    /// the straightest link throws it.
    pub fn bend_margin_mm_for(&self, d: f64, l1: f64, l2: f64, tool: f64) -> f64 {
        let m = self.effective_bend_margin_mm();
        match self.effective_lengthen_spare_mm() {
            Some(spare) if d > l1 + l2 + tool => (2.0 * l2 + tool - spare).max(m),
            _ => m,
        }
    }

    /// The margin of eq. 23's cap that this mode uses, mm (0 for the paper).
    pub fn effective_bend_margin_mm(&self) -> f64 {
        match self.mode {
            ControllerMode::Paper | ControllerMode::PaperBounded => 0.0,
            ControllerMode::Default | ControllerMode::Oracle => self.bend_margin_mm,
        }
    }

    /// Checks every parameter's range; the error names the field.
    pub fn validate(&self) -> Result<(), super::ControllerError> {
        let err =
            |field: &'static str, message: String| super::ControllerError::Param { field, message };
        let positive: [(&'static str, f64); 11] = [
            ("r_th_mm", self.r_th_mm),
            ("epsilon_max", self.epsilon_max),
            ("probe_rad", self.probe_rad),
            ("step_far_mm", self.step_far_mm),
            ("step_mid_mm", self.step_mid_mm),
            ("step_near_mm", self.step_near_mm),
            ("max_step_mm", self.max_step_mm),
            ("stall_progress_mm", self.stall_progress_mm),
            ("centring_max_rad", self.centring_max_rad),
            ("broyden_min_motion_rad", self.broyden_min_motion_rad),
            ("damping_threshold", self.damping_threshold),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(field, format!("must be a positive number, got {v}")));
            }
        }
        let non_negative: [(&'static str, f64); 6] = [
            ("lengthen_spare_mm", self.lengthen_spare_mm),
            ("min_bend_change_mm", self.min_bend_change_mm),
            ("lambda", self.lambda),
            ("bend_margin_mm", self.bend_margin_mm),
            ("damping", self.damping),
            ("lookahead_margin_mm", self.lookahead_margin_mm),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(err(
                    field,
                    format!("must be a non-negative number, got {v}"),
                ));
            }
        }
        if !(self.phi_max_rad.is_finite() && self.phi_max_rad > 0.0 && self.phi_max_rad < PI / 2.0)
        {
            return Err(err(
                "phi_max_rad",
                format!("must lie in (0, pi/2), got {}", self.phi_max_rad),
            ));
        }
        if self.weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(err(
                "weights",
                format!("must be non-negative numbers, got {:?}", self.weights),
            ));
        }
        if !(self.q2_reset_fraction.is_finite()
            && self.q2_reset_fraction > 0.0
            && self.q2_reset_fraction <= 1.0)
        {
            return Err(err(
                "q2_reset_fraction",
                format!("must lie in (0, 1], got {}", self.q2_reset_fraction),
            ));
        }
        if self.probe_rad > 0.5 {
            return Err(err(
                "probe_rad",
                format!("must be at most 0.5 rad, got {}", self.probe_rad),
            ));
        }
        if self.stall_periods == 0 || self.stall_periods > 60 {
            return Err(err(
                "stall_periods",
                format!("must lie in 1..=60, got {}", self.stall_periods),
            ));
        }
        if self.plan_horizon > 32 {
            return Err(err(
                "plan_horizon",
                format!("must lie in 0..=32, got {}", self.plan_horizon),
            ));
        }
        if self.max_estimations_per_target == 0 {
            return Err(err(
                "max_estimations_per_target",
                "must be at least 1".into(),
            ));
        }
        self.bend
            .validate()
            .map_err(|e| err("bend", e.to_string()))?;
        Ok(())
    }
}
