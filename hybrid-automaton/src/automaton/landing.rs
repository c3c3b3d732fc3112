//! Landing a located event on the boundary it crossed.
//!
//! Bisection brackets the instant an ODE mode's flow must stop between a
//! state where it may go on and one where it may not, a tolerance apart in
//! time; neither is on the boundary. Where a guard and the mode's stay
//! condition meet on one face (`x >= 0` to stay, `x <= 0` to jump) no state
//! of the bracket satisfies the guard while the run may still be in the
//! mode, and the run would end with its invariant violated. [`nearest`]
//! moves the state to a point that satisfies a conjunction of linear
//! literals both in doubles (as the executor reads them) and in exact
//! rationals (as the verifier reads them), each coordinate moved no
//! farther than a bound the caller gives (twice what the flow moved it over
//! the bracket, and a few units in its last place): the jump is then taken
//! where the model's own guard holds, not within a margin of it. Why, and what a run then means:
//! `docs/design/verify.md`, "What `==` means".

use super::atom::{Cmp, LinearConstraint, compare_exactly};
use crate::certificate::{self, Rational};

/// Iterations of the cyclic projection before it gives up.
const MAX_ROUNDS: usize = 200;

/// Every this many projections, a missed literal is solved for one real.
const ULP_WALK_AFTER: usize = 16;

/// Doubles tried on each side of such a solution.
const ULP_TRIES: usize = 16;

/// One literal of a guard: the constraint and whether it must hold (`true`)
/// or fail (`false`).
pub(crate) type Literal<'a> = (&'a LinearConstraint, bool);

/// The literal's comparison after its polarity: `not (a·x <= b)` is
/// `a·x > b`. `None` for a false `==`, which is a disjunction.
fn effective(c: &LinearConstraint, want: bool) -> Option<Cmp> {
    Some(match (c.cmp, want) {
        (cmp, true) => cmp,
        (Cmp::Le, false) => Cmp::Gt,
        (Cmp::Lt, false) => Cmp::Ge,
        (Cmp::Ge, false) => Cmp::Lt,
        (Cmp::Gt, false) => Cmp::Le,
        (Cmp::Eq, false) => return None,
    })
}

/// The largest move of each coordinate a landing may make: twice what the
/// flow moved it from `lo` to `hi` (the bracket of a located event; `lo =
/// hi` where there is none) and four units in the last place of its value.
/// Reason: a coordinate the flow did not move is not moved onto a face the
/// flow never reached, and a large coordinate does not let a small one
/// travel.
pub(crate) fn bounds(lo: &[f64], hi: &[f64]) -> Vec<f64> {
    lo.iter()
        .zip(hi)
        .map(|(a, b)| 2.0 * (b - a).abs() + 4.0 * f64::EPSILON * b.abs() + f64::MIN_POSITIVE)
        .collect()
}

/// A point `p` with `|p_i - x_i| <= bound_i` for every coordinate at which
/// every literal holds, in doubles and exactly, found by cyclic projection
/// onto the literal missed by most (weighted by `bound`, so that a
/// coordinate with a small bound moves little), each time a little further
/// inside where rounding keeps it out; `None` when there is none so near,
/// when a literal is a false `==` or has a constant that is not finite, or
/// when the projection does not settle.
pub(crate) fn nearest(literals: &[Literal<'_>], x: &[f64], bound: &[f64]) -> Option<Vec<f64>> {
    nearest_in(literals, x, bound, true)
}

/// [`nearest`] with the literals read in doubles only where `exact` is
/// false: for a face that no double satisfies exactly (`y + 0.7142857142857143 x = 0`
/// holds exactly at no double but the origin), the point where the
/// executor's own reading holds.
pub(crate) fn nearest_in(
    literals: &[Literal<'_>],
    x: &[f64],
    bound: &[f64],
    exact: bool,
) -> Option<Vec<f64>> {
    /// A literal as the constraint it asks for (its polarity applied),
    /// with its exact reading.
    struct Row {
        c: LinearConstraint,
        exact: (Vec<Rational>, Rational),
        pushes: i32,
    }
    impl Row {
        /// In doubles, and exactly at `rationals` (the same point) when
        /// given.
        fn holds(&self, p: &[f64], rationals: Option<&[Rational]>) -> bool {
            self.c.holds(p)
                && rationals
                    .is_none_or(|x| compare_exactly(&self.exact.0, self.c.cmp, &self.exact.1, x))
        }
    }
    let rationals_of = |q: &[f64]| -> Option<Vec<Rational>> {
        q.iter().map(|&v| certificate::rational_of_f64(v)).collect()
    };
    if bound.len() != x.len() {
        return None;
    }
    let mut rows = Vec::with_capacity(literals.len());
    for &(c, want) in literals {
        if c.a.len() != x.len() || c.a.iter().all(|&v| v == 0.0) {
            return None;
        }
        rows.push(Row {
            c: LinearConstraint {
                a: c.a.clone(),
                cmp: effective(c, want)?,
                b: c.b,
            },
            exact: c.exact()?,
            pushes: 0,
        });
    }
    let within = |p: &[f64], k: f64| {
        p.iter()
            .zip(x)
            .zip(bound)
            .all(|((p, x), b)| (p - x).abs() <= k * b)
    };
    let mut p = x.to_vec();
    for round in 0..MAX_ROUNDS {
        let rationals = if exact { Some(rationals_of(&p)?) } else { None };
        // The literal missed by most, in doubles (a miss seen only
        // exactly counts as the smallest one).
        let mut worst: Option<(usize, f64)> = None;
        for (i, r) in rows.iter().enumerate() {
            if r.holds(&p, rationals.as_deref()) {
                continue;
            }
            let l: f64 = r.c.a.iter().zip(&p).map(|(a, v)| a * v).sum();
            let miss = match r.c.cmp {
                Cmp::Le | Cmp::Lt => l - r.c.b,
                Cmp::Ge | Cmp::Gt => r.c.b - l,
                Cmp::Eq => (l - r.c.b).abs(),
            }
            .max(0.0);
            if worst.is_none_or(|(_, m)| miss > m) {
                worst = Some((i, miss));
            }
        }
        let Some((i, _)) = worst else {
            return within(&p, 1.0).then_some(p);
        };
        if round % ULP_WALK_AFTER == ULP_WALK_AFTER - 1 {
            // Projections that do not settle (two literals that meet on a
            // face, which a rounded projection misses on one side or the
            // other): every so often, the missed literal solved for one
            // real, heaviest first, and the doubles next to the solution
            // tried; the projections go on where none holds.
            let (a, b) = (&rows[i].c.a, rows[i].c.b);
            let holds_all = |q: &[f64]| -> bool {
                let qr = if exact {
                    match rationals_of(q) {
                        Some(qr) => Some(qr),
                        None => return false,
                    }
                } else {
                    None
                };
                rows.iter().all(|r| r.holds(q, qr.as_deref()))
            };
            let mut order: Vec<usize> = (0..p.len())
                .filter(|&j| a[j] != 0.0 && bound[j] > 0.0)
                .collect();
            order.sort_by(|&j, &k| (a[k].abs() * bound[k]).total_cmp(&(a[j].abs() * bound[j])));
            for j in order {
                let rest: f64 = a
                    .iter()
                    .zip(&p)
                    .enumerate()
                    .filter(|&(i, _)| i != j)
                    .map(|(_, (a, v))| a * v)
                    .sum();
                let base = (b - rest) / a[j];
                let (mut up, mut down) = (base, base);
                for _ in 0..=ULP_TRIES {
                    for v in [up, down] {
                        let mut q = p.clone();
                        q[j] = v;
                        if within(&q, 1.0) && holds_all(&q) {
                            return Some(q);
                        }
                    }
                    up = up.next_up();
                    down = down.next_down();
                }
            }
        }
        let r = &mut rows[i];
        // Past the boundary by a few units in the last place of the
        // terms, doubling on every return to this literal; a strict
        // literal from the first time.
        let scale =
            r.c.a
                .iter()
                .zip(&p)
                .map(|(a, v)| (a * v).abs())
                .fold(r.c.b.abs(), f64::max)
                .max(f64::MIN_POSITIVE);
        let strict = matches!(r.c.cmp, Cmp::Lt | Cmp::Gt);
        let steps = if strict { r.pushes + 1 } else { r.pushes };
        let inside = if steps == 0 {
            0.0
        } else {
            scale * f64::EPSILON * 2f64.powi(steps.min(60))
        };
        r.pushes += 1;
        let target = match r.c.cmp {
            Cmp::Le | Cmp::Lt => r.c.b - inside,
            Cmp::Ge | Cmp::Gt => r.c.b + inside,
            // The band's middle: δ(b) dwarfs a rounding.
            Cmp::Eq => r.c.b,
        };
        let l: f64 = r.c.a.iter().zip(&p).map(|(a, v)| a * v).sum();
        // The projection in the metric of the bounds: coordinate j moves
        // by t a_j w_j^2.
        let norm: f64 = r.c.a.iter().zip(bound).map(|(a, w)| a * a * w * w).sum();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        // Each share `a_j w_j^2 / norm` first, so that a literal over one
        // real moves it by exactly `l - target` (its share is 1).
        for ((v, a), w) in p.iter_mut().zip(&r.c.a).zip(bound) {
            *v -= (l - target) * (a * w * w / norm);
        }
        if !p.iter().all(|v| v.is_finite()) || !within(&p, 2.0) {
            return None;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(a: &[f64], cmp: Cmp, b: f64) -> LinearConstraint {
        LinearConstraint {
            a: a.to_vec(),
            cmp,
            b,
        }
    }

    fn exactly(lits: &[Literal<'_>], p: &[f64]) -> bool {
        let x: Vec<Rational> = p
            .iter()
            .map(|&v| certificate::rational_of_f64(v).unwrap())
            .collect();
        lits.iter().all(|&(c, want)| {
            let (a, b) = c.exact().unwrap();
            compare_exactly(&a, c.cmp, &b, &x) == want
        })
    }

    #[test]
    fn a_ball_just_below_the_floor_lands_on_it() {
        // x <= 0 & v < 0 & x >= 0 (the guard and the landing in x >= 0).
        let (le, lt, ge) = (
            c(&[1.0, 0.0], Cmp::Le, 0.0),
            c(&[0.0, 1.0], Cmp::Lt, 0.0),
            c(&[1.0, 0.0], Cmp::Ge, 0.0),
        );
        let lits = [(&le, true), (&lt, true), (&ge, true)];
        let x = [-3e-10, -4.2];
        let p = nearest(&lits, &x, &[1e-9, 1e-9]).expect("lands");
        assert_eq!(p, vec![0.0, -4.2]);
        assert!(exactly(&lits, &p));
        // Not when the flow moved less than the distance to the floor.
        assert_eq!(nearest(&lits, &x, &[1e-10, 1e-10]), None);
    }

    #[test]
    fn a_slanted_face_is_met_exactly_not_within_a_rounding() {
        // 0.714285 x + y == 0 is a band; 0.1 x + 0.2 y >= 0.3 is not: the
        // double point on it must satisfy it as the decimals 1/10, 2/10,
        // 3/10 say, where 0.1 x + 0.2 y in doubles can read 0.3 while the
        // rational sum is below it.
        let g = c(&[0.1, 0.2], Cmp::Ge, 0.3);
        let h = c(&[1.0, 0.0], Cmp::Le, 1.0);
        let lits = [(&g, true), (&h, true)];
        for k in 0..200 {
            let x0 = 0.3 + 0.003 * k as f64;
            let y0 = (0.3 - 0.1 * x0) / 0.2 - 1e-9;
            let p = nearest(&lits, &[x0, y0], &[1e-8, 1e-8]).expect("lands");
            assert!(exactly(&lits, &p), "{p:?}");
            assert!(g.holds(&p) && h.holds(&p));
        }
    }

    #[test]
    fn strict_literals_are_left_strictly_and_false_equalities_refused() {
        let gt = c(&[1.0], Cmp::Le, 2.0);
        // not (x <= 2) is x > 2: from just below, a point above 2.
        let p = nearest(&[(&gt, false)], &[2.0 - 1e-12], &[1e-11]).expect("lands");
        assert!(p[0] > 2.0);
        let eq = c(&[1.0], Cmp::Eq, 0.0);
        assert_eq!(nearest(&[(&eq, false)], &[0.0], &[1.0]), None);
        // An empty intersection never lands.
        let (a, b) = (c(&[1.0], Cmp::Ge, 1.0), c(&[1.0], Cmp::Le, 0.0));
        assert_eq!(nearest(&[(&a, true), (&b, true)], &[0.5], &[10.0]), None);
    }

    #[test]
    fn a_coordinate_moves_no_farther_than_its_own_bound() {
        // x >= 1000 from x = 1 is out of x's reach however large y is.
        let ge = c(&[1.0, 0.0], Cmp::Ge, 1000.0);
        let far = [1.0, 1e20];
        assert_eq!(nearest(&[(&ge, true)], &far, &bounds(&far, &far)), None);
        // A face the flow crossed in x alone moves x, not the still y.
        let g = c(&[0.1, 0.2], Cmp::Ge, 0.3);
        let (lo, hi) = ([0.9999999995, 1.0], [1.0000000005, 1.0]);
        let w = bounds(&lo, &hi);
        let p = nearest(&[(&g, false)], &hi, &w).expect("lands");
        assert_eq!(p[1], 1.0);
        assert!(p[0] < 1.0 && (p[0] - hi[0]).abs() <= w[0]);
        // A coordinate with no room cannot be moved onto a face at all.
        let still = c(&[0.0, 1.0], Cmp::Ge, 1.0 + 1e-9);
        assert_eq!(nearest(&[(&still, true)], &hi, &w), None);
    }

    #[test]
    fn an_equality_lands_in_its_band() {
        let eq = c(&[1.0, 1.0], Cmp::Eq, 3.0);
        let p = nearest(&[(&eq, true)], &[1.5, 1.5 + 1e-7], &[1e-6, 1e-6]).expect("lands");
        assert!(eq.holds(&p) && exactly(&[(&eq, true)], &p));
    }
}
