//! [`Registry`]: the Rust functions a bound model file names, by name.

use crate::automaton::Step;
use std::fmt;
use std::sync::Arc;

pub(crate) type AtomFn<X> = Arc<dyn Fn(&X) -> bool + Send + Sync>;
pub(crate) type FlowFn<X> = Arc<dyn Fn(&mut X) -> Step + Send + Sync>;
pub(crate) type ResetFn<X> = Arc<dyn Fn(&mut X) + Send + Sync>;
pub(crate) type ReadFn<X> = Arc<dyn Fn(&X) -> f64 + Send + Sync>;

/// What a name of a bound model file can be bound to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum BindingKind {
    /// An opaque atom `fn(&X) -> bool` (an `[[atom]]` without `over`).
    Atom,
    /// A mode's flow `fn(&mut X) -> Step`, one step of the mode.
    Flow,
    /// A reset `fn(&mut X)` (a `[[reset]]`).
    Reset,
    /// The reader `fn(&X) -> f64` of a declared `[[variable]]`.
    Variable,
    /// A variant's measure `fn(&X) -> f64` (a `[[variant]]` without
    /// `measure`).
    Measure,
    /// The size of a `[[budget]]`, in traversals.
    Budget,
}

impl BindingKind {
    /// Every kind, in the order errors list them.
    pub const ALL: [BindingKind; 6] = [
        BindingKind::Atom,
        BindingKind::Flow,
        BindingKind::Reset,
        BindingKind::Variable,
        BindingKind::Measure,
        BindingKind::Budget,
    ];
}

impl fmt::Display for BindingKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            BindingKind::Atom => "atom",
            BindingKind::Flow => "flow",
            BindingKind::Reset => "reset",
            BindingKind::Variable => "variable",
            BindingKind::Measure => "measure",
            BindingKind::Budget => "budget",
        })
    }
}

/// The Rust side of a bound model file over states `X`: atoms, flows,
/// resets, variable readers, measures and budgets by name, and the named
/// constants its numbers may use.
///
/// [`BoundModel::build`](super::BoundModel::build) binds every name the
/// file uses to the entry of that name and kind here. A name the file uses
/// that is not here is an error at its place in the file, and so is a
/// function here that the file never uses (a binding nobody reads is a
/// behaviour nobody checked). Constants may go unused: they are values,
/// and one registry serves files that need some of them.
///
/// ```
/// use hybrid_automaton::{Registry, Step};
/// let r: Registry<u32> = Registry::new()
///     .atom("DONE", |x: &u32| *x == 0)
///     .flow("count_down", |_: &mut u32| Step::Advanced { dt: 1.0 })
///     .constant("start", 3.0);
/// assert_eq!(r.names(hybrid_automaton::BindingKind::Atom).collect::<Vec<_>>(), ["DONE"]);
/// ```
pub struct Registry<X> {
    pub(crate) atoms: Vec<(String, AtomFn<X>)>,
    pub(crate) flows: Vec<(String, FlowFn<X>)>,
    pub(crate) resets: Vec<(String, ResetFn<X>)>,
    pub(crate) variables: Vec<(String, ReadFn<X>)>,
    pub(crate) measures: Vec<(String, ReadFn<X>)>,
    pub(crate) budgets: Vec<(String, u64)>,
    pub(crate) constants: Vec<(String, f64)>,
}

impl<X> Default for Registry<X> {
    fn default() -> Self {
        Registry {
            atoms: Vec::new(),
            flows: Vec::new(),
            resets: Vec::new(),
            variables: Vec::new(),
            measures: Vec::new(),
            budgets: Vec::new(),
            constants: Vec::new(),
        }
    }
}

impl<X> Clone for Registry<X> {
    fn clone(&self) -> Self {
        Registry {
            atoms: self.atoms.clone(),
            flows: self.flows.clone(),
            resets: self.resets.clone(),
            variables: self.variables.clone(),
            measures: self.measures.clone(),
            budgets: self.budgets.clone(),
            constants: self.constants.clone(),
        }
    }
}

impl<X> fmt::Debug for Registry<X> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut d = f.debug_struct("Registry");
        for kind in BindingKind::ALL {
            d.field(&kind.to_string(), &self.names(kind).collect::<Vec<_>>());
        }
        d.field("constants", &self.constants).finish()
    }
}

impl<X> Registry<X> {
    /// An empty registry.
    pub fn new() -> Self {
        Registry::default()
    }

    /// Binds the atom `name` to `pred`.
    #[must_use]
    pub fn atom(mut self, name: &str, pred: impl Fn(&X) -> bool + Send + Sync + 'static) -> Self {
        self.atoms.push((name.to_string(), Arc::new(pred)));
        self
    }

    /// Binds the flow `name` to `step`, one step of the mode.
    #[must_use]
    pub fn flow(
        mut self,
        name: &str,
        step: impl Fn(&mut X) -> Step + Send + Sync + 'static,
    ) -> Self {
        self.flows.push((name.to_string(), Arc::new(step)));
        self
    }

    /// Binds the reset `name` to `map`.
    #[must_use]
    pub fn reset(mut self, name: &str, map: impl Fn(&mut X) + Send + Sync + 'static) -> Self {
        self.resets.push((name.to_string(), Arc::new(map)));
        self
    }

    /// Binds the declared variable `name` to the function that reads it
    /// from the state.
    #[must_use]
    pub fn variable(
        mut self,
        name: &str,
        read: impl Fn(&X) -> f64 + Send + Sync + 'static,
    ) -> Self {
        self.variables.push((name.to_string(), Arc::new(read)));
        self
    }

    /// Binds the measure of the variant `name`.
    #[must_use]
    pub fn measure(
        mut self,
        name: &str,
        measure: impl Fn(&X) -> f64 + Send + Sync + 'static,
    ) -> Self {
        self.measures.push((name.to_string(), Arc::new(measure)));
        self
    }

    /// Binds the budget `name` to its size, in traversals of its edges.
    #[must_use]
    pub fn budget(mut self, name: &str, max_traversals: u64) -> Self {
        self.budgets.push((name.to_string(), max_traversals));
        self
    }

    /// A named constant that the file's bounds, initial values, updates,
    /// measures and dwell budgets may use.
    #[must_use]
    pub fn constant(mut self, name: &str, value: f64) -> Self {
        self.constants.push((name.to_string(), value));
        self
    }

    /// The registry without the binding of `kind` called `name`: for a
    /// model that no longer uses it, such as the one
    /// [`BoundModel::as_printed`](super::BoundModel::as_printed) returns.
    #[must_use]
    pub fn without(mut self, kind: BindingKind, name: &str) -> Self {
        match kind {
            BindingKind::Atom => self.atoms.retain(|e| e.0 != name),
            BindingKind::Flow => self.flows.retain(|e| e.0 != name),
            BindingKind::Reset => self.resets.retain(|e| e.0 != name),
            BindingKind::Variable => self.variables.retain(|e| e.0 != name),
            BindingKind::Measure => self.measures.retain(|e| e.0 != name),
            BindingKind::Budget => self.budgets.retain(|e| e.0 != name),
        }
        self
    }

    /// The names bound as `kind`, in the order they were bound.
    pub fn names(&self, kind: BindingKind) -> impl Iterator<Item = &str> + '_ {
        let names: Vec<&str> = match kind {
            BindingKind::Atom => self.atoms.iter().map(|e| e.0.as_str()).collect(),
            BindingKind::Flow => self.flows.iter().map(|e| e.0.as_str()).collect(),
            BindingKind::Reset => self.resets.iter().map(|e| e.0.as_str()).collect(),
            BindingKind::Variable => self.variables.iter().map(|e| e.0.as_str()).collect(),
            BindingKind::Measure => self.measures.iter().map(|e| e.0.as_str()).collect(),
            BindingKind::Budget => self.budgets.iter().map(|e| e.0.as_str()).collect(),
        };
        names.into_iter()
    }

    /// The value of the constant `name`.
    pub fn constant_value(&self, name: &str) -> Option<f64> {
        self.constants.iter().find(|c| c.0 == name).map(|c| c.1)
    }
}

/// The entry called `name` of a table.
pub(crate) fn lookup<'a, T>(table: &'a [(String, T)], name: &str) -> Option<&'a T> {
    table.iter().find(|e| e.0 == name).map(|e| &e.1)
}
