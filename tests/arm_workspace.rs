//! The geometry choices of `spec/arm.toml` against the paper's experiments:
//! (a) the far end of the Type 2 line is within reach, (b) its first target
//! is not reachable with the initial shapes, and the closest point to it is
//! at an interior elbow angle where Theorem 1 holds (so the approach stalls
//! with Q1, eq. 6, before any joint limit), (c) the Type 1 square and
//! figure-8 fit in the initial workspace. Checked with a numeric inverse
//! kinematics and closed forms written here, independent of the arm's code.

use hybrid_robot::arm::{ArmConfig, DeformableArm, LinkId, SphereAngles, SphereChain};
use nalgebra::{Matrix3, Matrix3x4, Vector3, Vector4};
use std::f64::consts::{PI, TAU};

const FIRST_TARGET: [f64; 3] = [-100.0, 200.0, 300.0];
const LAST_TARGET: [f64; 3] = [-500.0, 600.0, 400.0];

/// The Type 1 placement proposed for the scenario file: both shapes in the
/// vertical plane x = -540 mm (normal [1, 0, 0]) facing the arm, centred on
/// [-540, 200, 400], 540 mm straight out from r0.
const TYPE1_CENTRE: [f64; 3] = [-540.0, 200.0, 400.0];

fn arm() -> DeformableArm {
    DeformableArm::new(ArmConfig::default()).unwrap()
}

fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// The position Jacobian by central differences.
fn jacobian(arm: &DeformableArm, theta: &Vector4<f64>) -> Matrix3x4<f64> {
    let h = 1e-6;
    let mut j = Matrix3x4::zeros();
    for k in 0..4 {
        let mut d = Vector4::zeros();
        d[k] = h;
        let col =
            (arm.end_effector_at(&(theta + d)) - arm.end_effector_at(&(theta - d))) / (2.0 * h);
        j.set_column(k, &col);
    }
    j
}

struct Ik {
    theta: Vector4<f64>,
    residual_mm: f64,
}

/// Damped least squares on a central-difference Jacobian, clamped to the
/// joint limits at every step.
fn ik(arm: &DeformableArm, target: &Vector3<f64>, start: Vector4<f64>) -> Ik {
    let c = arm.config();
    let lo = Vector4::from(c.theta_min);
    let hi = Vector4::from(c.theta_max);
    let mut theta = start;
    for _ in 0..300 {
        let e = target - arm.end_effector_at(&theta);
        if e.norm() < 1e-4 {
            break;
        }
        let j = jacobian(arm, &theta);
        let damping = 25.0;
        let jjt = j * j.transpose() + Matrix3::identity() * damping;
        let Some(inv) = jjt.try_inverse() else { break };
        let mut step = j.transpose() * (inv * e);
        let n = step.norm();
        if n > 0.2 {
            step *= 0.2 / n;
        }
        theta = (theta + step).zip_zip_map(&lo, &hi, |t, l, u| t.clamp(l, u));
    }
    Ik {
        residual_mm: (target - arm.end_effector_at(&theta)).norm(),
        theta,
    }
}

/// The inner and outer radius of the workspace shell about r0, and a bound
/// on the grid's error. |end effector - r0| does not depend on joints 1 and
/// 2 (their axes meet at r0), so a grid over joints 3 and 4 covers every
/// pose. The end effector moves at most (L2 + |tool|) mm/rad with joint 3
/// and |tool off the roll axis| mm/rad with joint 4, which bounds how far
/// the true extremes can lie beyond the grid's.
fn shell(arm: &DeformableArm, n: usize) -> (f64, f64, f64) {
    let c = arm.config();
    let r0 = arm.points().r0;
    let (lo, hi) = (c.theta_min[2], c.theta_max[2]);
    let h3 = (hi - lo) / n as f64;
    let h4 = TAU / n as f64;
    let mut min = f64::INFINITY;
    let mut max: f64 = 0.0;
    for i in 0..=n {
        for k in 0..=n {
            let t = Vector4::new(0.0, 0.0, lo + h3 * i as f64, -PI + h4 * k as f64);
            let d = (arm.end_effector_at(&t) - r0).norm();
            min = min.min(d);
            max = max.max(d);
        }
    }
    let [tx, ty, tz] = c.tool_offset_mm;
    let tool = (tx * tx + ty * ty + tz * tz).sqrt();
    let off_axis = (tx * tx + ty * ty).sqrt();
    let err = (arm.l2() + tool) * h3 / 2.0 + off_axis * h4 / 2.0;
    (min, max, err)
}

#[test]
fn end_effector_distance_ignores_joints_1_and_2() {
    let a = arm();
    let r0 = a.points().r0;
    for k in 0..50 {
        let x = k as f64;
        let t = Vector4::new(0.0, 0.0, (0.37 * x).sin() * 2.5, 0.91 * x);
        let d = (a.end_effector_at(&t) - r0).norm();
        let moved = Vector4::new((1.3 * x).sin() * PI, (0.7 * x).cos() * PI, t[2], t[3]);
        assert!(((a.end_effector_at(&moved) - r0).norm() - d).abs() < 1e-9);
    }
}

#[test]
fn a_far_end_of_the_type2_line_is_within_reach() {
    let a = arm();
    let target = v(LAST_TARGET);
    let d = (target - a.points().r0).norm();
    let tool = v(a.config().tool_offset_mm).norm();
    assert!((d - 640.3).abs() < 0.1);
    assert!(d <= a.l_max1() + a.l_max2() + tool, "{d} mm");
    // Eq. 2 must not call it infeasible: within L_max1 + L_max2 alone.
    assert!(d <= a.l_max1() + a.l_max2());
    // And the initial shapes actually reach it.
    let sol = ik(&a, &target, a.joints());
    assert!(sol.residual_mm < 1e-3, "residual {} mm", sol.residual_mm);
}

#[test]
fn b_first_target_of_the_type2_line_needs_a_bend() {
    let a = arm();
    let target = v(FIRST_TARGET);
    let d = (target - a.points().r0).norm();
    assert!((d - 141.42).abs() < 0.01);
    let (inner, outer, err) = shell(&a, 600);
    eprintln!(
        "initial workspace shell about r0: {inner:.1} .. {outer:.1} mm (grid error {err:.2} mm)"
    );
    assert!(inner - err > d + 50.0, "inner radius {inner} mm");
    // Many IK starts agree: none gets within 50 mm.
    let c = a.config();
    let mut best = f64::INFINITY;
    for k in 0..64 {
        let x = k as f64;
        let start = Vector4::new(
            (0.9 * x).sin() * 3.0,
            (1.7 * x).cos() * 3.0,
            (2.3 * x).sin() * c.theta_max[2],
            x,
        );
        best = best.min(ik(&a, &target, start).residual_mm);
    }
    assert!(best > 50.0, "an IK start got within {best} mm");
}

/// The joints (within their limits) that bring the end effector closest to
/// `target`, from `start`: damped Gauss-Newton steps on |error|^2 / 2, each
/// accepted only if it lowers the error (the damping grows otherwise), until
/// no step helps. Unlike [`ik`] it is meant for unreachable targets.
fn closest_pose(arm: &DeformableArm, target: &Vector3<f64>, start: Vector4<f64>) -> Ik {
    let c = arm.config();
    let lo = Vector4::from(c.theta_min);
    let hi = Vector4::from(c.theta_max);
    let cost = |t: &Vector4<f64>| (target - arm.end_effector_at(t)).norm();
    let mut theta = start;
    let mut damping = 1.0;
    for _ in 0..2000 {
        let e = target - arm.end_effector_at(&theta);
        let j = jacobian(arm, &theta);
        let jtj = j.transpose() * j + nalgebra::Matrix4::identity() * damping;
        let Some(inv) = jtj.try_inverse() else { break };
        let next =
            (theta + inv * (j.transpose() * e)).zip_zip_map(&lo, &hi, |t, l, u| t.clamp(l, u));
        if cost(&next) < cost(&theta) {
            theta = next;
            damping = (damping * 0.5).max(1e-3);
        } else {
            damping *= 4.0;
            if damping > 1e12 {
                break;
            }
        }
    }
    Ik {
        residual_mm: cost(&theta),
        theta,
    }
}

/// The pose of joints 3 and 4 (on a grid over the elbow's range and a full
/// turn of the wrist) that brings the end effector closest to r0:
/// `(distance, theta3, theta4)`.
fn closest_to_base(arm: &DeformableArm, n: usize) -> (f64, f64, f64) {
    let c = arm.config();
    let r0 = arm.points().r0;
    let (lo, hi) = (c.theta_min[2], c.theta_max[2]);
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for i in 0..=n {
        for k in 0..=n {
            let t3 = lo + (hi - lo) * i as f64 / n as f64;
            let t4 = -PI + TAU * k as f64 / n as f64;
            let d = (arm.end_effector_at(&Vector4::new(0.0, 0.0, t3, t4)) - r0).norm();
            if d < best.0 {
                best = (d, t3, t4);
            }
        }
    }
    best
}

#[test]
fn b_the_inner_boundary_is_met_at_an_interior_elbow_angle() {
    let a = arm();
    let c = a.config();
    // Closed form. Link 2 is a uniform planar arc: sphere k (0-based) turns
    // the chain by beta, so its k-th 2r segment leaves at k beta from link
    // 2's base z towards its base x, and the wrist frame is roty(N beta).
    let shape = a.link(LinkId::Link2).angles();
    let beta = shape[0].beta;
    assert!(beta > 0.0);
    for s in shape {
        assert_eq!(
            *s,
            SphereAngles::new(0.0, beta, 0.0),
            "link 2 is not a uniform planar arc"
        );
    }
    let step = 2.0 * c.sphere_radius_mm;
    let n2 = shape.len();
    let (mut wx, mut wz) = (0.0, 0.0);
    for k in 0..n2 {
        wx += step * (k as f64 * beta).sin();
        wz += step * (k as f64 * beta).cos();
    }
    // Plus the tool at theta4 = 0, in the bending plane.
    let [tx, ty, tz] = c.tool_offset_mm;
    assert_eq!(ty, 0.0);
    let e = n2 as f64 * beta;
    wx += tx * e.cos() + tz * e.sin();
    wz += -tx * e.sin() + tz * e.cos();
    let w = wx.hypot(wz);
    // The elbow-to-tool vector points straight back along link 1 (straight,
    // so its chord is the elbow frame's z) when theta3 + angle(w) = pi.
    let elbow_at_min = PI - wx.atan2(wz);
    let inner = a.l1() - w;
    eprintln!(
        "closed form: |w| = {w:.1} mm at {:.3} rad, inner radius {inner:.1} mm at theta3 = \
         {elbow_at_min:.3} ({:.3} rad inside the limit)",
        wx.atan2(wz),
        c.theta_max[2] - elbow_at_min
    );
    assert!(c.theta_max[2] - elbow_at_min > 0.3, "{elbow_at_min} rad");
    // The arm's own kinematics agree: the grid minimum is there, at theta4 = 0.
    let n = 720;
    let (d, t3, t4) = closest_to_base(&a, n);
    let h3 = (c.theta_max[2] - c.theta_min[2]) / n as f64;
    assert!(
        (d - inner).abs() < 0.5,
        "grid minimum {d} mm, closed form {inner} mm"
    );
    assert!(
        (t3.abs() - elbow_at_min).abs() <= h3,
        "grid minimum at theta3 = {t3}"
    );
    assert!(t4.abs() < 1e-9, "grid minimum at theta4 = {t4}");
    // At the elbow limit the end effector is clearly farther out.
    let at_limit =
        (a.end_effector_at(&Vector4::new(0.0, 0.0, c.theta_max[2], 0.0)) - a.points().r0).norm();
    assert!(at_limit > inner + 10.0, "{at_limit} mm at the limit");

    // Theorem 1 at the closest point to the first Type 2 target: an IK run
    // into the unreachable target stops there, at the interior elbow angle,
    // and every Jacobian column is perpendicular to the error, so eq. 6
    // holds with room to spare.
    let target = v(FIRST_TARGET);
    let dist = (target - a.points().r0).norm();
    let sol = closest_pose(&a, &target, a.joints());
    assert!(
        (sol.residual_mm - (inner - dist)).abs() < 0.05,
        "IK stopped {} mm from the target, the closest point is {} mm away",
        sol.residual_mm,
        inner - dist
    );
    assert!(
        (sol.theta[2].abs() - elbow_at_min).abs() < 1e-3,
        "{:?}",
        sol.theta
    );
    let j = jacobian(&a, &sol.theta);
    let err = target - a.end_effector_at(&sol.theta);
    let mut eq6_sum = 0.0;
    for k in 0..4 {
        let col = j.column(k);
        let cos = col.dot(&err) / (col.norm() * err.norm());
        assert!(cos.abs() < 1e-3, "column {k}: cos = {cos}");
        eq6_sum += cos.abs();
    }
    assert!(eq6_sum < 4.0 * (5.0 * PI / 12.0).cos());

    // Why link 2 is bent: with it straight the minimum is at the elbow limit.
    let mut straight = c.clone();
    straight.link2.initial = Vec::new();
    let s = DeformableArm::new(straight).unwrap();
    let (_, t3, _) = closest_to_base(&s, n);
    assert!(
        (t3.abs() - c.theta_max[2]).abs() < 1e-9,
        "straight link 2: minimum at {t3}"
    );
}

#[test]
fn b_after_shortening_link1_the_first_target_is_reachable() {
    // The bending optimiser's eq. 23 asks L1 - L2 <= d: with a margin of
    // 10 mm, L1 = d + L2 - 10. A uniform beta > 0 bend (the same sense as a
    // theta3 > 0 fold) gives it, and the target is then reached.
    let mut a = arm();
    let target = v(FIRST_TARGET);
    let d = (target - a.points().r0).norm();
    let want = d + a.l2() - 10.0;
    let (mut lo, mut hi) = (0.0, a.config().link1.limits.beta_max);
    let chord = |b: f64| {
        SphereChain::new(25.0, vec![SphereAngles::new(0.0, b, 0.0); 10]).effective_length()
    };
    assert!(chord(hi) < want, "the limits allow L1 = {want}");
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if chord(mid) > want {
            lo = mid
        } else {
            hi = mid
        }
    }
    a.bend_link(LinkId::Link1, vec![SphereAngles::new(0.0, lo, 0.0); 10])
        .unwrap();
    assert!((a.l1() - want).abs() < 1e-6);
    let sol = ik(&a, &target, a.joints());
    assert!(sol.residual_mm < 1e-3, "residual {} mm", sol.residual_mm);
}

/// 200 points: the 200 mm square (100) and the figure-8 of two 100 mm
/// circles side by side (100), in the plane x = -540.
fn type1_points() -> Vec<Vector3<f64>> {
    let c = v(TYPE1_CENTRE);
    let mut pts = Vec::new();
    let corners = [
        (-100.0, -100.0),
        (100.0, -100.0),
        (100.0, 100.0),
        (-100.0, 100.0),
    ];
    for i in 0..4 {
        let (y0, z0) = corners[i];
        let (y1, z1) = corners[(i + 1) % 4];
        for k in 0..25 {
            let s = k as f64 / 25.0;
            pts.push(c + Vector3::new(0.0, y0 + s * (y1 - y0), z0 + s * (z1 - z0)));
        }
    }
    for (centre_y, sense) in [(-50.0f64, 1.0f64), (50.0, -1.0)] {
        for k in 0..50 {
            // Each circle starts and ends at the crossing point (the centre).
            let phi = sense * TAU * k as f64 / 50.0;
            let y = centre_y - centre_y.signum() * 50.0 * phi.cos();
            let z = 50.0 * phi.sin();
            pts.push(c + Vector3::new(0.0, y, z));
        }
    }
    pts
}

#[test]
fn c_type1_square_and_figure8_fit_in_the_initial_workspace() {
    let a = arm();
    let cfg = a.config();
    let r0 = a.points().r0;
    let pts = type1_points();
    assert_eq!(pts.len(), 200);
    let (inner, outer, _) = shell(&a, 300);
    let mut theta = a.joints();
    let mut margin = f64::INFINITY;
    let mut sigma_min = f64::INFINITY;
    let mut shell_margin = f64::INFINITY;
    for p in &pts {
        let d = (p - r0).norm();
        shell_margin = shell_margin.min(d - inner).min(outer - d);
        let sol = ik(&a, p, theta);
        assert!(
            sol.residual_mm < 1e-3,
            "{p:?}: residual {} mm",
            sol.residual_mm
        );
        theta = sol.theta;
        for k in 0..4 {
            margin = margin
                .min(theta[k] - cfg.theta_min[k])
                .min(cfg.theta_max[k] - theta[k]);
        }
        let sv = jacobian(&a, &theta).singular_values();
        sigma_min = sigma_min.min(sv.min());
    }
    eprintln!(
        "type 1: joint-limit margin {margin:.2} rad, smallest singular value of J \
         {sigma_min:.1} mm/rad, shell margin {shell_margin:.0} mm"
    );
    assert!(
        margin > 1.0,
        "a joint comes within {margin} rad of its limit"
    );
    assert!(
        sigma_min > 100.0,
        "the arm nearly reaches a singularity: J's smallest singular value is {sigma_min} mm/rad"
    );
    assert!(
        shell_margin > 100.0,
        "a point is {shell_margin} mm from the workspace boundary"
    );
}
