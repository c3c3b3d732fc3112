//! The analysis: flowpipes per mode, jumps between them, clustering,
//! and the verdict.
//!
//! A waiting list holds initial sets (a zonotope, a mode, an entry-time
//! interval and the number of jumps before it). For each, the flowpipe's
//! segments `Ω_k` ([`super::flowpipe`]) are cut by the mode's invariant; a
//! segment whose cut is proved empty ends the flowpipe (every run has left
//! the mode by then). Each edge's guard set in a segment is
//! `Ω_k ∩ I_source ∩ G_e ∩ { x : R_e x + c_e ∈ I_target }`, recomputed for
//! a segment that meets the guard from the states at the segment's start
//! by eight fine segments of step `r / 8` (`REFINE`); maximal runs of
//! consecutive segments with a non-empty guard set are clustered into one
//! box (their template hull in the axis directions, from rigorous support
//! bounds; or, where it is tighter and no wider along any axis, a
//! parallelotope template of [`super::template`]), the reset maps the box to
//! a zonotope, and that zonotope enters
//! the waiting list with the run's time interval, unless an entry set
//! explored before (same mode, entered no later, no more jumps before it)
//! contains it (exact box comparisons, see [`EntryShape`]). Forbidden
//! polytopes are tested against every segment; the verdict is `safe` only
//! when every test proved emptiness (a strict constraint's boundary
//! excluded exactly), no flowpipe lost its error bound and no bound of the
//! analysis's own (the jump bound, the segment cap, a default horizon)
//! cut it short; with such a bound it is `safe-bounded`, naming it.

use super::counterexample;
use super::flowpipe::{Discretisation, Propagation, to_matrix};
use super::intersect::{Cut, Exactness, exact};
use super::model::{AffineModel, AffineReset, EdgeId, ForbiddenSet, Halfspace, ModeId};
use super::report::{
    AnalysisBound, EntrySet, FlowpipeEnd, FlowpipeRecord, Hit, JumpRecord, ReachReport, Segment,
    VariableBounds, Verdict,
};
use super::rounding::{gamma, up};
use super::template;
use super::zonotope::Zonotope;
use nalgebra::{DMatrix, DVector};
use std::collections::VecDeque;
use std::time::Instant;

/// Consecutive segments whose guard set is not proved empty.
type GuardRun = Vec<Crossing>;

/// Where the runs of one segment may cross a guard: sets (each with the
/// half-spaces that cut it) that hold every such state, and the times at
/// which they do.
#[derive(Clone)]
struct Crossing {
    parts: Vec<(Zonotope, Vec<Halfspace>)>,
    t_lo: f64,
    t_hi: f64,
}

/// Sub-steps of a segment that meets a guard: a power of two, so that the
/// fine step `r / REFINE` is exact and `REFINE` fine steps make `r` exactly.
const REFINE: usize = 8;

/// Segments of a run that are refined: a guard that the flow crosses is
/// crossed within a few segments.
const REFINED_RUN: usize = 16;

/// Settings of an analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachOptions {
    /// Time horizon `T`: part of the question (safety on `[0, T]`) unless
    /// [`ReachOptions::default_horizon`] says no one asked for it.
    pub horizon: f64,
    /// The horizon is the tool's default, not asked for: a flowpipe that
    /// reaches it bounds the verdict ([`AnalysisBound::DefaultHorizon`]).
    pub default_horizon: bool,
    /// Time step `r` of the flowpipes.
    pub step: f64,
    /// Most jumps along a run (`None`: no bound). Reaching it bounds the
    /// verdict ([`AnalysisBound::Jumps`]).
    pub max_jumps: Option<usize>,
    /// Cap on the number of segments over all flowpipes.
    pub max_segments: usize,
    /// Where linear programs are used.
    pub lp: LpUse,
    /// Simulated runs to look for a counterexample.
    pub counterexample_runs: usize,
    /// Seed of the counterexample search.
    pub seed: u64,
}

/// Most jumps of a simulated run when the analysis has no jump bound (the
/// runs only look for counterexamples and draw figures: a bound there
/// costs a counterexample at most, never a proof).
pub const SIMULATION_JUMPS: usize = 10_000;

impl ReachOptions {
    /// Horizon `T` (asked for) and step `r`, no jump bound.
    pub fn new(horizon: f64, step: f64) -> ReachOptions {
        ReachOptions {
            horizon,
            default_horizon: false,
            step,
            max_jumps: None,
            max_segments: 2_000_000,
            lp: LpUse::Emptiness,
            counterexample_runs: 200,
            seed: 0,
        }
    }

    /// At most `n` jumps.
    #[must_use]
    pub fn max_jumps(mut self, n: usize) -> ReachOptions {
        self.max_jumps = Some(n);
        self
    }

    /// At most `n` jumps, or no bound.
    #[must_use]
    pub fn jump_bound(mut self, n: Option<usize>) -> ReachOptions {
        self.max_jumps = n;
        self
    }

    /// Whether the horizon is the tool's default rather than asked for.
    #[must_use]
    pub fn default_horizon(mut self, yes: bool) -> ReachOptions {
        self.default_horizon = yes;
        self
    }

    /// The jump bound of simulated runs: the analysis's, else
    /// [`SIMULATION_JUMPS`].
    pub fn simulation_jumps(&self) -> usize {
        self.max_jumps.unwrap_or(SIMULATION_JUMPS)
    }

    /// At most `n` segments in all.
    #[must_use]
    pub fn max_segments(mut self, n: usize) -> ReachOptions {
        self.max_segments = n;
        self
    }

    /// Where to use linear programs.
    #[must_use]
    pub fn lp(mut self, lp: LpUse) -> ReachOptions {
        self.lp = lp;
        self
    }

    /// `n` simulated runs for a counterexample (0: none).
    #[must_use]
    pub fn counterexample_runs(mut self, n: usize) -> ReachOptions {
        self.counterexample_runs = n;
        self
    }

    /// Seed of the counterexample search.
    #[must_use]
    pub fn seed(mut self, seed: u64) -> ReachOptions {
        self.seed = seed;
        self
    }
}

/// Where the analysis uses linear programs (through the core's solver
/// door). Their answers only choose multipliers that are then checked
/// (eq. 9), so each setting is sound; they differ in cost and precision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpUse {
    /// Never: emptiness by single half-spaces, a point search and
    /// coordinate descent on the multipliers.
    Never,
    /// For emptiness tests that the cheap methods leave open (the
    /// default: rare, and each decides a guard or a forbidden set).
    Emptiness,
    /// Also to refine the box hulls of jump sets (two per variable per
    /// cluster).
    Everywhere,
}

impl LpUse {
    pub(crate) fn exactness(self) -> Exactness {
        Exactness {
            lp: self != LpUse::Never,
            lp_hulls: self == LpUse::Everywhere,
        }
    }
}

/// Why the options were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OptionsError {
    /// The step is not a positive finite number.
    #[error("step {0} must be positive and finite")]
    Step(f64),
    /// The horizon is negative or not finite.
    #[error("horizon {0} must be finite and >= 0")]
    Horizon(f64),
    /// Too many steps.
    #[error("horizon {horizon} / step {step} is more than {max} steps per flowpipe")]
    TooManySteps {
        /// Horizon.
        horizon: f64,
        /// Step.
        step: f64,
        /// Cap.
        max: usize,
    },
}

/// A guard, with the target invariant pulled back through the reset.
struct EdgeRows {
    id: EdgeId,
    target: ModeId,
    /// Rows exact in the source variables (guard, and the target invariant
    /// when the reset is the identity).
    exact: Vec<Halfspace>,
    /// Pulled-back rows `(h R, k - h c)` with `|h||R|` row sum and `|h||c|`
    /// (their rounding is covered at use, where the set's size is known).
    pulled: Vec<(Halfspace, f64, f64)>,
    reset: Option<(DMatrix<f64>, DVector<f64>)>,
    /// The box added by a set-valued reset.
    choice: Option<(Vec<f64>, Vec<f64>)>,
}

impl EdgeRows {
    fn rows(&self, seg: &Zonotope, invariant: &[Halfspace]) -> Vec<Halfspace> {
        let mut rows: Vec<Halfspace> = invariant.iter().chain(&self.exact).cloned().collect();
        if !self.pulled.is_empty() {
            let x = seg.magnitude();
            let g = gamma(seg.dim() + 2);
            for (h, hr, hc) in &self.pulled {
                let relax = up(2.0 * g * up(hr * x + hc));
                rows.push(Halfspace::new(h.normal.clone(), up(h.offset + relax)));
            }
        }
        rows
    }
}

struct Task {
    mode: ModeId,
    set: Zonotope,
    t_lo: f64,
    t_hi: f64,
    depth: usize,
    from_jump: Option<usize>,
    initial: Option<usize>,
}

/// What is known exactly of an entry set, for containment: every state
/// that enters lies in it, and the zonotope the flowpipe starts from
/// contains all of it.
#[derive(Debug, Clone)]
enum EntryShape {
    /// The box `[lo, hi]` (an initial set's box hull; the set after an
    /// identity reset).
    Box { lo: Vec<f64>, hi: Vec<f64> },
    /// The image `R [lo, hi] + c (+ C)` of a box under the reset of `edge`
    /// (`C` the box of a set-valued reset's choice).
    Image {
        edge: EdgeId,
        lo: Vec<f64>,
        hi: Vec<f64>,
    },
    /// The parallelotope `{ x : lo <= M x <= hi }` of a guard crossing
    /// ([`super::template`]), identity reset.
    Template {
        directions: DMatrix<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
    },
}

/// An entry set whose flowpipe is computed (or queued).
struct Explored {
    mode: ModeId,
    t_lo: f64,
    depth: usize,
    shape: EntryShape,
    id: EntrySet,
}

/// `[lo2, hi2] ⊆ [lo1, hi1]`, compared exactly.
fn box_in(lo2: &[f64], hi2: &[f64], lo1: &[f64], hi1: &[f64]) -> bool {
    lo2.iter().zip(lo1).all(|(a, b)| a >= b) && hi2.iter().zip(hi1).all(|(a, b)| a <= b)
}

/// Whether every state entering by `new` (the zonotope `set`, of shape
/// `shape`) lies in the explored entry set `old`, by a sufficient test:
/// boxes in boxes; images of boxes under the same reset, by their boxes
/// and choice (`R B2 + c + C ⊆ R B1 + c + C` when `B2 ⊆ B1`); an image in a box by the image
/// zonotope's outward-rounded box. Other pairs are not compared (a miss
/// costs only time).
fn contained(model: &AffineModel, shape: &EntryShape, set: &Zonotope, old: &EntryShape) -> bool {
    match (old, shape) {
        (EntryShape::Box { lo: l1, hi: h1 }, EntryShape::Box { lo: l2, hi: h2 }) => {
            box_in(l2, h2, l1, h1)
        }
        (
            EntryShape::Image {
                edge: e1,
                lo: l1,
                hi: h1,
            },
            EntryShape::Image {
                edge: e2,
                lo: l2,
                hi: h2,
            },
        ) if e1 == e2
            || (model.edge(*e1).reset == model.edge(*e2).reset
                && model.edge(*e1).choice == model.edge(*e2).choice) =>
        {
            box_in(l2, h2, l1, h1)
        }
        (
            EntryShape::Box { lo: l1, hi: h1 },
            EntryShape::Image { .. } | EntryShape::Template { .. },
        ) => {
            let (l2, h2) = set.bounds();
            box_in(&l2, &h2, l1, h1)
        }
        (
            EntryShape::Template {
                directions: m1,
                lo: l1,
                hi: h1,
            },
            EntryShape::Template {
                directions: m2,
                lo: l2,
                hi: h2,
            },
        ) if m1 == m2 => box_in(l2, h2, l1, h1),
        // The new set's support bounds in the old directions.
        (
            EntryShape::Template {
                directions: m1,
                lo: l1,
                hi: h1,
            },
            _,
        ) => (0..m1.nrows()).all(|i| {
            let row: Vec<f64> = m1.row(i).iter().copied().collect();
            let neg: Vec<f64> = row.iter().map(|v| -v).collect();
            set.support(&row) <= h1[i] && -set.support(&neg) >= l1[i]
        }),
        _ => false,
    }
}

/// Per mode, the modes reachable from it through edges (itself included).
fn successors(model: &AffineModel) -> Vec<Vec<ModeId>> {
    let q = model.modes().len();
    (0..q)
        .map(|m| {
            let mut seen = vec![false; q];
            seen[m] = true;
            let mut stack = vec![m];
            while let Some(a) = stack.pop() {
                for e in model.edges().iter().filter(|e| e.source.0 == a) {
                    if !seen[e.target.0] {
                        seen[e.target.0] = true;
                        stack.push(e.target.0);
                    }
                }
            }
            (0..q).filter(|&b| seen[b]).map(ModeId).collect()
        })
        .collect()
}

/// Whether the segment `seg` (in a mode with invariant `inv`) meets
/// forbidden polytope `f` only where a strict constraint fails: for some
/// strict row `h·x < k`, `h·x >= k` on `seg ∩ inv ∩` the other rows,
/// proved in exact arithmetic ([`exact::strict_part_empty`]).
fn misses_strict_part(seg: &Zonotope, inv: &[Halfspace], f: &ForbiddenSet, how: Exactness) -> bool {
    f.strict.iter().any(|&s| {
        let closed: Vec<&Halfspace> = inv
            .iter()
            .chain(
                f.set
                    .constraints
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != s)
                    .map(|(_, h)| h),
            )
            .collect();
        exact::strict_part_empty(seg, &closed, &f.set.constraints[s], how)
    })
}

fn check_options(opts: &ReachOptions) -> Result<(), OptionsError> {
    if !(opts.step.is_finite() && opts.step > 0.0) {
        return Err(OptionsError::Step(opts.step));
    }
    if !(opts.horizon.is_finite() && opts.horizon >= 0.0) {
        return Err(OptionsError::Horizon(opts.horizon));
    }
    let max = 50_000_000;
    if opts.horizon / opts.step > max as f64 {
        return Err(OptionsError::TooManySteps {
            horizon: opts.horizon,
            step: opts.step,
            max,
        });
    }
    Ok(())
}

fn edge_rows(model: &AffineModel) -> Vec<EdgeRows> {
    let n = model.dim();
    model
        .edges()
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let target_inv = &model.mode(e.target).invariant.constraints;
            let mut exact = e.guard.constraints.clone();
            let mut pulled = Vec::new();
            let identity = AffineReset::Map {
                matrix: (0..n)
                    .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
                    .collect(),
                offset: vec![0.0; n],
            };
            let reset_of = match (&e.reset, &e.choice) {
                (AffineReset::Identity, Some(_)) => &identity,
                (r, _) => r,
            };
            let reset = match reset_of {
                AffineReset::Identity => {
                    exact.extend(target_inv.iter().cloned());
                    None
                }
                AffineReset::Map { matrix, offset } => {
                    let r = to_matrix(matrix);
                    let c = DVector::from_vec(offset.clone());
                    for h in target_inv {
                        let hv = DVector::from_vec(h.normal.clone());
                        let hr = r.transpose() * &hv;
                        let hc = hv.dot(&c);
                        let abs_hr: f64 = (0..n)
                            .map(|j| {
                                (0..n)
                                    .map(|k| h.normal[k].abs() * r[(k, j)].abs())
                                    .sum::<f64>()
                            })
                            .sum();
                        let abs_hc: f64 = (0..n).map(|k| (h.normal[k] * c[k]).abs()).sum();
                        // Some β of a set-valued reset lands it when
                        // h·(R x + c) <= k - min_β h·β.
                        let slack: f64 = e.choice.as_ref().map_or(0.0, |(lo, hi)| {
                            (0..n)
                                .map(|k| up((-h.normal[k] * lo[k]).max(-h.normal[k] * hi[k])))
                                .fold(0.0, |a, b| up(a + b))
                        });
                        let abs_hc = abs_hc + slack.abs();
                        pulled.push((
                            Halfspace::new(hr.iter().copied().collect(), h.offset - hc + slack),
                            up(abs_hr * (1.0 + gamma(n + 1))),
                            up(abs_hc * (1.0 + gamma(n + 1)) + (h.offset - hc).abs() * gamma(1)),
                        ));
                    }
                    Some((r, c))
                }
            };
            EdgeRows {
                id: EdgeId(i),
                target: e.target,
                exact,
                pulled,
                reset,
                choice: e.choice.clone(),
            }
        })
        .collect()
}

/// `z ⊕ [lo, hi]` for a set-valued reset's box (`z` without one), the
/// center's rounding covered by the radius.
fn with_choice(mut z: Zonotope, choice: Option<&(Vec<f64>, Vec<f64>)>) -> Zonotope {
    let Some((lo, hi)) = choice else {
        return z;
    };
    for i in 0..z.dim() {
        let mid = 0.5 * (lo[i] + hi[i]);
        let half = up(up(hi[i] - mid).max(up(mid - lo[i])));
        z.center[i] += mid;
        z.radius[i] = up(z.radius[i] + half + up(z.center[i].abs() * f64::EPSILON));
    }
    z
}

/// The guard crossing of a segment recomputed at the fine step: the
/// flowpipe of `REFINE` fine segments from `x` (which holds every state at
/// the segment's start) covers the segment's time exactly, each cut by the
/// guard's rows; the fine segments not proved empty, with their indices.
/// `None` when a fine segment's bound is not finite (then the segment is
/// used as it is).
fn refine(
    fine: &Discretisation,
    x: &Zonotope,
    e: &EdgeRows,
    inv: &[Halfspace],
    how: Exactness,
) -> Option<Vec<(usize, Zonotope, Vec<Halfspace>)>> {
    let mut p = Propagation::new(fine, fine.first_segment(x));
    let mut out = Vec::new();
    // The cheap emptiness tests only: a fine segment read as crossing costs
    // precision, and linear programs for each of them cost most of the time.
    let cheap = Exactness { lp: false, ..how };
    for j in 0..REFINE {
        let sub = p.segment()?;
        let rows = e.rows(&sub, inv);
        if !Cut::new(&sub, rows.iter()).is_none_or(|c| c.proved_empty(cheap)) {
            out.push((j, sub, rows));
        }
        p.advance();
    }
    Some(out)
}

/// The image of the box `[lo, hi]` under `x := R x + c` (or the box itself).
fn reset_box(lo: &[f64], hi: &[f64], reset: &Option<(DMatrix<f64>, DVector<f64>)>) -> Zonotope {
    let b = Zonotope::from_box(lo, hi);
    let Some((r, c)) = reset else {
        return b;
    };
    let n = b.dim();
    let r_abs = r.map(|v| v.abs());
    let center = r * &b.center + c;
    let generators = r * &b.generators;
    let g_rows = DVector::from_iterator(
        n,
        (0..n).map(|i| b.generators.row(i).iter().map(|v| v.abs()).sum::<f64>()),
    );
    let mag = &r_abs * (b.center.map(|v| v.abs()) + &g_rows) + c.map(|v| v.abs());
    let boxed = &r_abs * &b.radius;
    let radius = DVector::from_iterator(
        n,
        (0..n).map(|i| up(boxed[i] * (1.0 + gamma(n + 1)) + mag[i] * gamma(n + 2))),
    );
    Zonotope {
        center,
        generators,
        radius,
    }
}

/// The box hull of `∪_i Z_i ∩ P_i` by rigorous support bounds: coordinate
/// descent for every set, then (with linear programs) the sets with the
/// largest bounds refined until the refined maximum is above every bound
/// left unrefined. `None` when every set is proved empty.
fn hull(sets: &[(&Zonotope, &[Halfspace])], how: Exactness) -> Option<(Vec<f64>, Vec<f64>)> {
    let cuts = cuts_of(sets, how);
    let n = sets.first()?.0.dim();
    if cuts.is_empty() {
        return None;
    }
    let mut lo = vec![0.0; n];
    let mut hi = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 0..n {
        d[i] = 1.0;
        hi[i] = union_support(&cuts, &d, how);
        d[i] = -1.0;
        lo[i] = -union_support(&cuts, &d, how);
        d[i] = 0.0;
    }
    Some((lo, hi))
}

/// The sets `Z_i ∩ P_i` not proved empty.
fn cuts_of<'a>(sets: &[(&'a Zonotope, &'a [Halfspace])], how: Exactness) -> Vec<Cut<'a>> {
    sets.iter()
        .filter_map(|(z, rows)| Cut::new(z, rows.iter()))
        .filter(|c| !how.lp || c.len() < 2 || !c.proved_empty(how))
        .collect()
}

/// An upper bound on `ρ(d, ∪_i Z_i ∩ P_i)`: the largest bound of the
/// sets', by coordinate descent, then (with linear programs) the sets with
/// the largest bounds refined until the refined maximum is above every
/// bound left unrefined.
fn union_support(cuts: &[Cut], d: &[f64], how: Exactness) -> f64 {
    let cheap: Vec<f64> = cuts.iter().map(|c| c.support(d)).collect();
    let mut value = cheap.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if how.lp_hulls && cuts.iter().any(|c| c.len() >= 2) {
        let mut order: Vec<usize> = (0..cuts.len()).collect();
        order.sort_by(|a, b| cheap[*b].total_cmp(&cheap[*a]));
        let mut refined = f64::NEG_INFINITY;
        for k in order {
            if cheap[k] <= refined {
                break;
            }
            refined = refined.max(cuts[k].support_lp(d));
        }
        value = refined;
    }
    value
}

/// The guard crossing of a run as a parallelotope ([`template`]) when it
/// encloses less than the box `[lo, hi]` (by volume, flat directions
/// compared by the others) and is no wider along any axis; `None` to keep
/// the box.
fn crossing_template(
    sets: &[(&Zonotope, &[Halfspace])],
    how: Exactness,
    lo: &[f64],
    hi: &[f64],
) -> Option<template::Parallelotope> {
    let cuts = cuts_of(sets, how);
    let middle = cuts.get(cuts.len() / 2)?;
    let normals: Vec<Vec<f64>> = middle.rows().iter().map(|h| h.normal.clone()).collect();
    let (m, b) = template::directions(middle.zonotope(), &normals)?;
    let p = template::enclose(&m, &b, |d| union_support(&cuts, d, how))?;
    let n = lo.len();
    let scale = lo
        .iter()
        .zip(hi)
        .fold(0.0f64, |a, (l, h)| a.max(h - l))
        .max(f64::MIN_POSITIVE);
    let floor = 1e-9 * scale;
    let boxed = template::log_volume(&DMatrix::identity(n, n), lo, hi, floor);
    let par = template::log_volume(&p.directions, &p.lo, &p.hi, floor);
    let (zl, zh) = p.zonotope.bounds();
    // A parallelotope wider than the box along an axis made the later
    // bounds wider on the benchmarks (its bounding box, not its volume, is
    // what the next guards and the reported bounds see): it must be no
    // wider along any axis, up to the rounding of its construction.
    let no_wider = (0..n).all(|i| zh[i] - zl[i] <= (hi[i] - lo[i]) * (1.0 + 1e-6) + floor);
    (par < boxed && no_wider).then_some(p)
}

/// The box hull of the initial set `[lo, hi] ∩ P` (by rigorous bounds).
pub(crate) fn initial_zonotope(
    lo: &[f64],
    hi: &[f64],
    rows: &[Halfspace],
    how: Exactness,
) -> Option<Zonotope> {
    let (l, h) = initial_hull(lo, hi, rows, how)?;
    Some(Zonotope::from_box(&l, &h))
}

/// The box hull `(lo, hi)` of the initial set `[lo, hi] ∩ P`.
fn initial_hull(
    lo: &[f64],
    hi: &[f64],
    rows: &[Halfspace],
    how: Exactness,
) -> Option<(Vec<f64>, Vec<f64>)> {
    if rows.is_empty() {
        return Some((lo.to_vec(), hi.to_vec()));
    }
    let b = Zonotope::from_box(lo, hi);
    let (l, h) = hull(&[(&b, rows)], how)?;
    let l: Vec<f64> = l.iter().zip(lo).map(|(a, b)| a.max(*b)).collect();
    let h: Vec<f64> = h.iter().zip(hi).map(|(a, b)| a.min(*b)).collect();
    if l.iter().zip(&h).any(|(a, b)| a > b) {
        return None;
    }
    Some((l, h))
}

fn merge_intervals(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (a, b) in v {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// Runs the analysis. Options are checked first; the model was checked
/// when it was built.
pub fn analyse(model: &AffineModel, opts: &ReachOptions) -> Result<ReachReport, OptionsError> {
    check_options(opts)?;
    let start = Instant::now();
    let n = model.dim();
    let how = opts.lp.exactness();
    let discs: Vec<Option<Discretisation>> = model
        .modes()
        .iter()
        .map(|m| Discretisation::new(&m.flow, opts.step))
        .collect();
    // The same at the fine step, for the segments that meet a guard.
    let fine: Vec<Option<Discretisation>> = model
        .modes()
        .iter()
        .map(|m| Discretisation::new(&m.flow, opts.step / REFINE as f64))
        .collect();
    let edges = edge_rows(model);
    let reachable_modes = successors(model);
    let mut queue: VecDeque<Task> = VecDeque::new();
    let mut explored: Vec<Explored> = Vec::new();
    let mut incomplete = false;
    let mut segment_cap = false;
    // Time intervals of modes that pruned entry sets may make active (their
    // runs are those of an explored set, shifted later in time).
    let mut pruned_activity: Vec<Vec<(f64, f64)>> = vec![Vec::new(); model.modes().len()];
    for (si, s) in model.initial().iter().enumerate() {
        let mut rows = s.constraints.constraints.clone();
        rows.extend(model.mode(s.mode).invariant.constraints.iter().cloned());
        if let Some((lo, hi)) = initial_hull(&s.lo, &s.hi, &rows, how) {
            let shape = EntryShape::Box {
                lo: lo.clone(),
                hi: hi.clone(),
            };
            let set = Zonotope::from_box(&lo, &hi);
            if explored
                .iter()
                .any(|o| o.mode == s.mode && contained(model, &shape, &set, &o.shape))
            {
                continue;
            }
            explored.push(Explored {
                mode: s.mode,
                t_lo: 0.0,
                depth: 0,
                shape,
                id: EntrySet::Initial(si),
            });
            queue.push_back(Task {
                mode: s.mode,
                set,
                t_lo: 0.0,
                t_hi: 0.0,
                depth: 0,
                from_jump: None,
                initial: Some(si),
            });
        }
    }
    let mut segments: Vec<Segment> = Vec::new();
    let mut flowpipes: Vec<FlowpipeRecord> = Vec::new();
    let mut jumps: Vec<JumpRecord> = Vec::new();
    let mut hits: Vec<Hit> = Vec::new();
    let mut guard_steps = 0usize;
    let mut jump_bound_reached = false;
    let mut contained_count = 0usize;
    let mut boundary_only = 0usize;

    while let Some(task) = queue.pop_front() {
        let fp_index = flowpipes.len();
        let mode = model.mode(task.mode);
        let inv = &mode.invariant.constraints;
        let mut record = FlowpipeRecord {
            mode: task.mode,
            depth: task.depth,
            from_jump: task.from_jump,
            initial: task.initial,
            t_lo: task.t_lo,
            t_hi: task.t_hi,
            segments: 0,
            end: FlowpipeEnd::Horizon,
        };
        if let Some(j) = task.from_jump {
            jumps[j].flowpipe = Some(fp_index);
        }
        let Some(disc) = discs[task.mode.0].as_ref() else {
            record.end = FlowpipeEnd::NotSound;
            incomplete = true;
            flowpipes.push(record);
            continue;
        };
        // An urgent mode's only set is its initial set, at its entry times.
        let omega0 = if mode.urgent {
            task.set.with_box_as_generators()
        } else {
            disc.first_segment(&task.set)
        };
        let mut prop = Propagation::new(disc, omega0);
        // `T^k(X0)`: the states at exactly `k r` after entry, from which a
        // segment that meets a guard is recomputed at the fine step.
        let fine_disc = fine[task.mode.0].as_ref().filter(|_| !mode.urgent);
        let mut points = fine_disc.map(|_| Propagation::new(disc, task.set.clone()));
        let my_edges: Vec<&EdgeRows> = edges
            .iter()
            .filter(|e| model.edge(e.id).source == task.mode)
            .collect();
        // Per edge: the current run of consecutive segments with a
        // non-empty guard set (segment indices).
        let mut runs: Vec<GuardRun> = vec![Vec::new(); my_edges.len()];
        let mut closed: Vec<(usize, GuardRun)> = Vec::new();
        loop {
            let k = prop.index();
            let t_lo = task.t_lo + k as f64 * opts.step;
            if t_lo > opts.horizon {
                record.end = FlowpipeEnd::Horizon;
                break;
            }
            if segments.len() >= opts.max_segments {
                record.end = FlowpipeEnd::SegmentCap;
                segment_cap = true;
                break;
            }
            let Some(seg) = prop.segment() else {
                record.end = FlowpipeEnd::NotSound;
                incomplete = true;
                break;
            };
            if mode.urgent && k > 0 {
                record.end = FlowpipeEnd::LeftInvariant;
                break;
            }
            let t_hi = if mode.urgent {
                task.t_hi
            } else {
                task.t_hi + (k + 1) as f64 * opts.step
            };
            let Some(inv_cut) = Cut::new(&seg, inv.iter()) else {
                record.end = FlowpipeEnd::LeftInvariant;
                break;
            };
            if inv_cut.len() >= 2 && inv_cut.proved_empty(how) {
                record.end = FlowpipeEnd::LeftInvariant;
                break;
            }
            let (lo, hi) = inv_cut.bounds();
            let seg_index = segments.len();
            for (fi, f) in model.forbidden().iter().enumerate() {
                if f.mode.is_some_and(|m| m != task.mode) {
                    continue;
                }
                let rows = inv.iter().chain(&f.set.constraints);
                if Cut::new(&seg, rows).is_none_or(|c| c.proved_empty(how)) {
                    continue;
                }
                if !f.strict.is_empty() && misses_strict_part(&seg, inv, f, how) {
                    boundary_only += 1;
                } else {
                    hits.push(Hit {
                        forbidden: fi,
                        mode: task.mode,
                        t_lo,
                        t_hi,
                        segment: seg_index,
                    });
                }
            }
            let at_start = points.as_ref().and_then(|p| p.segment());
            for (ei, e) in my_edges.iter().enumerate() {
                let rows = e.rows(&seg, inv);
                let cut = Cut::new(&seg, rows.iter());
                let coarse_empty = cut.as_ref().is_none_or(|c| c.proved_empty(how));
                // A segment inside every row is all in the guard: the fine
                // segments would hold the same states (kept as it is).
                // So is a segment deep in a long run (a guard enabled for
                // a long time, not crossed): refining it gains little and
                // costs `REFINE` times as much.
                let inside =
                    cut.as_ref().is_some_and(|c| c.len() == 0) || runs[ei].len() >= REFINED_RUN;
                let crossing = if coarse_empty {
                    None
                } else if inside {
                    Some(Crossing {
                        parts: vec![(seg.clone(), rows)],
                        t_lo,
                        t_hi,
                    })
                } else {
                    let refined = fine_disc
                        .zip(at_start.as_ref())
                        .and_then(|(f, x)| refine(f, x, e, inv, how));
                    match refined {
                        Some(parts) if parts.is_empty() => None,
                        Some(parts) => {
                            let r_fine = opts.step / REFINE as f64;
                            let first = parts[0].0 as f64;
                            let last = parts[parts.len() - 1].0 as f64 + 1.0;
                            let base = k as f64 * opts.step;
                            Some(Crossing {
                                t_lo: task.t_lo + base + first * r_fine,
                                t_hi: (task.t_hi + base + last * r_fine).min(t_hi),
                                parts: parts.into_iter().map(|(_, z, r)| (z, r)).collect(),
                            })
                        }
                        None => Some(Crossing {
                            parts: vec![(seg.clone(), rows)],
                            t_lo,
                            t_hi,
                        }),
                    }
                };
                match crossing {
                    None => {
                        if !runs[ei].is_empty() {
                            closed.push((ei, std::mem::take(&mut runs[ei])));
                        }
                    }
                    Some(c) => {
                        guard_steps += 1;
                        runs[ei].push(c);
                    }
                }
            }
            segments.push(Segment {
                mode: task.mode,
                flowpipe: fp_index,
                t_lo,
                t_hi,
                lo,
                hi,
                set: seg,
                invariant: inv.clone(),
                widths: std::sync::OnceLock::new(),
            });
            record.segments += 1;
            prop.advance();
            if let Some(p) = points.as_mut() {
                p.advance();
            }
        }
        for (ei, run) in runs.into_iter().enumerate() {
            if !run.is_empty() {
                closed.push((ei, run));
            }
        }
        flowpipes.push(record);
        // Clusters: one box per run.
        for (ei, run) in closed {
            let e = my_edges[ei];
            if opts.max_jumps.is_some_and(|m| task.depth >= m) {
                jump_bound_reached = true;
                continue;
            }
            let sets: Vec<(&Zonotope, &[Halfspace])> = run
                .iter()
                .flat_map(|c| c.parts.iter().map(|(z, rows)| (z, rows.as_slice())))
                .collect();
            let Some((lo, hi)) = hull(&sets, how) else {
                continue;
            };
            if lo.iter().zip(&hi).any(|(a, b)| a > b) {
                continue;
            }
            // A crossing kept as a parallelotope (identity resets only: a
            // reset's image of a parallelotope need not be one).
            let template = if e.reset.is_none() && e.choice.is_none() {
                crossing_template(&sets, how, &lo, &hi)
            } else {
                None
            };
            let post = match &template {
                Some(p) => p.zonotope.clone(),
                None => with_choice(reset_box(&lo, &hi, &e.reset), e.choice.as_ref()),
            };
            let shape = if let Some(p) = template {
                EntryShape::Template {
                    directions: p.directions,
                    lo: p.lo,
                    hi: p.hi,
                }
            } else if e.reset.is_some() || e.choice.is_some() {
                EntryShape::Image {
                    edge: e.id,
                    lo: lo.clone(),
                    hi: hi.clone(),
                }
            } else {
                EntryShape::Box {
                    lo: lo.clone(),
                    hi: hi.clone(),
                }
            };
            let (t_lo, t_hi) = (run[0].t_lo, run[run.len() - 1].t_hi);
            let depth = task.depth + 1;
            // Runs from a set inside an explored one, entered no earlier
            // and after no fewer jumps, are runs of that set shifted in
            // time: within the horizon and the jump bound they reach no
            // state it does not.
            let inside = explored
                .iter()
                .find(|o| {
                    o.mode == e.target
                        && t_lo >= o.t_lo
                        && (opts.max_jumps.is_none() || depth >= o.depth)
                        && contained(model, &shape, &post, &o.shape)
                })
                .map(|o| o.id);
            let jump_index = jumps.len();
            if inside.is_some() {
                contained_count += 1;
                for m in &reachable_modes[e.target.0] {
                    pruned_activity[m.0].push((t_lo, opts.horizon));
                }
            } else {
                explored.push(Explored {
                    mode: e.target,
                    t_lo,
                    depth,
                    shape,
                    id: EntrySet::Jump(jump_index),
                });
            }
            jumps.push(JumpRecord {
                edge: e.id,
                source: task.mode,
                target: e.target,
                source_flowpipe: fp_index,
                depth: task.depth + 1,
                t_lo,
                t_hi,
                steps: run.len(),
                pre_lo: lo,
                pre_hi: hi,
                flowpipe: None,
                contained_in: inside,
                post: post.clone(),
            });
            if inside.is_some() {
                continue;
            }
            queue.push_back(Task {
                mode: e.target,
                set: post,
                t_lo,
                t_hi,
                depth,
                from_jump: Some(jump_index),
                initial: None,
            });
        }
    }

    let mut bounds = vec![
        VariableBounds {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        };
        n
    ];
    let mut activity: Vec<Vec<(f64, f64)>> = vec![Vec::new(); model.modes().len()];
    for s in &segments {
        for i in 0..n {
            bounds[i].lo = bounds[i].lo.min(s.lo[i]);
            bounds[i].hi = bounds[i].hi.max(s.hi[i]);
        }
        activity[s.mode.0].push((s.t_lo, s.t_hi.min(opts.horizon)));
    }
    for (a, p) in activity.iter_mut().zip(pruned_activity) {
        a.extend(p);
    }
    let activity = activity.into_iter().map(merge_intervals).collect();
    let mut stopped_by = Vec::new();
    if jump_bound_reached && let Some(max) = opts.max_jumps {
        stopped_by.push(AnalysisBound::Jumps { max });
    }
    if segment_cap {
        stopped_by.push(AnalysisBound::Segments {
            max: opts.max_segments,
        });
    }
    if opts.default_horizon && flowpipes.iter().any(|f| f.end == FlowpipeEnd::Horizon) {
        stopped_by.push(AnalysisBound::DefaultHorizon {
            horizon: opts.horizon,
        });
    }

    let mut report = ReachReport {
        verdict: Verdict::NotChecked,
        segments,
        flowpipes,
        jumps,
        guard_steps,
        hits,
        bounds,
        activity,
        jump_bound_reached,
        stopped_by,
        contained: contained_count,
        boundary_only,
        incomplete,
        time_s: 0.0,
        runs_tried: 0,
    };
    report.verdict = if model.forbidden().is_empty() {
        Verdict::NotChecked
    } else {
        let found = if report.hits.is_empty() {
            None
        } else {
            let (cex, tried) = counterexample::search(model, opts, &report);
            report.runs_tried = tried;
            cex
        };
        match found {
            Some(cex) => Verdict::Unsafe(Box::new(cex)),
            None if !report.hits.is_empty() => {
                let h = &report.hits[0];
                Verdict::Unknown {
                    reason: format!(
                        "the over-approximation meets forbidden set #{} in mode {:?} during [{:.6}, {:.6}] ({} segments in all may meet the forbidden set) and {} simulated runs did not enter it",
                        h.forbidden,
                        model.mode(h.mode).name,
                        h.t_lo,
                        h.t_hi,
                        report.hits.len(),
                        report.runs_tried
                    ),
                }
            }
            None if report.incomplete => Verdict::Unknown {
                reason: "a flowpipe lost its error bound (not finite) before the horizon"
                    .to_string(),
            },
            None if !report.stopped_by.is_empty() => Verdict::SafeBounded {
                bounds: report.stopped_by.clone(),
            },
            None => Verdict::Safe,
        }
    };
    report.time_s = start.elapsed().as_secs_f64();
    Ok(report)
}
