//! Exact linear solving for building certificates (not for checking them:
//! whatever this produces is checked by [`super::check`]).

use super::Rational;
use num_traits::{Signed, Zero};

/// A solution of `m · x = rhs` (each row of `m` has `defaults.len()`
/// entries) in which the free variables of the reduced row echelon form
/// keep their `defaults`; `None` when the system has no solution. Pivots
/// are chosen by largest magnitude, so that a default near a solution
/// stays near it.
pub(crate) fn solve_with_defaults(
    m: &[Vec<Rational>],
    rhs: &[Rational],
    defaults: &[Rational],
) -> Option<Vec<Rational>> {
    let n = defaults.len();
    let mut a: Vec<Vec<Rational>> = m
        .iter()
        .zip(rhs)
        .map(|(row, b)| {
            let mut r = row.clone();
            r.resize(n, Rational::zero());
            r.push(b.clone());
            r
        })
        .collect();
    let mut pivots: Vec<(usize, usize)> = Vec::new();
    let mut next = 0;
    for col in 0..n {
        let Some(best) = (next..a.len())
            .filter(|&i| !a[i][col].is_zero())
            .max_by(|&i, &j| a[i][col].abs().cmp(&a[j][col].abs()))
        else {
            continue;
        };
        a.swap(next, best);
        let p = a[next][col].clone();
        for v in a[next].iter_mut() {
            *v /= &p;
        }
        let pivot_row = a[next].clone();
        for (i, row) in a.iter_mut().enumerate() {
            if i != next && !row[col].is_zero() {
                let f = row[col].clone();
                for (v, pv) in row.iter_mut().zip(&pivot_row) {
                    *v -= &f * pv;
                }
            }
        }
        pivots.push((next, col));
        next += 1;
    }
    if a[next..].iter().any(|row| !row[n].is_zero()) {
        return None;
    }
    let mut x = defaults.to_vec();
    let is_pivot: Vec<bool> = (0..n).map(|c| pivots.iter().any(|p| p.1 == c)).collect();
    for &(r, c) in &pivots {
        let mut v = a[r][n].clone();
        for (k, coef) in a[r][..n].iter().enumerate() {
            if k != c && !is_pivot[k] && !coef.is_zero() {
                v -= coef * &defaults[k];
            }
        }
        x[c] = v;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64) -> Rational {
        Rational::from_integer(n.into())
    }

    #[test]
    fn free_variables_keep_their_defaults() {
        // x + y = 1 with default (5, 7): one of them is moved.
        let x = solve_with_defaults(&[vec![q(1), q(1)]], &[q(1)], &[q(5), q(7)]).unwrap();
        assert_eq!(&x[0] + &x[1], q(1));
        assert!(x.contains(&q(5)) || x.contains(&q(7)));
        // Dependent rows are fine, contradictory ones are not.
        let m = [vec![q(1), q(1)], vec![q(2), q(2)]];
        assert!(solve_with_defaults(&m, &[q(1), q(2)], &[q(0), q(0)]).is_some());
        assert!(solve_with_defaults(&m, &[q(1), q(3)], &[q(0), q(0)]).is_none());
        // A square regular system has its unique solution.
        let m = [vec![q(2), q(1)], vec![q(1), q(3)]];
        let x = solve_with_defaults(&m, &[q(3), q(4)], &[q(9), q(9)]).unwrap();
        assert_eq!(x, vec![q(1), q(1)]);
    }
}
