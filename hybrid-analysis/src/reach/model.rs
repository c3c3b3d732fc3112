//! The affine hybrid model that the reachability analysis reads:
//!
//! ```text
//! mode q:   x' = A_q x + b_q + w,   w ∈ [w_lo, w_hi]   (a bounded input, optional)
//!           x ∈ I_q = { x : H_q x <= k_q }             (invariant)
//! edge e:   q -> q'  when  x ∈ G_e = { x : H_e x <= k_e }   (guard)
//!           x := R_e x + c_e + β,  β ∈ [β_lo, β_hi]  (affine reset, optionally set-valued)
//! initial:  mode q_0, x ∈ [lo, hi] ∩ { x : H_0 x <= k_0 }
//! forbidden: a union of polytopes, each in every mode or in one
//! ```
//!
//! Semantics (SpaceEx's): time may pass in a mode while the state stays in
//! its invariant; an edge may be taken whenever its guard holds and the
//! reset state lies in the target's invariant. Matrices are row-major
//! `Vec<Vec<f64>>`, so that no linear-algebra type appears in the API.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Index of a mode in an [`AffineModel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ModeId(pub usize);

/// Index of an edge in an [`AffineModel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct EdgeId(pub usize);

impl fmt::Display for ModeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "mode #{}", self.0)
    }
}

impl fmt::Display for EdgeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "edge #{}", self.0)
    }
}

/// The half-space `normal · x <= offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Halfspace {
    /// Coefficients, one per variable.
    pub normal: Vec<f64>,
    /// Right-hand side.
    pub offset: f64,
}

impl Halfspace {
    /// `normal · x <= offset`.
    pub fn new(normal: Vec<f64>, offset: f64) -> Halfspace {
        Halfspace { normal, offset }
    }

    /// `normal · x` at `x`.
    pub fn value(&self, x: &[f64]) -> f64 {
        self.normal.iter().zip(x).map(|(a, b)| a * b).sum()
    }
}

/// A convex polyhedron `{ x : h_i · x <= k_i for all i }`; no constraint
/// means the whole space.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Polytope {
    /// The half-spaces.
    pub constraints: Vec<Halfspace>,
}

impl Polytope {
    /// The whole space.
    pub fn everything() -> Polytope {
        Polytope::default()
    }

    /// Adds `normal · x <= offset`.
    #[must_use]
    pub fn le(mut self, normal: Vec<f64>, offset: f64) -> Polytope {
        self.constraints.push(Halfspace::new(normal, offset));
        self
    }

    /// Adds `normal · x >= offset`.
    #[must_use]
    pub fn ge(self, normal: Vec<f64>, offset: f64) -> Polytope {
        let neg = normal.iter().map(|v| -v).collect();
        self.le(neg, -offset)
    }

    /// Adds `x_i <= v` in an `n`-variable space.
    #[must_use]
    pub fn var_le(self, n: usize, i: usize, v: f64) -> Polytope {
        self.le(unit(n, i, 1.0), v)
    }

    /// Adds `x_i >= v` in an `n`-variable space.
    #[must_use]
    pub fn var_ge(self, n: usize, i: usize, v: f64) -> Polytope {
        self.le(unit(n, i, -1.0), -v)
    }

    /// The intersection of two polytopes.
    #[must_use]
    pub fn and(mut self, other: &Polytope) -> Polytope {
        self.constraints.extend(other.constraints.iter().cloned());
        self
    }

    /// Whether `x` satisfies every constraint up to `tol` (absolute, scaled
    /// by `1 + |offset|`).
    pub fn contains(&self, x: &[f64], tol: f64) -> bool {
        self.constraints
            .iter()
            .all(|h| h.value(x) <= h.offset + tol * (1.0 + h.offset.abs()))
    }

    /// The largest violation `max_i (h_i · x - k_i)` (`-∞` with no
    /// constraint).
    pub fn violation(&self, x: &[f64]) -> f64 {
        self.constraints
            .iter()
            .map(|h| h.value(x) - h.offset)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

fn unit(n: usize, i: usize, v: f64) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[i] = v;
    e
}

/// The flow `x' = A x + b + w` of a mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AffineFlow {
    /// `A`, row-major `n × n`.
    pub a: Vec<Vec<f64>>,
    /// `b`.
    pub b: Vec<f64>,
    /// The input box `[lo, hi]` of `w` (per variable), if there is one.
    pub input: Option<(Vec<f64>, Vec<f64>)>,
}

impl AffineFlow {
    /// `x' = A x + b`.
    pub fn new(a: Vec<Vec<f64>>, b: Vec<f64>) -> AffineFlow {
        AffineFlow { a, b, input: None }
    }

    /// With a bounded input `w ∈ [lo, hi]` added to the derivative.
    #[must_use]
    pub fn with_input(mut self, lo: Vec<f64>, hi: Vec<f64>) -> AffineFlow {
        self.input = Some((lo, hi));
        self
    }

    /// `A x + b + w` at `x` for the input value `w`.
    pub fn derivative(&self, x: &[f64], w: Option<&[f64]>, out: &mut [f64]) {
        for (i, row) in self.a.iter().enumerate() {
            let mut s = self.b[i];
            for (a, v) in row.iter().zip(x) {
                s += a * v;
            }
            if let Some(w) = w {
                s += w[i];
            }
            out[i] = s;
        }
    }
}

/// The reset `x := R x + c` of an edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AffineReset {
    /// `x := x`.
    Identity,
    /// `x := R x + c`.
    Map {
        /// `R`, row-major `n × n`.
        matrix: Vec<Vec<f64>>,
        /// `c`.
        offset: Vec<f64>,
    },
}

impl AffineReset {
    /// The reset that keeps every variable but assigns `x_i := value` for
    /// each listed `(i, value)` (`n` variables).
    pub fn assign(n: usize, values: &[(usize, f64)]) -> AffineReset {
        let mut matrix: Vec<Vec<f64>> = (0..n).map(|i| unit(n, i, 1.0)).collect();
        let mut offset = vec![0.0; n];
        for &(i, v) in values {
            matrix[i] = vec![0.0; n];
            offset[i] = v;
        }
        AffineReset::Map { matrix, offset }
    }

    /// The image of `x`.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        match self {
            AffineReset::Identity => x.to_vec(),
            AffineReset::Map { matrix, offset } => matrix
                .iter()
                .zip(offset)
                .map(|(row, c)| row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>() + c)
                .collect(),
        }
    }
}

/// A mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AffineMode {
    /// Name (unique in the model).
    pub name: String,
    /// The flow.
    pub flow: AffineFlow,
    /// The invariant.
    pub invariant: Polytope,
    /// No time may pass in the mode (SpaceEx's `<flow>false</flow>`): a run
    /// must leave it by an edge at once.
    #[serde(default)]
    pub urgent: bool,
}

/// An edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AffineEdge {
    /// Label (for reports; need not be unique).
    pub label: String,
    /// Source mode.
    pub source: ModeId,
    /// Target mode.
    pub target: ModeId,
    /// The guard.
    pub guard: Polytope,
    /// The reset.
    pub reset: AffineReset,
    /// A set-valued reset: the state after the jump is the reset's image
    /// plus any `β ∈ [lo, hi]` (per variable; SpaceEx's `0 <= x' <= 0.1`).
    /// `None`: the reset alone. [`AffineReset::apply`] gives the choice
    /// `β = 0`, which importers keep inside the box.
    #[serde(default)]
    pub choice: Option<(Vec<f64>, Vec<f64>)>,
}

/// An initial set: a box intersected with a polytope, in one mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InitialSet {
    /// The mode.
    pub mode: ModeId,
    /// Lower corner of the box.
    pub lo: Vec<f64>,
    /// Upper corner of the box.
    pub hi: Vec<f64>,
    /// Further constraints (none: the box itself).
    pub constraints: Polytope,
}

/// One polytope of the forbidden set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForbiddenSet {
    /// The mode it applies to (`None`: every mode).
    pub mode: Option<ModeId>,
    /// The polytope (its closure, when some constraints are strict).
    pub set: Polytope,
    /// Indices into `set.constraints` of the strict ones (`h·x < k`): the
    /// forbidden set is then `set` without those boundaries.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub strict: Vec<usize>,
}

impl ForbiddenSet {
    /// Whether constraint `i` of `set` is strict.
    pub fn is_strict(&self, i: usize) -> bool {
        self.strict.contains(&i)
    }

    /// Whether `x` satisfies every constraint as written (floating point,
    /// no tolerance; strict ones strictly).
    pub fn contains(&self, x: &[f64]) -> bool {
        self.set.constraints.iter().enumerate().all(|(i, h)| {
            let v = h.value(x);
            if self.is_strict(i) {
                v < h.offset
            } else {
                v <= h.offset
            }
        })
    }
}

/// Why a model was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A vector or matrix has the wrong length.
    #[error("{place}: {what} has {got} entries, the model has {want} variables")]
    Dimension {
        /// Where (mode, edge, initial set ...).
        place: String,
        /// Which part.
        what: String,
        /// Entries found.
        got: usize,
        /// Entries expected.
        want: usize,
    },
    /// A coefficient is NaN or infinite.
    #[error("{place}: {what} is not finite")]
    NonFinite {
        /// Where.
        place: String,
        /// Which part.
        what: String,
    },
    /// A mode index is out of range.
    #[error("{place}: mode #{index} does not exist (the model has {modes} modes)")]
    UnknownMode {
        /// Where.
        place: String,
        /// The index.
        index: usize,
        /// Number of modes.
        modes: usize,
    },
    /// An initial box is empty or a bound is missing.
    #[error(
        "initial set #{index}: variable {variable} has lower bound {lo} above upper bound {hi}"
    )]
    EmptyInitialBox {
        /// Which initial set.
        index: usize,
        /// The variable.
        variable: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// Two modes or two variables share a name, or a name is empty.
    #[error("{what} name {name:?} is {problem}")]
    BadName {
        /// `mode` or `variable`.
        what: &'static str,
        /// The name.
        name: String,
        /// `empty` or `used twice`.
        problem: &'static str,
    },
    /// A forbidden set marks as strict a constraint it does not have.
    #[error("{place}: strict constraint #{index} does not exist (the polytope has {len})")]
    StrictIndex {
        /// Which forbidden set.
        place: String,
        /// The index.
        index: usize,
        /// Number of constraints.
        len: usize,
    },
    /// The model has no variable, no mode or no initial set.
    #[error("the model has no {0}")]
    Missing(&'static str),
}

/// An affine hybrid automaton with its initial and forbidden sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AffineModel {
    name: String,
    variables: Vec<String>,
    modes: Vec<AffineMode>,
    edges: Vec<AffineEdge>,
    initial: Vec<InitialSet>,
    forbidden: Vec<ForbiddenSet>,
}

/// Builds an [`AffineModel`]; [`AffineModelBuilder::build`] checks it.
#[derive(Debug, Clone)]
pub struct AffineModelBuilder {
    model: AffineModel,
}

impl AffineModel {
    /// A builder for a model over the named variables.
    pub fn builder(name: &str, variables: &[&str]) -> AffineModelBuilder {
        AffineModelBuilder {
            model: AffineModel {
                name: name.to_string(),
                variables: variables.iter().map(|v| v.to_string()).collect(),
                modes: Vec::new(),
                edges: Vec::new(),
                initial: Vec::new(),
                forbidden: Vec::new(),
            },
        }
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Variable names, in state order.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }
    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.variables.len()
    }
    /// The modes (indexed by [`ModeId`]).
    pub fn modes(&self) -> &[AffineMode] {
        &self.modes
    }
    /// A mode.
    pub fn mode(&self, id: ModeId) -> &AffineMode {
        &self.modes[id.0]
    }
    /// The edges (indexed by [`EdgeId`]).
    pub fn edges(&self) -> &[AffineEdge] {
        &self.edges
    }
    /// An edge.
    pub fn edge(&self, id: EdgeId) -> &AffineEdge {
        &self.edges[id.0]
    }
    /// The initial sets.
    pub fn initial(&self) -> &[InitialSet] {
        &self.initial
    }
    /// The forbidden set (a union).
    pub fn forbidden(&self) -> &[ForbiddenSet] {
        &self.forbidden
    }
    /// The mode called `name`.
    pub fn mode_id(&self, name: &str) -> Option<ModeId> {
        self.modes.iter().position(|m| m.name == name).map(ModeId)
    }
    /// The variable called `name`.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v == name)
    }

    /// The same model with another forbidden set.
    #[must_use]
    pub fn with_forbidden(mut self, forbidden: Vec<ForbiddenSet>) -> AffineModel {
        self.forbidden = forbidden;
        self
    }

    /// The same model with other initial sets (checked like the builder's).
    pub fn with_initial(mut self, initial: Vec<InitialSet>) -> Result<AffineModel, ModelError> {
        self.initial = initial;
        self.check()?;
        Ok(self)
    }

    /// Whether the state `x` lies in forbidden polytope `index` when in
    /// `mode` (floating-point evaluation, no tolerance).
    /// Strict constraints are evaluated strictly.
    pub fn is_forbidden(&self, index: usize, mode: ModeId, x: &[f64]) -> bool {
        let f = &self.forbidden[index];
        f.mode.is_none_or(|m| m == mode) && f.contains(x)
    }

    fn check(&self) -> Result<(), ModelError> {
        let n = self.variables.len();
        if n == 0 {
            return Err(ModelError::Missing("variable"));
        }
        if self.modes.is_empty() {
            return Err(ModelError::Missing("mode"));
        }
        if self.initial.is_empty() {
            return Err(ModelError::Missing("initial set"));
        }
        names_ok("variable", &self.variables)?;
        let mode_names: Vec<String> = self.modes.iter().map(|m| m.name.clone()).collect();
        names_ok("mode", &mode_names)?;
        let modes = self.modes.len();
        let mode_ok = |place: &str, id: ModeId| {
            if id.0 < modes {
                Ok(())
            } else {
                Err(ModelError::UnknownMode {
                    place: place.to_string(),
                    index: id.0,
                    modes,
                })
            }
        };
        for m in &self.modes {
            let place = format!("mode {:?}", m.name);
            matrix_ok(&place, "A", &m.flow.a, n)?;
            vector_ok(&place, "b", &m.flow.b, n)?;
            if let Some((lo, hi)) = &m.flow.input {
                vector_ok(&place, "input lower bound", lo, n)?;
                vector_ok(&place, "input upper bound", hi, n)?;
                if let Some(i) = (0..n).find(|&i| lo[i] > hi[i]) {
                    return Err(ModelError::NonFinite {
                        place,
                        what: format!("input box of {} (lower above upper)", self.variables[i]),
                    });
                }
            }
            polytope_ok(&place, "invariant", &m.invariant, n)?;
        }
        for (i, e) in self.edges.iter().enumerate() {
            let place = format!("edge #{i} {:?}", e.label);
            mode_ok(&place, e.source)?;
            mode_ok(&place, e.target)?;
            polytope_ok(&place, "guard", &e.guard, n)?;
            if let AffineReset::Map { matrix, offset } = &e.reset {
                matrix_ok(&place, "reset matrix", matrix, n)?;
                vector_ok(&place, "reset offset", offset, n)?;
            }
            if let Some((lo, hi)) = &e.choice {
                vector_ok(&place, "reset choice lower bound", lo, n)?;
                vector_ok(&place, "reset choice upper bound", hi, n)?;
                if let Some(i) = (0..n).find(|&i| lo[i] > hi[i]) {
                    return Err(ModelError::NonFinite {
                        place,
                        what: format!("reset choice of {} (lower above upper)", self.variables[i]),
                    });
                }
            }
        }
        for (i, s) in self.initial.iter().enumerate() {
            let place = format!("initial set #{i}");
            mode_ok(&place, s.mode)?;
            vector_ok(&place, "lower corner", &s.lo, n)?;
            vector_ok(&place, "upper corner", &s.hi, n)?;
            polytope_ok(&place, "constraints", &s.constraints, n)?;
            if let Some(v) = (0..n).find(|&v| s.lo[v] > s.hi[v]) {
                return Err(ModelError::EmptyInitialBox {
                    index: i,
                    variable: self.variables[v].clone(),
                    lo: s.lo[v],
                    hi: s.hi[v],
                });
            }
        }
        for (i, f) in self.forbidden.iter().enumerate() {
            let place = format!("forbidden set #{i}");
            if let Some(m) = f.mode {
                mode_ok(&place, m)?;
            }
            polytope_ok(&place, "polytope", &f.set, n)?;
            if let Some(&i) = f.strict.iter().find(|&&i| i >= f.set.constraints.len()) {
                return Err(ModelError::StrictIndex {
                    place,
                    index: i,
                    len: f.set.constraints.len(),
                });
            }
        }
        Ok(())
    }
}

fn names_ok(what: &'static str, names: &[String]) -> Result<(), ModelError> {
    for (i, name) in names.iter().enumerate() {
        if name.trim().is_empty() {
            return Err(ModelError::BadName {
                what,
                name: name.clone(),
                problem: "empty",
            });
        }
        if names[..i].contains(name) {
            return Err(ModelError::BadName {
                what,
                name: name.clone(),
                problem: "used twice",
            });
        }
    }
    Ok(())
}

fn vector_ok(place: &str, what: &str, v: &[f64], n: usize) -> Result<(), ModelError> {
    if v.len() != n {
        return Err(ModelError::Dimension {
            place: place.to_string(),
            what: what.to_string(),
            got: v.len(),
            want: n,
        });
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NonFinite {
            place: place.to_string(),
            what: what.to_string(),
        });
    }
    Ok(())
}

fn matrix_ok(place: &str, what: &str, m: &[Vec<f64>], n: usize) -> Result<(), ModelError> {
    if m.len() != n {
        return Err(ModelError::Dimension {
            place: place.to_string(),
            what: format!("{what} (rows)"),
            got: m.len(),
            want: n,
        });
    }
    for (i, row) in m.iter().enumerate() {
        vector_ok(place, &format!("{what} row {i}"), row, n)?;
    }
    Ok(())
}

fn polytope_ok(place: &str, what: &str, p: &Polytope, n: usize) -> Result<(), ModelError> {
    for (i, h) in p.constraints.iter().enumerate() {
        vector_ok(place, &format!("{what} constraint {i}"), &h.normal, n)?;
        if !h.offset.is_finite() {
            return Err(ModelError::NonFinite {
                place: place.to_string(),
                what: format!("{what} constraint {i} right-hand side"),
            });
        }
    }
    Ok(())
}

impl AffineModelBuilder {
    /// Adds a mode and returns its id.
    pub fn mode(&mut self, name: &str, flow: AffineFlow, invariant: Polytope) -> ModeId {
        self.model.modes.push(AffineMode {
            name: name.to_string(),
            flow,
            invariant,
            urgent: false,
        });
        ModeId(self.model.modes.len() - 1)
    }

    /// Adds a mode in which no time may pass and returns its id.
    pub fn urgent_mode(&mut self, name: &str, invariant: Polytope) -> ModeId {
        let n = self.model.variables.len();
        self.model.modes.push(AffineMode {
            name: name.to_string(),
            flow: AffineFlow::new(vec![vec![0.0; n]; n], vec![0.0; n]),
            invariant,
            urgent: true,
        });
        ModeId(self.model.modes.len() - 1)
    }

    /// Adds an edge and returns its id.
    pub fn edge(
        &mut self,
        label: &str,
        source: ModeId,
        target: ModeId,
        guard: Polytope,
        reset: AffineReset,
    ) -> EdgeId {
        self.model.edges.push(AffineEdge {
            label: label.to_string(),
            source,
            target,
            guard,
            reset,
            choice: None,
        });
        EdgeId(self.model.edges.len() - 1)
    }

    /// Makes edge `e`'s reset set-valued: any `β ∈ [lo, hi]` is added to
    /// its image ([`AffineEdge::choice`]).
    pub fn reset_choice(&mut self, e: EdgeId, lo: Vec<f64>, hi: Vec<f64>) -> &mut Self {
        self.model.edges[e.0].choice = Some((lo, hi));
        self
    }

    /// Adds the initial set `[lo, hi]` in `mode`.
    pub fn initial_box(&mut self, mode: ModeId, lo: Vec<f64>, hi: Vec<f64>) -> &mut Self {
        self.initial_set(InitialSet {
            mode,
            lo,
            hi,
            constraints: Polytope::everything(),
        })
    }

    /// Adds an initial set.
    pub fn initial_set(&mut self, set: InitialSet) -> &mut Self {
        self.model.initial.push(set);
        self
    }

    /// Adds a forbidden polytope (in `mode`, or in every mode).
    pub fn forbidden(&mut self, mode: Option<ModeId>, set: Polytope) -> &mut Self {
        self.forbidden_set(ForbiddenSet {
            mode,
            set,
            strict: Vec::new(),
        })
    }

    /// Adds a forbidden polytope whose constraints may be strict.
    pub fn forbidden_set(&mut self, set: ForbiddenSet) -> &mut Self {
        self.model.forbidden.push(set);
        self
    }

    /// Checks dimensions, finiteness, names and indices.
    pub fn build(self) -> Result<AffineModel, ModelError> {
        self.model.check()?;
        Ok(self.model)
    }
}
