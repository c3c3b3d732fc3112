//! Exact recognition of affine expressions `c·x + k` and of comparisons
//! between them, which become linear constraints `a·x (cmp) b` that the
//! verifier decides by linear programming.

use super::ast::{BinOp, Expr, ExprKind};
use super::compile::{CompileError, Scope, Slot, resolve};
use crate::automaton::LinearConstraint;
use crate::certificate::{Rational, f64_of_rational, rational_of_decimal};
use num_traits::{One, Zero};

/// An affine form `coeffs · x + constant` over the reals of the state.
///
/// The form is folded in exact rationals, each number read as the decimal
/// written ([`rational_of_decimal`]), and rounded to the nearest doubles
/// once at the end: `0.1 * x + 0.2 * x` has the coefficient of `0.3`, not
/// `0.30000000000000004`. Reason: the verifier reads a constraint's doubles
/// back as their shortest decimals, which gives the exact value of the
/// written expression whenever that value is a decimal of at most 15
/// significant digits.
#[derive(Debug, Clone, PartialEq)]
pub struct Affine {
    /// One coefficient per state slot.
    pub coeffs: Vec<f64>,
    /// The constant term.
    pub constant: f64,
}

/// [`Affine`] before rounding.
#[derive(Clone)]
struct Exact {
    coeffs: Vec<Rational>,
    constant: Rational,
}

impl Exact {
    fn constant(n: usize, k: Rational) -> Exact {
        Exact {
            coeffs: vec![Rational::zero(); n],
            constant: k,
        }
    }

    fn of_f64(n: usize, v: f64) -> Option<Exact> {
        Some(Exact::constant(n, rational_of_decimal(v)?))
    }

    fn constant_value(&self) -> Option<&Rational> {
        self.coeffs
            .iter()
            .all(Zero::is_zero)
            .then_some(&self.constant)
    }

    fn scaled(mut self, k: &Rational) -> Exact {
        for c in &mut self.coeffs {
            *c *= k;
        }
        self.constant *= k;
        self
    }

    fn plus(mut self, o: &Exact, negate: bool) -> Exact {
        for (c, d) in self.coeffs.iter_mut().zip(&o.coeffs) {
            if negate {
                *c -= d;
            } else {
                *c += d;
            }
        }
        if negate {
            self.constant -= &o.constant;
        } else {
            self.constant += &o.constant;
        }
        self
    }

    fn rounded(&self) -> Affine {
        Affine {
            coeffs: self.coeffs.iter().map(f64_of_rational).collect(),
            constant: f64_of_rational(&self.constant),
        }
    }

    /// `e` folded exactly; `None` when it is not affine (or a constant is
    /// not finite).
    fn of(e: &Expr, scope: &dyn Scope, n: usize) -> Result<Option<Exact>, CompileError> {
        let a = |x: &Expr| Exact::of(x, scope, n);
        Ok(match &e.kind {
            ExprKind::Num(v) => Exact::of_f64(n, *v),
            ExprKind::Name(name) => match resolve(scope, name, e.span)? {
                Slot::Const(v) => Exact::of_f64(n, v),
                Slot::Var(i) if i < n => {
                    let mut f = Exact::constant(n, Rational::zero());
                    f.coeffs[i] = Rational::one();
                    Some(f)
                }
                Slot::Var(_) => None,
            },
            ExprKind::Neg(x) => a(x)?.map(|f| f.scaled(&-Rational::one())),
            ExprKind::Binary(op, x, y) => {
                let (Some(fx), Some(fy)) = (a(x)?, a(y)?) else {
                    return Ok(None);
                };
                match op {
                    BinOp::Add => Some(fx.plus(&fy, false)),
                    BinOp::Sub => Some(fx.plus(&fy, true)),
                    BinOp::Mul => match (fx.constant_value(), fy.constant_value()) {
                        (Some(k), _) => {
                            let k = k.clone();
                            Some(fy.scaled(&k))
                        }
                        (_, Some(k)) => {
                            let k = k.clone();
                            Some(fx.scaled(&k))
                        }
                        _ => None,
                    },
                    BinOp::Div => match fy.constant_value() {
                        Some(k) if !k.is_zero() => {
                            let k = k.recip();
                            Some(fx.scaled(&k))
                        }
                        _ => None,
                    },
                    BinOp::Pow => match (fx.constant_value(), fy.constant_value()) {
                        (Some(b), Some(p)) => match small_integer(p) {
                            // An integer power of a rational is exact.
                            Some(p) if !(b.is_zero() && p < 0) => {
                                Some(Exact::constant(n, num_traits::pow::Pow::pow(b, p)))
                            }
                            _ => Exact::of_f64(n, f64_of_rational(b).powf(f64_of_rational(p))),
                        },
                        (None, Some(p)) if p.is_one() => Some(fx),
                        _ => None,
                    },
                }
            }
            ExprKind::Call(f, args) => {
                let mut ks = Vec::with_capacity(args.len());
                for x in args {
                    match a(x)?.as_ref().and_then(Exact::constant_value) {
                        Some(k) => ks.push(f64_of_rational(k)),
                        None => return Ok(None),
                    }
                }
                // Functions are evaluated on doubles; the result is read as
                // its shortest decimal.
                let v = if ks.len() == 1 {
                    f.apply1(ks[0])
                } else {
                    ks[1..].iter().fold(ks[0], |acc, &k| f.apply2(acc, k))
                };
                Exact::of_f64(n, v)
            }
            ExprKind::Bool(_)
            | ExprKind::Primed(_)
            | ExprKind::Compare(..)
            | ExprKind::Not(_)
            | ExprKind::And(..)
            | ExprKind::Or(..)
            | ExprKind::Diff(..)
            | ExprKind::Atom(_)
            | ExprKind::GuardRef { .. } => None,
        })
    }
}

/// `p` as an `i32` of magnitude at most 64, when it is one.
fn small_integer(p: &Rational) -> Option<i32> {
    use num_traits::ToPrimitive;
    if !p.is_integer() {
        return None;
    }
    p.to_integer().to_i32().filter(|p| p.abs() <= 64)
}

impl Affine {
    /// `true` when every coefficient is zero.
    pub fn is_constant(&self) -> bool {
        self.coeffs.iter().all(|&c| c == 0.0)
    }

    /// The affine form of the real expression `e` over `n` state slots, or
    /// `None` when `e` is not affine in the variables (a product of two
    /// variable terms, a variable inside a non-linear function, a slot
    /// `>= n`). Parameters and `pi` are constants; a sub-expression without
    /// variables is evaluated. `Err` for an unknown name.
    pub fn of(e: &Expr, scope: &dyn Scope, n: usize) -> Result<Option<Affine>, CompileError> {
        Ok(Exact::of(e, scope, n)?.map(|f| f.rounded()))
    }
}

/// An affine comparison `lhs cmp rhs`, read as `(lhs - rhs) cmp 0`.
#[derive(Debug, Clone, PartialEq)]
pub enum AffineComparison {
    /// It mentions a variable: the linear constraint `a·x cmp b` with
    /// `a` the coefficients of `lhs - rhs` and `b` minus its constant.
    Linear(LinearConstraint),
    /// It mentions no variable: its truth value.
    Constant(bool),
}

impl AffineComparison {
    /// The comparison node `e` (`a cmp b`) as a linear constraint over `n`
    /// slots, or `None` when `e` is not a comparison or a side is not affine.
    pub fn of(
        e: &Expr,
        scope: &dyn Scope,
        n: usize,
    ) -> Result<Option<AffineComparison>, CompileError> {
        let ExprKind::Compare(cmp, l, r) = &e.kind else {
            return Ok(None);
        };
        let (Some(fl), Some(fr)) = (Exact::of(l, scope, n)?, Exact::of(r, scope, n)?) else {
            return Ok(None);
        };
        let d = fl.plus(&fr, true).rounded();
        if !d.constant.is_finite() || d.coeffs.iter().any(|c| !c.is_finite()) {
            return Ok(None);
        }
        if d.is_constant() {
            return Ok(Some(AffineComparison::Constant(super::compile::compare(
                *cmp, d.constant, 0.0,
            ))));
        }
        Ok(Some(AffineComparison::Linear(LinearConstraint {
            a: d.coeffs,
            cmp: *cmp,
            b: -d.constant,
        })))
    }
}
