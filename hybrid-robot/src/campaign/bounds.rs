//! The campaign's reference for control periods: computed from the path
//! alone like the path bound (`path_bound.rs`), but a *reference*, not a
//! bound (runs beat it). The runs' own bookkeeping checks come with each
//! run (`Summary::lower_bound_control_periods` and
//! `Summary::lower_bound_probe_moves`, proofs on `KfState::target_reached`
//! and `Counters::lower_bound_probe_moves`).

use nalgebra::Vector3;

/// The reference periods of a path: over its first `tracked` targets,
/// `sum ceil(max(0, |x_j - x_{j-1}| - r_th) / step)` with `x_0 = start`,
/// the periods of an ideal walker that starts every target at the previous
/// one and moves `step` straight at it per period until it is within `r_th`.
///
/// It depends on the path alone, so every controller is measured against the
/// same figure. It is **not** a lower bound: a run reaches a target anywhere
/// in its ball (and may start the next one up to `r_th` closer), probe moves
/// and bends move the end effector outside the periods, and a period may
/// move it more than `step`; runs below it are common (the campaign counts
/// them, `runs_below_reference`).
pub fn reference_control_periods(
    start: Vector3<f64>,
    path: &[Vector3<f64>],
    tracked: usize,
    r_th: f64,
    step: f64,
) -> u64 {
    if step <= 0.0 {
        return 0;
    }
    let mut prev = start;
    let mut periods = 0u64;
    for p in path.iter().take(tracked) {
        let left = ((p - prev).norm() - r_th).max(0.0);
        periods += (left / step).ceil() as u64;
        prev = *p;
    }
    periods
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference against a brute-force count of 3 mm steps along the
    /// straight segment from the previous target until the ball is entered.
    #[test]
    fn the_reference_counts_straight_steps_into_the_ball() {
        let start = Vector3::new(0.0, 0.0, 0.0);
        let path = vec![
            Vector3::new(10.0, 0.0, 0.0),  // 10 mm: (10 - 3) / 3 -> 3 steps
            Vector3::new(10.0, 2.0, 0.0),  // 2 mm: inside the ball already -> 0
            Vector3::new(10.0, 2.0, 31.0), // 31 mm: 28 / 3 -> 10
            Vector3::new(10.0, 2.0, 40.0), // 9 mm: 6 / 3 -> exactly 2
        ];
        let brute = |from: Vector3<f64>, to: Vector3<f64>| -> u64 {
            let dir = (to - from).normalize();
            let mut x = from;
            let mut n = 0;
            while (to - x).norm() > 3.0 + 1e-9 {
                x += dir * 3.0;
                n += 1;
            }
            n
        };
        let mut expected = 0;
        let mut prev = start;
        for p in &path {
            expected += brute(prev, *p);
            prev = *p;
        }
        assert_eq!(expected, 3 + 10 + 2);
        assert_eq!(
            reference_control_periods(start, &path, 4, 3.0, 3.0),
            expected
        );
        // Only the tracked prefix counts (a beyond path stops before its first infeasible target).
        assert_eq!(reference_control_periods(start, &path, 3, 3.0, 3.0), 13);
        assert_eq!(reference_control_periods(start, &path, 4, 3.0, 0.0), 0);
    }
}
