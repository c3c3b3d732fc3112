//! Witness points: named, re-checked in exact arithmetic, and made exact
//! where rounding alone kept them off their set.
//!
//! An LP solver returns a point that satisfies its constraints only up to
//! its own accuracy: on a face of lower dimension (the segment where two
//! closed half-spaces meet) it is often just outside one of them, and the
//! doubles nearest a rational face point (`x + y >= 1` at thirds) miss it.
//! [`make_exact`] takes the point as the rational it is and, where it
//! misses, projects it exactly onto the closed literals active there; a
//! witness is exact only when every literal holds at that rational point
//! in exact arithmetic. What still fails is reported with its largest
//! violation, never printed as exact.

use crate::automaton::{Cmp, LinearConstraint};
use crate::certificate::{Rational, f64_of_rational, rational_of_f64};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::fmt;

/// A point of the state's reals, with the model's variable names, in the
/// order of the state. Serialised as a JSON object keyed by name; printed
/// `x = -100, t = 120` (each value in Rust's shortest round-trip form, so
/// that the printed number is the evaluated one).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Point {
    /// `(name, value)` per real, in the order of the state.
    pub coordinates: Vec<(String, f64)>,
}

impl Point {
    /// The point `values` named by `names` (`x{i}` past the end of `names`).
    pub fn new(names: &[String], values: &[f64]) -> Point {
        Point {
            coordinates: values
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let n = names.get(i).cloned().unwrap_or_else(|| format!("x{i}"));
                    (n, v)
                })
                .collect(),
        }
    }

    /// The values, in the order of the state.
    pub fn values(&self) -> Vec<f64> {
        self.coordinates.iter().map(|c| c.1).collect()
    }

    /// The value of variable `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.coordinates.iter().find(|c| c.0 == name).map(|c| c.1)
    }
}

impl fmt::Display for Point {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (n, v)) in self.coordinates.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{n} = {v}")?;
        }
        Ok(())
    }
}

impl Serialize for Point {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.coordinates.len()))?;
        for (n, v) in &self.coordinates {
            m.serialize_entry(n, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Point {
    /// Reads an object keyed by name (in the key order of the map read).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let m = BTreeMap::<String, f64>::deserialize(d)?;
        Ok(Point {
            coordinates: m.into_iter().collect(),
        })
    }
}

/// By how much a witness misses the constraints it claims.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// The constraint missed by most, as the model prints it (negated
    /// literals with `!`).
    pub constraint: String,
    /// Its distance from being satisfied (`|a·x - b| / ‖a‖`, Euclidean, in
    /// the units of the state; 0 for a point on the boundary of a strict
    /// constraint).
    pub by: f64,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "misses `{}` by {:e}", self.constraint, self.by)
    }
}

/// Whether literal `(c, want)` holds at `p` as the model evaluates it.
pub(crate) fn literal_holds(c: &LinearConstraint, want: bool, p: &[f64]) -> bool {
    c.holds(p) == want
}

/// Distance of `p` from satisfying literal `(c, want)` (0 when it holds).
pub(crate) fn literal_violation(c: &LinearConstraint, want: bool, p: &[f64]) -> f64 {
    if literal_holds(c, want, p) {
        return 0.0;
    }
    let norm = c.a.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm == 0.0 {
        return c.b.abs();
    }
    let d = (c.lhs(p) - c.b).abs() / norm;
    match (c.cmp, want) {
        // Missing an equality within its tolerance: the distance beyond it.
        (Cmp::Eq, true) => (d - crate::automaton::eq_margin(c.b) / norm).max(0.0),
        _ => d,
    }
}

/// `true` when the literal is a closed condition that the point may have to
/// meet with equality: `<=`, `>=`, `==`.
fn closed(c: &LinearConstraint, want: bool) -> bool {
    matches!(
        (c.cmp, want),
        (Cmp::Le, true) | (Cmp::Ge, true) | (Cmp::Eq, true) | (Cmp::Lt, false) | (Cmp::Gt, false)
    )
}

/// Number of failing literals and their summed violation at `p`.
fn cost(lits: &[(&LinearConstraint, bool)], p: &[f64]) -> (usize, f64) {
    lits.iter().fold((0, 0.0), |(n, v), &(c, w)| {
        if literal_holds(c, w, p) {
            (n, v)
        } else {
            (n + 1, v + literal_violation(c, w, p))
        }
    })
}

/// Projects `p` onto `{x : a_i·x = b_i}` for the closed literals that are
/// within `band` of their boundary at `p` (orthonormalised by Gram-Schmidt,
/// so that dependent rows, such as `a·x <= b` with `a·x >= b`, count once).
fn project_onto_active(lits: &[(&LinearConstraint, bool)], p: &mut [f64], band: f64) {
    let mut basis: Vec<(Vec<f64>, f64)> = Vec::new();
    for &(c, w) in lits {
        let norm = c.a.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 || !closed(c, w) {
            continue;
        }
        if ((c.lhs(p) - c.b) / norm).abs() > band {
            continue;
        }
        let mut r: Vec<f64> = c.a.iter().map(|v| v / norm).collect();
        let mut d = c.b / norm;
        for (q, e) in &basis {
            let dot: f64 = r.iter().zip(q).map(|(a, b)| a * b).sum();
            for (ri, qi) in r.iter_mut().zip(q) {
                *ri -= dot * qi;
            }
            d -= dot * e;
        }
        let n = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if n < 1e-9 {
            continue;
        }
        r.iter_mut().for_each(|v| *v /= n);
        basis.push((r, d / n));
    }
    for _ in 0..2 {
        for (q, d) in &basis {
            let off: f64 = q.iter().zip(p.iter()).map(|(a, b)| a * b).sum::<f64>() - d;
            for (pi, qi) in p.iter_mut().zip(q) {
                *pi -= off * qi;
            }
        }
    }
}

fn step_ulp(x: f64, up: bool) -> f64 {
    if up { x.next_up() } else { x.next_down() }
}

/// Tries to make literal `i` hold by changing one coordinate of `p`,
/// keeping the change that leaves the fewest literals failing; `true` when
/// `p` improved.
fn polish_one(
    lits: &[(&LinearConstraint, bool)],
    i: usize,
    p: &mut Vec<f64>,
    ints: &[usize],
) -> bool {
    let (c, _) = lits[i];
    let before = cost(lits, p);
    let mut coords: Vec<usize> = (0..c.a.len().min(p.len()))
        .filter(|&k| c.a[k] != 0.0 && !ints.contains(&k))
        .collect();
    coords.sort_by(|&j, &k| c.a[k].abs().total_cmp(&c.a[j].abs()));
    let mut best: Option<(usize, f64, Vec<f64>)> = None;
    for &k in coords.iter().take(4) {
        let rest: f64 = (0..c.a.len())
            .filter(|&j| j != k)
            .map(|j| c.a[j] * p[j])
            .sum();
        let solved = (c.b - rest) / c.a[k];
        if !solved.is_finite() {
            continue;
        }
        let mut y = p.clone();
        for start in [solved, p[k]] {
            for up in [true, false] {
                let mut v = start;
                for _ in 0..16 {
                    y[k] = v;
                    let (n, s) = cost(lits, &y);
                    if best.as_ref().is_none_or(|b| (n, s) < (b.0, b.1)) {
                        best = Some((n, s, y.clone()));
                    }
                    if n == 0 {
                        break;
                    }
                    v = step_ulp(v, up);
                }
            }
        }
    }
    match best {
        Some((n, s, y)) if (n, s) < before => {
            *p = y;
            true
        }
        _ => false,
    }
}

/// The outcome of [`make_exact`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Exact {
    /// The point, moved where that helped.
    pub point: Vec<f64>,
    /// `None` when every literal holds exactly at [`Exact::rational`];
    /// else the index of a literal missed and by how much (as the doubles
    /// see it: 0 when only exact arithmetic sees the miss).
    pub worst: Option<(usize, f64)>,
    /// The rational point at which every literal was checked to hold in
    /// exact arithmetic; `point` is its nearest doubles, moved by units in
    /// the last place where that makes the model's evaluation in doubles
    /// agree too.
    pub rational: Option<Vec<Rational>>,
}

/// The rational point near `p` at which every literal holds exactly
/// (`p` itself, or `p` projected exactly onto the closed literals active
/// there), with its nearest doubles; else the doubles' own best effort
/// (onto the closed literals they nearly meet, then by single units in the
/// last place) with the literal missed by most.
pub(crate) fn make_exact(lits: &[(&LinearConstraint, bool)], p: Vec<f64>) -> Exact {
    make_exact_in(lits, p, &[])
}

/// [`make_exact`] with the coordinates `ints` integers: the rational
/// point is integral there (an integral coordinate of `p` is kept as it
/// is), and the doubles are never moved there.
pub(crate) fn make_exact_in(
    lits: &[(&LinearConstraint, bool)],
    p: Vec<f64>,
    ints: &[usize],
) -> Exact {
    let shown = |r: &[Rational]| shown_at(lits, r, ints);
    if let Some(r) = super::lp::exact_point_near_in(lits, &p, ints) {
        return Exact {
            point: shown(&r),
            worst: None,
            rational: Some(r),
        };
    }
    let mut e = make_float_exact(lits, p, ints);
    if let Some(r) = super::lp::exact_point_near_in(lits, &e.point, ints) {
        e.point = shown(&r);
        e.worst = None;
        e.rational = Some(r);
    } else if e.worst.is_none() {
        // The doubles see every literal hold; exact arithmetic does not.
        let x: Option<Vec<Rational>> = e.point.iter().map(|&v| rational_of_f64(v)).collect();
        // (None: every literal holds, and a counter is not an integer.)
        let missed = x.and_then(|x| {
            lits.iter()
                .position(|&(c, w)| !super::lp::literal_holds_exactly(c, w, &x))
        });
        e.worst = Some((missed.unwrap_or(0), 0.0));
    }
    e
}

/// The doubles shown for the rational point `r`: its nearest, moved (as in
/// [`make_exact_in`]) until the model's own evaluation in doubles agrees
/// where that is possible.
fn shown_at(lits: &[(&LinearConstraint, bool)], r: &[Rational], ints: &[usize]) -> Vec<f64> {
    let f: Vec<f64> = r.iter().map(f64_of_rational).collect();
    let e = make_float_exact(lits, f.clone(), ints);
    if e.worst.is_none() { e.point } else { f }
}

/// The witness at `r`, a rational point at which every literal of `lits`
/// holds exactly (one the LP's certificate already checked on them), with
/// its doubles as [`make_exact_in`] shows them.
pub(crate) fn exact_at(
    lits: &[(&LinearConstraint, bool)],
    r: Vec<Rational>,
    ints: &[usize],
) -> Exact {
    Exact {
        point: shown_at(lits, &r, ints),
        worst: None,
        rational: Some(r),
    }
}

/// [`make_exact`] in doubles only: the model's own evaluation.
fn make_float_exact(lits: &[(&LinearConstraint, bool)], p: Vec<f64>, ints: &[usize]) -> Exact {
    let worst = |p: &[f64]| {
        lits.iter()
            .enumerate()
            .map(|(i, &(c, w))| (i, literal_violation(c, w, p), literal_holds(c, w, p)))
            .filter(|t| !t.2)
            .map(|(i, v, _)| (i, v))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    if worst(&p).is_none() {
        return Exact {
            point: p,
            worst: None,
            rational: None,
        };
    }
    let mut best = p.clone();
    let mut q = p;
    project_onto_active(lits, &mut q, 1e-6);
    // The projection may move a counter off its integer: put it back.
    for &i in ints {
        if let (Some(v), Some(&b)) = (q.get_mut(i), best.get(i))
            && b.fract() == 0.0
        {
            *v = b;
        }
    }
    if cost(lits, &q) < cost(lits, &best) {
        best = q.clone();
    }
    for _ in 0..8 {
        let failing: Vec<usize> = (0..lits.len())
            .filter(|&i| !literal_holds(lits[i].0, lits[i].1, &best))
            .collect();
        if failing.is_empty() {
            break;
        }
        let mut improved = false;
        for i in failing {
            improved |= polish_one(lits, i, &mut best, ints);
        }
        if !improved {
            break;
        }
    }
    let worst = worst(&best);
    Exact {
        point: best,
        worst,
        rational: None,
    }
}

/// The text of literal `(c, want)` with the model's names (`!(x <= 1)`
/// for a false literal).
pub(crate) fn literal_text(c: &LinearConstraint, want: bool, names: &[String]) -> String {
    if want {
        c.named(names).to_string()
    } else {
        format!("!({})", c.named(names))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(a: Vec<f64>, cmp: Cmp, b: f64) -> LinearConstraint {
        LinearConstraint { a, cmp, b }
    }

    #[test]
    fn a_point_off_a_face_is_moved_onto_it() {
        // x + y <= 1 and x + y >= 1: the segment x + y = 1, with 0 <= x <= 1.
        let le = c(vec![1.0, 1.0], Cmp::Le, 1.0);
        let ge = c(vec![1.0, 1.0], Cmp::Ge, 1.0);
        let lo = c(vec![1.0, 0.0], Cmp::Ge, 0.0);
        let lits = [(&le, true), (&ge, true), (&lo, true)];
        let off = vec![0.3, 0.7 + 2e-10];
        assert!(!literal_holds(&le, true, &off));
        let e = make_exact(&lits, off);
        assert_eq!(e.worst, None, "{:?}", e.point);
        assert_eq!(le.lhs(&e.point), 1.0);
        let r = e.rational.expect("a rational point");
        assert!(
            lits.iter()
                .all(|&(c, w)| super::super::lp::literal_holds_exactly(c, w, &r))
        );
        for (c, w) in lits {
            assert!(literal_holds(c, w, &e.point));
        }
    }

    #[test]
    fn an_empty_set_stays_inexact_with_its_violation() {
        let le = c(vec![1.0], Cmp::Le, 0.0);
        let ge = c(vec![1.0], Cmp::Ge, 1e-10);
        let e = make_exact(&[(&le, true), (&ge, true)], vec![5e-11]);
        let (_, by) = e.worst.expect("no point satisfies both");
        assert!(by > 0.0 && by <= 1e-10, "{by}");
    }

    #[test]
    fn points_print_and_serialise_by_name() {
        let p = Point::new(&["x".into(), "t".into()], &[-100.0, 120.0]);
        assert_eq!(p.to_string(), "x = -100, t = 120");
        let j = serde_json::to_value(&p).unwrap();
        assert_eq!(j, serde_json::json!({"x": -100.0, "t": 120.0}));
        assert_eq!(p.get("t"), Some(120.0));
    }

    #[test]
    fn a_point_the_doubles_accept_but_exact_arithmetic_refuses_is_not_exact() {
        // 3x >= 1 and x <= fl(1/3): 3 * fl(1/3) rounds to 1, yet fl(1/3) < 1/3.
        let three = c(vec![3.0], Cmp::Ge, 1.0);
        let third = c(vec![1.0], Cmp::Le, 1.0 / 3.0);
        let lits = [(&three, true), (&third, true)];
        assert!(literal_holds(&three, true, &[1.0 / 3.0]));
        let e = make_exact(&lits, vec![1.0 / 3.0]);
        assert!(e.rational.is_none());
        assert!(e.worst.is_some());
    }

    #[test]
    fn the_thirds_face_point_is_exact_as_a_rational() {
        // x + y >= 1 and x + y <= 1 from the doubles nearest (1/3, 2/3).
        let ge = c(vec![1.0, 1.0], Cmp::Ge, 1.0);
        let le = c(vec![1.0, 1.0], Cmp::Le, 1.0);
        let lits = [(&ge, true), (&le, true)];
        let e = make_exact(&lits, vec![1.0 / 3.0, 2.0 / 3.0]);
        let r = e.rational.expect("exact");
        let sum = &r[0] + &r[1];
        assert_eq!(sum, Rational::from_integer(1.into()));
    }

    #[test]
    fn a_counter_stays_an_integer_and_a_fraction_is_no_witness() {
        // n + x >= 1 from (0, 1 - 2^-53): x moves, n stays 0.
        let row = c(vec![1.0, 1.0], Cmp::Ge, 1.0);
        let lits = [(&row, true)];
        let e = make_exact_in(&lits, vec![0.0, 1.0f64.next_down()], &[0]);
        let r = e.rational.expect("exact");
        assert_eq!(r[0], Rational::from_integer(0.into()));
        assert_eq!(e.point[0], 0.0);
        // 2 n == 1 (within the band) has no integer n: never exact.
        let half = c(vec![2.0, 0.0], Cmp::Eq, 1.0);
        let e = make_exact_in(&[(&half, true)], vec![0.5, 0.0], &[0]);
        assert!(e.rational.is_none() && e.worst.is_some(), "{e:?}");
        // Without the counter, n = 0.5 is a point.
        assert!(
            make_exact(&[(&half, true)], vec![0.5, 0.0])
                .rational
                .is_some()
        );
    }

    #[test]
    fn an_equality_witness_is_checked_in_its_band() {
        // x == 0 and x > 1e-10: 5e-10 is in the band exactly; 2e-9 misses by
        // the distance beyond it.
        let eq = c(vec![1.0], Cmp::Eq, 0.0);
        let gt = c(vec![1.0], Cmp::Gt, 1e-10);
        let e = make_exact(&[(&eq, true), (&gt, true)], vec![5e-10]);
        assert_eq!(e.rational, Some(vec![rational_of_f64(5e-10).unwrap()]));
        let v = literal_violation(&eq, true, &[2e-9]);
        assert!((v - 1e-9).abs() < 1e-18, "{v}");
    }
}
