//! Tests of the exact simplex.

use super::*;
use crate::certificate::Row;

fn q(v: i64) -> Rational {
    Rational::from_integer(v.into())
}

fn frac(a: i64, b: i64) -> Rational {
    Rational::new(a.into(), b.into())
}

fn row(coeffs: &[(usize, Rational)], rel: Rel, rhs: Rational) -> Row {
    Row {
        coeffs: coeffs.to_vec(),
        rel,
        rhs,
    }
}

fn question(n: usize, rows: Vec<Row>) -> Question {
    Question {
        vars: (0..n).map(|i| format!("x{i}")).collect(),
        integer: vec![false; n],
        rows,
    }
}

#[test]
fn a_box_has_a_point_and_its_complement_has_none() {
    // 1 <= x <= 2, -3 <= y <= -1: a point (the origin is outside).
    let rows = vec![
        row(&[(0, q(1))], Rel::Le, q(2)),
        row(&[(0, q(-1))], Rel::Le, q(-1)),
        row(&[(1, q(1))], Rel::Le, q(-1)),
        row(&[(1, q(-1))], Rel::Le, q(3)),
    ];
    let (a, c) = decide(&question(2, rows)).unwrap();
    assert_eq!(a, Answer::Sat);
    assert!(matches!(c, Certificate::Point(_)));
    // x <= 1 and x >= 2: multipliers.
    let rows = vec![
        row(&[(0, q(1))], Rel::Le, q(1)),
        row(&[(0, q(-1))], Rel::Le, q(-2)),
    ];
    let (a, c) = decide(&question(1, rows)).unwrap();
    assert_eq!(a, Answer::Unsat);
    assert_eq!(
        c,
        Certificate::Farkas {
            multipliers: vec![q(1), q(1)]
        }
    );
}

#[test]
fn strict_rows_that_only_touch_have_no_point() {
    // x < 0 and x >= 0: Motzkin (yᵀb = 0, y > 0 on the strict row).
    let rows = vec![
        row(&[(0, q(1))], Rel::Lt, q(0)),
        row(&[(0, q(-1))], Rel::Le, q(0)),
    ];
    assert_eq!(decide(&question(1, rows)).unwrap().0, Answer::Unsat);
    // x > 0 and x < 5e-8: a point of that width.
    let rows = vec![
        row(&[(0, q(-1))], Rel::Lt, q(0)),
        row(&[(0, q(1))], Rel::Lt, frac(5, 100_000_000)),
    ];
    let (a, c) = decide(&question(1, rows)).unwrap();
    assert_eq!(a, Answer::Sat);
    let Certificate::Point(x) = c else {
        panic!("a point")
    };
    assert!(x[0] > q(0) && x[0] < frac(5, 100_000_000));
}

#[test]
fn thirds_are_exact() {
    // 3x >= 1 and x <= 1/3: the single point 1/3; with x < 1/3, none.
    let ge = row(&[(0, q(-3))], Rel::Le, q(-1));
    let (a, c) = decide(&question(
        1,
        vec![ge.clone(), row(&[(0, q(1))], Rel::Le, frac(1, 3))],
    ))
    .unwrap();
    assert_eq!((a, c), (Answer::Sat, Certificate::Point(vec![frac(1, 3)])));
    let lt = row(&[(0, q(1))], Rel::Lt, frac(1, 3));
    assert_eq!(decide(&question(1, vec![ge, lt])).unwrap().0, Answer::Unsat);
}

#[test]
fn equalities_and_constant_rows() {
    // x + y = 1, x - y = 0: (1/2, 1/2); with 0 <= -1 added: none.
    let mut rows = vec![
        row(&[(0, q(1)), (1, q(1))], Rel::Eq, q(1)),
        row(&[(0, q(1)), (1, q(-1))], Rel::Eq, q(0)),
    ];
    let (a, c) = decide(&question(2, rows.clone())).unwrap();
    assert_eq!(
        (a, c),
        (
            Answer::Sat,
            Certificate::Point(vec![frac(1, 2), frac(1, 2)])
        )
    );
    rows.push(row(&[], Rel::Le, q(-1)));
    assert_eq!(decide(&question(2, rows)).unwrap().0, Answer::Unsat);
}

#[test]
fn what_overflows_i64_is_solved_in_i128() {
    // Three equalities of six-digit coefficients: all three reals are
    // pivoted in, and the products of 2x2 minors pass 2^63 (those of
    // 3x3 minors stay below 2^127).
    let (a, b, c) = (q(100_003), q(99_991), q(99_989));
    let rows = vec![
        row(
            &[(0, a.clone()), (1, b.clone()), (2, c.clone())],
            Rel::Eq,
            q(100_000),
        ),
        row(
            &[(0, b.clone()), (1, c.clone()), (2, a.clone())],
            Rel::Eq,
            q(99_999),
        ),
        row(
            &[(0, c.clone()), (1, a.clone()), (2, b.clone())],
            Rel::Eq,
            q(-99_998),
        ),
    ];
    let qq = question(3, rows);
    let mut body = Vec::new();
    for r in &qq.rows {
        let (a, b, _) = integral(&r.coeffs, &r.rhs).unwrap();
        for sign in [1i128, -1] {
            body.push(Body {
                a: a.iter().map(|&(j, v)| (j, v * sign)).collect(),
                b: b * sign,
                strict: false,
                half: true,
            });
        }
    }
    let weights = vec![0; body.len()];
    assert!(
        run::<i64>(3, &body, &weights).is_none(),
        "i64 should overflow"
    );
    assert!(matches!(
        run::<i128>(3, &body, &weights),
        Some(Outcome::Face(..))
    ));
    let (answer, _) = decide(&qq).unwrap();
    assert_eq!(answer, Answer::Sat);
}

#[test]
fn a_coefficient_past_i128_is_left_to_the_caller() {
    let big = Rational::from_integer(BigInt::from(1u8) << 130);
    let rows = vec![row(&[(0, big)], Rel::Le, q(1))];
    assert!(decide(&question(1, rows)).is_none());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(400))]
    /// Every small question is decided here (not left to the float
    /// search), and the answer agrees with the float search's where
    /// that one decides too.
    #[test]
    fn small_questions_are_decided(
        n in 1usize..5,
        rows in proptest::collection::vec(
            (proptest::collection::vec(-4i64..=4, 4), 0u8..3, -6i64..=6),
            1..12,
        ),
    ) {
        let rows: Vec<Row> = rows
            .into_iter()
            .map(|(a, rel, b)| Row {
                coeffs: a
                    .into_iter()
                    .take(n)
                    .enumerate()
                    .filter(|(_, v)| *v != 0)
                    .map(|(j, v)| (j, q(v)))
                    .collect(),
                rel: [Rel::Le, Rel::Lt, Rel::Eq][usize::from(rel)],
                rhs: q(b),
            })
            .collect();
        let question = question(n, rows);
        let decided = decide(&question);
        proptest::prop_assert!(decided.is_some(), "left undecided: {question:?}");
        let (answer, _) = decided.unwrap();
        let (float, _, _) = super::super::lp::decide_by_search(&question, 1e-7);
        if float != Answer::Unknown {
            proptest::prop_assert_eq!(answer, float);
        }
    }
}
