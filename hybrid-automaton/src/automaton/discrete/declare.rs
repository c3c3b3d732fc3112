//! Resolving the discrete declarations the builder collected: variables,
//! atoms over them, updates, dwell bounds and affine flows.

use super::super::affine::{ExprError, Name, parse_affine, parse_assignments, parse_constraint};
use super::super::error::BuildError;
use super::super::guard::is_identifier;
use super::super::model::Mode;
use super::super::records::{AtomRec, AtomSem};
use super::{
    Discrete, DiscreteDecl, Dwell, Measure, MeasureKind, ReadFn, Value, VarKind, VarRec,
    VariantMeasure,
};
use petgraph::graph::NodeIndex;
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

fn declaration(place: impl Into<String>, message: impl Into<String>) -> BuildError {
    BuildError::Declaration {
        place: place.into(),
        message: message.into(),
    }
}

fn expr_error(place: &str, text: &str, e: ExprError) -> BuildError {
    declaration(place, format!("`{text}`: {e}"))
}

impl<Q: Mode, X: 'static> DiscreteDecl<Q, X> {
    /// Resolves every declaration: variables, then atoms over them (whose
    /// placeholder semantics in `atoms` are replaced), updates per edge,
    /// dwell bounds and affine flows per mode.
    pub(crate) fn resolve(
        self,
        atoms: &mut [AtomRec<X>],
        labels: &HashMap<String, u32>,
        edges: usize,
        node_of: &BTreeMap<Q, NodeIndex>,
        terminal: &dyn Fn(NodeIndex) -> bool,
        name: &dyn Fn(Q) -> String,
    ) -> Result<Discrete<X>, BuildError> {
        let mut d = Discrete {
            vars: Vec::new(),
            names: Vec::new(),
            atoms: BTreeMap::new(),
            updates: vec![Vec::new(); edges],
            dwell: vec![Dwell::Undeclared; node_of.len()],
            flows: vec![None; node_of.len()],
            constants: Vec::new(),
        };
        for (name, v) in self.constants {
            if !is_identifier(&name) {
                return Err(declaration(
                    format!("constant `{name}`"),
                    "not an identifier",
                ));
            }
            if d.constants.iter().any(|c| c.0 == name) {
                return Err(BuildError::DuplicateName {
                    kind: "constant",
                    name,
                });
            }
            if !v.is_finite() {
                return Err(declaration(format!("constant `{name}`"), "not finite"));
            }
            d.constants.push((name, v));
        }
        for (var, _) in &self.vars {
            if !is_identifier(&var.name) {
                return Err(declaration(
                    format!("variable `{}`", var.name),
                    "not an identifier",
                ));
            }
            if d.names.contains(&var.name) || d.constants.iter().any(|c| c.0 == var.name) {
                return Err(BuildError::DuplicateName {
                    kind: "variable",
                    name: var.name.clone(),
                });
            }
            d.names.push(var.name.clone());
        }
        for (var, read) in self.vars {
            let place = format!("variable `{}`", var.name);
            let value = |v: &Value, what: &str| -> Result<f64, BuildError> {
                let x = match v {
                    Value::Number(x) => *x,
                    Value::Expr(t) => {
                        let resolve = |n: &str| {
                            d.constants
                                .iter()
                                .find(|c| c.0 == n)
                                .map(|c| Name::Const(c.1))
                        };
                        let a = parse_affine(t, &resolve)
                            .map_err(|e| expr_error(&format!("{place}, {what}"), t, e))?;
                        a.constant
                    }
                };
                if x.is_nan() {
                    return Err(declaration(&place, format!("{what} is NaN")));
                }
                if var.kind == VarKind::Int && x.is_finite() && x.fract() != 0.0 {
                    return Err(declaration(&place, format!("{what} {x} is not an integer")));
                }
                Ok(x)
            };
            let lo = value(&var.lo, "lower bound")?;
            let hi = value(&var.hi, "upper bound")?;
            if lo > hi {
                return Err(declaration(
                    &place,
                    format!("bounds [{lo}, {hi}] are empty"),
                ));
            }
            let init = match &var.initial {
                None => [lo, hi],
                Some((a, b)) => [value(a, "initial value")?, value(b, "initial value")?],
            };
            if init[0] > init[1] || init[0] < lo || init[1] > hi {
                return Err(declaration(
                    &place,
                    format!(
                        "initial range [{}, {}] is not inside the bounds [{lo}, {hi}]",
                        init[0], init[1]
                    ),
                ));
            }
            d.vars.push(VarRec {
                name: var.name,
                kind: var.kind,
                lo,
                hi,
                init,
                meaning: var.meaning,
                read,
            });
        }
        for (atom, text) in self.var_atoms {
            let place = format!("atom `{}`", atoms[atom].name);
            let c =
                parse_constraint(&text, &d.resolver()).map_err(|e| expr_error(&place, &text, e))?;
            let reads: Vec<(ReadFn<X>, f64)> = c
                .expr
                .terms
                .iter()
                .map(|&(i, k)| (d.vars[i].read.clone(), k))
                .collect();
            let (k0, cmp) = (c.expr.constant, c.cmp);
            // A linear atom stays linear: its variables are reals of the
            // state too, and the guard checks' LP reads it.
            if !matches!(atoms[atom].sem, AtomSem::Linear(_)) {
                atoms[atom].sem = AtomSem::Opaque(Arc::new(move |x: &X| {
                    let l = k0 + reads.iter().map(|(r, k)| k * r(x)).sum::<f64>();
                    super::super::affine::cmp_zero(l, cmp, k0)
                }));
            }
            if atoms[atom].meaning.is_empty() {
                atoms[atom].meaning = c.text.clone();
            }
            d.atoms.insert(atom as u32, c);
        }
        for (label, text) in self.updates {
            let place = format!("update of edge `{label}`");
            let e = *labels.get(&label).ok_or_else(|| BuildError::UnknownEdge {
                label: label.clone(),
                place: "an update".to_string(),
            })?;
            if !d.updates[e as usize].is_empty() {
                return Err(declaration(&place, "declared twice"));
            }
            let a = parse_assignments(&text, &d.resolver())
                .map_err(|err| expr_error(&place, &text, err))?;
            d.updates[e as usize] = a;
        }
        for (q, dwell) in self.dwell {
            let place = format!("dwell bound of mode `{}`", name(q));
            let n = *node_of.get(&q).ok_or_else(|| BuildError::UnknownMode {
                mode: name(q),
                place: "in a dwell bound".to_string(),
            })?;
            if terminal(n) {
                return Err(declaration(&place, "a terminal mode does not flow"));
            }
            if d.dwell[n.index()] != Dwell::Undeclared {
                return Err(declaration(&place, "declared twice"));
            }
            if let Dwell::Measure { c, rate } = &dwell
                && !(rate.is_finite() && *rate > 0.0 && c.iter().all(|v| v.is_finite()))
            {
                return Err(declaration(
                    &place,
                    "the rate must be finite and positive, the coefficients finite",
                ));
            }
            d.dwell[n.index()] = dwell;
        }
        for (q, flow) in self.flows {
            let n = node_of[&q];
            if let Some(p) = flow.problem() {
                return Err(declaration(format!("affine flow of mode `{}`", name(q)), p));
            }
            d.flows[n.index()] = Some(flow);
        }
        for (n, dwell) in d.dwell.iter().enumerate() {
            if let (Dwell::Measure { c, .. }, Some(f)) = (dwell, &d.flows[n])
                && c.len() != f.b.len()
            {
                return Err(declaration(
                    "a dwell measure",
                    format!("{} coefficients for a flow on {} reals", c.len(), f.b.len()),
                ));
            }
        }
        Ok(d)
    }

    /// Resolves a variant's measure.
    pub(crate) fn measure(
        d: &Discrete<X>,
        m: Measure<X>,
        place: &str,
    ) -> Result<VariantMeasure<X>, BuildError> {
        match m.kind {
            MeasureKind::Opaque(f) => Ok(VariantMeasure::Opaque(f)),
            MeasureKind::Expr { text, step } => {
                if !(step.is_finite() && step > 0.0) {
                    return Err(declaration(place, format!("step {step} is not positive")));
                }
                let expr =
                    parse_affine(&text, &d.resolver()).map_err(|e| expr_error(place, &text, e))?;
                Ok(VariantMeasure::Affine { expr, text, step })
            }
        }
    }
}
