//! Whether a state from which a cycle repeats at one instant is out of every run's reach.

use super::{dnf, ends, linear, reset_links, reset_rows, shifted, stack};
use crate::automaton::{Cmp, Expr, LinearConstraint, Mode};
use crate::verify::guards::Context;
use crate::verify::integer;
use crate::verify::lp::LpResult;
use petgraph::graph::NodeIndex;

/// Whether no run reaches a state from which `cycle` repeats at one
/// instant, shown for each mode `m` of the cycle from `A_m`, the states of
/// `m` from which the cycle (started at `m`) can be taken once and begin
/// again (a [`Stack`]; it holds every state of `m` that repeats the cycle):
///
/// 1. no initial state of `m` is in `A_m` (`m` is not initial, or its
///    declared initial sets miss `A_m`);
/// 2. no flow of `m` arrives in `A_m`: one linear atom `ℓ·x <= c` of the
///    invariant of `m` (a conjunction) is tight on `A_m` and the affine
///    flow has `ℓ·f(x) < 0` there, so just before any state of `A_m` the
///    state was outside the invariant;
/// 3. no edge into `m` but the cycle's own lands in `A_m` (each with an
///    affine reset).
///
/// Then the first state of a run that repeats the cycle would be entered
/// by none of the three ways a state is entered (start, flow, jump), the
/// cycle's own edge landing there only from a state that repeats the cycle
/// already. `Ok` with the reason, `Err` with what was not shown.
pub(super) fn unreached<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    cycle: &[u32],
    ints: &[usize],
    d: usize,
) -> Result<String, String> {
    let aut = ctx.aut;
    let tol = ctx.opts.config.lp_tolerance;
    let k = cycle.len();
    let mut starts = Vec::new();
    for r in 0..k {
        let rotated: Vec<u32> = cycle[r..].iter().chain(&cycle[..r]).copied().collect();
        let (m, _) = ends(aut, rotated[0]);
        let node = NodeIndex::new(m);
        let rec = &aut.graph[node];
        let name = rec.name.clone();
        let st = stack(aut, &rotated, d)?;
        if st.opaque {
            return Err(format!(
                "a reset on the cycle through `{name}` is not affine data"
            ));
        }
        // Every case of the stack together with `extra` (over `blocks`
        // stacked states, block 0 the state in `m`) has no point.
        let empty_with = |extra: &[(LinearConstraint, bool)], blocks: usize| -> bool {
            let all_ints: Vec<usize> = (0..blocks)
                .flat_map(|b| ints.iter().map(move |&i| b * d + i))
                .collect();
            st.cubes.iter().all(|cube| {
                let mut owned: Vec<(LinearConstraint, bool)> = Vec::new();
                for &(b, a, v) in cube {
                    let Some(c) = linear(aut, a) else {
                        return false;
                    };
                    owned.push((shifted(c, b, blocks), v));
                }
                let widen = |c: &LinearConstraint| {
                    let mut w = c.clone();
                    w.a.resize(d * blocks, 0.0);
                    w
                };
                owned.extend(st.links.iter().map(|c| (widen(c), true)));
                owned.extend(extra.iter().map(|(c, v)| (widen(c), *v)));
                let lits: Vec<(&LinearConstraint, bool)> =
                    owned.iter().map(|(c, v)| (c, *v)).collect();
                matches!(
                    integer::decide(d * blocks, &lits, &all_ints, tol),
                    LpResult::Infeasible
                )
            })
        };
        let blocks = k + 1;
        // 1. Start.
        if rec.initial {
            let sets = aut.initial_sets(rec.q);
            if sets.is_empty() {
                return Err(format!(
                    "`{name}` is initial with no initial set declared: a run may start there"
                ));
            }
            for set in sets {
                let extra: Vec<(LinearConstraint, bool)> =
                    set.iter().map(|c| (c.clone(), true)).collect();
                if !empty_with(&extra, blocks) {
                    return Err(format!("an initial state of `{name}` may start the cycle"));
                }
            }
        }
        // 2. Flow.
        let Some(flow) = aut.discrete.flows[m].as_ref().filter(|f| f.continuous) else {
            return Err(format!("`{name}` has no affine ODE flow"));
        };
        let inv = dnf(&rec.invariant_expr, true).unwrap_or_default();
        let [cube] = inv.as_slice() else {
            return Err(format!("the invariant of `{name}` is not one conjunction"));
        };
        let barrier = cube.iter().find_map(|&(a, v)| {
            let c = linear(aut, a)?;
            // The atom as `ℓ·x <= c` (or `<`) where it holds.
            let (l, b) = match (c.cmp, v) {
                (Cmp::Le | Cmp::Lt, true) | (Cmp::Ge | Cmp::Gt, false) => (c.a.clone(), c.b),
                (Cmp::Ge | Cmp::Gt, true) | (Cmp::Le | Cmp::Lt, false) => {
                    (c.a.iter().map(|x| -x).collect::<Vec<f64>>(), -c.b)
                }
                (Cmp::Eq, _) => return None,
            };
            let inside = LinearConstraint {
                a: l.clone(),
                cmp: Cmp::Lt,
                b,
            };
            // ℓ·f(x) = (ℓ A) x + ℓ·b_f >= 0.
            let la: Vec<f64> = (0..d)
                .map(|j| l.iter().zip(&flow.a).map(|(li, row)| li * row[j]).sum())
                .collect();
            let lb: f64 = l.iter().zip(&flow.b).map(|(li, bi)| li * bi).sum();
            let rising = LinearConstraint {
                a: la,
                cmp: Cmp::Ge,
                b: -lb,
            };
            (empty_with(&[(inside, true)], blocks) && empty_with(&[(rising, true)], blocks))
                .then(|| c.named(&aut.variables).to_string())
        });
        let Some(barrier) = barrier else {
            return Err(format!(
                "no atom of the invariant of `{name}` shows that no flow arrives there"
            ));
        };
        // 3. Jumps from elsewhere.
        let own = rotated[k - 1];
        for e in aut
            .graph
            .edges_directed(node, petgraph::Direction::Incoming)
            .map(|e| petgraph::visit::EdgeRef::id(&e).index() as u32)
        {
            if e == own {
                continue;
            }
            let label = &aut.edge_rec(e).label;
            let Some(rows) = reset_rows(aut, e, d) else {
                return Err(format!("the reset of `{label}` is opaque"));
            };
            let (src, _) = ends(aut, e);
            let from = Expr::And(
                Box::new(aut.graph[NodeIndex::new(src)].invariant_expr.clone()),
                Box::new(aut.edge_rec(e).expr.clone()),
            );
            let Some(cases) = dnf(&from, true) else {
                return Err(format!("the guard of `{label}` has too many cases"));
            };
            // The source state is block `k + 1`, landing in block 0.
            let wide = k + 2;
            let mut opaque = false;
            let links = reset_links(&rows, k + 1, 0, d, wide, &mut opaque);
            if opaque {
                return Err(format!("the reset of `{label}` is not affine data"));
            }
            for case in &cases {
                let mut extra: Vec<(LinearConstraint, bool)> =
                    links.iter().map(|c| (c.clone(), true)).collect();
                for &(a, v) in case {
                    let Some(c) = linear(aut, a) else {
                        return Err(format!("the guard of `{label}` is opaque"));
                    };
                    extra.push((shifted(c, k + 1, wide), v));
                }
                if !empty_with(&extra, wide) {
                    return Err(format!(
                        "`{label}` may land where `{name}` starts the cycle"
                    ));
                }
            }
        }
        starts.push(format!(
            "`{name}` the face `{barrier}` is tight there and the flow points strictly into it"
        ));
    }
    Ok(format!(
        "no initial state is there, no other edge lands there, and no flow arrives there: in {}",
        starts.join(", ")
    ))
}
