//! Names of the state's reals.
//!
//! A model names its reals with [`Builder::variables`] (or its state type
//! names them through [`RealVector::variable_names`]); otherwise they are
//! `x0 … x{n-1}`. The names are used wherever the crate prints a linear
//! constraint, an affine reset or a point (`x = -100, t = 120`), and the
//! builder checks every linear atom and affine reset against their number.

use super::atom::RealVector;
use super::builder::Builder;
use super::error::BuildError;
use super::guard::is_identifier;
use super::model::{HybridAutomaton, Mode};
use super::records::RealAccess;

impl<Q: Mode, X: 'static> Builder<Q, X> {
    /// Names the state's reals, in the order of
    /// [`RealVector::reals`]: `.variables(&["x", "y", "t"])`. Every linear
    /// atom must then have one coefficient per variable, and every affine
    /// reset one row per variable (a build error otherwise). Names are
    /// identifiers (`[A-Za-z_][A-Za-z0-9_]*`), each declared once.
    pub fn variables(mut self, names: &[&str]) -> Self
    where
        X: RealVector,
    {
        self.reals = Some(RealAccess::of());
        self.variables = Some(names.iter().map(|s| s.to_string()).collect());
        self
    }
}

impl<Q: Mode, X: RealVector + 'static> Builder<Q, X> {
    /// A linear atom written over the declared variables
    /// ([`Builder::variables`] first): `d_obs <= 0.5`, `x + 2*y > 1`,
    /// `v == 0`. It is the atom [`Builder::linear_atom`] makes of the same
    /// coefficients; the constants are read as the decimals written.
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::automaton::{HybridAutomaton, Step};
    ///
    /// let h = HybridAutomaton::<&str, [f64; 2]>::builder("approach")
    ///     .variables(&["x", "d_obs"])
    ///     .linear("near", "d_obs <= 0.5")
    ///     .mode("go", |_: &mut [f64; 2]| Step::Advanced { dt: 0.1 })
    ///     .initial("go")
    ///     .build()
    ///     .unwrap();
    /// assert_eq!(h.atoms().next().unwrap().name, "near");
    /// ```
    ///
    /// # Errors
    ///
    /// [`Builder::build`] fails with [`BuildError::BadLinearAtom`] when
    /// the text does not parse, names a variable not declared, or is not
    /// one comparison affine in the variables (`x*x <= 1`, `1 <= 2`).
    pub fn linear(self, name: &str, text: &str) -> Self {
        use crate::expr::{AffineComparison, Expr, Names};
        let vars = self.variables.clone().unwrap_or_default();
        let reason = if vars.is_empty() {
            "no variables are declared (call `variables` first)".to_string()
        } else {
            match Expr::parse_condition(text) {
                Err(e) => e.to_string(),
                Ok(e) => match AffineComparison::of(&e, &Names::new(&vars), vars.len()) {
                    Ok(Some(AffineComparison::Linear(c))) => {
                        return self.linear_atom(name, None, c.a, c.cmp, c.b);
                    }
                    Ok(Some(AffineComparison::Constant(_))) => {
                        format!("it names no variable (variables: {})", vars.join(", "))
                    }
                    Ok(None) => "it is not one comparison affine in the variables".to_string(),
                    Err(e) => format!("{e} (variables: {})", vars.join(", ")),
                },
            }
        };
        let mut b = self;
        b.pending.push(BuildError::BadLinearAtom {
            atom: name.to_string(),
            text: text.to_string(),
            reason,
        });
        b
    }
}

/// The names of the reals known before the atoms are read: the declared
/// ones (checked, and checked against the type's), else the type's.
pub(crate) fn declared_names<X>(
    declared: Option<Vec<String>>,
    reals: Option<RealAccess<X>>,
) -> Result<Option<Vec<String>>, BuildError> {
    let typed = reals.and_then(|r| (r.names)());
    let Some(names) = declared else {
        return Ok(typed);
    };
    for (i, n) in names.iter().enumerate() {
        if !is_identifier(n) {
            return Err(BuildError::BadVariable {
                name: n.clone(),
                problem: "is not an identifier ([A-Za-z_][A-Za-z0-9_]*, not true/false)"
                    .to_string(),
            });
        }
        if names[..i].contains(n) {
            return Err(BuildError::BadVariable {
                name: n.clone(),
                problem: "is declared twice".to_string(),
            });
        }
    }
    if let Some(t) = typed
        && t.len() != names.len()
    {
        return Err(BuildError::VariableCount {
            declared: names.len(),
            expected: t.len(),
        });
    }
    Ok(Some(names))
}

impl<Q: Mode, X> HybridAutomaton<Q, X> {
    /// The names of the state's reals, in order: declared with
    /// [`Builder::variables`], given by the state type, or `x0 … x{n-1}`
    /// for the `n` reals the linear atoms use (empty when the model has no
    /// linear atom and names no variable).
    pub fn variables(&self) -> &[String] {
        &self.variables
    }

    /// The position of variable `name` among the reals.
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v == name)
    }
}
