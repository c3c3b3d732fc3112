//! Deciding whether a conjunction of linear literals has a point: a float
//! LP through [`crate::solver::ConvexProblem`] searches, exact rational
//! arithmetic decides.
//!
//! Each literal `a·x (op) b` or its negation becomes an exact row of a
//! [`Question`] (`≤`, `<` or `=`, with the literal's coefficients as exact
//! rationals); the negation of `a·x == b` is the disjunction
//! `a·x < b | a·x > b`, each branch its own question. The float search on
//! the rows normalised to `r = ±a/‖a‖` runs up to three solves:
//!
//! 1. maximise the margin `s <= 1` of the strict rows (`r·x + s <= c`)
//!    with the other rows exact; its dual (or the solver's infeasibility
//!    ray) points at the rows whose combination is contradictory.
//! 2. with the strict rows held at margin `s*/2`, maximise the margin
//!    `t <= 1` of the non-strict rows, for a point inside them;
//! 3. with both margins halved, the point of least norm.
//!
//! Then the answer is made exact. "A point": one of the float points,
//! taken as the rational it is and, if it misses a row, projected exactly
//! onto the affine hull of the closed rows active there, is checked
//! against every row. "No point": the multipliers on the rows the dual
//! supports are solved for exactly (`yᵀA = 0`, the free ones keeping the
//! dual's values) and checked as Farkas or Motzkin multipliers. Only an
//! answer whose certificate passes [`certificate::check`] is returned as
//! feasible or infeasible; anything else is [`LpResult::Undecided`] with
//! its reason. The `hint` a caller passes only orders the search (below
//! it, multipliers are tried first); no number decides.

use super::simplex;
use crate::automaton::{Cmp, LinearConstraint, eq_margin_exact};
use crate::certificate::{
    self, Answer, Certificate, Decided, Question, Rational, Rel, Row as XRow, f64_of_rational,
    rational_of_f64, solve_with_defaults,
};
use crate::solver::{ConvexProblem, SolveStatus};
use num_traits::{One, Signed, Zero};
use std::cell::RefCell;

/// What the LP said about a conjunction of literals.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LpResult {
    /// A point satisfying every literal, certified exactly; these are the
    /// doubles nearest to the rational point (see [`Decision::point`]).
    Feasible(Vec<f64>),
    /// No point, certified by checked multipliers.
    Infeasible,
    /// Not decided (numerical trouble, or no certificate checked); treated
    /// as possibly feasible by the checks.
    Undecided(String),
}

/// [`LpResult`] with the exact data it rests on.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Decision {
    /// The result.
    pub(crate) result: LpResult,
    /// For a feasible result, the rational point that was checked.
    pub(crate) point: Option<Vec<Rational>>,
    /// For an infeasible result without negated equalities, the positions
    /// of the literals whose rows carry non-zero checked multipliers: a
    /// subset with no point (the same multipliers, zero elsewhere, prove
    /// it), found without another LP.
    pub(crate) core: Option<Vec<usize>>,
}

thread_local! {
    static COLLECT: RefCell<Option<Collector>> = const { RefCell::new(None) };
}

struct Collector {
    names: Vec<String>,
    context: String,
    decided: Vec<Decided>,
}

/// Starts recording every question decided on this thread, its reals
/// named by `names`.
pub(crate) fn collect_start(names: &[String]) {
    COLLECT.with(|c| {
        *c.borrow_mut() = Some(Collector {
            names: names.to_vec(),
            context: String::new(),
            decided: Vec::new(),
        })
    });
}

/// Names the check that asks the questions from now on.
pub(crate) fn collect_context(context: &str) {
    COLLECT.with(|c| {
        if let Some(c) = c.borrow_mut().as_mut() {
            c.context = context.to_string();
        }
    });
}

/// Runs `f` with the reals of the questions it records named by `names`
/// (those past its end keep `x{i}`), the names before restored after.
pub(crate) fn with_names<T>(names: &[String], f: impl FnOnce() -> T) -> T {
    let before = COLLECT.with(|c| {
        c.borrow_mut()
            .as_mut()
            .map(|c| std::mem::replace(&mut c.names, names.to_vec()))
    });
    let out = f();
    if let Some(before) = before {
        COLLECT.with(|c| {
            if let Some(c) = c.borrow_mut().as_mut() {
                c.names = before;
            }
        });
    }
    out
}

/// Stops recording and returns what was recorded.
pub(crate) fn collect_take() -> Vec<Decided> {
    COLLECT.with(|c| c.borrow_mut().take().map(|c| c.decided).unwrap_or_default())
}

fn record(question: &Question, answer: Answer, certificate: Option<&Certificate>, why: &str) {
    COLLECT.with(|c| {
        if let Some(c) = c.borrow_mut().as_mut() {
            let mut q = question.clone();
            let certificate = certificate.cloned();
            for (i, v) in q.vars.iter_mut().enumerate() {
                match c.names.get(i) {
                    Some(n) => v.clone_from(n),
                    None => *v = format!("x{i}"),
                }
            }
            let context = if why.is_empty() {
                c.context.clone()
            } else {
                format!("{}: {why}", c.context)
            };
            c.decided.push(Decided {
                question: q,
                answer,
                certificate,
                context,
            });
        }
    });
}

/// The exact coefficients and right-hand side of `c`: the decimals the
/// model wrote where it kept them, else the doubles' exact values.
fn exact_of(c: &LinearConstraint) -> Option<(Vec<Rational>, Rational)> {
    c.exact()
}

fn xrow(a: &[Rational], b: &Rational, negate: bool, rel: Rel) -> XRow {
    let coeffs = a
        .iter()
        .enumerate()
        .filter(|(_, v)| !v.is_zero())
        .map(|(i, v)| (i, if negate { -v.clone() } else { v.clone() }))
        .collect();
    XRow {
        coeffs,
        rel,
        rhs: if negate { -b.clone() } else { b.clone() },
    }
}

/// The exact rows of literal `(c, value)`: a conjunction, or a
/// disjunction of two branches.
#[derive(Debug, Clone, PartialEq)]
enum Rows {
    /// Every row holds.
    All(Vec<XRow>),
    /// One of the two rows holds.
    Either([XRow; 2]),
}

/// The exact rows of literal `(c, value)`. `a·x == b` means
/// `|a·x - b| <= δ(b)` ([`eq_margin_exact`], `b` exact): true, the two
/// closed rows `a·x <= b + δ`, `a·x >= b - δ`; false, the branches
/// `a·x > b + δ` or `a·x < b - δ`. `None` when a coefficient is not
/// finite.
fn exact_rows_of(c: &LinearConstraint, value: bool) -> Option<Rows> {
    let (a, b) = exact_of(c)?;
    let one = |r| Some(Rows::All(vec![r]));
    match (c.cmp, value) {
        (Cmp::Le, true) | (Cmp::Gt, false) => one(xrow(&a, &b, false, Rel::Le)),
        (Cmp::Lt, true) | (Cmp::Ge, false) => one(xrow(&a, &b, false, Rel::Lt)),
        (Cmp::Ge, true) | (Cmp::Lt, false) => one(xrow(&a, &b, true, Rel::Le)),
        (Cmp::Gt, true) | (Cmp::Le, false) => one(xrow(&a, &b, true, Rel::Lt)),
        (Cmp::Eq, want) => {
            let d = eq_margin_exact(&b);
            let (hi, lo) = (&b + &d, &b - &d);
            Some(if want {
                Rows::All(vec![
                    xrow(&a, &hi, false, Rel::Le),
                    xrow(&a, &lo, true, Rel::Le),
                ])
            } else {
                Rows::Either([xrow(&a, &hi, true, Rel::Lt), xrow(&a, &lo, false, Rel::Lt)])
            })
        }
    }
}

/// Whether literal `(c, want)` holds at the rational point `x`, exactly
/// (`==` within `δ(b)`, as [`exact_rows_of`] reads it).
pub(crate) fn literal_holds_exactly(c: &LinearConstraint, want: bool, x: &[Rational]) -> bool {
    let Some((a, b)) = exact_of(c) else {
        return false;
    };
    x.len() == a.len() && crate::automaton::compare_exactly(&a, c.cmp, &b, x) == want
}

/// `a·x = b` exactly, as the two closed constraints `a·x <= b` and
/// `a·x >= b`: for equalities of the checks' own making (reset links, a
/// fixed point, a vanishing derivative). `Cmp::Eq` is the model's `==`,
/// the band `|a·x - b| <= δ(b)`.
pub(crate) fn exactly_equal(a: Vec<f64>, b: f64) -> [LinearConstraint; 2] {
    [
        LinearConstraint {
            a: a.clone(),
            cmp: Cmp::Le,
            b,
        },
        LinearConstraint { a, cmp: Cmp::Ge, b },
    ]
}

/// Whether the coordinates `ints` of `x` are integers.
pub(crate) fn integral_at(x: &[Rational], ints: &[usize]) -> bool {
    ints.iter()
        .all(|&i| x.get(i).is_some_and(|v| v.is_integer()))
}

/// `rows` with each pair `a·x <= b`, `-a·x <= -b` written as the one row
/// `a·x = b` (the same set). Reason: the float search then holds the point
/// on the hyperplane (an equality constraint), and the exact point is
/// projected onto it, instead of a slab of width zero found by margins.
fn merge_equalities(rows: Vec<XRow>) -> Vec<XRow> {
    merge_equalities_from(rows.into_iter().map(|r| (r, 0)).collect())
        .into_iter()
        .map(|(r, _)| r)
        .collect()
}

/// [`merge_equalities`] of rows tagged with the literal each came from; a
/// merged row keeps both tags.
fn merge_equalities_from(tagged: Vec<(XRow, usize)>) -> Vec<(XRow, Vec<usize>)> {
    let (rows, tags): (Vec<XRow>, Vec<usize>) = tagged.into_iter().unzip();
    let mut out: Vec<(XRow, Vec<usize>)> = Vec::with_capacity(rows.len());
    let mut used = vec![false; rows.len()];
    for i in 0..rows.len() {
        if used[i] {
            continue;
        }
        let r = &rows[i];
        let partner = (r.rel == Rel::Le && !r.coeffs.is_empty())
            .then(|| {
                (i + 1..rows.len()).find(|&j| {
                    !used[j]
                        && rows[j].rel == Rel::Le
                        && rows[j].rhs == -r.rhs.clone()
                        && rows[j].coeffs.len() == r.coeffs.len()
                        && rows[j]
                            .coeffs
                            .iter()
                            .zip(&r.coeffs)
                            .all(|((i, a), (k, b))| i == k && *a == -b.clone())
                })
            })
            .flatten();
        match partner {
            Some(j) => {
                used[j] = true;
                out.push((
                    XRow {
                        coeffs: r.coeffs.clone(),
                        rel: Rel::Eq,
                        rhs: r.rhs.clone(),
                    },
                    vec![tags[i], tags[j]],
                ));
            }
            None => out.push((r.clone(), vec![tags[i]])),
        }
    }
    out
}

/// The question of `rows` over `dim` reals, left unnamed: [`record`]
/// names them (`x{i}` past the names it was given), and nothing else
/// reads a name.
fn question(dim: usize, rows: Vec<XRow>) -> Question {
    Question {
        vars: vec![String::new(); dim],
        integer: vec![false; dim],
        rows,
    }
}

/// Decides the conjunction of `literals` (constraint, required truth value)
/// over `dim` reals; `hint` only orders the search.
pub(crate) fn decide(dim: usize, literals: &[(&LinearConstraint, bool)], hint: f64) -> LpResult {
    decide_exact(dim, literals, hint).result
}

/// [`decide`], with the rational point of a feasible answer.
pub(crate) fn decide_exact(
    dim: usize,
    literals: &[(&LinearConstraint, bool)],
    hint: f64,
) -> Decision {
    let undecided = |why: String| Decision {
        result: LpResult::Undecided(why),
        point: None,
        core: None,
    };
    let mut fixed = Vec::new();
    let mut splits = Vec::new();
    for (l, &(c, v)) in literals.iter().enumerate() {
        if c.a.len() != dim {
            return undecided(format!(
                "a constraint over {} reals in a question over {dim}",
                c.a.len()
            ));
        }
        match exact_rows_of(c, v) {
            Some(Rows::All(r)) => fixed.extend(r.into_iter().map(|r| (r, l))),
            Some(Rows::Either(branches)) => splits.push(branches),
            None => return undecided("a coefficient is not finite".into()),
        }
    }
    // 2^k branches for k negated equalities; beyond 16 the rest are left
    // out of the questions (a subset with no point proves the whole has
    // none), and a point found is checked against them.
    // Each row's literals, to name an infeasible answer's core.
    let (fixed, origin): (Vec<XRow>, Vec<Vec<usize>>) =
        merge_equalities_from(fixed).into_iter().unzip();
    let k = splits.len().min(16);
    let mut why_undecided = None;
    let mut core = None;
    for pick in 0u32..(1u32 << k) {
        let mut rows = fixed.clone();
        for (i, branches) in splits.iter().enumerate().take(k) {
            rows.push(branches[((pick >> i) & 1) as usize].clone());
        }
        let q = question(dim, rows);
        let (answer, cert, why) = decide_question(&q, hint);
        record(&q, answer, cert.as_ref(), &why);
        match (answer, cert) {
            (Answer::Sat, Some(Certificate::Point(x))) => {
                // With every negated equality branched on, the question's
                // rows are the literals exactly, and the checked point holds
                // them; otherwise the literals left out are checked here.
                if k == splits.len()
                    || literals
                        .iter()
                        .all(|&(c, v)| literal_holds_exactly(c, v, &x))
                {
                    return Decision {
                        result: LpResult::Feasible(x.iter().map(f64_of_rational).collect()),
                        point: Some(x),
                        core: None,
                    };
                }
                why_undecided =
                    Some("a point was found for the first 16 negated equalities only".into());
            }
            (Answer::Unsat, Some(Certificate::Farkas { multipliers })) if splits.is_empty() => {
                // One question: each row with a nonzero multiplier names
                // the literals it came from.
                let mut named: Vec<usize> = multipliers
                    .iter()
                    .zip(&origin)
                    .filter(|(y, _)| !y.is_zero())
                    .flat_map(|(_, o)| o.iter().copied())
                    .collect();
                named.sort_unstable();
                named.dedup();
                core = Some(named);
            }
            (Answer::Unsat, _) => {}
            _ => why_undecided = Some(why),
        }
    }
    match why_undecided {
        Some(why) => undecided(why),
        None => Decision {
            result: LpResult::Infeasible,
            point: None,
            core,
        },
    }
}

/// A rational point near the double point `p` at which every literal
/// holds exactly (`p`, or its exact projection onto the closed literals
/// active there), the coordinates `ints` integers: those at an integer in
/// `p` are held there by the projection, and the point is returned only
/// when every one of them is an integer.
pub(crate) fn exact_point_near_in(
    literals: &[(&LinearConstraint, bool)],
    p: &[f64],
    ints: &[usize],
) -> Option<Vec<Rational>> {
    let mut rows = Vec::new();
    for &(c, v) in literals {
        if c.a.len() != p.len() {
            return None;
        }
        if let Rows::All(r) = exact_rows_of(c, v)? {
            rows.extend(r);
        }
    }
    for &i in ints {
        let v = *p.get(i)?;
        if v.fract() == 0.0 {
            rows.push(XRow {
                coeffs: vec![(i, Rational::one())],
                rel: Rel::Eq,
                rhs: rational_of_f64(v)?,
            });
        }
    }
    let q = question(p.len(), merge_equalities(rows));
    let x = point_near(&q, p)?;
    (integral_at(&x, ints)
        && literals
            .iter()
            .all(|&(c, v)| literal_holds_exactly(c, v, &x)))
    .then_some(x)
}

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
fn decide_question(q: &Question, hint: f64) -> (Answer, Option<Certificate>, String) {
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
pub(super) fn decide_by_search(q: &Question, hint: f64) -> (Answer, Option<Certificate>, String) {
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
fn point_near(q: &Question, p: &[f64]) -> Option<Vec<Rational>> {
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

    fn exactly(r: Decision) -> Vec<Rational> {
        match r.point {
            Some(x) => x,
            None => panic!("expected an exact point, got {:?}", r.result),
        }
    }

    #[test]
    fn a_strict_region_thinner_than_the_hint_has_a_checked_point() {
        // 0 < x < 5e-8: not empty, however thin.
        let pos = c(vec![1.0], Cmp::Gt, 0.0);
        let thin = c(vec![1.0], Cmp::Lt, 5e-8);
        let lits = [(&pos, true), (&thin, true)];
        let x = exactly(decide_exact(1, &lits, 1e-7));
        assert!(
            lits.iter().all(|&(c, v)| literal_holds_exactly(c, v, &x)),
            "{x:?}"
        );
    }

    #[test]
    fn touching_and_apart_sets_are_refuted_by_multipliers() {
        collect_start(&["x".to_string()]);
        collect_context("test");
        let pos = c(vec![1.0], Cmp::Gt, 0.0);
        let nonpos = c(vec![1.0], Cmp::Le, 0.0);
        assert_eq!(
            decide(1, &[(&pos, true), (&nonpos, true)], 1e-7),
            LpResult::Infeasible
        );
        // 3x >= 1 and x <= fl(1/3): fl(1/3) < 1/3, so no point, although
        // 3 * fl(1/3) rounds to 1 in doubles.
        let three = c(vec![3.0], Cmp::Ge, 1.0);
        let third = c(vec![1.0], Cmp::Le, 1.0 / 3.0);
        assert!(three.holds(&[1.0 / 3.0]) && third.holds(&[1.0 / 3.0]));
        assert_eq!(
            decide(1, &[(&three, true), (&third, true)], 1e-7),
            LpResult::Infeasible
        );
        let asked = collect_take();
        assert_eq!(asked.len(), 2);
        for d in &asked {
            assert_eq!(d.answer, Answer::Unsat);
            let cert = d.certificate.as_ref().expect("a certificate");
            assert_eq!(certificate::check(&d.question, cert), Ok(Answer::Unsat));
            assert_eq!(d.question.vars, vec!["x".to_string()]);
        }
    }

    #[test]
    fn a_face_point_is_exact_in_rationals() {
        // x + y >= 1, x <= 1/3 as a double... with x = y/2: the point
        // (1/3, 2/3) in exact arithmetic; the doubles nearest miss it.
        // (`==` is a band; `<=` with `>=` is the exact line.)
        let sum = c(vec![1.0, 1.0], Cmp::Ge, 1.0);
        let half = c(vec![2.0, -1.0], Cmp::Le, 0.0);
        let half2 = c(vec![2.0, -1.0], Cmp::Ge, 0.0);
        let lo = c(vec![1.0, 1.0], Cmp::Le, 1.0);
        let lits = [(&sum, true), (&half, true), (&half2, true), (&lo, true)];
        let x = exactly(decide_exact(2, &lits, 1e-7));
        let third = Rational::new(1.into(), 3.into());
        assert_eq!(
            x,
            vec![third.clone(), &third * Rational::from_integer(2.into())]
        );
    }

    #[test]
    fn a_thin_equality_gap_is_found_and_a_closed_one_refuted() {
        // x == 5e-8 negated, with 0 <= x <= 5e-8: x in [0, 5e-8).
        let eq = c(vec![1.0], Cmp::Eq, 5e-8);
        let lo = c(vec![1.0], Cmp::Ge, 0.0);
        let hi = c(vec![1.0], Cmp::Le, 5e-8);
        let x = exactly(decide_exact(
            1,
            &[(&eq, false), (&lo, true), (&hi, true)],
            1e-7,
        ));
        assert!(literal_holds_exactly(&eq, false, &x));
        // 5e-8 <= x <= 5e-8 and x != 5e-8: empty.
        let ge = c(vec![1.0], Cmp::Ge, 5e-8);
        assert_eq!(
            decide(1, &[(&eq, false), (&ge, true), (&hi, true)], 1e-7),
            LpResult::Infeasible
        );
    }

    #[test]
    fn multipliers_ignore_the_small_duals_of_inactive_rows() {
        let a = c(vec![1.0, 0.0], Cmp::Le, 2.0);
        let b = c(vec![1.0, 0.0], Cmp::Ge, 1.0);
        let d = c(vec![1.0, 0.0], Cmp::Lt, 1.0);
        assert_eq!(
            decide(2, &[(&a, true), (&b, true), (&d, true)], 1e-7),
            LpResult::Infeasible
        );
    }

    fn q(s: &str) -> Rational {
        crate::certificate::parse_rational(s).unwrap()
    }

    #[test]
    fn an_equality_is_the_band_of_its_margin_exactly() {
        // x == 3: δ(3) = 4/10^9, so 3 + δ is in and 3 + 2δ out, exactly.
        let eq = c(vec![1.0], Cmp::Eq, 3.0);
        let at = |s: &str| literal_holds_exactly(&eq, true, &[q(s)]);
        assert!(at("3"));
        assert!(at("3000000004/1000000000"));
        assert!(at("2999999996/1000000000"));
        assert!(!at("3000000008/1000000000"));
        assert!(!at("2999999992/1000000000"));
        // Just past the band's edge, by far less than a double can show.
        assert!(!at(
            "3000000004000000000000000000001/1000000000000000000000000000000"
        ));
        // The false literal is the complement, edges excluded.
        assert!(!literal_holds_exactly(
            &eq,
            false,
            &[q("3000000004/1000000000")]
        ));
        assert!(literal_holds_exactly(
            &eq,
            false,
            &[q("3000000008/1000000000")]
        ));
    }

    #[test]
    fn the_band_decides_questions_at_its_edge() {
        // x == 0 holds on [-1e-9, 1e-9], 1e-9 the decimal; a constant is the
        // decimal written (fl(1e-9) is read back as 1e-9), so the band's
        // edge is closed and the next double up is past it.
        let eq = c(vec![1.0], Cmp::Eq, 0.0);
        let tiny = c(vec![1.0], Cmp::Gt, 1e-10);
        let x = exactly(decide_exact(1, &[(&eq, true), (&tiny, true)], 1e-7));
        assert!(literal_holds_exactly(&eq, true, &x) && x[0] > q("1/10000000000"));
        let edge = c(vec![1.0], Cmp::Ge, 1e-9);
        let x = exactly(decide_exact(1, &[(&eq, true), (&edge, true)], 1e-7));
        assert_eq!(x, vec![q("1/1000000000")]);
        let past = c(vec![1.0], Cmp::Ge, 1e-9f64.next_up());
        assert_eq!(
            decide(1, &[(&eq, true), (&past, true)], 1e-7),
            LpResult::Infeasible
        );
        let open_edge = c(vec![1.0], Cmp::Gt, 1e-9);
        assert_eq!(
            decide(1, &[(&eq, true), (&open_edge, true)], 1e-7),
            LpResult::Infeasible
        );
        // !(x == 0) with 0 <= x <= hi: the strip (1e-9, hi] is empty at
        // hi = 1e-9 and has a point at the next double up, some 2e-25 wide.
        let lo = c(vec![1.0], Cmp::Ge, 0.0);
        let hi = c(vec![1.0], Cmp::Le, 1e-9);
        assert_eq!(
            decide(1, &[(&eq, false), (&lo, true), (&hi, true)], 1e-7),
            LpResult::Infeasible
        );
        let hi = c(vec![1.0], Cmp::Le, 1e-9f64.next_up());
        let x = exactly(decide_exact(
            1,
            &[(&eq, false), (&lo, true), (&hi, true)],
            1e-7,
        ));
        assert!(literal_holds_exactly(&eq, false, &x) && literal_holds_exactly(&hi, true, &x));
    }

    #[test]
    fn the_band_rows_are_what_the_question_records() {
        // Every recorded question carries the band as two closed rows with
        // exact constants, and its certificate checks.
        collect_start(&["x".to_string()]);
        collect_context("test");
        let eq = c(vec![2.0], Cmp::Eq, 1.0);
        let big = c(vec![1.0], Cmp::Gt, 0.6);
        assert_eq!(
            decide(1, &[(&eq, true), (&big, true)], 1e-7),
            LpResult::Infeasible
        );
        let asked = collect_take();
        assert_eq!(asked.len(), 1);
        let rows = &asked[0].question.rows;
        let d = q("2/1000000000");
        assert!(
            rows.iter()
                .any(|r| r.rel == Rel::Le && r.coeffs == vec![(0, q("2"))] && r.rhs == q("1") + &d)
        );
        assert!(rows.iter().any(|r| r.rel == Rel::Le
            && r.coeffs == vec![(0, q("-2"))]
            && r.rhs == -(q("1") - &d)));
        let cert = asked[0].certificate.as_ref().expect("a certificate");
        assert_eq!(
            certificate::check(&asked[0].question, cert),
            Ok(Answer::Unsat)
        );
    }

    #[test]
    fn an_integral_point_is_held_by_the_projection() {
        // 3 n + x >= 1 with n integral at 0 in the float point: the
        // projection moves x, never n.
        let row = c(vec![3.0, 1.0], Cmp::Ge, 1.0);
        let x = exact_point_near_in(&[(&row, true)], &[0.0, 1.0f64.next_down()], &[0]).unwrap();
        assert_eq!(x[0], q("0"));
        assert!(literal_holds_exactly(&row, true, &x));
        // A coordinate that must be an integer but is not: no point.
        assert!(exact_point_near_in(&[(&row, true)], &[0.5, 0.0], &[0]).is_none());
    }

    #[test]
    fn a_pair_of_opposite_closed_rows_is_one_equality() {
        // x + y <= 1 with x + y >= 1 is the row x + y = 1; a band is not.
        collect_start(&["x".to_string(), "y".to_string()]);
        collect_context("test");
        let [le, ge] = exactly_equal(vec![1.0, 1.0], 1.0);
        let x = exactly(decide_exact(2, &[(&le, true), (&ge, true)], 1e-7));
        assert_eq!(&x[0] + &x[1], q("1"));
        let band = c(vec![1.0, 1.0], Cmp::Eq, 1.0);
        let _ = decide(2, &[(&band, true)], 1e-7);
        let asked = collect_take();
        assert_eq!(asked.len(), 2);
        assert_eq!(asked[0].question.rows.len(), 1);
        assert_eq!(asked[0].question.rows[0].rel, Rel::Eq);
        assert_eq!(asked[1].question.rows.len(), 2);
        assert!(asked[1].question.rows.iter().all(|r| r.rel == Rel::Le));
    }
}
