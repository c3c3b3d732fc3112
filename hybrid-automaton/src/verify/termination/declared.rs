//! The declared bounds and variants, checked on every edge that can be taken.

use super::{
    Ctx, Found, change_exceeds, change_row, check, exact_after, lower_bound, on_edge, source_node,
    taken_exactly, unit_row,
};
use crate::automaton::{Cmp, EdgeId, Mode, VarId, VariantId, VariantMeasure};
use crate::certificate::rational_of_f64;
use crate::verify::report::Named;
use crate::verify::skeleton::Opt;
use crate::verify::{Check, CheckKind, Ids, Subject, Verdict, Witness};

/// The declared bounds of variable `i` hold after every jump.
pub(super) fn bounds<Q: Mode, X>(ctx: &Ctx<'_, '_, Q, X>, i: usize) -> Check {
    let sk = ctx.sk;
    let aut = sk.aut;
    let [lo, hi] = sk.bounds[i];
    let subject = Named::new(Subject::Variable(VarId::new(i)), aut);
    let n = sk.n_vars();
    let dim = 2 * n;
    let mut violation: Option<(u32, Vec<f64>, f64)> = None;
    let mut undecided = None;
    'edges: for e in 0..aut.graph.edge_count() as u32 {
        if !aut.discrete.updates[e as usize]
            .iter()
            .any(|(j, _)| *j == i)
        {
            continue;
        }
        // A state where the edge is taken and its update leaves the bound.
        for (cmp, b) in [(Cmp::Lt, lo), (Cmp::Gt, hi)] {
            if !b.is_finite() {
                continue;
            }
            match on_edge(sk, e, dim, &[(unit_row(dim, n + i, cmp, b), true)]) {
                Found::Point(x) => {
                    violation = Some((e, x[..n].to_vec(), x[n + i]));
                    break 'edges;
                }
                Found::Undecided(r) => undecided = Some(r),
                Found::Nothing => {}
            }
        }
    }
    let inexact = sk.modes.iter().any(|m| !m.exact);
    let regions: Vec<String> = aut
        .graph
        .node_indices()
        .filter(|&n| !aut.is_terminal(aut.graph[n].q))
        .filter_map(|n| {
            sk.region[n.index()]
                .as_ref()
                .map(|r| format!("{} [{}, {}]", aut.graph[n].name, r[i][0], r[i][1]))
        })
        .collect();
    if violation.is_none() && undecided.is_none() && !inexact {
        return check(
            CheckKind::Bounds,
            subject,
            Verdict::Pass,
            format!(
                "every update keeps it in [{lo}, {hi}] (values on entry: {})",
                regions.join(", ")
            ),
        );
    }
    let ex = ctx.ex();
    // A reachable jump out of the bounds, re-checked exactly: the edge is
    // taken at the state and its update's exact value is outside.
    let reached = ex.out_of_bounds.iter().find(|(s, e2, after)| {
        let before = &ex.states[*s].vals;
        !(after[i] >= lo && after[i] <= hi)
            && taken_exactly(sk, *e2, before)
            && exact_after(sk, *e2, before).is_some_and(|w| {
                let x = &w[i];
                rational_of_f64(lo).is_some_and(|l| *x < l)
                    || rational_of_f64(hi).is_some_and(|h| *x > h)
            })
    });
    if let Some((s, e2, after)) = reached {
        let mut c = check(
            CheckKind::Bounds,
            subject,
            Verdict::Fail,
            format!(
                "edge `{}` takes it to {}, outside [{lo}, {hi}]",
                aut.edge_rec(*e2).label,
                after[i]
            ),
        );
        c.witnesses.push(Witness::Jump {
            edge: aut.edge_rec(*e2).label.clone(),
            before: sk.named(&ex.states[*s].vals),
            after: sk.named(after),
            path: ctx.path(*s),
            ids: Ids::edges(vec![EdgeId(*e2)]),
        });
        return c;
    }
    if ex.complete {
        return check(
            CheckKind::Bounds,
            subject,
            Verdict::Pass,
            format!(
                "stays in [{lo}, {hi}] {} (no reachable jump leaves it)",
                ctx.exhausted()
            ),
        );
    }
    let Some((e, at, value)) = violation else {
        return match undecided {
            Some(r) => check(
                CheckKind::Bounds,
                subject,
                Verdict::Unverified,
                format!("the LP did not decide: {r}; {}", ctx.truncated()),
            ),
            None => check(
                CheckKind::Bounds,
                subject,
                Verdict::Unverified,
                "a mode has too many atoms to enumerate".into(),
            ),
        };
    };
    let label = aut.edge_rec(e).label.clone();
    let mut c = check(
        CheckKind::Bounds,
        subject,
        Verdict::Unverified,
        format!(
            "edge `{label}` may take it to {value}, outside [{lo}, {hi}]; {}",
            ctx.truncated()
        ),
    );
    let mut after = Vec::new();
    aut.discrete.apply(e, &at, &mut after);
    c.witnesses.push(Witness::Jump {
        edge: label,
        before: sk.named(&at),
        after: sk.named(&after),
        path: Vec::new(),
        ids: Ids::edges(vec![EdgeId(e)]),
    });
    c
}

/// A declared variant: each of its edges decreases its measure by at least
/// its step wherever the edge can be taken, and the measure is bounded
/// below there.
pub(super) fn variant<Q: Mode, X>(ctx: &Ctx<'_, '_, Q, X>, v: usize) -> Check {
    let sk = ctx.sk;
    let aut = sk.aut;
    let rec = &aut.variants[v];
    let subject = Named::new(Subject::Variant(VariantId::new(v)), aut);
    let labels: Vec<String> = rec
        .edges
        .iter()
        .map(|&e| aut.edge_rec(e).label.clone())
        .collect();
    let (expr, text, step) = match &rec.measure {
        VariantMeasure::Opaque(_) => {
            return check(
                CheckKind::Variant,
                subject,
                Verdict::Unverified,
                "its measure is a function of the state: only the monitor checks it".into(),
            );
        }
        VariantMeasure::Affine { expr, text, step } => (expr, text, *step),
    };
    let n = sk.n_vars();
    let dim = 2 * n;
    let mut least = f64::INFINITY;
    let mut bad: Option<(u32, Vec<f64>, &'static str)> = None;
    let mut undecided = None;
    'edges: for &e in &rec.edges {
        // A state where the edge is taken and the measure's change exceeds
        // minus the step.
        match on_edge(sk, e, dim, &[change_row(n, dim, expr, Cmp::Gt, -step)]) {
            Found::Point(x) => {
                bad = Some((e, x[..n].to_vec(), "does not decrease it by"));
                break 'edges;
            }
            Found::Undecided(r) => undecided = Some(r),
            Found::Nothing => {}
        }
        // The float minimum only proposes a lower bound; it is proved below.
        for p in sk.edge_polys(e) {
            match p.minimize(expr, &sk.ints) {
                Opt::Min(m, _) => least = least.min(m),
                Opt::Unbounded => {
                    bad = Some((
                        e,
                        p.lo.clone(),
                        "can be taken where it is not bounded below, so it need not stop",
                    ));
                    break 'edges;
                }
                Opt::Unknown(r) => undecided = Some(r),
                Opt::Empty => {}
            }
        }
    }
    if bad.is_none() && undecided.is_none() {
        match lower_bound(sk, expr, &rec.edges, least) {
            Ok(l) => least = l,
            Err(r) => undecided = Some(r),
        }
    }
    let inexact = rec
        .edges
        .iter()
        .any(|&e| !sk.modes[source_node(aut, e)].exact);
    let Some((e, at, what)) = bad else {
        if let Some(r) = undecided {
            return check(
                CheckKind::Variant,
                subject,
                Verdict::Unverified,
                format!("the LP did not decide: {r}"),
            );
        }
        if inexact {
            return check(
                CheckKind::Variant,
                subject,
                Verdict::Unverified,
                "a source mode has too many atoms to enumerate".into(),
            );
        }
        let low = if least.is_finite() {
            format!("and is at least {least} wherever one is taken")
        } else {
            "(none of them can be taken)".to_string()
        };
        return check(
            CheckKind::Variant,
            subject,
            Verdict::Pass,
            format!(
                "`{text}` decreases by at least {step} on {} {low}",
                labels.join(", ")
            ),
        );
    };
    let label = aut.edge_rec(e).label.clone();
    let node = source_node(aut, e);
    let ex = ctx.ex();
    let mut after = Vec::new();
    let found = ctx.taken_at(e, node).find(|&i| {
        let v = &ex.states[i].vals;
        taken_exactly(sk, e, v) && change_exceeds(sk, e, expr, v, -step)
    });
    if what.starts_with("does")
        && let Some(i) = found
    {
        {
            let before = &ex.states[i].vals;
            aut.discrete.apply(e, before, &mut after);
            let mut c = check(
                CheckKind::Variant,
                subject,
                Verdict::Fail,
                format!(
                    "edge `{label}` {what} {step}: `{text}` goes from {} to {}",
                    expr.eval(before),
                    expr.eval(&after)
                ),
            );
            c.witnesses.push(Witness::Jump {
                edge: label,
                before: sk.named(before),
                after: sk.named(&after),
                path: ctx.path(i),
                ids: Ids::edges(vec![EdgeId(e)]),
            });
            return c;
        }
    }
    if ex.complete {
        return check(
            CheckKind::Variant,
            subject,
            Verdict::Pass,
            format!(
                "`{text}` decreases by at least {step} on {} {} (the LP's candidate on `{label}` is not reachable)",
                labels.join(", "),
                ctx.exhausted()
            ),
        );
    }
    aut.discrete.apply(e, &at, &mut after);
    let mut c = check(
        CheckKind::Variant,
        subject,
        Verdict::Unverified,
        format!(
            "edge `{label}` {what} {step} at the LP's point; {}",
            ctx.truncated()
        ),
    );
    c.witnesses.push(Witness::Jump {
        edge: label,
        before: sk.named(&at),
        after: sk.named(&after),
        path: Vec::new(),
        ids: Ids::edges(vec![EdgeId(e)]),
    });
    c
}
