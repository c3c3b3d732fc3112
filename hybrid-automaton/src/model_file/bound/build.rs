//! [`BoundModel::build`]: a bound model file and a [`Registry`] made into a
//! [`HybridAutomaton`].

use super::registry::{ReadFn, lookup};
use super::{At, BindingKind, BoundModel, Registry};
use crate::automaton::{
    Edge, ExprError, HybridAutomaton, Measure, Mode, Name, Reset, Var, parse_affine,
    parse_assignments, parse_constraint,
};
use crate::toml_file::ModelFileError;
use std::collections::{BTreeMap, BTreeSet};

impl BoundModel {
    /// Binds the file's names to `registry` and builds the automaton; `mode`
    /// gives the mode value of each mode id of the file.
    ///
    /// Fails, naming the place in the file, when the file uses a name the
    /// registry does not bind, when an expression does not parse or names
    /// an unknown variable or constant, or when `mode` knows no mode of an
    /// id; and, with no place, when the registry binds a function the file
    /// never uses or binds one name twice, or when the automaton does not
    /// build.
    pub fn build<Q: Mode, X: 'static>(
        &self,
        registry: &Registry<X>,
        mode: impl Fn(&str) -> Option<Q>,
    ) -> Result<HybridAutomaton<Q, X>, ModelFileError> {
        let mut b = HybridAutomaton::<Q, X>::builder(&self.name);
        for (name, value) in &registry.constants {
            b = b.constant(name, *value);
        }
        let vars: Vec<&str> = self.variables.iter().map(|v| v.name.as_str()).collect();
        let constants = |n: &str| registry.constant_value(n).map(Name::Const);
        let names = |n: &str| {
            vars.iter()
                .position(|v| *v == n)
                .map(Name::Var)
                .or_else(|| constants(n))
        };
        for v in &self.variables {
            let mut values = [0.0; 3];
            for (k, (text, what)) in [(&v.min, "min"), (&v.max, "max"), (&v.initial, "initial")]
                .into_iter()
                .enumerate()
            {
                let field = format!("variable {}: {what}", v.name);
                let at = v.bounds_at[k];
                let x = parse_affine(text, &constants)
                    .map_err(|e| self.expr_error(at, &field, e))?
                    .constant;
                if !(x.is_finite() && x.fract() == 0.0) {
                    return Err(self.error(
                        Some(at),
                        &field,
                        format!("`{text}` is {x}, not an integer"),
                    ));
                }
                values[k] = x;
            }
            let [lo, hi, initial] = values;
            let field = format!("variable {}", v.name);
            if lo > hi {
                return Err(self.error(
                    Some(v.bounds_at[0]),
                    &field,
                    format!("the bounds [{lo}, {hi}] are empty"),
                ));
            }
            if !(lo..=hi).contains(&initial) {
                return Err(self.error(
                    Some(v.bounds_at[2]),
                    &field,
                    format!("the initial value {initial} is outside the bounds [{lo}, {hi}]"),
                ));
            }
            let read: ReadFn<X> = lookup(&registry.variables, &v.name)
                .cloned()
                .ok_or_else(|| self.unbound(v.at, BindingKind::Variable, &v.name, registry))?;
            let var = Var::int(&v.name, lo, hi)
                .initial(initial)
                .meaning(&v.meaning);
            b = b.var(var, move |x: &X| read(x));
        }
        for a in &self.atoms {
            if let (Some(over), Some(at)) = (&a.over, a.over_at) {
                let field = format!("atom {}: over", a.name);
                parse_constraint(over, &names).map_err(|e| self.expr_error(at, &field, e))?;
                b = b.var_atom(&a.name, over);
                continue;
            }
            let pred = lookup(&registry.atoms, &a.name)
                .cloned()
                .ok_or_else(|| self.unbound(a.at, BindingKind::Atom, &a.name, registry))?;
            b = b.atom(&a.name, a.reference.as_deref(), &a.meaning, move |x: &X| {
                pred(x)
            });
        }
        // Every id the initial list and the edges name is a declared mode
        // (the reader checked), so each is mapped here once.
        let mut q_of: BTreeMap<&str, Q> = BTreeMap::new();
        for m in &self.modes {
            let q = mode(&m.id).ok_or_else(|| {
                self.error(
                    Some(m.at),
                    "mode",
                    format!("no mode of the automaton has the id `{}`", m.id),
                )
            })?;
            q_of.insert(&m.id, q);
            b = b.named(q, &m.id);
            let (Some(flow), Some(flow_at)) = (&m.flow, m.flow_at) else {
                b = b.terminal(q);
                continue;
            };
            let step = lookup(&registry.flows, flow)
                .cloned()
                .ok_or_else(|| self.unbound(flow_at, BindingKind::Flow, flow, registry))?;
            b = b.mode(q, move |x: &mut X| step(x)).stay(q, m.stay.clone());
            if let (Some(budget), Some(at)) = (&m.dwell_budget, m.dwell_at) {
                let field = format!("mode {}: dwell_budget", m.id);
                let n = parse_affine(budget, &constants)
                    .map_err(|e| self.expr_error(at, &field, e))?
                    .constant;
                if !(n >= 0.0 && n.fract() == 0.0 && n <= u64::MAX as f64) {
                    return Err(self.error(
                        Some(at),
                        &field,
                        format!("`{budget}` is {n}, not a count of steps"),
                    ));
                }
                b = b.dwell_budget(q, n as u64);
            }
        }
        for q in &self.initial {
            b = b.initial(q_of[q.as_str()]);
        }
        let mut resets: BTreeMap<&str, Reset<X>> = BTreeMap::new();
        for r in &self.resets {
            let map = lookup(&registry.resets, &r.name)
                .cloned()
                .ok_or_else(|| self.unbound(r.at, BindingKind::Reset, &r.name, registry))?;
            resets.insert(&r.name, Reset::new(&r.name, move |x: &mut X| map(x)));
        }
        for e in &self.edges {
            let label = e.label();
            let reset = e
                .reset
                .as_ref()
                .map_or_else(Reset::identity, |name| resets[name.as_str()].clone());
            b = b.edge(
                Edge::new(&label, q_of[e.source.as_str()], q_of[e.target.as_str()])
                    .guard(self.guards()[&label].clone())
                    .reset(reset)
                    .priority(e.priority),
            );
            if let (Some(update), Some(at)) = (&e.update, e.update_at) {
                let field = format!("edge {label}: update");
                parse_assignments(update, &names)
                    .map_err(|err| self.expr_error(at, &field, err))?;
                b = b.update(&label, update);
            }
        }
        for v in &self.variants {
            let edges: Vec<&str> = v.edges.iter().map(String::as_str).collect();
            if let (Some(measure), Some(at)) = (&v.measure, v.measure_at) {
                let field = format!("variant {}: measure", v.name);
                parse_affine(measure, &names).map_err(|e| self.expr_error(at, &field, e))?;
                b = b.variant(
                    &v.name,
                    &edges,
                    Measure::expr(measure).step(v.step.unwrap_or(1.0)),
                );
                continue;
            }
            let f = lookup(&registry.measures, &v.name)
                .cloned()
                .ok_or_else(|| self.unbound(v.at, BindingKind::Measure, &v.name, registry))?;
            b = b.variant(&v.name, &edges, move |x: &X| f(x));
        }
        for c in &self.budgets {
            let size = *lookup(&registry.budgets, &c.name)
                .ok_or_else(|| self.unbound(c.at, BindingKind::Budget, &c.name, registry))?;
            let edges: Vec<&str> = c.edges.iter().map(String::as_str).collect();
            b = b.budget(&c.name, &edges, size);
        }
        self.check_bindings(registry)?;
        b.build()
            .map_err(|e| self.error(None, "automaton", e.to_string()))
    }

    /// The names the file binds to Rust, by kind.
    fn used(&self, kind: BindingKind) -> BTreeSet<&str> {
        match kind {
            BindingKind::Atom => self
                .atoms
                .iter()
                .filter(|a| a.over.is_none())
                .map(|a| a.name.as_str())
                .collect(),
            BindingKind::Flow => self
                .modes
                .iter()
                .filter_map(|m| m.flow.as_deref())
                .collect(),
            BindingKind::Reset => self.resets.iter().map(|r| r.name.as_str()).collect(),
            BindingKind::Variable => self.variables.iter().map(|v| v.name.as_str()).collect(),
            BindingKind::Measure => self
                .variants
                .iter()
                .filter(|v| v.measure.is_none())
                .map(|v| v.name.as_str())
                .collect(),
            BindingKind::Budget => self.budgets.iter().map(|c| c.name.as_str()).collect(),
        }
    }

    /// No name bound twice, and no binding the file does not use.
    fn check_bindings<X>(&self, registry: &Registry<X>) -> Result<(), ModelFileError> {
        for kind in BindingKind::ALL {
            let used = self.used(kind);
            let mut seen = BTreeSet::new();
            for name in registry.names(kind) {
                if !seen.insert(name) {
                    return Err(self.error(
                        None,
                        "bindings",
                        format!("{kind} `{name}` is bound twice"),
                    ));
                }
                if !used.contains(name) {
                    return Err(self.error(
                        None,
                        "bindings",
                        format!("the registry binds {kind} `{name}`, which the file never uses"),
                    ));
                }
            }
        }
        let mut seen = BTreeSet::new();
        for (name, _) in &registry.constants {
            if !seen.insert(name.as_str()) {
                return Err(self.error(
                    None,
                    "bindings",
                    format!("constant `{name}` is bound twice"),
                ));
            }
        }
        Ok(())
    }

    fn error(&self, at: Option<At>, field: &str, message: String) -> ModelFileError {
        ModelFileError {
            file: self.file.clone(),
            at,
            field: field.to_string(),
            message,
        }
    }

    fn unbound<X>(
        &self,
        at: At,
        kind: BindingKind,
        name: &str,
        registry: &Registry<X>,
    ) -> ModelFileError {
        let bound: Vec<&str> = registry.names(kind).collect();
        let known = if bound.is_empty() {
            format!("it binds no {kind}")
        } else {
            format!("it binds {}", bound.join(", "))
        };
        self.error(
            Some(at),
            &kind.to_string(),
            format!("{kind} `{name}` has no rust binding in the registry ({known})"),
        )
    }

    /// An error of the expression `text` that starts at `at`, placed at its
    /// column (the expression is on one line of the file).
    fn expr_error(&self, at: At, field: &str, e: ExprError) -> ModelFileError {
        self.error(
            Some((at.0, at.1 + e.column.saturating_sub(1))),
            field,
            e.message,
        )
    }
}
