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
//! numbers, the target distance `d`, `L2` and a safety margin `m`:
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
//! controller's `bend_margin_mm`) moves the target inside the workspace
//! shell, at the price of `m` of reach.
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
//! (`(N - 1) beta_max <= pi`; 135 degrees for the test link)
//! ([`shortest_chord_mm`]). Every length in between is reached by a uniform
//! planar bend, by continuity. The last sphere's angles turn only the frame
//! at the elbow, not the chord.
//!
//! # The method
//!
//! The cost to minimise is the negated merit
//!
//! ```text
//! φ(θ) = -L1(θ) + w/2 |θ - θ_start|² + μ max(0, L1(θ) - R)
//! ```
//!
//! where `w` = [`BendSettings::shape_change_weight`] is the small term that
//! prefers the least change of shape (measured from the shape the link had
//! when the bend started), `R` is the cap `d + L2 - m` lowered by half the
//! tolerance (so that the returned shape meets the true constraint exactly,
//! not within the tolerance; no cap at all when `d + L2 - m >= L_max1`), and
//! `μ = 10` an exact penalty (any `μ` above the cap's multiplier, which is 1
//! plus the small shape term, works) that keeps every subproblem feasible
//! when the current shape is too long to reach the cap in one step. At the
//! current angles `θ_k` each iteration linearises `L1` (its gradient is
//! `g = Jᵀ r3 / |r3|` with `J` = [`SphereChain::chord_jacobian`]) and solves
//! one convex QP through [`ConvexProblem`]:
//!
//! ```text
//! minimise   -gᵀδ + ½ δᵀ B δ + w (θ_k - θ_start)ᵀ δ + μ s
//! subject to L1 + gᵀδ <= R + s,  s >= 0
//!            the angle limits and the trust region |δ_i| <= Δ     (bounds)
//! ```
//!
//! The variables are the angles of every sphere but the last (whose angles
//! turn only the frame at the elbow, never the chord), or only their `beta`
//! when the start shape is planar (every `alpha` and `gamma` zero, as the
//! default initial links are): the planar shape is a saddle of `-L1` in the
//! twist directions, and with all three angles free, rounding noise grows
//! into a twist that lengthens the link by turning its bending planes apart,
//! at a much larger change of shape (0.345 rad where the planar bend needs
//! 0.224, in a test from the shortened Type 2 link to `d = 200`). A planar
//! link can reach every length between its shortest chord and `L_max1`, so
//! nothing is lost.
//!
//! `B` is the positive-semidefinite part (negative eigenvalues set to zero)
//! of the Hessian of the Lagrangian, `(λ - 1) d²L1 + w I`, with the exact
//! second derivatives of the chord and the cap's multiplier `λ` estimated by
//! least squares from the first-order conditions in the angles not at a
//! limit (0 while the cap is not active).
//!
//! A step is judged on the true, non-linear geometry: it is accepted when
//! `φ` falls by at least a tenth of what the model predicted; the trust
//! region doubles after a good step (three quarters of the prediction) that
//! reached it, halves after a poor one (below a quarter), and drops to a
//! quarter of a rejected step. Along a curved cap the linearised `L1` is met
//! while the true one misses it at second order, and the exact penalty then
//! rejects good steps (the Maratos effect); so each step is also tried with
//! its *second-order correction*, the least change of the free angles along
//! `g` that takes `L1` back to its linearised value (repeated up to 4 times,
//! as one round leaves about a percent of the error), and the better of the
//! two is judged. Without the correction planar shortenings ran into the
//! bound of 100 subproblems; with one round the slowest took 71; with the
//! repeated rounds, 11.
//!
//! **Why not a cone.** One could write the cap as a second-order
//! cone `|r3_k + J δ| <= R` on the linearised `r3`. It was tried first (it is
//! in the history): the linearised `r3` moves sideways where the true elbow
//! turns about the shoulder, so the cone adds a spurious `|P J δ|² / 2 L1`
//! (`P` the projection across the chord) that penalises every change of the
//! chord's *direction*, which eq. 23 does not care about. It pins the elbow
//! to its old line: from the straight link to `d = 141.4` it bent the first
//! sphere backwards to swing the chord back, changed the shape by 0.763 rad
//! where the uniform baseline needs 0.751 and the least change is 0.677, and
//! took 27 subproblems to straighten the link where this method takes 3 (100,
//! the bound, with `w = 0`). The linearised `L1` with the curvature in `B`
//! has none of this (near the straight link, where `L1` has zero gradient,
//! its step is a Newton step).
//!
//! It stops (**converged**) when the model predicts a gain below a tenth of
//! [`BendSettings::tolerance_mm`] from a shape that meets the cap, or when
//! the trust region falls below [`BendSettings::min_trust_region_rad`] with
//! the cap met; it reports the **iteration bound** when
//! [`BendSettings::max_iterations`] subproblems were solved without
//! converging (the shape then meets the cap but `L1` may be short of the
//! optimum); and **infeasible** when the cap is below the shortest chord,
//! when no shape meeting the cap is found, or when the convex solver ends
//! with a status other than solved (the controller then goes to q6 with the
//! reason instead of looping).
//!
//! # Degenerate cases
//!
//! - A *straight* link is the maximum of `L1`: its gradient vanishes and no
//!   linear model can shorten it. When the model predicts no gain while the
//!   cap is violated, the step goes along the direction of most negative
//!   curvature of `L1` (the bend that shortens the chord fastest for its
//!   size: with beta only, most in the middle of the link), as far as it
//!   takes to remove the excess to second order (within the trust region and
//!   the limits); the iteration goes on from there. The sign is chosen to
//!   bend towards positive beta.
//! - A *local minimum of `L1` above the cap*: with beta alone a planar
//!   S-bend cannot shorten without first lengthening. When the model is
//!   stuck above a cap that the closed form says can be met, the iteration
//!   starts once more from the uniform bend of [`uniform_bend_baseline`],
//!   which meets it, and refines the shape change from there.
//! - A target *at the base* (`d = 0`) asks for `L1 <= L2 - m`; it is just a
//!   small cap, infeasible when below the shortest chord.
//! - A convex solve that fails is reported as [`BendOutcome::Infeasible`] with
//!   the solver's status in the reason.
//! - A link of one sphere has nothing to bend: its chord is `2r` whatever
//!   its angles.
//!
//! A start shape outside the limits (a sag can push a sphere past them) is
//! first clamped into them; the shape change is still measured from the shape
//! as given.
//!
//! # Quality (measured with `tests/bend_baseline.rs`)
//!
//! Over 4,200 seeded random cases (that test's sample enlarged to 1,500
//! planar and 600 twisted starts in each direction) every bend converged
//! with `L1` within 0.1 % of `L1*`; the median was 3 to 6 subproblems and the
//! maximum 48 (for caps within 8 mm of the shortest chord, from twisted
//! starts). The SCP changed the shape less than the uniform baseline, even
//! with the baseline's last sphere left out (its bend cannot move the chord,
//! and the SCP never changes it), in all but 17 of them: planar shortenings
//! from wiggly starts, where the SCP found a local least change at most 14 %
//! above the baseline's. It is a local method.

mod baseline;
mod geometry;
mod scp;

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::arm::{AngleLimits, SphereAngles, SphereChain};
#[cfg(doc)]
use crate::solver::ConvexProblem;

pub use baseline::uniform_bend_baseline;
pub use scp::bend_link;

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
    /// Stop when the convex model predicts a merit gain below a tenth of
    /// this from a shape that meets the cap; also the cap's back-off (the
    /// model aims half of it below `d + L2 - m`, so the result meets the cap
    /// exactly); mm. Default 0.01 mm: 1/300 of the paper's reach threshold
    /// `r_th = 3 mm`, and 1/37 of the 0.1 % quality bound on the shortest
    /// link-1 chord of the test geometry (0.37 mm). A thousand times tighter
    /// costs at most one more subproblem on the Type 2 bends, gains 0.005 mm
    /// of `L1` and moves no shape by more than 0.0012 rad.
    pub tolerance_mm: f64,
    /// At most this many convex subproblems per bend. Default 100: the Type 2
    /// bends take 1 to 6, the median over 4,200 random cases is 3 to 6 and
    /// the slowest took 48 (module docs), so the bound only stops a solve
    /// that has gone wrong, at about 60 µs per subproblem.
    pub max_iterations: u32,
    /// Initial bound on each angle's change in one step, rad; it then doubles
    /// after good steps and shrinks after poor ones. Default 0.1 rad (5.7
    /// degrees, 40 % of the test link's `beta_max`, so that the first step
    /// of a straight link cannot slam every sphere into its limit). The
    /// Type 2 bends come out the same from 0.05 to 0.26 rad, in 4 to 6
    /// subproblems.
    pub trust_region_rad: f64,
    /// A trust region shrunk below this ends the bend, rad: a smaller step
    /// moves the elbow of a 500 mm link by less than 500 * 1e-7 = 5e-5 mm,
    /// which no tolerance can see. Default 1e-7 rad.
    pub min_trust_region_rad: f64,
    /// Weight `w` of the term `w/2 |θ - θ_start|²` (mm per rad²) that prefers
    /// the least change of shape among the many shapes with the optimal `L1`.
    /// Default 1 mm/rad²: `L1` changes by 10 to 500 mm per radian of a sphere
    /// angle, so the term only decides among steps that are equal for `L1`.
    /// On the Type 2 bends, 1 and 10 reach the same least change (0.677 rad
    /// from the straight link to `d = 141.4`), 0.1 and 0 leave it to chance
    /// (0.683, 0.718 rad); 10 costs 5e-3 mm of `L1` when the answer is the
    /// straight link, 1 costs 1e-4 mm.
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

/// Euclidean distance of two flat angle vectors.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::SolveStatus;

    fn test_limits() -> AngleLimits {
        AngleLimits {
            alpha_max: PI / 2.0,
            beta_max: PI / 12.0,
            gamma_max: PI / 2.0,
        }
    }

    fn problem(link: &SphereChain, d: f64) -> BendProblem<'_> {
        BendProblem {
            link,
            limits: test_limits(),
            target_distance_mm: d,
            l2_mm: 250.0,
            margin_mm: 0.0,
        }
    }

    #[test]
    fn the_arc_formula_is_the_chord_of_the_uniform_planar_bend() {
        for beta in [0.0, 0.05, PI / 12.0, 0.5] {
            let chain = SphereChain::new(25.0, vec![SphereAngles::new(0.0, beta, 0.0); 10]);
            let closed = arc_chord(10, 25.0, beta);
            assert!(
                (closed - chain.effective_length()).abs() < 1e-9,
                "beta {beta}"
            );
        }
    }

    #[test]
    fn shortest_chord_of_the_test_link_is_the_beta_max_arc() {
        let link = SphereChain::straight(10, 25.0);
        let shortest = shortest_chord_mm(&link, &test_limits());
        // 2r sin(N b / 2) / sin(b / 2) with b = pi/12: 370.0 mm.
        let expected = 50.0 * (10.0 * PI / 24.0).sin() / (PI / 24.0).sin();
        assert!((shortest - expected).abs() < 1e-9);
        assert!((shortest - 370.01).abs() < 0.01, "{shortest}");
        // Closing limits: N beta_max >= 2 pi closes the polygon.
        let wide = AngleLimits {
            beta_max: 1.0,
            ..test_limits()
        };
        assert!(shortest_chord_mm(&link, &wide) < 1e-9);
    }

    #[test]
    fn l1_optimum_is_the_cap_clamped_to_the_reachable_lengths() {
        let link = SphereChain::straight(10, 25.0);
        assert!((l1_optimum(&problem(&link, 141.4)) - 391.4).abs() < 1e-9);
        assert!((l1_optimum(&problem(&link, 242.0)) - 492.0).abs() < 1e-9);
        assert_eq!(l1_optimum(&problem(&link, 322.0)), 500.0);
        let shortest = shortest_chord_mm(&link, &test_limits());
        assert_eq!(l1_optimum(&problem(&link, 0.0)), shortest);
        let with_margin = BendProblem {
            margin_mm: 10.0,
            ..problem(&link, 141.4)
        };
        assert!((l1_optimum(&with_margin) - 381.4).abs() < 1e-9);
    }

    #[test]
    fn settings_reject_bad_values() {
        let ok = BendSettings::default();
        assert_eq!(ok.validate(), Ok(()));
        let cases = [
            BendSettings {
                tolerance_mm: 0.0,
                ..ok
            },
            BendSettings {
                tolerance_mm: f64::NAN,
                ..ok
            },
            BendSettings {
                max_iterations: 0,
                ..ok
            },
            BendSettings {
                trust_region_rad: -1.0,
                ..ok
            },
            BendSettings {
                min_trust_region_rad: 1.0,
                ..ok
            },
            BendSettings {
                shape_change_weight: f64::INFINITY,
                ..ok
            },
            BendSettings {
                shape_change_weight: -1.0,
                ..ok
            },
        ];
        for s in cases {
            assert!(
                matches!(s.validate(), Err(BendError::BadSetting { .. })),
                "{s:?}"
            );
        }
    }

    #[test]
    fn settings_load_from_toml_with_defaults_and_reject_unknown_fields() {
        let s: BendSettings = toml::from_str("tolerance_mm = 0.05").unwrap();
        assert_eq!(
            s,
            BendSettings {
                tolerance_mm: 0.05,
                ..BendSettings::default()
            }
        );
        assert!(toml::from_str::<BendSettings>("tolerence_mm = 0.05").is_err());
        let round: BendSettings =
            toml::from_str(&toml::to_string(&BendSettings::default()).unwrap()).unwrap();
        assert_eq!(round, BendSettings::default());
    }

    #[test]
    fn problem_validation_names_the_bad_number() {
        let link = SphereChain::straight(10, 25.0);
        let bad = BendProblem {
            target_distance_mm: f64::NAN,
            ..problem(&link, 0.0)
        };
        assert_eq!(
            bad.validate(),
            Err(BendError::NonFinite {
                what: "target_distance_mm"
            })
        );
        let bad = BendProblem {
            margin_mm: -1.0,
            ..problem(&link, 100.0)
        };
        assert!(matches!(
            bad.validate(),
            Err(BendError::Negative {
                what: "margin_mm",
                ..
            })
        ));
        let empty = SphereChain::straight(0, 25.0);
        assert_eq!(problem(&empty, 100.0).validate(), Err(BendError::EmptyLink));
        let mut angles = vec![SphereAngles::default(); 3];
        angles[1].gamma = f64::INFINITY;
        let broken = SphereChain::new(25.0, angles);
        assert_eq!(
            problem(&broken, 100.0).validate(),
            Err(BendError::NonFiniteAngle { sphere: 2 })
        );
        let flat = SphereChain::straight(3, 0.0);
        assert_eq!(
            problem(&flat, 100.0).validate(),
            Err(BendError::NonPositiveRadius(0.0))
        );
    }

    #[test]
    fn a_failed_convex_solve_is_reported_not_panicked() {
        // One interior-point iteration cannot solve the subproblem: the
        // solver stops on its iteration limit.
        let link = SphereChain::straight(10, 25.0);
        let outcome =
            scp::bend_link_with(&problem(&link, 141.4), &BendSettings::default(), 1).unwrap();
        let BendOutcome::Infeasible { reason } = outcome else {
            panic!("expected a reported failure, got {outcome:?}");
        };
        assert!(
            reason.contains(&format!("{:?}", SolveStatus::Limit)),
            "{reason}"
        );
        assert!(reason.contains("iteration 1"), "{reason}");
    }

    #[test]
    fn a_one_sphere_link_has_nothing_to_bend() {
        let link = SphereChain::straight(1, 25.0);
        let ok = scp::bend_link(&problem(&link, 0.0), &BendSettings::default()).unwrap();
        let r = ok.result().expect("L1 = 50 <= L2 = 250");
        assert_eq!(r.l1_mm, 50.0);
        assert_eq!(r.shape_change_rad, 0.0);
        let far = BendProblem {
            l2_mm: 10.0,
            ..problem(&link, 0.0)
        };
        assert!(matches!(
            scp::bend_link(&far, &BendSettings::default()).unwrap(),
            BendOutcome::Infeasible { .. }
        ));
    }
}
