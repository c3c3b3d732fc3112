//! The period lower bounds of the campaign report against brute-force
//! walkers: issue 8's bound is exactly what an ideal straight-line walker
//! that starts every target at the previous one uses; the strict bound is
//! never beaten by a walker that moves at most one step per period, wherever
//! in the previous target's ball it starts and wherever a bend puts it.

use hybrid_robot::campaign::{lower_bound_control_periods, strict_lower_bound_control_periods};
use nalgebra::Vector3;
use proptest::prelude::*;

const STEP: f64 = 3.0;

fn vec3(max: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-max..max, -max..max, -max..max).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A start point and a path of up to 12 targets, each within 40 mm of the last.
fn path() -> impl Strategy<Value = (Vector3<f64>, Vec<Vector3<f64>>)> {
    (vec3(100.0), prop::collection::vec(vec3(23.0), 1..12)).prop_map(|(start, steps)| {
        let mut p = start;
        let targets = steps
            .into_iter()
            .map(|d| {
                p += d;
                p
            })
            .collect();
        (start, targets)
    })
}

/// Steps of at most `STEP` straight at `target` from `x` until strictly
/// inside the ball of radius `r_th` (the reach test of eq. 18); returns the
/// periods used.
fn walk(mut x: Vector3<f64>, target: Vector3<f64>, r_th: f64) -> u64 {
    let mut n = 0;
    while (target - x).norm() >= r_th {
        let d = target - x;
        x += d * (STEP.min(d.norm()) / d.norm());
        n += 1;
    }
    n
}

proptest! {
    #[test]
    fn issue_8s_bound_is_the_ideal_walker_from_each_previous_target(
        (start, targets) in path(),
        r_th in 0.5f64..5.0,
    ) {
        // k: the fewest STEP-mm steps from the previous target after which
        // the distance left is at most r_th.
        let mut expected = 0;
        let mut prev = start;
        for t in &targets {
            let d = (t - prev).norm();
            let mut k = 0u64;
            while d - k as f64 * STEP > r_th {
                k += 1;
            }
            expected += k;
            prev = *t;
        }
        let n = targets.len();
        prop_assert_eq!(
            lower_bound_control_periods(start, &targets, n, r_th, STEP, &[]),
            expected
        );
        prop_assert!(
            strict_lower_bound_control_periods(start, &targets, n, r_th, STEP, &[])
                <= expected
        );
    }

    #[test]
    fn no_walker_beats_the_strict_bound(
        (start, targets) in path(),
        r_th in 0.5f64..5.0,
        offsets in prop::collection::vec((vec3(1.0), 0.0f64..1.0), 12),
        bends in prop::collection::vec(any::<bool>(), 12),
        tracked_cut in 0usize..12,
    ) {
        let tracked = targets.len() - tracked_cut.min(targets.len() - 1);
        let bend_targets: Vec<usize> = (1..=tracked).filter(|j| bends[j - 1]).collect();
        let mut x = start;
        let mut used = 0;
        for (j, t) in targets.iter().take(tracked).enumerate() {
            let n = walk(x, *t, r_th);
            if !bend_targets.contains(&(j + 1)) {
                used += n;
            }
            // Reached: an adversary puts the walker anywhere in the ball.
            let (dir, frac) = offsets[j];
            let dir = if dir.norm() > 1e-9 { dir.normalize() } else { Vector3::x() };
            x = t + dir * (frac * r_th * 0.999);
        }
        prop_assert!(
            used >= strict_lower_bound_control_periods(
                start, &targets, tracked, r_th, STEP, &bend_targets
            ),
            "used {} periods", used
        );
    }
}
