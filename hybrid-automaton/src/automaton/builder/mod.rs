//! [`Builder`]: describing an automaton step by step, and checking the
//! whole description at once.

use super::atom::{Cmp, LinearConstraint, RealVector};
use super::compiled::Expr;
use super::discrete::{DiscreteDecl, IntoMeasure, Measure};
use super::error::BuildError;
use super::flow::{Flow, Ode, Reset};
use super::guard::{Guard, MAX_GUARD_DEPTH, is_identifier};
use super::invariant::Ending;
use super::model::{HybridAutomaton, Mode};
use super::records::{
    AtomRec, AtomSem, BudgetRec, EdgeRec, ModeKind, ModeRec, RealAccess, RelationRec, VariantRec,
};
use petgraph::graph::{DiGraph, EdgeIndex};
use petgraph::visit::EdgeRef;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::Arc;

impl<Q: Mode, X: 'static> HybridAutomaton<Q, X> {
    /// Starts describing an automaton called `name`.
    pub fn builder(name: &str) -> Builder<Q, X> {
        Builder {
            name: name.to_string(),
            modes: Vec::new(),
            names: Vec::new(),
            initial: Vec::new(),
            stays: Vec::new(),
            atoms: Vec::new(),
            edges: Vec::new(),
            relations: Vec::new(),
            variants: Vec::new(),
            budgets: Vec::new(),
            reals: None,
            variables: None,
            invariants: Vec::new(),
            ending: Ending::Terminal,
            time: super::invariant::TimeDecl::default(),
            discrete: DiscreteDecl::default(),
            pending: Vec::new(),
        }
    }
}

/// The name of a mode not named with [`Builder::named`]: its `Debug` text,
/// without the quotes of a string's (a `&str` mode `"q2"` is named `q2`).
pub(crate) fn debug_name<Q: std::fmt::Debug>(q: Q) -> String {
    let d = format!("{q:?}");
    match d.strip_prefix('"').and_then(|r| r.strip_suffix('"')) {
        Some(inner) if !inner.contains(['"', '\\']) => inner.to_string(),
        _ => d,
    }
}

/// An edge for [`Builder::edge`]: `(source, target)` labelled `label`,
/// with guard `true`, the identity reset and no priority until set.
///
/// ```
/// use hybrid_automaton::automaton::{Edge, Guard, Reset};
///
/// let e: Edge<&str, f64> = Edge::new("bounce", "fly", "fly")
///     .guard(Guard::atom("LOW"))
///     .reset(Reset::new("v := -v", |v: &mut f64| *v = -*v))
///     .priority(1);
/// # let _ = e;
/// ```
#[must_use]
pub struct Edge<Q, X> {
    label: String,
    source: Q,
    target: Q,
    guard: Guard,
    reset: Reset<X>,
    priority: Option<i32>,
}

impl<Q, X> Edge<Q, X> {
    /// The edge from `source` to `target` labelled `label`: guard `true`,
    /// the identity reset, no priority.
    pub fn new(label: &str, source: Q, target: Q) -> Self {
        Edge {
            label: label.to_string(),
            source,
            target,
            guard: Guard::True,
            reset: Reset::identity(),
            priority: None,
        }
    }

    /// Its guard `g(source, target)`.
    pub fn guard(self, guard: Guard) -> Self {
        Edge { guard, ..self }
    }

    /// Its reset `r(source, target, x)`.
    pub fn reset(self, reset: Reset<X>) -> Self {
        Edge { reset, ..self }
    }

    /// Its priority: where several edges are enabled, the one with the
    /// larger priority wins; an edge without one ranks below every edge
    /// with one. Takes an `i32` or an `Option<i32>`.
    pub fn priority(self, priority: impl Into<Option<i32>>) -> Self {
        Edge {
            priority: priority.into(),
            ..self
        }
    }
}

/// Describes a [`HybridAutomaton`] step by step; [`build`](Builder::build)
/// checks the whole description at once.
pub struct Builder<Q, X> {
    name: String,
    modes: Vec<(Q, ModeKind<X>)>,
    names: Vec<(Q, String)>,
    initial: Vec<Q>,
    stays: Vec<(Q, Guard)>,
    pub(crate) atoms: Vec<AtomRec<X>>,
    edges: Vec<Edge<Q, X>>,
    relations: Vec<(String, Guard)>,
    variants: Vec<(String, Vec<String>, Measure<X>)>,
    budgets: Vec<(String, Vec<String>, u64)>,
    pub(crate) reals: Option<RealAccess<X>>,
    pub(crate) variables: Option<Vec<String>>,
    pub(crate) invariants: Vec<(Q, Guard)>,
    pub(crate) ending: Ending,
    pub(crate) time: super::invariant::TimeDecl<Q>,
    pub(crate) discrete: DiscreteDecl<Q, X>,
    /// What a builder method could not take, reported by `build`.
    pub(crate) pending: Vec<BuildError>,
}

impl<Q: Mode, X: 'static> Builder<Q, X> {
    /// A mode whose flow is a discrete-time map.
    pub fn mode(mut self, q: Q, flow: impl Flow<X> + 'static) -> Self {
        self.modes.push((q, ModeKind::Discrete(Box::new(flow))));
        self
    }

    /// A mode whose flow is the ODE `ode`, integrated by RK4 with jumps
    /// located by bisection.
    pub fn ode_mode(mut self, q: Q, ode: Ode) -> Self
    where
        X: RealVector,
    {
        self.reals = Some(RealAccess::of());
        self.record_affine_ode(q, &ode);
        self.modes.push((q, ModeKind::Ode(ode)));
        self
    }

    /// An absorbing mode: a run that enters it stops there. It has no flow
    /// and no outgoing edge.
    pub fn terminal(mut self, q: Q) -> Self {
        self.modes.push((q, ModeKind::Terminal));
        self
    }

    /// Names mode `q` in reports, exports and errors: the automaton names
    /// its modes, so a mode type needs no `Display`. A mode not named here is
    /// named by its `Debug` text (an enum's variant name; a string's text
    /// without its quotes). Names are unique
    /// and not empty; a name for a mode that is not declared is refused by
    /// [`build`](Builder::build).
    ///
    /// ```
    /// use hybrid_automaton::automaton::{Edge, HybridAutomaton};
    ///
    /// #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
    /// enum Light { Red, Green }
    ///
    /// let aut = HybridAutomaton::<Light, f64>::builder("light")
    ///     .mode(Light::Red, |_: &mut f64| hybrid_automaton::automaton::Step::Advanced { dt: 1.0 })
    ///     .terminal(Light::Green)
    ///     .named(Light::Green, "go")
    ///     .initial(Light::Red)
    ///     .edge(Edge::new("change", Light::Red, Light::Green))
    ///     .build()
    ///     .unwrap();
    /// assert_eq!(aut.mode_name(Light::Red), Some("Red"));
    /// assert_eq!(aut.mode_name(Light::Green), Some("go"));
    /// ```
    pub fn named(mut self, q: Q, name: &str) -> Self {
        self.names.push((q, name.to_string()));
        self
    }

    /// Adds `q` to the initial modes `I`.
    pub fn initial(mut self, q: Q) -> Self {
        self.initial.push(q);
        self
    }

    /// The condition under which `q` may keep flowing when no outgoing edge
    /// is enabled (default `true`). Where it is false and no edge is enabled
    /// the run stops with `NoEdgeEnabled`; the verifier's exhaustiveness check
    /// asks whether the outgoing guards and this condition cover every case
    /// within the mode's invariant ([`Builder::invariant`] says how the
    /// two relate).
    pub fn stay(mut self, q: Q, guard: Guard) -> Self {
        self.stays.push((q, guard));
        self
    }

    /// An opaque atom: `pred` decides it on the state. `reference` says
    /// where it comes from (a paper's `Some("eq. 6")`, else `None`), `meaning` says in
    /// words what it means.
    pub fn atom(
        mut self,
        name: &str,
        reference: Option<&str>,
        meaning: &str,
        pred: impl Fn(&X) -> bool + Send + Sync + 'static,
    ) -> Self {
        self.atoms.push(AtomRec {
            name: name.to_string(),
            reference: reference.map(str::to_string),
            meaning: meaning.to_string(),
            sem: AtomSem::Opaque(Arc::new(pred)),
        });
        self
    }

    /// A linear atom `a·x (cmp) b` on the state's reals.
    pub fn linear_atom(
        mut self,
        name: &str,
        reference: Option<&str>,
        a: Vec<f64>,
        cmp: Cmp,
        b: f64,
    ) -> Self
    where
        X: RealVector,
    {
        self.reals = Some(RealAccess::of());
        let c = LinearConstraint { a, cmp, b };
        self.atoms.push(AtomRec {
            name: name.to_string(),
            reference: reference.map(str::to_string),
            meaning: c.to_string(),
            sem: AtomSem::Linear(c),
        });
        self
    }

    /// Adds `edge` ([`Edge::new`] with its guard, reset and priority).
    pub fn edge(mut self, edge: Edge<Q, X>) -> Self {
        self.edges.push(edge);
        self
    }

    /// A fact over atoms that always holds, e.g. `REACHED => !FAR` written
    /// `!REACHED | !FAR`. The verifier's symbolic checks skip the truth
    /// assignments it excludes; its concrete search tries to break it.
    pub fn relation(mut self, name: &str, holds: Guard) -> Self {
        self.relations.push((name.to_string(), holds));
        self
    }

    /// A variant: a measure that each traversal of one of `edges` decreases.
    ///
    /// With [`Measure::expr`] (an affine expression over the declared
    /// variables) it is a claim the verifier proves or refutes by LP: each of
    /// `edges` decreases it by at least its step wherever the edge can be
    /// taken, and it is bounded below there; a strongly connected set of
    /// modes is then free of livelocks when, repeatedly, some variant's
    /// edges can be removed because no other edge of the set increases it
    /// (a lexicographic order the verifier finds and prints). With the
    /// monitor on, the executor checks each traversal: the measure on the
    /// variables after the jump is at most the one before minus the step.
    ///
    /// With a closure (an opaque measure of the state), the verifier cannot
    /// prove anything, so a livelock it resolves is at most unverified; the
    /// monitor checks that each reading is finite, `>= 0` and strictly
    /// smaller than the previous reading of this variant in the run. A
    /// violation stops the run with `VariantViolated`.
    pub fn variant(mut self, name: &str, edges: &[&str], measure: impl IntoMeasure<X>) -> Self {
        self.variants.push((
            name.to_string(),
            edges.iter().map(|s| s.to_string()).collect(),
            measure.into_measure(),
        ));
        self
    }

    /// A budget: the edges in `edges` may be taken at most `max_traversals`
    /// times in total in one run. The executor always enforces it (the run
    /// stops with `BudgetExceeded` instead of taking one more), so it resolves
    /// every cycle through those edges.
    pub fn budget(mut self, name: &str, edges: &[&str], max_traversals: u64) -> Self {
        self.budgets.push((
            name.to_string(),
            edges.iter().map(|s| s.to_string()).collect(),
            max_traversals,
        ));
        self
    }

    /// Checks the description and builds the automaton.
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::automaton::{BuildError, Edge, HybridAutomaton, Step};
    ///
    /// let step = |_: &mut f64| Step::Advanced { dt: 1.0 };
    /// let ok = HybridAutomaton::<&str, f64>::builder("two")
    ///     .mode("a", step)
    ///     .terminal("b")
    ///     .initial("a")
    ///     .edge(Edge::new("go", "a", "b"))
    ///     .build();
    /// assert!(ok.is_ok());
    ///
    /// // An edge to a mode that is not declared.
    /// let bad = HybridAutomaton::<&str, f64>::builder("two")
    ///     .mode("a", step)
    ///     .initial("a")
    ///     .edge(Edge::new("go", "a", "c"))
    ///     .build();
    /// assert!(matches!(bad, Err(BuildError::UnknownMode { .. })));
    /// ```
    ///
    /// # Errors
    ///
    /// The first [`BuildError`] of the description: a mode or a name declared
    /// twice or not at all, a guard over an atom not declared, a linear atom or
    /// an affine reset that does not fit the variables, no initial mode, or a
    /// declaration (variant, budget, discrete variable, dwell bound) that names
    /// what is not there.
    pub fn build(self) -> Result<HybridAutomaton<Q, X>, BuildError> {
        let Builder {
            name,
            modes,
            names: mode_names,
            initial,
            stays,
            atoms,
            edges,
            relations,
            variants,
            budgets,
            reals,
            variables,
            invariants,
            ending,
            time,
            discrete,
            pending,
        } = self;
        if let Some(e) = pending.into_iter().next() {
            return Err(e);
        }
        ending.check()?;
        let names = super::variables::declared_names(variables, reals)?;

        // Modes, and their names.
        let mut given: BTreeMap<Q, String> = BTreeMap::new();
        for (q, n) in mode_names {
            if !modes.iter().any(|(m, _)| *m == q) {
                return Err(BuildError::UnknownMode {
                    mode: format!("{q:?}"),
                    place: format!("named `{n}`"),
                });
            }
            if n.trim().is_empty() || given.insert(q, n.clone()).is_some() {
                return Err(BuildError::BadModeName {
                    mode: format!("{q:?}"),
                    name: n,
                });
            }
        }
        let name_of = |q: Q| given.get(&q).cloned().unwrap_or_else(|| debug_name(q));
        let mut graph: DiGraph<ModeRec<Q, X>, EdgeRec<X>> = DiGraph::new();
        let mut node_of = BTreeMap::new();
        let mut taken = BTreeSet::new();
        for (q, kind) in modes {
            if node_of.contains_key(&q) {
                return Err(BuildError::DuplicateMode { mode: name_of(q) });
            }
            if !taken.insert(name_of(q)) {
                return Err(BuildError::BadModeName {
                    mode: format!("{q:?}"),
                    name: name_of(q),
                });
            }
            if let ModeKind::Ode(o) = &kind
                && let Some(reason) = o.problem()
            {
                return Err(BuildError::BadOde {
                    mode: name_of(q),
                    reason,
                });
            }
            let n = graph.add_node(ModeRec {
                q,
                name: name_of(q),
                kind,
                initial: false,
                stay: Guard::True,
                stay_expr: Expr::True,
                invariant: Guard::True,
                invariant_expr: Expr::True,
                out: Vec::new(),
            });
            node_of.insert(q, n);
        }
        let node = |q: Q, place: String| {
            node_of
                .get(&q)
                .copied()
                .ok_or_else(|| BuildError::UnknownMode {
                    mode: name_of(q),
                    place,
                })
        };

        // Atoms.
        let mut index = HashMap::new();
        let mut dimension: Option<(usize, String)> = None;
        for (i, a) in atoms.iter().enumerate() {
            if !is_identifier(&a.name) {
                return Err(BuildError::BadAtomName {
                    atom: a.name.clone(),
                });
            }
            if index.insert(a.name.clone(), i as u32).is_some() {
                return Err(BuildError::DuplicateAtom {
                    atom: a.name.clone(),
                });
            }
            if let AtomSem::Linear(c) = &a.sem {
                if !c.b.is_finite() || c.a.iter().any(|v| !v.is_finite()) {
                    return Err(BuildError::NonFiniteAtom {
                        atom: a.name.clone(),
                    });
                }
                if c.a.iter().all(|&v| v == 0.0) {
                    return Err(BuildError::ZeroAtom {
                        atom: a.name.clone(),
                    });
                }
                if let Some(names) = &names
                    && c.a.len() != names.len()
                {
                    return Err(BuildError::AtomLength {
                        atom: a.name.clone(),
                        found: c.a.len(),
                        variables: names.join(", "),
                        expected: names.len(),
                    });
                }
                match &dimension {
                    None => dimension = Some((c.a.len(), a.name.clone())),
                    Some((n, first)) if *n != c.a.len() => {
                        return Err(BuildError::DimensionMismatch {
                            atom: a.name.clone(),
                            first: first.clone(),
                            expected: *n,
                            found: c.a.len(),
                        });
                    }
                    Some(_) => {}
                }
            }
        }
        let compile = |g: &Guard, place: String| -> Result<Expr, BuildError> {
            if g.depth() > MAX_GUARD_DEPTH {
                return Err(BuildError::GuardTooDeep {
                    place,
                    max: MAX_GUARD_DEPTH,
                });
            }
            Expr::compile(g, &index).map_err(|atom| BuildError::UnknownAtom { atom, place })
        };

        // Initial modes.
        for q in initial {
            let n = node(q, "in the initial modes".to_string())?;
            graph[n].initial = true;
        }
        if !graph.node_weights().any(|m| m.initial) {
            return Err(BuildError::NoInitialMode);
        }

        // Stay conditions.
        let mut stayed = BTreeSet::new();
        for (q, g) in stays {
            let n = node(q, "in a stay condition".to_string())?;
            if !stayed.insert(q) {
                return Err(BuildError::DuplicateStay { mode: name_of(q) });
            }
            if matches!(graph[n].kind, ModeKind::Terminal) {
                return Err(BuildError::StayOnTerminal { mode: name_of(q) });
            }
            graph[n].stay_expr = compile(&g, format!("stay condition of mode `{}`", name_of(q)))?;
            graph[n].stay = g;
        }

        // Invariants.
        let mut with_invariant = BTreeSet::new();
        for (q, g) in invariants {
            let n = node(q, "in an invariant".to_string())?;
            if !with_invariant.insert(q) {
                return Err(BuildError::DuplicateInvariant { mode: name_of(q) });
            }
            graph[n].invariant_expr = compile(&g, format!("invariant of mode `{}`", name_of(q)))?;
            graph[n].invariant = g;
        }

        // Edges.
        let mut label_index: HashMap<String, u32> = HashMap::new();
        for (i, e) in edges.into_iter().enumerate() {
            if e.label.is_empty() {
                return Err(BuildError::EmptyLabel {
                    from: name_of(e.source),
                    to: name_of(e.target),
                });
            }
            if label_index.insert(e.label.clone(), i as u32).is_some() {
                return Err(BuildError::DuplicateLabel { label: e.label });
            }
            let s = node(e.source, format!("as source of edge `{}`", e.label))?;
            let t = node(e.target, format!("as target of edge `{}`", e.label))?;
            if matches!(graph[s].kind, ModeKind::Terminal) {
                return Err(BuildError::EdgeOutOfTerminal {
                    label: e.label,
                    mode: name_of(e.source),
                });
            }
            let expr = compile(&e.guard, format!("guard of edge `{}`", e.label))?;
            let reset = super::affine_reset::checked(
                e.reset,
                &e.label,
                names.as_deref(),
                dimension.as_ref().map(|d| d.0),
            )?;
            graph.add_edge(
                s,
                t,
                EdgeRec {
                    label: e.label,
                    guard: e.guard,
                    expr,
                    reset,
                    priority: e.priority,
                    variants: Vec::new(),
                    budgets: Vec::new(),
                },
            );
        }
        for n in graph.node_indices() {
            let mut out: Vec<u32> = graph.edges(n).map(|e| e.id().index() as u32).collect();
            out.sort_by_key(|&e| {
                let p = graph[EdgeIndex::new(e as usize)].priority;
                (std::cmp::Reverse(p), e)
            });
            graph[n].out = out;
        }

        // The discrete part (it may replace the semantics of atoms over
        // variables, so before anything evaluates an atom).
        let mut atoms = atoms;
        let discrete = discrete.resolve(
            &mut atoms,
            &label_index,
            graph.edge_count(),
            &node_of,
            &|n| matches!(graph[n].kind, ModeKind::Terminal),
            &name_of,
        )?;

        // Relations.
        let mut relation_recs = Vec::new();
        for (rname, holds) in relations {
            if relation_recs.iter().any(|r: &RelationRec| r.name == rname) {
                return Err(BuildError::DuplicateName {
                    kind: "relation",
                    name: rname,
                });
            }
            let expr = compile(&holds, format!("relation `{rname}`"))?;
            relation_recs.push(RelationRec {
                name: rname,
                holds,
                expr,
            });
        }

        // Variants and budgets.
        let resolve = |labels: &[String], place: String| -> Result<Vec<u32>, BuildError> {
            if labels.is_empty() {
                return Err(BuildError::NoEdges { place });
            }
            let mut ids = Vec::new();
            for l in labels {
                let id = *label_index.get(l).ok_or_else(|| BuildError::UnknownEdge {
                    label: l.clone(),
                    place: place.clone(),
                })?;
                if !ids.contains(&id) {
                    ids.push(id);
                }
            }
            Ok(ids)
        };
        let mut variant_recs: Vec<VariantRec<X>> = Vec::new();
        for (vname, labels, measure) in variants {
            if variant_recs.iter().any(|v| v.name == vname) {
                return Err(BuildError::DuplicateName {
                    kind: "variant",
                    name: vname,
                });
            }
            let ids = resolve(&labels, format!("variant `{vname}`"))?;
            let measure = DiscreteDecl::<Q, X>::measure(
                &discrete,
                measure,
                &format!("measure of variant `{vname}`"),
            )?;
            for &e in &ids {
                graph[EdgeIndex::new(e as usize)]
                    .variants
                    .push(variant_recs.len());
            }
            variant_recs.push(VariantRec {
                name: vname,
                edges: ids,
                measure,
            });
        }
        let mut budget_recs: Vec<BudgetRec> = Vec::new();
        for (bname, labels, max) in budgets {
            if budget_recs.iter().any(|b| b.name == bname) {
                return Err(BuildError::DuplicateName {
                    kind: "budget",
                    name: bname,
                });
            }
            let ids = resolve(&labels, format!("budget `{bname}`"))?;
            for &e in &ids {
                graph[EdgeIndex::new(e as usize)]
                    .budgets
                    .push(budget_recs.len());
            }
            budget_recs.push(BudgetRec {
                name: bname,
                edges: ids,
                max,
            });
        }

        let dimension = names
            .as_ref()
            .map(|v| (v.len(), String::new()))
            .or(dimension);
        let variables = names
            .unwrap_or_else(|| super::atom::default_names(dimension.as_ref().map_or(0, |d| d.0)));
        let mut atoms = atoms;
        for a in &mut atoms {
            if let AtomSem::Linear(c) = &a.sem {
                a.meaning = c.named(&variables).to_string();
            }
        }
        Ok(HybridAutomaton {
            name,
            graph,
            node_of,
            atoms,
            relations: relation_recs,
            variants: variant_recs,
            budgets: budget_recs,
            reals,
            dimension: dimension.map(|(n, _)| n),
            variables,
            ending,
            time,
            discrete,
        })
    }
}

#[cfg(test)]
mod tests;
