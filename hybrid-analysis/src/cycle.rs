//! Periodic orbits of a hybrid model through the Poincaré section just
//! after one edge's reset.
//!
//! The return map `P` takes a state `x` just after edge `E`'s reset (in
//! `E`'s target mode), runs the automaton until it next takes `E`, and
//! returns the state just after that reset, with the time it took. The
//! jump is located by the executor's bisection to the model's event
//! tolerance in time (the model's RK4 step times 1e-7). A periodic orbit is
//! a fixed point `P(x*) = x*`, found by Newton's method on `P(x) - x` with
//! the Jacobian of `P` by central differences, each step halved until the
//! residual decreases (a full step from a rough guess can leave the basin:
//! the walker falls); its Floquet multipliers are
//! the eigenvalues of that Jacobian, and it is stable when all of them lie
//! strictly inside the unit circle.
//!
//! [`sweep`] continues an orbit over a parameter, each point started from
//! the previous one, and locates the first value where stability is lost
//! by bisection, each midpoint solved from the stable side's orbit.

use hybrid_automaton::automaton::{EdgeId, Executor, Limits, TraceLevel};
use hybrid_automaton::system::simulate::step_of;
use hybrid_automaton::system::{ModeId, Model, SystemAutomaton};
use nalgebra::{DMatrix, DVector};

/// What [`find`] is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleSettings {
    /// The label of the edge whose reset the section follows.
    pub edge: String,
    /// Newton stops when `max |P(x) - x|` is below this.
    pub tolerance: f64,
    /// At most this many Newton steps.
    pub max_iterations: usize,
    /// Central-difference step of the Jacobian, relative to `max(1, |x_i|)`.
    pub jacobian_step: f64,
    /// A return must come within this time (the model's horizon by default).
    pub max_return_time: f64,
}

impl CycleSettings {
    /// The defaults for `edge`: tolerance 1e-9, 40 Newton steps, Jacobian
    /// step 1e-6, returns within `max_return_time`.
    pub fn new(edge: &str, max_return_time: f64) -> CycleSettings {
        CycleSettings {
            edge: edge.to_string(),
            tolerance: 1e-9,
            max_iterations: 40,
            jacobian_step: 1e-6,
            max_return_time,
        }
    }
}

/// A periodic orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    /// The state just after the edge's reset, in the variables' order.
    pub state: Vec<f64>,
    /// The time from one reset to the next.
    pub period: f64,
    /// The Floquet multipliers `(re, im)`, by decreasing modulus.
    pub multipliers: Vec<(f64, f64)>,
    /// All multipliers strictly inside the unit circle.
    pub stable: bool,
    /// `max |P(x) - x|` at the state returned.
    pub residual: f64,
    /// Newton steps taken.
    pub iterations: usize,
}

impl Orbit {
    /// The largest modulus of a multiplier.
    pub fn spectral_radius(&self) -> f64 {
        self.multipliers
            .iter()
            .map(|(re, im)| re.hypot(*im))
            .fold(0.0, f64::max)
    }
}

/// Why no orbit was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CycleError {
    /// The model has no edge of that label.
    #[error("no edge `{edge}` (edges: {known})")]
    UnknownEdge {
        /// The label asked for.
        edge: String,
        /// The model's edge labels.
        known: String,
    },
    /// The model does not build as an automaton.
    #[error("the model does not build: {reason}")]
    Build {
        /// Why.
        reason: String,
    },
    /// A run from the state did not take the edge again.
    #[error("no return to `{edge}` from {state:?}: {why}")]
    NoReturn {
        /// The edge.
        edge: String,
        /// The state the run started from.
        state: Vec<f64>,
        /// What happened instead.
        why: String,
    },
    /// Newton did not converge.
    #[error("newton did not converge in {iterations} steps (residual {residual:e})")]
    NoConvergence {
        /// Steps taken.
        iterations: usize,
        /// `max |P(x) - x|` at the last state.
        residual: f64,
    },
}

/// The return map of one model: its automaton, the section's mode, the edge.
pub struct ReturnMap {
    aut: SystemAutomaton,
    mode: ModeId,
    edge: EdgeId,
    max_steps: u64,
}

impl ReturnMap {
    /// The return map of `model` through the section after `settings.edge`.
    pub fn new(model: &Model, settings: &CycleSettings) -> Result<ReturnMap, CycleError> {
        let sys = &model.system;
        let Some(index) = sys.edges.iter().position(|e| e.name == settings.edge) else {
            return Err(CycleError::UnknownEdge {
                edge: settings.edge.clone(),
                known: sys
                    .edges
                    .iter()
                    .map(|e| e.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let step = step_of(model);
        let (aut, ids) = sys
            .automaton(step, step * 1e-7)
            .map_err(|e| CycleError::Build {
                reason: e.to_string(),
            })?;
        Ok(ReturnMap {
            aut,
            mode: ids[sys.edges[index].target],
            edge: EdgeId::new(index),
            max_steps: (settings.max_return_time / step).ceil() as u64 + 2,
        })
    }

    /// `P(x)` and the return time.
    pub fn apply(&self, x: &[f64]) -> Result<(Vec<f64>, f64), CycleError> {
        let run = Executor::new(&self.aut)
            .limits(Limits {
                max_steps: self.max_steps,
                max_jumps: 1,
            })
            .trace(TraceLevel::Jumps)
            .monitor(false)
            .run(self.mode, x.to_vec(), |x: &Vec<f64>| x.clone());
        let label = |e: EdgeId| self.aut.edge_label(e).unwrap_or_default().to_string();
        match run.trace.jumps.first() {
            Some(j) if j.edge == self.edge => Ok((j.after.clone(), j.t)),
            Some(j) => Err(CycleError::NoReturn {
                edge: label(self.edge),
                state: x.to_vec(),
                why: format!("the run took `{}` at t = {}", j.label, j.t),
            }),
            None => Err(CycleError::NoReturn {
                edge: label(self.edge),
                state: x.to_vec(),
                why: format!(
                    "the run ended without a jump: {}",
                    run.termination.text(&self.aut)
                ),
            }),
        }
    }

    /// The Jacobian of `P` at `x` by central differences.
    fn jacobian(&self, x: &[f64], h: f64) -> Result<DMatrix<f64>, CycleError> {
        let n = x.len();
        let mut j = DMatrix::zeros(n, n);
        for k in 0..n {
            let d = h * x[k].abs().max(1.0);
            let mut xp = x.to_vec();
            let mut xm = x.to_vec();
            xp[k] += d;
            xm[k] -= d;
            let (p, _) = self.apply(&xp)?;
            let (m, _) = self.apply(&xm)?;
            for i in 0..n {
                j[(i, k)] = (p[i] - m[i]) / (2.0 * d);
            }
        }
        Ok(j)
    }
}

/// The periodic orbit through the section after `settings.edge`, from the
/// guess `x0`.
pub fn find(model: &Model, x0: &[f64], settings: &CycleSettings) -> Result<Orbit, CycleError> {
    let map = ReturnMap::new(model, settings)?;
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut residual = f64::INFINITY;
    let (mut px, mut period) = map.apply(&x)?;
    for it in 0..=settings.max_iterations {
        let f = DVector::from_iterator(n, px.iter().zip(&x).map(|(p, x)| p - x));
        residual = f.amax();
        let j = map.jacobian(&x, settings.jacobian_step)?;
        if residual < settings.tolerance {
            let mut multipliers: Vec<(f64, f64)> = j
                .complex_eigenvalues()
                .iter()
                .map(|c| (c.re, c.im))
                .collect();
            multipliers.sort_by(|a, b| b.0.hypot(b.1).total_cmp(&a.0.hypot(a.1)));
            let stable = multipliers.iter().all(|(re, im)| re.hypot(*im) < 1.0);
            return Ok(Orbit {
                state: x,
                period,
                multipliers,
                stable,
                residual,
                iterations: it,
            });
        }
        let a = j - DMatrix::identity(n, n);
        let Some(dx) = a.lu().solve(&(-f)) else {
            break;
        };
        // Damped: the step is halved until the new state returns through
        // the section with a smaller residual (at most 20 halvings).
        let mut lambda = 1.0;
        let mut next = None;
        for _ in 0..20 {
            let trial: Vec<f64> = x
                .iter()
                .zip(dx.iter())
                .map(|(x, d)| x + lambda * d)
                .collect();
            if let Ok((p, t)) = map.apply(&trial) {
                let r = p
                    .iter()
                    .zip(&trial)
                    .map(|(p, x)| (p - x).abs())
                    .fold(0.0, f64::max);
                if r < residual {
                    next = Some((trial, p, t));
                    break;
                }
            }
            lambda *= 0.5;
        }
        // The accepted step's return is the next iteration's.
        match next {
            Some((trial, p, t)) => (x, px, period) = (trial, p, t),
            None => break,
        }
    }
    Err(CycleError::NoConvergence {
        iterations: settings.max_iterations,
        residual,
    })
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The parameter's value.
    pub value: f64,
    /// The orbit there, or why none was found.
    pub orbit: Result<Orbit, CycleError>,
}

/// A sweep over a parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The points, in the order of the values.
    pub points: Vec<SweepPoint>,
    /// The first value at which the orbit is no longer stable, located by
    /// bisection to `tolerance` between the last stable point and the next
    /// (`None` when no stable point is followed by an unstable one or a
    /// lost orbit).
    pub stability_lost_at: Option<f64>,
}

/// Continues the orbit over `values` (ascending or descending), the model
/// at each value built by `model_at`; the first loss of stability is
/// located by bisection to `tolerance` in the parameter.
pub fn sweep<E>(
    model_at: &dyn Fn(f64) -> Result<Model, E>,
    x0: &[f64],
    values: &[f64],
    settings: &CycleSettings,
    tolerance: f64,
) -> Result<Sweep, E> {
    let mut points: Vec<SweepPoint> = Vec::new();
    let mut guess = x0.to_vec();
    for &v in values {
        let model = model_at(v)?;
        let orbit = find(&model, &guess, settings);
        if let Ok(o) = &orbit {
            guess = o.state.clone();
        }
        points.push(SweepPoint { value: v, orbit });
    }
    let mut stability_lost_at = None;
    for w in points.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let Ok(stable_orbit) = &a.orbit else { continue };
        if !stable_orbit.stable || matches!(&b.orbit, Ok(o) if o.stable) {
            continue;
        }
        // a is stable, b is not (or has no orbit): bisect.
        let (mut lo, mut hi) = (a.value, b.value);
        let mut from = stable_orbit.state.clone();
        while (hi - lo).abs() > tolerance {
            let mid = 0.5 * (lo + hi);
            match find(&model_at(mid)?, &from, settings) {
                Ok(o) if o.stable => {
                    lo = mid;
                    from = o.state;
                }
                _ => hi = mid,
            }
        }
        stability_lost_at = Some(0.5 * (lo + hi));
        break;
    }
    Ok(Sweep {
        points,
        stability_lost_at,
    })
}
