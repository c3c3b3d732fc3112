//! Tests of the exact decisions: halfplanes, equality bands, multipliers and exact points.

use super::*;
use crate::certificate;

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
    assert!(
        rows.iter()
            .any(|r| r.rel == Rel::Le && r.coeffs == vec![(0, q("-2"))] && r.rhs == -(q("1") - &d))
    );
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
