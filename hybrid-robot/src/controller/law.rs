//! The control law of the kinematic-free framework as pure functions of
//! what the camera saw and of J-hat (eqs. 3-6, 13-17), plus our improved
//! default's pieces (lookahead step, damped pseudo-inverse, Broyden update).
//!
//! Nothing here knows the arm: these are the formulas, testable on their own.

use nalgebra::{Matrix3, Matrix3x4, Matrix4, Matrix4x3, Vector3, Vector4};

/// Number of actuators `n`.
pub const N_JOINTS: usize = 4;

/// One column of J-hat from a probe move (eq. 3): `J_i = dx / dtheta_i`.
/// A probe that did not move the joint gives a zero column.
pub fn jacobian_column(dx: &Vector3<f64>, dtheta: f64) -> Vector3<f64> {
    if dtheta.abs() < 1e-12 || !dtheta.is_finite() {
        Vector3::zeros()
    } else {
        dx / dtheta
    }
}

/// The sum of eq. 6, `sum_i |J_i . dx| / (|J_i| |dx|)`: the alignment of the
/// error with the Jacobian's columns (0 when every column is perpendicular
/// to it, `n` at most). A column of (numerically) zero norm contributes 0: an
/// actuator that does not move the end effector is perpendicular to every
/// error (spec decision `zero-column`). A zero error gives 0 as well.
pub fn alignment_sum(j: &Matrix3x4<f64>, dx: &Vector3<f64>) -> f64 {
    let dn = dx.norm();
    if dn < 1e-12 {
        return 0.0;
    }
    let scale = j.column_iter().map(|c| c.norm()).fold(0.0, f64::max);
    j.column_iter()
        .map(|c| {
            let cn = c.norm();
            if cn <= 1e-12 * scale.max(1e-300) || cn == 0.0 {
                0.0
            } else {
                (c.dot(dx) / (cn * dn)).abs()
            }
        })
        .sum()
}

/// Q1 as printed (eq. 6): `alignment_sum < n cos(phi_max)`; false at a zero
/// error (the target is where the end effector is).
pub fn eq6_holds(j: &Matrix3x4<f64>, dx: &Vector3<f64>, phi_max: f64) -> bool {
    dx.norm() >= 1e-12 && alignment_sum(j, dx) < N_JOINTS as f64 * phi_max.cos()
}

/// The step length `a` of eq. 13: `far` for `|dx| > 10`, `mid` for
/// `5 < |dx| <= 10` (the paper leaves `|dx| = 10` open; spec decision
/// `step-at-10`), `near` for `|dx| <= 5`.
pub fn step_length_paper(distance: f64, far: f64, mid: f64, near: f64) -> f64 {
    if distance > 10.0 {
        far
    } else if distance > 5.0 {
        mid
    } else {
        near
    }
}

/// The lookahead step of the default and oracle: the desired displacement
/// from `x`, at most `max_step` long, towards the point where the tool
/// should enter the ball of radius `radius` around `target`, chosen for the
/// target after it (`next`).
///
/// The ball can be entered in `k = ceil((|target - x| - radius) /
/// max_step)` periods at the fewest (1 when `x` is in it already); among its
/// points within `k max_step` of `x`, the step heads for the one nearest
/// `next` (along the segment from the ball's point nearest `x` to its point
/// nearest `next`, by bisection), so that the period that enters the ball
/// also gets as close to the next target as it can. With no next target it
/// heads for the ball's point nearest `x`; with `radius = 0` it is the
/// aimed step at `target`. The result is finite for finite inputs.
pub fn lookahead_step(
    x: &Vector3<f64>,
    target: &Vector3<f64>,
    next: Option<&Vector3<f64>>,
    radius: f64,
    max_step: f64,
) -> Vector3<f64> {
    let radius = radius.max(0.0);
    let into_ball = |q: Vector3<f64>| into_ball(&q, target, radius);
    let capped = |d: Vector3<f64>| capped(d, max_step);
    let near = into_ball(*x);
    let Some(next) = next.filter(|_| radius > 0.0 && max_step > 0.0) else {
        return capped(near - x);
    };
    let periods = (((near - x).norm() / max_step).ceil()).clamp(1.0, 1e9);
    let reach = periods * max_step;
    let far = into_ball(*next);
    if (far - x).norm() <= reach {
        return capped(far - x);
    }
    // |near + l (far - near) - x| is convex in l and at most `reach` at 0.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if (near + (far - near) * mid - x).norm() <= reach {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    capped(near + (far - near) * lo - x)
}

/// The point of the closed ball `B(centre, radius)` nearest `q`.
pub(crate) fn into_ball(q: &Vector3<f64>, centre: &Vector3<f64>, radius: f64) -> Vector3<f64> {
    let d = q - centre;
    let n = d.norm();
    if n <= radius {
        *q
    } else {
        centre + d * (radius / n)
    }
}

/// `d` shortened to at most `max_step`, its direction kept.
pub(crate) fn capped(d: Vector3<f64>, max_step: f64) -> Vector3<f64> {
    let n = d.norm();
    if n > max_step { d * (max_step / n) } else { d }
}

/// The desired displacement of eq. 13, `a dx / |dx|` (zero at a zero error).
pub fn desired_displacement(dx: &Vector3<f64>, a: f64) -> Vector3<f64> {
    let n = dx.norm();
    if n < 1e-12 {
        Vector3::zeros()
    } else {
        dx * (a / n)
    }
}

/// The pseudo-inverse of eq. 14, `J^T (J J^T)^-1`; `None` when `J J^T` is
/// singular (J-hat of rank below 3).
pub fn pseudo_inverse(j: &Matrix3x4<f64>) -> Option<Matrix4x3<f64>> {
    let jjt: Matrix3<f64> = j * j.transpose();
    let inv = jjt.try_inverse()?;
    let p = j.transpose() * inv;
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// How well conditioned `J J^T` is, in `[0, 1]`: `det / (trace / 3)^3`, 1 for
/// an isotropic J-hat, 0 at a singularity (cheap: no eigen-decomposition).
pub fn conditioning(j: &Matrix3x4<f64>) -> f64 {
    let jjt: Matrix3<f64> = j * j.transpose();
    let tr = jjt.trace() / 3.0;
    if tr <= 0.0 || !tr.is_finite() {
        return 0.0;
    }
    (jjt.determinant() / (tr * tr * tr)).clamp(0.0, 1.0)
}

/// A damped pseudo-inverse `J^T (J J^T + mu^2 I)^-1` whose damping grows
/// smoothly from 0 as `conditioning(J)` falls below `threshold`, reaching
/// `damping^2` at a singularity. Always defined for a non-zero J-hat.
pub fn damped_pseudo_inverse(
    j: &Matrix3x4<f64>,
    damping: f64,
    threshold: f64,
) -> Option<Matrix4x3<f64>> {
    let c = conditioning(j);
    let mu2 = if c >= threshold || threshold <= 0.0 {
        0.0
    } else {
        damping * damping * (1.0 - c / threshold)
    };
    let jjt: Matrix3<f64> = j * j.transpose() + Matrix3::identity() * mu2;
    let inv = jjt.try_inverse()?;
    let p = j.transpose() * inv;
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// The secondary task of eq. 15, `nu = -dPhi/dtheta` with
/// `Phi = lambda/2 sum_i w_i (theta_i - theta_c,i)^2 / (theta_max,i - theta_min,i)`.
pub fn centring_task(
    theta: &Vector4<f64>,
    theta_min: &Vector4<f64>,
    theta_max: &Vector4<f64>,
    weights: &[f64; 4],
    lambda: f64,
) -> Vector4<f64> {
    Vector4::from_fn(|i, _| {
        let centre = 0.5 * (theta_max[i] + theta_min[i]);
        let range = theta_max[i] - theta_min[i];
        -lambda * weights[i] * (theta[i] - centre) / range
    })
}

/// The control signal of eq. 14, `J+ dx_d + (I - J+ J) nu`.
pub fn control_signal(
    j: &Matrix3x4<f64>,
    j_pinv: &Matrix4x3<f64>,
    dx_desired: &Vector3<f64>,
    nu: &Vector4<f64>,
) -> Vector4<f64> {
    let null: Matrix4<f64> = Matrix4::identity() - j_pinv * j;
    j_pinv * dx_desired + null * nu
}

/// The evaluation of J-hat (eqs. 16-17): `epsilon = |dx_k - dx_d|`.
pub fn jacobian_deviation(dx_actual: &Vector3<f64>, dx_desired: &Vector3<f64>) -> f64 {
    (dx_actual - dx_desired).norm()
}

/// Broyden's rank-1 update of J-hat from one observed pair
/// `(dtheta, dx)`: `J += (dx - J dtheta) dtheta^T / |dtheta|^2`. The caller
/// gates it on a minimum motion; a zero `dtheta` leaves J unchanged.
pub fn broyden_update(
    j: &Matrix3x4<f64>,
    dtheta: &Vector4<f64>,
    dx: &Vector3<f64>,
) -> Matrix3x4<f64> {
    let n2 = dtheta.norm_squared();
    if n2 < 1e-24 {
        return *j;
    }
    j + (dx - j * dtheta) * dtheta.transpose() / n2
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample_j() -> Matrix3x4<f64> {
        Matrix3x4::new(
            100.0, 0.0, 20.0, 5.0, //
            0.0, 80.0, 10.0, 0.0, //
            10.0, 5.0, 60.0, 30.0,
        )
    }

    #[test]
    fn step_length_schedule_matches_eq13_and_decides_the_boundary() {
        assert_eq!(step_length_paper(10.5, 3.0, 1.0, 0.5), 3.0);
        assert_eq!(step_length_paper(10.0, 3.0, 1.0, 0.5), 1.0);
        assert_eq!(step_length_paper(7.0, 3.0, 1.0, 0.5), 1.0);
        assert_eq!(step_length_paper(5.0, 3.0, 1.0, 0.5), 0.5);
    }

    #[test]
    fn pseudo_inverse_is_a_right_inverse() {
        let j = sample_j();
        let p = pseudo_inverse(&j).unwrap();
        assert_relative_eq!(j * p, Matrix3::identity(), epsilon = 1e-9);
        let d = damped_pseudo_inverse(&j, 5.0, 1e-3).unwrap();
        assert_relative_eq!(d, p, epsilon = 1e-12);
    }

    #[test]
    fn the_null_space_term_does_not_move_the_end_effector_to_first_order() {
        let j = sample_j();
        let p = pseudo_inverse(&j).unwrap();
        let nu = Vector4::new(0.3, -0.2, 0.1, 0.5);
        let dx_d = Vector3::new(1.0, 2.0, -0.5);
        let dtheta = control_signal(&j, &p, &dx_d, &nu);
        assert_relative_eq!(j * dtheta, dx_d, epsilon = 1e-9);
    }

    #[test]
    fn centring_task_is_minus_the_gradient_of_phi() {
        let lo = Vector4::new(-1.0, -2.0, -0.5, -3.0);
        let hi = Vector4::new(1.0, 2.5, 0.5, 3.0);
        let w = [1.0, 1.0, 2.0, 1.0];
        let phi = |t: &Vector4<f64>| {
            (0..4)
                .map(|i| {
                    let c = 0.5 * (hi[i] + lo[i]);
                    w[i] * (t[i] - c).powi(2) / (hi[i] - lo[i])
                })
                .sum::<f64>()
        };
        let t = Vector4::new(0.3, -1.0, 0.2, 2.0);
        let nu = centring_task(&t, &lo, &hi, &w, 2.0);
        for i in 0..4 {
            let h = 1e-6;
            let mut tp = t;
            tp[i] += h;
            let mut tm = t;
            tm[i] -= h;
            let grad = (phi(&tp) - phi(&tm)) / (2.0 * h); // Phi with lambda = 2 is phi
            assert_relative_eq!(nu[i], -grad, epsilon = 1e-6);
        }
    }

    #[test]
    fn alignment_sum_handles_zero_columns_and_zero_error() {
        let mut j = sample_j();
        j.set_column(3, &Vector3::zeros());
        let dx = Vector3::new(1.0, 0.0, 0.0);
        let s = alignment_sum(&j, &dx);
        assert!(s.is_finite() && s <= 3.0 + 1e-12);
        assert_eq!(alignment_sum(&j, &Vector3::zeros()), 0.0);
        assert!(!eq6_holds(&j, &Vector3::zeros(), 1.0));
    }

    #[test]
    fn broyden_update_reproduces_the_observed_pair() {
        let j = sample_j();
        let dtheta = Vector4::new(0.01, -0.02, 0.005, 0.0);
        let dx = Vector3::new(0.7, -1.9, 0.4);
        let j2 = broyden_update(&j, &dtheta, &dx);
        assert_relative_eq!(j2 * dtheta, dx, epsilon = 1e-12);
        assert_eq!(broyden_update(&j, &Vector4::zeros(), &dx), j);
    }

    #[test]
    fn conditioning_is_one_when_isotropic_and_zero_when_singular() {
        let iso = Matrix3x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        assert_relative_eq!(conditioning(&iso), 1.0, epsilon = 1e-12);
        let mut sing = iso;
        sing.set_row(2, &nalgebra::RowVector4::zeros());
        assert_eq!(conditioning(&sing), 0.0);
        assert!(pseudo_inverse(&sing).is_none());
        assert!(damped_pseudo_inverse(&sing, 1.0, 0.1).is_some());
    }
}
