//! The JSON report of `reach`.

use hybrid_analysis::reach::{AffineModel, ReachOptions, ReachReport, Verdict};
use serde_json::{Map, Value, json};
use std::path::Path;

fn named(model: &AffineModel, x: &[f64]) -> Value {
    let mut m = Map::new();
    for (v, x) in model.variables().iter().zip(x) {
        m.insert(v.clone(), json!(x));
    }
    Value::Object(m)
}

/// `{"verdict", "sets", "jumps", "time_s", "bounds", "modes", ...}`: the
/// verdict (`safe`, `safe-bounded`, `unsafe`, `unknown`, `not_checked`),
/// the bounds of the analysis's own that cut it short (`stopped_by`), the
/// counts, the
/// per-variable bounds `[lo, hi]` over the horizon, per mode the time
/// intervals in which it may be active, the jumps after clustering, and
/// the counterexample or the reason.
pub fn report_json(
    model: &AffineModel,
    r: &ReachReport,
    opts: &ReachOptions,
    svg: Option<&Path>,
) -> Value {
    let mut bounds = Map::new();
    for (v, b) in model.variables().iter().zip(&r.bounds) {
        bounds.insert(v.clone(), json!([b.lo, b.hi]));
    }
    let mut modes = Map::new();
    for (m, act) in model.modes().iter().zip(&r.activity) {
        modes.insert(
            m.name.clone(),
            json!(act.iter().map(|(a, b)| [*a, *b]).collect::<Vec<_>>()),
        );
    }
    let jumps: Vec<Value> = r
        .jumps
        .iter()
        .map(|j| {
            json!({
                "edge": model.edge(j.edge).label,
                "source": model.mode(j.source).name,
                "target": model.mode(j.target).name,
                "depth": j.depth,
                "time": [j.t_lo, j.t_hi],
                "steps": j.steps,
                "before": {
                    "lo": named(model, &j.pre_lo),
                    "hi": named(model, &j.pre_hi),
                },
                "contained": j.contained_in.is_some(),
            })
        })
        .collect();
    let mut out = json!({
        "model": model.name(),
        "verdict": r.verdict.name(),
        "sets": r.segments.len(),
        "flowpipes": r.flowpipes.len(),
        "jumps": r.jumps.len(),
        "guard_steps": r.guard_steps,
        "time_s": r.time_s,
        "horizon": opts.horizon,
        "step": opts.step,
        "default_horizon": opts.default_horizon,
        "max_jumps": opts.max_jumps,
        "jump_bound_reached": r.jump_bound_reached,
        "stopped_by": r.stopped_by.iter().map(|b| b.to_string()).collect::<Vec<_>>(),
        "contained": r.contained,
        "boundary_only": r.boundary_only,
        "incomplete": r.incomplete,
        "bounds": bounds,
        "modes": modes,
        "jump_sets": jumps,
        "forbidden_hits": r.hits.len(),
        "runs_tried": r.runs_tried,
    });
    let o = out.as_object_mut().expect("an object");
    match &r.verdict {
        Verdict::Unsafe(c) => {
            o.insert(
                "counterexample".to_string(),
                json!({
                    "mode": model.mode(c.mode).name,
                    "x0": named(model, &c.x0),
                    "policy": c.policy,
                    "forbidden": c.forbidden,
                    "t": c.entry.t,
                    "entry_mode": model.mode(c.entry.mode).name,
                    "entry": named(model, &c.entry.x),
                    "jumps": c.jumps.iter().map(|j| json!({
                        "edge": model.edge(j.edge).label,
                        "t": j.t,
                        "before": named(model, &j.before),
                        "after": named(model, &j.after),
                    })).collect::<Vec<_>>(),
                    "dt": c.dt,
                    "recheck_t": c.recheck_t,
                }),
            );
        }
        Verdict::Unknown { reason } => {
            o.insert("reason".to_string(), json!(reason));
        }
        _ => {}
    }
    if let Some(p) = svg {
        o.insert("svg".to_string(), json!(p.display().to_string()));
    }
    out
}
