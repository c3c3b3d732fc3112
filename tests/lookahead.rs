//! The steps of the default and oracle: the whole-period planner
//! (`controller::plan`, the default) and the one-target lookahead
//! (`controller::law::lookahead_step`, `plan_horizon = 0`). What each
//! guarantees for one period, and what each costs on the campaign's inside
//! paths with exact motion, against the path bound (which no walker of 3 mm
//! periods may beat: that part of the tests would catch a wrong bound) and
//! against the aimed step.

use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::campaign::{self, CampaignSettings, PathKind, generate_path, index_of_position};
use hybrid_robot::controller::law::lookahead_step;
use hybrid_robot::controller::plan::{PeriodPlanner, nearest_in_lens};
use nalgebra::Vector3;
use proptest::prelude::*;
use std::sync::OnceLock;

fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

proptest! {
    /// At most one step long; entering the ball when one step can; with no
    /// next target or a zero radius, straight at the ball's nearest point.
    #[test]
    fn one_period_of_lookahead(
        x in prop::array::uniform3(-50.0f64..50.0),
        t in prop::array::uniform3(-50.0f64..50.0),
        n in prop::array::uniform3(-50.0f64..50.0),
        radius in 0.0f64..5.0,
        step in 0.1f64..5.0,
    ) {
        let (x, t, n) = (v(x), v(t), v(n));
        let s = lookahead_step(&x, &t, Some(&n), radius, step);
        prop_assert!(s.iter().all(|c| c.is_finite()));
        prop_assert!(s.norm() <= step * (1.0 + 1e-12));
        let d = (t - x).norm();
        if d <= radius + step {
            prop_assert!((x + s - t).norm() <= radius * (1.0 + 1e-9) + 1e-9, "not in the ball");
        } else {
            // Heading for the ball: the distance to it falls by the step, up to
            // the turn towards the entry point.
            prop_assert!((x + s - t).norm() < d);
        }
        let alone = lookahead_step(&x, &t, None, radius, step);
        let aimed = (t - x) * ((d - radius).max(0.0).min(step) / d.max(1e-300));
        prop_assert!((alone - aimed).norm() <= 1e-9 * (1.0 + d));
        if radius == 0.0 {
            prop_assert!((lookahead_step(&x, &t, Some(&n), 0.0, step) - aimed).norm() <= 1e-9 * (1.0 + d));
        }
    }
}

/// Periods an exact-motion walker of `step_fn` needs to enter the 3 mm ball
/// of every target in order.
fn walk(
    start: Vector3<f64>,
    pts: &[Vector3<f64>],
    step_fn: &dyn Fn(&Vector3<f64>, usize) -> Vector3<f64>,
) -> u64 {
    let mut x = start;
    let mut n = 0u64;
    for (j, t) in pts.iter().enumerate() {
        while (x - t).norm() >= 3.0 {
            x += step_fn(&x, j);
            n += 1;
            assert!(n < 1_000_000, "the walker does not arrive");
        }
    }
    n
}

/// The start, and per path its position, its targets and its bound.
type InsidePaths = (Vector3<f64>, Vec<(u64, Vec<Vector3<f64>>, u64)>);

/// The start and the 1,000 inside paths of the seed-0 campaign, each with
/// its campaign position and its path bound (3 mm balls, 3 mm steps),
/// computed once for the tests that walk them.
fn inside_paths() -> &'static InsidePaths {
    static PATHS: OnceLock<InsidePaths> = OnceLock::new();
    PATHS.get_or_init(|| {
        let settings = CampaignSettings::default();
        let arm = DeformableArm::new(ArmConfig::default()).unwrap();
        let start = arm.points().end_effector;
        let paths = (0..2000u64)
            .filter_map(|pos| {
                let index = index_of_position(pos, &settings.kinds).unwrap();
                let path = generate_path(&arm, 0, index, 20);
                (path.kind == PathKind::Inside).then(|| {
                    let pts: Vec<Vector3<f64>> = path.points().to_vec();
                    let b = campaign::path_bound(&start, &pts, 3.0, 3.0)
                        .unwrap()
                        .periods;
                    (pos, pts, b)
                })
            })
            .collect();
        (start, paths)
    })
}

/// On the 1,000 inside paths of the seed-0 campaign, with exact 3 mm
/// periods: the lookahead walker never beats the path bound (a proof for
/// every such walker), needs fewer periods than the walker aimed at each
/// target's centre on every path, and 1.117x the bound in all.
#[test]
fn with_exact_motion_lookahead_needs_fewer_periods_than_the_aimed_step_and_never_beats_the_bound() {
    let (start, paths) = inside_paths();
    let (start, count) = (*start, paths.len());
    let (mut ahead, mut aimed, mut bound) = (0u64, 0u64, 0u64);
    for (pos, pts, b) in paths {
        let (pos, b) = (*pos, *b);
        let a = walk(start, pts, &|x, j| {
            lookahead_step(x, &pts[j], pts.get(j + 1), 2.999, 3.0)
        });
        let c = walk(start, pts, &|x, j| {
            let d = pts[j] - x;
            d * (d.norm().min(3.0) / d.norm())
        });
        assert!(a >= b, "path {pos}: {a} periods beat the bound {b}");
        assert!(a <= c, "path {pos}: lookahead {a} > aimed {c}");
        ahead += a;
        aimed += c;
        bound += b;
    }
    assert_eq!(count, 1000);
    let ratio = ahead as f64 / bound as f64;
    assert!(
        (1.11..1.12).contains(&ratio),
        "lookahead {ahead} / bound {bound} = {ratio}"
    );
    assert!(
        aimed > ahead + ahead / 10,
        "aimed {aimed}, lookahead {ahead}"
    );
}

proptest! {
    /// The lens point lies in both balls and meets the optimality
    /// conditions of `min |z - q|` over their intersection: `q - z` is a
    /// non-negative combination of the outward normals `z - c1`, `z - c2`
    /// of the spheres it lies on (a convex problem, so this is the
    /// optimum); `None` only when the balls are apart.
    #[test]
    fn the_lens_point_is_the_nearest_common_point(
        c1 in prop::array::uniform3(-10.0f64..10.0),
        c2 in prop::array::uniform3(-10.0f64..10.0),
        q in prop::array::uniform3(-30.0f64..30.0),
        r1 in 0.1f64..8.0,
        r2 in 0.1f64..12.0,
    ) {
        let (c1, c2, q) = (v(c1), v(c2), v(q));
        let tol = 1e-7 * (1.0 + r1 + r2 + q.norm());
        let Some(z) = nearest_in_lens(&c1, r1, &c2, r2, &q) else {
            prop_assert!((c1 - c2).norm() > r1 + r2 - tol);
            return Ok(());
        };
        prop_assert!((z - c1).norm() <= r1 + tol && (z - c2).norm() <= r2 + tol);
        let g = q - z;
        if g.norm() <= tol {
            return Ok(());
        }
        let on1 = (z - c1).norm() >= r1 - tol;
        let on2 = (z - c2).norm() >= r2 - tol;
        let normals: Vec<Vector3<f64>> = [(on1, z - c1), (on2, z - c2)]
            .into_iter()
            .filter_map(|(on, n)| on.then_some(n))
            .collect();
        prop_assert!(!normals.is_empty(), "q - z = {g:?} with z inside both balls");
        // Least squares for the multipliers, then the residual and signs.
        let m = nalgebra::DMatrix::from_columns(
            &normals.iter().map(|n| nalgebra::DVector::from_column_slice(n.as_slice())).collect::<Vec<_>>(),
        );
        let rhs = nalgebra::DVector::from_column_slice(g.as_slice());
        let Ok(lambda) = m.clone().svd(true, true).solve(&rhs, 1e-12) else {
            return Ok(());
        };
        let residual = (&m * &lambda - &rhs).norm();
        prop_assert!(residual <= 1e-6 * (1.0 + g.norm()), "q - z is no combination of the normals: {residual}");
        prop_assert!(lambda.iter().all(|&l| l >= -1e-6), "a negative multiplier: {lambda:?}");
    }

    /// The planned step is finite and at most one step long; with one
    /// target that one step can reach, it enters the ball.
    #[test]
    fn one_period_of_the_planner(
        x in prop::array::uniform3(-50.0f64..50.0),
        ts in prop::collection::vec(prop::array::uniform3(-50.0f64..50.0), 1..6),
        radius in 0.0f64..5.0,
        step in 0.1f64..5.0,
        horizon in 1usize..6,
    ) {
        let x = v(x);
        let ts: Vec<Vector3<f64>> = ts.into_iter().map(v).collect();
        let s = PeriodPlanner::new(horizon).step(&x, &ts, radius, step);
        prop_assert!(s.iter().all(|c| c.is_finite()));
        prop_assert!(s.norm() <= step * (1.0 + 1e-12));
        let alone = PeriodPlanner::new(horizon).step(&x, &ts[..1], radius, step);
        if (ts[0] - x).norm() <= radius + step * (1.0 - 1e-6) {
            prop_assert!((x + alone - ts[0]).norm() <= radius * (1.0 + 1e-9) + 1e-9, "not in the ball");
        } else {
            prop_assert!((x + alone - ts[0]).norm() < (x - ts[0]).norm());
        }
    }
}

/// On the same 1,000 inside paths with exact 3 mm periods, into balls of
/// 2.9 mm: the planner never beats the path bound, needs fewer periods
/// than the one-target lookahead, and 1.079x the bound in all.
#[test]
fn with_exact_motion_the_planner_needs_fewer_periods_than_the_lookahead_and_never_beats_the_bound()
{
    let (start, paths) = inside_paths();
    let (start, count) = (*start, paths.len());
    let planner = PeriodPlanner::default();
    let (mut ahead, mut planned, mut bound) = (0u64, 0u64, 0u64);
    for (pos, pts, b) in paths {
        let (pos, b) = (*pos, *b);
        let a = walk(start, pts, &|x, j| {
            lookahead_step(x, &pts[j], pts.get(j + 1), 2.9, 3.0)
        });
        let p = walk(start, pts, &|x, j| planner.step(x, &pts[j..], 2.9, 3.0));
        assert!(p >= b, "path {pos}: {p} periods beat the bound {b}");
        ahead += a;
        planned += p;
        bound += b;
    }
    assert_eq!(count, 1000);
    let ratio = planned as f64 / bound as f64;
    assert!(
        (1.07..1.09).contains(&ratio),
        "planner {planned} / bound {bound} = {ratio}"
    );
    assert!(
        ahead > planned + planned / 25,
        "lookahead {ahead}, planner {planned}"
    );
}
