//! The paper's theorems as stated, checked against the simulated arm and on
//! the controller's automaton, and what holds of them and what does not:
//!
//! - Theorem 1 ("each J_i is perpendicular to the error at the point closest
//!   to an unreachable target"), at closest points found by a search that
//!   never reads the Jacobian ([`global_closest`]: the distance on a grid
//!   over the four joints within their limits, spacing pi/24, then a compass
//!   search from the grid's eight best local minima). The search's last poll
//!   bounds every `J_i . e` ([`certify`]), and with the true J every column
//!   is perpendicular to the error within that bound (cosine tolerances up
//!   to 9.9e-6) beyond the outer reach and in the inner hole (Type 2's first
//!   target among them), for the initial arm and after Type 2's first bend;
//!   with J-hat as JEM estimates it there, as closely as its probe moves
//!   allow. The Levenberg-Marquardt search of the first version of these
//!   tests ([`closest_point`], from the arm's joints) agrees where it finds
//!   the closest point and never finds a closer one; at 3 of the 18 targets
//!   it stops at a point of the joint box 25 to 459 mm farther away.
//! - Theorem 1 fails where a joint limit holds the closest point: on an arm
//!   whose elbow may fold to 2 rad only (its inner boundary needs 2.309), the
//!   closest point to every target in the hole has the elbow at its limit,
//!   and the elbow's column has cosine 0.578 with the error, pointing past
//!   the limit (the KKT condition), while the free joints' columns are
//!   perpendicular. Eq. 6 still holds there.
//! - Theorem 2 ("the end effector is driven to a ball of radius a round the
//!   target, or to the point closest to it; the distance decreases at a rate
//!   no slower than |a (1 - epsilon_max)|, where epsilon_max < 1") on the
//!   automaton itself (the paper's semantics, exact camera, 64 reachable
//!   single targets): every DSM period that eq. 19 accepts closes the
//!   distance by a (1 - epsilon_max) or more (the least, 1.07 times that with
//!   epsilon_max = 0.5 and 1.79 times with 0.9), and every run reaches its
//!   target, also with r_th = 0.5 mm, the ball of radius a. The rate fails
//!   outside the periods eq. 19 accepts: a period it rejects has already
//!   moved the arm, up to 21.2 mm away from the target, by eq. 14's
//!   null-space term taken whole (without it no rejected period moves
//!   away); JEM's probe moves take the end effector up to 3.5 mm away; and
//!   inside the ball of radius a, eq. 13's step overshoots, so that with
//!   r_th = 0.2 mm < a some runs never reach r_th. With the paper's
//!   epsilon_max = 1.5 the premise fails, and eq. 19 accepts periods that
//!   move away.
//! - The use of eq. 6 as a test for unreachability (Q1): a reachable
//!   counterexample, found by a seeded search
//!   (`hybrid_robot_testkit::theorems`; the README prints it).

use hybrid_robot::arm::{ArmConfig, Camera, DeformableArm, LinkId, SphereAngles};
use hybrid_robot::automaton::{Termination, TraceLevel};
use hybrid_robot::controller::law::{self, alignment_sum, eq6_holds};
use hybrid_robot::controller::oracle::true_jacobian;
use hybrid_robot::controller::{
    ControllerMode, ControllerParams, KfMode, KfState, MAX_DSM_PERIODS_PER_VISIT, Outcome,
    PeriodRecord, Plant, RunConfig, run,
};

use hybrid_robot_testkit::theorems::{self, PHI_MAX, unit};
use nalgebra::{Matrix3x4, Vector3, Vector4};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

fn arm() -> DeformableArm {
    DeformableArm::new(ArmConfig::default()).unwrap()
}

/// The arm after Type 2's first bend: link 1 shortened to a uniform planar
/// arc of about 380 mm (what eq. 23 gives for target 1 with the default margin).
fn shortened_arm() -> DeformableArm {
    let mut a = arm();
    let n = a.config().link1.spheres;
    let beta = 0.115;
    a.bend_link(LinkId::Link1, vec![SphereAngles::new(0.0, beta, 0.0); n])
        .unwrap();
    a
}

/// The elbow limit of [`narrow_elbow_arm`], rad: below 2.309, the fold at
/// which the default arm's elbow-to-tool vector points back at r0 and its
/// inner boundary is met (spec/arm.toml).
const NARROW_ELBOW: f64 = 2.0;

/// The default arm with the elbow limited to +-[`NARROW_ELBOW`]: it cannot
/// fold as far as its inner boundary needs, so for a target in the hole
/// round the base the closest point has the elbow at its limit.
fn narrow_elbow_arm() -> DeformableArm {
    let mut c = ArmConfig::default();
    c.theta_min[2] = -NARROW_ELBOW;
    c.theta_max[2] = NARROW_ELBOW;
    DeformableArm::new(c).unwrap()
}

/// The state of a controller of `params` with `arm` at `theta`, tracking `target`.
fn state_at(
    arm: &DeformableArm,
    theta: Vector4<f64>,
    target: Vector3<f64>,
    params: ControllerParams,
) -> KfState {
    let mut arm = arm.clone();
    arm.command(theta);
    KfState::new(
        Plant {
            arm,
            camera: Camera::exact(),
        },
        Arc::new(params),
        Arc::new(vec![target]),
        None,
    )
}

fn paper() -> ControllerParams {
    ControllerParams {
        mode: ControllerMode::Paper,
        ..ControllerParams::default()
    }
}

/// A seeded source of draws from proptest strategies.
fn seeded(seed: u8) -> TestRunner {
    TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

fn draw<S: Strategy>(runner: &mut TestRunner, s: S) -> S::Value {
    s.new_tree(runner).unwrap().current()
}

// ------------------------------------------------------------------ Theorem 1

/// Levenberg-Marquardt on `|target - fk(theta)|^2` projected onto the joint
/// box (a joint at a limit whose gradient points outward is held there),
/// from each of `starts`, run until the step vanishes; the best end. The
/// closest-point search the first version of these tests used; here it is
/// only compared with [`global_closest`], whose answer the checks use.
fn closest_point(
    arm: &DeformableArm,
    target: Vector3<f64>,
    starts: &[Vector4<f64>],
) -> Vector4<f64> {
    let cfg = arm.config();
    let lo = Vector4::from(cfg.theta_min);
    let hi = Vector4::from(cfg.theta_max);
    let cost = |t: &Vector4<f64>| (target - arm.end_effector_at(t)).norm_squared();
    let mut best = (f64::INFINITY, starts[0]);
    for &start in starts {
        let mut theta = start;
        let mut f = cost(&theta);
        let mut mu = 1e-3;
        'descent: for _ in 0..2000 {
            let j = true_jacobian(arm, &theta);
            let g = j.transpose() * (target - arm.end_effector_at(&theta));
            let held: Vec<bool> = (0..4)
                .map(|i| (theta[i] <= lo[i] && g[i] < 0.0) || (theta[i] >= hi[i] && g[i] > 0.0))
                .collect();
            let mut h = j.transpose() * j;
            let mut rhs = g;
            for i in 0..4 {
                if held[i] {
                    for k in 0..4 {
                        h[(i, k)] = 0.0;
                        h[(k, i)] = 0.0;
                    }
                    h[(i, i)] = 1.0;
                    rhs[i] = 0.0;
                }
            }
            loop {
                let mut a = h;
                for i in 0..4 {
                    a[(i, i)] += mu * h[(i, i)].max(1e-9);
                }
                let Some(step) = a.lu().solve(&rhs) else {
                    break 'descent;
                };
                let next = (theta + step).zip_zip_map(&lo, &hi, |t, l, h| t.clamp(l, h));
                let fn_ = cost(&next);
                if fn_ < f {
                    let moved = (next - theta).amax();
                    theta = next;
                    f = fn_;
                    mu = (mu / 3.0).max(1e-12);
                    if moved < 1e-13 {
                        break 'descent;
                    }
                    break;
                }
                mu *= 4.0;
                if mu > 1e12 {
                    break 'descent;
                }
            }
        }
        if f < best.0 {
            best = (f, theta);
        }
    }
    best.1
}

/// Spacing of the global grid, rad: each joint's range in steps of at most
/// pi/24 (7.5 degrees): 4.76 million joint vectors within the default
/// limits, 3.54 million with [`narrow_elbow_arm`]'s.
const GRID_STEP: f64 = PI / 24.0;

/// The grid's local minima (no better axis neighbour) that are refined, best first.
const GRID_STARTS: usize = 8;

/// The pattern search stops when a poll of this step or less finds nothing
/// better, rad.
const POLL_STOP: f64 = 1e-6;

/// A bound on the rounding error of one coordinate of
/// `DeformableArm::end_effector_at`, mm: about 400 units in the last place
/// of the arm's coordinates (under 1,200 mm), for some fifty operations.
const FK_ROUNDING_MM: f64 = 1e-10;

/// The central-difference step of `true_jacobian`, rad.
const JACOBIAN_STEP_RAD: f64 = 1e-5;

/// One joint's range as the search treats it.
#[derive(Debug, Clone, Copy)]
struct JointRange {
    lo: f64,
    hi: f64,
    /// The range is a full turn or more: its limits bound no pose (theta and
    /// theta + 2 pi put the arm in the same pose), so the search wraps the
    /// joint into [-pi, pi) instead of stopping it.
    periodic: bool,
}

fn joint_ranges(arm: &DeformableArm) -> [JointRange; 4] {
    let c = arm.config();
    std::array::from_fn(|i| JointRange {
        lo: c.theta_min[i],
        hi: c.theta_max[i],
        periodic: c.theta_max[i] - c.theta_min[i] >= 2.0 * PI,
    })
}

fn wrap(t: f64) -> f64 {
    (t + PI).rem_euclid(2.0 * PI) - PI
}

/// The point closest to a target as the global search found it.
#[derive(Debug, Clone, Copy)]
struct Closest {
    theta: Vector4<f64>,
    /// The step of the final poll, which found no better point, rad.
    step: f64,
}

/// Compass search with expansion on `|target - fk(theta)|^2` from `start`:
/// each poll tries `+-s` along every joint (a periodic joint wrapped, a
/// bounded one clamped to its limits) and moves to the best point found,
/// doubling `s` (up to the grid step); a poll that finds nothing better
/// halves `s`, and one of step [`POLL_STOP`] or less that finds nothing ends
/// the search. It reads only the cost, never its gradient, so its stopping
/// rule says nothing of the Jacobian.
fn pattern_search(
    arm: &DeformableArm,
    target: Vector3<f64>,
    start: Vector4<f64>,
    ranges: &[JointRange; 4],
) -> Closest {
    let cost = |t: &Vector4<f64>| (target - arm.end_effector_at(t)).norm_squared();
    let moved = |t: &Vector4<f64>, i: usize, d: f64| {
        let mut n = *t;
        let r = ranges[i];
        n[i] = if r.periodic {
            wrap(n[i] + d)
        } else {
            (n[i] + d).clamp(r.lo, r.hi)
        };
        n
    };
    let (mut theta, mut f, mut s) = (start, cost(&start), GRID_STEP / 2.0);
    for _ in 0..100_000 {
        let mut best = (f, theta);
        for i in 0..4 {
            for d in [s, -s] {
                let n = moved(&theta, i, d);
                let fn_ = cost(&n);
                if fn_ < best.0 {
                    best = (fn_, n);
                }
            }
        }
        if best.0 < f {
            (f, theta) = best;
            s = (2.0 * s).min(GRID_STEP);
        } else if s <= POLL_STOP {
            return Closest { theta, step: s };
        } else {
            s /= 2.0;
        }
    }
    panic!("the pattern search did not stop from {start:?} towards {target:?}");
}

/// The point of `arm`'s workspace closest to `target`, found without the
/// Jacobian: the distance at every point of a grid over the four joints
/// within their limits (spacing at most [`GRID_STEP`], a periodic joint
/// over one turn, a bounded one from limit to limit), then
/// [`pattern_search`] from the [`GRID_STARTS`] best of the grid's local
/// minima; the best end.
fn global_closest(arm: &DeformableArm, target: Vector3<f64>) -> Closest {
    let ranges = joint_ranges(arm);
    let axes: Vec<Vec<f64>> = ranges
        .iter()
        .map(|r| {
            if r.periodic {
                let n = (2.0 * PI / GRID_STEP).ceil() as usize;
                (0..n)
                    .map(|k| -PI + k as f64 * 2.0 * PI / n as f64)
                    .collect()
            } else {
                let n = ((r.hi - r.lo) / GRID_STEP).ceil() as usize;
                (0..=n)
                    .map(|k| r.lo + k as f64 * (r.hi - r.lo) / n as f64)
                    .collect()
            }
        })
        .collect();
    let n: [usize; 4] = std::array::from_fn(|a| axes[a].len());
    let stride = [n[1] * n[2] * n[3], n[2] * n[3], n[3], 1];
    let mut f = Vec::with_capacity(n.iter().product());
    for &a in &axes[0] {
        for &b in &axes[1] {
            for &c in &axes[2] {
                for &d in &axes[3] {
                    let t = Vector4::new(a, b, c, d);
                    f.push((target - arm.end_effector_at(&t)).norm_squared());
                }
            }
        }
    }
    let mut minima: Vec<(f64, [usize; 4])> = Vec::new();
    for (idx, &v) in f.iter().enumerate() {
        let k: [usize; 4] = std::array::from_fn(|a| idx / stride[a] % n[a]);
        let lowest = (0..4).all(|a| {
            [-1i64, 1].into_iter().all(|step| {
                let m = k[a] as i64 + step;
                let m = if ranges[a].periodic {
                    m.rem_euclid(n[a] as i64)
                } else if m < 0 || m >= n[a] as i64 {
                    return true;
                } else {
                    m
                };
                v <= f[idx - k[a] * stride[a] + m as usize * stride[a]]
            })
        });
        if lowest {
            minima.push((v, k));
        }
    }
    minima.sort_by(|x, y| x.0.total_cmp(&y.0));
    minima
        .iter()
        .take(GRID_STARTS)
        .map(|&(_, k)| {
            let start = Vector4::from_fn(|a, _| axes[a][k[a]]);
            pattern_search(arm, target, start, &ranges)
        })
        .min_by(|x, y| {
            let d = |c: &Closest| (target - arm.end_effector_at(&c.theta)).norm_squared();
            d(x).total_cmp(&d(y))
        })
        .expect("the grid has a lowest point")
}

/// What the final poll of [`pattern_search`] proves about the Jacobian at
/// the point it found.
#[derive(Debug, Clone)]
struct Certificate {
    theta: Vector4<f64>,
    /// `target - fk(theta)`.
    error: Vector3<f64>,
    /// The true Jacobian there.
    jacobian: Matrix3x4<f64>,
    /// A bound on `|J_i . error|` for a joint the poll moved both ways; for
    /// a joint at a limit, on how far `J_i . error` may lie on the side of
    /// the limit's interior (see [`certify`]).
    bound: [f64; 4],
    /// Whether the poll moved joint i both ways (not held by a limit).
    two_sided: [bool; 4],
}

impl Certificate {
    fn dot(&self, i: usize) -> f64 {
        self.jacobian.column(i).dot(&self.error)
    }

    fn cos(&self, i: usize) -> f64 {
        self.dot(i) / (self.jacobian.column(i).norm() * self.error.norm())
    }

    /// The bound on `|cos|` that [`Certificate::bound`] gives for column i.
    fn cos_tolerance(&self, i: usize) -> f64 {
        self.bound[i] / (self.jacobian.column(i).norm() * self.error.norm())
    }
}

/// The bound the final poll gives on each `J_i . e`, `e = target - fk`.
///
/// Moving joint i alone turns the end effector on a circle of radius
/// `rho = |J_i|` about the joint's axis, so along the poll's segment `|J_i|`
/// stays `rho`, `|d2 fk / d theta_i2| = rho`, and `f = |target - fk|^2` has
/// `|f''| <= M = 2 rho (rho + |e| + rho s)`. The poll found `f(theta +- s
/// e_i) >= f(theta)` as computed, each value within `delta = 2 sqrt(3) |e|
/// eta + 3 eta^2 + 4 eps f` of the true one (`eta` = [`FK_ROUNDING_MM`]), so
/// by Taylor `-+ f' s <= M s^2 / 2 + 2 delta`, and with `f' = -2 J_i . e`:
/// `|J_i . e| <= rho (rho + |e| + rho s) s / 2 + delta / s`, plus what the
/// central differences of `true_jacobian` may be off by, `|e| (sqrt(3) eta
/// / h + h^2 rho / 6)`. A joint held by a limit was polled on one side only:
/// the same bound then holds for `J_i . e` on the side of that poll only.
fn certify(arm: &DeformableArm, target: Vector3<f64>, c: &Closest) -> Certificate {
    let ranges = joint_ranges(arm);
    let theta = c.theta;
    let error = target - arm.end_effector_at(&theta);
    let jacobian = true_jacobian(arm, &theta);
    let (e, s, eta, h) = (error.norm(), c.step, FK_ROUNDING_MM, JACOBIAN_STEP_RAD);
    let delta = 2.0 * 3f64.sqrt() * e * eta + 3.0 * eta * eta + 4.0 * f64::EPSILON * e * e;
    let bound = std::array::from_fn(|i| {
        let rho = jacobian.column(i).norm() * (1.0 + 1e-9) + 3f64.sqrt() * eta / h;
        rho * (rho + e + rho * s) * s / 2.0
            + delta / s
            + e * (3f64.sqrt() * eta / h + h * h * rho / 6.0)
    });
    let two_sided = std::array::from_fn(|i| {
        let r = ranges[i];
        r.periodic || (theta[i] - s >= r.lo && theta[i] + s <= r.hi)
    });
    Certificate {
        theta,
        error,
        jacobian,
        bound,
        two_sided,
    }
}

/// Whether every bounded joint (its range less than a turn) is at least
/// `margin` rad inside its limits: Theorem 1's closest point is interior.
fn interior(arm: &DeformableArm, theta: &Vector4<f64>, margin: f64) -> bool {
    joint_ranges(arm)
        .iter()
        .enumerate()
        .all(|(i, r)| r.periodic || (theta[i] > r.lo + margin && theta[i] < r.hi - margin))
}

/// The cosine tolerance the checks require of a certificate for a column
/// that moves the end effector, so that a column 1e-4 rad or more off
/// perpendicular fails them (the certificates measured give up to 9.9e-6).
const COS_TOLERANCE_MAX: f64 = 1e-4;

/// Theorem 1 at the closest point to `target` that [`global_closest`]
/// finds on `arm`: the point is interior (every bounded joint 0.05 rad or
/// more inside its limits), the target is out of reach (by 20 mm or more),
/// every column of the true J is perpendicular to the error within the
/// final poll's bound, the bound is tight (a cosine tolerance under
/// [`COS_TOLERANCE_MAX`] for every column at least a thousandth as long as
/// the longest), [`check_against_closest_point`] holds, and with J-hat as
/// JEM estimates it there every column is as close to perpendicular as its
/// probe moves allow; eq. 6 holds with J and with J-hat.
fn check_theorem1_interior(arm: &DeformableArm, target: Vector3<f64>) {
    let found = global_closest(arm, target);
    let c = certify(arm, target, &found);
    let theta = c.theta;
    let d = c.error.norm();
    assert!(
        interior(arm, &theta, 0.05),
        "closest point {theta:?} to {target:?} is not interior"
    );
    assert!(d > 20.0, "the target is unreachable: {d:.1} mm");
    let longest = c
        .jacobian
        .column_iter()
        .map(|j| j.norm())
        .fold(0.0, f64::max);
    for i in 0..4 {
        assert!(c.two_sided[i], "joint {i} polled both ways at {theta:?}");
        assert!(
            c.dot(i).abs() <= c.bound[i],
            "J_{i} . e = {} beyond the poll's bound {} at {theta:?}, target {target:?}",
            c.dot(i),
            c.bound[i]
        );
        if c.jacobian.column(i).norm() > 1e-3 * longest {
            assert!(
                c.cos_tolerance(i) < COS_TOLERANCE_MAX,
                "the poll's tolerance {} for column {i}",
                c.cos_tolerance(i)
            );
        }
    }
    assert!(eq6_holds(&c.jacobian, &c.error, PHI_MAX));
    check_against_closest_point(arm, target, d);
    // J-hat as the controller has it there: four probe moves of 0.005 rad.
    let mut x = state_at(arm, theta, target, paper());
    x.jacobian_estimate();
    let dx_seen = target - x.seen().end_effector;
    let cos_hat = largest_cos(x.jacobian(), &dx_seen);
    // The probe moves leave the arm `shift` from the closest point, which
    // tilts the error the controller sees by up to shift / |dx|; moving the
    // four joints by 0.005 rad each in turn turns each column by at most
    // their sum, 0.02 rad (a forward difference adds half a move).
    let shift = (x.seen().end_effector - arm.end_effector_at(&theta)).norm();
    let allowed = shift / dx_seen.norm() + 0.02;
    assert!(
        cos_hat < allowed,
        "J-hat: |cos| {cos_hat} (allowed {allowed}) at joints {theta:?}"
    );
    assert!(x.q1(), "eq. 6 holds with J-hat");
}

/// The largest `|cos|` of the angle between a column of `j` and `dx`. A
/// column shorter than a thousandth of the longest is skipped: its joint
/// does not move the end effector there, so it is perpendicular to every
/// error, and the cosine of a probed column of noise says nothing.
fn largest_cos(j: &Matrix3x4<f64>, dx: &Vector3<f64>) -> f64 {
    let longest = j.column_iter().map(|c| c.norm()).fold(0.0, f64::max);
    j.column_iter()
        .filter(|c| c.norm() > 1e-3 * longest)
        .map(|c| (c.dot(dx) / (c.norm() * dx.norm())).abs())
        .fold(0.0, f64::max)
}

/// [`closest_point`] from the arm's joints against the global search's
/// distance `d`: it never finds a closer point (to 1e-6 mm), and where it
/// ends farther it has stopped with a joint held at a limit (the elbow's,
/// or a full turn's, which bounds no pose but is a wall to it): a
/// stationary point of the joint box that is not the closest point, and a
/// case the first version of these tests dropped as not interior.
fn check_against_closest_point(arm: &DeformableArm, target: Vector3<f64>, d: f64) {
    let lm = closest_point(arm, target, &[arm.joints()]);
    let d_lm = (target - arm.end_effector_at(&lm)).norm();
    assert!(
        d_lm >= d - 1e-6,
        "closest_point {d_lm} mm, the global search {d} mm"
    );
    if d_lm > d + 1e-6 {
        let cfg = arm.config();
        assert!(
            (0..4).any(|i| lm[i] <= cfg.theta_min[i] || lm[i] >= cfg.theta_max[i]),
            "closest_point stops {d_lm} mm away at {lm:?}, the global search {d} mm"
        );
    }
}

/// Targets `r0 + u d`, `u` a seeded unit vector and `d` drawn from `range`.
fn targets_about_r0(
    arm: &DeformableArm,
    seed: u8,
    n: usize,
    range: std::ops::Range<f64>,
) -> Vec<Vector3<f64>> {
    let mut runner = seeded(seed);
    let r0 = arm.points().r0;
    (0..n)
        .map(|_| {
            let u = draw(&mut runner, unit());
            r0 + u * draw(&mut runner, range.clone())
        })
        .collect()
}

/// Theorem 1 beyond the outer reach, where the closest point has the arm
/// stretched towards the target (elbow at -0.833 rad on the initial arm,
/// -1.465 after the bend): 3 seeded targets 850-1000 mm from r0 per arm.
/// Measured: largest `|cos|` 2.9e-6 against tolerances up to 9.8e-6; from
/// the arm's joints [`closest_point`] stops 459 and 295 mm farther than the
/// global search at 2 of the 3 targets for the bent arm, with the elbow held
/// at its limit 6 pi / 7.
#[test]
fn theorem1_holds_beyond_the_outer_reach_at_closest_points_of_a_global_search() {
    for a in [arm(), shortened_arm()] {
        for target in targets_about_r0(&a, 11, 3, 850.0..1000.0) {
            check_theorem1_interior(&a, target);
        }
    }
}

/// Theorem 1 at the inner boundary: Type 2's first target [-100, 200, 300]
/// (141 mm from r0; 96.75 mm from its closest point on the initial arm,
/// 69.91 mm after the bend) and 3 seeded targets 20-180 mm from r0, for the
/// initial arm and after Type 2's first bend. On this arm the closest point
/// is interior (the elbow at 2.309 rad, 0.38 inside its limit; 1.676 after
/// the bend). Measured: largest `|cos|` 1.2e-6 against tolerances up to
/// 9.9e-6, and [`closest_point`] agrees at all 8.
#[test]
fn theorem1_holds_in_the_inner_hole_at_closest_points_of_a_global_search() {
    let type2_first = Vector3::new(-100.0, 200.0, 300.0);
    for a in [arm(), shortened_arm()] {
        let mut targets = targets_about_r0(&a, 12, 3, 20.0..180.0);
        targets.push(type2_first);
        for target in targets {
            check_theorem1_interior(&a, target);
        }
    }
}

/// Theorem 1 where a joint limit holds the closest point. On
/// [`narrow_elbow_arm`] the elbow cannot fold to 2.309 rad, where the default
/// arm meets its inner boundary, so for Type 2's first target and 3 seeded
/// targets in the hole (20-180 mm from r0) the global search's closest point
/// has the elbow at its limit. There the theorem's claim fails for the
/// elbow's column: its cosine with the error is 0.578 at all 4 (asserted
/// above 0.5), with the sign of the KKT condition (moving the elbow past its
/// limit would bring the end effector closer; `J_3 . e` is 18,000-26,800
/// mm^2/rad against a poll bound of about 0.1), while the columns of the
/// free joints are perpendicular to the error within the poll's bound
/// (largest `|cos|` 3.9e-7). Eq. 6 holds there all the same: its sum, 0.578,
/// is below n cos(phi_max) = 1.035.
#[test]
fn theorem1_fails_at_a_joint_limit_the_blocked_elbows_column_is_not_perpendicular() {
    let a = narrow_elbow_arm();
    let elbow = 2;
    let mut targets = targets_about_r0(&a, 13, 3, 20.0..180.0);
    targets.push(Vector3::new(-100.0, 200.0, 300.0));
    for target in targets {
        let found = global_closest(&a, target);
        let c = certify(&a, target, &found);
        let theta = c.theta;
        let at_upper = theta[elbow] == NARROW_ELBOW;
        assert!(
            at_upper || theta[elbow] == -NARROW_ELBOW,
            "the elbow stops at its limit: {theta:?} towards {target:?}"
        );
        assert!(!c.two_sided[elbow]);
        assert!(
            c.error.norm() > 20.0,
            "unreachable: {:.1} mm",
            c.error.norm()
        );
        for i in (0..4).filter(|&i| i != elbow) {
            assert!(c.two_sided[i], "joint {i} is free at {theta:?}");
            assert!(
                c.dot(i).abs() <= c.bound[i],
                "free joint {i}: J_i . e = {} beyond {}",
                c.dot(i),
                c.bound[i]
            );
            assert!(c.cos_tolerance(i) < COS_TOLERANCE_MAX);
        }
        // KKT: the blocked column points past the limit, towards the target.
        let outward = if at_upper { 1.0 } else { -1.0 };
        let cos = c.cos(elbow);
        assert!(
            outward * cos > 0.5,
            "blocked elbow: cos {cos} (outward {outward}) towards {target:?}"
        );
        assert!(outward * c.dot(elbow) >= -c.bound[elbow]);
        // Eq. 6 still holds there with the true J: its slack n cos(phi_max)
        // = 1.035 takes the blocked column's cosine.
        assert!(eq6_holds(&c.jacobian, &c.error, PHI_MAX));
        check_against_closest_point(&a, target, c.error.norm());
    }
}

// ------------------------------------------------------------------ Theorem 2

/// What led out of a DSM period.
#[derive(Debug, Clone, PartialEq)]
enum Next {
    /// Another DSM period: no guard of q2 held.
    Stay,
    /// The edge the run jumped by.
    Edge(String),
    /// The run stopped (a budget).
    End,
}

/// One DSM period of a run of the automaton, read from its trace.
#[derive(Debug, Clone)]
struct Period {
    /// Distance to the target before and after, mm.
    before: f64,
    after: f64,
    /// The step length of eq. 13 for `before`.
    a: f64,
    /// Eq. 17's epsilon: the end effector's motion less the desired one.
    epsilon: f64,
    /// The joint motion, rad.
    dtheta: f64,
    /// What followed the period.
    next: Next,
}

impl Period {
    /// Whether eq. 19 accepts the period (`epsilon <= a epsilon_max`).
    fn accepted(&self, epsilon_max: f64) -> bool {
        self.epsilon <= self.a * epsilon_max
    }

    fn decrease(&self) -> f64 {
        self.before - self.after
    }
}

/// The record of the state just before trace step `k` ran: the previous
/// step's, or the state after the jump between them.
fn state_before(out: &Outcome, k: usize) -> &PeriodRecord {
    let t = &out.report.trace;
    if t.steps[k - 1].jump == t.steps[k].jump {
        &t.steps[k - 1]
    } else {
        &t.jumps[t.steps[k].jump as usize - 1].after
    }
}

/// Every DSM period of a run traced in full, with eq. 13's `a` and eq. 17's
/// epsilon recomputed from what the camera saw before and after, by the
/// law's own functions.
fn dsm_periods(out: &Outcome, params: &ControllerParams) -> Vec<Period> {
    let t = &out.report.trace;
    (1..t.steps.len())
        .filter(|&k| t.steps[k].mode == KfMode::Q2)
        .map(|k| {
            let pre = state_before(out, k);
            let post = &t.steps[k];
            let target = Vector3::from(post.target_position);
            let x0 = Vector3::from(pre.end_effector);
            let x1 = Vector3::from(post.end_effector);
            let dx = target - x0;
            let a = law::step_length_paper(
                dx.norm(),
                params.step_far_mm,
                params.step_mid_mm,
                params.step_near_mm,
            );
            let epsilon = law::jacobian_deviation(&(x1 - x0), &law::desired_displacement(&dx, a));
            let next = if t.steps.get(k + 1).is_some_and(|s| s.jump == post.jump) {
                Next::Stay
            } else {
                t.jumps
                    .get(post.jump as usize)
                    .map_or(Next::End, |j| Next::Edge(j.edge.clone()))
            };
            Period {
                before: dx.norm(),
                after: (target - x1).norm(),
                a,
                epsilon,
                dtheta: (Vector4::from(post.joints) - Vector4::from(pre.joints)).norm(),
                next,
            }
        })
        .collect()
}

/// How much each visit of JEM (its probe moves) changed the distance to
/// the target, mm (positive: closer).
fn jem_decreases(out: &Outcome) -> Vec<f64> {
    let t = &out.report.trace;
    (1..t.steps.len())
        .filter(|&k| t.steps[k].mode == KfMode::Q1)
        .map(|k| state_before(out, k).error_mm - t.steps[k].error_mm)
        .collect()
}

/// Reachable single targets 20-120 mm from seeded interior starts (an
/// independent damped least squares reaches each), drawn once for every
/// Theorem 2 test.
fn theorem2_cases() -> &'static [(Vector4<f64>, Vector3<f64>)] {
    static CASES: OnceLock<Vec<(Vector4<f64>, Vector3<f64>)>> = OnceLock::new();
    CASES.get_or_init(|| {
        let a = arm();
        let mut runner = seeded(2);
        let mut out = Vec::new();
        while out.len() < THEOREM2_CASES {
            let theta = draw(&mut runner, theorems::interior_joints());
            let u = draw(&mut runner, unit());
            let d = draw(&mut runner, 20.0f64..120.0);
            let target = a.end_effector_at(&theta) + u * d;
            if theorems::ik_reaches(&a, theta, target) {
                out.push((theta, target));
            }
        }
        out
    })
}

/// How many runs each Theorem 2 test makes per setting.
const THEOREM2_CASES: usize = 64;

/// The automaton with the paper's semantics and `params` from `theta`
/// towards `target`, exact camera, traced in full.
fn automaton_run(theta: Vector4<f64>, target: Vector3<f64>, params: &ControllerParams) -> Outcome {
    let mut cfg = RunConfig::new("theorem2", vec![target]);
    cfg.arm.theta_initial = theta.into();
    cfg.params = params.clone();
    cfg.camera_noise_mm = 0.0;
    cfg.trace = TraceLevel::Full;
    run(&cfg).unwrap()
}

/// The paper's semantics with `epsilon_max`, `r_th_mm` and the gain
/// `lambda` of eq. 15.
fn paper_with(epsilon_max: f64, r_th_mm: f64, lambda: f64) -> ControllerParams {
    ControllerParams {
        epsilon_max,
        r_th_mm,
        lambda,
        ..paper()
    }
}

/// Rounding allowance of the rate, mm: the distances are differences of
/// coordinates under 1,200 mm, read by an exact camera.
const RATE_TOLERANCE_MM: f64 = 1e-9;

/// The automaton's jumps agree with eq. 19 read off the trace: a period
/// eq. 19 rejects leaves q2 (by q2->q1, or by an edge of higher priority),
/// and a period it accepts is followed by another or by an edge other than
/// q2->q1.
fn check_eq19_reading(periods: &[Period], epsilon_max: f64) {
    for p in periods {
        if p.accepted(epsilon_max) {
            assert_ne!(p.next, Next::Edge("q2->q1".into()), "{p:?}");
        } else {
            assert_ne!(p.next, Next::Stay, "{p:?}");
        }
    }
}

/// What holds of every DSM period, accepted or not, by the triangle
/// inequality: `after = |e - dx_d - (dx_k - dx_d)| <= |before - a| +
/// epsilon`, as `dx_d` is `a` along `e`.
fn check_triangle_bound(p: &Period) {
    assert!(
        p.decrease() >= p.before - (p.before - p.a).abs() - p.epsilon - RATE_TOLERANCE_MM,
        "{p:?}"
    );
}

/// Theorem 2's rate on the automaton: for epsilon_max = 0.5 and 0.9, and
/// r_th = 3 mm (the paper's) and 0.5 mm (the step of eq. 13 near the
/// target, Theorem 2's ball of radius a), every run of the
/// [`theorem2_cases`] ends in q5 with its target reached, the automaton's
/// jumps agree with eq. 19 as read off the trace, and every period eq. 19
/// accepts closes the distance by at least a (1 - epsilon_max), a its own
/// step length. It must: DSM runs only at a distance of r_th >= a or more,
/// where the triangle inequality gives `after <= before - a + epsilon`.
/// Measured: 1,798 and 2,178 accepted periods with epsilon_max = 0.5, the
/// least decrease 1.066 a (1 - epsilon_max); 1,861 and 2,223 with 0.9, the
/// least 1.790 a (1 - epsilon_max).
#[test]
fn theorem2_on_the_automaton_every_period_eq19_accepts_closes_at_least_a_times_1_minus_epsilon_max()
{
    for epsilon_max in [0.5, 0.9] {
        // The paper's r_th, and r_th = 0.5 mm, the step of eq. 13 near the
        // target: the ball of radius a that Theorem 2 names.
        for r_th_mm in [3.0, 0.5] {
            let params = paper_with(epsilon_max, r_th_mm, 2.0);
            let (mut accepted, mut min_ratio) = (0, f64::INFINITY);
            for (theta, target) in theorem2_cases() {
                let out = automaton_run(*theta, *target, &params);
                assert_eq!(out.final_mode, KfMode::Q5, "{theta:?} -> {target:?}");
                let s = &out.report.summary;
                assert_eq!(s.targets_reached, 1);
                assert!(s.max_error_at_reach_mm < r_th_mm);
                let periods = dsm_periods(&out, &params);
                check_eq19_reading(&periods, epsilon_max);
                for p in periods.iter().filter(|p| p.accepted(epsilon_max)) {
                    check_triangle_bound(p);
                    // DSM runs only outside the ball of radius r_th >= a.
                    assert!(p.before >= p.a, "{p:?}");
                    let rate = p.a * (1.0 - epsilon_max);
                    assert!(
                        p.decrease() >= rate - RATE_TOLERANCE_MM,
                        "{p:?}: {} < a (1 - epsilon_max) = {rate}",
                        p.decrease()
                    );
                    min_ratio = min_ratio.min(p.decrease() / rate);
                    accepted += 1;
                }
            }
            assert!(accepted >= 1000, "{accepted} accepted periods");
        }
    }
}

/// Where Theorem 2's rate fails on the automaton with its premise met
/// (epsilon_max = 0.5 and 0.9, r_th = 3 mm): eq. 19 judges a period after
/// it has moved the arm, and a rejected period may move it away. The worst,
/// the first DSM period of a run: from 46.6 to 67.9 mm (21.2 mm away, with
/// epsilon = 39.2 mm, 13 times a), the joints moving 0.81 rad. The cause is
/// eq. 14's null-space term, applied whole: with lambda = 0 in eq. 15 (no
/// secondary task) the same runs move the joints at most 0.051 rad in a
/// period, reject 9 and 6 periods instead of 58 and 30, and no rejected
/// period moves away. What holds of every period is the triangle bound
/// (`after <= |before - a| + epsilon`). JEM's probe moves, which the
/// theorem does not count, take the end effector up to 3.5 mm away (each
/// visit moves it at most 4 probes x 0.005 rad x 1,000 mm/rad).
#[test]
fn theorem2_on_the_automaton_the_rate_fails_in_periods_eq19_rejects_by_the_null_space_term_and_in_jem()
 {
    for epsilon_max in [0.5, 0.9] {
        // (worst decrease of a rejected period, rejected periods, largest
        // joint motion of a period, worst decrease over a JEM visit)
        let measure = |lambda: f64| {
            let params = paper_with(epsilon_max, 3.0, lambda);
            let (mut worst, mut rejected, mut dtheta, mut jem) =
                (f64::INFINITY, 0, 0.0f64, f64::INFINITY);
            for (theta, target) in theorem2_cases() {
                let out = automaton_run(*theta, *target, &params);
                for p in dsm_periods(&out, &params) {
                    check_triangle_bound(&p);
                    dtheta = dtheta.max(p.dtheta);
                    if !p.accepted(epsilon_max) {
                        rejected += 1;
                        worst = worst.min(p.decrease());
                    }
                }
                for d in jem_decreases(&out) {
                    // Each probe turns one joint by 0.005 rad, which moves
                    // the end effector by at most 0.005 times its distance
                    // from that joint's axis, under 1,000 mm on this arm.
                    assert!(
                        d.abs() <= 4.0 * params.probe_rad * 1000.0,
                        "JEM moved {d} mm"
                    );
                    jem = jem.min(d);
                }
            }
            (worst, rejected, dtheta, jem)
        };
        let (worst, rejected, dtheta, jem) = measure(2.0);
        let (worst0, rejected0, dtheta0, jem0) = measure(0.0);
        assert!(worst < 0.0, "a rejected period moved away: {worst} mm");
        assert!(dtheta > 0.5, "largest joint motion {dtheta} rad");
        assert!(worst0 >= 0.0, "without eq. 15: {worst0} mm");
        assert!(dtheta0 < 0.1, "without eq. 15: {dtheta0} rad");
        assert!(rejected0 < rejected);
        assert!(jem < 0.0 && jem0 < 0.0, "JEM moved away: {jem}, {jem0} mm");
    }
}

/// Theorem 2 inside its ball of radius a: with r_th = 0.2 mm, below eq.
/// 13's near step a = 0.5 mm, DSM runs where the distance is less than a,
/// and there the step overshoots the target, so the rate a (1 -
/// epsilon_max) fails in accepted periods (measured: 17,693 of 17,710 with
/// epsilon_max = 0.5, the worst moving 0.16 mm away; 13,083 of 13,807 with
/// 0.9, the worst 0.18 mm away); outside that ball it holds. Every run comes
/// within a of its target, as the theorem says, but 9 and 7 of the 64 runs
/// never come within r_th and end on q2's dwell budget of 2,000 periods.
#[test]
fn theorem2_inside_the_ball_of_radius_a_the_rate_fails_and_a_smaller_r_th_may_never_be_reached() {
    let r_th_mm = 0.2;
    for epsilon_max in [0.5, 0.9] {
        let params = paper_with(epsilon_max, r_th_mm, 2.0);
        let near = params.step_near_mm;
        assert!(r_th_mm < near);
        let (mut inside, mut inside_slow, mut worst_ratio, mut unreached) =
            (0, 0, f64::INFINITY, 0);
        for (theta, target) in theorem2_cases() {
            let out = automaton_run(*theta, *target, &params);
            let periods = dsm_periods(&out, &params);
            check_eq19_reading(&periods, epsilon_max);
            for p in periods.iter().filter(|p| p.accepted(epsilon_max)) {
                check_triangle_bound(p);
                let rate = p.a * (1.0 - epsilon_max);
                if p.before < p.a {
                    inside += 1;
                    inside_slow += usize::from(p.decrease() < rate);
                    worst_ratio = worst_ratio.min(p.decrease() / rate);
                } else {
                    assert!(p.decrease() >= rate - RATE_TOLERANCE_MM, "{p:?}");
                }
            }
            let closest = periods
                .iter()
                .map(|p| p.after)
                .fold(f64::INFINITY, f64::min);
            assert!(
                closest < near,
                "the ball of radius a = {near}: {closest} mm"
            );
            if out.final_mode != KfMode::Q5 {
                assert_eq!(
                    out.termination,
                    Termination::DwellBudget {
                        mode: KfMode::Q2,
                        steps: MAX_DSM_PERIODS_PER_VISIT
                    }
                );
                unreached += 1;
            }
        }
        assert!(2 * inside_slow > inside, "{inside_slow} of {inside} slow");
        assert!(worst_ratio < 0.0, "some period inside the ball moved away");
        assert!(unreached > 0);
    }
}

/// The paper's epsilon_max = 1.5 does not meet Theorem 2's premise: the
/// guaranteed rate a (1 - epsilon_max) is negative, and eq. 19 accepts
/// periods that move the end effector away, up to a (epsilon_max - 1)
/// (measured on the automaton: 10 of 1,935 accepted periods, the worst 0.33
/// mm away).
#[test]
fn theorem2_the_papers_epsilon_max_misses_the_premise_and_eq19_accepts_periods_that_move_away() {
    let params = paper();
    assert!(params.epsilon_max >= 1.0);
    let (mut away, mut accepted) = (0, 0);
    for (theta, target) in theorem2_cases() {
        let out = automaton_run(*theta, *target, &params);
        let periods = dsm_periods(&out, &params);
        check_eq19_reading(&periods, params.epsilon_max);
        for p in periods.iter().filter(|p| p.accepted(params.epsilon_max)) {
            check_triangle_bound(p);
            // All that eq. 19 guarantees with epsilon_max >= 1: the distance
            // grows by at most a (epsilon_max - 1) in an accepted period.
            let rate = p.a * (1.0 - params.epsilon_max);
            assert!(p.decrease() >= rate - RATE_TOLERANCE_MM, "{p:?}");
            accepted += 1;
            away += usize::from(p.decrease() < 0.0);
        }
    }
    assert!(accepted >= 1000, "{accepted} accepted periods");
    assert!(away > 0, "no accepted period moved away");
}

// ------------------------------------------------------------------ eq. 6

#[test]
fn eq6_does_not_imply_unreachable_a_seeded_proptest_finds_a_reachable_counterexample() {
    // Property claimed by the use of eq. 6 as the unreachability test Q1:
    // "if eq. 6 holds for the error to a target, the target is unreachable".
    let c = theorems::eq6_counterexample().expect("a counterexample in the seeded search");
    eprintln!("{c}");
    let a = arm();
    let j = true_jacobian(&a, &c.joints);
    assert!(eq6_holds(&j, &c.error, PHI_MAX));
    assert!(c.sum < c.threshold);
    assert!((alignment_sum(&j, &c.error) - c.sum).abs() < 1e-12);
    let target = a.end_effector_at(&c.joints) + c.error;
    assert!(
        theorems::ik_reaches(&a, c.joints, target),
        "the counterexample is reachable"
    );
}
