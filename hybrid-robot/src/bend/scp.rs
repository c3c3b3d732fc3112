//! The sequential convex programme for eq. 23 (see the module docs of
//! [`crate::bend`] for the method and its reasons).

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::baseline::uniform_bend_baseline;
use super::geometry::{Derivatives, derivatives, psd_part};
use super::{
    BendError, BendOutcome, BendProblem, BendResult, BendSettings, closed_form_infeasibility,
    distance, l1_optimum,
};
use crate::arm::SphereChain;
use crate::solver::{ConvexProblem, SolverError};

/// Exact-penalty weight `μ` on the excess of `L1` over the cap (any value
/// above the cap's multiplier, which is 1 plus the small shape term, makes
/// the penalty exact).
const PENALTY: f64 = 10.0;
/// A step is accepted when the true merit gains this fraction of the gain the
/// convex model predicted.
const ACCEPT_RATIO: f64 = 0.1;
/// Above this ratio, and when the step reached the trust region, the region
/// doubles.
const GOOD_RATIO: f64 = 0.75;
/// Below this ratio an accepted step halves the trust region.
const POOR_RATIO: f64 = 0.25;
/// The trust region never grows beyond this, rad.
const MAX_TRUST_REGION_RAD: f64 = std::f64::consts::FRAC_PI_2;
/// Interior-point iterations allowed to each convex subproblem.
pub(super) const SUBPROBLEM_ITERATIONS: u32 = 200;
/// A start shape whose every `alpha` and `gamma` is within this of zero
/// (rad) is planar, and the bend keeps it so.
const PLANAR_RAD: f64 = 1e-12;
/// Rounds of the second-order correction of one step.
const CORRECTION_ROUNDS: u32 = 4;
/// Halvings tried on a curvature step before giving up.
const CURVATURE_HALVINGS: u32 = 20;

fn clamp_into(theta: &mut [f64], lo: &[f64], hi: &[f64]) {
    for ((t, l), h) in theta.iter_mut().zip(lo).zip(hi) {
        *t = t.clamp(*l, *h);
    }
}

/// The fixed data of one run: limits in flat layout, the start shape, the
/// cap, the weights.
struct Scp {
    /// The flat indices of the angles the subproblems may change: every
    /// angle of every sphere but the last (which turns only the elbow's
    /// frame), or only their `beta` when the start shape is planar.
    vars: Vec<usize>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    start: Vec<f64>,
    /// The cap `R` the model works with: `d + L2 - m` lowered by half the
    /// tolerance, or `None` when `d + L2 - m >= L_max1` (then only the
    /// limits constrain the shape).
    cap: Option<f64>,
    /// `d + L2 - m` itself: the returned shape satisfies `L1 <= eq23_cap`.
    eq23_cap: f64,
    weight: f64,
    tolerance: f64,
    subproblem_iterations: u32,
}

/// What one convex subproblem proposes.
struct Step {
    delta: Vec<f64>,
    /// Merit gain the convex model predicts for `delta` (mm).
    predicted: f64,
    /// `L1 + gᵀδ`, the linearised `L1` after the step (mm).
    linear_l1: f64,
}

impl Scp {
    fn excess(&self, l1: f64) -> f64 {
        self.cap.map_or(0.0, |r| (l1 - r).max(0.0))
    }

    /// The cost to minimise, the negated merit:
    /// `-L1 + μ max(0, L1 - R) + w/2 |θ - θ_start|²`.
    fn cost(&self, l1: f64, theta: &[f64]) -> f64 {
        let d = distance(theta, &self.start);
        -l1 + PENALTY * self.excess(l1) + 0.5 * self.weight * d * d
    }

    /// The true constraint of eq. 23 (with the margin) holds.
    fn meets_cap(&self, l1: f64) -> bool {
        l1 <= self.eq23_cap
    }

    /// The least-squares estimate of the cap's multiplier from the
    /// stationarity of `-L1 + w/2 |θ - θ_start|² + λ (L1 - R)` in the angles
    /// that are not at a limit; 0 while the cap is not (nearly) active.
    fn multiplier(&self, d: &Derivatives, theta: &[f64]) -> f64 {
        let Some(r) = self.cap else { return 0.0 };
        if d.l1 < r - self.tolerance {
            return 0.0;
        }
        let (mut gg, mut gs) = (0.0, 0.0);
        for &i in &self.vars {
            let free = theta[i] > self.lo[i] + 1e-9 && theta[i] < self.hi[i] - 1e-9;
            if free {
                let g = d.gradient[i];
                gg += g * g;
                gs += g * self.weight * (theta[i] - self.start[i]);
            }
        }
        if gg <= 1e-18 {
            return 1.0;
        }
        ((gg - gs) / gg).clamp(0.0, PENALTY)
    }

    /// Solves the convex subproblem at `theta` (whose derivatives are `d`)
    /// within the trust region `radius`:
    ///
    /// ```text
    /// minimise   -gᵀδ + ½ δᵀ B δ + w (θ - θ_start)ᵀ δ + μ s
    /// subject to L1 + gᵀδ <= R + s,  s >= 0,  limits and |δ_i| <= radius
    /// ```
    ///
    /// with `B` the positive-semidefinite part of the Lagrangian's Hessian
    /// `(λ - 1) d²L1 + w I`.
    fn step(&self, d: &Derivatives, theta: &[f64], radius: f64) -> Result<Step, String> {
        let m = self.vars.len();
        let lambda = self.multiplier(d, theta);
        let lagrangian = DMatrix::from_fn(m, m, |a, b| {
            let h = (lambda - 1.0) * d.hessian[(self.vars[a], self.vars[b])];
            if a == b { h + self.weight } else { h }
        });
        let (curvature, _, _) = psd_part(&lagrangian);
        let gradient: Vec<f64> = self.vars.iter().map(|&i| d.gradient[i]).collect();
        let offset: Vec<f64> = self
            .vars
            .iter()
            .map(|&i| self.weight * (theta[i] - self.start[i]))
            .collect();

        let slack = m;
        let size = if self.cap.is_some() { m + 1 } else { m };
        let mut qp = ConvexProblem::new(size).with_max_iterations(self.subproblem_iterations);
        let refused = |e: SolverError| format!("the convex subproblem was refused: {e}");
        for (a, &i) in self.vars.iter().enumerate() {
            qp.add_linear(a, offset[a] - gradient[a]).map_err(refused)?;
            for b in a..m {
                let value = curvature[(a, b)];
                if value != 0.0 {
                    qp.add_quadratic(a, b, value).map_err(refused)?;
                }
            }
            let lo = (self.lo[i] - theta[i]).max(-radius).min(0.0);
            let hi = (self.hi[i] - theta[i]).min(radius).max(0.0);
            qp.bounds(a, lo, hi).map_err(refused)?;
        }
        if let Some(r) = self.cap {
            qp.add_linear(slack, PENALTY).map_err(refused)?;
            qp.less_equal(&[(slack, -1.0)], 0.0).map_err(refused)?;
            let mut row: Vec<(usize, f64)> = gradient.iter().copied().enumerate().collect();
            row.push((slack, -1.0));
            qp.less_equal(&row, r - d.l1).map_err(refused)?;
        }

        let sol = qp.solve().map_err(refused)?;
        if !sol.status.is_solved() {
            return Err(format!(
                "the convex subproblem ended with solver status {:?} after {} \
                 interior-point iterations",
                sol.status, sol.iterations
            ));
        }
        let x: Vec<f64> = sol.x.iter().take(m).copied().collect();
        if x.len() != m || x.iter().any(|v| !v.is_finite()) {
            return Err("the convex subproblem returned a non-finite step".to_string());
        }
        let xv = DVector::from_column_slice(&x);
        let linear_l1 = d.l1 + gradient.iter().zip(&x).map(|(g, v)| g * v).sum::<f64>();
        let shape = distance(theta, &self.start);
        // The model's value at the step (the shape term's curvature is in B).
        let model = -linear_l1
            + 0.5 * xv.dot(&(&curvature * &xv))
            + 0.5 * self.weight * shape * shape
            + offset.iter().zip(&x).map(|(o, v)| o * v).sum::<f64>()
            + PENALTY * self.excess(linear_l1);
        let mut delta = vec![0.0; theta.len()];
        for (a, &i) in self.vars.iter().enumerate() {
            delta[i] = x[a];
        }
        Ok(Step {
            delta,
            predicted: self.cost(d.l1, theta) - model,
            linear_l1,
        })
    }

    /// The ratio of the true merit gain to the predicted one for `step`, and
    /// the shape it leads to: the step itself or, when the cap is in play
    /// and it does better, the step with its second-order correction.
    fn judge(
        &self,
        chain: &SphereChain,
        d: &Derivatives,
        theta: &[f64],
        step: &Step,
    ) -> (f64, (Vec<f64>, SphereChain)) {
        let cost = self.cost(d.l1, theta);
        let evaluate = |angles: Vec<f64>| {
            let mut c = chain.clone();
            c.set_flat_angles(&angles);
            let ratio = (cost - self.cost(c.effective_length(), &angles)) / step.predicted;
            (ratio, (angles, c))
        };
        let mut trial: Vec<f64> = theta.iter().zip(&step.delta).map(|(t, s)| t + s).collect();
        clamp_into(&mut trial, &self.lo, &self.hi);
        let plain = evaluate(trial);
        if self.cap.is_none() {
            return plain;
        }
        // The correction is linear in the gradient at θ_k, which is off by
        // about |d²L1 δ| / |g| (a percent): a few rounds take L1 to the
        // linearised target to rounding.
        let mut angles = plain.1.0.clone();
        let mut l1 = plain.1.1.effective_length();
        let mut c = chain.clone();
        for _ in 0..CORRECTION_ROUNDS {
            let error = l1 - step.linear_l1;
            if error.abs() <= 1e-9 * step.linear_l1.abs().max(1.0) {
                break;
            }
            angles = self.corrected(d, &angles, error);
            c.set_flat_angles(&angles);
            l1 = c.effective_length();
        }
        let corrected = evaluate(angles);
        if corrected.0 > plain.0 {
            corrected
        } else {
            plain
        }
    }

    /// One round of the second-order correction of a step (against the
    /// Maratos effect: along the curved cap the linearised `L1` is met but
    /// the true one misses it at second order, and the exact penalty would
    /// reject good steps): the least change of the free angles, along the
    /// gradient at `θ_k`, that takes back the step's
    /// linearisation error `L1(θ_k + δ) - (L1 + gᵀδ)`.
    fn corrected(&self, d: &Derivatives, trial: &[f64], error: f64) -> Vec<f64> {
        // Angles the correction would push across a limit stay where they
        // are; the others share the correction (a few rounds at most).
        let mut free: Vec<usize> = self.vars.clone();
        for _ in 0..self.vars.len().max(1) {
            let gg: f64 = free.iter().map(|&i| d.gradient[i] * d.gradient[i]).sum();
            if gg <= 1e-18 {
                return trial.to_vec();
            }
            let moved = |i: usize| trial[i] - error * d.gradient[i] / gg;
            let before = free.len();
            free.retain(|&i| {
                let m = moved(i);
                m >= self.lo[i] && m <= self.hi[i]
            });
            if free.len() == before {
                let mut out = trial.to_vec();
                for &i in &free {
                    out[i] = moved(i);
                }
                return out;
            }
        }
        trial.to_vec()
    }

    /// At a shape where the model sees no gain but the cap is violated (the
    /// straight link: zero gradient at the maximum of `L1`), a step along the
    /// direction of most negative curvature of `L1`, long enough to remove
    /// the excess to second order, within the trust region and the limits.
    /// `None` when `L1` has no negative curvature here or no such step lowers
    /// the cost.
    fn curvature_step(
        &self,
        chain: &SphereChain,
        d: &Derivatives,
        theta: &[f64],
        radius: f64,
    ) -> Option<Vec<f64>> {
        let r = self.cap?;
        let m = self.vars.len();
        let hessian = DMatrix::from_fn(m, m, |a, b| d.hessian[(self.vars[a], self.vars[b])]);
        let (_, min_curvature, sub) = psd_part(&hessian);
        if min_curvature >= -1e-9 || sub.amax() <= 0.0 {
            return None;
        }
        let mut v = DVector::zeros(theta.len());
        for (a, &i) in self.vars.iter().enumerate() {
            v[i] = sub[a];
        }
        // Deterministic sign: bend towards positive beta.
        let beta_sum: f64 = v.iter().skip(1).step_by(3).sum();
        if beta_sum < 0.0 {
            v = -v;
        }
        let excess = (d.l1 - r).max(0.0);
        let mut t = (radius / v.amax()).min((2.0 * excess / -min_curvature).sqrt());
        let cost = self.cost(d.l1, theta);
        for _ in 0..CURVATURE_HALVINGS {
            let mut trial: Vec<f64> = theta.iter().zip(v.iter()).map(|(a, b)| a + t * b).collect();
            clamp_into(&mut trial, &self.lo, &self.hi);
            let mut c = chain.clone();
            c.set_flat_angles(&trial);
            if self.cost(c.effective_length(), &trial) < cost {
                return Some(trial);
            }
            t *= 0.5;
        }
        None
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

/// [`bend_link`] with a given interior-point iteration bound per subproblem
/// (the tests use 1 to force a solver status other than solved).
pub(super) fn bend_link_with(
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
    let tol = settings.tolerance_mm;
    let eq23_cap = problem.cap_mm();
    let planar = link
        .angles()
        .iter()
        .all(|a| a.alpha.abs() <= PLANAR_RAD && a.gamma.abs() <= PLANAR_RAD);
    let vars: Vec<usize> = (0..3 * n.saturating_sub(1))
        .filter(|i| !planar || i % 3 == 1)
        .collect();
    let scp = Scp {
        vars,
        lo,
        hi,
        start: start.clone(),
        cap: (eq23_cap < link.max_length()).then_some(eq23_cap - 0.5 * tol),
        eq23_cap,
        weight: settings.shape_change_weight,
        tolerance: tol,
        subproblem_iterations,
    };

    let mut theta = start.clone();
    clamp_into(&mut theta, &scp.lo, &scp.hi);
    let mut chain = link.clone();
    chain.set_flat_angles(&theta);
    let mut d = derivatives(&chain);
    let mut shortest = d.l1;
    let mut radius = settings.trust_region_rad;
    let mut iterations = 0u32;
    let mut restarted = false;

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
            "no shape of link 1 within the angle limits was found with \
             L1 <= d + L2 - m = {eq23_cap:.3} mm: {why}; the shortest L1 found \
             is {shortest:.3} mm"
        ),
    };

    if scp.vars.is_empty() {
        // One sphere: its angles turn only the elbow's frame, and the
        // closed form has already found the cap met (L1 = 2r).
        return Ok(BendOutcome::Converged(result(&chain, iterations)));
    }
    loop {
        if iterations >= settings.max_iterations {
            return Ok(if scp.meets_cap(d.l1) {
                BendOutcome::IterationBound(result(&chain, iterations))
            } else {
                infeasible(
                    shortest,
                    &format!("{iterations} convex subproblems did not find one"),
                )
            });
        }
        let step = match scp.step(&d, &theta, radius) {
            Ok(step) => step,
            Err(reason) => {
                return Ok(BendOutcome::Infeasible {
                    reason: format!("{reason} (iteration {})", iterations + 1),
                });
            }
        };
        iterations += 1;

        let stuck = if step.predicted <= 0.1 * tol {
            if scp.meets_cap(d.l1) {
                return Ok(BendOutcome::Converged(result(&chain, iterations)));
            }
            match scp.curvature_step(&chain, &d, &theta, radius) {
                Some(next) => {
                    theta = next;
                    chain.set_flat_angles(&theta);
                    d = derivatives(&chain);
                    shortest = shortest.min(d.l1);
                    None
                }
                None => Some("the convex model sees no shorter shape nearby"),
            }
        } else {
            let length = step.delta.iter().fold(0.0f64, |m, s| m.max(s.abs()));
            match scp.judge(&chain, &d, &theta, &step) {
                (ratio, next) if ratio >= ACCEPT_RATIO => {
                    (theta, chain) = next;
                    d = derivatives(&chain);
                    shortest = shortest.min(d.l1);
                    if ratio >= GOOD_RATIO && length >= 0.99 * radius {
                        radius = (2.0 * radius).min(MAX_TRUST_REGION_RAD);
                    } else if ratio < POOR_RATIO {
                        radius = (0.5 * radius).max(settings.min_trust_region_rad);
                    }
                    None
                }
                _ => {
                    radius = 0.25 * length.min(radius);
                    if radius >= settings.min_trust_region_rad {
                        None
                    } else if scp.meets_cap(d.l1) {
                        return Ok(BendOutcome::Converged(result(&chain, iterations)));
                    } else {
                        Some("the trust region shrank below min_trust_region_rad")
                    }
                }
            }
        };

        if let Some(why) = stuck {
            // A local minimum of L1 above the cap (a planar S-bend, say)
            // while the closed form says the cap can be met: start once more
            // from the uniform bend, which meets it.
            match (restarted, uniform_start(problem)) {
                (false, Some(flat)) => {
                    restarted = true;
                    // The last sphere is no variable (it cannot move the
                    // chord): it keeps its start angles.
                    let keep = 3 * n.saturating_sub(1);
                    theta = flat[..keep].iter().chain(&start[keep..]).copied().collect();
                    clamp_into(&mut theta, &scp.lo, &scp.hi);
                    chain.set_flat_angles(&theta);
                    d = derivatives(&chain);
                    shortest = shortest.min(d.l1);
                    radius = settings.trust_region_rad;
                }
                _ => return Ok(infeasible(shortest, why)),
            }
        }
    }
}

/// The flat angles of the uniform bend of the baseline, when it meets the
/// cap.
fn uniform_start(problem: &BendProblem<'_>) -> Option<Vec<f64>> {
    match uniform_bend_baseline(problem) {
        BendOutcome::Converged(r) => Some(r.angles.iter().flat_map(|a| a.to_array()).collect()),
        _ => None,
    }
}
