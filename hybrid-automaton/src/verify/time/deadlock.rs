//! Deadlock: states where the flow leaves the mode's region with no edge enabled.

use super::{Found, MAX_CUBES, MAX_NODES, conj, dnf, integer_coordinates, linear};
use crate::automaton::{AffineFlow, Cmp, EdgeId, Expr, LinearConstraint, Mode, ModeId};
use crate::verify::cubes::eval3;
use crate::verify::guards::Context;
use crate::verify::integer;
use crate::verify::lp::LpResult;
use crate::verify::witness::make_exact;
use crate::verify::{Check, CheckKind, Ids, Subject, Verdict, Witness};
use std::collections::BTreeSet;

/// The rows `ℓ A^j` and constants of the derivatives of `ℓ·x - c` along
/// `x' = A x + b`: `L_0 = ℓ·x - c`, `L_j = ℓ A^j x + ℓ A^{j-1} b`.
fn derivatives(c: &LinearConstraint, f: &AffineFlow) -> Vec<(Vec<f64>, f64)> {
    let d = c.a.len();
    let mut out = vec![(c.a.clone(), -c.b)];
    let mut row = c.a.clone();
    for _ in 0..d {
        let rb: f64 = row.iter().zip(&f.b).map(|(r, b)| r * b).sum();
        let next: Vec<f64> = (0..d)
            .map(|j| (0..d).map(|i| row[i] * f.a[i][j]).sum())
            .collect();
        out.push((next.clone(), rb));
        row = next;
    }
    out
}

/// `L (op) 0` as a constraint.
fn sign_constraint(l: &(Vec<f64>, f64), cmp: Cmp) -> LinearConstraint {
    LinearConstraint {
        a: l.0.clone(),
        cmp,
        b: -l.1,
    }
}

fn truth(cmp: Cmp, sign: i8) -> bool {
    match cmp {
        Cmp::Le => sign <= 0,
        Cmp::Lt => sign < 0,
        Cmp::Ge => sign >= 0,
        Cmp::Gt => sign > 0,
        Cmp::Eq => sign == 0,
    }
}

/// A deadlock search state.
struct Search<'a> {
    atoms: Vec<u32>,
    derivs: Vec<Vec<(Vec<f64>, f64)>>,
    cmps: Vec<Cmp>,
    region: &'a Expr,
    guards: Vec<&'a Expr>,
    dim: usize,
    ints: Vec<usize>,
    tol: f64,
    nodes: usize,
    undecided: Option<String>,
}

/// One atom's case: `(order, sign)`, or `None` for flat (every derivative 0).
type Case = Option<(usize, i8)>;

impl Search<'_> {
    fn signs(&self, case: Case) -> [i8; 3] {
        match case {
            None => [0, 0, 0],
            Some((0, s)) => [s, s, s],
            Some((j, s)) => [if j % 2 == 0 { s } else { -s }, 0, s],
        }
    }

    fn constraints(&self, i: usize, case: Case) -> Vec<LinearConstraint> {
        let l = &self.derivs[i];
        // A derivative that vanishes is zero exactly, not within `==`'s band.
        let zero = |r: &(Vec<f64>, f64)| crate::verify::lp::exactly_equal(r.0.clone(), -r.1);
        match case {
            None => l.iter().flat_map(zero).collect(),
            Some((j, s)) => {
                let mut v: Vec<LinearConstraint> = l[..j].iter().flat_map(zero).collect();
                v.push(sign_constraint(
                    &l[j],
                    if s > 0 { Cmp::Gt } else { Cmp::Lt },
                ));
                v
            }
        }
    }

    /// `false` when the assigned cases already rule a deadlock out.
    fn consistent(&self, cases: &[Case]) -> bool {
        let value = |t: usize| {
            move |a: u32| -> Option<bool> {
                let i = self.atoms.iter().position(|&x| x == a)?;
                let c = *cases.get(i)?;
                Some(truth(self.cmps[i], self.signs(c)[t]))
            }
        };
        // Before: in the region, no guard. At: no guard. After: out, no guard.
        if eval3(self.region, &mut value(0)) == Some(false)
            || eval3(self.region, &mut value(2)) == Some(true)
        {
            return false;
        }
        for g in &self.guards {
            for t in 0..3 {
                if eval3(g, &mut value(t)) == Some(true) {
                    return false;
                }
            }
        }
        true
    }

    fn lp(&mut self, cs: &[LinearConstraint]) -> LpResult {
        let lits: Vec<(&LinearConstraint, bool)> = cs.iter().map(|c| (c, true)).collect();
        integer::decide(self.dim, &lits, &self.ints, self.tol)
    }

    /// Depth-first over the atoms' cases; the first deadlock point found.
    fn run(
        &mut self,
        cases: &mut Vec<Case>,
        cs: &mut Vec<LinearConstraint>,
    ) -> Option<(Vec<f64>, Vec<LinearConstraint>)> {
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            self.undecided = Some(format!("the search passed {MAX_NODES} cases"));
            return None;
        }
        let i = cases.len();
        if i == self.atoms.len() {
            return match self.lp(cs) {
                LpResult::Feasible(p) => Some((p, cs.clone())),
                LpResult::Infeasible => None,
                LpResult::Undecided(r) => {
                    self.undecided = Some(r);
                    None
                }
            };
        }
        let mut options: Vec<Case> = vec![None];
        for j in 0..self.derivs[i].len() {
            options.push(Some((j, -1)));
            options.push(Some((j, 1)));
        }
        for case in options {
            // A derivative identically zero cannot be the first non-zero.
            if let Some((j, _)) = case {
                let (r, k) = &self.derivs[i][j];
                if r.iter().all(|&v| v == 0.0) && *k == 0.0 {
                    continue;
                }
            }
            cases.push(case);
            if self.consistent(cases) {
                let added = self.constraints(i, case);
                let n = cs.len();
                cs.extend(added);
                let go = match self.lp(cs) {
                    LpResult::Infeasible => false,
                    LpResult::Undecided(r) => {
                        self.undecided = Some(r);
                        false
                    }
                    LpResult::Feasible(_) => true,
                };
                if go && let Some(found) = self.run(cases, cs) {
                    return Some(found);
                }
                cs.truncate(n);
            }
            cases.pop();
            if self.undecided.is_some() && self.nodes > MAX_NODES {
                return None;
            }
        }
        None
    }
}

/// One deadlock check per non-terminal mode.
pub(crate) fn deadlocks<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>) -> Vec<Check> {
    let aut = ctx.aut;
    let ints = integer_coordinates(aut);
    let mut out = Vec::new();
    for n in aut.graph.node_indices() {
        let m = &aut.graph[n];
        if aut.is_terminal(m.q) {
            continue;
        }
        let about = Subject::Mode(ModeId { index: n.index() });
        let mk = |verdict, summary: String, witnesses| Check {
            kind: CheckKind::Deadlock,
            subject: about.text(aut),
            about: about.clone(),
            verdict,
            summary,
            witnesses,
            rests_on: Vec::new(),
            rests_on_ids: Vec::new(),
        };
        let declared = aut.stop_is_ending(m.q);
        let region = Expr::And(
            Box::new(m.invariant_expr.clone()),
            Box::new(m.stay_expr.clone()),
        );
        let guards: Vec<&Expr> = m.out.iter().map(|&e| &aut.edge_rec(e).expr).collect();
        let labels: Vec<String> = m
            .out
            .iter()
            .map(|&e| aut.edge_rec(e).label.clone())
            .collect();
        // Whatever the flow: no state outside the region escapes every guard.
        let mut parts = vec![match dnf(&region, false) {
            Some(p) => p,
            None => {
                out.push(mk(
                    Verdict::Unverified,
                    "the region has too many cases".into(),
                    Vec::new(),
                ));
                continue;
            }
        }];
        let mut too_many = false;
        for g in &guards {
            match dnf(g, false) {
                Some(p) => parts.push(p),
                None => too_many = true,
            }
        }
        let outside = if too_many { None } else { conj(parts) };
        let Some(outside) = outside else {
            out.push(mk(
                Verdict::Unverified,
                "the guards have too many cases".into(),
                Vec::new(),
            ));
            continue;
        };
        let dim = aut.dimension.unwrap_or(0);
        let mut escapes = false;
        for cube in &outside {
            let owned: Vec<(&LinearConstraint, bool)> = cube
                .iter()
                .filter_map(|&(a, v)| linear(aut, a).map(|c| (c, v)))
                .collect();
            if owned.len() < cube.len() {
                // An opaque literal: decided by the concrete search, not here.
                let f = crate::verify::cubes::Formula::new().and(&region, false);
                let f = guards.iter().fold(f, |f, g| f.and(g, false));
                if !ctx.cubes(&f, 1).cubes.is_empty() {
                    escapes = true;
                }
                break;
            }
            if !matches!(
                integer::decide(dim, &owned, &ints, ctx.opts.config.lp_tolerance),
                LpResult::Infeasible
            ) {
                escapes = true;
                break;
            }
        }
        if !escapes {
            out.push(mk(
                Verdict::Pass,
                if outside.is_empty() || m.invariant == crate::automaton::Guard::True && m.stay == crate::automaton::Guard::True {
                    "the flow never has to stop: wherever the mode cannot flow, an edge is enabled".into()
                } else {
                    let region = if m.stay == crate::automaton::Guard::True || m.stay == m.invariant {
                        format!("`{}`", m.invariant)
                    } else if m.invariant == crate::automaton::Guard::True {
                        format!("`{}`", m.stay)
                    } else {
                        format!("`{}` and `{}`", m.invariant, m.stay)
                    };
                    format!(
                        "wherever the mode cannot flow (outside {region}), an edge of {} is enabled",
                        labels.join(", ")
                    )
                },
                Vec::new(),
            ));
            continue;
        }
        if declared {
            out.push(mk(
                Verdict::Pass,
                "a stop with no edge enabled is declared an ending of the run here".into(),
                Vec::new(),
            ));
            continue;
        }
        let flow = aut.discrete.flows.get(n.index()).and_then(|f| f.as_ref());
        let atoms: BTreeSet<u32> = {
            let mut s = BTreeSet::new();
            region.atoms(&mut s);
            for g in &guards {
                g.atoms(&mut s);
            }
            s
        };
        let all_linear = atoms.iter().all(|&a| linear(aut, a).is_some());
        let Some(flow) = flow.filter(|_| all_linear) else {
            out.push(mk(
                Verdict::Unverified,
                "states where the mode cannot flow escape every guard, and the flow is not known to be affine over linear atoms: whether it reaches them is not decided".into(),
                Vec::new(),
            ));
            continue;
        };
        let found = if flow.continuous {
            let atoms: Vec<u32> = atoms.into_iter().collect();
            let mut search = Search {
                derivs: atoms
                    .iter()
                    .map(|&a| derivatives(linear(aut, a).unwrap(), flow))
                    .collect(),
                cmps: atoms.iter().map(|&a| linear(aut, a).unwrap().cmp).collect(),
                atoms,
                region: &region,
                guards: guards.clone(),
                dim,
                ints: ints.clone(),
                tol: ctx.opts.config.lp_tolerance,
                nodes: 0,
                undecided: None,
            };
            let r = search.run(&mut Vec::new(), &mut Vec::new());
            (r, search.undecided)
        } else {
            map_deadlock(ctx, &region, &guards, flow, &ints)
        };
        match found {
            (Some((p, cs)), _) => {
                let lits: Vec<(&LinearConstraint, bool)> = cs.iter().map(|c| (c, true)).collect();
                let exact = make_exact(&lits, p);
                let verdict = if exact.worst.is_none() { Verdict::Fail } else { Verdict::Unverified };
                let how = if exact.worst.is_none() {
                    ""
                } else {
                    " (seen by the LP only: the point misses a constraint as evaluated)"
                };
                out.push(mk(
                    verdict,
                    format!(
                        "the flow leaves `{}` with no edge enabled, and no stop here is declared an ending{how}",
                        if m.stay == crate::automaton::Guard::True || m.stay == m.invariant {
                            m.invariant.to_string()
                        } else {
                            format!("{} & {}", m.invariant, m.stay)
                        }
                    ),
                    vec![Witness::Deadlock {
                        mode: m.name.clone(),
                        edges: labels.clone(),
                        point: ctx.point(&exact.point),
                        ids: Ids::new(
                            vec![ModeId { index: n.index() }],
                            m.out.iter().map(|&e| EdgeId(e)).collect(),
                        ),
                    }],
                ));
            }
            (None, Some(why)) => out.push(mk(Verdict::Unverified, format!("not decided: {why}"), Vec::new())),
            (None, None) => out.push(mk(
                Verdict::Pass,
                if flow.continuous {
                    "the affine flow never leaves where the mode can flow without an edge enabled just after".into()
                } else {
                    "no step of the affine map leaves where the mode can flow with no edge enabled".into()
                },
                Vec::new(),
            )),
        }
    }
    out
}

/// A step of a discrete-time affine map that leaves the region with no
/// guard enabled before or after it.
fn map_deadlock<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    region: &Expr,
    guards: &[&Expr],
    flow: &AffineFlow,
    ints: &[usize],
) -> (Found, Option<String>) {
    let aut = ctx.aut;
    let dim = flow.b.len();
    let mut before = vec![match dnf(region, true) {
        Some(p) => p,
        None => return (None, Some("the region has too many cases".into())),
    }];
    let mut after = vec![match dnf(region, false) {
        Some(p) => p,
        None => return (None, Some("the region has too many cases".into())),
    }];
    for g in guards {
        match dnf(g, false) {
            Some(p) => {
                before.push(p.clone());
                after.push(p);
            }
            None => return (None, Some("the guards have too many cases".into())),
        }
    }
    let (Some(b), Some(a)) = (conj(before), conj(after)) else {
        return (None, Some("too many cases".into()));
    };
    let image = |c: &LinearConstraint| -> LinearConstraint {
        let a: Vec<f64> = (0..dim)
            .map(|j| (0..dim).map(|i| c.a[i] * flow.a[i][j]).sum())
            .collect();
        let shift: f64 = c.a.iter().zip(&flow.b).map(|(x, y)| x * y).sum();
        LinearConstraint {
            a,
            cmp: c.cmp,
            b: c.b - shift,
        }
    };
    if b.len().saturating_mul(a.len()) > MAX_CUBES {
        return (None, Some("too many cases".into()));
    }
    let mut undecided = None;
    for cb in &b {
        for ca in &a {
            let mut cs: Vec<(LinearConstraint, bool)> = Vec::new();
            for &(at, v) in cb {
                cs.push((linear(aut, at).unwrap().clone(), v));
            }
            for &(at, v) in ca {
                cs.push((image(linear(aut, at).unwrap()), v));
            }
            let lits: Vec<(&LinearConstraint, bool)> = cs.iter().map(|(c, v)| (c, *v)).collect();
            match integer::decide(dim, &lits, ints, ctx.opts.config.lp_tolerance) {
                LpResult::Feasible(p) => {
                    // As constraints that hold: negate the false literals.
                    let held: Vec<LinearConstraint> = cs
                        .iter()
                        .map(|(c, v)| if *v { c.clone() } else { negate(c) })
                        .collect();
                    return (Some((p, held)), None);
                }
                LpResult::Infeasible => {}
                LpResult::Undecided(r) => undecided = Some(r),
            }
        }
    }
    (None, undecided)
}

/// The constraint that holds where `c` is false (`==` has no single one:
/// it is kept, which only makes a witness check stricter).
fn negate(c: &LinearConstraint) -> LinearConstraint {
    let cmp = match c.cmp {
        Cmp::Le => Cmp::Gt,
        Cmp::Lt => Cmp::Ge,
        Cmp::Ge => Cmp::Lt,
        Cmp::Gt => Cmp::Le,
        Cmp::Eq => Cmp::Eq,
    };
    LinearConstraint {
        a: c.a.clone(),
        cmp,
        b: c.b,
    }
}
