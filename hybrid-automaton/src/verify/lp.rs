//! Deciding whether a conjunction of linear literals has a point, by linear
//! programming through [`crate::solver::ConvexProblem`].
//!
//! Each literal `a·x (op) b` or its negation is put in the form `r·x <= c`
//! (non-strict), `r·x < c` (strict) or `r·x = c`, with `r = ±a/‖a‖` so that
//! margins are Euclidean distances. The negation of `a·x == b` is the
//! disjunction `a·x < b | a·x > b`; each branch is one LP. Three solves:
//!
//! 1. maximise the margin `s <= 1` of the strict rows (`r·x + s <= c`) with
//!    the other rows exact. Infeasible: no point. `s* <= tolerance`: the
//!    strict rows cannot hold together, so no point either (regions thinner
//!    than the tolerance count as empty).
//! 2. with the strict rows held at margin `s*/2`, maximise the margin
//!    `t <= 1` of the non-strict rows, so that the witness lies inside them
//!    where they have an interior.
//! 3. with both margins halved, find the point of least norm: a unique,
//!    moderate witness.

use super::Answer;
use crate::automaton::{Cmp, LinearConstraint};
use crate::certificate::{self, Question, Rational, Rel};
use crate::solver::{ConvexProblem, SolveStatus};

/// What the LP said about a conjunction of literals.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LpResult {
    /// A point satisfying every literal.
    Feasible(Vec<f64>),
    /// No point.
    Infeasible,
    /// The solver did not decide (numerical trouble); treated as possibly
    /// feasible by the checks.
    Undecided(String),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    NonStrict,
    Strict,
    Equal,
}

#[derive(Debug, Clone)]
struct Row {
    r: Vec<(usize, f64)>,
    c: f64,
    kind: Kind,
}

/// `±a/‖a‖ · x (kind) ±b/‖a‖`.
fn row(a: &[f64], b: f64, negate: bool, kind: Kind) -> Row {
    let norm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
    let sign = if negate { -1.0 } else { 1.0 };
    Row {
        r: a.iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(i, v)| (i, sign * v / norm))
            .collect(),
        c: sign * b / norm,
        kind,
    }
}

/// The rows of literal `c` (or of its negation when `value` is false);
/// `Err` with the two branches for a negated equality.
fn rows_of(c: &LinearConstraint, value: bool) -> Result<Row, [Row; 2]> {
    use Kind::*;
    let (a, b) = (&c.a, c.b);
    Ok(match (c.cmp, value) {
        (Cmp::Le, true) | (Cmp::Gt, false) => row(a, b, false, NonStrict),
        (Cmp::Lt, true) | (Cmp::Ge, false) => row(a, b, false, Strict),
        (Cmp::Ge, true) | (Cmp::Lt, false) => row(a, b, true, NonStrict),
        (Cmp::Gt, true) | (Cmp::Le, false) => row(a, b, true, Strict),
        (Cmp::Eq, true) => row(a, b, false, Equal),
        (Cmp::Eq, false) => return Err([row(a, b, false, Strict), row(a, b, true, Strict)]),
    })
}

/// Decides the conjunction of `literals` (constraint, required truth value)
/// over `dim` reals.
pub(crate) fn decide(
    dim: usize,
    literals: &[(&LinearConstraint, bool)],
    tolerance: f64,
) -> LpResult {
    let mut fixed = Vec::new();
    let mut splits = Vec::new();
    for &(c, v) in literals {
        // A literal without a non-zero coefficient (the image of a
        // constraint through a reset that forgets its variables) is a
        // constant: decided by evaluating it anywhere.
        if c.a.iter().all(|&a| a == 0.0) {
            if c.holds(&vec![0.0; c.a.len()]) != v {
                return LpResult::Infeasible;
            }
            continue;
        }
        match rows_of(c, v) {
            Ok(r) => fixed.push(r),
            Err(branches) => splits.push(branches),
        }
    }
    // 2^k branches for k negated equalities; beyond 16 the rest are
    // dropped, which can only make the answer more permissive.
    let k = splits.len().min(16);
    let mut undecided = None;
    for pick in 0u32..(1u32 << k) {
        let mut rows = fixed.clone();
        for (i, branches) in splits.iter().enumerate().take(k) {
            rows.push(branches[((pick >> i) & 1) as usize].clone());
        }
        match decide_rows(dim, &rows, tolerance) {
            LpResult::Feasible(x) => return LpResult::Feasible(x),
            LpResult::Infeasible => {}
            LpResult::Undecided(why) => undecided = Some(why),
        }
    }
    match undecided {
        Some(why) => LpResult::Undecided(why),
        None => LpResult::Infeasible,
    }
}

/// The exact row of literal `c` with truth `value` (`Err` with both
/// branches of a negated equality), over each double's exact value; `None`
/// for a number that is not finite.
fn exact_rows(
    c: &LinearConstraint,
    value: bool,
) -> Option<Result<certificate::Row, [certificate::Row; 2]>> {
    let row = |negate: bool, rel: Rel| -> Option<certificate::Row> {
        let sign = if negate { -1.0 } else { 1.0 };
        let coeffs =
            c.a.iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, v)| Rational::from_float(sign * v).map(|r| (i, r)))
                .collect::<Option<Vec<_>>>()?;
        Some(certificate::Row {
            coeffs,
            rel,
            rhs: Rational::from_float(sign * c.b)?,
        })
    };
    Some(Ok(match (c.cmp, value) {
        (Cmp::Le, true) | (Cmp::Gt, false) => row(false, Rel::Le)?,
        (Cmp::Lt, true) | (Cmp::Ge, false) => row(false, Rel::Lt)?,
        (Cmp::Ge, true) | (Cmp::Lt, false) => row(true, Rel::Le)?,
        (Cmp::Gt, true) | (Cmp::Le, false) => row(true, Rel::Lt)?,
        (Cmp::Eq, true) => row(false, Rel::Eq)?,
        (Cmp::Eq, false) => return Some(Err([row(false, Rel::Lt)?, row(true, Rel::Lt)?])),
    }))
}

/// Most negated equalities in one conjunction whose branches are written
/// as questions of their own (`2^k` of them when no point exists).
const MAX_SPLITS: usize = 4;

/// The questions [`decide`] answered with `result` on `literals`, over the
/// reals `names`, each a conjunction of exact rows: one when there is a
/// point (a negated equality takes the side the point is on), one per
/// branch of the negated equalities when there is none (each without a
/// point). Empty when a number is not finite or there are more than
/// [`MAX_SPLITS`] negated equalities.
pub(crate) fn questions(
    names: &[String],
    literals: &[(&LinearConstraint, bool)],
    result: &LpResult,
) -> Vec<(Question, Answer)> {
    let mut fixed = Vec::new();
    let mut splits = Vec::new();
    for &(c, v) in literals {
        match exact_rows(c, v) {
            None => return Vec::new(),
            Some(Ok(r)) => fixed.push(r),
            Some(Err(branches)) => splits.push((c, branches)),
        }
    }
    if splits.len() > MAX_SPLITS {
        return Vec::new();
    }
    let question = |rows| Question {
        vars: names.to_vec(),
        integer: vec![false; names.len()],
        rows,
    };
    match result {
        LpResult::Feasible(x) => {
            let mut rows = fixed;
            for (c, [below, above]) in splits {
                rows.push(if c.lhs(x) < c.b { below } else { above });
            }
            vec![(question(rows), Answer::Sat)]
        }
        LpResult::Infeasible | LpResult::Undecided(_) => {
            let answer = match result {
                LpResult::Infeasible => Answer::Unsat,
                _ => Answer::Unknown,
            };
            (0u32..(1 << splits.len()))
                .map(|pick| {
                    let mut rows = fixed.clone();
                    for (i, (_, branches)) in splits.iter().enumerate() {
                        rows.push(branches[((pick >> i) & 1) as usize].clone());
                    }
                    (question(rows), answer)
                })
                .collect()
        }
    }
}

/// Adds `rows` to `p`, with `margin` variable index or fixed margins.
fn add_rows(
    p: &mut ConvexProblem,
    rows: &[Row],
    strict: Margin,
    non_strict: Margin,
) -> Result<(), String> {
    for row in rows {
        let margin = match row.kind {
            Kind::Strict => strict,
            Kind::NonStrict => non_strict,
            Kind::Equal => {
                p.equal(&row.r, row.c).map_err(|e| e.to_string())?;
                continue;
            }
        };
        match margin {
            Margin::Variable(s) => {
                let mut r = row.r.clone();
                r.push((s, 1.0));
                p.less_equal(&r, row.c).map_err(|e| e.to_string())?;
            }
            Margin::Fixed(m) => {
                p.less_equal(&row.r, row.c - m).map_err(|e| e.to_string())?;
            }
        }
    }
    Ok(())
}

#[derive(Debug, Clone, Copy)]
enum Margin {
    Variable(usize),
    Fixed(f64),
}

/// Maximises a margin variable (index `dim`, capped at 1) over the rows.
fn max_margin(
    dim: usize,
    rows: &[Row],
    strict: Margin,
    non_strict: Margin,
) -> Result<(SolveStatus, f64, Vec<f64>), String> {
    let mut p = ConvexProblem::new(dim + 1);
    p.add_linear(dim, -1.0).map_err(|e| e.to_string())?;
    p.less_equal(&[(dim, 1.0)], 1.0)
        .map_err(|e| e.to_string())?;
    add_rows(&mut p, rows, strict, non_strict)?;
    let s = p.solve().map_err(|e| e.to_string())?;
    let margin = s.x.get(dim).copied().unwrap_or(f64::NAN);
    Ok((s.status, margin, s.x))
}

fn decide_rows(dim: usize, rows: &[Row], tolerance: f64) -> LpResult {
    match try_decide_rows(dim, rows, tolerance) {
        Ok(r) => r,
        Err(e) => LpResult::Undecided(e),
    }
}

fn try_decide_rows(dim: usize, rows: &[Row], tolerance: f64) -> Result<LpResult, String> {
    let has_strict = rows.iter().any(|r| r.kind == Kind::Strict);
    // Phase 1: margin of the strict rows.
    let (status, s, mut best) = max_margin(dim, rows, Margin::Variable(dim), Margin::Fixed(0.0))?;
    match status {
        SolveStatus::Infeasible => return Ok(LpResult::Infeasible),
        st if !st.is_solved() => return Ok(LpResult::Undecided(format!("phase 1: {st:?}"))),
        _ => {}
    }
    // `s` may be NaN on a bad solve: only a margin clearly above the
    // tolerance counts.
    if has_strict && s.partial_cmp(&tolerance) != Some(std::cmp::Ordering::Greater) {
        return Ok(LpResult::Infeasible);
    }
    let m1 = if has_strict { s.min(1.0) / 2.0 } else { 0.0 };
    // Phase 2: margin of the non-strict rows.
    let mut m2 = 0.0;
    if let Ok((st, t, x)) = max_margin(dim, rows, Margin::Fixed(m1), Margin::Variable(dim))
        && st.is_solved()
    {
        if t > tolerance {
            m2 = t.min(1.0) / 2.0;
        }
        best = x;
    }
    // Phase 3: the point of least norm with both margins.
    let mut p = ConvexProblem::new(dim);
    for i in 0..dim {
        p.add_quadratic(i, i, 2.0).map_err(|e| e.to_string())?;
    }
    add_rows(&mut p, rows, Margin::Fixed(m1), Margin::Fixed(m2))?;
    if let Ok(sol) = p.solve()
        && sol.status.is_solved()
    {
        best = sol.x;
    }
    best.truncate(dim);
    Ok(LpResult::Feasible(best))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(a: Vec<f64>, cmp: Cmp, b: f64) -> LinearConstraint {
        LinearConstraint { a, cmp, b }
    }

    fn point(r: LpResult) -> Vec<f64> {
        match r {
            LpResult::Feasible(x) => x,
            other => panic!("expected a point, got {other:?}"),
        }
    }

    #[test]
    fn strict_and_non_strict_halfplanes() {
        let le0 = c(vec![1.0, 0.0], Cmp::Le, 0.0);
        let lt0 = c(vec![0.0, 1.0], Cmp::Lt, 0.0);
        let x = point(decide(2, &[(&le0, true), (&lt0, true)], 1e-7));
        assert!(le0.holds(&x) && lt0.holds(&x), "{x:?}");
        // x <= 0 and x > 0: empty.
        assert_eq!(
            decide(2, &[(&le0, true), (&le0, false)], 1e-7),
            LpResult::Infeasible
        );
        // x <= 0 and x >= 0: the line x = 0, no interior but a point.
        let ge0 = c(vec![1.0, 0.0], Cmp::Ge, 0.0);
        let x = point(decide(2, &[(&le0, true), (&ge0, true), (&lt0, true)], 1e-7));
        assert!(x[0].abs() < 1e-7 && x[1] < 0.0, "{x:?}");
    }

    #[test]
    fn negated_equality_splits() {
        let eq = c(vec![1.0], Cmp::Eq, 2.0);
        let le = c(vec![1.0], Cmp::Le, 2.0);
        // x != 2 and x <= 2 -> x < 2.
        let x = point(decide(1, &[(&eq, false), (&le, true)], 1e-7));
        assert!(x[0] < 2.0, "{x:?}");
        // x == 2 and x != 2: empty.
        assert_eq!(
            decide(1, &[(&eq, false), (&eq, true)], 1e-7),
            LpResult::Infeasible
        );
        let x = point(decide(1, &[(&eq, true)], 1e-7));
        assert!(eq.holds(&x), "{x:?}");
    }

    #[test]
    fn far_regions_are_found() {
        let far = c(vec![1.0, 1.0], Cmp::Gt, 1e5);
        let x = point(decide(2, &[(&far, true)], 1e-7));
        assert!(far.holds(&x), "{x:?}");
        assert!(x[0] + x[1] < 1e5 + 10.0, "least norm keeps it close: {x:?}");
    }
}
