//! The whole-period planner of the default and oracle: where the tool
//! should enter the balls of the next targets so that the fewest control
//! periods of at most `max_step` visit them all, counted in whole periods.
//!
//! A target counts as reached only at the end of a period, so a plan that
//! is shortest in length (the path bound's SOCP) still loses part of a
//! period at every target whose ball it touches mid-period. The planner
//! instead prices a leg of length `l` at `ceil(l / max_step)` periods and
//! chooses one entry point per ball by a dynamic programme over the balls.
//! Its candidates in a ball are the centre and, from each of the `BEAM`
//! best plans into the ball before, the points reachable in the fewest
//! periods and in one more that are nearest the target after
//! ([`nearest_in_lens`]): where a whole number of periods can reach, the
//! point that serves the next leg best. Among plans of the fewest periods
//! it takes the shortest, which leaves the most slack to motion that falls
//! short of its command. Between two entry points a straight line is the
//! best a walker can do, so for its candidates the programme is exact; the
//! candidates make it a heuristic, and a plan is never a bound. It is run
//! again every period from where the camera sees the tool, so motion that
//! misses its command is planned around. Cost: `horizon x (2 BEAM + 1)^2`
//! distances a period.
//!
//! Reason for a dynamic programme over generated candidates rather than a
//! mixed-integer SOCP: the periods per leg are integers, the programme is a
//! few thousand distances, and it needs no solver in the control loop. A
//! fixed lattice of 48 or 100 points on each sphere, tried first with
//! exact motion on the campaign's inside paths, needed more periods than
//! the lens points alone (1.08x-1.12x of the path bound against 1.079x at
//! a radius of 2.9 mm and horizon 4) and costs more.

use super::law::{capped, into_ball};
use nalgebra::Vector3;

/// How many of the best plans into a ball seed candidates of the next.
const BEAM: usize = 12;

/// The whole-period planner (module docs): how many targets ahead it looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PeriodPlanner {
    horizon: usize,
}

impl Default for PeriodPlanner {
    fn default() -> Self {
        PeriodPlanner::new(4)
    }
}

impl PeriodPlanner {
    /// A planner over the next `horizon` targets (at least 1).
    pub fn new(horizon: usize) -> Self {
        PeriodPlanner {
            horizon: horizon.max(1),
        }
    }

    /// The displacement for this period from `x`, at most `max_step` long:
    /// straight at the entry point into the ball of radius `radius` around
    /// `targets[0]` of the plan with the fewest whole periods through the
    /// balls of `targets[..horizon]` (module docs). With no target it is
    /// zero; with `max_step <= 0` zero; the result is finite for finite
    /// inputs.
    pub fn step(
        &self,
        x: &Vector3<f64>,
        targets: &[Vector3<f64>],
        radius: f64,
        max_step: f64,
    ) -> Vector3<f64> {
        if targets.is_empty() || max_step.is_nan() || max_step <= 0.0 {
            return Vector3::zeros();
        }
        let radius = radius.max(0.0);
        let periods = |l: f64| (l / max_step - 1e-9).ceil().max(1.0);
        let balls = &targets[..targets.len().min(self.horizon)];
        // The plans so far: where each ends, its (periods, length), and its
        // entry point into the first ball.
        let mut ends = vec![*x];
        let mut cost = vec![(0.0f64, 0.0f64)];
        let mut first = vec![*x];
        for (k, t) in balls.iter().enumerate() {
            let mut pts = Vec::with_capacity(1 + 2 * BEAM);
            pts.push(*t);
            // The lens points: from each of the best plans, the point of
            // this ball reachable in the fewest periods (and one more) that
            // is nearest the next target.
            let mut order: Vec<usize> = (0..ends.len()).collect();
            order.sort_by(|&a, &b| cheaper(&cost[a], &cost[b]));
            for &j in order.iter().take(BEAM) {
                let y = ends[j];
                let aim = balls.get(k + 1).copied().unwrap_or(y);
                let gap = ((y - t).norm() - radius).max(0.0);
                let p = periods(gap);
                for q in [p, p + 1.0] {
                    if let Some(z) =
                        nearest_in_lens(t, radius, &y, q * max_step * (1.0 - 1e-9), &aim)
                    {
                        pts.push(z);
                    }
                }
            }
            let mut next_cost = Vec::with_capacity(pts.len());
            let mut next_first = Vec::with_capacity(pts.len());
            for z in &pts {
                let mut best = (f64::INFINITY, f64::INFINITY);
                let mut from = *z;
                for (j, y) in ends.iter().enumerate() {
                    let l = (z - y).norm();
                    let c = (cost[j].0 + periods(l), cost[j].1 + l);
                    if c < best {
                        best = c;
                        from = if k == 0 { *z } else { first[j] };
                    }
                }
                next_cost.push(best);
                next_first.push(from);
            }
            ends = pts;
            cost = next_cost;
            first = next_first;
        }
        let best = (0..cost.len())
            .min_by(|&a, &b| cheaper(&cost[a], &cost[b]))
            .unwrap_or(0);
        let step = capped(first[best] - x, max_step);
        if step.iter().all(|c| c.is_finite()) {
            step
        } else {
            Vector3::zeros()
        }
    }
}

/// The order of two plans' (periods, length): fewer periods first, then
/// the shorter; NaN compares equal.
fn cheaper(a: &(f64, f64), b: &(f64, f64)) -> std::cmp::Ordering {
    a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal)
}

/// The point of the intersection of the balls `B(c1, r1)` and `B(c2, r2)`
/// nearest `q`, or `None` when they do not meet. Exact up to rounding: the
/// projection onto one ball when it lies in the other, else the nearest
/// point of the circle where both spheres meet (both constraints active).
pub fn nearest_in_lens(
    c1: &Vector3<f64>,
    r1: f64,
    c2: &Vector3<f64>,
    r2: f64,
    q: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let a = into_ball(q, c1, r1);
    if (a - c2).norm() <= r2 {
        return Some(a);
    }
    let b = into_ball(q, c2, r2);
    if (b - c1).norm() <= r1 {
        return Some(b);
    }
    let axis = c2 - c1;
    let d = axis.norm();
    if d.is_nan() || d <= 0.0 || d > r1 + r2 {
        return None;
    }
    let u = axis / d;
    let h = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
    let rho2 = r1 * r1 - h * h;
    if rho2.is_nan() || rho2 < 0.0 {
        return None;
    }
    let centre = c1 + u * h;
    let w = (q - centre) - u * (q - centre).dot(&u);
    let n = w.norm();
    let w = if n > 1e-12 {
        w / n
    } else {
        // q on the axis: every point of the circle is as near; take one.
        let e = if u.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let p = e - u * e.dot(&u);
        p / p.norm()
    };
    Some(centre + w * rho2.sqrt())
}
