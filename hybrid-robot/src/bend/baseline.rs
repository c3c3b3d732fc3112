//! The test baseline: a uniform planar bend found by bisection.

use std::f64::consts::PI;
use std::time::Instant;

use super::{BendOutcome, BendProblem, BendResult, distance, l1_optimum};
use crate::arm::SphereAngles;

/// The test baseline: every sphere bent by the same `beta` in one plane
/// (`alpha = gamma = 0`, the sign of `beta` that of the start shape's mean
/// `beta`), found by bisection on the true chord so that `L1` is the largest
/// value not above the cap, `min(L_max1, d + L2 - m)`. It ignores the start
/// shape otherwise, and bends the last sphere too, although that sphere
/// turns only the elbow's frame and not the chord (the tests compare shape
/// changes with and without it). `Infeasible` when no uniform bend within
/// `beta_max` is short enough, or for bad input (with the error's text).
pub fn uniform_bend_baseline(problem: &BendProblem<'_>) -> BendOutcome {
    let clock = Instant::now();
    if let Err(e) = problem.validate() {
        return BendOutcome::Infeasible {
            reason: format!("bad input: {e}"),
        };
    }
    let link = problem.link;
    let n = link.num_spheres();
    let start = link.flat_angles();
    let mean_beta: f64 = link.angles().iter().map(|a| a.beta).sum();
    let sign = if mean_beta < 0.0 { -1.0 } else { 1.0 };
    let target = problem.cap_mm().min(link.max_length());
    let mut chain = link.clone();
    let mut chord_at = |beta: f64| {
        chain.set_angles(vec![SphereAngles::new(0.0, sign * beta, 0.0); n]);
        chain.effective_length()
    };
    // The uniform arc's chord falls monotonically on [0, 2 pi / N].
    let mut hi = problem.limits.beta_max.min(2.0 * PI / n as f64);
    let mut lo = 0.0;
    let mut iterations = 0u32;
    let shortest = chord_at(hi);
    let beta = if chord_at(0.0) <= target {
        0.0
    } else if shortest > target {
        return BendOutcome::Infeasible {
            reason: format!(
                "a uniform bend within beta_max = {:.4} rad shortens L1 only to \
                 {shortest:.3} mm, above the cap {target:.3} mm",
                problem.limits.beta_max
            ),
        };
    } else {
        // Invariant: chord(lo) > target >= chord(hi).
        while hi - lo > 1e-13 && iterations < 200 {
            let mid = 0.5 * (lo + hi);
            iterations += 1;
            if chord_at(mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    };
    chain.set_angles(vec![SphereAngles::new(0.0, sign * beta, 0.0); n]);
    BendOutcome::Converged(BendResult {
        angles: chain.angles().to_vec(),
        l1_before_mm: link.effective_length(),
        l1_mm: chain.effective_length(),
        l1_optimum_mm: l1_optimum(problem),
        iterations,
        solve_time_s: clock.elapsed().as_secs_f64(),
        shape_change_rad: distance(&chain.flat_angles(), &start),
    })
}
