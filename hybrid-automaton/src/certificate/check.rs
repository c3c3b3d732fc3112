//! The checker: an answer is accepted only when its certificate holds in
//! exact rational arithmetic. Nothing here uses a floating-point number.

use super::{Answer, Certificate, Question, Rational, Rel, compare_dot};
use num_traits::{Signed, Zero};

/// Why a certificate was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckError {
    /// The question itself is malformed.
    #[error("malformed question: {0}")]
    Malformed(String),
    /// The certificate has the wrong number of entries.
    #[error("the certificate has {got} entries where the question needs {want}")]
    Length {
        /// Entries given.
        got: usize,
        /// Entries needed (variables for a point, rows for multipliers).
        want: usize,
    },
    /// A point misses a row.
    #[error("the point misses row {row}")]
    RowMissed {
        /// Index of the row.
        row: usize,
    },
    /// A point gives a fractional value to an integer variable.
    #[error("the point gives variable {var} a fractional value")]
    NotInteger {
        /// Index of the variable.
        var: usize,
    },
    /// A multiplier of an inequality row is negative.
    #[error("multiplier {row} is negative on an inequality row")]
    NegativeMultiplier {
        /// Index of the row.
        row: usize,
    },
    /// `yᵀA` is not zero.
    #[error("the multipliers do not cancel variable {var}")]
    NotCancelled {
        /// Index of the variable whose column sum is non-zero.
        var: usize,
    },
    /// `yᵀb` is positive, or zero with no strict row used.
    #[error("the combination of the rows is not a contradiction (yᵀb = {0})")]
    NoContradiction(String),
}

/// Checks `certificate` against `question` exactly: `Ok(Answer::Sat)` for
/// a point at which every row holds, `Ok(Answer::Unsat)` for Farkas or
/// Motzkin multipliers, an error naming what fails otherwise.
pub fn check(question: &Question, certificate: &Certificate) -> Result<Answer, CheckError> {
    well_formed(question)?;
    match certificate {
        Certificate::Point(x) => check_point(question, x),
        Certificate::Farkas { multipliers } => check_farkas(question, multipliers),
    }
}

fn well_formed(q: &Question) -> Result<(), CheckError> {
    if q.integer.len() != q.vars.len() {
        return Err(CheckError::Malformed(format!(
            "{} integer flags for {} variables",
            q.integer.len(),
            q.vars.len()
        )));
    }
    for (i, row) in q.rows.iter().enumerate() {
        let mut seen = vec![false; q.vars.len()];
        for (v, _) in &row.coeffs {
            if *v >= q.vars.len() {
                return Err(CheckError::Malformed(format!(
                    "row {i} names variable {v} of {}",
                    q.vars.len()
                )));
            }
            if std::mem::replace(&mut seen[*v], true) {
                return Err(CheckError::Malformed(format!(
                    "row {i} names variable {v} twice"
                )));
            }
        }
    }
    Ok(())
}

fn check_point(q: &Question, x: &[Rational]) -> Result<Answer, CheckError> {
    if x.len() != q.vars.len() {
        return Err(CheckError::Length {
            got: x.len(),
            want: q.vars.len(),
        });
    }
    for (var, (v, &int)) in x.iter().zip(&q.integer).enumerate() {
        if int && !v.is_integer() {
            return Err(CheckError::NotInteger { var });
        }
    }
    for (i, row) in q.rows.iter().enumerate() {
        let lhs = compare_dot(row.coeffs.iter().map(|(v, c)| (c, &x[*v])), &row.rhs);
        let holds = match row.rel {
            Rel::Le => lhs.is_le(),
            Rel::Lt => lhs.is_lt(),
            Rel::Eq => lhs.is_eq(),
        };
        if !holds {
            return Err(CheckError::RowMissed { row: i });
        }
    }
    Ok(Answer::Sat)
}

fn check_farkas(q: &Question, y: &[Rational]) -> Result<Answer, CheckError> {
    if y.len() != q.rows.len() {
        return Err(CheckError::Length {
            got: y.len(),
            want: q.rows.len(),
        });
    }
    // Each column of yᵀA and yᵀb as sums of products, compared with 0.
    let mut column: Vec<Vec<(&Rational, &Rational)>> = vec![Vec::new(); q.vars.len()];
    let mut strict_used = false;
    for (i, (row, yi)) in q.rows.iter().zip(y).enumerate() {
        if row.rel != Rel::Eq && yi.is_negative() {
            return Err(CheckError::NegativeMultiplier { row: i });
        }
        if row.rel == Rel::Lt && yi.is_positive() {
            strict_used = true;
        }
        for (v, c) in &row.coeffs {
            column[*v].push((yi, c));
        }
    }
    let zero = Rational::zero();
    if let Some(var) = column
        .into_iter()
        .position(|terms| compare_dot(terms, &zero).is_ne())
    {
        return Err(CheckError::NotCancelled { var });
    }
    let yb = compare_dot(y.iter().zip(q.rows.iter().map(|r| &r.rhs)), &zero);
    if yb.is_lt() || (yb.is_eq() && strict_used) {
        Ok(Answer::Unsat)
    } else {
        let value: Rational = y.iter().zip(&q.rows).map(|(y, r)| y * &r.rhs).sum();
        Err(CheckError::NoContradiction(value.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Row, parse_rational};
    use super::*;

    fn r(s: &str) -> Rational {
        parse_rational(s).unwrap()
    }

    fn row(coeffs: &[(usize, &str)], rel: Rel, rhs: &str) -> Row {
        Row {
            coeffs: coeffs.iter().map(|&(i, c)| (i, r(c))).collect(),
            rel,
            rhs: r(rhs),
        }
    }

    fn q(n: usize, rows: Vec<Row>) -> Question {
        Question {
            vars: (0..n).map(|i| format!("x{i}")).collect(),
            integer: vec![false; n],
            rows,
        }
    }

    fn point(v: &[&str]) -> Certificate {
        Certificate::Point(v.iter().map(|s| r(s)).collect())
    }

    fn farkas(v: &[&str]) -> Certificate {
        Certificate::Farkas {
            multipliers: v.iter().map(|s| r(s)).collect(),
        }
    }

    #[test]
    fn sums_over_one_denominator_compare_exactly() {
        use std::cmp::Ordering;
        let (third, three, one) = (r("1/3"), r("3"), r("1"));
        assert_eq!(compare_dot([(&third, &three)], &one), Ordering::Equal);
        // 1/2 * 1/3 - 1/6 * 1 = 0 < 1e-30; a zero term is skipped.
        let (half, sixth, m1, zero, tiny) = (r("1/2"), r("1/6"), r("-1"), r("0"), r("1e-30"));
        let terms = [(&half, &third), (&sixth, &m1), (&zero, &three)];
        assert_eq!(compare_dot(terms, &tiny), Ordering::Less);
        assert_eq!(compare_dot(terms, &zero), Ordering::Equal);
        assert_eq!(compare_dot(terms, &-tiny.clone()), Ordering::Greater);
    }

    #[test]
    fn a_point_in_a_thin_strict_region_checks_and_its_boundary_does_not() {
        // 0 < x < 5e-8.
        let thin = q(
            1,
            vec![
                row(&[(0, "-1")], Rel::Lt, "0"),
                row(&[(0, "1")], Rel::Lt, "5e-8"),
            ],
        );
        assert_eq!(check(&thin, &point(&["1/40000000"])), Ok(Answer::Sat));
        assert_eq!(
            check(&thin, &point(&["5e-8"])),
            Err(CheckError::RowMissed { row: 1 })
        );
        assert_eq!(
            check(&thin, &point(&["0"])),
            Err(CheckError::RowMissed { row: 0 })
        );
        assert!(matches!(
            check(&thin, &point(&[])),
            Err(CheckError::Length { .. })
        ));
    }

    #[test]
    fn the_thirds_face_point_needs_exact_thirds() {
        // x + y >= 1 as -x - y <= -1, with x = 1/3, y = 2/3.
        let face = q(2, vec![row(&[(0, "-1"), (1, "-1")], Rel::Le, "-1")]);
        assert_eq!(check(&face, &point(&["1/3", "2/3"])), Ok(Answer::Sat));
        // The doubles nearest 1/3 and 2/3 miss it by 2^-54.
        let x = super::super::rational_of_f64(1.0 / 3.0).unwrap();
        let y = super::super::rational_of_f64(2.0 / 3.0).unwrap();
        assert_eq!(
            check(&face, &Certificate::Point(vec![x, y])),
            Err(CheckError::RowMissed { row: 0 })
        );
    }

    #[test]
    fn integers_must_be_integral() {
        let mut one = q(1, vec![row(&[(0, "2")], Rel::Eq, "1")]);
        assert_eq!(check(&one, &point(&["1/2"])), Ok(Answer::Sat));
        one.integer = vec![true];
        assert_eq!(
            check(&one, &point(&["1/2"])),
            Err(CheckError::NotInteger { var: 0 })
        );
    }

    #[test]
    fn farkas_and_motzkin_multipliers() {
        // x <= 0 and x >= 1: y = (1, 1) gives 0 <= -1.
        let apart = q(
            1,
            vec![
                row(&[(0, "1")], Rel::Le, "0"),
                row(&[(0, "-1")], Rel::Le, "-1"),
            ],
        );
        assert_eq!(check(&apart, &farkas(&["1", "1"])), Ok(Answer::Unsat));
        // x <= 0 and x > 0: y = (1, 1) gives 0 < 0, using the strict row.
        let touch = q(
            1,
            vec![
                row(&[(0, "1")], Rel::Le, "0"),
                row(&[(0, "-1")], Rel::Lt, "0"),
            ],
        );
        assert_eq!(check(&touch, &farkas(&["1", "1"])), Ok(Answer::Unsat));
        // x <= 0 and x >= 0 has the point 0: the same multipliers prove nothing.
        let closed = q(
            1,
            vec![
                row(&[(0, "1")], Rel::Le, "0"),
                row(&[(0, "-1")], Rel::Le, "0"),
            ],
        );
        assert!(matches!(
            check(&closed, &farkas(&["1", "1"])),
            Err(CheckError::NoContradiction(_))
        ));
        // 3x >= 1 and x <= fl(1/3): disjoint, since fl(1/3) < 1/3.
        let third = super::super::rational_of_f64(1.0 / 3.0).unwrap();
        let mut thirds = q(
            1,
            vec![
                row(&[(0, "-3")], Rel::Le, "-1"),
                row(&[(0, "1")], Rel::Le, "0"),
            ],
        );
        thirds.rows[1].rhs = third;
        assert_eq!(check(&thirds, &farkas(&["1", "3"])), Ok(Answer::Unsat));
        // An equality row takes a multiplier of either sign.
        let eq = q(
            1,
            vec![
                row(&[(0, "1")], Rel::Eq, "2"),
                row(&[(0, "1")], Rel::Le, "1"),
            ],
        );
        assert_eq!(check(&eq, &farkas(&["-1", "1"])), Ok(Answer::Unsat));
    }

    #[test]
    fn wrong_multipliers_are_refused() {
        let apart = q(
            1,
            vec![
                row(&[(0, "1")], Rel::Le, "0"),
                row(&[(0, "-1")], Rel::Le, "-1"),
            ],
        );
        assert_eq!(
            check(&apart, &farkas(&["1", "2"])),
            Err(CheckError::NotCancelled { var: 0 })
        );
        assert_eq!(
            check(&apart, &farkas(&["-1", "-1"])),
            Err(CheckError::NegativeMultiplier { row: 0 })
        );
        assert!(matches!(
            check(&apart, &farkas(&["0", "0"])),
            Err(CheckError::NoContradiction(_))
        ));
        assert!(matches!(
            check(&apart, &farkas(&["1"])),
            Err(CheckError::Length { .. })
        ));
        // A multiplier claimed on a strict row that is not used.
        let thin = q(
            1,
            vec![
                row(&[(0, "-1")], Rel::Lt, "0"),
                row(&[(0, "1")], Rel::Lt, "5e-8"),
            ],
        );
        assert!(matches!(
            check(&thin, &farkas(&["1", "1"])),
            Err(CheckError::NoContradiction(_))
        ));
    }

    #[test]
    fn malformed_questions_are_refused() {
        let bad = q(1, vec![row(&[(1, "1")], Rel::Le, "0")]);
        assert!(matches!(
            check(&bad, &point(&["0"])),
            Err(CheckError::Malformed(_))
        ));
        let twice = q(1, vec![row(&[(0, "1"), (0, "1")], Rel::Le, "0")]);
        assert!(matches!(
            check(&twice, &farkas(&["1"])),
            Err(CheckError::Malformed(_))
        ));
    }
}
