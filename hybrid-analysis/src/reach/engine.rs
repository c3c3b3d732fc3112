//! The analysis: flowpipes per mode, jumps between them, clustering,
//! and the verdict.
//!
//! A waiting list holds initial sets (a zonotope, a mode, an entry-time
//! interval and the number of jumps before it). For each, the flowpipe's
//! segments `Ω_k` ([`super::flowpipe`]) are cut by the mode's invariant; a
//! segment whose cut is proved empty ends the flowpipe (every run has left
//! the mode by then). Each edge's guard set in a segment is
//! `Ω_k ∩ I_source ∩ G_e ∩ { x : R_e x + c_e ∈ I_target }`; maximal runs of
//! consecutive segments with a non-empty guard set are clustered into one
//! box (their template hull in the axis directions, from rigorous support
//! bounds), the reset maps the box to a zonotope, and that zonotope enters
//! the waiting list with the run's time interval. Forbidden polytopes are
//! tested against every segment; the verdict is `safe` only when every test
//! proved emptiness, no flowpipe lost its error bound and no cap cut the
//! analysis short.

use super::counterexample;
use super::flowpipe::{Discretisation, Propagation, to_matrix};
use super::intersect::{Cut, Exactness};
use super::model::{AffineModel, AffineReset, EdgeId, Halfspace, ModeId};
use super::report::{
    FlowpipeEnd, FlowpipeRecord, Hit, JumpRecord, ReachReport, Segment, VariableBounds, Verdict,
};
use super::rounding::{gamma, up};
use super::zonotope::Zonotope;
use nalgebra::{DMatrix, DVector};
use std::collections::VecDeque;
use std::time::Instant;

/// Consecutive segments (their indices) whose guard set is not proved
/// empty, each with the half-spaces that cut it.
type GuardRun = Vec<(usize, Vec<Halfspace>)>;

/// Settings of an analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachOptions {
    /// Time horizon `T`.
    pub horizon: f64,
    /// Time step `r` of the flowpipes.
    pub step: f64,
    /// Most jumps along a run.
    pub max_jumps: usize,
    /// Cap on the number of segments over all flowpipes.
    pub max_segments: usize,
    /// Where linear programs are used.
    pub lp: LpUse,
    /// Simulated runs to look for a counterexample.
    pub counterexample_runs: usize,
    /// Seed of the counterexample search.
    pub seed: u64,
}

impl ReachOptions {
    /// Horizon `T` and step `r`, at most 20 jumps.
    pub fn new(horizon: f64, step: f64) -> ReachOptions {
        ReachOptions {
            horizon,
            step,
            max_jumps: 20,
            max_segments: 2_000_000,
            lp: LpUse::Emptiness,
            counterexample_runs: 200,
            seed: 0,
        }
    }

    /// At most `n` jumps.
    #[must_use]
    pub fn max_jumps(mut self, n: usize) -> ReachOptions {
        self.max_jumps = n;
        self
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
    let cuts: Vec<Cut> = sets
        .iter()
        .filter_map(|(z, rows)| Cut::new(z, rows.iter()))
        .filter(|c| !how.lp || c.len() < 2 || !c.proved_empty(how))
        .collect();
    let n = sets.first()?.0.dim();
    if cuts.is_empty() {
        return None;
    }
    let mut lo = vec![0.0; n];
    let mut hi = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 0..n {
        for sign in [1.0, -1.0] {
            d[i] = sign;
            let cheap: Vec<f64> = cuts.iter().map(|c| c.support(&d)).collect();
            let mut value = cheap.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if how.lp_hulls && cuts.iter().any(|c| c.len() >= 2) {
                let mut order: Vec<usize> = (0..cuts.len()).collect();
                order.sort_by(|a, b| cheap[*b].total_cmp(&cheap[*a]));
                let mut refined = f64::NEG_INFINITY;
                for k in order {
                    if cheap[k] <= refined {
                        break;
                    }
                    refined = refined.max(cuts[k].support_lp(&d));
                }
                value = refined;
            }
            if sign > 0.0 {
                hi[i] = value;
            } else {
                lo[i] = -value;
            }
        }
        d[i] = 0.0;
    }
    Some((lo, hi))
}

/// The box hull of the initial set `[lo, hi] ∩ P` (by rigorous bounds).
pub(crate) fn initial_zonotope(
    lo: &[f64],
    hi: &[f64],
    rows: &[Halfspace],
    how: Exactness,
) -> Option<Zonotope> {
    let b = Zonotope::from_box(lo, hi);
    if rows.is_empty() {
        return Some(b);
    }
    let (l, h) = hull(&[(&b, rows)], how)?;
    let l: Vec<f64> = l.iter().zip(lo).map(|(a, b)| a.max(*b)).collect();
    let h: Vec<f64> = h.iter().zip(hi).map(|(a, b)| a.min(*b)).collect();
    if l.iter().zip(&h).any(|(a, b)| a > b) {
        return None;
    }
    Some(Zonotope::from_box(&l, &h))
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
    let edges = edge_rows(model);
    let mut queue: VecDeque<Task> = VecDeque::new();
    let mut incomplete = false;
    for (si, s) in model.initial().iter().enumerate() {
        let mut rows = s.constraints.constraints.clone();
        rows.extend(model.mode(s.mode).invariant.constraints.iter().cloned());
        if let Some(z) = initial_zonotope(&s.lo, &s.hi, &rows, how) {
            queue.push_back(Task {
                mode: s.mode,
                set: z,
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
                incomplete = true;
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
                if !Cut::new(&seg, rows).is_none_or(|c| c.proved_empty(how)) {
                    hits.push(Hit {
                        forbidden: fi,
                        mode: task.mode,
                        t_lo,
                        t_hi,
                        segment: seg_index,
                    });
                }
            }
            for (ei, e) in my_edges.iter().enumerate() {
                let rows = e.rows(&seg, inv);
                if Cut::new(&seg, rows.iter()).is_none_or(|c| c.proved_empty(how)) {
                    if !runs[ei].is_empty() {
                        closed.push((ei, std::mem::take(&mut runs[ei])));
                    }
                } else {
                    guard_steps += 1;
                    runs[ei].push((seg_index, rows));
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
            if task.depth >= opts.max_jumps {
                jump_bound_reached = true;
                continue;
            }
            let sets: Vec<(&Zonotope, &[Halfspace])> = run
                .iter()
                .map(|(si, rows)| (&segments[*si].set, rows.as_slice()))
                .collect();
            let Some((lo, hi)) = hull(&sets, how) else {
                continue;
            };
            if lo.iter().zip(&hi).any(|(a, b)| a > b) {
                continue;
            }
            let post = with_choice(reset_box(&lo, &hi, &e.reset), e.choice.as_ref());
            let first = &segments[run[0].0];
            let last = &segments[run[run.len() - 1].0];
            let (t_lo, t_hi) = (first.t_lo, last.t_hi);
            let jump_index = jumps.len();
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
                post: post.clone(),
            });
            queue.push_back(Task {
                mode: e.target,
                set: post,
                t_lo,
                t_hi,
                depth: task.depth + 1,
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
    let activity = activity.into_iter().map(merge_intervals).collect();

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
                reason: "a flowpipe stopped before the horizon without a sound bound (error bound not finite, or the segment cap)".to_string(),
            },
            None => Verdict::Safe,
        }
    };
    report.time_s = start.elapsed().as_secs_f64();
    Ok(report)
}
