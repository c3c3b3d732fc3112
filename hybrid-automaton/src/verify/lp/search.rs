//! The float search behind a decision: multipliers and points proposed, made exact, checked.

use crate::certificate::{
    self, Answer, Certificate, Question, Rational, Rel, f64_of_rational, rational_of_f64,
    solve_with_defaults,
};
use crate::solver::{ConvexProblem, SolveStatus};
use crate::verify::simplex;
use num_traits::{Signed, Zero};

/// A row of the float search: `r·x (kind) c` with `r` normalised, and the
/// index of the question's row it stands for.
#[derive(Debug, Clone)]
struct Row {
    r: Vec<(usize, f64)>,
    c: f64,
    rel: Rel,
    /// `‖a‖` of the exact row, to turn the search's multipliers back.
    norm: f64,
    of: usize,
}

fn float_rows(q: &Question) -> Vec<Row> {
    q.rows
        .iter()
        .enumerate()
        .filter(|(_, row)| !row.coeffs.is_empty())
        .map(|(of, row)| {
            let a: Vec<(usize, f64)> = row
                .coeffs
                .iter()
                .map(|(i, v)| (*i, f64_of_rational(v)))
                .collect();
            let norm = a.iter().map(|(_, v)| v * v).sum::<f64>().sqrt();
            Row {
                r: a.iter().map(|&(i, v)| (i, v / norm)).collect(),
                c: f64_of_rational(&row.rhs) / norm,
                rel: row.rel,
                norm,
                of,
            }
        })
        .collect()
}

/// Answers `q` with a checked certificate, or says why not.
pub(super) fn decide_question(q: &Question, hint: f64) -> (Answer, Option<Certificate>, String) {
    let checked = |c: Certificate| match certificate::check(q, &c) {
        Ok(a) => Some((a, Some(c), String::new())),
        Err(_) => None,
    };
    // A row without a coefficient is a constant: one multiplier on it
    // proves it false.
    for (i, row) in q.rows.iter().enumerate() {
        if !row.coeffs.is_empty() {
            continue;
        }
        let false_here = match row.rel {
            Rel::Le => row.rhs.is_negative(),
            Rel::Lt => !row.rhs.is_positive(),
            Rel::Eq => !row.rhs.is_zero(),
        };
        if false_here {
            let mut y = vec![Rational::zero(); q.rows.len()];
            y[i] = if row.rel == Rel::Eq && row.rhs.is_positive() {
                -Rational::from_integer(1.into())
            } else {
                Rational::from_integer(1.into())
            };
            if let Some(r) = checked(Certificate::Farkas { multipliers: y }) {
                return r;
            }
        }
    }
    // The exact simplex first; the float search where it gives up.
    if let Some((answer, c)) = simplex::decide(q) {
        return (answer, Some(c), String::new());
    }
    decide_by_search(q, hint)
}

/// [`decide_question`] by the float search and the exact reconstruction
/// of its answer alone (the questions the exact simplex leaves).
pub(crate) fn decide_by_search(q: &Question, hint: f64) -> (Answer, Option<Certificate>, String) {
    let checked = |c: Certificate| match certificate::check(q, &c) {
        Ok(a) => Some((a, Some(c), String::new())),
        Err(_) => None,
    };
    let rows = float_rows(q);
    let dim = q.vars.len();
    if rows.is_empty() {
        let zero = vec![Rational::zero(); dim];
        return checked(Certificate::Point(zero)).unwrap_or((
            Answer::Unknown,
            None,
            "constant rows that do not hold at 0 and no multipliers".into(),
        ));
    }
    match search(q, &rows, hint) {
        // `search` returns only what `certificate::check` accepted on `q`
        // (in `point_near` and `farkas_on`): a point answers Sat,
        // multipliers Unsat. Checking it again would only repeat the
        // exact arithmetic.
        Ok(Some(c @ Certificate::Point(_))) => (Answer::Sat, Some(c), String::new()),
        Ok(Some(c @ Certificate::Farkas { .. })) => (Answer::Unsat, Some(c), String::new()),
        Ok(None) => (
            Answer::Unknown,
            None,
            "no certificate found: neither a rational point nor multipliers checked".into(),
        ),
        Err(why) => (Answer::Unknown, None, why),
    }
}

/// The float search, then the exact certificates; `Ok(None)` when none
/// checked.
fn search(q: &Question, rows: &[Row], hint: f64) -> Result<Option<Certificate>, String> {
    let dim = q.vars.len();
    let has_strict = rows.iter().any(|r| r.rel == Rel::Lt);
    let farkas = |duals: &[f64]| {
        let est: Vec<(usize, f64)> = rows
            .iter()
            .zip(duals.iter().skip(1))
            .map(|(r, d)| (r.of, d / r.norm))
            .collect();
        farkas_near(q, &est)
    };
    // Phase 1: margin of the strict rows.
    let one = max_margin(dim, rows, Margin::Variable(dim), Margin::Fixed(0.0))?;
    match one.status {
        SolveStatus::Infeasible => return Ok(farkas(&one.duals).map(farkas_cert)),
        st if !st.is_solved() => return Err(format!("the search's phase 1 ended {st:?}")),
        _ => {}
    }
    let s = one.x.get(dim).copied().unwrap_or(f64::NAN);
    // A margin at or below the hint (or NaN): multipliers first.
    let small = s.partial_cmp(&hint) != Some(std::cmp::Ordering::Greater);
    if has_strict
        && small
        && let Some(y) = farkas(&one.duals)
    {
        return Ok(Some(farkas_cert(y)));
    }
    let mut candidates = vec![one.x.clone()];
    let m1 = if has_strict && s > 0.0 {
        s.min(1.0) / 2.0
    } else {
        0.0
    };
    // Phase 2: margin of the non-strict rows.
    let mut m2 = 0.0;
    if let Ok(two) = max_margin(dim, rows, Margin::Fixed(m1), Margin::Variable(dim))
        && two.status.is_solved()
    {
        let t = two.x.get(dim).copied().unwrap_or(0.0);
        if t > 0.0 {
            m2 = t.min(1.0) / 2.0;
        }
        candidates.push(two.x);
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
        candidates.push(sol.x);
    }
    for mut x in candidates.into_iter().rev() {
        x.truncate(dim);
        if let Some(x) = point_near(q, &x) {
            return Ok(Some(Certificate::Point(x)));
        }
    }
    if has_strict && !small {
        return Ok(None);
    }
    Ok(farkas(&one.duals).map(farkas_cert))
}

fn farkas_cert(multipliers: Vec<Rational>) -> Certificate {
    Certificate::Farkas { multipliers }
}

/// Exact multipliers near the search's estimates `est` (question row,
/// value): on the rows with a clearly non-zero estimate, `yᵀA = 0` is
/// solved exactly, the largest estimates kept as they are and the smaller
/// ones solved for; a row that comes out with the wrong sign is dropped
/// and the solve repeated, and several cut-offs for "clearly non-zero" are
/// tried. Returns multipliers that [`certificate::check`] accepts.
fn farkas_near(q: &Question, est: &[(usize, f64)]) -> Option<Vec<Rational>> {
    let scale = est.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    for cut in [1e-6, 1e-4, 1e-9, 1e-2] {
        let mut support: Vec<(usize, f64)> = est
            .iter()
            .filter(|e| e.1.abs() > cut * scale)
            .map(|&(i, v)| (i, v / scale))
            .collect();
        // Smallest first: the first columns become the pivots, solved for.
        support.sort_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        if let Some(y) = farkas_on(q, support) {
            return Some(y);
        }
    }
    None
}

fn farkas_on(q: &Question, mut support: Vec<(usize, f64)>) -> Option<Vec<Rational>> {
    for _ in 0..=q.rows.len() {
        if support.is_empty() {
            return None;
        }
        let dim = q.vars.len();
        let mut m = vec![vec![Rational::zero(); support.len()]; dim];
        for (j, &(i, _)) in support.iter().enumerate() {
            for (v, c) in &q.rows[i].coeffs {
                m[*v][j] = c.clone();
            }
        }
        let defaults: Vec<Rational> = support
            .iter()
            .map(|&(_, v)| rational_of_f64(v).unwrap_or_else(Rational::zero))
            .collect();
        let zeros = vec![Rational::zero(); dim];
        let y_s = solve_with_defaults(&m, &zeros, &defaults)?;
        let mut y = vec![Rational::zero(); q.rows.len()];
        for (&(i, _), v) in support.iter().zip(&y_s) {
            y[i] = v.clone();
        }
        let cert = Certificate::Farkas { multipliers: y };
        match certificate::check(q, &cert) {
            Ok(_) => {
                let Certificate::Farkas { multipliers } = cert else {
                    unreachable!()
                };
                return Some(multipliers);
            }
            Err(certificate::CheckError::NegativeMultiplier { row }) => {
                support.retain(|e| e.0 != row);
            }
            // Drop the smallest estimate and try again.
            Err(_) => {
                support.remove(0);
            }
        }
    }
    None
}

/// A rational point at which every row of `q` holds: the double point `p`
/// taken exactly or, failing that, projected exactly (orthogonally) onto
/// the closed rows within a widening band of it, equalities always.
pub(super) fn point_near(q: &Question, p: &[f64]) -> Option<Vec<Rational>> {
    let x: Vec<Rational> = p
        .iter()
        .map(|&v| rational_of_f64(v))
        .collect::<Option<_>>()?;
    if x.len() != q.vars.len() {
        return None;
    }
    let holds = |x: &[Rational]| certificate::check(q, &Certificate::Point(x.to_vec())).is_ok();
    if holds(&x) {
        return Some(x);
    }
    let rows = float_rows(q);
    let mut tried: Option<Vec<usize>> = None;
    for band in [1e-12, 1e-9, 1e-6, 1e-3] {
        let active: Vec<usize> = rows
            .iter()
            .filter(|r| {
                let d = r.r.iter().map(|&(i, v)| v * p[i]).sum::<f64>() - r.c;
                r.rel == Rel::Eq || (r.rel == Rel::Le && d.abs() <= band * (1.0 + r.c.abs()))
            })
            .map(|r| r.of)
            .collect();
        if active.is_empty() || tried.as_ref() == Some(&active) {
            continue;
        }
        if let Some(y) = project(q, &active, &x)
            && holds(&y)
        {
            return Some(y);
        }
        tried = Some(active);
    }
    // Greedily: the closed row the point misses by most (exactly, per unit
    // of its normal) joins the rows projected onto, until the point holds
    // or no closed row is missed. Reason: on a face thinner than the
    // doubles (the edge of an equality's band beside a bound a rounding
    // away) the rows within any band of `p` are contradictory together,
    // and one of them alone holds the point.
    let mut active: Vec<usize> = (0..q.rows.len())
        .filter(|&i| q.rows[i].rel == Rel::Eq && !q.rows[i].coeffs.is_empty())
        .collect();
    let mut y = if active.is_empty() {
        x.clone()
    } else {
        project(q, &active, &x)?
    };
    for _ in 0..q.rows.len() {
        if holds(&y) {
            return Some(y);
        }
        let (worst, _) = q
            .rows
            .iter()
            .enumerate()
            .filter(|(i, r)| r.rel == Rel::Le && !r.coeffs.is_empty() && !active.contains(i))
            .filter_map(|(i, r)| {
                let lhs: Rational = r.coeffs.iter().map(|(v, c)| c * &y[*v]).sum();
                let excess = lhs - &r.rhs;
                let norm = r
                    .coeffs
                    .iter()
                    .map(|(_, c)| f64_of_rational(c).powi(2))
                    .sum::<f64>()
                    .sqrt();
                excess
                    .is_positive()
                    .then(|| (i, f64_of_rational(&excess) / norm))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        active.push(worst);
        y = project(q, &active, &x)?;
    }
    holds(&y).then_some(y)
}

/// The orthogonal projection of `x` onto `{y : a_i·y = b_i, i ∈ active}`,
/// exactly: `y = x + Aᵀλ` with `(A Aᵀ) λ = b - A x`.
fn project(q: &Question, active: &[usize], x: &[Rational]) -> Option<Vec<Rational>> {
    let n = x.len();
    let dense: Vec<Vec<Rational>> = active
        .iter()
        .map(|&i| {
            let mut r = vec![Rational::zero(); n];
            for (v, c) in &q.rows[i].coeffs {
                r[*v] = c.clone();
            }
            r
        })
        .collect();
    let dot =
        |a: &[Rational], b: &[Rational]| -> Rational { a.iter().zip(b).map(|(a, b)| a * b).sum() };
    let gram: Vec<Vec<Rational>> = dense
        .iter()
        .map(|a| dense.iter().map(|b| dot(a, b)).collect())
        .collect();
    let resid: Vec<Rational> = active
        .iter()
        .zip(&dense)
        .map(|(&i, a)| &q.rows[i].rhs - dot(a, x))
        .collect();
    let lambda = solve_with_defaults(&gram, &resid, &vec![Rational::zero(); active.len()])?;
    let mut y = x.to_vec();
    for (a, l) in dense.iter().zip(&lambda) {
        for (yi, ai) in y.iter_mut().zip(a) {
            *yi += ai * l;
        }
    }
    Some(y)
}

/// Adds `rows` to `p`, with `margin` variable index or fixed margins.
fn add_rows(
    p: &mut ConvexProblem,
    rows: &[Row],
    strict: Margin,
    non_strict: Margin,
) -> Result<(), String> {
    for row in rows {
        let margin = match row.rel {
            Rel::Lt => strict,
            Rel::Le => non_strict,
            Rel::Eq => {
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

/// Maximises a margin variable (index `dim`, capped at 1) over the rows;
/// the duals are the cap's, then one per row.
fn max_margin(
    dim: usize,
    rows: &[Row],
    strict: Margin,
    non_strict: Margin,
) -> Result<crate::solver::Solution, String> {
    let mut p = ConvexProblem::new(dim + 1);
    p.add_linear(dim, -1.0).map_err(|e| e.to_string())?;
    p.less_equal(&[(dim, 1.0)], 1.0)
        .map_err(|e| e.to_string())?;
    add_rows(&mut p, rows, strict, non_strict)?;
    p.solve().map_err(|e| e.to_string())
}
