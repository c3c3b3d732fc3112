//! The guard checks of a mode (disjointness, exhaustiveness) and of the declared relations.

use super::{CUBE_TRIALS, Context};
use crate::automaton::{EdgeId, Expr, HybridAutomaton, Mode, RelationId};
use crate::verify::cubes::{Formula, Found, search_with};
use crate::verify::report::Named;
use crate::verify::witness::Violation;
use crate::verify::{Check, CheckKind, Ids, Realisation, Subject, Verdict, VerifyOptions, Witness};
use std::collections::BTreeSet;

pub(crate) fn valuation<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, x: &X) -> Vec<Option<bool>> {
    let mut reals = Vec::new();
    (0..aut.atoms.len())
        .map(|i| aut.atom_value(i, x, &mut reals))
        .collect()
}

pub(crate) struct ModeGuards<'e> {
    /// (edge id, label, priority, guard), in declaration order.
    pub(crate) edges: Vec<(u32, &'e str, Option<i32>, &'e Expr)>,
    pub(crate) stay: &'e Expr,
    pub(crate) stay_text: String,
    pub(crate) invariant: &'e Expr,
    pub(crate) invariant_text: String,
}

impl ModeGuards<'_> {
    /// ` within the invariant `…`` when there is one.
    pub(crate) fn within(&self) -> String {
        if matches!(self.invariant, Expr::True) {
            String::new()
        } else {
            format!(" within the invariant `{}`", self.invariant_text)
        }
    }
}

pub(crate) fn mode_guards<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, q: Q) -> Option<ModeGuards<'_>> {
    let m = aut.mode_rec(q)?;
    let mut edges: Vec<_> = m
        .out
        .iter()
        .map(|&e| {
            let r = aut.edge_rec(e);
            (e, r.label.as_str(), r.priority, &r.expr)
        })
        .collect();
    edges.sort_by_key(|e| e.0);
    Some(ModeGuards {
        edges,
        stay: &m.stay_expr,
        stay_text: m.stay.to_string(),
        invariant: &m.invariant_expr,
        invariant_text: m.invariant.to_string(),
    })
}

pub(crate) fn too_many(kind: CheckKind, subject: Named, n: usize, max: usize) -> Check {
    Check::of(
        kind,
        subject,
        Verdict::Unverified,
        format!("{n} atoms exceed the limit of {max} for the search"),
    )
}

pub(crate) fn unknown_mode(kind: CheckKind, subject: Named) -> Check {
    Check::of(
        kind,
        subject,
        Verdict::Fail,
        "not a mode of the automaton".to_string(),
    )
}

/// Mode `q` as a subject (a mode that is not the automaton's by its
/// `Debug` text).
fn mode_subject<Q: Mode, X>(aut: &HybridAutomaton<Q, X>, q: Q) -> Named {
    let about = aut
        .mode_id(q)
        .map_or_else(|| Subject::Foreign(aut.name_of(q)), Subject::Mode);
    Named::new(about, aut)
}

/// `; N witness(es) not exact (largest violation …)` when some are not.
pub(crate) fn inexact_note<'w>(ats: impl Iterator<Item = &'w Realisation>) -> String {
    let mut n = 0;
    let mut worst: Option<&Violation> = None;
    for at in ats.filter(|a| !a.exact) {
        n += 1;
        if let Some(v) = &at.violation
            && worst.is_none_or(|w| v.by > w.by)
        {
            worst = Some(v);
        }
    }
    match (n, worst) {
        (0, _) => String::new(),
        (n, Some(v)) => format!("; {n} witness(es) not exact, the worst {v}"),
        (n, None) => format!("; {n} witness(es) not realised by a state"),
    }
}

pub(crate) fn disjointness_in<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>, q: Q) -> Check {
    let subject = mode_subject(ctx.aut, q);
    let Some(mg) = mode_guards(ctx.aut, q) else {
        return unknown_mode(CheckKind::Disjointness, subject);
    };
    let k = mg.edges.len();
    let mut witnesses = Vec::new();
    let mut failed = 0;
    let mut unsure = 0;
    let mut unrealised = 0;
    let mut tally = Found::default();
    let mut rests = BTreeSet::new();
    for i in 0..k {
        for j in i + 1..k {
            let (a, b) = (&mg.edges[i], &mg.edges[j]);
            let main = Formula::new()
                .and(mg.invariant, true)
                .and(a.3, true)
                .and(b.3, true);
            let atoms = main.atoms().len();
            if atoms > ctx.max_atoms() {
                return too_many(CheckKind::Disjointness, subject, atoms, ctx.max_atoms());
            }
            let found = ctx.cubes(&main, CUBE_TRIALS);
            tally.absorb(&found);
            if found.cubes.is_empty() {
                if a.2 == b.2 {
                    rests.extend(ctx.rests_on(&main));
                }
                continue;
            }
            let at = ctx.realise(&main, &found.cubes, false);
            let resolved = a.2 != b.2;
            // An overlap is shown only by a point or a state that satisfies
            // both guards as evaluated: a linear one the LP saw within its
            // tolerance only, or a symbolic one no drawn state realises, is
            // not a refutation.
            let shown = at.realised();
            if !resolved {
                if shown {
                    failed += 1;
                } else if ctx.all_linear(&main) {
                    unsure += 1;
                } else {
                    unrealised += 1;
                }
            }
            witnesses.push(Witness::Overlap {
                edges: vec![a.1.to_string(), b.1.to_string()],
                resolved_by_priority: resolved,
                at,
                ids: Ids::new(
                    ctx.aut.mode_id(q).into_iter().collect(),
                    vec![EdgeId(a.0), EdgeId(b.0)],
                ),
            });
        }
    }
    let note = inexact_note(witnesses.iter().filter_map(Witness::realisation));
    let tally = tally.text();
    let within = mg.within();
    let (verdict, summary) = if failed > 0 {
        (
            Verdict::Fail,
            format!(
                "{failed} pair(s) of guards overlap{within} without a priority to separate them ({tally}){note}"
            ),
        )
    } else if unsure + unrealised > 0 {
        let mut why = Vec::new();
        if unsure > 0 {
            why.push(format!(
                "{unsure} pair(s) of guards overlap{within} within the LP tolerance only, with no point that satisfies both as evaluated"
            ));
        }
        if unrealised > 0 {
            why.push(format!(
                "{unrealised} pair(s) of guards may overlap{within}: the truth values allow it, and no state was found where both hold"
            ));
        }
        (
            Verdict::Unverified,
            format!("{} ({tally}){note}", why.join("; ")),
        )
    } else if !witnesses.is_empty() {
        (
            Verdict::ResolvedByPriority,
            format!(
                "{} pair(s) of guards overlap{within}, each separated by priority ({tally}){note}",
                witnesses.len()
            ),
        )
    } else {
        (
            Verdict::Pass,
            format!("the {k} outgoing guard(s) are pairwise disjoint{within} ({tally})"),
        )
    };
    let mut c = Check::of(CheckKind::Disjointness, subject, verdict, summary);
    c.witnesses = witnesses;
    resting_on(ctx.aut, rests, c)
}

/// `c` resting on the relations `rests` (by name and by ID).
fn resting_on<Q: Mode, X>(
    aut: &HybridAutomaton<Q, X>,
    rests: impl IntoIterator<Item = RelationId>,
    mut c: Check,
) -> Check {
    for r in rests {
        c.rest_on(
            Subject::Relation(r),
            aut.relations[r.0 as usize].name.clone(),
        );
    }
    c
}

pub(crate) fn exhaustiveness_in<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>, q: Q) -> Check {
    let subject = mode_subject(ctx.aut, q);
    let Some(mg) = mode_guards(ctx.aut, q) else {
        return unknown_mode(CheckKind::Exhaustiveness, subject);
    };
    let mut main = Formula::new().and(mg.invariant, true).and(mg.stay, false);
    for e in &mg.edges {
        main = main.and(e.3, false);
    }
    let atoms = main.atoms().len();
    if atoms > ctx.max_atoms() {
        return too_many(CheckKind::Exhaustiveness, subject, atoms, ctx.max_atoms());
    }
    let max = ctx.opts.config.max_witnesses.max(1);
    let found = ctx.cubes(&main, max);
    let rests = if found.cubes.is_empty() {
        ctx.rests_on(&main)
    } else {
        Vec::new()
    };
    let edges: Vec<String> = mg.edges.iter().map(|e| e.1.to_string()).collect();
    let gaps: Vec<Realisation> = found
        .cubes
        .iter()
        .map(|c| ctx.realise(&main, std::slice::from_ref(c), true))
        .collect();
    let all_linear = ctx.all_linear(&main);
    let shown = gaps.iter().filter(|g| g.realised()).count();
    let note = inexact_note(gaps.iter());
    let witnesses: Vec<Witness> = gaps
        .into_iter()
        .map(|at| Witness::Gap {
            edges: edges.clone(),
            at,
            ids: Ids::new(
                ctx.aut.mode_id(q).into_iter().collect(),
                mg.edges.iter().map(|e| EdgeId(e.0)).collect(),
            ),
        })
        .collect();
    let tally = found.text();
    let within = mg.within();
    let n = witnesses.len();
    let more = if found.truncated { " or more" } else { "" };
    let (verdict, summary) = if n == 0 {
        (
            Verdict::Pass,
            format!(
                "the {} outgoing guard(s) and the stay condition `{}` cover every case{within} ({tally})",
                mg.edges.len(),
                mg.stay_text
            ),
        )
    } else if shown > 0 {
        (
            Verdict::Fail,
            format!(
                "{n}{more} case(s){within} where no outgoing guard holds and the stay condition `{}` is false ({tally}){note}",
                mg.stay_text
            ),
        )
    } else if all_linear {
        (
            Verdict::Unverified,
            format!(
                "{n}{more} case(s){within} where no outgoing guard holds and the stay condition `{}` is false within the LP tolerance only, with no point that shows it as evaluated ({tally}){note}",
                mg.stay_text
            ),
        )
    } else {
        (
            Verdict::Unverified,
            format!(
                "{n}{more} case(s){within} where the truth values allow that no outgoing guard holds and the stay condition `{}` is false, and no state was found that shows it ({tally}){note}",
                mg.stay_text
            ),
        )
    };
    let mut c = Check::of(CheckKind::Exhaustiveness, subject, verdict, summary);
    c.witnesses = witnesses;
    resting_on(ctx.aut, rests, c)
}

pub(crate) fn relations_in<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>) -> Vec<Check> {
    let mut out = Vec::new();
    for (i, r) in ctx.aut.relations.iter().enumerate() {
        let subject = Named::new(Subject::Relation(RelationId::new(i)), ctx.aut);
        let main = Formula::new().and(&r.expr, false);
        let atoms = main.atoms().len();
        if atoms > ctx.max_atoms() {
            out.push(too_many(
                CheckKind::Relation,
                subject,
                atoms,
                ctx.max_atoms(),
            ));
            continue;
        }
        // A relation is checked on its own, without the others.
        let found = search_with(ctx, &main, &Formula::new(), CUBE_TRIALS, false);
        let check = |verdict, summary: String, witnesses| Check {
            kind: CheckKind::Relation,
            subject: subject.text.clone(),
            about: subject.about.clone(),
            verdict,
            summary,
            witnesses,
            rests_on: Vec::new(),
            rests_on_ids: Vec::new(),
        };
        if found.cubes.is_empty() {
            out.push(check(
                Verdict::Pass,
                "holds in every case the linear atoms allow".to_string(),
                vec![],
            ));
            continue;
        }
        let at = ctx.realise(&main, &found.cubes, false);
        let all_linear = ctx.all_linear(&main);
        let (verdict, summary) = if at.realised() {
            (Verdict::Fail, "broken by a concrete case".to_string())
        } else if all_linear {
            (
                Verdict::Unverified,
                format!(
                    "the LP finds a point where it is false within its tolerance only{}",
                    inexact_note(std::iter::once(&at))
                ),
            )
        } else if ctx.searched() {
            (
                Verdict::Unverified,
                format!(
                    "not broken by {} drawn states, but its opaque atoms allow it to be false",
                    ctx.cases
                ),
            )
        } else {
            (
                Verdict::Unverified,
                "assumed: opaque atoms and no search strategy given".to_string(),
            )
        };
        out.push(check(
            verdict,
            summary,
            vec![Witness::Counterexample { at }],
        ));
    }
    if !ctx.aut.relations.is_empty() {
        let (verdict, summary) = match ctx.relations_satisfiable() {
            Some(true) => (
                Verdict::Pass,
                "some assignment satisfies all relations together",
            ),
            Some(false) => (
                Verdict::Fail,
                "no assignment satisfies all relations together: every guard check is vacuous",
            ),
            None => (Verdict::Unverified, "too many linked atoms to decide"),
        };
        out.push(Check::of(
            CheckKind::Relation,
            Named::new(Subject::Relations, ctx.aut),
            verdict,
            summary.to_string(),
        ));
    }
    out
}

/// Pairwise disjointness of the guards out of `q` within its invariant:
/// one witness per overlapping pair, [`Verdict::ResolvedByPriority`] when
/// every overlapping pair has different priorities.
pub fn disjointness<Q: Mode, X: 'static>(
    aut: &HybridAutomaton<Q, X>,
    q: Q,
    opts: &VerifyOptions<X>,
) -> Check {
    disjointness_in(&Context::new(aut, opts), q)
}

/// Whether, within the invariant of `q`, its outgoing guards and its stay
/// condition cover every case: one witness per uncovered case found (up to
/// [`VerifyConfig::max_witnesses`](crate::verify::VerifyConfig::max_witnesses)).
pub fn exhaustiveness<Q: Mode, X: 'static>(
    aut: &HybridAutomaton<Q, X>,
    q: Q,
    opts: &VerifyOptions<X>,
) -> Check {
    exhaustiveness_in(&Context::new(aut, opts), q)
}

/// One check per declared relation: [`Verdict::Pass`] when no assignment
/// the linear atoms allow falsifies it, [`Verdict::Fail`] when a point or a
/// drawn state does, [`Verdict::Unverified`] otherwise.
pub fn relations<Q: Mode, X: 'static>(
    aut: &HybridAutomaton<Q, X>,
    opts: &VerifyOptions<X>,
) -> Vec<Check> {
    relations_in(&Context::new(aut, opts))
}

/// The indices of the declared relations that [`relations`] proves.
pub(crate) fn proved_relations<Q: Mode, X: 'static>(
    aut: &HybridAutomaton<Q, X>,
    opts: &VerifyOptions<X>,
) -> Vec<usize> {
    let checks = relations(aut, opts);
    (0..aut.relations.len())
        .filter(|&r| checks.get(r).is_some_and(|c| c.verdict.is_proved()))
        .collect()
}
