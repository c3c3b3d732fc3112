//! What a reachability analysis found: the verdict, the sets it computed
//! and how they were bounded.

use super::intersect::{self, Exactness};
use super::model::{EdgeId, Halfspace, ModeId};
use super::simulate::{JumpPolicy, SimJump, SimPoint};
use super::zonotope::Zonotope;
use serde::Serialize;

/// The answer to "can a run enter the forbidden set?".
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "verdict")]
#[non_exhaustive]
pub enum Verdict {
    /// No run enters the forbidden set before the horizon, whatever its
    /// number of jumps: the sound over-approximation never meets it (or
    /// meets only the boundary of a strict constraint, proved exactly),
    /// and no bound of the analysis's own cut it short.
    Safe,
    /// As [`Verdict::Safe`], but only for the runs the analysis covered
    /// before one of its own bounds stopped it (each named).
    #[serde(rename = "safe-bounded")]
    SafeBounded {
        /// The bounds that stopped the analysis.
        bounds: Vec<AnalysisBound>,
    },
    /// A simulated run enters it (re-checked at half the step, its entry
    /// state re-checked in the forbidden set in exact rational arithmetic).
    Unsafe(Box<Counterexample>),
    /// Neither was shown.
    Unknown {
        /// Why.
        reason: String,
    },
    /// The model has no forbidden set: only the sets and bounds are
    /// reported.
    NotChecked,
}

impl Verdict {
    /// `safe`, `safe-bounded`, `unsafe`, `unknown` or `not_checked`.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Safe => "safe",
            Verdict::SafeBounded { .. } => "safe-bounded",
            Verdict::Unsafe(_) => "unsafe",
            Verdict::Unknown { .. } => "unknown",
            Verdict::NotChecked => "not_checked",
        }
    }
}

/// A bound of the analysis's own (not of the question asked) that cut it
/// short.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "bound")]
#[non_exhaustive]
pub enum AnalysisBound {
    /// Sets that could still jump were not followed past `max` jumps.
    Jumps {
        /// The jump bound.
        max: usize,
    },
    /// The cap on the number of segments over all flowpipes was reached.
    Segments {
        /// The cap.
        max: usize,
    },
    /// A flowpipe reached a horizon that no one asked for (the tool's
    /// default).
    DefaultHorizon {
        /// The horizon used.
        horizon: f64,
    },
}

impl std::fmt::Display for AnalysisBound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnalysisBound::Jumps { max } => write!(
                f,
                "jump bound {max}: sets that could still jump were not followed further"
            ),
            AnalysisBound::Segments { max } => write!(
                f,
                "segment cap {max}: the analysis stopped before every flowpipe was computed"
            ),
            AnalysisBound::DefaultHorizon { horizon } => write!(
                f,
                "default horizon {horizon}: no horizon was given and runs continue past it"
            ),
        }
    }
}

/// An entry set of a flowpipe: an initial set or the set after a jump.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EntrySet {
    /// Initial set `i` (index into [`super::AffineModel::initial`]).
    Initial(usize),
    /// The set after jump `j` (index into [`ReachReport::jumps`]).
    Jump(usize),
}

/// A simulated run that enters the forbidden set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Counterexample {
    /// Initial mode.
    pub mode: ModeId,
    /// Initial state.
    pub x0: Vec<f64>,
    /// The constant input per mode (`None`: no input).
    pub inputs: Vec<Option<Vec<f64>>>,
    /// The jump policy of the run.
    pub policy: JumpPolicy,
    /// The forbidden polytope entered.
    pub forbidden: usize,
    /// The first computed state of the run inside it exactly: every
    /// constraint holds there (strict ones strictly) in rational arithmetic
    /// on the state's and the model's doubles, as does the mode's invariant.
    pub entry: SimPoint,
    /// The jumps before it.
    pub jumps: Vec<SimJump>,
    /// RK4 step of the run.
    pub dt: f64,
    /// Entry time of the re-check at `dt / 2` (same start, same policy).
    pub recheck_t: f64,
}

/// One set of a flowpipe: every state of the mode at a time in
/// `[t_lo, t_hi]` from the flowpipe's initial set lies in it.
#[derive(Debug, Clone)]
pub struct Segment {
    /// The mode.
    pub mode: ModeId,
    /// The flowpipe it belongs to (index into [`ReachReport::flowpipes`]).
    pub flowpipe: usize,
    /// Earliest time.
    pub t_lo: f64,
    /// Latest time.
    pub t_hi: f64,
    /// Box bounds of the set (clipped by the invariant).
    pub lo: Vec<f64>,
    /// Upper box bounds.
    pub hi: Vec<f64>,
    pub(crate) set: Zonotope,
    pub(crate) invariant: Vec<Halfspace>,
    /// The set's widths along its generators, computed on first use.
    pub(crate) widths: std::sync::OnceLock<Vec<f64>>,
}

impl Segment {
    /// An upper bound on `max d·x` over the set (the zonotope clipped by the
    /// invariant); `None` when the set is empty.
    pub fn support(&self, d: &[f64]) -> Option<f64> {
        let rows: Vec<&Halfspace> = self.invariant.iter().collect();
        intersect::support(
            &self.set,
            d,
            &rows,
            Exactness {
                lp: false,
                lp_hulls: false,
            },
        )
    }

    /// Whether `x` passes the necessary tests of membership, up to `tol`
    /// (absolute, scaled by `1 + ‖x‖_∞`): inside the box bounds, within
    /// the zonotope along every axis and generator direction, and inside
    /// the invariant. A `false` proves `x` outside the set.
    pub fn may_contain(&self, x: &[f64], tol: f64) -> bool {
        let scale = 1.0 + x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let t = tol * scale;
        x.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(v, (l, h))| *v >= l - t && *v <= h + t)
            && self.set.may_contain_with(
                self.widths.get_or_init(|| self.set.generator_widths()),
                x,
                t,
            )
            && self
                .invariant
                .iter()
                .all(|h| h.value(x) <= h.offset + t * (1.0 + h.offset.abs()))
    }

    /// The polygon (counter-clockwise vertices) around the projection of
    /// the set onto variables `(i, j)` (see [`projection`]).
    pub fn projection(&self, i: usize, j: usize, k: usize) -> Vec<(f64, f64)> {
        projection(&[self], i, j, k)
    }
}

/// The polygon (counter-clockwise vertices) around the projection of the
/// union of `segments` onto variables `(i, j)`: their template hull in `k`
/// directions evenly spread (each direction's bound the largest of the
/// segments' support bounds), so it contains every state of the segments.
/// Empty when every segment is empty.
pub fn projection(segments: &[&Segment], i: usize, j: usize, k: usize) -> Vec<(f64, f64)> {
    let Some(first) = segments.first() else {
        return Vec::new();
    };
    let n = first.set.dim();
    let mut lines = Vec::with_capacity(k);
    for s in 0..k {
        let a = std::f64::consts::TAU * s as f64 / k as f64;
        let mut d = vec![0.0; n];
        d[i] = a.cos();
        d[j] = a.sin();
        let v = segments
            .iter()
            .filter_map(|seg| seg.support(&d))
            .fold(f64::NEG_INFINITY, f64::max);
        if v == f64::NEG_INFINITY {
            return Vec::new();
        }
        lines.push((a.cos(), a.sin(), v));
    }
    polygon(&lines)
}

/// Vertices of `{ p : a_s·p <= v_s }` for directions sorted by angle (each
/// vertex where consecutive lines meet).
fn polygon(lines: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    let k = lines.len();
    let mut out = Vec::with_capacity(k);
    for s in 0..k {
        let (a1, b1, c1) = lines[s];
        let (a2, b2, c2) = lines[(s + 1) % k];
        let det = a1 * b2 - a2 * b1;
        if det.abs() < 1e-12 {
            continue;
        }
        out.push(((c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det));
    }
    out
}

/// A flowpipe: the sets of one mode from one initial set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlowpipeRecord {
    /// The mode.
    pub mode: ModeId,
    /// Jumps before it.
    pub depth: usize,
    /// The jump that started it (index into [`ReachReport::jumps`]), or
    /// `None` for an initial set.
    pub from_jump: Option<usize>,
    /// The initial set it starts from (index into
    /// [`super::AffineModel::initial`]), for a flowpipe that no jump starts.
    pub initial: Option<usize>,
    /// Entry time interval.
    pub t_lo: f64,
    /// Latest entry time.
    pub t_hi: f64,
    /// Segments computed (non-empty in the invariant).
    pub segments: usize,
    /// Why it ended.
    pub end: FlowpipeEnd,
}

/// Why a flowpipe ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FlowpipeEnd {
    /// Its earliest time passed the horizon.
    Horizon,
    /// It left the invariant (the set inside it became empty).
    LeftInvariant,
    /// Its error bound was no longer finite: it is not sound after that.
    NotSound,
    /// The cap on the number of segments.
    SegmentCap,
}

/// A jump of the over-approximation: the states that may take `edge`
/// during `[t_lo, t_hi]`, after clustering.
#[derive(Debug, Clone, Serialize)]
pub struct JumpRecord {
    /// The edge.
    pub edge: EdgeId,
    /// Its source mode.
    pub source: ModeId,
    /// Its target mode.
    pub target: ModeId,
    /// The flowpipe it leaves (index into [`ReachReport::flowpipes`]).
    pub source_flowpipe: usize,
    /// Jumps before and including this one.
    pub depth: usize,
    /// Earliest time.
    pub t_lo: f64,
    /// Latest time.
    pub t_hi: f64,
    /// Segments of the source flowpipe merged into it.
    pub steps: usize,
    /// Box bounds of the states before the reset.
    pub pre_lo: Vec<f64>,
    /// Upper box bounds before the reset.
    pub pre_hi: Vec<f64>,
    /// The flowpipe it starts (`None` at the jump bound, or when the set
    /// after it is contained in one explored before).
    pub flowpipe: Option<usize>,
    /// The entry set already explored that contains the set after this
    /// jump (same mode, entered no earlier, no fewer jumps before): its
    /// flowpipe is not computed again.
    pub contained_in: Option<EntrySet>,
    #[serde(skip)]
    pub(crate) post: Zonotope,
}

impl JumpRecord {
    /// Whether a run's jump is among the states of this one, up to `tol`
    /// (relative to `1 + ‖x‖_∞`): same edge, time in the interval, state
    /// before the reset in the box, state after it in the target set.
    pub fn covers(&self, jump: &SimJump, tol: f64) -> bool {
        let scale = |x: &[f64]| tol * (1.0 + x.iter().fold(0.0f64, |a, b| a.max(b.abs())));
        let tb = scale(&jump.before);
        jump.edge == self.edge
            && jump.t >= self.t_lo - tol * (1.0 + self.t_lo.abs())
            && jump.t <= self.t_hi + tol * (1.0 + self.t_hi.abs())
            && jump
                .before
                .iter()
                .zip(self.pre_lo.iter().zip(&self.pre_hi))
                .all(|(v, (l, h))| *v >= l - tb && *v <= h + tb)
            && self.post.may_contain(&jump.after, scale(&jump.after))
    }
}

/// A segment that may meet a forbidden polytope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hit {
    /// The forbidden polytope.
    pub forbidden: usize,
    /// The mode.
    pub mode: ModeId,
    /// The segment's time interval.
    pub t_lo: f64,
    /// Its end.
    pub t_hi: f64,
    /// Index into [`ReachReport::segments`].
    pub segment: usize,
}

/// Bounds of one variable over every set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VariableBounds {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// Everything one analysis computed.
#[derive(Debug, Clone)]
pub struct ReachReport {
    /// The verdict.
    pub verdict: Verdict,
    /// Every segment (in the order computed).
    pub segments: Vec<Segment>,
    /// Every flowpipe.
    pub flowpipes: Vec<FlowpipeRecord>,
    /// Every jump (after clustering).
    pub jumps: Vec<JumpRecord>,
    /// Segments whose guard set was non-empty, before clustering.
    pub guard_steps: usize,
    /// Segments that may meet the forbidden set.
    pub hits: Vec<Hit>,
    /// Per variable, bounds over all segments (`lo > hi` when none).
    pub bounds: Vec<VariableBounds>,
    /// Per mode, the time intervals (merged) in which it may be active.
    pub activity: Vec<Vec<(f64, f64)>>,
    /// Whether some set could still jump at the jump bound (then the
    /// verdict holds for runs with at most `max_jumps` jumps only).
    pub jump_bound_reached: bool,
    /// The bounds of the analysis's own that cut it short (empty: none).
    pub stopped_by: Vec<AnalysisBound>,
    /// Jumps whose set after the reset is contained in an entry set
    /// explored before (not explored again).
    pub contained: usize,
    /// Segments that meet only the boundary of a strict forbidden
    /// constraint, proved exactly to miss the forbidden set itself.
    pub boundary_only: usize,
    /// Whether some flowpipe lost its error bound (its sets after that are
    /// not sound).
    pub incomplete: bool,
    /// Wall time of the analysis, seconds.
    pub time_s: f64,
    /// Simulated runs tried for a counterexample.
    pub runs_tried: usize,
}
