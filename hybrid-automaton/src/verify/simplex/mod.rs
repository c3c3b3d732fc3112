//! An exact simplex for the small questions the checks ask, in integers.
//!
//! The guard, jump and termination checks ask thousands of questions of a
//! few reals and a dozen rows with small coefficients. For those, this
//! decides the question directly in exact arithmetic and returns the
//! certificate (a vertex or the multipliers of the last objective row),
//! without the float search and the reconstruction of its answer.
//!
//! The method is Chvátal's: every row `a·x (≤ | <) b` gets a slack
//! `w = b - a·x - σ s + x₀ ≥ 0` (`σ = 1` on strict rows, `s ∈ [0, 1]` their
//! margin, an equality is two rows), the artificial `x₀` enters at the most
//! violated row, phase 1 maximises `-x₀` and phase 2, when there are strict
//! rows, maximises `s`. The reals are free: a nonbasic one may enter in
//! either direction (its column is negated to enter downwards) and a basic
//! one never leaves. Pivots follow Bland's rule (smallest variable first).
//! The dictionary is kept fraction-free (Edmonds, Bareiss): every entry an
//! integer over one common denominator, each update an exact division.
//!
//! - Phase 1 ends below 0: the objective row's entries on the nonbasic
//!   slacks are Farkas multipliers (`yᵀA = 0`, `y ≥ 0`, `yᵀb < 0`).
//! - Phase 2 ends at `s = 0`: they are Motzkin multipliers (`yᵀb = 0` and
//!   `y` positive on some strict row).
//! - Otherwise the basic solution is the point.
//!
//! Anything past `i128` (an overflow, a coefficient too large to scale to
//! an integer), a division that is not exact, or more pivots than
//! [`pivot_limit`] gives `None`, and the caller falls back to the float
//! search. Whatever this returns is checked by [`certificate::check`]
//! before it is used, so a fault here can only cost time.
//!
//! Written here rather than taken from a crate: the Rust LP crates work in
//! doubles (`minilp`, `microlp`), bind external solvers (`good_lp`), or
//! are exact in big rationals and record every tableau for teaching
//! (`simplex-trace`), which is the cost this avoids.

#[cfg(test)]
mod tests;

use crate::certificate::{self, Answer, Certificate, Question, Rational, Rel};
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, ToPrimitive, Zero};

/// What a row of the dictionary came from.
#[derive(Debug, Clone, Copy)]
struct Origin {
    /// The question's row.
    row: usize,
    /// `+1`, or `-1` for the second half of an equality.
    sign: i8,
    /// The positive integer the row was multiplied by.
    scale: i128,
}

/// The objective rows: phase 1's `-x₀`, the strict rows' margin `s`, every
/// inequality's margin `t`.
const OBJECTIVES: usize = 3;
const Z_X0: usize = 0;
const Z_S: usize = 1;
const Z_T: usize = 2;

/// The dictionary: basic variable `i` is `β_i - Σ_j t[i][j] n_j`, every
/// entry over `den`; the objective rows `z = ζ - Σ_j o[j] n_j` in the same
/// form. Variables: `0..n` the reals, then `s`, `t`, `x₀`, then the slack
/// of each row.
struct Dictionary<T> {
    n: usize,
    cols: usize,
    /// Rows (the constraint rows, then the objectives), `cols + 1`
    /// entries each, the last one `β` (or `ζ`).
    t: Vec<T>,
    rows: usize,
    den: T,
    basic: Vec<usize>,
    nonbasic: Vec<usize>,
    /// Where a real's column was negated (it stands for `-x`).
    flipped: Vec<bool>,
    /// The pivot row's copy, kept between pivots.
    scratch: Vec<T>,
}

/// The integers a dictionary is kept in: `i64` first (its arithmetic is
/// native), `i128` where that overflows.
trait Int:
    num_traits::PrimInt + num_traits::Signed + num_traits::CheckedNeg + TryFrom<i128> + Into<i128>
{
}

impl Int for i64 {}
impl Int for i128 {}

impl<T: Int> Dictionary<T> {
    fn at(&self, i: usize, j: usize) -> T {
        self.t[i * (self.cols + 1) + j]
    }

    fn beta(&self, i: usize) -> T {
        self.at(i, self.cols)
    }

    /// The row of objective `k`.
    fn z(&self, k: usize) -> usize {
        self.rows + k
    }

    fn is_real(&self, var: usize) -> bool {
        var < self.n
    }

    /// The variable of row `i`'s slack.
    fn slack(&self, i: usize) -> usize {
        self.n + 3 + i
    }

    /// Exchanges basic `r` with nonbasic `c`; `None` on overflow or an
    /// inexact division.
    fn pivot(&mut self, r: usize, c: usize) -> Option<()> {
        let w = self.cols + 1;
        let p = self.at(r, c);
        if p.is_zero() {
            return None;
        }
        let d = self.den;
        let mut pivot_row = std::mem::take(&mut self.scratch);
        pivot_row.clear();
        pivot_row.extend_from_slice(&self.t[r * w..(r + 1) * w]);
        for i in 0..self.rows + OBJECTIVES {
            if i == r {
                continue;
            }
            let row = &mut self.t[i * w..(i + 1) * w];
            let tic = row[c];
            if tic.is_zero() && p == d {
                // (t·p - 0)/d = t: the row does not change.
                continue;
            }
            for j in 0..w {
                if j == c {
                    continue;
                }
                let mut num = row[j].checked_mul(&p)?;
                if !tic.is_zero() && !pivot_row[j].is_zero() {
                    num = num.checked_sub(&tic.checked_mul(&pivot_row[j])?)?;
                }
                if !d.is_one() {
                    if !(num % d).is_zero() {
                        return None;
                    }
                    num = num / d;
                }
                row[j] = num;
            }
            row[c] = tic.checked_neg()?;
        }
        self.scratch = pivot_row;
        self.t[r * w + c] = d;
        self.den = p;
        std::mem::swap(&mut self.basic[r], &mut self.nonbasic[c]);
        // Keep the denominator positive, so that a stored entry has the
        // sign of the value it stands for.
        if self.den.is_negative() {
            for v in &mut self.t {
                *v = v.checked_neg()?;
            }
            self.den = self.den.checked_neg()?;
        }
        Some(())
    }

    /// Negates the column of nonbasic real `c` (it then stands for the
    /// opposite of what it stood for).
    fn flip(&mut self, c: usize) {
        let w = self.cols + 1;
        for i in 0..self.rows + OBJECTIVES {
            self.t[i * w + c] = -self.t[i * w + c];
        }
        let var = self.nonbasic[c];
        self.flipped[var] = !self.flipped[var];
    }

    /// Runs the simplex on objective `k` (maximising), never letting a
    /// variable of `barred` enter. `Some(())` at an optimum, `None` when
    /// unbounded, past the pivot limit or on overflow.
    fn optimise(&mut self, k: usize, barred: &[usize], pivots: &mut usize) -> Option<()> {
        let z = self.z(k);
        loop {
            // Entering: the smallest variable whose increase (or, for a
            // real, whose change either way) raises `z`.
            let mut enter: Option<usize> = None;
            for c in 0..self.cols {
                let var = self.nonbasic[c];
                if barred.contains(&var) {
                    continue;
                }
                let o = self.at(z, c);
                let improves = if self.is_real(var) {
                    !o.is_zero()
                } else {
                    o.is_negative()
                };
                if improves && enter.is_none_or(|e| var < self.nonbasic[e]) {
                    enter = Some(c);
                }
            }
            let Some(c) = enter else {
                return Some(());
            };
            if self.at(z, c).is_positive() {
                self.flip(c);
            }
            // Leaving: the smallest ratio `β_i / t_ic` over rows with
            // `t_ic > 0` whose variable is bounded; ties to the smallest
            // variable.
            let mut leave: Option<usize> = None;
            for i in 0..self.rows {
                let tic = self.at(i, c);
                if !tic.is_positive() || self.is_real(self.basic[i]) {
                    continue;
                }
                leave = match leave {
                    None => Some(i),
                    Some(k) => {
                        let lhs = self.beta(i).checked_mul(&self.at(k, c))?;
                        let rhs = self.beta(k).checked_mul(&tic)?;
                        if lhs < rhs || (lhs == rhs && self.basic[i] < self.basic[k]) {
                            Some(i)
                        } else {
                            Some(k)
                        }
                    }
                };
            }
            let r = leave?;
            *pivots += 1;
            if *pivots > pivot_limit(self.rows, self.cols) {
                return None;
            }
            self.pivot(r, c)?;
        }
    }

    /// The multipliers of the first `body` rows (not the margins' caps)
    /// read off objective `k`, over the denominator.
    fn multipliers(&self, k: usize, body: usize) -> Vec<i128> {
        let z = self.z(k);
        let mut y = vec![0; body];
        for c in 0..self.cols {
            let var = self.nonbasic[c];
            if let Some(i) = var.checked_sub(self.slack(0)).filter(|&i| i < body) {
                y[i] = self.at(z, c).into();
            }
        }
        y
    }

    /// The basic solution's reals.
    fn point(&self) -> Vec<Rational> {
        let mut x = vec![Rational::zero(); self.n];
        for i in 0..self.rows {
            let var = self.basic[i];
            if self.is_real(var) {
                let v = Rational::new(
                    BigInt::from(self.beta(i).into()),
                    BigInt::from(self.den.into()),
                );
                x[var] = if self.flipped[var] { -v } else { v };
            }
        }
        x
    }
}

/// At most this many pivots for a dictionary of `rows` rows and `cols`
/// columns (Bland's rule terminates; a free real entering either way is
/// outside its proof, hence the limit).
fn pivot_limit(rows: usize, cols: usize) -> usize {
    64 + 16 * (rows + cols)
}

/// A row's coefficients and right-hand side times the least common
/// multiple of their denominators, as `i128`, with that multiple.
#[allow(clippy::type_complexity)]
fn integral(
    coeffs: &[(usize, Rational)],
    rhs: &Rational,
) -> Option<(Vec<(usize, i128)>, i128, i128)> {
    let mut l = BigInt::one();
    for v in coeffs.iter().map(|(_, v)| v).chain(std::iter::once(rhs)) {
        if !v.denom().is_one() {
            l = l.lcm(v.denom());
        }
    }
    let one = l.is_one();
    let scaled = |v: &Rational| -> Option<i128> {
        if one {
            v.numer().to_i128()
        } else {
            (v.numer() * (&l / v.denom())).to_i128()
        }
    };
    let a = coeffs
        .iter()
        .map(|(j, v)| Some((*j, scaled(v)?)))
        .collect::<Option<Vec<_>>>()?;
    Some((a, scaled(rhs)?, l.to_i128()?))
}

/// One row `a·x <= b` of the dictionary's question, integral.
struct Body {
    a: Vec<(usize, i128)>,
    b: i128,
    strict: bool,
    /// Half of an equality (no margin in the point's run).
    half: bool,
}

/// How a run of the simplex ended.
enum Outcome {
    /// Farkas or Motzkin multipliers on the dictionary's rows: no point.
    Multipliers(Vec<i128>),
    /// A point with every weighted margin positive.
    Inside(Vec<Rational>),
    /// A point (the strict rows' margin positive), where the weighted
    /// margin could not be: the multipliers of that margin's objective,
    /// positive on rows that are tight at every point.
    Face(Vec<Rational>, Vec<i128>),
}

/// Phase 1 on `body`; then the margin `t <= 1` of `a_i·x + weights[i] t
/// <= b_i`; where that is 0 and some row is strict, the margin `s <= 1` of
/// the strict rows.
fn run<T: Int>(n: usize, body: &[Body], weights: &[i128]) -> Option<Outcome> {
    let strict = body.iter().any(|r| r.strict);
    let margin = weights.iter().any(|&w| w > 0);
    let caps = usize::from(strict) + usize::from(margin);
    let rows = body.len() + caps;
    let cols = n + 3;
    let w = cols + 1;
    let int = |v: i128| T::try_from(v).ok();
    let (zero, one) = (T::zero(), T::one());
    let mut t = vec![zero; (rows + OBJECTIVES) * w];
    let (s_col, t_col, x0_col) = (n, n + 1, n + 2);
    for (i, (r, &weight)) in body.iter().zip(weights).enumerate() {
        for &(j, v) in &r.a {
            t[i * w + j] = int(v)?;
        }
        t[i * w + s_col] = if r.strict { one } else { zero };
        t[i * w + t_col] = int(weight)?;
        t[i * w + x0_col] = -one;
        t[i * w + cols] = int(r.b)?;
    }
    let mut i = body.len();
    for (on, col) in [(strict, s_col), (margin, t_col)] {
        if on {
            t[i * w + col] = one;
            t[i * w + cols] = one;
            i += 1;
        }
    }
    // The objectives -x0, s, t.
    t[(rows + Z_X0) * w + x0_col] = one;
    t[(rows + Z_S) * w + s_col] = -one;
    t[(rows + Z_T) * w + t_col] = -one;
    let mut d = Dictionary {
        n,
        cols,
        t,
        rows,
        den: one,
        basic: (0..rows).map(|i| n + 3 + i).collect(),
        nonbasic: (0..cols).collect(),
        flipped: vec![false; n],
        scratch: Vec::with_capacity(w),
    };
    let mut pivots = 0;
    let (s_var, t_var, x0_var) = (n, n + 1, n + 2);
    // Phase 1, when the origin misses a row.
    let worst = (0..body.len())
        .filter(|&i| d.beta(i).is_negative())
        .min_by_key(|&i| (d.beta(i), i));
    let mut x0_barred = true;
    if let Some(r) = worst {
        d.pivot(r, x0_col)?;
        d.optimise(Z_X0, &[], &mut pivots)?;
        if d.beta(d.z(Z_X0)).is_negative() {
            return Some(Outcome::Multipliers(d.multipliers(Z_X0, body.len())));
        }
        // x0 is at 0: out of the basis where a column can take its place
        // (a degenerate pivot), else its row is identically 0.
        if let Some(r) = (0..rows).find(|&i| d.basic[i] == x0_var) {
            if let Some(c) = (0..cols)
                .filter(|&c| !d.at(r, c).is_zero())
                .min_by_key(|&c| d.nonbasic[c])
            {
                d.pivot(r, c)?;
            } else {
                x0_barred = false;
            }
        }
    }
    let x0: &[usize] = if x0_barred { &[x0_var] } else { &[] };
    let mut face = Vec::new();
    if margin {
        d.optimise(Z_T, &[x0, &[s_var]].concat(), &mut pivots)?;
        if d.beta(d.z(Z_T)).is_positive() {
            return Some(Outcome::Inside(d.point()));
        }
        face = d.multipliers(Z_T, body.len());
    }
    if strict {
        d.optimise(Z_S, &[x0, &[t_var]].concat(), &mut pivots)?;
        if !d.beta(d.z(Z_S)).is_positive() {
            return Some(Outcome::Multipliers(d.multipliers(Z_S, body.len())));
        }
    }
    Some(Outcome::Face(d.point(), face))
}

/// Decides `q` (all of its reals real, not integer) exactly; the
/// certificate returned has passed [`certificate::check`]. `None` when
/// this method could not decide it (see the module's text).
///
/// The point sought first has a margin `m <= 1` on every inequality (in
/// the units of the row scaled to integers, so a row written to 9 decimals
/// gets a margin of order 1e-9; a weight of `‖a‖₁`, the largest box
/// `x ± m`, overflows `i128` on such rows), so that it lies inside the
/// closed rows where they have an inside, not on a face where a rounding
/// of it would fall out. Where they have none, the margin of the strict
/// rows alone decides, and the rows shown tight at every point (implicit
/// equalities) lose their margin for another try.
pub(crate) fn decide(q: &Question) -> Option<(Answer, Certificate)> {
    let n = q.vars.len();
    let mut origins = Vec::new();
    let mut body = Vec::new();
    for (k, row) in q.rows.iter().enumerate() {
        if row.coeffs.iter().any(|(j, _)| *j >= n) {
            return None;
        }
        let (a, b, scale) = integral(&row.coeffs, &row.rhs)?;
        let halves: &[i8] = if row.rel == Rel::Eq { &[1, -1] } else { &[1] };
        for &sign in halves {
            let s = i128::from(sign);
            let a = a
                .iter()
                .map(|&(j, v)| Some((j, v.checked_mul(s)?)))
                .collect::<Option<Vec<_>>>()?;
            body.push(Body {
                a,
                b: b.checked_mul(s)?,
                strict: row.rel == Rel::Lt,
                half: row.rel == Rel::Eq,
            });
            origins.push(Origin {
                row: k,
                sign,
                scale,
            });
        }
    }
    // Every strict row carries the margin (a constant one `0 < b` too), so
    // that a positive margin shows every strict row strict.
    let mut weights: Vec<i128> = body
        .iter()
        .map(|r| i128::from(!r.half && (r.strict || !r.a.is_empty())))
        .collect();
    let mut first_face = None;
    for _ in 0..=body.len() {
        let outcome = run::<i64>(n, &body, &weights).or_else(|| run::<i128>(n, &body, &weights));
        match outcome? {
            Outcome::Multipliers(y) => {
                let mut m = vec![BigInt::zero(); q.rows.len()];
                for (y, o) in y.iter().zip(&origins) {
                    m[o.row] += BigInt::from(*y) * BigInt::from(o.scale) * BigInt::from(o.sign);
                }
                let multipliers = m.into_iter().map(Rational::from_integer).collect();
                return checked(q, Certificate::Farkas { multipliers });
            }
            Outcome::Inside(x) => return checked(q, Certificate::Point(x)),
            Outcome::Face(x, tight) => {
                let mut dropped = false;
                for (w, y) in weights.iter_mut().zip(&tight) {
                    if *y > 0 && *w > 0 {
                        *w = 0;
                        dropped = true;
                    }
                }
                let first = first_face.get_or_insert(x);
                if !dropped {
                    return checked(q, Certificate::Point(first.clone()));
                }
            }
        }
    }
    first_face.and_then(|x| checked(q, Certificate::Point(x)))
}

fn checked(q: &Question, c: Certificate) -> Option<(Answer, Certificate)> {
    certificate::check(q, &c).ok().map(|a| (a, c))
}
