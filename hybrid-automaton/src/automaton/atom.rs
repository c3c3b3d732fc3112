//! Atoms: the named conditions guards are made of (`FAR`, `GROUND` for
//! `x <= 0`, `d_obs <= 0.5`, …).
//!
//! An atom is either an opaque predicate on the state `X`, which only a
//! concrete search can reason about, or a linear constraint `a·x (op) b` on a
//! state that exposes a vector of reals ([`RealVector`]), which the verifier
//! decides exactly by linear programming.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Index of an atom in its automaton, in declaration order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct AtomId(pub(crate) u32);

impl AtomId {
    /// Position of the atom in declaration order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for AtomId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a{}", self.0)
    }
}

/// Comparison of a linear atom `a·x (op) b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cmp {
    /// `a·x <= b`.
    Le,
    /// `a·x < b`.
    Lt,
    /// `a·x >= b`.
    Ge,
    /// `a·x > b`.
    Gt,
    /// `a·x == b`, within [`EQ_TOLERANCE`].
    Eq,
}

impl fmt::Display for Cmp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Cmp::Le => "<=",
            Cmp::Lt => "<",
            Cmp::Ge => ">=",
            Cmp::Gt => ">",
            Cmp::Eq => "==",
        })
    }
}

/// Relative tolerance of [`Cmp::Eq`]: `a·x == b` holds when
/// `|a·x - b| <= δ(b)`, `δ(b) = EQ_TOLERANCE · (1 + |b|)` (the executor's
/// landing margin for located events). This is the meaning of `==`
/// everywhere: the executor and the monitor evaluate it in doubles
/// ([`eq_margin`]), the verifier reads it exactly ([`eq_margin_exact`]).
/// Exact floating-point equality would almost never hold on a computed
/// state.
pub const EQ_TOLERANCE: f64 = 1e-9;

/// `δ(b) = EQ_TOLERANCE · (1 + |b|)` in doubles: the band of `a·x == b`
/// as the executor and the monitor evaluate it.
pub fn eq_margin(b: f64) -> f64 {
    EQ_TOLERANCE * (1.0 + b.abs())
}

/// `δ(b)` exactly, for the exact right-hand side `b`: the decimal
/// [`EQ_TOLERANCE`] as the rational it writes (`1e-9` is `1/10^9`, not the
/// double nearest it) times `1 + |b|`. Every exact reader of `==` (the
/// verifier's questions, its witness checks, the SMT-LIB files) takes the
/// band from here.
pub fn eq_margin_exact(b: &crate::certificate::Rational) -> crate::certificate::Rational {
    use num_traits::{One, Signed};
    static TOLERANCE: std::sync::OnceLock<crate::certificate::Rational> =
        std::sync::OnceLock::new();
    let t = TOLERANCE.get_or_init(|| {
        // The shortest decimal that reads back as the constant.
        crate::certificate::parse_rational(&format!("{EQ_TOLERANCE:e}"))
            .expect("EQ_TOLERANCE prints as a decimal")
    });
    t * (crate::certificate::Rational::one() + b.abs())
}

/// A state that exposes a vector of reals: needed for linear atoms and ODE
/// flows only.
pub trait RealVector {
    /// The reals, always of the same length for one automaton.
    fn reals(&self) -> Vec<f64>;
    /// Overwrites the reals (the rest of the state is left alone).
    fn set_reals(&mut self, v: &[f64]);
    /// Writes the reals into `out` (cleared first). The default calls
    /// [`reals`](RealVector::reals); override it to avoid allocating on every
    /// guard evaluation.
    fn reals_into(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.reals());
    }
    /// The names of the reals when the type fixes them, in order (default:
    /// none, so the names come from [`Builder::variables`](super::Builder::variables)
    /// or default to `x0 … x{n-1}`). A type that gives names also fixes the
    /// number of reals, which the builder then checks every linear atom
    /// against.
    fn variable_names() -> Option<Vec<String>>
    where
        Self: Sized,
    {
        None
    }
}

impl RealVector for Vec<f64> {
    fn reals(&self) -> Vec<f64> {
        self.clone()
    }
    fn set_reals(&mut self, v: &[f64]) {
        self.clear();
        self.extend_from_slice(v);
    }
    fn reals_into(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(self);
    }
}

impl<const N: usize> RealVector for [f64; N] {
    fn reals(&self) -> Vec<f64> {
        self.to_vec()
    }
    /// `x0 … x{N-1}`: the array fixes the number of reals.
    fn variable_names() -> Option<Vec<String>> {
        Some(default_names(N))
    }
    fn set_reals(&mut self, v: &[f64]) {
        for (x, y) in self.iter_mut().zip(v) {
            *x = *y;
        }
    }
    fn reals_into(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(self);
    }
}

/// The constraint `a·x (op) b` of a linear atom.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearConstraint {
    /// Coefficients, one per real of the state.
    pub a: Vec<f64>,
    /// The comparison.
    pub cmp: Cmp,
    /// Right-hand side.
    pub b: f64,
}

impl LinearConstraint {
    /// `a·x`, over the common length of `a` and `x`.
    pub fn lhs(&self, x: &[f64]) -> f64 {
        self.a.iter().zip(x).map(|(a, x)| a * x).sum()
    }

    /// Whether `x` satisfies the constraint (`x` must have `a.len()` reals;
    /// a point of another length satisfies nothing).
    pub fn holds(&self, x: &[f64]) -> bool {
        if x.len() != self.a.len() {
            return false;
        }
        let l = self.lhs(x);
        match self.cmp {
            Cmp::Le => l <= self.b,
            Cmp::Lt => l < self.b,
            Cmp::Ge => l >= self.b,
            Cmp::Gt => l > self.b,
            Cmp::Eq => (l - self.b).abs() <= eq_margin(self.b),
        }
    }

    /// The coefficients and right-hand side as exact rationals, each read
    /// as the decimal the model wrote
    /// ([`rational_of_decimal`](crate::certificate::rational_of_decimal):
    /// the shortest decimal that rounds to the double); `None` when one is
    /// not finite.
    pub fn exact(
        &self,
    ) -> Option<(
        Vec<crate::certificate::Rational>,
        crate::certificate::Rational,
    )> {
        let a = self
            .a
            .iter()
            .map(|&v| crate::certificate::rational_of_decimal(v))
            .collect::<Option<Vec<_>>>()?;
        Some((a, crate::certificate::rational_of_decimal(self.b)?))
    }

    /// Whether `x`, each double read as the exact rational it is, satisfies
    /// the constraint as the verifier reads it: the constants as the
    /// decimals the model wrote ([`LinearConstraint::exact`]) and `==` as
    /// the band `|a·x - b| <= δ(b)` exactly ([`eq_margin_exact`]). `None`
    /// when a number is not finite or `x` has another length.
    ///
    /// [`LinearConstraint::holds`] reads the same constraint in doubles;
    /// the two can differ by a rounding (`0.1 x + 0.2 y >= 0.3` near the
    /// face).
    ///
    /// # Examples
    ///
    /// ```
    /// use hybrid_automaton::automaton::{Cmp, LinearConstraint};
    /// let c = LinearConstraint { a: vec![3.0], cmp: Cmp::Ge, b: 1.0 };
    /// // 3 · fl(1/3) rounds to 1 in doubles, but fl(1/3) < 1/3.
    /// assert!(c.holds(&[1.0 / 3.0]));
    /// assert_eq!(c.holds_exactly(&[1.0 / 3.0]), Some(false));
    /// ```
    pub fn holds_exactly(&self, x: &[f64]) -> Option<bool> {
        if x.len() != self.a.len() {
            return None;
        }
        let (a, b) = self.exact()?;
        let x = x
            .iter()
            .map(|&v| crate::certificate::rational_of_f64(v))
            .collect::<Option<Vec<_>>>()?;
        Some(compare_exactly(&a, self.cmp, &b, &x))
    }
}

/// `a·x (cmp) b` at the rational point `x`, exactly, with `==` the band
/// `|a·x - b| <= δ(b)`: the one reading of a linear literal shared by the
/// executor's landing, [`LinearConstraint::holds_exactly`] and the
/// verifier's witness checks.
pub(crate) fn compare_exactly(
    a: &[crate::certificate::Rational],
    cmp: Cmp,
    b: &crate::certificate::Rational,
    x: &[crate::certificate::Rational],
) -> bool {
    if x.len() != a.len() {
        return false;
    }
    let order =
        |r: &crate::certificate::Rational| crate::certificate::compare_dot(a.iter().zip(x), r);
    match cmp {
        Cmp::Le => order(b).is_le(),
        Cmp::Lt => order(b).is_lt(),
        Cmp::Ge => order(b).is_ge(),
        Cmp::Gt => order(b).is_gt(),
        Cmp::Eq => {
            let d = eq_margin_exact(b);
            order(&(b + &d)).is_le() && order(&(b - &d)).is_ge()
        }
    }
}

/// The names `x0 … x{n-1}` used when a model does not name its reals.
pub(crate) fn default_names(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("x{i}")).collect()
}

impl LinearConstraint {
    /// The constraint printed with the given variable names (`x + 2 t <= 4`);
    /// a coefficient past the end of `names` prints as `x{i}`.
    pub fn named<'a>(&'a self, names: &'a [String]) -> impl fmt::Display + 'a {
        Named { c: self, names }
    }
}

struct Named<'a> {
    c: &'a LinearConstraint,
    names: &'a [String],
}

impl fmt::Display for Named<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_terms(f, &self.c.a, self.names)?;
        // `+ 0.0` prints -0 as 0.
        write!(f, " {} {}", self.c.cmp, self.c.b + 0.0)
    }
}

/// Writes `a·x` as `x - 2.5 y` (zero coefficients left out, `0` when all are).
pub(crate) fn write_terms(f: &mut fmt::Formatter<'_>, a: &[f64], names: &[String]) -> fmt::Result {
    let mut first = true;
    for (i, &a) in a.iter().enumerate() {
        if a == 0.0 {
            continue;
        }
        let mag = a.abs();
        let sign = if a < 0.0 { "-" } else { "+" };
        if first {
            if a < 0.0 {
                f.write_str("-")?;
            }
        } else {
            write!(f, " {sign} ")?;
        }
        if mag != 1.0 {
            write!(f, "{mag} ")?;
        }
        match names.get(i) {
            Some(n) => f.write_str(n)?,
            None => write!(f, "x{i}")?,
        }
        first = false;
    }
    if first {
        f.write_str("0")?;
    }
    Ok(())
}

impl fmt::Display for LinearConstraint {
    /// Prints with the default names `x0 … x{n-1}`; see [`LinearConstraint::named`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_terms(f, &self.a, &[])?;
        write!(f, " {} {}", self.cmp, self.b + 0.0)
    }
}

/// What an atom means.
#[derive(Debug, Clone, PartialEq)]
pub enum AtomKind<'a> {
    /// An opaque predicate on the state.
    Opaque,
    /// A linear constraint on the state's reals.
    Linear(&'a LinearConstraint),
}

/// A read-only view of one atom of an automaton.
#[derive(Debug, Clone, PartialEq)]
pub struct AtomView<'a> {
    /// Its index.
    pub id: AtomId,
    /// Its name, as used in guards.
    pub name: &'a str,
    /// Where it comes from, if given: a paper's equation (`"eq. 6"`), a
    /// section, a requirement.
    pub reference: Option<&'a str>,
    /// A sentence saying what it means (for linear atoms, the constraint).
    pub meaning: &'a str,
    /// Its semantics.
    pub kind: AtomKind<'a>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_constraint_semantics() {
        let c = |cmp| LinearConstraint {
            a: vec![1.0, -2.0],
            cmp,
            b: 1.0,
        };
        let x = [3.0, 1.0]; // a·x = 1
        assert!(c(Cmp::Le).holds(&x));
        assert!(!c(Cmp::Lt).holds(&x));
        assert!(c(Cmp::Ge).holds(&x));
        assert!(!c(Cmp::Gt).holds(&x));
        assert!(c(Cmp::Eq).holds(&x));
        assert!(c(Cmp::Eq).holds(&[3.0 + 1e-12, 1.0]));
        assert!(!c(Cmp::Eq).holds(&[3.1, 1.0]));
        assert!(!c(Cmp::Le).holds(&[3.0]), "wrong length satisfies nothing");
    }

    #[test]
    fn the_exact_band_is_the_decimal_tolerance() {
        use crate::certificate::{Rational, parse_rational};
        let r = |s: &str| parse_rational(s).unwrap();
        // 1e-9 exactly (the double 1e-9 is not 1/10^9).
        assert_eq!(
            eq_margin_exact(&Rational::from_integer(0.into())),
            r("1/1000000000")
        );
        assert_ne!(
            eq_margin_exact(&Rational::from_integer(0.into())),
            crate::certificate::rational_of_f64(EQ_TOLERANCE).unwrap()
        );
        assert_eq!(eq_margin_exact(&r("-3")), r("4/1000000000"));
        assert_eq!(eq_margin_exact(&r("1/2")), r("3/2000000000"));
        assert_eq!(eq_margin(-3.0), 4e-9);
    }

    #[test]
    fn linear_constraint_prints_readably() {
        let c = LinearConstraint {
            a: vec![1.0, 0.0, -2.5],
            cmp: Cmp::Lt,
            b: 4.0,
        };
        assert_eq!(c.to_string(), "x0 - 2.5 x2 < 4");
        let c = LinearConstraint {
            a: vec![-1.0],
            cmp: Cmp::Ge,
            b: 0.0,
        };
        assert_eq!(c.to_string(), "-x0 >= 0");
    }
}
