//! The bending operation of mode q3 (BOM): what shape link 1 should take,
//! eq. 23 of the paper, solved by sequential convex programming.
//!
//! # The problem
//!
//! Eq. 23 maximises `L1 + L2` over the sphere angles of link 1 subject to
//! `L1 - L2 <= |x_tar - r0|` and the per-sphere angle limits, with `L2` held
//! constant. Joints 1 and 2 sit at the shoulder `r0` and link 1 hangs from
//! there, so `L1 = |r3 - r0|` is the length of link 1's chord whatever the
//! joint values, and the problem is one about a [`SphereChain`] and three
//! numbers: the target distance `d`, `L2` and a safety margin `m`:
//!
//! ```text
//! maximise   L1(θ) = |chord(θ)|
//! subject to L1(θ) <= d + L2 - m            (eq. 23 with the margin m)
//!            |alpha_i| <= alpha_max, |beta_i| <= beta_max, |gamma_i| <= gamma_max
//! ```
//!
//! With `m = 0` this is eq. 23 exactly. At `L1 = d + L2` the target lies on
//! the inner boundary of the new workspace, which the elbow can only reach
//! folded by 180 degrees, beyond its 6pi/7 limit; a margin `m > 0` (the
//! controller's `bend_margin_mm`) moves the target inside the workspace shell.
//!
//! # The optimum in closed form (the quality check)
//!
//! The maximum is `L1* = min(L_max1, d + L2 - m)` ([`l1_optimum`]) whenever
//! that is not below the shortest chord the limits allow. Each sphere tilts
//! the next segment by exactly `|beta_i|` (the two z-rotations only choose the
//! direction of the tilt), so by the arm lemma of Cauchy and Steinitz (the
//! polygonal form of Schur's comparison theorem) no chain with turning angles
//! at most `beta_max` has a shorter chord than the planar arc with every turn
//! equal to `beta_max`, as long as that arc turns by at most pi in all
//! (`(N - 1) beta_max <= pi`; 135 degrees for the test link). Every length in
//! between is reached by a uniform planar bend, by continuity.
//!
//! # The method (issue 5, point 1)
//!
//! At the current angles `θ_k` the chord is linearised, `chord(θ_k + δ) ≈
//! c_k + J_k δ` ([`SphereChain::chord_jacobian`]), and one convex problem is
//! solved through [`ConvexProblem`] (a second-order cone programme):
//!
//! ```text
//! minimise   -g_kᵀ δ + w/2 |θ_k + δ - θ_start|² + μ s      g_k = J_kᵀ c_k / |c_k|
//! subject to |c_k + J_k δ| <= R + s,  s >= 0              (second-order cone)
//!            limits and the trust region |δ_i| <= Δ        (bounds)
//! ```
//!
//! The first term is the linearised `L1` (to be maximised), the second the
//! small quadratic term that prefers the least change of shape, measured from
//! the shape the link had when the bend started; `w` is
//! [`BendSettings::shape_change_weight`]. `R = min(L_max1, d + L2 - m)`: the
//! cap of eq. 23, and `L_max1` where that cap is above the link's length (the
//! true chord can never exceed `L_max1`; stating it keeps the linear model
//! from overshooting the straight shape). When the cap is `d + L2 - m` the
//! cone uses `R` lowered by half the tolerance, so that the returned shape
//! meets the true constraint exactly rather than within the tolerance. The
//! slack `s` with the exact-penalty weight `μ = 10` (any `μ > 1` works: the
//! cap's multiplier is 1 plus the small shape term) keeps every subproblem
//! feasible when the current shape is too long and the trust region too small
//! to shorten it in one step.
//!
//! A step is judged on the true, non-linear geometry by the merit
//! `L1 - w/2 |θ - θ_start|² - μ max(0, L1 - R)`: it is accepted when the merit
//! gains at least a tenth of what the convex model predicted, and the trust
//! region grows (x2, when the model was good and the step reached it) or
//! shrinks (x1/2 after a poor step, to a quarter of the step after a rejected
//! one). The linearised cone is a conservative model of the chord near the
//! cap (a joint turns the far end along a circle that curves back towards
//! the pivot, not along the tangent), so accepted steps rarely overshoot.
//!
//! It stops (**converged**) when the convex model predicts a merit gain below
//! a tenth of [`BendSettings::tolerance_mm`] from a shape that meets the cap,
//! or when the trust region falls below
//! [`BendSettings::min_trust_region_rad`] with the cap met; it reports the
//! **iteration bound** when [`BendSettings::max_iterations`] convex problems
//! were solved without converging (the shape then meets the cap but `L1` may
//! be short of the optimum); it reports **infeasible** when the cap is below
//! the shortest chord, when no shape meeting the cap is found, or when the
//! convex solver ends with a status other than solved (the controller then
//! goes to q6 with the reason instead of looping).
//!
//! # Degenerate cases (issue 5, point 5)
//!
//! - A *straight* link is the maximum of `L1`: its gradient vanishes and the
//!   linearised chord only moves sideways, so no convex step can shorten it.
//!   When the model predicts no gain while the cap is violated, every sphere
//!   that matters (all but the last) is tilted once by a small `beta` (a tenth
//!   of `min(beta_max, trust_region_rad)`, in one plane), which gives the
//!   model a gradient, and the iteration goes on from there.
//! - A target *at the base* (`d = 0`) asks for `L1 <= L2 - m`; it is just a
//!   small cap, infeasible when below the shortest chord.
//! - A convex solve that fails is reported as [`BendOutcome::Infeasible`] with
//!   the solver's status in the reason.
//!
//! A start shape outside the limits (a sag can push a sphere past them) is
//! first clamped into them; the shape change is still measured from the shape
//! as given. A planar start (every `alpha`, `gamma` zero, the default initial
//! links) stays planar: the problem is symmetric under the reflection through
//! that plane and each subproblem is strictly convex for `w > 0`, so its one
//! solution is planar too.

use std::f64::consts::PI;
use std::time::Instant;

use nalgebra::{DVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::arm::{AngleLimits, SphereAngles, SphereChain};
use crate::solver::ConvexProblem;

/// Exact-penalty weight on the excess of `L1` over the cap (any value above
/// 1 makes the penalty exact; 10 leaves room for the shape term).
const PENALTY: f64 = 10.0;
/// A step is accepted when the true merit gains this fraction of the gain the
/// convex model predicted.
const ACCEPT_RATIO: f64 = 0.1;
/// Above this ratio the model is trusted more (the trust region may grow).
const GOOD_RATIO: f64 = 0.75;
/// Below this ratio an accepted step shrinks the trust region.
const POOR_RATIO: f64 = 0.25;
/// The trust region never grows beyond this (rad): half a turn of any angle.
const MAX_TRUST_REGION_RAD: f64 = PI / 2.0;
/// Interior-point iterations allowed to each convex subproblem.
const SUBPROBLEM_ITERATIONS: u32 = 200;

/// Errors in stating a bending problem: bad input only. A problem that has no
/// solution is a [`BendOutcome::Infeasible`], not an error.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum BendError {
    /// A number of the problem is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which number.
        what: &'static str,
    },
    /// A length or a limit that must not be negative is.
    #[error("{what} is negative ({value})")]
    Negative {
        /// Which number.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// An angle of the start shape is NaN or infinite.
    #[error("an angle of sphere {sphere} of link 1 is not finite")]
    NonFiniteAngle {
        /// The sphere, counted from 1 at the shoulder.
        sphere: usize,
    },
    /// Link 1 has no spheres, so there is no shape to choose.
    #[error("link 1 has no spheres")]
    EmptyLink,
    /// The sphere radius is zero or negative.
    #[error("the sphere radius of link 1 is {0} mm, not positive")]
    NonPositiveRadius(f64),
    /// A setting is out of its range.
    #[error("setting `{name}` is {value}, but must be {rule}")]
    BadSetting {
        /// The setting's field name.
        name: &'static str,
        /// What it must be.
        rule: &'static str,
        /// Its value.
        value: f64,
    },
}

/// Settings of the sequential convex programme. Every value is
/// paper-independent (the paper does not solve eq. 23 numerically); the
/// defaults are chosen as documented on each field, and any of them can be
/// overridden from a scenario file (missing fields keep their defaults,
/// unknown fields are an error).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BendSettings {
    /// Stop when the convex model predicts a gain below a tenth of this, with
    /// the cap met; mm. Default 0.01 mm: 1/300 of the paper's reach
    /// threshold `r_th = 3 mm`, and 1/37 of the 0.1 % quality bound on the
    /// shortest link-1 chord of the test geometry (0.37 mm), while still far
    /// above the solver's own accuracy (about 1e-6 mm on a 500 mm chord).
    pub tolerance_mm: f64,
    /// At most this many convex subproblems per bend. Default 100: the Type 2
    /// bends take 5 to 30 (see the bench), so the bound only stops a solve
    /// that has gone wrong, and at well under 1 ms per subproblem it costs at
    /// most tens of ms.
    pub max_iterations: u32,
    /// Initial bound on each angle's change in one step, rad. Default 0.1 rad
    /// (5.7 degrees, 40 % of the test link's `beta_max`): over such a step the
    /// linearised chord of a 500 mm link errs by a few mm, so most first steps
    /// are accepted; the trust region then adapts.
    pub trust_region_rad: f64,
    /// The trust region is not shrunk below this, rad: a smaller step moves
    /// the elbow of a 500 mm link by less than 500 * 1e-7 = 5e-5 mm, which no
    /// tolerance can see. Default 1e-7 rad.
    pub min_trust_region_rad: f64,
    /// Weight `w` of the term `w/2 |θ - θ_start|²` (mm per rad²) that prefers
    /// the least change of shape among the many shapes with the optimal `L1`.
    /// Default 1 mm/rad²: `L1` changes by 10 to 500 mm per radian of a sphere
    /// angle, so the term decides only among steps that are equal for `L1`
    /// and costs `L1` nothing measurable at the optimum (the residual is
    /// below 1e-3 mm).
    pub shape_change_weight: f64,
}

impl Default for BendSettings {
    fn default() -> Self {
        BendSettings {
            tolerance_mm: 0.01,
            max_iterations: 100,
            trust_region_rad: 0.1,
            min_trust_region_rad: 1e-7,
            shape_change_weight: 1.0,
        }
    }
}

impl BendSettings {
    /// Checks every setting: tolerances and trust regions finite and
    /// positive, the smallest trust region not above the initial one, at
    /// least one iteration, the shape weight finite and not negative.
    pub fn validate(&self) -> Result<(), BendError> {
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(BendError::BadSetting {
                    name,
                    rule: "finite and positive",
                    value,
                })
            }
        };
        positive("tolerance_mm", self.tolerance_mm)?;
        positive("trust_region_rad", self.trust_region_rad)?;
        positive("min_trust_region_rad", self.min_trust_region_rad)?;
        if self.min_trust_region_rad > self.trust_region_rad {
            return Err(BendError::BadSetting {
                name: "min_trust_region_rad",
                rule: "at most trust_region_rad",
                value: self.min_trust_region_rad,
            });
        }
        if self.max_iterations == 0 {
            return Err(BendError::BadSetting {
                name: "max_iterations",
                rule: "at least 1",
                value: 0.0,
            });
        }
        if !(self.shape_change_weight.is_finite() && self.shape_change_weight >= 0.0) {
            return Err(BendError::BadSetting {
                name: "shape_change_weight",
                rule: "finite and not negative",
                value: self.shape_change_weight,
            });
        }
        Ok(())
    }
}

/// One bending problem: link 1 as it is now and the numbers of eq. 23.
#[derive(Debug, Clone, Copy)]
pub struct BendProblem<'a> {
    /// Link 1 with its current shape (the start of the optimisation).
    pub link: &'a SphereChain,
    /// The per-sphere angle limits of link 1.
    pub limits: AngleLimits,
    /// `d = |x_tar - r0|`, the target's distance from the shoulder, mm.
    pub target_distance_mm: f64,
    /// `L2`, held constant, mm.
    pub l2_mm: f64,
    /// Safety margin `m` of the constraint `L1 - L2 <= d - m`, mm (the
    /// controller's `bend_margin_mm`; 0 is eq. 23 exactly).
    pub margin_mm: f64,
}

impl BendProblem<'_> {
    /// The cap on `L1` of eq. 23 with the margin: `d + L2 - m`, mm (eq. 23).
    pub fn cap_mm(&self) -> f64 {
        self.target_distance_mm + self.l2_mm - self.margin_mm
    }

    /// Rejects non-finite or negative numbers and an empty link.
    pub fn validate(&self) -> Result<(), BendError> {
        let number = |what, value: f64| {
            if !value.is_finite() {
                Err(BendError::NonFinite { what })
            } else if value < 0.0 {
                Err(BendError::Negative { what, value })
            } else {
                Ok(())
            }
        };
        number("target_distance_mm", self.target_distance_mm)?;
        number("l2_mm", self.l2_mm)?;
        number("margin_mm", self.margin_mm)?;
        number("alpha_max", self.limits.alpha_max)?;
        number("beta_max", self.limits.beta_max)?;
        number("gamma_max", self.limits.gamma_max)?;
        let r = self.link.radius();
        if !r.is_finite() {
            return Err(BendError::NonFinite {
                what: "sphere radius",
            });
        }
        if r <= 0.0 {
            return Err(BendError::NonPositiveRadius(r));
        }
        if self.link.num_spheres() == 0 {
            return Err(BendError::EmptyLink);
        }
        if let Some(i) = self
            .link
            .angles()
            .iter()
            .position(|a| !a.to_array().iter().all(|v| v.is_finite()))
        {
            return Err(BendError::NonFiniteAngle { sphere: i + 1 });
        }
        Ok(())
    }
}

/// The shape a bend chose and how it got there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BendResult {
    /// The new sphere angles of link 1, proximal first; all within the limits.
    pub angles: Vec<SphereAngles>,
    /// `L1` of the start shape, mm.
    pub l1_before_mm: f64,
    /// `L1` of the new shape on the true geometry, mm.
    pub l1_mm: f64,
    /// The optimum in closed form, [`l1_optimum`], mm.
    pub l1_optimum_mm: f64,
    /// Convex subproblems solved (bisection steps for the baseline).
    pub iterations: u32,
    /// Wall time of the whole bend, s.
    pub solve_time_s: f64,
    /// `|θ_new - θ_start|`, the Euclidean norm of the change of all `3N`
    /// sphere angles, rad.
    pub shape_change_rad: f64,
}

/// How a bend ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum BendOutcome {
    /// Stopped on the tolerance: `L1` is optimal within it, the cap is met.
    Converged(BendResult),
    /// Stopped on [`BendSettings::max_iterations`]; the cap is met but `L1`
    /// may be short of the optimum.
    IterationBound(BendResult),
    /// No shape within the limits meets the cap, or the convex solver failed.
    Infeasible {
        /// Why, with the numbers.
        reason: String,
    },
}

impl BendOutcome {
    /// The result, unless the bend was infeasible.
    pub fn result(&self) -> Option<&BendResult> {
        match self {
            BendOutcome::Converged(r) | BendOutcome::IterationBound(r) => Some(r),
            BendOutcome::Infeasible { .. } => None,
        }
    }
}

/// The chord of the planar arc of `n` segments of length `2r`, each turned by
/// `beta` from the one before: `2r |sin(n beta / 2) / sin(beta / 2)|`.
fn arc_chord(n: usize, radius: f64, beta: f64) -> f64 {
    let n = n as f64;
    let half = 0.5 * beta;
    if half.sin().abs() < 1e-12 {
        return 2.0 * radius * n;
    }
    2.0 * radius * ((n * half).sin() / half.sin()).abs()
}

/// The shortest chord the limits allow, in closed form: the planar arc with
/// every turn at `beta_max` (or the closed polygon, length 0, once
/// `N beta_max >= 2 pi`). It is exact (the arm lemma, see the module docs)
/// when the arc turns by at most pi in all, `(N - 1) beta_max <= pi`;
/// otherwise it is an upper bound on the shortest chord.
pub fn shortest_chord_mm(link: &SphereChain, limits: &AngleLimits) -> f64 {
    let n = link.num_spheres();
    if n == 0 {
        return 0.0;
    }
    let beta = limits.beta_max.min(2.0 * PI / n as f64);
    arc_chord(n, link.radius(), beta)
}

/// `L1*`, the optimum of eq. 23 in closed form: `min(L_max1, d + L2 - m)`,
/// raised to the shortest chord the limits allow ([`shortest_chord_mm`]) when
/// the cap is below it (the problem is then infeasible and this is the
/// nearest one can get).
pub fn l1_optimum(problem: &BendProblem<'_>) -> f64 {
    let cap = problem.link.max_length().min(problem.cap_mm());
    cap.max(shortest_chord_mm(problem.link, &problem.limits))
}

/// The closed-form check that the cap is below every chord the limits allow;
/// `Some(reason)` when it is.
fn closed_form_infeasibility(problem: &BendProblem<'_>) -> Option<String> {
    let cap = problem.cap_mm();
    let link = problem.link;
    let n = link.num_spheres();
    let shortest = shortest_chord_mm(link, &problem.limits);
    let exact = (n.saturating_sub(1)) as f64 * problem.limits.beta_max <= PI;
    if cap < 0.0 {
        return Some(format!(
            "the cap d + L2 - m = {cap:.3} mm on L1 is negative \
             (d = {:.3} mm, L2 = {:.3} mm, m = {:.3} mm)",
            problem.target_distance_mm, problem.l2_mm, problem.margin_mm
        ));
    }
    if exact && cap < shortest {
        return Some(format!(
            "the cap d + L2 - m = {cap:.3} mm on L1 is below the shortest chord \
             the angle limits allow, {shortest:.3} mm (every sphere bent by \
             beta_max = {:.4} rad in one plane)",
            problem.limits.beta_max
        ));
    }
    None
}

fn clamp_into(theta: &mut [f64], lo: &[f64], hi: &[f64]) {
    for ((t, l), h) in theta.iter_mut().zip(lo).zip(hi) {
        *t = t.clamp(*l, *h);
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The data of one SCP run: the limits in flat layout, the start shape, the
/// cap used by the model and the merit.
struct Scp {
    lo: Vec<f64>,
    hi: Vec<f64>,
    start: Vec<f64>,
    /// `R` of the module docs (lowered by half the tolerance when it is the
    /// cap of eq. 23).
    cap: f64,
    weight: f64,
    subproblem_iterations: u32,
}

/// What one convex subproblem proposes.
struct Step {
    delta: Vec<f64>,
    /// Merit gain the convex model predicts for `delta`.
    predicted: f64,
}

impl Scp {
    /// The cost to minimise (the negated merit): `-L1 + μ max(0, L1 - R) +
    /// w/2 |θ - θ_start|²`.
    fn cost(&self, l1: f64, theta: &[f64]) -> f64 {
        let d = distance(theta, &self.start);
        -l1 + PENALTY * (l1 - self.cap).max(0.0) + 0.5 * self.weight * d * d
    }

    fn feasible(&self, l1: f64) -> bool {
        l1 <= self.cap + 1e-9 * self.cap.abs().max(1.0)
    }

    /// Solves the convex subproblem at `chain` with trust region `radius`.
    fn step(&self, chain: &SphereChain, theta: &[f64], radius: f64) -> Result<Step, String> {
        let n = theta.len();
        let c = chain.chord();
        let l1 = c.norm();
        let jac = chain.chord_jacobian();
        let u = if l1 > 0.0 { c / l1 } else { Vector3::zeros() };
        let g = jac.transpose() * u;

        let slack = n;
        let mut qp = ConvexProblem::new(n + 1).with_max_iterations(self.subproblem_iterations);
        let err = |e: crate::solver::SolverError| format!("the convex subproblem was refused: {e}");
        for i in 0..n {
            qp.add_linear(i, -g[i] + self.weight * (theta[i] - self.start[i]))
                .map_err(err)?;
            if self.weight > 0.0 {
                qp.add_quadratic(i, i, self.weight).map_err(err)?;
            }
            let lo = (self.lo[i] - theta[i]).max(-radius).min(0.0);
            let hi = (self.hi[i] - theta[i]).min(radius).max(0.0);
            qp.bounds(i, lo, hi).map_err(err)?;
        }
        qp.add_linear(slack, PENALTY).map_err(err)?;
        qp.less_equal(&[(slack, -1.0)], 0.0).map_err(err)?;
        let mut rows = vec![(vec![(slack, -1.0)], self.cap)];
        for r in 0..3 {
            let a: Vec<(usize, f64)> = (0..n).map(|i| (i, -jac[(r, i)])).collect();
            rows.push((a, c[r]));
        }
        qp.second_order_cone(&rows).map_err(err)?;

        let sol = qp.solve().map_err(err)?;
        if !sol.status.is_solved() {
            return Err(format!(
                "the convex subproblem ended with solver status {:?} after {} \
                 interior-point iterations",
                sol.status, sol.iterations
            ));
        }
        let delta: Vec<f64> = sol.x.iter().take(n).copied().collect();
        if delta.len() != n || delta.iter().any(|v| !v.is_finite()) {
            return Err("the convex subproblem returned a non-finite step".to_string());
        }
        // The model's value at delta, recomputed from delta itself.
        let moved = c + &jac * DVector::from_column_slice(&delta);
        let linear_l1 = l1 + g.dot(&DVector::from_column_slice(&delta));
        let new_theta: Vec<f64> = theta.iter().zip(&delta).map(|(t, d)| t + d).collect();
        let d = distance(&new_theta, &self.start);
        let model =
            -linear_l1 + PENALTY * (moved.norm() - self.cap).max(0.0) + 0.5 * self.weight * d * d;
        Ok(Step {
            delta,
            predicted: self.cost(l1, theta) - model,
        })
    }
}

/// Solves eq. 23 (with the margin) for link 1 by sequential convex
/// programming; see the module docs for the method. `Err` only for bad input
/// (non-finite or negative numbers, an empty link, invalid settings); an
/// unsolvable problem is [`BendOutcome::Infeasible`].
pub fn bend_link(
    problem: &BendProblem<'_>,
    settings: &BendSettings,
) -> Result<BendOutcome, BendError> {
    bend_link_with(problem, settings, SUBPROBLEM_ITERATIONS)
}

fn bend_link_with(
    problem: &BendProblem<'_>,
    settings: &BendSettings,
    subproblem_iterations: u32,
) -> Result<BendOutcome, BendError> {
    problem.validate()?;
    settings.validate()?;
    let clock = Instant::now();
    if let Some(reason) = closed_form_infeasibility(problem) {
        return Ok(BendOutcome::Infeasible { reason });
    }
    let link = problem.link;
    let n = link.num_spheres();
    let limits = problem.limits.to_array();
    let hi: Vec<f64> = (0..3 * n).map(|i| limits[i % 3]).collect();
    let lo: Vec<f64> = hi.iter().map(|h| -h).collect();
    let start = link.flat_angles();
    let l1_before = link.effective_length();
    let l_max = link.max_length();
    let tol = settings.tolerance_mm;
    let eq23_cap = problem.cap_mm();
    let cap = if eq23_cap < l_max {
        eq23_cap - 0.5 * tol
    } else {
        l_max
    };
    let scp = Scp {
        lo,
        hi,
        start: start.clone(),
        cap,
        weight: settings.shape_change_weight,
        subproblem_iterations,
    };

    let mut theta = start.clone();
    clamp_into(&mut theta, &scp.lo, &scp.hi);
    let mut chain = link.clone();
    chain.set_flat_angles(&theta);
    let mut l1 = chain.effective_length();
    let mut shortest = l1;
    let mut radius = settings.trust_region_rad;
    let mut perturbed = false;
    let mut iterations = 0u32;

    let result = |chain: &SphereChain, iterations: u32| BendResult {
        angles: chain.angles().to_vec(),
        l1_before_mm: l1_before,
        l1_mm: chain.effective_length(),
        l1_optimum_mm: l1_optimum(problem),
        iterations,
        solve_time_s: clock.elapsed().as_secs_f64(),
        shape_change_rad: distance(&chain.flat_angles(), &start),
    };
    let infeasible = |shortest: f64, why: &str| BendOutcome::Infeasible {
        reason: format!(
            "no shape of link 1 within the angle limits meets L1 <= d + L2 - m = \
             {eq23_cap:.3} mm: {why}; the shortest L1 found is {shortest:.3} mm"
        ),
    };

    loop {
        if iterations >= settings.max_iterations {
            return Ok(if scp.feasible(l1) {
                BendOutcome::IterationBound(result(&chain, iterations))
            } else {
                infeasible(
                    shortest,
                    &format!("{iterations} convex subproblems did not find one"),
                )
            });
        }
        let step = match scp.step(&chain, &theta, radius) {
            Ok(step) => step,
            Err(reason) => {
                return Ok(BendOutcome::Infeasible {
                    reason: format!("{reason} (iteration {})", iterations + 1),
                });
            }
        };
        iterations += 1;

        if step.predicted <= 0.1 * tol {
            if scp.feasible(l1) {
                return Ok(BendOutcome::Converged(result(&chain, iterations)));
            }
            if !perturbed {
                // The straight link (or another shape where the model sees no
                // way to shorten): tilt every sphere that matters a little.
                perturbed = true;
                let tilt = 0.1 * problem.limits.beta_max.min(settings.trust_region_rad);
                for k in 0..n.saturating_sub(1) {
                    theta[3 * k + 1] += tilt;
                }
                clamp_into(&mut theta, &scp.lo, &scp.hi);
                chain.set_flat_angles(&theta);
                l1 = chain.effective_length();
                shortest = shortest.min(l1);
                continue;
            }
            return Ok(infeasible(
                shortest,
                "the convex model sees no shorter shape nearby",
            ));
        }

        let mut trial_theta: Vec<f64> = theta.iter().zip(&step.delta).map(|(t, d)| t + d).collect();
        clamp_into(&mut trial_theta, &scp.lo, &scp.hi);
        let mut trial = chain.clone();
        trial.set_flat_angles(&trial_theta);
        let trial_l1 = trial.effective_length();
        let actual = scp.cost(l1, &theta) - scp.cost(trial_l1, &trial_theta);
        let ratio = actual / step.predicted;
        let length = step.delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));

        if ratio >= ACCEPT_RATIO {
            theta = trial_theta;
            chain = trial;
            l1 = trial_l1;
            shortest = shortest.min(l1);
            if ratio >= GOOD_RATIO && length >= 0.99 * radius {
                radius = (2.0 * radius).min(MAX_TRUST_REGION_RAD);
            } else if ratio < POOR_RATIO {
                radius = (0.5 * radius).max(settings.min_trust_region_rad);
            }
        } else {
            radius = 0.25 * length.min(radius);
            if radius < settings.min_trust_region_rad {
                return Ok(if scp.feasible(l1) {
                    BendOutcome::Converged(result(&chain, iterations))
                } else {
                    infeasible(
                        shortest,
                        "the trust region shrank below min_trust_region_rad",
                    )
                });
            }
        }
    }
}

/// The test baseline: every sphere bent by the same `beta` in one plane
/// (`alpha = gamma = 0`, the sign of `beta` that of the start shape's mean
/// `beta`), found by bisection on the true chord so that `L1` is the largest
/// value not above the cap, `min(L_max1, d + L2 - m)`. It ignores the start
/// shape otherwise.
pub fn uniform_bend_baseline(problem: &BendProblem<'_>) -> BendOutcome {
    let clock = Instant::now();
    if let Err(e) = problem.validate() {
        return BendOutcome::Infeasible {
            reason: format!("bad input: {e}"),
        };
    }
    let link = problem.link;
    let n = link.num_spheres();
    let start = link.flat_angles();
    let mean_beta: f64 = link.angles().iter().map(|a| a.beta).sum();
    let sign = if mean_beta < 0.0 { -1.0 } else { 1.0 };
    let target = problem.cap_mm().min(link.max_length());
    let mut chain = link.clone();
    let mut chord_at = |beta: f64| {
        chain.set_angles(vec![SphereAngles::new(0.0, sign * beta, 0.0); n]);
        chain.effective_length()
    };
    // The uniform arc's chord falls monotonically on [0, 2 pi / N].
    let mut hi = problem.limits.beta_max.min(2.0 * PI / n as f64);
    let mut lo = 0.0;
    let mut iterations = 0u32;
    let shortest = chord_at(hi);
    let beta = if chord_at(0.0) <= target {
        0.0
    } else if shortest > target {
        return BendOutcome::Infeasible {
            reason: format!(
                "a uniform bend within beta_max = {:.4} rad shortens L1 only to \
                 {shortest:.3} mm, above the cap {target:.3} mm",
                problem.limits.beta_max
            ),
        };
    } else {
        // Invariant: chord(lo) > target >= chord(hi).
        while hi - lo > 1e-13 && iterations < 200 {
            let mid = 0.5 * (lo + hi);
            iterations += 1;
            if chord_at(mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    };
    chain.set_angles(vec![SphereAngles::new(0.0, sign * beta, 0.0); n]);
    BendOutcome::Converged(BendResult {
        angles: chain.angles().to_vec(),
        l1_before_mm: link.effective_length(),
        l1_mm: chain.effective_length(),
        l1_optimum_mm: l1_optimum(problem),
        iterations,
        solve_time_s: clock.elapsed().as_secs_f64(),
        shape_change_rad: distance(&chain.flat_angles(), &start),
    })
}
