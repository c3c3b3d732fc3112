//! Polyhedra over the variables: a box and affine half-spaces, optimised in closed form or by LP.

use crate::automaton::{Affine, Cmp, DiscreteConstraint};
use crate::solver::{ConvexProblem, SolveStatus};

/// A polyhedron over the variables: a box and half-spaces `h(v) <= 0`
/// with more than one variable.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Poly {
    pub(crate) lo: Vec<f64>,
    pub(crate) hi: Vec<f64>,
    pub(crate) halves: Vec<Affine>,
    /// A constant half-space that fails: no point.
    pub(crate) void: bool,
}

/// The outcome of minimising an affine function on a polyhedron.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Opt {
    /// No point.
    Empty,
    /// Unbounded below.
    Unbounded,
    /// The minimum and a point attaining it.
    Min(f64, Vec<f64>),
    /// The solver did not decide.
    Unknown(String),
}

impl Poly {
    pub(crate) fn of_box(b: &[[f64; 2]]) -> Poly {
        Poly {
            lo: b.iter().map(|r| r[0]).collect(),
            hi: b.iter().map(|r| r[1]).collect(),
            halves: Vec::new(),
            void: false,
        }
    }

    pub(crate) fn is_empty_box(&self) -> bool {
        self.void || self.lo.iter().zip(&self.hi).any(|(l, h)| l > h)
    }

    /// Adds `h(v) <= 0`; `false` when the box is then empty.
    pub(crate) fn add(&mut self, h: &Affine, ints: &[bool]) -> bool {
        match h.terms.as_slice() {
            [] => self.void |= h.constant > 1e-12,
            &[(i, c)] => {
                let bound = -h.constant / c;
                if c > 0.0 {
                    let b = if ints[i] {
                        (bound + 1e-9).floor()
                    } else {
                        bound
                    };
                    self.hi[i] = self.hi[i].min(b);
                } else {
                    let b = if ints[i] {
                        (bound - 1e-9).ceil()
                    } else {
                        bound
                    };
                    self.lo[i] = self.lo[i].max(b);
                }
            }
            _ => self.halves.push(h.clone()),
        }
        !self.is_empty_box()
    }

    /// Whether `v` lies in it (to a small tolerance on the half-spaces).
    pub(crate) fn contains(&self, v: &[f64]) -> bool {
        v.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(x, (l, h))| x >= l && x <= h)
            && self
                .halves
                .iter()
                .all(|h| h.eval(v) <= 1e-9 * (1.0 + h.constant.abs()))
    }

    /// Minimises `f` on it: in closed form on a box, by LP otherwise.
    pub(crate) fn minimize(&self, f: &Affine, ints: &[bool]) -> Opt {
        if self.is_empty_box() {
            return Opt::Empty;
        }
        if self.halves.is_empty() {
            let mut at: Vec<f64> = self
                .lo
                .iter()
                .zip(&self.hi)
                .map(|(l, h)| {
                    if l.is_finite() {
                        *l
                    } else if h.is_finite() {
                        *h
                    } else {
                        0.0
                    }
                })
                .collect();
            for &(i, c) in &f.terms {
                let b = if c > 0.0 { self.lo[i] } else { self.hi[i] };
                if !b.is_finite() {
                    return Opt::Unbounded;
                }
                at[i] = b;
            }
            return Opt::Min(f.eval(&at), at);
        }
        self.lp(f, ints)
    }

    /// Maximises `f`: `(max, point)`, or `Opt` as for `minimize`.
    pub(crate) fn maximize(&self, f: &Affine, ints: &[bool]) -> Opt {
        match self.minimize(&f.scaled(-1.0), ints) {
            Opt::Min(v, at) => Opt::Min(-v, at),
            other => other,
        }
    }

    fn lp(&self, f: &Affine, ints: &[bool]) -> Opt {
        let n = self.lo.len();
        let mut p = ConvexProblem::new(n);
        let mut build = || -> Result<(), crate::solver::SolverError> {
            for i in 0..n {
                if self.hi[i].is_finite() {
                    p.less_equal(&[(i, 1.0)], self.hi[i])?;
                }
                if self.lo[i].is_finite() {
                    p.less_equal(&[(i, -1.0)], -self.lo[i])?;
                }
            }
            for h in &self.halves {
                p.less_equal(&h.terms, -h.constant)?;
            }
            for &(i, c) in &f.terms {
                p.add_linear(i, c)?;
            }
            Ok(())
        };
        if let Err(e) = build() {
            return Opt::Unknown(e.to_string());
        }
        match p.solve() {
            Err(e) => Opt::Unknown(e.to_string()),
            Ok(s) => match s.status {
                SolveStatus::Infeasible => Opt::Empty,
                SolveStatus::Unbounded => Opt::Unbounded,
                st if st.is_solved() => {
                    let mut at = s.x.clone();
                    // Integer variables: the nearest integer point, when it
                    // is still inside (the LP relaxation's point otherwise).
                    let rounded: Vec<f64> = at
                        .iter()
                        .zip(ints)
                        .map(|(x, &int)| if int { x.round() } else { *x })
                        .collect();
                    if self.contains(&rounded) {
                        at = rounded;
                    }
                    Opt::Min(f.eval(&at), at)
                }
                st => Opt::Unknown(format!("LP status {st:?}")),
            },
        }
    }
}

/// The half-spaces (`h <= 0`) of one literal, as a disjunction of
/// conjunctions (`!=` splits into `<` or `>`). A strict inequality over
/// integers with integer coefficients tightens by 1; otherwise it is
/// closed, which can only add points.
pub(super) fn literal_halves(
    c: &DiscreteConstraint,
    value: bool,
    ints: &[bool],
) -> Vec<Vec<Affine>> {
    let e = &c.expr;
    let integral =
        e.terms.iter().all(|&(i, k)| ints[i] && k.fract() == 0.0) && e.constant.fract() == 0.0;
    let strict = |f: Affine| {
        if integral {
            f.plus(1.0, &Affine::constant(1.0))
        } else {
            f
        }
    };
    let neg = e.scaled(-1.0);
    match (c.cmp, value) {
        (Cmp::Le, true) | (Cmp::Gt, false) => vec![vec![e.clone()]],
        (Cmp::Lt, true) | (Cmp::Ge, false) => vec![vec![strict(e.clone())]],
        (Cmp::Ge, true) | (Cmp::Lt, false) => vec![vec![neg]],
        (Cmp::Gt, true) | (Cmp::Le, false) => vec![vec![strict(neg)]],
        // The model's `==` is the band `|e| <= δ`; over the integers with
        // integral constants it holds at `e = 0` only. Elsewhere the band
        // is widened by its double rounding, which only adds points.
        (Cmp::Eq, true) if integral => vec![vec![e.clone(), neg]],
        (Cmp::Eq, true) => {
            let d = -2.0 * crate::automaton::eq_margin(e.constant);
            vec![vec![
                e.plus(1.0, &Affine::constant(d)),
                neg.plus(1.0, &Affine::constant(d)),
            ]]
        }
        (Cmp::Eq, false) => vec![vec![strict(e.clone())], vec![strict(neg)]],
    }
}
