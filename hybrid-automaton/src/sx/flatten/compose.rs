//! The product of the instances: the flat locations and transitions.

use super::{
    Binding, FlatLocation, FlatTransition, Instance, MAX_LOCATIONS, MAX_TRANSITIONS, Piece,
};
use crate::sx::component::{Body, Component, SxDocument};
use crate::sx::error::{SxError, SxErrorKind};
use crate::sx::source::Source;
use std::collections::BTreeMap;

/// The product locations and transitions of `instances`.
pub(super) fn compose(
    doc: &SxDocument,
    source: &Source,
    instances: &[Instance],
    root: &Component,
) -> Result<(Vec<FlatLocation>, Vec<FlatTransition>), SxError> {
    let parts_of = |i: &Instance| match &doc.components[i.component].body {
        Body::Base {
            locations,
            transitions,
        } => (locations.as_slice(), transitions.as_slice()),
        Body::Network { .. } => (&[][..], &[][..]),
    };
    let root_element = format!("<component id={:?}>", root.id);
    let mut total: usize = 1;
    for i in instances {
        let comp = &doc.components[i.component];
        let n = parts_of(i).0.len();
        if n == 0 {
            return Err(SxErrorKind::Structure {
                reason: format!("base component `{}` has no location", comp.id),
            }
            .at(source, comp.offset, format!("<component id={:?}>", comp.id)));
        }
        total = total.saturating_mul(n);
    }
    if total > MAX_LOCATIONS {
        return Err(SxErrorKind::TooLarge {
            what: format!("the product of the instances' locations ({total})"),
            limit: MAX_LOCATIONS,
        }
        .at(source, root.offset, root_element));
    }
    let element = |i: usize, what: &str| -> String {
        let inst = &instances[i];
        let comp = &doc.components[inst.component].id;
        if inst.path.is_empty() {
            format!("{what} in component {comp:?}")
        } else {
            format!("{what} in component {comp:?} (instance {})", inst.path)
        }
    };
    // Product locations in mixed radix, the last instance fastest.
    let radix: Vec<usize> = instances.iter().map(|i| parts_of(i).0.len()).collect();
    let index_of = |parts: &[usize]| parts.iter().zip(&radix).fold(0, |acc, (p, r)| acc * r + p);
    let mut locations = Vec::with_capacity(total);
    for k in 0..total {
        let mut parts = vec![0; instances.len()];
        let mut rest = k;
        for (slot, r) in parts.iter_mut().zip(&radix).rev() {
            *slot = rest % r;
            rest /= r;
        }
        let mut names = Vec::new();
        let mut invariant = Vec::new();
        let mut flow = Vec::new();
        for (i, &p) in parts.iter().enumerate() {
            let l = &parts_of(&instances[i]).0[p];
            names.push(l.name.as_str());
            let loc = format!("<location id={:?} name={:?}>", l.id, l.name);
            if let Some(t) = &l.invariant {
                invariant.push(Piece {
                    instance: i,
                    text: t.clone(),
                    element: element(i, &format!("<invariant> of {loc}")),
                });
            }
            if let Some(t) = &l.flow {
                flow.push(Piece {
                    instance: i,
                    text: t.clone(),
                    element: element(i, &format!("<flow> of {loc}")),
                });
            }
        }
        locations.push(FlatLocation {
            name: names.join("."),
            parts,
            invariant,
            flow,
        });
    }
    // Which instances declare each label.
    let mut sharers: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, inst) in instances.iter().enumerate() {
        for &l in &inst.alphabet {
            sharers.entry(l).or_default().push(i);
        }
    }
    let label_of = |i: usize, t: usize| -> Option<usize> {
        let (_, ts) = parts_of(&instances[i]);
        let (name, _) = ts[t].label.as_ref()?;
        match instances[i].scope.get(name) {
            Some(Binding::Label(l)) => Some(*l),
            _ => None,
        }
    };
    // Labels used on transitions must be declared.
    for (i, inst) in instances.iter().enumerate() {
        for t in parts_of(inst).1 {
            if let Some((name, offset)) = &t.label
                && !matches!(inst.scope.get(name), Some(Binding::Label(_)))
            {
                return Err(SxErrorKind::Unknown {
                    kind: "label",
                    name: name.clone(),
                }
                .at(
                    source,
                    *offset,
                    element(
                        i,
                        &format!(
                            "<label> of <transition source={:?} target={:?}>",
                            t.source, t.target
                        ),
                    ),
                ));
            }
        }
    }
    let mut transitions = Vec::new();
    for (src, loc) in locations.iter().enumerate() {
        // Interleaving: unlabelled, or a label only this instance declares.
        let mut moves: Vec<Vec<(usize, usize)>> = Vec::new();
        for (i, &p) in loc.parts.iter().enumerate() {
            let (ls, ts) = parts_of(&instances[i]);
            for (t, tr) in ts.iter().enumerate() {
                if tr.source != ls[p].id {
                    continue;
                }
                let solo = label_of(i, t).is_none_or(|l| sharers[&l].len() == 1);
                if solo {
                    moves.push(vec![(i, t)]);
                }
            }
        }
        // Synchronisation: one transition with the label in every sharer.
        for (&l, who) in &sharers {
            if who.len() < 2 {
                continue;
            }
            let mut combos: Vec<Vec<(usize, usize)>> = vec![Vec::new()];
            for &i in who {
                let (ls, ts) = parts_of(&instances[i]);
                let here = &ls[loc.parts[i]].id;
                let options: Vec<usize> = (0..ts.len())
                    .filter(|&t| &ts[t].source == here && label_of(i, t) == Some(l))
                    .collect();
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        options.iter().map(move |&t| {
                            let mut c = c.clone();
                            c.push((i, t));
                            c
                        })
                    })
                    .collect();
                if combos.is_empty() || combos.len() > MAX_TRANSITIONS {
                    break;
                }
            }
            moves.extend(combos);
        }
        for parts in moves {
            if transitions.len() >= MAX_TRANSITIONS {
                return Err(SxErrorKind::TooLarge {
                    what: "the number of product transitions".to_string(),
                    limit: MAX_TRANSITIONS,
                }
                .at(source, root.offset, root_element));
            }
            let mut target = loc.parts.clone();
            let mut guard = Vec::new();
            let mut assignment = Vec::new();
            let mut asap = false;
            let mut priority: Option<i32> = None;
            for &(i, t) in &parts {
                let (ls, ts) = parts_of(&instances[i]);
                let tr = &ts[t];
                target[i] = ls.iter().position(|l| l.id == tr.target).unwrap_or(0);
                let what = format!("<transition source={:?} target={:?}>", tr.source, tr.target);
                if let Some(g) = &tr.guard {
                    guard.push(Piece {
                        instance: i,
                        text: g.clone(),
                        element: element(i, &format!("<guard> of {what}")),
                    });
                }
                if let Some(a) = &tr.assignment {
                    assignment.push(Piece {
                        instance: i,
                        text: a.clone(),
                        element: element(i, &format!("<assignment> of {what}")),
                    });
                }
                asap |= tr.asap;
                if let Some(p) = tr.priority {
                    priority = Some(priority.map_or(p, |q| q.max(p)));
                }
            }
            let (i0, t0) = parts[0];
            transitions.push(FlatTransition {
                source: src,
                target: index_of(&target),
                label: parts.iter().find_map(|&(i, t)| label_of(i, t)),
                offset: parts_of(&instances[i0]).1[t0].offset,
                parts,
                guard,
                assignment,
                asap,
                priority,
            });
        }
    }
    Ok((locations, transitions))
}
