//! Flowpipes of one mode: a sequence of zonotopes `Ω_k`, each containing
//! every state reachable at a time in `[k r, (k+1) r]` from the initial set
//! (Girard 2005; the input part wrapping-free, as in Girard, Le Guernic and
//! Maler 2006), with every discretisation and rounding error bounded.
//!
//! For `x' = A x + b + w`, `w ∈ W = [-ω, ω]` (the input box's center is
//! folded into `b`), `f(x) = A x + b`, `Φ = e^{A r}`, `Γ = ∫_0^r e^{A s} ds`:
//!
//! ```text
//! x(t) = x0 + Γ(t) f(x0) + x_w(t)                                       (eq. 4)
//! Ω_0  = { x0 + λ Γ f(x0) : x0 ∈ X0, λ ∈ [0, 1] } ⊕ E ⊕ V               (eq. 5)
//! Ω_k  = T^k(Ω_0) ⊕ ⊕_{j<k} Φ^j V,   T(x) = Φ x + Γ b                   (eq. 6)
//! ```
//!
//! - The chord set of eq. 5 is the zonotope with center `c + ½ Γ f(c)` and
//!   generators `[G + ½ Γ A G, ½ Γ A G, ½ Γ f(c)]` for `X0 = c ⊕ G[-1,1]^m`.
//! - `E` bounds the distance to the chord: with `t = λ r`,
//!   `Γ(t) - λ Γ(r) = Σ_{i>=1} (λ^{i+1} - λ) r^{i+1} A^i / (i+1)!`, and
//!   `|λ^{i+1} - λ| <= c_i = i (i+1)^{-1-1/i}`; `E` is the box of radius
//!   `Σ_{i<=3} c_i r^{i+1}/(i+1)! z_i + r^5 s e^a / 120 ‖z_3‖` (eq. 7)
//!   with `a = r ‖A‖_∞`, `s_k` the `k`-th row sum of `|A|` (the
//!   remainder's `k`-th component is `(A A^{i-4} A^3 y)_k`, at most
//!   `s_k ‖A‖^{i-4} ‖z_3‖`), and `z_i >= |A^i y|` over `y ∈ f(X0)`, the
//!   smaller in each component of `|A| z_{i-1}` (`z_0 = ȳ >= |f(x0)|` over
//!   `X0`) and the bound of the zonotope `A^i f(X0)` (`f(X0)` is the
//!   zonotope `f(c) ⊕ A G`), plus the bound `η_k ‖ȳ‖` on the
//!   error of the computed `Γ̂` (per row, eq. 8a), plus the rounding of the
//!   construction.
//! - `V` is the box of radius `Γ_{|A|}(r) ω >= |x_w(t)|` for `t <= r`
//!   (`|e^{A s}| <= e^{|A| s}` entrywise).
//! - `T^k(Ω_0)` is computed by `Ẑ_k = fl(Φ̂ Ẑ_{k-1} + Γ̂ b)` (no wrapping:
//!   the generators are mapped, never boxed). Its error is bounded by
//!   telescoping (`T(a) - T(b) = Φ (a - b)`):
//!   `T^k(z) - Ẑ_k z = Σ_j Φ^{k-j} (T(Ẑ_{j-1} z) - Ẑ_j z)`, each term
//!   `<= ‖Φ^{k-j}‖ (δ ζ_{j-1} + δ_b)` with `δ = η + γ_n ‖Φ̂‖`,
//!   `η >= ‖Φ - Φ̂‖, ‖Γ - Γ̂‖`, `ζ_j >= max_{z ∈ Ẑ_j} ‖z‖`, and `δ_b` the
//!   error of `Γ̂ b` and of the sum; the powers' norms are bounded through the
//!   computed powers `P̂_i = fl(Φ̂ P̂_{i-1})`:
//!   `‖Φ^i‖ <= ‖P̂_i‖ + i δ μ_{i-1} M_{i-1}`, `μ_i >= max_{l<=i} ‖Φ^l‖`,
//!   `M_i = max_{l<=i} ‖P̂_l‖` (eq. 8). The sum of eq. 6's input boxes is
//!   kept as a box (its interval hull is the sum of the hulls).
//! - The error is also bounded per component, and each segment's box term
//!   is the smaller of the two bounds in each component. The error
//!   `d_k = T^k(z) - Ẑ_k z` satisfies `d_{k+1} = Φ d_k + l_{k+1}` with the
//!   local error `l_{k+1} = T(Ẑ_k z) - Ẑ_{k+1} z`, so
//!
//!   ```text
//!   v_0 = 0,  v_{k+1} = min( |Φ̂| v_k + η_i ‖v_k‖ + λ_{k+1},  μ_k Σ_{j<=k+1} β_j )  (eq. 8a)
//!   λ_{k+1,i} = η_i ζ_k + δ_{b,i} + γ_{n+2} (|Φ̂| (|ĉ_k| + |Ĝ_k| 1) + |Γ̂ b|)_i
//!   ```
//!
//!   bounds `|d_k|` componentwise, where `η_i` bounds the `i`-th row sums
//!   of `|Φ - Φ̂|` and `|Γ - Γ̂|` and `δ_{b,i} = η_i ‖b‖ + 2 γ_{n+3} (|Γ̂| |b|)_i`
//!   the error of `fl(Γ̂ b)`. A zero row `i` of `A` (a clock, or any
//!   constant rate `x_i' = b_i`) has the rows `e_i^T` of `Φ` and `r e_i^T`
//!   of `Γ` exactly; `Φ̂` and `Γ̂` are given those rows, so `η_i = 0`, its
//!   component of eq. 8a is only the rounding of its own sums, its `E` of
//!   eq. 7 is zero, and its share of `Φ^k V` is `V_i = r ω_i`. The scalar
//!   bound alone would give such a row the error of the fastest dynamics;
//!   the recursion through `|Φ̂|` alone would grow like `e^{‖A‖ t}` for a
//!   rotation; their minimum has neither fault.

use super::expm::{expm, norm_inf};
use super::model::AffineFlow;
use super::rounding::{gamma, up};
use super::zonotope::Zonotope;
use nalgebra::{DMatrix, DVector};

/// The per-mode matrices of one time step `r`.
#[derive(Debug, Clone)]
pub struct Discretisation {
    /// Time step `r`.
    pub step: f64,
    a: DMatrix<f64>,
    a_abs: DMatrix<f64>,
    a_norm: f64,
    /// `b` plus the input box's center.
    b: DVector<f64>,
    phi: DMatrix<f64>,
    gamma_m: DMatrix<f64>,
    gamma_abs: DMatrix<f64>,
    /// `η_i`: bound on the `i`-th row sums of `|Φ - Φ̂|` and `|Γ - Γ̂|`:
    /// `η`, or 0 for an exact row (eq. 8a).
    eta_row: DVector<f64>,
    /// Rows `i` of `A` that are zero: `e_i^T Φ = e_i^T`, `e_i^T Γ = r e_i^T`
    /// exactly, and `Φ̂`, `Γ̂` hold them so.
    exact_row: Vec<bool>,
    /// `|Φ̂|`.
    phi_abs: DMatrix<f64>,
    /// `δ = η + γ_n ‖Φ̂‖` of eq. 8.
    delta: f64,
    /// Radius of `V` (zero without input).
    input_box: DVector<f64>,
    /// `Γ̂ b`, the constant part of `T`.
    gb: DVector<f64>,
    /// `δ_b`: bound on `‖Γ b - Γ̂ b‖` plus the rounding of `fl(Γ̂ b)`.
    delta_b: f64,
    /// The same per component (eq. 8a).
    delta_b_row: DVector<f64>,
}

/// Converts a row-major matrix.
pub fn to_matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    let n = rows.len();
    let m = rows.first().map_or(0, |r| r.len());
    DMatrix::from_fn(n, m, |i, j| rows[i][j])
}

fn abs_m(m: &DMatrix<f64>) -> DMatrix<f64> {
    m.map(|v| v.abs())
}

/// `|M| v` for nonnegative `v`, rounded up (`n`-term dot products).
fn abs_mul_up(m_abs: &DMatrix<f64>, v: &DVector<f64>) -> DVector<f64> {
    let g = 1.0 + gamma(m_abs.ncols() + 1);
    let p = m_abs * v;
    p.map(|x| up(x * g))
}

fn row_abs_sums(m: &DMatrix<f64>) -> DVector<f64> {
    DVector::from_iterator(
        m.nrows(),
        (0..m.nrows()).map(|i| m.row(i).iter().map(|v| v.abs()).sum::<f64>()),
    )
}

/// `max_i (|c_i| + Σ_j |g_ij| + r_i)` rounded up.
fn magnitude(c: &DVector<f64>, g: &DMatrix<f64>, r: Option<&DVector<f64>>) -> f64 {
    let k = 1.0 + gamma(g.ncols() + 3);
    let mut best: f64 = 0.0;
    for i in 0..c.len() {
        let s =
            c[i].abs() + g.row(i).iter().map(|v| v.abs()).sum::<f64>() + r.map_or(0.0, |r| r[i]);
        best = best.max(s);
    }
    up(best * k)
}

impl Discretisation {
    /// The matrices of `flow` for step `r`; `None` when the exponential
    /// overflows or has no finite error bound.
    pub fn new(flow: &AffineFlow, r: f64) -> Option<Discretisation> {
        let a = to_matrix(&flow.a);
        let n = a.nrows();
        let mut b = DVector::from_vec(flow.b.clone());
        let mut omega = DVector::zeros(n);
        let mut center_err = DVector::zeros(n);
        if let Some((lo, hi)) = &flow.input {
            for i in 0..n {
                let mid = 0.5 * (lo[i] + hi[i]);
                let half = 0.5 * (hi[i] - lo[i]);
                // b + mid is rounded; fold the rounding into the radius.
                let bm = b[i] + mid;
                let exact_reach = (bm - (b[i] + lo[i])).abs().max((b[i] + hi[i] - bm).abs());
                center_err[i] = up((exact_reach - half).max(0.0)
                    + gamma(3) * (b[i].abs() + lo[i].abs() + hi[i].abs()));
                omega[i] = up(half + center_err[i]);
                b[i] = bm;
            }
        }
        // e^{[[A, I], [0, 0]] r} = [[Φ, Γ], [0, I]].
        let mut aug = DMatrix::zeros(2 * n, 2 * n);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&a * r));
        for i in 0..n {
            aug[(i, n + i)] = r;
        }
        let e = expm(&aug);
        if !e.error.is_finite() {
            return None;
        }
        let mut phi = e.value.view((0, 0), (n, n)).into_owned();
        let mut gamma_m = e.value.view((0, n), (n, n)).into_owned();
        // A zero row of A (a clock, or any constant rate): the row of
        // Φ = Σ A^i r^i / i! is e_i^T and that of Γ is r e_i^T, exactly, and
        // both are representable; putting them in Φ̂ and Γ̂ makes those rows
        // free of the exponential's error (η_i = 0).
        let exact_row: Vec<bool> = (0..n).map(|i| a.row(i).iter().all(|v| *v == 0.0)).collect();
        for i in (0..n).filter(|&i| exact_row[i]) {
            for j in 0..n {
                phi[(i, j)] = if i == j { 1.0 } else { 0.0 };
                gamma_m[(i, j)] = if i == j { r } else { 0.0 };
            }
        }
        let eta_row =
            DVector::from_iterator(n, (0..n).map(|i| if exact_row[i] { 0.0 } else { e.error }));
        let a_abs = abs_m(&a);
        // V: Γ_{|A|}(r) ω, with Γ_{|A|} bounded above entrywise by its
        // computed value plus its error bound.
        let input_box = if omega.iter().any(|&w| w > 0.0) {
            let mut aug_abs = DMatrix::zeros(2 * n, 2 * n);
            aug_abs.view_mut((0, 0), (n, n)).copy_from(&(&a_abs * r));
            for i in 0..n {
                aug_abs[(i, n + i)] = r;
            }
            let ea = expm(&aug_abs);
            if !ea.error.is_finite() {
                return None;
            }
            let mut ga = ea
                .value
                .view((0, n), (n, n))
                .map(|v| up(v.abs() + ea.error));
            // A zero row of |A| has the row r e_i^T of Γ_{|A|}, exactly.
            for i in (0..n).filter(|&i| exact_row[i]) {
                for j in 0..n {
                    ga[(i, j)] = if i == j { r } else { 0.0 };
                }
            }
            abs_mul_up(&ga, &omega)
        } else {
            DVector::zeros(n)
        };
        let phi_norm = norm_inf(&phi);
        // The addition of Γ̂ b to Φ̂ c rounds too: γ_{n+2} instead of γ_n.
        let delta = up(e.error + gamma(n + 2) * phi_norm);
        let gb = &gamma_m * &b;
        let b_norm = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let gb_mag = abs_mul_up(&abs_m(&gamma_m), &b.map(|v| v.abs()));
        let gb_mag = gb_mag.iter().fold(0.0f64, |m, v| m.max(*v));
        let delta_b = up(e.error * b_norm + gamma(n + 3) * gb_mag * 2.0);
        let gb_mag_row = abs_mul_up(&abs_m(&gamma_m), &b.map(|v| v.abs()));
        let delta_b_row = DVector::from_iterator(
            n,
            (0..n).map(|i| up(eta_row[i] * b_norm + gamma(n + 3) * gb_mag_row[i] * 2.0)),
        );
        Some(Discretisation {
            gb,
            delta_b,
            delta_b_row,
            eta_row,
            exact_row,
            phi_abs: abs_m(&phi),
            step: r,
            a_norm: norm_inf(&a),
            gamma_abs: abs_m(&gamma_m),
            a,
            a_abs,
            b,
            phi,
            gamma_m,
            delta,
            input_box,
        })
    }

    /// `Ω_0` of eq. 5 for the initial set `x0`, with its box folded into
    /// the generators (ready for [`Propagation`]).
    pub fn first_segment(&self, x0: &Zonotope) -> Zonotope {
        let n = self.a.nrows();
        let r = self.step;
        let x0 = x0.with_box_as_generators();
        let c = &x0.center;
        let g = &x0.generators;
        let m = g.ncols();
        let fc = &self.a * c + &self.b;
        let ag = &self.a * g;
        // ȳ >= |f(x)| over X0, with the rounding of fc and AG.
        let abs_c = c.map(|v| v.abs());
        let g_rows = row_abs_sums(g);
        let ac_mag = abs_mul_up(&self.a_abs, &abs_c);
        let ag_mag = abs_mul_up(&self.a_abs, &g_rows);
        let b_abs = self.b.map(|v| v.abs());
        let fc_err = (&ac_mag + &b_abs + &ag_mag).map(|v| up(v * gamma(n + 2)));
        let ybar = DVector::from_iterator(
            n,
            (0..n).map(|i| {
                up(fc[i].abs() + ag.row(i).iter().map(|v| v.abs()).sum::<f64>() + fc_err[i])
            }),
        );
        let ybar_norm = up(ybar.iter().fold(0.0f64, |a, &b| a.max(b)));

        // The chord zonotope.
        let gfc = &self.gamma_m * &fc;
        let gag = &self.gamma_m * &ag;
        let center = c + &gfc * 0.5;
        let mut gens = DMatrix::zeros(n, 2 * m + 1);
        gens.columns_mut(0, m).copy_from(&(g + &gag * 0.5));
        gens.columns_mut(m, m).copy_from(&(&gag * 0.5));
        gens.column_mut(2 * m).copy_from(&(&gfc * 0.5));

        // E of eq. 7: the distance to the chord.
        let a = up(r * self.a_norm);
        let coeff = |i: usize| {
            let fi = i as f64;
            let ci = fi * (fi + 1.0).powf(-1.0 - 1.0 / fi);
            let mut fact = 1.0;
            for k in 2..=i + 1 {
                fact *= k as f64;
            }
            up(ci * 1.000_001 * r.powi(i as i32 + 1) / fact)
        };
        // |(A^i y)_k| over y ∈ f(X0) two ways: through the box, |A|^i ȳ; and
        // through the zonotope A^i f(X0) = A^i fc ⊕ A^i AG [-1, 1]^m, computed
        // with a box w_i bounding its rounding (w_0 = fc_err, then
        // w_i = |A| w_{i-1} + γ_n |A| (|A^{i-1} fc| + |A^{i-1} AG| 1)), which
        // keeps the cancellations of A (a rotation, a filter's differences)
        // that the box loses. Each component takes the smaller.
        let mut err = DVector::zeros(n);
        let mut ai_y = ybar.clone();
        let (mut wc, mut wg, mut we) = (fc.clone(), ag.clone(), fc_err.clone());
        let zono_mag = |wc: &DVector<f64>, wg: &DMatrix<f64>| {
            let rows = row_abs_sums(wg);
            DVector::from_iterator(
                n,
                (0..n).map(|k| up((wc[k].abs() + rows[k]) * (1.0 + gamma(m + 2)))),
            )
        };
        for i in 1..=3 {
            ai_y = abs_mul_up(&self.a_abs, &ai_y);
            let mag = zono_mag(&wc, &wg);
            let carried = abs_mul_up(&self.a_abs, &we);
            let rounded = abs_mul_up(&self.a_abs, &mag).map(|v| up(v * gamma(n + 1)));
            we = carried.zip_map(&rounded, |a, b| up(a + b));
            wc = &self.a * &wc;
            wg = &self.a * &wg;
            let zono = zono_mag(&wc, &wg).zip_map(&we, |a, b| up(a + b));
            ai_y = ai_y.zip_map(&zono, f64::min);
            let ci = coeff(i);
            err += ai_y.map(|v| up(v * ci));
        }
        // The remainder i >= 4 per component, with z_3 >= |A^3 y| from the
        // loop (z_3 <= |A|^3 ȳ):
        // |(A^i y)_k| <= (|A| |A|^{i-4} z_3)_k <= s_k ‖A‖^{i-4} ‖z_3‖
        // with s_k the k-th row sum of |A| (zero for a clock's row; and a
        // clock's rate, in no column of A, is not in |A|^3 ȳ), so it is at
        // most r^5 s_k ‖|A|^3 ȳ‖ e^a / 120 (eq. 7).
        let a3y = ai_y.iter().fold(0.0f64, |m, &v| m.max(v));
        let tail_scale = up(r.powi(5) / 120.0 * a.exp() * a3y * 1.000_001);
        let row_sums = row_abs_sums(&self.a_abs).map(|v| up(v * (1.0 + gamma(n + 1))));
        let tail = row_sums.map(|s| up(s * tail_scale));
        // The error of Γ̂ (applied to λ f(x0), |λ| <= 1), per row.
        let gamma_err = self.eta_row.map(|e| up(e * ybar_norm));
        // Rounding of fc, AG (through Γ̂), of Γ̂ fc, Γ̂ AG, and of the sums.
        // fc and AG carry the error fc_err (per unit ξ), which Γ̂ passes on
        // at first order; the products and sums round at most γ_{2n+6}
        // relative to the magnitudes.
        let passed = abs_mul_up(&self.gamma_abs, &fc_err);
        let through = abs_mul_up(
            &self.gamma_abs,
            &(&fc_err + &fc.map(|v| v.abs()) + row_abs_sums(&ag)),
        );
        let rounding = (&abs_c + &g_rows + &through).map(|v| up(v * gamma(2 * n + 6)));
        let radius = DVector::from_iterator(
            n,
            (0..n).map(|i| {
                up(err[i] + tail[i] + gamma_err[i] + passed[i] + rounding[i] + self.input_box[i])
            }),
        );
        let radius = &radius + &x0.radius; // zero: folded above
        Zonotope {
            center,
            generators: gens,
            radius,
        }
        .with_box_as_generators()
    }
}

/// Steps `Ω_k -> Ω_{k+1}` (eq. 6) with the error bounds of eq. 8 and eq. 8a.
#[derive(Debug, Clone)]
pub struct Propagation<'a> {
    disc: &'a Discretisation,
    k: usize,
    center: DVector<f64>,
    generators: DMatrix<f64>,
    /// `P̂_k`.
    power: DMatrix<f64>,
    /// `μ_k >= max_{l<=k} ‖Φ^l‖`.
    mu: f64,
    /// `M_k = max_{l<=k} ‖P̂_l‖`.
    big_m: f64,
    /// `Σ_{j<=k} β_j`.
    beta_sum: f64,
    /// `μ_{k-1}` (for `ε_k`).
    mu_prev: f64,
    /// Radius of the input sum `⊕_{j<k} Φ^j V`.
    input: DVector<f64>,
    /// `v_k`: per-component bound on `|T^k(z) - Ẑ_k z|` (eq. 8a).
    err: DVector<f64>,
    scratch_c: DVector<f64>,
    scratch_g: DMatrix<f64>,
    scratch_p: DMatrix<f64>,
}

impl<'a> Propagation<'a> {
    /// Starts at `Ω_0` (from [`Discretisation::first_segment`]).
    pub fn new(disc: &'a Discretisation, omega0: Zonotope) -> Propagation<'a> {
        let n = omega0.dim();
        let z = omega0.with_box_as_generators();
        let m = z.order();
        Propagation {
            disc,
            k: 0,
            scratch_c: DVector::zeros(n),
            scratch_g: DMatrix::zeros(n, m),
            scratch_p: DMatrix::zeros(n, n),
            center: z.center,
            generators: z.generators,
            power: DMatrix::identity(n, n),
            mu: 1.0,
            big_m: 1.0,
            beta_sum: 0.0,
            mu_prev: 1.0,
            input: DVector::zeros(n),
            err: DVector::zeros(n),
        }
    }

    /// Index `k` of the current segment.
    pub fn index(&self) -> usize {
        self.k
    }

    /// The current segment `Ω_k` with its error and input boxes; `None`
    /// when its bound is not finite (the flowpipe is no longer sound).
    pub fn segment(&self) -> Option<Zonotope> {
        let radius = self.input.zip_map(&self.err, |v, e| up(v + e));
        if !radius.iter().all(|v| v.is_finite()) || !self.center.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(Zonotope {
            center: self.center.clone(),
            generators: self.generators.clone(),
            radius,
        })
    }

    /// Moves to `Ω_{k+1}`.
    pub fn advance(&mut self) {
        let d = self.disc;
        let n = self.center.len();
        // β_{k+1} = δ ζ_k + δ_b.
        let zeta = magnitude(&self.center, &self.generators, None);
        self.beta_sum = up(self.beta_sum + up(d.delta * zeta) + d.delta_b);
        // eq. 8a: v_{k+1} = |Φ̂| v_k + η_i ‖v_k‖ + λ_{k+1}, with the local
        // error λ_i = η_i ζ_k + δ_b,i + γ_{n+1} (|Φ̂| (|c| + |G| 1) + |Γ̂ b|)_i
        // (the rounding of fl(Φ̂ c + Γ̂ b) and of fl(Φ̂ G) applied to ξ).
        let m = self.generators.ncols();
        let mag = DVector::from_iterator(
            n,
            (0..n).map(|i| {
                let s = self.center[i].abs()
                    + self.generators.row(i).iter().map(|v| v.abs()).sum::<f64>();
                up(s * (1.0 + gamma(m + 1)))
            }),
        );
        let through = abs_mul_up(&d.phi_abs, &mag);
        let carried = abs_mul_up(&d.phi_abs, &self.err);
        let err_norm = self.err.iter().fold(0.0f64, |a, &b| a.max(b));
        let g = gamma(n + 2);
        let next_err = DVector::from_iterator(
            n,
            (0..n).map(|i| {
                let local = up(d.eta_row[i] * zeta)
                    + d.delta_b_row[i]
                    + up(g * up(through[i] + d.gb[i].abs()));
                up(carried[i] + up(d.eta_row[i] * err_norm) + up(local))
            }),
        );
        // Input box of Φ^k V: |P̂_k| V + π_k ‖V‖ (π_k >= ‖Φ^k - P̂_k‖).
        let v_norm = d.input_box.iter().fold(0.0f64, |a, &b| a.max(b));
        if v_norm > 0.0 {
            let pi_k = up(self.k as f64 * d.delta * self.mu_prev * self.big_m);
            let p_abs = abs_m(&self.power);
            let add = abs_mul_up(&p_abs, &d.input_box);
            for i in 0..n {
                // An exact row of Φ stays e_i^T in every power, computed
                // or not: its share of Φ^k V is V_i.
                self.input[i] = if d.exact_row[i] {
                    up(self.input[i] + d.input_box[i])
                } else {
                    up(self.input[i] + add[i] + up(pi_k * v_norm))
                };
            }
        }
        // Ẑ_{k+1} = Φ̂ Ẑ_k + Γ̂ b, P̂_{k+1} = Φ̂ P̂_k.
        self.disc.phi.mul_to(&self.center, &mut self.scratch_c);
        self.scratch_c += &self.disc.gb;
        std::mem::swap(&mut self.center, &mut self.scratch_c);
        self.disc.phi.mul_to(&self.generators, &mut self.scratch_g);
        std::mem::swap(&mut self.generators, &mut self.scratch_g);
        self.disc.phi.mul_to(&self.power, &mut self.scratch_p);
        std::mem::swap(&mut self.power, &mut self.scratch_p);
        self.k += 1;
        // eq. 8 for i = k+1: ‖Φ^i‖ <= ‖P̂_i‖ + i δ μ_{i-1} M_{i-1}.
        let p_norm = norm_inf(&self.power);
        let pi = up(self.k as f64 * d.delta * self.mu * self.big_m);
        self.mu_prev = self.mu;
        self.mu = self.mu.max(up(p_norm + pi));
        self.big_m = self.big_m.max(p_norm);
        // Both v_{k+1} and the scalar bound μ_k Σ β_j of eq. 8 bound the
        // same error: keep the smaller in each component (the recursion
        // through |Φ̂| alone would grow like e^{‖A‖ t} for a rotation).
        let eps = up(self.mu_prev * self.beta_sum);
        // (`f64::min` of a NaN, from 0·∞ in the recursion, is the other.)
        self.err = next_err.map(|v| v.min(eps));
    }
}
