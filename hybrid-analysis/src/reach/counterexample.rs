//! The search for a run that enters the forbidden set, once the
//! over-approximation meets it.
//!
//! Candidates, in order: points of the initial set that the linear program
//! finds behind a segment that meets the forbidden set (for flowpipes that
//! start from an initial set, the first coefficients of a segment's
//! generators are those of the initial box, so a point of the segment in
//! the forbidden set names a start); the center and the corners of each
//! initial set that leads to such a segment; then seeded random points.
//! Each start is run eagerly and lazily (RK4 at a quarter of the analysis
//! step), and a run that enters the forbidden set is run again at half that
//! step from the same start: only a run confirmed this way is reported, and
//! only if its entry state lies in the forbidden polytope as written
//! (strict constraints strictly) and in its mode's invariant, re-checked in
//! exact rational arithmetic on the state's and the model's doubles.

use super::engine::{ReachOptions, initial_zonotope};
use super::intersect::exact;
use super::lp;
use super::model::{AffineModel, Halfspace};
use super::report::{Counterexample, ReachReport};
use super::simulate::{JumpPolicy, SimEnd, SimOptions, center_inputs, simulate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Start {
    initial: usize,
    x0: Vec<f64>,
}

fn inside_initial(model: &AffineModel, index: usize, x: &[f64]) -> bool {
    let s = &model.initial()[index];
    x.iter()
        .zip(s.lo.iter().zip(&s.hi))
        .all(|(v, (l, h))| v >= l && v <= h)
        && s.constraints.contains(x, 0.0)
        && model.mode(s.mode).invariant.contains(x, 0.0)
}

/// Whether `x` lies in forbidden polytope `index` and in the invariant of
/// `mode`, in exact rational arithmetic (strict constraints strictly).
pub(crate) fn forbidden_exactly(
    model: &AffineModel,
    index: usize,
    mode: super::model::ModeId,
    x: &[f64],
) -> bool {
    let f = &model.forbidden()[index];
    f.mode.is_none_or(|m| m == mode)
        && f.set
            .constraints
            .iter()
            .enumerate()
            .all(|(i, h)| exact::satisfies(h, x, f.is_strict(i)))
        && model
            .mode(mode)
            .invariant
            .constraints
            .iter()
            .all(|h| exact::satisfies(h, x, false))
}

/// The initial set at the root of segment `seg`'s flowpipe.
fn root_initial(report: &ReachReport, seg: usize) -> Option<usize> {
    let mut fp = report.segments[seg].flowpipe;
    loop {
        let rec = &report.flowpipes[fp];
        if let Some(i) = rec.initial {
            return Some(i);
        }
        fp = report.jumps[rec.from_jump?].source_flowpipe;
    }
}

/// Looks for a confirmed counterexample; returns it (if any) and the number
/// of runs simulated.
pub fn search(
    model: &AffineModel,
    opts: &ReachOptions,
    report: &ReachReport,
) -> (Option<Counterexample>, usize) {
    let budget = opts.counterexample_runs;
    if budget == 0 {
        return (None, 0);
    }
    let n = model.dim();
    let mut starts: Vec<Start> = Vec::new();
    // 1. Witnesses behind hits in flowpipes from an initial set.
    let mut roots: Vec<usize> = Vec::new();
    let picks = spread(report.hits.len(), 12);
    for hi in picks {
        let hit = report.hits[hi];
        let Some(root) = root_initial(report, hit.segment) else {
            continue;
        };
        if !roots.contains(&root) {
            roots.push(root);
        }
        let seg = &report.segments[hit.segment];
        if report.flowpipes[seg.flowpipe].initial.is_none() {
            continue;
        }
        let rows: Vec<&Halfspace> = seg
            .invariant
            .iter()
            .chain(&model.forbidden()[hit.forbidden].set.constraints)
            .collect();
        let Some(xi) = lp::witness(&seg.set, &rows) else {
            continue;
        };
        let s = &model.initial()[root];
        let mut init_rows = s.constraints.constraints.clone();
        init_rows.extend(model.mode(s.mode).invariant.constraints.iter().cloned());
        let Some(z0) = initial_zonotope(&s.lo, &s.hi, &init_rows, opts.lp.exactness()) else {
            continue;
        };
        let m = z0.order();
        let mut x0: Vec<f64> = z0.center.iter().copied().collect();
        for j in 0..m.min(xi.len()) {
            for i in 0..n {
                x0[i] += z0.generators[(i, j)] * xi[j].clamp(-1.0, 1.0);
            }
        }
        for (i, v) in x0.iter_mut().enumerate() {
            *v = v.clamp(s.lo[i], s.hi[i]);
        }
        starts.push(Start { initial: root, x0 });
    }
    if roots.is_empty() {
        roots = (0..model.initial().len()).collect();
    }
    // 2. Centers and corners.
    for &r in &roots {
        let s = &model.initial()[r];
        starts.push(Start {
            initial: r,
            x0: s.lo.iter().zip(&s.hi).map(|(l, h)| 0.5 * (l + h)).collect(),
        });
        let corners = if n <= 8 { 1usize << n } else { 256 };
        for c in 0..corners {
            let x0 = (0..n)
                .map(|i| {
                    if (c >> (i % 64)) & 1 == 1 {
                        s.hi[i]
                    } else {
                        s.lo[i]
                    }
                })
                .collect();
            starts.push(Start { initial: r, x0 });
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut tried = 0usize;
    let dt = opts.step / 4.0;
    let centers = center_inputs(model);
    let mut next_random = 0usize;
    loop {
        let start = if next_random < starts.len() {
            next_random += 1;
            let s = &starts[next_random - 1];
            Start {
                initial: s.initial,
                x0: s.x0.clone(),
            }
        } else {
            let r = roots[rng.random_range(0..roots.len())];
            let s = &model.initial()[r];
            Start {
                initial: r,
                x0: (0..n)
                    .map(|i| rng.random_range(s.lo[i]..=s.hi[i]))
                    .collect(),
            }
        };
        if !inside_initial(model, start.initial, &start.x0) {
            tried += 1;
            if tried >= budget * 4 {
                return (None, tried.min(budget));
            }
            continue;
        }
        // Inputs: the centers first, then random corners of each box.
        let inputs = if tried < budget / 2 {
            centers.clone()
        } else {
            model
                .modes()
                .iter()
                .map(|m| {
                    m.flow.input.as_ref().map(|(lo, hi)| {
                        lo.iter()
                            .zip(hi)
                            .map(|(l, h)| if rng.random_bool(0.5) { *l } else { *h })
                            .collect()
                    })
                })
                .collect()
        };
        let mode = model.initial()[start.initial].mode;
        for policy in [JumpPolicy::Eager, JumpPolicy::Lazy] {
            if tried >= budget {
                return (None, tried);
            }
            tried += 1;
            let so = SimOptions::new(dt, opts.horizon, opts.simulation_jumps())
                .policy(policy)
                .stop_at_forbidden(true);
            let run = simulate(model, mode, &start.x0, &inputs, so);
            let SimEnd::Forbidden { index } = run.end else {
                continue;
            };
            let again = simulate(
                model,
                mode,
                &start.x0,
                &inputs,
                SimOptions { dt: dt / 2.0, ..so },
            );
            if again.end != (SimEnd::Forbidden { index }) {
                continue;
            }
            let entry = run
                .points
                .last()
                .cloned()
                .expect("a run has its initial state");
            let (entry, mut jumps) = if forbidden_exactly(model, index, entry.mode, &entry.x) {
                (entry, run.jumps)
            } else {
                // The first state inside as evaluated may fail exactly (a
                // boundary, or a state within the run's tolerance outside
                // the invariant): look further along the same run for one
                // that holds exactly.
                let full = simulate(model, mode, &start.x0, &inputs, so.stop_at_forbidden(false));
                let Some(p) = full
                    .points
                    .iter()
                    .find(|p| p.t >= entry.t && forbidden_exactly(model, index, p.mode, &p.x))
                else {
                    continue;
                };
                (p.clone(), full.jumps)
            };
            jumps.retain(|j| j.t <= entry.t);
            let recheck_t = again.points.last().map_or(f64::NAN, |p| p.t);
            return (
                Some(Counterexample {
                    mode,
                    x0: start.x0,
                    inputs,
                    policy,
                    forbidden: index,
                    entry,
                    jumps,
                    dt,
                    recheck_t,
                }),
                tried,
            );
        }
    }
}

/// Up to `k` indices spread over `0..len` (first and last included).
fn spread(len: usize, k: usize) -> Vec<usize> {
    if len <= k {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..k).map(|i| i * (len - 1) / (k - 1)).collect();
    v.dedup();
    v
}
