//! A lower bound on control periods from the path alone, the same for every
//! controller.
//!
//! A tool that starts at `p_0` and moves at most `s` per control period, and
//! only in control periods, must enter the closed `r_th`-ball of every target
//! in order. If it is at `p_k` when it enters ball `k`, its periods number at
//! least `sum_k |p_k - p_{k-1}| / s`, and leg `k` alone needs at least
//! `|p_k - p_{k-1}| / s` of them. Two sound counts follow (why each is sound:
//! `docs/design/comparisons.md`, "The path bound"):
//!
//! - **by length**: `ceil(L / s)` with `L` a certified lower bound on the
//!   shortest visiting path `L* = min sum_k |p_k - p_{k-1}|` subject to
//!   `|p_k - t_k| <= r_th`. `L*` is an SOCP solved through the crate's one
//!   door to the convex solver ([`crate::solver`]); `L` is the objective of
//!   its dual at the solver's dual point, evaluated in exact rationals after
//!   the point is checked to be exactly dual feasible ([`check_dual`]);
//! - **by legs**: `sum_k ceil(lower_k / s)` with `lower_k` a lower bound on
//!   leg `k` for every choice of the points: `max(0, |t_1 - p_0| - r_th)` for
//!   the first, `max(0, |t_k - t_{k-1}| - 2 r_th)` for the others.
//!
//! The bound is the larger of the two.
//!
//! The dual: for any `y_1, ..., y_n` with `|y_k| <= 1` and `y_{n+1} = 0`,
//!
//! ```text
//! g(y) = sum_k y_k . (t_k - t_{k-1}) - r_th sum_k |y_k - y_{k+1}|   (t_0 = p_0)
//! ```
//!
//! is at most the length of every visiting path: `|d| >= y . d` for each leg,
//! and summing by parts, `sum_k y_k . (p_k - p_{k-1}) = sum_k p_k . (y_k -
//! y_{k+1}) - y_1 . p_0`, where `p_k = t_k + r_th w_k` with `|w_k| <= 1` gives
//! `r_th w_k . (y_k - y_{k+1}) >= -r_th |y_k - y_{k+1}|`. By strong duality
//! (the balls have interiors when `r_th > 0`) its maximum is `L*`.

use crate::solver::{ConvexProblem, SolveStatus};
use hybrid_automaton::certificate::Rational;
use nalgebra::Vector3;
use num_bigint::BigInt;
use num_traits::{Signed, ToPrimitive, Zero};

/// The path bound of one path and how it was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct PathBound {
    /// The bound on control periods: the larger of `by_length` and `by_legs`.
    pub periods: u64,
    /// `ceil(L / s)` with `L` the certified lower bound on the shortest
    /// visiting path (0 when no certificate was accepted).
    pub by_length: u64,
    /// `sum_k ceil(lower_k / s)`, the leg-by-leg count.
    pub by_legs: u64,
    /// The certified lower bound `L` on the shortest visiting path, mm,
    /// rounded down to a float (`None`: the solve gave no dual point the
    /// check accepted, and only the leg count stands).
    pub length_lower_mm: Option<f64>,
    /// The solver's primal objective, mm (a float figure, not certified).
    pub length_solver_mm: Option<f64>,
    /// `sum_k lower_k`, mm, rounded down: a lower bound on the length of
    /// every visiting path that needs no solve.
    pub legs_length_mm: f64,
}

impl PathBound {
    /// The best lower bound on the length of every visiting path, mm: the
    /// certified one or the legs' sum, whichever is larger.
    pub fn length_lower_bound_mm(&self) -> f64 {
        self.length_lower_mm
            .map_or(self.legs_length_mm, |l| l.max(self.legs_length_mm))
    }
}

/// Why a path bound could not be computed at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathBoundError {
    /// A coordinate, the radius or the step is not a finite number in range.
    #[error("path bound: {0}")]
    Input(String),
}

/// Why a dual point was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DualRejected {
    /// It has one vector per leg, or it is not the right length.
    #[error("the dual point has {got} vectors for {legs} legs")]
    Length {
        /// Vectors given.
        got: usize,
        /// Legs of the path.
        legs: usize,
    },
    /// A component is NaN or infinite.
    #[error("dual vector {leg} is not finite")]
    NonFinite {
        /// The leg, 1-based.
        leg: usize,
    },
    /// `|y_k| > 1` in exact arithmetic: the point is not dual feasible.
    #[error("dual vector {leg} lies outside the unit ball")]
    Infeasible {
        /// The leg, 1-based.
        leg: usize,
    },
    /// Feasible, but its certified value is further below the solver's
    /// primal objective than the tolerance: it does not confirm the solve.
    #[error("the dual value {dual} is {gap} below the primal objective {primal}")]
    Gap {
        /// The certified dual value (rounded down).
        dual: f64,
        /// The solver's primal objective.
        primal: f64,
        /// `primal - dual`.
        gap: f64,
    },
}

/// The duality gap a dual point may leave below the solver's primal
/// objective, relative to `max(1, primal)`. It only decides whether the
/// certificate confirms the solve; the certified value is a lower bound
/// whatever the gap.
pub const GAP_TOLERANCE: f64 = 1e-6;

fn exact(x: f64) -> Rational {
    // Callers check finiteness first; every finite float is a rational.
    Rational::from_float(x).unwrap_or_else(Rational::zero)
}

fn exact_vec(v: &Vector3<f64>) -> [Rational; 3] {
    [exact(v.x), exact(v.y), exact(v.z)]
}

fn norm_squared(v: &[Rational; 3]) -> Rational {
    v.iter().map(|c| c * c).sum()
}

fn sub(a: &[Rational; 3], b: &[Rational; 3]) -> [Rational; 3] {
    [&a[0] - &b[0], &a[1] - &b[1], &a[2] - &b[2]]
}

fn dot(a: &[Rational; 3], b: &[Rational; 3]) -> Rational {
    &a[0] * &b[0] + &a[1] * &b[1] + &a[2] * &b[2]
}

/// A float `v >= 0` with `v^2 >= q` exactly: an upper bound on `sqrt(q)`.
fn sqrt_up(q: &Rational) -> Rational {
    let mut v = q.to_f64().unwrap_or(f64::MAX).max(0.0).sqrt();
    loop {
        let e = exact(v);
        if &(&e * &e) >= q || v == f64::MAX {
            return e;
        }
        v = v.next_up();
    }
}

/// A float `v >= 0` with `v^2 <= q` exactly: a lower bound on `sqrt(q)`.
fn sqrt_down(q: &Rational) -> Rational {
    if !q.is_positive() {
        return Rational::zero();
    }
    let mut v = q.to_f64().unwrap_or(0.0).max(0.0).sqrt();
    loop {
        if v <= 0.0 {
            return Rational::zero();
        }
        let e = exact(v);
        if &(&e * &e) <= q {
            return e;
        }
        v = v.next_down();
    }
}

/// The largest float at most `q`.
fn down_to_f64(q: &Rational) -> f64 {
    let mut v = q.to_f64().unwrap_or(f64::NEG_INFINITY);
    while v.is_finite() && &exact(v) > q {
        v = v.next_down();
    }
    v
}

/// `ceil(q / step)` for `q >= 0`, exactly.
fn ceil_periods(q: &Rational, step: &Rational) -> u64 {
    if !q.is_positive() {
        return 0;
    }
    (q / step).ceil().to_integer().to_u64().unwrap_or(u64::MAX)
}

fn check_inputs(
    start: &Vector3<f64>,
    targets: &[Vector3<f64>],
    r_th: f64,
    step: f64,
) -> Result<(), PathBoundError> {
    if !(r_th.is_finite() && r_th >= 0.0) {
        return Err(PathBoundError::Input(format!(
            "r_th must be a finite number >= 0, got {r_th}"
        )));
    }
    if !(step.is_finite() && step > 0.0) {
        return Err(PathBoundError::Input(format!(
            "the step cap must be a positive number, got {step}"
        )));
    }
    if start.iter().any(|c| !c.is_finite()) {
        return Err(PathBoundError::Input("the start is not finite".into()));
    }
    if let Some(k) = targets
        .iter()
        .position(|t| t.iter().any(|c| !c.is_finite()))
    {
        return Err(PathBoundError::Input(format!(
            "target {} is not finite",
            k + 1
        )));
    }
    Ok(())
}

/// The leg-by-leg count: `sum_k ceil(lower_k / step)`, with `lower_1 =
/// |t_1 - p_0| - r_th` and `lower_k = |t_k - t_{k-1}| - 2 r_th` (0 when
/// negative), each distance rounded down and the count taken exactly.
pub fn legs_bound(start: &Vector3<f64>, targets: &[Vector3<f64>], r_th: f64, step: f64) -> u64 {
    legs(start, targets, r_th, step).0
}

/// The leg count and `sum_k lower_k` (exact).
fn legs(start: &Vector3<f64>, targets: &[Vector3<f64>], r_th: f64, step: f64) -> (u64, Rational) {
    let r = exact(r_th);
    let s = exact(step);
    let mut prev = exact_vec(start);
    let mut total = 0u64;
    let mut length = Rational::zero();
    for (k, t) in targets.iter().enumerate() {
        let t = exact_vec(t);
        let d = sqrt_down(&norm_squared(&sub(&t, &prev)));
        let slack = if k == 0 { r.clone() } else { &r + &r };
        let lower = d - slack;
        total = total.saturating_add(ceil_periods(&lower, &s));
        if lower.is_positive() {
            length += lower;
        }
        prev = t;
    }
    (total, length)
}

/// The dual objective `g(y)` of the shortest visiting path, in exact
/// rationals, after checking exactly that every `|y_k| <= 1`; each
/// `|y_k - y_{k+1}|` is bounded from above, so the value returned is at most
/// `g(y)` and hence at most the length of every visiting path.
pub fn check_dual(
    start: &Vector3<f64>,
    targets: &[Vector3<f64>],
    r_th: f64,
    y: &[Vector3<f64>],
) -> Result<Rational, DualRejected> {
    if y.len() != targets.len() {
        return Err(DualRejected::Length {
            got: y.len(),
            legs: targets.len(),
        });
    }
    let one = Rational::from_integer(BigInt::from(1));
    let mut ys = Vec::with_capacity(y.len());
    for (k, v) in y.iter().enumerate() {
        if v.iter().any(|c| !c.is_finite()) {
            return Err(DualRejected::NonFinite { leg: k + 1 });
        }
        let e = exact_vec(v);
        if norm_squared(&e) > one {
            return Err(DualRejected::Infeasible { leg: k + 1 });
        }
        ys.push(e);
    }
    let r = exact(r_th);
    let zero = [Rational::zero(), Rational::zero(), Rational::zero()];
    let mut value = Rational::zero();
    let mut prev = exact_vec(start);
    for (k, t) in targets.iter().enumerate() {
        let t = exact_vec(t);
        value += dot(&ys[k], &sub(&t, &prev));
        let next = ys.get(k + 1).unwrap_or(&zero);
        value -= &r * sqrt_up(&norm_squared(&sub(&ys[k], next)));
        prev = t;
    }
    Ok(value)
}

/// [`check_dual`], and that the certified value is within
/// [`GAP_TOLERANCE`] of the solver's primal objective.
pub fn check_dual_against(
    start: &Vector3<f64>,
    targets: &[Vector3<f64>],
    r_th: f64,
    y: &[Vector3<f64>],
    primal: f64,
) -> Result<Rational, DualRejected> {
    let value = check_dual(start, targets, r_th, y)?;
    let dual = down_to_f64(&value);
    let gap = primal - dual;
    if gap.is_nan() || gap > GAP_TOLERANCE * primal.abs().max(1.0) {
        return Err(DualRejected::Gap { dual, primal, gap });
    }
    Ok(value)
}

/// The shortest visiting path as an SOCP: variables `p_k` (three each) then
/// `u_k`, minimise `sum u_k` subject to `|p_k - p_{k-1}| <= u_k` (cones
/// `0..n`) and `|p_k - t_k| <= r_th` (cones `n..2n`). Returns the primal
/// objective and the dual vectors `y_k = -z_k / z_{k,0}` of the leg cones,
/// scaled into the unit ball.
fn solve_visiting_path(
    start: &Vector3<f64>,
    targets: &[Vector3<f64>],
    r_th: f64,
) -> Option<(f64, Vec<Vector3<f64>>)> {
    let n = targets.len();
    let p = |k: usize, j: usize| 3 * k + j; // k is 0-based: point p_{k+1}
    let u = |k: usize| 3 * n + k;
    let mut prob = ConvexProblem::new(4 * n).with_max_iterations(400);
    for k in 0..n {
        prob.add_linear(u(k), 1.0).ok()?;
    }
    for k in 0..n {
        // s = b - A x = (u_k, p_k - p_{k-1}).
        let mut rows = vec![(vec![(u(k), -1.0)], 0.0)];
        for j in 0..3 {
            if k == 0 {
                rows.push((vec![(p(0, j), -1.0)], -start[j]));
            } else {
                rows.push((vec![(p(k, j), -1.0), (p(k - 1, j), 1.0)], 0.0));
            }
        }
        prob.second_order_cone(&rows).ok()?;
    }
    for (k, t) in targets.iter().enumerate() {
        let mut rows = vec![(vec![], r_th)];
        for j in 0..3 {
            rows.push((vec![(p(k, j), -1.0)], -t[j]));
        }
        prob.second_order_cone(&rows).ok()?;
    }
    let sol = prob.solve().ok()?;
    if sol.status != SolveStatus::Solved && sol.status != SolveStatus::AlmostSolved {
        return None;
    }
    if sol.duals.len() < 8 * n || !sol.objective.is_finite() {
        return None;
    }
    let y = (0..n)
        .map(|k| {
            let z = &sol.duals[4 * k..4 * k + 4];
            let scale = if z[0] > 0.0 { z[0] } else { 1.0 };
            let mut v = -Vector3::new(z[1], z[2], z[3]) / scale;
            let norm = v.norm();
            if !norm.is_finite() {
                return Vector3::zeros();
            }
            // Into the unit ball with room for the rounding of the norm;
            // `check_dual` decides exactly.
            if norm > 1.0 - 1e-12 {
                v *= (1.0 - 1e-12) / norm;
            }
            v
        })
        .collect();
    Some((sol.objective, y))
}

/// The path bound of `targets` from `start` for a tool that moves at most
/// `step` per period and enters the closed `r_th`-ball of each target in
/// order.
pub fn path_bound(
    start: &Vector3<f64>,
    targets: &[Vector3<f64>],
    r_th: f64,
    step: f64,
) -> Result<PathBound, PathBoundError> {
    check_inputs(start, targets, r_th, step)?;
    let (by_legs, legs_length) = legs(start, targets, r_th, step);
    let legs_length_mm = down_to_f64(&legs_length).max(0.0);
    if targets.is_empty() {
        return Ok(PathBound {
            periods: 0,
            by_length: 0,
            by_legs: 0,
            length_lower_mm: Some(0.0),
            length_solver_mm: Some(0.0),
            legs_length_mm,
        });
    }
    let solved = solve_visiting_path(start, targets, r_th);
    let certified = solved.as_ref().and_then(|(primal, y)| {
        check_dual_against(start, targets, r_th, y, *primal)
            .ok()
            .map(|v| if v.is_negative() { Rational::zero() } else { v })
    });
    let by_length = certified
        .as_ref()
        .map_or(0, |l| ceil_periods(l, &exact(step)));
    Ok(PathBound {
        periods: by_length.max(by_legs),
        by_length,
        by_legs,
        length_lower_mm: certified.as_ref().map(down_to_f64),
        length_solver_mm: solved.map(|(primal, _)| primal),
        legs_length_mm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    fn length(b: &PathBound) -> f64 {
        b.length_lower_mm.expect("a certificate was accepted")
    }

    #[test]
    fn collinear_targets_need_their_span_less_one_radius() {
        // Targets on a line away from the start: the shortest visiting path
        // runs straight to the last ball's near rim, 40 - 1 = 39 mm.
        let start = v(0.0, 0.0, 0.0);
        let targets = [v(10.0, 0.0, 0.0), v(25.0, 0.0, 0.0), v(40.0, 0.0, 0.0)];
        let b = path_bound(&start, &targets, 1.0, 3.0).unwrap();
        assert!((length(&b) - 39.0).abs() < 1e-6, "{b:?}");
        assert!(length(&b) <= 39.0, "certified below the optimum: {b:?}");
        assert_eq!(b.by_length, 13); // ceil(39 / 3), 39 - 1e-6 still rounds up to 13
        // Legs: ceil(9/3) + ceil(13/3) + ceil(13/3) = 3 + 5 + 5.
        assert_eq!(b.by_legs, 13);
        assert_eq!(b.periods, 13);
        // The legs' own lengths: 9 + 13 + 13 = 35 <= 39.
        assert_eq!(b.legs_length_mm, 35.0);
        assert_eq!(b.length_lower_bound_mm(), length(&b));
    }

    #[test]
    fn a_step_of_four_makes_the_leg_count_the_larger() {
        // 39 mm of path by length: ceil(39 / 4) = 10; by legs: ceil(9/4) +
        // ceil(13/4) * 2 = 3 + 4 + 4 = 11, sound because each leg is needed.
        let start = v(0.0, 0.0, 0.0);
        let targets = [v(10.0, 0.0, 0.0), v(25.0, 0.0, 0.0), v(40.0, 0.0, 0.0)];
        let b = path_bound(&start, &targets, 1.0, 4.0).unwrap();
        assert_eq!((b.by_length, b.by_legs, b.periods), (10, 11, 11));
    }

    #[test]
    fn overlapping_balls_containing_the_start_cost_nothing() {
        let start = v(0.0, 0.0, 0.0);
        let targets = [v(1.0, 0.0, 0.0), v(0.0, 1.5, 0.0), v(-1.0, 0.0, 0.5)];
        let b = path_bound(&start, &targets, 2.0, 3.0).unwrap();
        assert!(length(&b).abs() < 1e-6, "{b:?}");
        assert_eq!((b.by_length, b.by_legs, b.periods), (0, 0, 0));
    }

    #[test]
    fn a_three_four_five_triangle() {
        // Zero radius: the path is the polyline itself, 3 + 4 + 5 = 12 mm.
        let start = v(0.0, 0.0, 0.0);
        let targets = [v(3.0, 0.0, 0.0), v(3.0, 4.0, 0.0), v(0.0, 0.0, 0.0)];
        let b = path_bound(&start, &targets, 0.0, 1.0).unwrap();
        assert!((length(&b) - 12.0).abs() < 1e-6, "{b:?}");
        assert_eq!(b.by_length, 12, "{b:?}");
        assert_eq!(b.by_legs, 12);
        assert_eq!(b.periods, 12);
        // With r = 0.5 the visiting path cuts corners: at most 12 - 0.5
        // (start) and at least by legs 2.5 + 3 + 4 = 9.5.
        let b = path_bound(&start, &targets, 0.5, 1.0).unwrap();
        let l = length(&b);
        assert!(l > 9.5 && l < 11.5, "{b:?}");
        assert_eq!(b.by_legs, 3 + 3 + 4);
    }

    #[test]
    fn the_dual_value_of_a_known_optimum_is_certified_exactly() {
        // One target 5 mm away (a 3-4-5 offset), radius 1: L* = 4, attained
        // by the dual y_1 = (3/5, 4/5, 0). The floats nearest 0.6 and 0.8
        // lie outside the unit ball (0.6^2 + 0.8^2 > 1 exactly), so the
        // exact check refuses them; shrunk by one part in 2^52 they pass,
        // with a value within rounding of 4 and never above it.
        let start = v(0.0, 0.0, 0.0);
        let targets = [v(3.0, 4.0, 0.0)];
        assert_eq!(
            check_dual(&start, &targets, 1.0, &[v(0.6, 0.8, 0.0)]),
            Err(DualRejected::Infeasible { leg: 1 })
        );
        let y = [v(0.6, 0.8, 0.0) * (1.0 - f64::EPSILON)];
        let value = check_dual(&start, &targets, 1.0, &y).unwrap();
        let four = Rational::from_integer(BigInt::from(4));
        assert!(value <= four);
        let f = down_to_f64(&value);
        assert!((f - 4.0).abs() < 1e-12, "{f}");
        assert!(check_dual_against(&start, &targets, 1.0, &y, 4.0).is_ok());
        // Along an axis the optimum's dual is exact: (0, 0, 1) gives 4.
        let axis = check_dual(&start, &[v(0.0, 0.0, 5.0)], 1.0, &[v(0.0, 0.0, 1.0)]).unwrap();
        assert_eq!(axis, four);
        let b = path_bound(&start, &targets, 1.0, 1.0).unwrap();
        assert!(length(&b) <= 4.0 && length(&b) > 4.0 - 1e-6, "{b:?}");
        assert_eq!(b.periods, 4);
    }

    #[test]
    fn a_perturbed_dual_is_rejected() {
        let start = v(0.0, 0.0, 0.0);
        let targets = [
            v(10.0, 0.0, 0.0),
            v(10.0, 12.0, 0.0),
            v(-5.0, 12.0, 7.0),
            v(-5.0, 30.0, 7.0),
        ];
        let r = 1.5;
        let (primal, y) = solve_visiting_path(&start, &targets, r).unwrap();
        let good = check_dual_against(&start, &targets, r, &y, primal).unwrap();
        assert!(down_to_f64(&good) <= primal + 1e-9);
        // Pushed out of the unit ball by 1e-6: not dual feasible.
        let mut out = y.clone();
        let norm = out[2].norm();
        out[2] *= (1.0 + 1e-6) / norm;
        assert_eq!(
            check_dual(&start, &targets, r, &out),
            Err(DualRejected::Infeasible { leg: 3 })
        );
        // A point just on the unit sphere's far side of exactness: 1 + one ulp.
        let mut rim = y.clone();
        rim[0] = v(1.0f64.next_up(), 0.0, 0.0);
        assert_eq!(
            check_dual(&start, &targets, r, &rim),
            Err(DualRejected::Infeasible { leg: 1 })
        );
        // Feasible but not optimal (one vector turned a little): its value
        // is still a lower bound, but it does not confirm the solve.
        let mut turned = y.clone();
        turned[1] = v(turned[1].y, -turned[1].x, turned[1].z) * 0.05 + turned[1] * 0.95;
        let value = check_dual(&start, &targets, r, &turned).unwrap();
        assert!(down_to_f64(&value) < primal);
        assert!(matches!(
            check_dual_against(&start, &targets, r, &turned, primal),
            Err(DualRejected::Gap { .. })
        ));
        // A primal objective claimed too high is not confirmed either.
        assert!(matches!(
            check_dual_against(&start, &targets, r, &y, primal + 1e-3),
            Err(DualRejected::Gap { .. })
        ));
        assert_eq!(
            check_dual(&start, &targets, r, &y[..3]),
            Err(DualRejected::Length { got: 3, legs: 4 })
        );
        let mut nan = y.clone();
        nan[3].x = f64::NAN;
        assert_eq!(
            check_dual(&start, &targets, r, &nan),
            Err(DualRejected::NonFinite { leg: 4 })
        );
    }

    #[test]
    fn a_thin_margin_past_a_whole_number_of_steps_rounds_up() {
        // One target 9 + 5e-8 mm beyond its ball's rim: ceil((9 + 5e-8)/3) = 4
        // by legs, and by length too unless the certificate loses more than
        // 5e-8 (it may, then it says 3: never more than the truth).
        let start = v(0.0, 0.0, 0.0);
        let targets = [v(12.0 + 5e-8, 0.0, 0.0)];
        let b = path_bound(&start, &targets, 3.0, 3.0).unwrap();
        assert_eq!(b.by_legs, 4);
        assert!(b.by_length == 3 || b.by_length == 4, "{b:?}");
        assert_eq!(b.periods, 4);
        // Exactly 9 mm past the rim: 3 periods, not 4.
        let targets = [v(12.0, 0.0, 0.0)];
        let b = path_bound(&start, &targets, 3.0, 3.0).unwrap();
        assert_eq!((b.by_legs, b.periods), (3, 3));
        // The start on the closed ball's rim needs no period; 5e-8 outside
        // it needs one.
        let b = path_bound(&start, &[v(3.0, 0.0, 0.0)], 3.0, 3.0).unwrap();
        assert_eq!(b.periods, 0);
        let b = path_bound(&start, &[v(3.0 + 5e-8, 0.0, 0.0)], 3.0, 3.0).unwrap();
        assert_eq!((b.by_legs, b.periods), (1, 1));
    }

    #[test]
    fn the_bound_never_exceeds_a_walk_that_visits_every_ball() {
        // A pseudo-random walk of targets; the greedy walker that steps
        // `step` straight at each target until inside its closed ball visits
        // them all, so its period count is at least the bound.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for case in 0..30 {
            let start = v(0.0, 0.0, 0.0);
            let mut t = start;
            let targets: Vec<Vector3<f64>> = (0..(3 + case % 9))
                .map(|_| {
                    t += v(rnd(), rnd(), rnd()) * 20.0;
                    t
                })
                .collect();
            let (r, step) = (0.5 + 2.5 * rnd().abs(), 3.0);
            let b = path_bound(&start, &targets, r, step).unwrap();
            let mut x = start;
            let (mut walked, mut walk_length) = (0u64, 0.0);
            for t in &targets {
                while (t - x).norm() > r {
                    let d = t - x;
                    let s = step.min(d.norm());
                    x += d * (s / d.norm());
                    walk_length += s;
                    walked += 1;
                }
            }
            assert!(b.periods <= walked, "case {case}: {b:?} > {walked}");
            let l = length(&b);
            assert!(l <= walk_length + 1e-9, "case {case}: {l} > {walk_length}");
            // The solve is tight: the certificate confirms the float optimum.
            let primal = b.length_solver_mm.unwrap();
            assert!(primal - l <= 1e-6 * primal.max(1.0), "case {case}: {b:?}");
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let o = v(0.0, 0.0, 0.0);
        assert!(path_bound(&o, &[o], -1.0, 3.0).is_err());
        assert!(path_bound(&o, &[o], 1.0, 0.0).is_err());
        assert!(path_bound(&o, &[v(f64::NAN, 0.0, 0.0)], 1.0, 3.0).is_err());
        assert_eq!(path_bound(&o, &[], 1.0, 3.0).unwrap().periods, 0);
    }
}
