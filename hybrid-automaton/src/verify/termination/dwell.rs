//! Dwell per mode: declared measures and ranking reals of the affine flow.

use super::{Ctx, Lit, check, exact_eq, live_stays, round_down, round_up, unit_row};
use crate::automaton::{Cmp, Dwell, HybridAutomaton, LinearConstraint, Mode, ModeId};
use crate::solver::{ConvexProblem, SolveStatus};
use crate::verify::lp::LpResult;
use crate::verify::report::Named;
use crate::verify::skeleton::{Move, Skeleton};
use crate::verify::{Check, CheckKind, Ids, Subject, Verdict, Witness};
use petgraph::graph::NodeIndex;

/// A declared dwell measure proved (or not) from the mode's affine flow;
/// `None` when no measure is declared. Each question is exact, over the
/// state `x` and its derivative (or next value) `y = A x + b`, so that no
/// product of the model's doubles is rounded: a state where the mode stays
/// and `c·y > -rate` (`c·y - c·x > -rate` for a map) refutes the rate, and
/// a lower bound of `c·x` there, proposed by the float LP, is proved.
pub(super) fn dwell_measure<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, n: NodeIndex) -> Option<Check> {
    let aut = sk.aut;
    let Dwell::Measure { c, rate } = &aut.discrete.dwell[n.index()] else {
        return None;
    };
    let rate = *rate;
    let subject = Named::new(Subject::Mode(ModeId { index: n.index() }), aut);
    let Some(flow) = &aut.discrete.flows[n.index()] else {
        return Some(check(
            CheckKind::Dwell,
            subject,
            Verdict::Unverified,
            "a dwell measure is declared but the flow is not known to be affine".into(),
        ));
    };
    let dim = flow.b.len();
    let unverified = |why: String| {
        Some(check(
            CheckKind::Dwell,
            subject.clone(),
            Verdict::Unverified,
            why,
        ))
    };
    if c.len() != dim {
        return unverified(format!(
            "the measure has {} coefficients for a flow over {dim} reals",
            c.len()
        ));
    }
    let pad = |lc: &LinearConstraint, to: usize| {
        let mut a = lc.a.clone();
        a.resize(to, 0.0);
        LinearConstraint {
            a,
            cmp: lc.cmp,
            b: lc.b,
        }
    };
    // y_i - Σ_j a_ij x_j = b_i.
    let flow_rows: Vec<Lit> = (0..dim)
        .flat_map(|i| {
            let mut a = vec![0.0; 2 * dim];
            for (j, &v) in flow.a[i].iter().enumerate() {
                a[j] = -v;
            }
            a[dim + i] += 1.0;
            exact_eq(a, flow.b[i])
        })
        .collect();
    let mut rate_row = vec![0.0; 2 * dim];
    for (i, &ci) in c.iter().enumerate() {
        rate_row[dim + i] = ci;
        if !flow.continuous {
            rate_row[i] = -ci;
        }
    }
    let too_slow = (
        LinearConstraint {
            a: rate_row,
            cmp: Cmp::Gt,
            b: -rate,
        },
        true,
    );
    let obj = c.clone();
    let name = |i: usize| aut.variables.get(i).cloned().unwrap_or(format!("x{i}"));
    let step_name = if flow.continuous { "d/dt " } else { "next " };
    let flow_names: Vec<String> = (0..2 * dim)
        .map(|i| {
            if i < dim {
                name(i)
            } else {
                format!("{step_name}{}", name(i - dim))
            }
        })
        .collect();
    let bound_names: Vec<String> = (0..=dim)
        .map(|i| if i < dim { name(i) } else { "measure".into() })
        .collect();
    let mut least = f64::INFINITY;
    let m = &sk.modes[n.index()];
    for k in live_stays(sk, n.index()) {
        let opaque = m.stay_witness[k].keys().any(|a| {
            aut.atom(a)
                .is_some_and(|v| matches!(v.kind, crate::automaton::AtomKind::Opaque))
                && aut.var_atom_constraint(a).is_none()
        });
        let refuting = if opaque {
            Verdict::Unverified
        } else {
            Verdict::Fail
        };
        for linear in &m.stay_linear[k] {
            // The linear literals of the stay polyhedron; an opaque one
            // is left out, which only adds states.
            let lits = aut.linear_of(linear);
            let mut rows: Vec<Lit> = lits.iter().map(|&(lc, v)| (pad(lc, 2 * dim), v)).collect();
            rows.extend(flow_rows.iter().cloned());
            rows.push(too_slow.clone());
            let refs: Vec<(&LinearConstraint, bool)> = rows.iter().map(|(l, v)| (l, *v)).collect();
            let decided = crate::verify::lp::with_names(&flow_names, || {
                crate::verify::lp::decide(2 * dim, &refs, sk.lp_tolerance)
            });
            match decided {
                LpResult::Infeasible => {}
                LpResult::Feasible(xy) => {
                    let x = &xy[..dim];
                    let y = &xy[dim..];
                    let change: f64 = c
                        .iter()
                        .enumerate()
                        .map(|(i, ci)| ci * (y[i] - if flow.continuous { 0.0 } else { x[i] }))
                        .sum();
                    let mut ch = check(
                        CheckKind::Dwell,
                        subject,
                        refuting,
                        format!(
                            "the measure does not decrease by {rate} where the mode stays: its rate is {change} at the state shown"
                        ),
                    );
                    ch.witnesses.push(Witness::Stay {
                        mode: aut.graph[n].name.clone(),
                        assignment: m.stay_witness[k].clone(),
                        at: x.iter().enumerate().map(|(i, v)| (name(i), *v)).collect(),
                        path: Vec::new(),
                        ids: Ids::modes(vec![ModeId { index: n.index() }]),
                    });
                    return Some(ch);
                }
                LpResult::Undecided(r) => {
                    return unverified(format!("the LP did not decide: {r}"));
                }
            }
            // A lower bound of c·x: proposed by the float LP, proved exactly
            // (`z = c·x`, no state with `z < bound`).
            let proposal = match maximum(dim, &lits, &obj) {
                Some(Some(v)) => -v,
                Some(None) => continue,
                None => {
                    return unverified(
                        "the measure is not shown bounded below where the mode stays".into(),
                    );
                }
            };
            let mut bound = round_down(proposal);
            let mut proved = false;
            for _ in 0..3 {
                let mut rows: Vec<Lit> =
                    lits.iter().map(|&(lc, v)| (pad(lc, dim + 1), v)).collect();
                let mut a: Vec<f64> = c.iter().map(|v| -v).collect();
                a.push(1.0);
                rows.extend(exact_eq(a, 0.0));
                rows.push((unit_row(dim + 1, dim, Cmp::Lt, bound), true));
                let refs: Vec<(&LinearConstraint, bool)> =
                    rows.iter().map(|(l, v)| (l, *v)).collect();
                let decided = crate::verify::lp::with_names(&bound_names, || {
                    crate::verify::lp::decide(dim + 1, &refs, sk.lp_tolerance)
                });
                match decided {
                    LpResult::Infeasible => {
                        proved = true;
                        break;
                    }
                    LpResult::Feasible(p) => {
                        bound = round_down(p[dim].min(bound) - bound.abs().max(1.0) * 1e-6);
                    }
                    LpResult::Undecided(r) => {
                        return unverified(format!("the LP did not decide: {r}"));
                    }
                }
            }
            if !proved {
                return unverified(format!(
                    "the measure is not shown bounded below where the mode stays (last bound tried: {bound})"
                ));
            }
            least = least.min(bound);
        }
    }
    let unit = if flow.continuous {
        "per unit of time"
    } else {
        "per step"
    };
    Some(check(
        CheckKind::Dwell,
        subject,
        Verdict::ResolvedByVariant,
        format!(
            "the measure decreases by at least {rate} {unit} and is at least {least} where the mode stays: each visit is finite"
        ),
    ))
}

/// A visit of node `n` proved finite from its affine ODE, with no measure
/// declared: a real whose rate is a non-zero constant in the mode is a
/// ranking function when it is bounded, in the direction it moves, on every
/// polyhedron where the mode stays (so the flow reaches a guard, or leaves,
/// within a time the bound gives). `None` when no such real is found.
pub(super) fn dwell_by_flow<Q: Mode, X>(sk: &Skeleton<'_, Q, X>, n: NodeIndex) -> Option<Check> {
    let aut = sk.aut;
    if !matches!(aut.discrete.dwell[n.index()], Dwell::Undeclared) {
        return None;
    }
    let flow = aut.discrete.flows[n.index()].as_ref()?;
    if !flow.continuous {
        return None;
    }
    let m = &sk.modes[n.index()];
    if !m.exact {
        return None;
    }
    let live = live_stays(sk, n.index());
    if live.is_empty() {
        return None;
    }
    let dim = flow.b.len();
    'var: for j in 0..dim {
        let rate = flow.b[j];
        if rate == 0.0 || !rate.is_finite() || flow.a[j].iter().any(|&v| v != 0.0) {
            continue;
        }
        let sign = rate.signum();
        // The float LP only proposes how far the real gets on the closure
        // of each polyhedron; the bound stands only when the exact decision
        // shows no state of the polyhedron beyond it.
        let mut far = f64::NEG_INFINITY;
        for &k in &live {
            for linear in &m.stay_linear[k] {
                let Some(lits) = linear_literals(aut, linear) else {
                    continue 'var;
                };
                let mut obj = vec![0.0; dim];
                obj[j] = -sign;
                match maximum(dim, &lits, &obj) {
                    Some(Some(v)) => far = far.max(v),
                    Some(None) => {}
                    None => continue 'var,
                }
            }
        }
        if !far.is_finite() {
            continue 'var;
        }
        let proposed = round_up(far);
        let mut unit = vec![0.0; dim];
        unit[j] = sign;
        let beyond = crate::automaton::LinearConstraint {
            a: unit,
            cmp: crate::automaton::Cmp::Gt,
            b: proposed,
        };
        for &k in &live {
            for linear in &m.stay_linear[k] {
                let Some(mut lits) = linear_literals(aut, linear) else {
                    continue 'var;
                };
                lits.push((&beyond, true));
                if !matches!(
                    crate::verify::lp::decide(dim, &lits, sk.lp_tolerance),
                    crate::verify::lp::LpResult::Infeasible
                ) {
                    continue 'var;
                }
            }
        }
        let far = proposed;
        let name = aut
            .variables
            .get(j)
            .cloned()
            .unwrap_or_else(|| format!("x{j}"));
        let bound = sign * far;
        let (dir, cmp) = if sign > 0.0 {
            ("increases", "at most")
        } else {
            ("decreases", "at least")
        };
        return Some(check(
            CheckKind::Dwell,
            Named::new(Subject::Mode(ModeId { index: n.index() }), aut),
            Verdict::ResolvedByVariant,
            format!(
                "`{name}` {dir} at the constant rate {} and is {cmp} {bound} wherever the mode stays: each visit lasts a bounded time",
                rate.abs()
            ),
        ));
    }
    None
}

/// The linear literals `(constraint, value)` of a stay polyhedron, or
/// `None` when one of its atoms is not linear.
fn linear_literals<'a, Q: Mode, X>(
    aut: &'a HybridAutomaton<Q, X>,
    linear: &[(u32, bool)],
) -> Option<Vec<(&'a crate::automaton::LinearConstraint, bool)>> {
    linear
        .iter()
        .map(|&(a, v)| match &aut.atoms[a as usize].sem {
            crate::automaton::AtomSem::Linear(lc) => Some((lc, v)),
            _ => None,
        })
        .collect()
}

/// The float LP's `max -obj·x` over the closure of `lits` (a search, never
/// a proof): `Some(None)` when it is empty, `None` when the solver fails.
fn maximum(
    dim: usize,
    lits: &[(&crate::automaton::LinearConstraint, bool)],
    obj: &[f64],
) -> Option<Option<f64>> {
    let mut p = ConvexProblem::new(dim);
    let mut build = || -> Result<(), crate::solver::SolverError> {
        for &(lc, v) in lits {
            let row: Vec<(usize, f64)> =
                lc.a.iter()
                    .copied()
                    .enumerate()
                    .filter(|t| t.1 != 0.0)
                    .collect();
            let neg: Vec<(usize, f64)> = row.iter().map(|&(i, x)| (i, -x)).collect();
            use crate::automaton::Cmp::*;
            match (lc.cmp, v) {
                (Le | Lt, true) | (Ge | Gt, false) => {
                    p.less_equal(&row, lc.b)?;
                }
                (Ge | Gt, true) | (Le | Lt, false) => {
                    p.less_equal(&neg, -lc.b)?;
                }
                (Eq, true) => {
                    p.equal(&row, lc.b)?;
                }
                (Eq, false) => {}
            }
        }
        for (i, &o) in obj.iter().enumerate() {
            p.add_linear(i, o)?;
        }
        Ok(())
    };
    build().ok()?;
    let s = p.solve().ok()?;
    match s.status {
        SolveStatus::Infeasible => Some(None),
        st if st.is_solved() => Some(Some(-s.objective)),
        _ => None,
    }
}
/// Whether and how long node `n` can stay.
pub(super) fn dwell<Q: Mode, X>(
    ctx: &Ctx<'_, '_, Q, X>,
    n: NodeIndex,
    proof: Option<Check>,
) -> Check {
    let sk = ctx.sk;
    let aut = sk.aut;
    let q = aut.graph[n].name.clone();
    let subject = Named::new(Subject::Mode(ModeId { index: n.index() }), aut);
    let m = &sk.modes[n.index()];
    let stay_text = aut.graph[n].stay.to_string();
    if sk.region[n.index()].is_none() {
        return check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            "not reachable".into(),
        );
    }
    let live = live_stays(sk, n.index());
    if live.is_empty() && m.exact {
        return check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            format!(
                "never stays: wherever it can be, an edge is enabled or its stay condition `{stay_text}` is false"
            ),
        );
    }
    match &aut.discrete.dwell[n.index()] {
        Dwell::Budget { max_steps } => {
            return check(
                CheckKind::Dwell,
                subject,
                Verdict::ResolvedByBudget,
                format!(
                    "may stay (stay condition `{stay_text}`), at most {max_steps} steps per visit by its step budget: a visit that reaches {max_steps} steps with no edge enabled ends the run"
                ),
            );
        }
        Dwell::Measure { .. } => {
            if let Some(p) = proof {
                return p;
            }
        }
        Dwell::Undeclared => {
            if let Some(p) = proof {
                return p;
            }
        }
    }
    if !m.exact {
        return check(
            CheckKind::Dwell,
            subject,
            Verdict::Unverified,
            "too many atoms to enumerate; no dwell bound declared".into(),
        );
    }
    let ex = ctx.ex();
    let k = live[0];
    let found = (0..ex.states.len()).find(|&i| {
        ex.states[i].node == n.index()
            && ex.succ[i].iter().any(|&(j, mv)| mv == Move::Stay && j == i)
    });
    match found {
        Some(i) => {
            let assignment = m
                .stay_witness
                .get(
                    live.iter()
                        .copied()
                        .find(|&k| sk.lits_hold(&m.stays[k], &ex.states[i].vals))
                        .unwrap_or(k),
                )
                .cloned()
                .unwrap_or_default();
            let lits: Vec<String> = assignment
                .iter()
                .map(|(a, v)| if *v { a.clone() } else { format!("!{a}") })
                .collect();
            let mut c = if aut.ending().cycles() {
                check(
                    CheckKind::Dwell,
                    subject,
                    Verdict::Pass,
                    format!(
                        "may stay for ever where {{{}}} (stay condition `{stay_text}`, no edge enabled); the model {}, so no dwell bound is required",
                        lits.join(", "),
                        aut.ending()
                    ),
                )
            } else {
                check(
                    CheckKind::Dwell,
                    subject,
                    Verdict::Fail,
                    format!(
                        "possible livelock inside the mode: it may stay for ever where {{{}}} (stay condition `{stay_text}`, no edge enabled), and no step budget or measure bounds a visit",
                        lits.join(", ")
                    ),
                )
            };
            c.witnesses.push(Witness::Stay {
                mode: q.clone(),
                assignment,
                at: sk.named(&ex.states[i].vals),
                path: ctx.path(i),
                ids: Ids::modes(vec![ModeId { index: n.index() }]),
            });
            c
        }
        None if ex.complete => check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            format!("never stays {}", ctx.exhausted()),
        ),
        None if aut.ending().cycles() => check(
            CheckKind::Dwell,
            subject,
            Verdict::Pass,
            format!(
                "no dwell bound is required: the model {} (stay condition `{stay_text}`)",
                aut.ending()
            ),
        ),
        None => check(
            CheckKind::Dwell,
            subject,
            Verdict::Unverified,
            format!(
                "may stay for ever (stay condition `{stay_text}`) with no dwell bound; {}",
                ctx.truncated()
            ),
        ),
    }
}
