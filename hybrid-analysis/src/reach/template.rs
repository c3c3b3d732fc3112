//! The set where a run of flowpipe segments crosses a guard, kept as a
//! template polyhedron instead of a box: `P = { x : lo <= M x <= hi }` for
//! an invertible `M` whose rows are the directions of a parallelotope fitted
//! to the crossing, each bound the largest support of the run's cut sets
//! (`ρ(±m_i, Ω_k ∩ guard)`, rigorous upper bounds by eq. 9, so `P` contains
//! every state that crosses), and then the zonotope `B [lo, hi]` with
//! `B ≈ M^{-1}` plus a box bounding the error of `B` (eq. 10):
//!
//! ```text
//! M B = I - R,  M^{-1} = B (I - R)^{-1},  |M^{-1} y - B y| <= |B| |R| 1 ‖y‖ / (1 - ‖R‖)   (eq. 10)
//! ```
//!
//! The directions: the normals of the rows that cut the run's middle
//! segment (orthonormalised), so that a section such as `y = 0` or
//! `t = 120` stays flat and exact, completed by that segment's largest
//! generators projected onto the normals' complement (the directions along
//! which the crossing set actually extends, with the correlations the
//! flowpipe kept between the variables), then by the axes. A box is the
//! case `M = I`; the caller keeps whichever of the two encloses less.

use super::rounding::{gamma, up};
use super::zonotope::Zonotope;
use nalgebra::{DMatrix, DVector};

/// A parallelotope `{ x : lo <= M x <= hi }` and a zonotope containing it.
#[derive(Debug, Clone)]
pub struct Parallelotope {
    /// The directions `M` (one per row).
    pub directions: DMatrix<f64>,
    /// Lower bounds of `M x`.
    pub lo: Vec<f64>,
    /// Upper bounds of `M x`.
    pub hi: Vec<f64>,
    /// A zonotope containing the parallelotope (eq. 10).
    pub zonotope: Zonotope,
}

/// Orthonormal directions spanning `vs` (Gram–Schmidt, twice; a vector
/// whose residual is below `1e-9` of its norm is dropped), added to `basis`.
fn extend_orthonormal(basis: &mut Vec<DVector<f64>>, vs: impl IntoIterator<Item = DVector<f64>>) {
    for v in vs {
        if basis.len() >= v.len() {
            return;
        }
        let norm = v.norm();
        if !(norm.is_finite() && norm > 0.0) {
            continue;
        }
        let mut w = v.clone();
        for _ in 0..2 {
            for b in basis.iter() {
                let p = b.dot(&w);
                w -= b * p;
            }
        }
        let rn = w.norm();
        if rn > 1e-9 * norm {
            basis.push(w / rn);
        }
    }
}

/// The directions `M` for a run whose middle segment is `z` cut by the
/// rows `normals`: the rows of `B^{-1}` for `B` = the generators of `z`
/// (largest first) projected onto the complement of the normals, then the
/// normals. `None` when `B` is not invertible in floating point.
pub fn directions(z: &Zonotope, normals: &[Vec<f64>]) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = z.dim();
    let z = z.with_box_as_generators();
    let mut q: Vec<DVector<f64>> = Vec::new();
    extend_orthonormal(&mut q, normals.iter().map(|h| DVector::from_vec(h.clone())));
    if q.len() >= n {
        return None;
    }
    let project = |v: DVector<f64>, q: &[DVector<f64>]| {
        let mut w = v;
        for b in q {
            let p = b.dot(&w);
            w -= b * p;
        }
        w
    };
    let mut gens: Vec<DVector<f64>> = (0..z.order())
        .map(|j| project(z.generators.column(j).into_owned(), &q))
        .collect();
    gens.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    // Columns of B: the projected generators (not normalised: the
    // parallelotope's edges), each independent of those before.
    let mut span = q.clone();
    let mut cols: Vec<DVector<f64>> = Vec::new();
    for g in gens {
        if span.len() >= n {
            break;
        }
        let before = span.len();
        extend_orthonormal(&mut span, [g.clone()]);
        if span.len() > before {
            cols.push(g);
        }
    }
    // Then axes (unit length) to fill the complement.
    for i in 0..n {
        if span.len() >= n {
            break;
        }
        let before = span.len();
        let e = project(
            DVector::from_fn(n, |k, _| if k == i { 1.0 } else { 0.0 }),
            &q,
        );
        extend_orthonormal(&mut span, [e.clone()]);
        if span.len() > before {
            cols.push(e);
        }
    }
    cols.extend(q.iter().cloned());
    if cols.len() != n {
        return None;
    }
    let b = DMatrix::from_columns(&cols);
    let m = b.clone().try_inverse()?;
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some((m, b))
}

/// The parallelotope `{ lo <= M x <= hi }` with its bounds from `support`,
/// and its zonotope by eq. 10; `None` when a bound is not finite or the
/// residual of `B` is not small.
pub fn enclose(
    m: &DMatrix<f64>,
    b: &DMatrix<f64>,
    support: impl Fn(&[f64]) -> f64,
) -> Option<Parallelotope> {
    let n = m.nrows();
    let mut lo = vec![0.0; n];
    let mut hi = vec![0.0; n];
    for i in 0..n {
        let row: Vec<f64> = m.row(i).iter().copied().collect();
        let neg: Vec<f64> = row.iter().map(|v| -v).collect();
        hi[i] = support(&row);
        lo[i] = -support(&neg);
        if !(hi[i].is_finite() && lo[i].is_finite()) || lo[i] > hi[i] {
            return None;
        }
    }
    let zonotope = zonotope_of(m, b, &lo, &hi)?;
    Some(Parallelotope {
        directions: m.clone(),
        lo,
        hi,
        zonotope,
    })
}

/// A zonotope containing `{ x : lo <= M x <= hi }`, from `B ≈ M^{-1}`
/// (eq. 10).
fn zonotope_of(m: &DMatrix<f64>, b: &DMatrix<f64>, lo: &[f64], hi: &[f64]) -> Option<Zonotope> {
    let n = m.nrows();
    let m_abs = m.map(|v| v.abs());
    let b_abs = b.map(|v| v.abs());
    // R̄ >= |I - M B| entrywise: the computed residual plus its rounding
    // (n-term products, then the subtraction from I).
    let prod = m * b;
    let mb_abs = &m_abs * &b_abs;
    let g = gamma(n + 2);
    let r_bar = DMatrix::from_fn(n, n, |i, j| {
        let eye = if i == j { 1.0 } else { 0.0 };
        up((eye - prod[(i, j)]).abs() + g * (eye + mb_abs[(i, j)]) * (1.0 + gamma(2)))
    });
    let r_norm = (0..n)
        .map(|i| r_bar.row(i).iter().sum::<f64>())
        .fold(0.0f64, f64::max);
    let r_norm = up(r_norm * (1.0 + gamma(n + 1)));
    // (NaN included.)
    if r_norm.is_nan() || r_norm >= 0.5 {
        return None;
    }
    // y = mid + diag(half) ξ covers [lo, hi] (both rounded so).
    let mid: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect();
    let half: Vec<f64> = (0..n)
        .map(|i| up(up(hi[i] - mid[i]).max(up(mid[i] - lo[i]))))
        .collect();
    let y_norm = up(lo.iter().chain(hi).fold(0.0f64, |a, v| a.max(v.abs())));
    let mid_v = DVector::from_vec(mid.clone());
    let center = b * &mid_v;
    let generators = DMatrix::from_fn(n, n, |i, j| b[(i, j)] * half[j]);
    // |B| |R̄| 1, rounded up.
    let r_rows = DVector::from_iterator(
        n,
        (0..n).map(|i| up(r_bar.row(i).iter().sum::<f64>() * (1.0 + gamma(n + 1)))),
    );
    let br = (&b_abs * &r_rows).map(|v| up(v * (1.0 + gamma(n + 1))));
    let inv_err = up(y_norm / (1.0 - r_norm) * (1.0 + gamma(3)));
    let mag = DVector::from_iterator(n, (0..n).map(|i| mid[i].abs() + half[i]));
    let rounding = (&b_abs * &mag).map(|v| up(v * gamma(n + 2)));
    let radius = DVector::from_iterator(n, (0..n).map(|i| up(up(br[i] * inv_err) + rounding[i])));
    if !radius.iter().chain(center.iter()).all(|v| v.is_finite()) {
        return None;
    }
    Some(Zonotope {
        center,
        generators,
        radius,
    })
}

/// `ln` of the volume of `{ lo <= M x <= hi }` (`Π (hi - lo) / |det M|`),
/// with each width at least `floor` so that flat sets compare by their
/// other widths. For choosing between enclosures only.
pub fn log_volume(m: &DMatrix<f64>, lo: &[f64], hi: &[f64], floor: f64) -> f64 {
    let det = m.determinant().abs();
    let w: f64 = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| (b - a).max(floor).ln())
        .sum();
    w - det.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_zonotope_contains_the_parallelotope() {
        // M = [[1, 0, 0], [-1, 1, 0], [0, 2, 1]] has the integer inverse
        // [[1, 0, 0], [1, 1, 0], [-2, -2, 1]]: the vertices M^{-1} y of
        // the corners y are exact, and each must be in the zonotope.
        let m = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0, 2.0, 1.0]);
        let inv = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 1.0, 1.0, 0.0, -2.0, -2.0, 1.0]);
        // A slightly wrong B (as a computed inverse is): eq. 10 covers it.
        let b = inv.map(|v| v * (1.0 + 1e-12));
        let (lo, hi) = (vec![4.0, 0.0, -1.0], vec![5.0, 1.0, 3.0]);
        let z = zonotope_of(&m, &b, &lo, &hi).unwrap();
        for corner in 0..8 {
            let y: Vec<f64> = (0..3)
                .map(|i| if corner >> i & 1 == 1 { hi[i] } else { lo[i] })
                .collect();
            let v = &inv * DVector::from_vec(y);
            for d in [
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [-1.0, 0.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, -1.0],
                [1.0, -1.0, 1.0],
            ] {
                let dv: f64 = d.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
                assert!(z.support(&d) >= dv, "corner {corner}, d {d:?}");
            }
        }
        // A residual that is not small is refused.
        assert!(zonotope_of(&m, &(inv * 0.4), &lo, &hi).is_none());
    }

    #[test]
    fn a_section_keeps_its_normal_as_a_direction() {
        // A zonotope cut by t = 120 (normal e_2): one row of M is ± e_2.
        let z = Zonotope::from_box(&[0.0, -1.0, 119.0], &[1.0, 1.0, 121.0]);
        let (m, _) = directions(&z, &[vec![0.0, 0.0, -1.0], vec![0.0, 0.0, 1.0]]).unwrap();
        let row = (0..3).find(|&i| m[(i, 2)] != 0.0).expect("a row along t");
        assert_eq!((m[(row, 0)], m[(row, 1)]), (0.0, 0.0));
    }
}
