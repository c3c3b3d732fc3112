//! Flattening: the system component's tree of binds, instantiated and
//! composed in parallel into one automaton, as SpaceEx defines it.
//!
//! - **Instances.** Every bind instantiates its component. A non-local
//!   param of the bound component is mapped by a `<map>` to a param of the
//!   network (a constant also to a number); a param without a map is mapped
//!   to the network's param of the same name, and is an error when there
//!   is none. A local param is fresh in every instance. The system
//!   component's own params are the system's variables, constants and
//!   labels.
//! - **Variables.** A variable mapped across components is one variable,
//!   shared. A constant mapped to a number is folded into the expressions
//!   that use it; a constant that no bind gives a value (one of the
//!   system's own, or a local one) stays a variable that never changes,
//!   whose value comes from the initial set.
//! - **Locations.** The product of the instances' locations (all of them:
//!   which are reachable depends on the initial set). A product location's
//!   invariant is the conjunction of its parts' invariants, its flow the
//!   conjunction of their flows (each variable's derivative given by one
//!   component); if one part's flow is `false`, no time may pass there.
//! - **Transitions.** A transition without a label, or whose label no other
//!   instance has in its alphabet (the labels it declares as params), is
//!   taken by its instance alone while the others stay (interleaving). A
//!   label that several instances declare synchronises them: a product
//!   transition with that label takes one transition with it in every one
//!   of those instances at once, and exists only where each of them has
//!   one from its current location. Guards conjoin, assignments combine; a
//!   variable no participant assigns keeps its value.

mod compose;

use super::component::{Body, Component, MapValue, ParamKind, SxDocument};
use super::error::{SxError, SxErrorKind};
use super::source::{Source, SxText};
use compose::compose;
use std::collections::{BTreeMap, BTreeSet};

/// At most this many base-component instances.
pub const MAX_INSTANCES: usize = 1_000;
/// At most this many product locations.
pub const MAX_LOCATIONS: usize = 10_000;
/// At most this many product transitions.
pub const MAX_TRANSITIONS: usize = 100_000;

/// What a param name stands for inside one instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Binding {
    /// Variable `i` of the flattened system.
    Variable(usize),
    /// A constant folded to this value.
    Constant(f64),
    /// Label `i` of the flattened system.
    Label(usize),
}

/// A variable of the flattened system.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatVariable {
    /// Its name: the system's param name, or for a local param its own
    /// name when no other variable has it, else `name_instance`.
    pub name: String,
    /// `true` for a constant without a value from a bind: its derivative
    /// is 0 and no transition changes it.
    pub constant: bool,
    /// The instance path that declared it (empty for the system's own).
    pub owner: String,
}

/// A base-component instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// Its path of bind names from the system, dot-separated (`osc.osci`);
    /// empty when the system is a base component.
    pub path: String,
    /// Index of its component in the document.
    pub component: usize,
    /// What each of the component's params stands for.
    pub scope: BTreeMap<String, Binding>,
    /// The labels it declares (its alphabet).
    pub alphabet: BTreeSet<usize>,
}

impl Instance {
    /// The last bind name of its path (what `loc(name)` names).
    pub fn name(&self) -> &str {
        self.path.rsplit('.').next().unwrap_or("")
    }
}

/// An expression of one instance: its text and the instance whose scope
/// resolves its names.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Index of the instance.
    pub instance: usize,
    /// The text.
    pub text: SxText,
    /// The element it comes from, for errors.
    pub element: String,
}

/// A product location.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatLocation {
    /// Its name: the parts' location names joined by `.`.
    pub name: String,
    /// For each instance, the index of its location.
    pub parts: Vec<usize>,
    /// The parts' invariants (conjoined).
    pub invariant: Vec<Piece>,
    /// The parts' flows (conjoined).
    pub flow: Vec<Piece>,
}

/// A product transition.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatTransition {
    /// Source product location.
    pub source: usize,
    /// Target product location.
    pub target: usize,
    /// Its label, if any.
    pub label: Option<usize>,
    /// The instances that take a transition, with its index in their
    /// component, in instance order.
    pub parts: Vec<(usize, usize)>,
    /// The parts' guards (conjoined).
    pub guard: Vec<Piece>,
    /// The parts' assignments (combined).
    pub assignment: Vec<Piece>,
    /// `true` when a part is `asap`/urgent.
    pub asap: bool,
    /// The largest priority among the parts, if any has one.
    pub priority: Option<i32>,
    /// File offset of the first part's `<transition>`, for errors.
    pub offset: usize,
}

/// The system component flattened into one automaton.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatSystem {
    /// The system component's id.
    pub system: String,
    /// Its variables.
    pub variables: Vec<FlatVariable>,
    /// Its labels.
    pub labels: Vec<String>,
    /// Its base-component instances, in bind order (depth first).
    pub instances: Vec<Instance>,
    /// Its product locations, the last instance's location varying fastest.
    pub locations: Vec<FlatLocation>,
    /// Its product transitions, by source location.
    pub transitions: Vec<FlatTransition>,
    /// Transition attributes read but not used, each once.
    pub ignored: BTreeSet<String>,
}

impl FlatSystem {
    /// Index of the variable called `name`.
    pub fn variable(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Index of the instance named `name` (a bind name, or a dotted path).
    pub fn instance(&self, name: &str) -> Option<usize> {
        self.instances
            .iter()
            .position(|i| i.path == name)
            .or_else(|| {
                let mut by_name = self
                    .instances
                    .iter()
                    .enumerate()
                    .filter(|(_, i)| i.name() == name);
                match (by_name.next(), by_name.next()) {
                    (Some((k, _)), None) => Some(k),
                    _ => None,
                }
            })
    }
}

/// Flattens component `system` of `doc` (read from `source`).
pub(crate) fn flatten(
    doc: &SxDocument,
    source: &Source,
    system: usize,
) -> Result<FlatSystem, SxError> {
    let mut f = Flattener {
        doc,
        source,
        variables: Vec::new(),
        labels: Vec::new(),
        instances: Vec::new(),
    };
    let root = &doc.components[system];
    let mut scope = BTreeMap::new();
    for p in &root.params {
        let b = match p.kind {
            ParamKind::Variable { .. } => f.variable(&p.name, false, ""),
            ParamKind::Constant => f.variable(&p.name, true, ""),
            ParamKind::Label => f.label(&p.name),
        };
        scope.insert(p.name.clone(), b);
    }
    let mut stack = vec![root.id.clone()];
    f.instantiate(system, String::new(), scope, &mut stack)?;
    let Flattener {
        variables,
        labels,
        instances,
        ..
    } = f;
    let variables = name_variables(variables);
    let mut ignored = BTreeSet::new();
    for i in &instances {
        if let Body::Base { transitions, .. } = &doc.components[i.component].body {
            for t in transitions {
                ignored.extend(t.ignored.iter().cloned());
            }
        }
    }
    let (locations, transitions) = compose(doc, source, &instances, root)?;
    Ok(FlatSystem {
        system: root.id.clone(),
        variables,
        labels: labels.into_iter().map(|(n, _)| n).collect(),
        instances,
        locations,
        transitions,
        ignored,
    })
}

struct Flattener<'d> {
    doc: &'d SxDocument,
    source: &'d Source,
    /// (param name, constant, owner path), named at the end.
    variables: Vec<(String, bool, String)>,
    /// (name, owner path).
    labels: Vec<(String, String)>,
    instances: Vec<Instance>,
}

impl Flattener<'_> {
    fn variable(&mut self, name: &str, constant: bool, owner: &str) -> Binding {
        self.variables
            .push((name.to_string(), constant, owner.to_string()));
        Binding::Variable(self.variables.len() - 1)
    }

    fn label(&mut self, name: &str) -> Binding {
        self.labels.push((name.to_string(), String::new()));
        Binding::Label(self.labels.len() - 1)
    }

    fn local_label(&mut self, name: &str, owner: &str) -> Binding {
        self.labels.push((
            format!("{name}_{}", owner.replace('.', "_")),
            owner.to_string(),
        ));
        Binding::Label(self.labels.len() - 1)
    }

    /// Instantiates component `c` at `path` with its params bound by
    /// `scope`.
    fn instantiate(
        &mut self,
        c: usize,
        path: String,
        scope: BTreeMap<String, Binding>,
        stack: &mut Vec<String>,
    ) -> Result<(), SxError> {
        let comp = &self.doc.components[c];
        match &comp.body {
            Body::Base { .. } => {
                if self.instances.len() >= MAX_INSTANCES {
                    return Err(SxErrorKind::TooLarge {
                        what: "the number of base-component instances".to_string(),
                        limit: MAX_INSTANCES,
                    }
                    .at(
                        self.source,
                        comp.offset,
                        format!("<component id={:?}>", comp.id),
                    ));
                }
                let alphabet = scope
                    .values()
                    .filter_map(|b| match b {
                        Binding::Label(l) => Some(*l),
                        _ => None,
                    })
                    .collect();
                self.instances.push(Instance {
                    path,
                    component: c,
                    scope,
                    alphabet,
                });
            }
            Body::Network { binds } => {
                for bind in binds {
                    let element = format!(
                        "<bind component={:?} as={:?}> in component {:?}",
                        bind.component, bind.name, comp.id
                    );
                    let at =
                        |kind: SxErrorKind, offset: usize| kind.at(self.source, offset, &element);
                    let Some(child) = self
                        .doc
                        .components
                        .iter()
                        .position(|d| d.id == bind.component)
                    else {
                        return Err(at(
                            SxErrorKind::UnknownComponent {
                                id: bind.component.clone(),
                                declared: self.doc.ids(),
                            },
                            bind.offset,
                        ));
                    };
                    if let Some(k) = stack.iter().position(|s| *s == bind.component) {
                        let mut cycle = stack[k..].to_vec();
                        cycle.push(bind.component.clone());
                        return Err(at(
                            SxErrorKind::BindCycle {
                                cycle: cycle.join(" -> "),
                            },
                            bind.offset,
                        ));
                    }
                    let child_comp: &Component = &self.doc.components[child];
                    let child_path = if path.is_empty() {
                        bind.name.clone()
                    } else {
                        format!("{path}.{}", bind.name)
                    };
                    for m in &bind.maps {
                        let element = format!("<map key={:?}> of {element}", m.key);
                        match child_comp.param(&m.key) {
                            None => {
                                return Err(SxErrorKind::UnknownKey {
                                    key: m.key.clone(),
                                    component: child_comp.id.clone(),
                                }
                                .at(self.source, m.offset, element));
                            }
                            Some(p) if p.local => {
                                return Err(SxErrorKind::KindMismatch {
                                    reason: format!(
                                        "`{}` is local to component `{}`, so no bind can map it",
                                        m.key, child_comp.id
                                    ),
                                }
                                .at(self.source, m.offset, element));
                            }
                            Some(_) => {}
                        }
                    }
                    let mut child_scope = BTreeMap::new();
                    for p in &child_comp.params {
                        let b = if p.local {
                            match p.kind {
                                ParamKind::Variable { .. } => {
                                    self.variable(&p.name, false, &child_path)
                                }
                                ParamKind::Constant => self.variable(&p.name, true, &child_path),
                                ParamKind::Label => self.local_label(&p.name, &child_path),
                            }
                        } else {
                            let map = bind.maps.iter().find(|m| m.key == p.name);
                            let (value, offset, what) = match map {
                                Some(m) => (m.value.clone(), m.offset, format!("key `{}`", p.name)),
                                None => (
                                    MapValue::Param(p.name.clone()),
                                    bind.offset,
                                    format!("unmapped param `{}`", p.name),
                                ),
                            };
                            let element = match map {
                                Some(m) => format!("<map key={:?}> of {element}", m.key),
                                None => element.clone(),
                            };
                            self.bound(p.kind, &p.name, &value, &scope, comp, &what)
                                .map_err(|k| k.at(self.source, offset, element))?
                        };
                        child_scope.insert(p.name.clone(), b);
                    }
                    stack.push(bind.component.clone());
                    self.instantiate(child, child_path, child_scope, stack)?;
                    stack.pop();
                }
            }
        }
        Ok(())
    }

    /// What param `name` of kind `kind` of a bound component stands for
    /// when mapped to `value` in network `net` whose params are bound by
    /// `scope`.
    fn bound(
        &self,
        kind: ParamKind,
        name: &str,
        value: &MapValue,
        scope: &BTreeMap<String, Binding>,
        net: &Component,
        what: &str,
    ) -> Result<Binding, SxErrorKind> {
        let mismatch = |reason: String| SxErrorKind::KindMismatch { reason };
        match value {
            // A variable mapped to a number is that constant in the
            // instance (SpaceEx accepts it: the param is fixed there).
            MapValue::Number(v) => match kind {
                ParamKind::Constant | ParamKind::Variable { .. } => Ok(Binding::Constant(*v)),
                _ => Err(mismatch(format!(
                    "{} `{name}` cannot be mapped to the number {v}",
                    kind.word()
                ))),
            },
            MapValue::Param(target) => {
                let Some(b) = scope.get(target) else {
                    return Err(SxErrorKind::MapToNothing {
                        what: what.to_string(),
                        reason: format!(
                            "component `{}` has no param `{target}` (its params: {})",
                            net.id,
                            names(net)
                        ),
                    });
                };
                let target_kind = net.param(target).map(|p| p.kind);
                match (kind, *b, target_kind) {
                    (ParamKind::Label, Binding::Label(_), _)
                    | (ParamKind::Constant, Binding::Constant(_), _)
                    | (ParamKind::Constant, Binding::Variable(_), Some(ParamKind::Constant))
                    | (
                        ParamKind::Variable { .. },
                        Binding::Variable(_),
                        Some(ParamKind::Variable { .. }),
                    ) => Ok(*b),
                    (_, _, t) => Err(mismatch(format!(
                        "{} `{name}` is mapped to `{target}`, a {} of component `{}`",
                        kind.word(),
                        t.map_or("param", ParamKind::word),
                        net.id
                    ))),
                }
            }
        }
    }
}

/// The param names of `c`, comma-separated.
fn names(c: &Component) -> String {
    if c.params.is_empty() {
        return "none".to_string();
    }
    c.params
        .iter()
        .map(|p| p.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Names the variables: the system's own keep their names; a local one
/// keeps its name when it is unique, else becomes `name_path` (dots of the
/// path as `_`), with a number appended while that is taken.
fn name_variables(vars: Vec<(String, bool, String)>) -> Vec<FlatVariable> {
    let mut count: BTreeMap<&str, usize> = BTreeMap::new();
    for (n, _, _) in &vars {
        *count.entry(n.as_str()).or_default() += 1;
    }
    let mut taken: BTreeSet<String> = vars
        .iter()
        .filter(|(n, _, owner)| owner.is_empty() || count[n.as_str()] == 1)
        .map(|(n, _, _)| n.clone())
        .collect();
    let mut out = Vec::with_capacity(vars.len());
    for (n, constant, owner) in &vars {
        let name = if owner.is_empty() || count[n.as_str()] == 1 {
            n.clone()
        } else {
            let base = format!("{n}_{}", owner.replace('.', "_"));
            let mut name = base.clone();
            let mut k = 2;
            while taken.contains(&name) {
                name = format!("{base}_{k}");
                k += 1;
            }
            taken.insert(name.clone());
            name
        };
        out.push(FlatVariable {
            name,
            constant: *constant,
            owner: owner.clone(),
        });
    }
    out
}
