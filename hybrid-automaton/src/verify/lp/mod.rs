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

mod collect;
mod search;
#[cfg(test)]
mod tests;

use crate::automaton::{Cmp, LinearConstraint, eq_margin_exact};
use crate::certificate::{
    Answer, Certificate, Question, Rational, Rel, Row as XRow, f64_of_rational, rational_of_f64,
};
use collect::record;
pub(crate) use collect::{collect_context, collect_start, collect_take, with_names};
use num_traits::{One, Zero};
// Reached from the simplex tests, which compare it with the exact simplex.
#[cfg(test)]
pub(super) use search::decide_by_search;
use search::{decide_question, point_near};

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
