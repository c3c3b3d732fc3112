//! The trusted kernel of the verifier: the questions it asks, in exact
//! rational arithmetic, and the certificates that answer them.
//!
//! A [`Question`] is a conjunction of linear rows `Σ cᵢ·xᵢ (≤ | < | =) r`
//! over named reals, some of them declared integers. The verifier answers
//! it "a point exists" only with a `Certificate::Point` and "no point
//! exists" only with a `Certificate::Farkas`; both are checked here, with
//! no floating-point number on the path.

use num_rational::BigRational;
use serde::{Deserialize, Serialize};

/// An exact rational number.
pub type Rational = BigRational;

/// How a row compares its left-hand side with its right-hand side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rel {
    /// `≤`
    Le,
    /// `<`
    Lt,
    /// `=`
    Eq,
}

/// One linear row `Σ coeffs · x (rel) rhs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// `(variable index, coefficient)`, each index at most once.
    pub coeffs: Vec<(usize, Rational)>,
    /// The comparison.
    pub rel: Rel,
    /// Right-hand side.
    pub rhs: Rational,
}

/// A conjunction of rows over named reals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Question {
    /// The reals' names, in index order.
    pub vars: Vec<String>,
    /// Which reals are declared integers (same length as `vars`).
    pub integer: Vec<bool>,
    /// The rows, all of which must hold.
    pub rows: Vec<Row>,
}
