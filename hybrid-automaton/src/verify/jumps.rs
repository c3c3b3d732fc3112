//! Jump consistency: every state in which an edge can be taken (its guard
//! within the source invariant) is mapped by the edge's reset into the
//! target's invariant.
//!
//! For an identity or affine reset `x' = A x + c` and a linear target
//! invariant, each linear atom `a·x' (op) b` of the target is pulled back
//! to the *image atom* `(aᵀA)·x (op) b - a·c` over the state before the
//! jump, and the question "guard ∧ source invariant ∧ ¬(target invariant)'"
//! is one search over atoms and linear literals ([`super::cubes`]): no cube
//! proves the edge consistent; a cube's LP point, made exact and
//! re-evaluated (guard and source invariant at the point, target invariant
//! at the reset's image of it, as the executor computes it), refutes it.
//! Otherwise (an opaque reset, opaque atoms in the target invariant) drawn
//! states in the guard are pushed through the model's own reset; one that
//! lands outside refutes the edge, and finding none leaves it unverified.

use super::cubes::{Cube, Formula};
use super::guards::{Context, inexact_note, too_many, valuation};
use super::lp::LpResult;
use super::report::Named;
use super::witness::{Point, make_exact_in};
use super::{Check, CheckKind, Concrete, Ids, Realisation, Subject, Verdict, Witness};
use crate::automaton::{AtomSem, EdgeId, Expr, HybridAutomaton, LinearConstraint, Mode};
use std::collections::{BTreeSet, HashMap};

/// The offset of the image atoms of edge `e`.
pub(crate) fn image_offset(n: u32, e: u32) -> u32 {
    n * (1 + e)
}

/// The image atoms of every edge with an identity or affine reset: the
/// linear atoms of the target invariant pulled back through the reset.
pub(crate) fn image_constraints<Q: Mode, X>(
    aut: &HybridAutomaton<Q, X>,
) -> HashMap<u32, LinearConstraint> {
    let n = aut.atoms.len() as u32;
    let mut out = HashMap::new();
    for e in 0..aut.graph.edge_count() as u32 {
        let rec = aut.edge_rec(e);
        let (_, target) = aut.edge_ends(e);
        let Some(m) = aut.mode_rec(target) else {
            continue;
        };
        let affine = rec.reset.affine_rows();
        if affine.is_none() && !rec.reset.is_identity() {
            continue;
        }
        let mut atoms = BTreeSet::new();
        m.invariant_expr.atoms(&mut atoms);
        for a in atoms {
            let AtomSem::Linear(c) = &aut.atoms[a as usize].sem else {
                continue;
            };
            let image = match affine {
                None => c.clone(),
                // The atom reads a real whose new value is not affine data.
                Some((_, Some(known)))
                    if c.a.iter().zip(known).any(|(&ai, &k)| ai != 0.0 && !k) =>
                {
                    continue;
                }
                Some((map, _)) => match pulled_back(c, map.rows(), map.offset()) {
                    Some(image) => image,
                    None => continue,
                },
            };
            out.insert(image_offset(n, e) + a, image);
        }
    }
    out
}

/// `c` at the image `M x + o` of `x`: `(a M) x cmp b - a·o`, composed in
/// exact rationals from the decimals of `c`, `M` and `o`, and rounded to
/// the nearest doubles once. Reason: composing in doubles moves a written
/// `x + 0.1 <= 0.3` to `x <= 0.19999999999999998`, not the `0.2` it is.
/// `None` when an entry is not finite.
fn pulled_back(
    c: &LinearConstraint,
    rows: &[Vec<f64>],
    offset: &[f64],
) -> Option<LinearConstraint> {
    use crate::certificate::{Rational, f64_of_rational, rational_of_decimal};
    use num_traits::Zero;
    let (a, b) = c.exact()?;
    let dim = c.a.len();
    let mut composed = vec![Rational::zero(); dim];
    let mut shift = Rational::zero();
    for (ai, (row, o)) in a.iter().zip(rows.iter().zip(offset)) {
        if ai.is_zero() {
            continue;
        }
        for (j, m) in row.iter().enumerate().take(dim) {
            if *m != 0.0 {
                composed[j] += ai * rational_of_decimal(*m)?;
            }
        }
        shift += ai * rational_of_decimal(*o)?;
    }
    Some(LinearConstraint {
        a: composed.iter().map(f64_of_rational).collect(),
        cmp: c.cmp,
        b: f64_of_rational(&(b - shift)),
    })
}

fn check(subject: &Named, verdict: Verdict, summary: String, witnesses: Vec<Witness>) -> Check {
    let mut c = Check::of(
        CheckKind::JumpConsistency,
        subject.clone(),
        verdict,
        summary,
    );
    c.witnesses = witnesses;
    c
}

/// One jump-consistency check per edge, in declaration order.
pub(crate) fn jumps_in<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>) -> Vec<Check> {
    (0..ctx.aut.graph.edge_count() as u32)
        .map(|e| jump_in(ctx, e))
        .collect()
}

/// A refuting state: before the jump (in the guard and the source
/// invariant) and after it (outside the target invariant), both evaluated.
struct Refutation {
    before: Realisation,
    after: Point,
    after_state: Option<String>,
}

fn jump_in<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>, e: u32) -> Check {
    let aut = ctx.aut;
    let rec = aut.edge_rec(e);
    let (source, target) = aut.edge_ends(e);
    let subject = Named::new(Subject::Edge(EdgeId(e)), aut);
    let (Some(src), Some(tgt)) = (aut.mode_rec(source), aut.mode_rec(target)) else {
        return check(
            &subject,
            Verdict::Fail,
            "an end of the edge is not a mode".into(),
            vec![],
        );
    };
    let (source, target) = (&src.name, &tgt.name);
    if matches!(tgt.invariant_expr, Expr::True) {
        return check(
            &subject,
            Verdict::Pass,
            format!("the target `{target}` has no invariant: every state is in it"),
            vec![],
        );
    }
    let within = if matches!(src.invariant_expr, Expr::True) {
        String::new()
    } else {
        format!(" within the invariant `{}` of `{source}`", src.invariant)
    };
    let taken = Formula::new()
        .and(&src.invariant_expr, true)
        .and(&rec.expr, true);
    let offset = image_offset(ctx.n(), e);
    let bad = taken.clone().and_image(&tgt.invariant_expr, false, offset);
    let atoms = bad.atoms().len();
    if atoms > ctx.max_atoms() {
        return too_many(CheckKind::JumpConsistency, subject, atoms, ctx.max_atoms());
    }
    let into = format!(
        "reset `{}` maps the guard `{}`{within} into the invariant `{}` of `{target}`",
        rec.reset.name(),
        rec.guard,
        tgt.invariant
    );
    if ctx.cubes(&taken, 1).cubes.is_empty() {
        return check(
            &subject,
            Verdict::Pass,
            format!(
                "the edge can never be taken (its guard cannot hold{within}), so it lands nowhere"
            ),
            vec![],
        );
    }
    let mut target_atoms = BTreeSet::new();
    tgt.invariant_expr.atoms(&mut target_atoms);
    let target_linear = target_atoms
        .iter()
        .all(|&a| matches!(aut.atoms[a as usize].sem, AtomSem::Linear(_)));
    // Every atom of the target invariant has an image before the jump:
    // the reset is the identity, affine, or affine in the reals it reads.
    let readable = rec.reset.is_identity()
        || (rec.reset.affine_rows().is_some()
            && target_atoms
                .iter()
                .all(|&a| ctx.linear(offset + a).is_some()));
    let symbolic = readable && target_linear;
    let edges = vec![rec.label.clone()];
    let ids = Ids::edges(vec![EdgeId(e)]);
    let witness = |r: Refutation| Witness::Landing {
        edges: edges.clone(),
        at: r.before,
        after: Some(r.after),
        after_state: r.after_state,
        ids: ids.clone(),
    };
    if symbolic {
        let found = ctx.cubes(&bad, 16);
        if found.cubes.is_empty() {
            return check(
                &subject,
                Verdict::Pass,
                format!(
                    "{into}: no state of the guard lands outside ({})",
                    found.text()
                ),
                vec![],
            );
        }
        if ctx.all_linear(&bad) {
            return match refute_by_points(ctx, e, &taken, &found.cubes) {
                Ok(r) => check(
                    &subject,
                    Verdict::Fail,
                    format!(
                        "a state in the guard{within} lands outside the invariant of `{target}` ({})",
                        found.text()
                    ),
                    vec![witness(r)],
                ),
                Err(at) => {
                    let note = inexact_note(std::iter::once(&at));
                    check(
                        &subject,
                        Verdict::Unverified,
                        format!(
                            "the LP finds a state of the guard landing outside the invariant of `{target}` within its tolerance only ({}){note}",
                            found.text()
                        ),
                        vec![Witness::Landing {
                            edges: edges.clone(),
                            at,
                            after: None,
                            after_state: None,
                            ids: ids.clone(),
                        }],
                    )
                }
            };
        }
    }
    // Concrete search through the model's own reset.
    match refute_by_search(ctx, e, &taken) {
        (Some(r), tried) => check(
            &subject,
            Verdict::Fail,
            format!(
                "a drawn state in the guard{within} lands outside the invariant of `{target}` ({tried} state(s) of the guard tried)"
            ),
            vec![witness(r)],
        ),
        (None, tried) => {
            let why = if !readable {
                "the reset is an opaque function"
            } else if !target_linear {
                "the target invariant has opaque atoms"
            } else {
                "the guard or the source invariant has opaque atoms"
            };
            let summary = if !ctx.searched() {
                format!("not decided: {why} and no search strategy was given")
            } else {
                format!(
                    "not decided: {why}; {tried} drawn state(s) in the guard{within} all landed inside the invariant of `{target}`"
                )
            };
            check(&subject, Verdict::Unverified, summary, vec![])
        }
    }
}

/// Whether the target invariant holds after the reset of `e` applied to
/// the reals `p` (affine or identity resets only), with the image.
/// For a partly affine reset the image has the known rows only (the
/// target invariant reads no other), the others left as they were.
fn lands<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, e: u32, p: &[f64]) -> (bool, Vec<f64>) {
    let rec = aut.edge_rec(e);
    let y = match rec.reset.affine_rows() {
        Some((m, None)) => m.apply(p),
        Some((m, Some(known))) => p
            .iter()
            .enumerate()
            .map(|(i, &v)| if known[i] { m.apply_row(i, p) } else { v })
            .collect(),
        None => p.to_vec(),
    };
    let (_, target) = aut.edge_ends(e);
    let inv = &aut
        .mode_rec(target)
        .expect("edge ends are modes")
        .invariant_expr;
    let inside = inv.eval(&mut |a| match &aut.atoms[a as usize].sem {
        AtomSem::Linear(c) => c.holds(&y),
        AtomSem::Opaque(_) => false,
    });
    (inside, y)
}

/// The state after the jump, by name: of a partly affine reset, only the
/// reals whose new value is known as affine data.
fn after_point<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>, e: u32, y: &[f64]) -> Point {
    let mut p = ctx.point(y);
    if let Some((_, Some(known))) = ctx.aut.edge_rec(e).reset.affine_rows() {
        let mut k = known.iter();
        p.coordinates.retain(|_| k.next().copied().unwrap_or(false));
    }
    p
}

/// A refutation from the LP points of `cubes`, re-evaluated with the
/// model's guard, invariants and reset; else the best inexact attempt.
#[allow(clippy::result_large_err)] // called once per edge; the inexact attempt is the common answer
fn refute_by_points<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    e: u32,
    taken: &Formula<'_>,
    cubes: &[Cube],
) -> Result<Refutation, Realisation> {
    let aut = ctx.aut;
    let mut best: Option<Realisation> = None;
    for cube in cubes {
        let LpResult::Feasible(p) = &cube.lp else {
            continue;
        };
        let lits = ctx.linear_literals(&cube.lits);
        // A cube without linear literals has an LP point of no coordinate:
        // any state realises it, and the reset needs a whole one.
        let mut p = p.clone();
        if p.len() < aut.variables().len() {
            p.resize(aut.variables().len(), 0.0);
        }
        let ex = make_exact_in(&lits, p, &ctx.ints);
        let p = ex.point;
        // In the guard and outside the target in exact arithmetic, at the
        // rational point; the reset is then run on its doubles as well.
        let rational = ex.rational;
        let at_p = |a: u32| {
            ctx.linear(a).is_some_and(|c| {
                rational
                    .as_ref()
                    .is_some_and(|r| super::lp::literal_holds_exactly(c, true, r))
            })
        };
        let in_guard = rational.is_some() && taken.eval(&mut |a| at_p(a));
        let (inside, y) = lands(aut, e, &p);
        let atoms: Vec<u32> = taken.atoms();
        let mut assignment: Vec<(u32, bool)> = atoms.iter().map(|&a| (a, at_p(a))).collect();
        if in_guard && !inside {
            assignment.extend(
                cube.lits
                    .iter()
                    .filter(|&&(a, _)| a >= ctx.n())
                    .map(|&(a, v)| (a, v)),
            );
            return Ok(Refutation {
                before: Realisation {
                    assignment: ctx.assignment(&assignment),
                    point: Some(ctx.point(&p)),
                    exact: true,
                    violation: None,
                    rational: rational.as_deref().map(|r| ctx.rational_point(r)),
                    concrete: Concrete::Point,
                },
                after: after_point(ctx, e, &y),
                after_state: None,
            });
        }
        if best.is_none() {
            let violation = ex.worst.map(|(i, by)| super::witness::Violation {
                constraint: super::witness::literal_text(lits[i].0, lits[i].1, aut.variables()),
                by,
            });
            best = Some(Realisation {
                assignment: ctx.assignment(&cube.lits),
                point: Some(ctx.point(&p)),
                exact: false,
                violation,
                rational: None,
                concrete: Concrete::Inexact,
            });
        }
    }
    Err(best.unwrap_or(Realisation {
        assignment: Default::default(),
        point: None,
        exact: false,
        violation: None,
        rational: None,
        concrete: Concrete::Inexact,
    }))
}

/// Drawn states (and LP points of the guard put into drawn states) that
/// satisfy the guard within the source invariant, pushed through the
/// model's reset; the first that lands outside the target invariant, and
/// how many were tried.
fn refute_by_search<Q: Mode, X: 'static>(
    ctx: &Context<'_, Q, X>,
    e: u32,
    taken: &Formula<'_>,
) -> (Option<Refutation>, usize) {
    let aut = ctx.aut;
    let Some(clone) = ctx.opts.clone else {
        return (None, 0);
    };
    let rec = aut.edge_rec(e);
    let (_, target) = aut.edge_ends(e);
    let inv = &aut
        .mode_rec(target)
        .expect("edge ends are modes")
        .invariant_expr;
    let atoms = taken.atoms();
    let in_guard = |val: &[Option<bool>]| {
        atoms.iter().all(|&a| val[a as usize].is_some())
            && taken.eval(&mut |a| val[a as usize].unwrap_or(false))
    };
    let mut candidates: Vec<X> = ctx
        .drawn
        .iter()
        .filter(|d| in_guard(&d.val) && ctx.counters_integral(&d.x))
        .map(|d| clone(&d.x))
        .collect();
    if let Some(access) = aut.reals {
        for cube in ctx.cubes(taken, 8).cubes {
            let LpResult::Feasible(p) = &cube.lp else {
                continue;
            };
            if p.is_empty() {
                continue;
            }
            let p = make_exact_in(&ctx.linear_literals(&cube.lits), p.clone(), &ctx.ints).point;
            for d in ctx.drawn.iter().take(16) {
                let mut y = clone(&d.x);
                (access.set)(&mut y, &p);
                if in_guard(&valuation(aut, &y)) && ctx.counters_integral(&y) {
                    candidates.push(y);
                }
            }
        }
    }
    let tried = candidates.len();
    for x in candidates {
        let mut y = clone(&x);
        rec.reset.apply(&mut y);
        let after = valuation(aut, &y);
        let mut evaluable = true;
        let inside = inv.eval(&mut |a| match after[a as usize] {
            Some(v) => v,
            None => {
                evaluable = false;
                false
            }
        });
        if evaluable && !inside {
            let before_val = valuation(aut, &x);
            let lits: Vec<(u32, bool)> = atoms
                .iter()
                .map(|&a| (a, before_val[a as usize].unwrap_or(false)))
                .collect();
            let after_point = ctx.reals_of(&y).map(|p| ctx.point(&p)).unwrap_or_default();
            return (
                Some(Refutation {
                    before: Realisation {
                        assignment: ctx.assignment(&lits),
                        point: ctx.reals_of(&x).map(|p| ctx.point(&p)),
                        exact: true,
                        violation: None,
                        rational: None,
                        concrete: Concrete::Found {
                            state: ctx.debug(&x),
                        },
                    },
                    after: after_point,
                    after_state: Some(ctx.debug(&y)),
                }),
                tried,
            );
        }
    }
    (None, tried)
}
