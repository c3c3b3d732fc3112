//! Dead edges and vacuous atoms: an edge whose guard cannot hold within its
//! source invariant can never be taken, and an atom of a guard that is
//! constant within the invariant says nothing there. Both are model bugs
//! as often as not. An edge is taken where its guard holds and no edge of
//! higher priority out of the same mode is enabled, so an edge that higher
//! guards shadow everywhere is dead too.

use super::cubes::Formula;
use super::guards::{Context, inexact_note, mode_guards, too_many};
use super::report::Named;
use super::{Check, CheckKind, Ids, Subject, Verdict, Witness};
use crate::automaton::{EdgeId, Expr, Mode};
use petgraph::visit::EdgeRef;
use std::collections::BTreeSet;

/// One check per edge, in declaration order: [`Verdict::Fail`] when the
/// guard cannot hold within the source invariant, [`Verdict::Pass`] with a
/// witness state where it holds, [`Verdict::Unverified`] when neither was
/// shown. Atoms of the guard that are constant within the invariant are
/// listed as [`Witness::Vacuous`] (they do not change the verdict).
pub(crate) fn dead_edges_in<Q: Mode, X: 'static>(ctx: &Context<'_, Q, X>) -> Vec<Check> {
    let aut = ctx.aut;
    let singles: Vec<Expr> = (0..ctx.n()).map(Expr::Atom).collect();
    let mut out = Vec::new();
    for e in 0..aut.graph.edge_count() as u32 {
        let rec = aut.edge_rec(e);
        let (source, _) = aut.edge_ends(e);
        let subject = Named::new(Subject::Edge(EdgeId(e)), aut);
        let Some(mg) = mode_guards(aut, source) else {
            continue;
        };
        let within = mg.within();
        // Taken means enabled with no edge of higher priority enabled: the
        // executor takes the higher one.
        let higher: Vec<u32> = aut
            .graph
            .edges(aut.node_of[&source])
            .map(|r| r.id().index() as u32)
            .filter(|&o| o != e && aut.edge_rec(o).priority > rec.priority)
            .collect();
        let main = higher.iter().fold(
            Formula::new().and(mg.invariant, true).and(&rec.expr, true),
            |f, &o| f.and(&aut.edge_rec(o).expr, false),
        );
        let shadow = if higher.is_empty() {
            String::new()
        } else {
            format!(
                " with no edge of higher priority ({}) enabled",
                higher
                    .iter()
                    .map(|&o| aut.edge_rec(o).label.clone())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let within = format!("{within}{shadow}");
        let atoms = main.atoms().len();
        if atoms > ctx.max_atoms() {
            out.push(too_many(
                CheckKind::DeadEdge,
                subject,
                atoms,
                ctx.max_atoms(),
            ));
            continue;
        }
        let edges = vec![rec.label.clone()];
        let ids = Ids::edges(vec![EdgeId(e)]);
        // One satisfiable case is the witness where every atom is linear
        // (its exact point realises it); with opaque atoms a drawn state
        // must realise one, so more cases give it more chances.
        let limit = if ctx.all_linear(&main) { 1 } else { 16 };
        let found = ctx.cubes(&main, limit);
        if found.cubes.is_empty() {
            out.push(Check {
                kind: CheckKind::DeadEdge,
                subject: subject.text,
                about: subject.about,
                verdict: Verdict::Fail,
                summary: format!(
                    "the guard `{}` cannot hold{within}: the edge can never be taken ({})",
                    rec.guard,
                    found.text()
                ),
                witnesses: vec![Witness::Dead { edges, ids }],
                rests_on: Vec::new(),
                rests_on_ids: Vec::new(),
            });
            continue;
        }
        let at = ctx.realise(&main, &found.cubes, false);
        let mut witnesses = Vec::new();
        let mut vacuous = Vec::new();
        let mut guard_atoms = BTreeSet::new();
        rec.expr.atoms(&mut guard_atoms);
        for a in guard_atoms {
            let single = &singles[a as usize];
            for value in [true, false] {
                // Constant `value` when the other value is impossible.
                let other = Formula::new().and(mg.invariant, true).and(single, !value);
                if ctx.cubes(&other, 1).cubes.is_empty() {
                    let name = ctx.name(a);
                    vacuous.push(format!("`{name}` is always {value}{}", mg.within()));
                    witnesses.push(Witness::Vacuous {
                        edges: edges.clone(),
                        atom: name,
                        value,
                        ids: ids.clone(),
                    });
                }
            }
        }
        let vacuous = if vacuous.is_empty() {
            String::new()
        } else {
            format!("; atom(s) constant there: {}", vacuous.join(", "))
        };
        let (verdict, summary) = if at.realised() {
            (
                Verdict::Pass,
                format!(
                    "the guard `{}` holds{within} at the witness ({}){vacuous}",
                    rec.guard,
                    found.text()
                ),
            )
        } else if ctx.all_linear(&main) {
            (
                Verdict::Unverified,
                format!(
                    "the guard `{}` holds{within} within the LP tolerance only ({}){}{vacuous}",
                    rec.guard,
                    found.text(),
                    inexact_note(std::iter::once(&at))
                ),
            )
        } else if ctx.searched() {
            (
                Verdict::Unverified,
                format!(
                    "the guard `{}` can hold{within} over its atoms, but none of {} drawn states realises it{vacuous}",
                    rec.guard, ctx.cases
                ),
            )
        } else {
            (
                Verdict::Unverified,
                format!(
                    "the guard `{}` can hold{within} over its atoms; opaque atoms and no search strategy given{vacuous}",
                    rec.guard
                ),
            )
        };
        witnesses.insert(0, Witness::Live { edges, at, ids });
        let mut c = Check::of(CheckKind::DeadEdge, subject, verdict, summary);
        c.witnesses = witnesses;
        out.push(c);
    }
    out
}
