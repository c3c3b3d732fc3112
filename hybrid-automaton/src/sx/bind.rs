//! The flattened system with its expressions parsed by the core's
//! expression language and bound to the system's variables: each name of
//! an instance replaced by the system variable it is mapped to, or by the
//! number its constant is mapped to (constants folded after binding).
//!
//! - **Flows** are conjunctions of `x' == expression` (in any component of
//!   the product); `false` means no time may pass (an urgent location). A
//!   variable whose derivative no component gives is a free input there
//!   ([`system::Mode::inputs`]): SpaceEx lets it follow any signal within the
//!   invariant. A constant (derivative 0) is none.
//! - **Invariants** and **guards** are conditions; a missing one is `true`.
//! - **Assignments** are conjunctions of `x := e` or `x' == e`, and of
//!   bounds `lo <= x' <= hi` (a nondeterministic reset,
//!   [`system::Edge::ranges`]); a variable no participant assigns keeps its
//!   value, and `x := x` is dropped.

use super::component::{Body, SxDocument};
use super::error::{SxError, SxErrorKind};
use super::expr::{Bound, Piece, and_all, conjuncts, rebind};
use super::flatten::{self, Binding, FlatSystem};
use super::source::Source;
use crate::automaton::{Cmp, Ending};
use crate::expr::{Expr, ExprKind, Type};
use crate::system::{self, System};
use std::collections::{BTreeMap, BTreeSet};

/// What [`build`] needs besides the flattened system.
pub(crate) struct Context<'a> {
    pub(crate) source: &'a Source,
    pub(crate) doc: &'a SxDocument,
    pub(crate) flat: &'a FlatSystem,
    /// Flat variables fixed to a value (constants the initial set pins).
    pub(crate) fixed: &'a BTreeMap<usize, f64>,
    /// The product locations to keep, ascending.
    pub(crate) keep: &'a [usize],
    /// Those among them a run may start in.
    pub(crate) initial: &'a BTreeSet<usize>,
}

/// The system of the kept locations, and for each flat variable its index
/// among the system's variables (`None` when fixed).
pub(crate) fn build(cx: &Context) -> Result<(System, Vec<Option<usize>>), SxError> {
    let flat = cx.flat;
    let mut var_map = Vec::with_capacity(flat.variables.len());
    let mut variables = Vec::new();
    for (i, v) in flat.variables.iter().enumerate() {
        if cx.fixed.contains_key(&i) {
            var_map.push(None);
        } else {
            var_map.push(Some(variables.len()));
            variables.push(v.name.clone());
        }
    }
    let mode_of: BTreeMap<usize, usize> =
        cx.keep.iter().enumerate().map(|(m, &l)| (l, m)).collect();
    let b = Binder {
        cx,
        var_map: &var_map,
        variables: &variables,
    };
    let mut modes = Vec::with_capacity(cx.keep.len());
    for &l in cx.keep {
        modes.push(b.mode(l)?);
    }
    let mut edges = Vec::new();
    for t in flat
        .transitions
        .iter()
        .filter(|t| mode_of.contains_key(&t.source))
    {
        edges.push(b.edge(t, mode_of[&t.source], mode_of[&t.target])?);
    }
    name_edges(&mut edges, &modes);
    let initial = cx
        .initial
        .iter()
        .filter_map(|l| mode_of.get(l).copied())
        .collect();
    Ok((
        System {
            name: flat.system.clone(),
            variables,
            modes,
            edges,
            initial,
            terminal: Vec::new(),
            ending: Ending::Forever,
            relations: Vec::new(),
            jumps_need_target_invariant: true,
            discrete: Vec::new(),
            variants: Vec::new(),
            budgets: Vec::new(),
            time: Default::default(),
        },
        var_map,
    ))
}

struct Binder<'a> {
    cx: &'a Context<'a>,
    var_map: &'a [Option<usize>],
    variables: &'a [String],
}

impl Binder<'_> {
    fn piece<'p>(&'p self, p: &'p flatten::Piece) -> Piece<'p> {
        Piece {
            source: self.cx.source,
            text: &p.text,
            element: &p.element,
        }
    }

    /// What name `n` of instance `inst` becomes.
    fn bound(&self, inst: usize, n: &str) -> Result<Bound, SxErrorKind> {
        let instance = &self.cx.flat.instances[inst];
        match instance.scope.get(n) {
            Some(Binding::Variable(i)) => match (self.var_map[*i], self.cx.fixed.get(i)) {
                (Some(j), _) => Ok(Bound::Name(self.variables[j].clone())),
                (None, Some(v)) => Ok(Bound::Value(*v)),
                (None, None) => unreachable!("a variable is kept or fixed"),
            },
            Some(Binding::Constant(v)) => Ok(Bound::Value(*v)),
            Some(Binding::Label(_)) => Err(SxErrorKind::Conflict {
                reason: format!("`{n}` is a label, not a variable"),
            }),
            None if n == "pi" => Ok(Bound::Value(std::f64::consts::PI)),
            None => Err(SxErrorKind::UnknownName {
                name: n.to_string(),
                component: self.cx.doc.components[instance.component].id.clone(),
                known: param_names(self.cx.doc, instance.component),
            }),
        }
    }

    /// The condition of `p`, bound; `what` names the kind for errors
    /// (primed names are refused in conditions).
    fn condition(&self, p: &flatten::Piece) -> Result<Expr, SxError> {
        let piece = self.piece(p);
        let e = piece.condition((0, p.text.as_str().len()))?;
        let mut primed = None;
        e.visit(&mut |x| {
            if let ExprKind::Primed(n) = &x.kind {
                primed.get_or_insert((x.span, n.clone()));
            }
        });
        if let Some((span, n)) = primed {
            return Err(piece.error_in(
                0,
                span,
                SxErrorKind::Expression {
                    reason: format!("`{n}'` is only allowed in flows and assignments"),
                },
            ));
        }
        rebind(&e, &|n| self.bound(p.instance, n)).map_err(|(s, k)| piece.error_in(0, s, k))
    }

    fn mode(&self, l: usize) -> Result<system::Mode, SxError> {
        let loc = &self.cx.flat.locations[l];
        let invariant = and_all(
            loc.invariant
                .iter()
                .map(|p| self.condition(p))
                .collect::<Result<_, _>>()?,
        );
        let n = self.variables.len();
        let mut rates: Vec<Option<Expr>> = vec![None; n];
        let mut inputs = Vec::new();
        let mut urgent = false;
        for p in &loc.flow {
            let piece = self.piece(p);
            let e = piece.condition((0, p.text.as_str().len()))?;
            for c in conjuncts(&e) {
                match &c.kind {
                    ExprKind::Bool(true) => {}
                    ExprKind::Bool(false) => urgent = true,
                    ExprKind::Compare(Cmp::Eq, lhs, rhs) if rhs.ty() == Type::Real => {
                        let ExprKind::Primed(target) = &lhs.kind else {
                            return Err(not_an_ode(&piece, c.span));
                        };
                        let value = rebind(rhs, &|n| self.bound(p.instance, n))
                            .map_err(|(s, k)| piece.error_in(0, s, k))?;
                        // `c' == 0` for a constant (a param mapped to a
                        // number, or one no bind gives a value) says what it is.
                        if self.is_constant_param(p.instance, target)
                            && super::expr::value(&value) == Some(0.0)
                        {
                            continue;
                        }
                        let j = self.target(p, target, lhs.span, "a derivative")?;
                        if rates[j].is_some() {
                            return Err(piece.error_in(
                                0,
                                lhs.span,
                                SxErrorKind::Conflict {
                                    reason: format!(
                                        "a second flow for `{}` in location `{}`",
                                        self.variables[j], loc.name
                                    ),
                                },
                            ));
                        }
                        rates[j] = Some(value);
                    }
                    _ => return Err(not_an_ode(&piece, c.span)),
                }
            }
        }
        let flow = if urgent {
            system::Flow::Urgent
        } else {
            let mut out = Vec::with_capacity(n);
            for (j, r) in rates.into_iter().enumerate() {
                match r {
                    Some(r) => out.push(r),
                    None if self.is_constant(j) => out.push(Expr::num(0.0)),
                    None => {
                        inputs.push(j);
                        out.push(Expr::num(0.0));
                    }
                }
            }
            system::Flow::Ode(out)
        };
        Ok(system::Mode {
            name: loc.name.clone(),
            invariant,
            flow,
            dwell_budget: None,
            inputs,
        })
    }

    /// Whether param `n` of instance `inst` is a constant (mapped to a
    /// number, or a constant param no bind gives a value).
    fn is_constant_param(&self, inst: usize, n: &str) -> bool {
        match self.cx.flat.instances[inst].scope.get(n) {
            Some(Binding::Constant(_)) => true,
            Some(Binding::Variable(i)) => self.cx.flat.variables[*i].constant,
            _ => false,
        }
    }

    fn is_constant(&self, j: usize) -> bool {
        let flat = self.var_map.iter().position(|m| *m == Some(j));
        flat.is_some_and(|i| self.cx.flat.variables[i].constant)
    }

    /// The system variable that `target` of piece `p` names, for `what`.
    fn target(
        &self,
        p: &flatten::Piece,
        target: &str,
        span: crate::expr::Span,
        what: &str,
    ) -> Result<usize, SxError> {
        let piece = self.piece(p);
        let inst = &self.cx.flat.instances[p.instance];
        match inst.scope.get(target) {
            Some(Binding::Variable(i)) if !self.cx.flat.variables[*i].constant => {
                Ok(self.var_map[*i].expect("variables that are not constants are kept"))
            }
            Some(Binding::Variable(_)) | Some(Binding::Constant(_)) => Err(piece.error_in(
                0,
                span,
                SxErrorKind::Conflict {
                    reason: format!("`{target}` is a constant and cannot have {what}"),
                },
            )),
            _ => Err(piece.error_in(
                0,
                span,
                self.bound(p.instance, target)
                    .err()
                    .unwrap_or(SxErrorKind::Unknown {
                        kind: "variable",
                        name: target.to_string(),
                    }),
            )),
        }
    }

    fn edge(
        &self,
        t: &flatten::FlatTransition,
        source: usize,
        target: usize,
    ) -> Result<system::Edge, SxError> {
        let guard = and_all(
            t.guard
                .iter()
                .map(|p| self.condition(p))
                .collect::<Result<_, _>>()?,
        );
        let mut reset: BTreeMap<usize, Expr> = BTreeMap::new();
        let mut ranges: BTreeMap<usize, (Option<Expr>, Option<Expr>, usize, crate::expr::Span)> =
            BTreeMap::new();
        for p in &t.assignment {
            let piece = self.piece(p);
            let (assignments, relations) = piece.assignments_and_relations()?;
            for (rel, at) in relations {
                for c in conjuncts(&rel) {
                    let bad = |reason: String| {
                        piece.error_in(at, c.span, SxErrorKind::Unsupported { what: reason })
                    };
                    let ExprKind::Compare(cmp, l, r) = &c.kind else {
                        return Err(bad(format!(
                            "`{c}` in an assignment: a nondeterministic reset is a conjunction \
                             of bounds `x' >= lo`, `x' <= hi` (or `lo <= x' <= hi`)"
                        )));
                    };
                    let (name, other, upper) = match (&l.kind, &r.kind) {
                        (ExprKind::Primed(n), _) => (n, r, matches!(cmp, Cmp::Le | Cmp::Lt)),
                        (_, ExprKind::Primed(n)) => (n, l, matches!(cmp, Cmp::Ge | Cmp::Gt)),
                        _ => {
                            return Err(bad(format!(
                                "`{c}`: one side of a bound of a nondeterministic reset must be \
                                 a primed variable alone"
                            )));
                        }
                    };
                    let mut primed = false;
                    other.visit(&mut |x| primed |= matches!(x.kind, ExprKind::Primed(_)));
                    if primed {
                        return Err(bad(format!(
                            "`{c}`: a bound of a nondeterministic reset reads the state before \
                             the jump only"
                        )));
                    }
                    let j = self.target(p, name, c.span.shifted(at), "an assignment")?;
                    let value = rebind(other, &|n| self.bound(p.instance, n))
                        .map_err(|(s, k)| piece.error_in(at, s, k))?;
                    let slot =
                        ranges
                            .entry(j)
                            .or_insert((None, None, p.text.file_offset(at), c.span));
                    let both = matches!(cmp, Cmp::Eq);
                    for (is_upper, side) in [(true, &mut slot.1), (false, &mut slot.0)] {
                        if !(both || is_upper == upper) {
                            continue;
                        }
                        if side.is_some() {
                            return Err(bad(format!(
                                "a second {} bound for `{}'` (write one)",
                                if is_upper { "upper" } else { "lower" },
                                self.variables[j]
                            )));
                        }
                        *side = Some(value.clone());
                    }
                }
            }
            for (a, at) in assignments {
                let j = self.target(p, &a.target, a.target_span.shifted(at), "an assignment")?;
                let mut primed = None;
                a.value.visit(&mut |x| {
                    if let ExprKind::Primed(n) = &x.kind {
                        primed.get_or_insert((x.span, n.clone()));
                    }
                });
                if let Some((span, n)) = primed {
                    return Err(piece.error_in(
                        at,
                        span,
                        SxErrorKind::Unsupported {
                            what: format!("`{n}'` on the right of an assignment"),
                        },
                    ));
                }
                let value = rebind(&a.value, &|n| self.bound(p.instance, n))
                    .map_err(|(s, k)| piece.error_in(at, s, k))?;
                if reset.contains_key(&j) {
                    return Err(piece.error_in(
                        at,
                        a.target_span,
                        SxErrorKind::Conflict {
                            reason: format!(
                                "`{}` is assigned twice by one transition",
                                self.variables[j]
                            ),
                        },
                    ));
                }
                let identity = matches!(&value.kind, ExprKind::Name(n) if *n == self.variables[j]);
                if !identity {
                    reset.insert(j, value);
                }
            }
        }
        let mut range_rows = Vec::new();
        for (j, (lo, hi, offset, _)) in ranges {
            let (Some(lo), Some(hi)) = (lo, hi) else {
                return Err(SxErrorKind::Unsupported {
                    what: format!(
                        "a nondeterministic reset of `{}` with a bound on one side only \
                         (give both: `lo <= {0}' <= hi`)",
                        self.variables[j]
                    ),
                }
                .at(self.cx.source, offset, "<assignment>"));
            };
            if reset.contains_key(&j) {
                return Err(SxErrorKind::Conflict {
                    reason: format!(
                        "`{}` is assigned and bounded by one transition",
                        self.variables[j]
                    ),
                }
                .at(self.cx.source, offset, "<assignment>"));
            }
            range_rows.push((j, lo, hi));
        }
        let label = t.parts.iter().find_map(|&(i, k)| {
            let comp = &self.cx.doc.components[self.cx.flat.instances[i].component];
            match &comp.body {
                Body::Base { transitions, .. } => {
                    transitions[k].label.as_ref().map(|l| l.0.clone())
                }
                Body::Network { .. } => None,
            }
        });
        Ok(system::Edge {
            name: String::new(),
            label,
            source,
            target,
            guard,
            reset: reset.into_iter().collect(),
            ranges: range_rows,
            asap: t.asap,
            priority: t.priority,
        })
    }
}

fn not_an_ode(piece: &Piece, span: crate::expr::Span) -> SxError {
    piece.error_in(
        0,
        span,
        SxErrorKind::Unsupported {
            what: "a flow conjunct that is not an equation `x' == expression` (SpaceEx's \
                   differential inclusions cannot be simulated)"
                .to_string(),
        },
    )
}

fn param_names(doc: &SxDocument, c: usize) -> String {
    let names: Vec<&str> = doc.components[c]
        .params
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// Gives every edge a unique name: its label, or `to_<target>`, as is
/// where no other edge has it, else with `_1`, `_2`, … in edge order.
fn name_edges(edges: &mut [system::Edge], modes: &[system::Mode]) {
    let base: Vec<String> = edges
        .iter()
        .map(|e| match &e.label {
            Some(l) => l.clone(),
            None => format!("to_{}", modes[e.target].name.replace('.', "_")),
        })
        .collect();
    let mut count: BTreeMap<&str, usize> = BTreeMap::new();
    for b in &base {
        *count.entry(b.as_str()).or_default() += 1;
    }
    let mut taken: BTreeSet<String> = base
        .iter()
        .filter(|b| count[b.as_str()] == 1)
        .cloned()
        .collect();
    let mut next: BTreeMap<&str, usize> = BTreeMap::new();
    for (e, b) in edges.iter_mut().zip(&base) {
        if count[b.as_str()] == 1 {
            e.name = b.clone();
            continue;
        }
        let k = next.entry(b.as_str()).or_insert(0);
        loop {
            *k += 1;
            let name = format!("{b}_{k}");
            if taken.insert(name.clone()) {
                e.name = name;
                break;
            }
        }
    }
}
