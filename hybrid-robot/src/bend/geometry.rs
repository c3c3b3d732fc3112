//! `L1 = |chord|` of link 1 and its first and second derivatives in the
//! flat sphere angles, for the convex subproblems.

use nalgebra::{DMatrix, DVector, Matrix3xX, Rotation3, SymmetricEigen, Vector3};

use crate::arm::SphereChain;

/// `L1`, the chord and the derivatives of `L1` at one shape.
pub(crate) struct Derivatives {
    /// `L1 = |chord|`, mm.
    pub l1: f64,
    /// `dL1/dθ = Jᵀ u`, `u = chord / L1` (3N).
    pub gradient: DVector<f64>,
    /// `d²L1/dθ²` (3N x 3N), symmetric.
    pub hessian: DMatrix<f64>,
}

/// The world axis of every flat angle and the pivot it turns about, in the
/// frame `C_0` (the same axes as [`SphereChain::chord_jacobian`]).
fn axes(chain: &SphereChain) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let frames = chain.frames();
    let mut axes = Vec::with_capacity(3 * chain.num_spheres());
    let mut pivots = Vec::with_capacity(3 * chain.num_spheres());
    for (k, a) in chain.angles().iter().enumerate() {
        let parent = frames[k].rotation;
        let pivot = frames[k + 1].translation.vector;
        let rz_alpha = Rotation3::from_axis_angle(&Vector3::z_axis(), a.alpha);
        let ry_beta = Rotation3::from_axis_angle(&Vector3::y_axis(), a.beta);
        axes.push(parent * Vector3::z());
        axes.push(parent * (rz_alpha * Vector3::y()));
        axes.push(parent * (rz_alpha * ry_beta * Vector3::z()));
        pivots.extend([pivot; 3]);
    }
    (axes, pivots)
}

/// `L1` with its gradient and Hessian. Each angle `a` turns the rest of the
/// chain about its axis `ω_a` through its pivot `p_a`, so the chord's
/// Jacobian column is `J_a = ω_a × (e - p_a)` and, for `a` not distal to
/// `b`, `d²e/dθ_a dθ_b = ω_a × J_b`; then
/// `d²L1 = u·d²e + (J_aᵀ J_b - (u·J_a)(u·J_b)) / L1`.
pub(crate) fn derivatives(chain: &SphereChain) -> Derivatives {
    let chord = chain.chord();
    let l1 = chord.norm();
    let n = 3 * chain.num_spheres();
    let jac: Matrix3xX<f64> = chain.chord_jacobian();
    if l1 <= 0.0 {
        return Derivatives {
            l1,
            gradient: DVector::zeros(n),
            hessian: DMatrix::zeros(n, n),
        };
    }
    let u = chord / l1;
    let gradient = jac.transpose() * u;
    let (axes, _) = axes(chain);
    let mut hessian = DMatrix::zeros(n, n);
    for a in 0..n {
        for b in a..n {
            let jb = jac.column(b).into_owned();
            let ja = jac.column(a).into_owned();
            let second = axes[a].cross(&jb);
            let h = u.dot(&second) + (ja.dot(&jb) - u.dot(&ja) * u.dot(&jb)) / l1;
            hessian[(a, b)] = h;
            hessian[(b, a)] = h;
        }
    }
    Derivatives {
        l1,
        gradient,
        hessian,
    }
}

/// The nearest positive-semidefinite matrix to the symmetric `m` (its
/// negative eigenvalues set to zero), and the smallest eigenvalue of `m`
/// with its eigenvector.
pub(crate) fn psd_part(m: &DMatrix<f64>) -> (DMatrix<f64>, f64, DVector<f64>) {
    let n = m.nrows();
    let eig = SymmetricEigen::new(m.clone());
    let mut min_index = 0;
    for i in 0..n {
        if eig.eigenvalues[i] < eig.eigenvalues[min_index] {
            min_index = i;
        }
    }
    let (min_value, min_vector) = if n == 0 {
        (0.0, DVector::zeros(0))
    } else {
        (
            eig.eigenvalues[min_index],
            eig.eigenvectors.column(min_index).into_owned(),
        )
    };
    let clipped = DVector::from_iterator(n, eig.eigenvalues.iter().map(|v| v.max(0.0)));
    let psd = &eig.eigenvectors * DMatrix::from_diagonal(&clipped) * eig.eigenvectors.transpose();
    // Symmetrise against rounding.
    let psd = 0.5 * (&psd + psd.transpose());
    (psd, min_value, min_vector)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::SphereAngles;

    fn twisted_chain() -> SphereChain {
        let angles = (0..7)
            .map(|i| {
                SphereAngles::new(
                    0.3 - 0.1 * i as f64,
                    0.2 + 0.03 * i as f64,
                    -0.4 + 0.11 * i as f64,
                )
            })
            .collect();
        SphereChain::new(25.0, angles)
    }

    #[test]
    fn axes_reproduce_the_chord_jacobian() {
        let chain = twisted_chain();
        let (axes, pivots) = axes(&chain);
        let jac = chain.chord_jacobian();
        let end = chain.chord();
        for j in 0..axes.len() {
            let col = axes[j].cross(&(end - pivots[j]));
            assert!((col - jac.column(j)).norm() < 1e-9, "column {j}");
        }
    }

    #[test]
    fn hessian_matches_finite_differences_of_the_gradient() {
        let chain = twisted_chain();
        let d = derivatives(&chain);
        let flat = chain.flat_angles();
        let h = 1e-6;
        for j in 0..flat.len() {
            let mut f = flat.clone();
            f[j] += h;
            let mut plus = chain.clone();
            plus.set_flat_angles(&f);
            f[j] -= 2.0 * h;
            let mut minus = chain.clone();
            minus.set_flat_angles(&f);
            let fd = (derivatives(&plus).gradient - derivatives(&minus).gradient) / (2.0 * h);
            let col = d.hessian.column(j).into_owned();
            assert!(
                (&fd - &col).amax() < 1e-4 * (1.0 + col.amax()),
                "column {j}: fd {fd} vs {col}"
            );
        }
    }

    #[test]
    fn gradient_matches_finite_differences_of_l1() {
        let chain = twisted_chain();
        let d = derivatives(&chain);
        let flat = chain.flat_angles();
        let h = 1e-6;
        for j in 0..flat.len() {
            let mut f = flat.clone();
            f[j] += h;
            let mut plus = chain.clone();
            plus.set_flat_angles(&f);
            f[j] -= 2.0 * h;
            let mut minus = chain.clone();
            minus.set_flat_angles(&f);
            let fd = (plus.effective_length() - minus.effective_length()) / (2.0 * h);
            assert!((fd - d.gradient[j]).abs() < 1e-5, "angle {j}");
        }
    }

    #[test]
    fn a_straight_link_has_zero_gradient_and_negative_curvature_in_beta() {
        let chain = SphereChain::straight(10, 25.0);
        let d = derivatives(&chain);
        assert!(d.gradient.amax() < 1e-9);
        let (_, min, v) = psd_part(&d.hessian);
        assert!(min < -1.0, "{min}");
        // The most negative curvature bends the link with beta only.
        let beta_weight: f64 = (0..10).map(|k| v[3 * k + 1] * v[3 * k + 1]).sum();
        assert!(beta_weight > 1.0 - 1e-9, "{v}");
    }

    #[test]
    fn psd_part_of_an_indefinite_matrix() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]); // eigenvalues 3, -1
        let (p, min, v) = psd_part(&m);
        assert!((min + 1.0).abs() < 1e-12);
        assert!((v[0] + v[1]).abs() < 1e-12);
        let expected = DMatrix::from_row_slice(2, 2, &[1.5, 1.5, 1.5, 1.5]);
        assert!((p - expected).amax() < 1e-12);
    }
}
