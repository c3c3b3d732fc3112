//! A zonotope `Z` cut by a polytope `P = { x : h_i·x <= k_i }`: emptiness
//! and support functions of `Z ∩ P`, all as rigorous upper bounds.
//!
//! Every bound here is an instance of weak duality (eq. 9): for any
//! `λ >= 0`, `ρ(d, Z ∩ P) <= ρ(d - Σ λ_i h_i, Z) + Σ λ_i k_i`, and with
//! `d = 0` a negative right-hand side proves `Z ∩ P = ∅`. The multipliers
//! come from the cheapest source that works: a single half-space that
//! misses `Z` (`λ = e_i`); the exact one-dimensional minimisation over one
//! half-space (the right-hand side is convex and piecewise linear in `λ`,
//! with a kink per generator: sorted, then scanned), by coordinates when
//! several half-spaces cut `Z`; or a linear program ([`super::lp`]) where
//! that does not decide. The right-hand side
//! is then evaluated with its rounding bounded ([`weighted_bound`]).

use super::lp;
use super::model::Halfspace;
use super::rounding::{gamma, up};
use super::zonotope::Zonotope;

/// `ρ(d - Σ w_i h_i, Z) + Σ w_i k_i` rounded up, for `w_i >= 0`
/// (negative entries are read as 0): an upper bound on `ρ(d, Z ∩ P)`.
pub fn weighted_bound(z: &Zonotope, d: &[f64], rows: &[&Halfspace], w: &[f64]) -> f64 {
    let n = z.dim();
    let mut e = d.to_vec();
    let mut e_err = vec![0.0; n];
    let mut wk = 0.0;
    let mut wk_mag = 0.0;
    let mut used = 0usize;
    for (h, &wi) in rows.iter().zip(w) {
        let wi = if wi.is_finite() { wi.max(0.0) } else { 0.0 };
        if wi == 0.0 {
            continue;
        }
        used += 1;
        for i in 0..n {
            e[i] -= wi * h.normal[i];
            e_err[i] += (wi * h.normal[i]).abs();
        }
        wk += wi * h.offset;
        wk_mag += (wi * h.offset).abs();
    }
    if used == 0 {
        return z.support(d);
    }
    // |e_exact - e| <= γ_{2(used+1)} (|d| + Σ w |h|), componentwise; the
    // support of the difference is at most its 1-norm times max ‖x‖_∞.
    let g = gamma(2 * (used + 1));
    let diff: f64 = (0..n).map(|i| (d[i].abs() + e_err[i]) * g).sum();
    let diff = up(diff * (1.0 + gamma(n + 1)));
    let value = z.support(&e) + up(diff * z.magnitude()) + wk + up(wk_mag * gamma(used + 1));
    up(value + up(value.abs() * gamma(4)))
}

/// Whether a single half-space leaves `Z` out (`min_{x∈Z} h·x > k`).
fn misses(z: &Zonotope, h: &Halfspace) -> bool {
    let neg: Vec<f64> = h.normal.iter().map(|v| -v).collect();
    -z.support(&neg) > h.offset
}

/// Whether `Z` lies inside the half-space (`ρ(h, Z) <= k`).
pub fn inside(z: &Zonotope, h: &Halfspace) -> bool {
    z.support(&h.normal) <= h.offset
}

/// How to decide the cases that the cheap methods do not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Exactness {
    /// Use a linear program for an emptiness that several half-spaces
    /// decide together and the cheap methods (a point search, coordinate
    /// descent on the multipliers) do not.
    pub lp: bool,
    /// Also refine the support bounds of jump sets by linear programs.
    pub lp_hulls: bool,
}

/// `Z` with the rows of `P` that cut it (those that contain `Z` dropped,
/// duplicates dropped).
#[derive(Debug)]
pub struct Cut<'a> {
    z: &'a Zonotope,
    rows: Vec<&'a Halfspace>,
}

/// Coordinate-descent sweeps over the multipliers.
const SWEEPS: usize = 8;

impl<'a> Cut<'a> {
    /// `None` when a row misses `Z` (then `Z ∩ P = ∅`, proved).
    pub fn new(z: &'a Zonotope, rows: impl IntoIterator<Item = &'a Halfspace>) -> Option<Cut<'a>> {
        let mut out: Vec<&Halfspace> = Vec::new();
        for h in rows {
            if misses(z, h) {
                return None;
            }
            if !inside(z, h) && !out.contains(&h) {
                out.push(h);
            }
        }
        Some(Cut { z, rows: out })
    }

    /// The zonotope cut.
    pub fn zonotope(&self) -> &'a Zonotope {
        self.z
    }

    /// The cutting rows.
    pub fn rows(&self) -> &[&'a Halfspace] {
        &self.rows
    }

    /// Number of cutting rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// A point of `Z` (approximately) in every cutting row, by moving from
    /// the center towards the minimiser over `Z` of the most violated row;
    /// `true` when one was found. Only ever used to skip an emptiness proof
    /// that cannot succeed: reading a set as non-empty is always sound.
    fn finds_point(&self) -> bool {
        let z = self.z;
        let n = z.dim();
        let mut x: Vec<f64> = z.center.iter().copied().collect();
        for _ in 0..(4 * self.rows.len() + 8) {
            let mut worst: Option<(usize, f64)> = None;
            for (r, h) in self.rows.iter().enumerate() {
                let v = h.value(&x) - h.offset;
                let scale = 1e-12 * (1.0 + h.offset.abs());
                if v > scale && worst.is_none_or(|(_, w)| v > w) {
                    worst = Some((r, v));
                }
            }
            let Some((r, excess)) = worst else {
                return true;
            };
            let h = self.rows[r];
            let mut v: Vec<f64> = z.center.iter().copied().collect();
            for j in 0..z.order() {
                let g = z.generators.column(j);
                let s: f64 = g.iter().zip(&h.normal).map(|(a, b)| a * b).sum();
                let sign = if s > 0.0 { -1.0 } else { 1.0 };
                for i in 0..n {
                    v[i] += sign * g[i];
                }
            }
            for i in 0..n {
                v[i] -= h.normal[i].signum() * z.radius[i];
            }
            let drop = h.value(&x) - h.value(&v);
            if drop <= 0.0 {
                return false;
            }
            let t = excess / drop * (1.0 + 1e-9);
            if t > 1.0 {
                return false;
            }
            for i in 0..n {
                x[i] += t * (v[i] - x[i]);
            }
        }
        false
    }

    /// Multipliers for eq. 9 in direction `d` by coordinate descent: each
    /// coordinate minimised exactly ([`best_multiplier`]), a few sweeps.
    fn descend(&self, d: &[f64], fixed: Option<usize>) -> Vec<f64> {
        let n = self.z.dim();
        let r_count = self.rows.len();
        let mut lambda = vec![0.0; r_count];
        if let Some(f) = fixed {
            lambda[f] = 1.0;
        }
        let mut last = f64::INFINITY;
        for _ in 0..SWEEPS {
            for r in 0..r_count {
                if Some(r) == fixed {
                    continue;
                }
                let mut e = d.to_vec();
                for (s, h) in self.rows.iter().enumerate() {
                    if s != r && lambda[s] != 0.0 {
                        for i in 0..n {
                            e[i] -= lambda[s] * h.normal[i];
                        }
                    }
                }
                if let Some(l) = best_multiplier(self.z, &e, self.rows[r]) {
                    lambda[r] = l;
                }
            }
            if r_count <= 1 || (r_count == 2 && fixed.is_some()) {
                break;
            }
            let b = weighted_bound(self.z, d, &self.rows, &lambda);
            if b >= last - 1e-12 * (1.0 + b.abs()) {
                break;
            }
            last = b;
        }
        lambda
    }

    /// Whether `Z ∩ P = ∅` is proved (`false`: maybe not empty).
    pub fn proved_empty(&self, how: Exactness) -> bool {
        let r_count = self.rows.len();
        if r_count < 2 || self.finds_point() {
            return false;
        }
        let zero = vec![0.0; self.z.dim()];
        // Min of h_r·x over Z cut by the other rows, above k_r: eq. 9 with
        // d = 0 and the multiplier of row r fixed at 1.
        for r in 0..r_count {
            let y = self.descend(&zero, Some(r));
            if weighted_bound(self.z, &zero, &self.rows, &y) < 0.0 {
                return true;
            }
        }
        if how.lp
            && let Some(y) = lp::emptiness_multipliers(self.z, &self.rows)
        {
            return weighted_bound(self.z, &zero, &self.rows, &y) < 0.0;
        }
        false
    }

    /// An upper bound on `ρ(d, Z ∩ P)` by coordinate descent.
    pub fn support(&self, d: &[f64]) -> f64 {
        if self.rows.is_empty() {
            return self.z.support(d);
        }
        let lambda = self.descend(d, None);
        weighted_bound(self.z, d, &self.rows, &lambda).min(self.z.support(d))
    }

    /// An upper bound on `ρ(d, Z ∩ P)` from a linear program's multipliers
    /// (the bound of [`Cut::support`] when the solver gives none).
    pub fn support_lp(&self, d: &[f64]) -> f64 {
        let cheap = self.support(d);
        if self.rows.len() < 2 {
            return cheap;
        }
        match lp::support_multipliers(self.z, d, &self.rows) {
            Some(l) => cheap.min(weighted_bound(self.z, d, &self.rows, &l)),
            None => cheap,
        }
    }

    /// Box bounds `(lo, hi)` of `Z ∩ P` (by [`Cut::support`]).
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        if self.rows.is_empty() {
            return self.z.bounds();
        }
        let n = self.z.dim();
        let mut lo = vec![0.0; n];
        let mut hi = vec![0.0; n];
        let mut d = vec![0.0; n];
        for i in 0..n {
            d[i] = 1.0;
            hi[i] = self.support(&d);
            d[i] = -1.0;
            lo[i] = -self.support(&d);
            d[i] = 0.0;
        }
        (lo, hi)
    }
}

/// The `λ >= 0` minimising `ρ(d - λ h, Z) + λ k` (computed in floating
/// point; any result gives a valid bound through [`weighted_bound`]).
/// `None` when the minimum is `-∞` (then `Z ∩ {h·x <= k}` is empty).
pub fn best_multiplier(z: &Zonotope, d: &[f64], h: &Halfspace) -> Option<f64> {
    let n = z.dim();
    let hc: f64 = h
        .normal
        .iter()
        .zip(z.center.iter())
        .map(|(a, b)| a * b)
        .sum();
    let mut slope = h.offset - hc;
    let mut kinks: Vec<(f64, f64)> = Vec::new();
    let mut push = |p: f64, q: f64, slope: &mut f64| {
        if p != 0.0 {
            *slope -= q * p.signum();
        } else {
            *slope += q.abs();
        }
        if q != 0.0 && p != 0.0 && p.signum() == q.signum() {
            kinks.push((p / q, 2.0 * q.abs()));
        }
    };
    for j in 0..z.order() {
        let g = z.generators.column(j);
        let p: f64 = g.iter().zip(d).map(|(a, b)| a * b).sum();
        let q: f64 = g.iter().zip(&h.normal).map(|(a, b)| a * b).sum();
        push(p, q, &mut slope);
    }
    for i in 0..n {
        if z.radius[i] > 0.0 {
            push(d[i] * z.radius[i], h.normal[i] * z.radius[i], &mut slope);
        }
    }
    if slope >= 0.0 {
        return Some(0.0);
    }
    kinks.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (lambda, jump) in kinks {
        slope += jump;
        if slope >= 0.0 {
            return Some(lambda);
        }
    }
    None
}

/// An upper bound on `ρ(d, Z ∩ P)`; `None` when `Z ∩ P = ∅` is proved.
pub fn support(z: &Zonotope, d: &[f64], rows: &[&Halfspace], how: Exactness) -> Option<f64> {
    let cut = Cut::new(z, rows.iter().copied())?;
    if cut.len() >= 2 && cut.proved_empty(how) {
        return None;
    }
    Some(if how.lp_hulls {
        cut.support_lp(d)
    } else {
        cut.support(d)
    })
}

/// Exact rational evaluation of eq. 9, for the questions a floating-point
/// bound cannot settle: whether a set that meets only the boundary of a
/// strict constraint misses the constraint itself (`h·x >= k` on the set
/// holds with equality somewhere, and an upper-rounded bound is always a
/// little too weak to show it).
pub mod exact {
    use super::{Cut, Exactness, lp};
    use crate::reach::model::Halfspace;
    use crate::reach::zonotope::Zonotope;
    use hybrid_automaton::certificate::{Rational, rational_of_f64};

    fn zero() -> Rational {
        Rational::from_integer(0.into())
    }

    fn abs(r: Rational) -> Rational {
        if r < zero() { -r } else { r }
    }

    /// The exact rational value of a finite double.
    pub fn q(v: f64) -> Option<Rational> {
        rational_of_f64(v)
    }

    /// `h·x` exactly, for a state of doubles.
    pub fn value(h: &Halfspace, x: &[f64]) -> Option<Rational> {
        let mut s = zero();
        for (a, v) in h.normal.iter().zip(x) {
            s += q(*a)? * q(*v)?;
        }
        Some(s)
    }

    /// Whether `x` satisfies `h·x <= k` (`strict`: `h·x < k`) exactly.
    pub fn satisfies(h: &Halfspace, x: &[f64], strict: bool) -> bool {
        let (Some(v), Some(k)) = (value(h, x), q(h.offset)) else {
            return false;
        };
        if strict { v < k } else { v <= k }
    }

    /// `ρ(d, Z) = d·c + Σ_j |d·g_j| + Σ_i |d_i| r_i` exactly.
    fn support(z: &Zonotope, d: &[Rational]) -> Option<Rational> {
        let n = z.dim();
        let mut s = zero();
        for i in 0..n {
            if d[i] != zero() {
                s += &d[i] * q(z.center[i])?;
                s += abs(d[i].clone()) * q(z.radius[i])?;
            }
        }
        for j in 0..z.order() {
            let mut p = zero();
            for i in 0..n {
                let g = z.generators[(i, j)];
                if g != 0.0 && d[i] != zero() {
                    p += &d[i] * q(g)?;
                }
            }
            s += abs(p);
        }
        Some(s)
    }

    /// `ρ(d - Σ w_i h_i, Z) + Σ w_i k_i` exactly (`w_i >= 0`): an upper
    /// bound on `max d·x` over `Z ∩ P`.
    fn weighted(
        z: &Zonotope,
        d: &[Rational],
        rows: &[&Halfspace],
        w: &[Rational],
    ) -> Option<Rational> {
        let mut e = d.to_vec();
        let mut wk = zero();
        for (h, wi) in rows.iter().zip(w) {
            if *wi == zero() {
                continue;
            }
            for (ei, a) in e.iter_mut().zip(&h.normal) {
                if *a != 0.0 {
                    *ei -= wi * q(*a)?;
                }
            }
            wk += wi * q(h.offset)?;
        }
        Some(support(z, &e)? + wk)
    }

    /// The multiplier `1/μ` of a row `a·x <= b` whose normal is exactly
    /// `-μ h` with `μ > 0` (the row says `h·x >= -b/μ`).
    fn opposite(a: &Halfspace, h: &Halfspace) -> Option<Rational> {
        let j = h.normal.iter().position(|v| *v != 0.0)?;
        let mu = -(q(a.normal[j])? / q(h.normal[j])?);
        if mu <= zero() {
            return None;
        }
        for (ai, hi) in a.normal.iter().zip(&h.normal) {
            if q(*ai)? != -(&mu * q(*hi)?) {
                return None;
            }
        }
        Some(Rational::from_integer(1.into()) / mu)
    }

    /// Whether `Z ∩ C ∩ { x : h·x < k }` is proved empty: some `λ >= 0`
    /// over the rows of `C` makes eq. 9 in direction `-h` at most `-k` in
    /// exact arithmetic, so `h·x >= k` on all of `Z ∩ C`. The multipliers
    /// tried: none; `1/μ` on a row that is exactly `-μ h` (the strict row's
    /// complement, as a location's invariant `t >= 120` is for `t < 120`);
    /// coordinate descent; and, with `how.lp`, a linear program's duals.
    /// They are only candidates: the exact evaluation decides.
    pub fn strict_part_empty(
        z: &Zonotope,
        closed: &[&Halfspace],
        strict: &Halfspace,
        how: Exactness,
    ) -> bool {
        let Some(k) = q(strict.offset) else {
            return false;
        };
        let Some(d) = strict
            .normal
            .iter()
            .map(|v| q(-v))
            .collect::<Option<Vec<Rational>>>()
        else {
            return false;
        };
        let target = -k;
        let proves = |rows: &[&Halfspace], w: &[Rational]| {
            weighted(z, &d, rows, w).is_some_and(|b| b <= target)
        };
        if proves(&[], &[]) {
            return true;
        }
        for (i, a) in closed.iter().enumerate() {
            if let Some(l) = opposite(a, strict) {
                let mut w = vec![zero(); closed.len()];
                w[i] = l;
                if proves(closed, &w) {
                    return true;
                }
            }
        }
        let Some(cut) = Cut::new(z, closed.iter().copied()) else {
            // A row misses Z: Z ∩ C is empty (rounded bounds, sound).
            return true;
        };
        if cut.rows.is_empty() {
            return false;
        }
        let neg: Vec<f64> = strict.normal.iter().map(|v| -v).collect();
        // Each floating-point candidate as it is and with its entries
        // snapped to nearby small fractions (an equality such as t >= 120
        // from t - y >= 120 and y >= 0 needs multipliers of exactly 1).
        let try_floats = |l: &[f64]| -> bool {
            let plain: Vec<Rational> = l
                .iter()
                .map(|v| {
                    if v.is_finite() && *v > 0.0 {
                        q(*v).unwrap_or_else(zero)
                    } else {
                        zero()
                    }
                })
                .collect();
            let snapped: Vec<Rational> = l.iter().map(|v| snap(*v)).collect();
            proves(&cut.rows, &plain) || proves(&cut.rows, &snapped)
        };
        if try_floats(&cut.descend(&neg, None)) {
            return true;
        }
        how.lp && lp::support_multipliers(z, &neg, &cut.rows).is_some_and(|l| try_floats(&l))
    }

    /// The fraction with denominator at most 4096 nearest `v` (by continued
    /// fractions) when it is within `1e-7 (1 + |v|)` of it; else `v` itself
    /// (0 for a value that is not positive and finite).
    fn snap(v: f64) -> Rational {
        if !(v.is_finite() && v > 0.0) {
            return zero();
        }
        let exact = q(v).unwrap_or_else(zero);
        if v > 1e12 {
            return exact;
        }
        let (mut h0, mut h1) = (0i128, 1i128);
        let (mut k0, mut k1) = (1i128, 0i128);
        let mut x = v;
        for _ in 0..40 {
            let a = x.floor();
            let ai = a as i128;
            let (h2, k2) = (ai * h1 + h0, ai * k1 + k0);
            if k2 > 4096 {
                break;
            }
            (h0, h1, k0, k1) = (h1, h2, k1, k2);
            if (h1 as f64 / k1 as f64 - v).abs() <= 1e-7 * (1.0 + v) {
                return Rational::new(h1.into(), k1.into());
            }
            let frac = x - a;
            if frac <= 0.0 {
                break;
            }
            x = 1.0 / frac;
        }
        exact
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square() -> Zonotope {
        Zonotope::from_box(&[-1.0, -1.0], &[1.0, 1.0])
    }

    #[test]
    fn one_half_space_is_exact() {
        // The square cut by x + y <= 0: max x is 1 (at (1, -1)).
        let z = unit_square();
        let h = Halfspace::new(vec![1.0, 1.0], 0.0);
        let how = Exactness {
            lp: false,
            lp_hulls: false,
        };
        let s = support(&z, &[1.0, 0.0], &[&h], how).unwrap();
        assert!((s - 1.0).abs() < 1e-12, "{s}");
        // max x + 2y = 1 at (-1, 1).
        let s = support(&z, &[1.0, 2.0], &[&h], how).unwrap();
        assert!((1.0..1.0 + 1e-12).contains(&s), "{s}");
        // Cut by x >= 0.5: max -x = -0.5.
        let h = Halfspace::new(vec![-1.0, 0.0], -0.5);
        let s = support(&z, &[-1.0, 0.0], &[&h], how).unwrap();
        assert!((-0.5..-0.5 + 1e-12).contains(&s), "{s}");
    }

    #[test]
    fn emptiness_needs_the_lp_when_no_row_misses() {
        // x + y >= 1.5 and x - y >= 1.5 each cut the square; together they
        // need x >= 1.5.
        let z = unit_square();
        let a = Halfspace::new(vec![-1.0, -1.0], -1.5);
        let b = Halfspace::new(vec![-1.0, 1.0], -1.5);
        // Coordinate descent proves it without a linear program.
        let cut = Cut::new(&z, [&a, &b]).unwrap();
        assert_eq!(cut.len(), 2);
        assert!(cut.proved_empty(Exactness {
            lp: false,
            lp_hulls: false
        }));
        // Loosened to 0.5, the intersection is a triangle with max x = 1.
        let a = Halfspace::new(vec![-1.0, -1.0], -0.5);
        let b = Halfspace::new(vec![-1.0, 1.0], -0.5);
        for lp in [false, true] {
            let how = Exactness { lp, lp_hulls: lp };
            assert!(!Cut::new(&z, [&a, &b]).unwrap().proved_empty(how));
            let s = support(&z, &[0.0, 1.0], &[&a, &b], how).unwrap();
            // max y on the triangle x >= 0.5 + |y|, x <= 1: y = 0.5.
            assert!((0.5..0.5 + 1e-6).contains(&s), "lp {lp}: {s}");
        }
    }

    #[test]
    fn a_strict_row_against_its_closed_complement_is_empty_exactly() {
        // The box t in [119, 121] cut by t >= 120 meets t < 120 only in its
        // closure t <= 120 (at t = 120): the strict part is empty, and
        // exactly so; no rounded bound could show it.
        let z = Zonotope::from_box(&[119.0, -1.0], &[121.0, 1.0]);
        let inv = Halfspace::new(vec![-1.0, 0.0], -120.0);
        let strict = Halfspace::new(vec![1.0, 0.0], 120.0);
        for lp in [false, true] {
            let how = Exactness { lp, lp_hulls: lp };
            assert!(exact::strict_part_empty(&z, &[&inv], &strict, how));
            // Rounded bounds leave it open: the closure is not empty.
            assert!(!Cut::new(&z, [&inv, &strict]).unwrap().proved_empty(how));
            // Moved by 5e-8 below 120, the invariant lets t < 120 in.
            let thin = Halfspace::new(vec![-1.0, 0.0], -(120.0 - 5e-8));
            assert!(!exact::strict_part_empty(&z, &[&thin], &strict, how));
            // A scaled complement (-2 t <= -240) is found as well.
            let scaled = Halfspace::new(vec![-2.0, 0.0], -240.0);
            assert!(exact::strict_part_empty(&z, &[&scaled], &strict, how));
        }
        // A complement that only holds with the other rows: t >= 120 from
        // t - y >= 120 and y >= 0 (the syntactic match does not see it, the
        // coordinate descent stalls where the bound is flat; the LP's duals,
        // snapped to 1, prove it).
        let a = Halfspace::new(vec![-1.0, 1.0], -120.0);
        let b = Halfspace::new(vec![0.0, -1.0], 0.0);
        let how = Exactness {
            lp: true,
            lp_hulls: false,
        };
        assert!(exact::strict_part_empty(&z, &[&a, &b], &strict, how));
        assert!(!exact::strict_part_empty(&z, &[&a], &strict, how));
        // 5e-8 short of the equality, the LP's duals no longer prove it.
        let b_thin = Halfspace::new(vec![0.0, -1.0], 5e-8);
        assert!(!exact::strict_part_empty(&z, &[&a, &b_thin], &strict, how));
        // Exact evaluation of a strict and a closed row at a boundary point.
        assert!(!exact::satisfies(&strict, &[120.0, 0.0], true));
        assert!(exact::satisfies(&strict, &[120.0, 0.0], false));
        assert!(exact::satisfies(
            &strict,
            &[120.0f64.next_down(), 0.0],
            true
        ));
    }

    #[test]
    fn a_missing_row_proves_emptiness() {
        let z = unit_square();
        let h = Halfspace::new(vec![1.0, 0.0], -1.5);
        let how = Exactness {
            lp: false,
            lp_hulls: false,
        };
        assert!(Cut::new(&z, [&h]).is_none());
        assert!(support(&z, &[1.0, 0.0], &[&h], how).is_none());
    }
}
