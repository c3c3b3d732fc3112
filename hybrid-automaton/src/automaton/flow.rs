//! Flows `f(q, x)` and resets `r(q_i, q_j, x)` of the tuple.
//!
//! A mode's flow is either a discrete-time map ([`Flow`]: one control
//! period, as a sampled controller runs) or an ODE `dx/dt = F(x)`
//! ([`Ode`]) integrated by fixed-step RK4, where the executor locates the
//! instant a guard becomes true inside a step by bisection, as HyEQ does.

use std::fmt;
use std::sync::Arc;

/// What one step of a mode's flow did.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// The state advanced by `dt` of continuous time (`dt = 0` for an
    /// instantaneous action). `dt` must be finite and non-negative.
    Advanced {
        /// Elapsed continuous time.
        dt: f64,
    },
    /// The flow cannot continue from this state; the run stops.
    Blocked {
        /// Why, in words.
        reason: String,
    },
}

/// A mode's discrete-time flow: one control period, or one instantaneous
/// action with `dt = 0`. Closures `Fn(&mut X) -> Step` are flows.
pub trait Flow<X>: Send + Sync {
    /// Advances `x` by one step.
    fn step(&self, x: &mut X) -> Step;
}

impl<X, F: Fn(&mut X) -> Step + Send + Sync> Flow<X> for F {
    fn step(&self, x: &mut X) -> Step {
        self(x)
    }
}

/// The vector field of an [`Ode`]: writes `F(x)` into `dx` (same length as `x`).
pub type VectorField = dyn Fn(&[f64], &mut [f64]) + Send + Sync;

/// An autonomous ODE `dx/dt = F(x)` on the state's reals, integrated by
/// fixed-step RK4 with step `step`. A jump is located inside the step in
/// which an outgoing guard becomes true (or the stay guard false) by
/// bisection on the step length, to `event_tolerance` in time: the state
/// after the step is the first one found (within the tolerance) at which
/// the flow must stop, so the guard holds there. Guards are read at the end
/// of each step only: a guard that becomes true and false again inside one
/// step is missed, so choose `step` below the shortest event. Put time in
/// the state if `F` depends on it.
#[derive(Clone)]
pub struct Ode {
    pub(crate) field: Arc<VectorField>,
    pub(crate) step: f64,
    pub(crate) event_tolerance: f64,
    /// `A` and `b` when the field is known to be `A x + b`.
    pub(crate) affine: Option<super::discrete::AffineFlow>,
    /// Whether a located event where no edge holds and the mode may not
    /// stay lands on the nearest point of a guard ([`Ode::lands_on_boundary`]).
    pub(crate) lands_on_boundary: bool,
}

impl Ode {
    /// The ODE `dx/dt = field(x)` with RK4 step `step`; the event tolerance
    /// defaults to `step · 1e-6`.
    pub fn new(step: f64, field: impl Fn(&[f64], &mut [f64]) + Send + Sync + 'static) -> Ode {
        Ode {
            field: Arc::new(field),
            step,
            event_tolerance: step * 1e-6,
            affine: None,
            lands_on_boundary: false,
        }
    }

    /// Sets the time tolerance of jump location (must be in `(0, step]`).
    pub fn event_tolerance(mut self, tol: f64) -> Ode {
        self.event_tolerance = tol;
        self
    }

    /// Lands located events on the boundary: where bisection stops at a
    /// state at which the mode may not stay and no outgoing guard holds,
    /// the executor moves the state to the nearest point of the first guard,
    /// in priority order, that is a conjunction of linear literals
    /// satisfied there exactly (in doubles and in rationals), if that point
    /// is no farther than twice the distance the flow moved over the
    /// bisection's last bracket. Without it such a run ends with its
    /// invariant violated. For models whose guards and stay conditions
    /// meet on one face, as SpaceEx writes them (`x >= 0` to stay,
    /// `x <= 0` to jump): a jump is then taken where its guard holds
    /// exactly, never within a margin of it.
    pub fn lands_on_boundary(mut self) -> Ode {
        self.lands_on_boundary = true;
        self
    }

    /// The RK4 step.
    pub fn step_length(&self) -> f64 {
        self.step
    }

    /// The time tolerance of jump location.
    pub fn tolerance(&self) -> f64 {
        self.event_tolerance
    }

    /// `None` when the parameters are usable, else why not.
    pub(crate) fn problem(&self) -> Option<String> {
        if !(self.step.is_finite() && self.step > 0.0) {
            return Some(format!("step {} is not finite and positive", self.step));
        }
        if !(self.event_tolerance.is_finite()
            && self.event_tolerance > 0.0
            && self.event_tolerance <= self.step)
        {
            return Some(format!(
                "event tolerance {} is not in (0, step = {}]",
                self.event_tolerance, self.step
            ));
        }
        None
    }
}

impl fmt::Debug for Ode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Ode")
            .field("step", &self.step)
            .field("event_tolerance", &self.event_tolerance)
            .finish_non_exhaustive()
    }
}

/// Scratch vectors of one RK4 integration, kept across steps so that a run
/// does not allocate per step.
#[derive(Debug, Default)]
pub(crate) struct Rk4Scratch {
    pub(crate) x0: Vec<f64>,
    pub(crate) out: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    /// The state at the bisection bracket's lower end, and, where a step of
    /// a mode that lands on the boundary ended at a located event
    /// (`located`), how far a landing may move each real
    /// (`landing::bounds`).
    pub(crate) lo: Vec<f64>,
    pub(crate) bound: Vec<f64>,
    pub(crate) located: bool,
}

impl Rk4Scratch {
    /// One classical RK4 step of length `h` from `self.x0` into `self.out`.
    pub(crate) fn step(&mut self, field: &VectorField, h: f64) {
        let n = self.x0.len();
        for v in [
            &mut self.k1,
            &mut self.k2,
            &mut self.k3,
            &mut self.k4,
            &mut self.tmp,
            &mut self.out,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        field(&self.x0, &mut self.k1);
        for i in 0..n {
            self.tmp[i] = self.x0[i] + 0.5 * h * self.k1[i];
        }
        field(&self.tmp, &mut self.k2);
        for i in 0..n {
            self.tmp[i] = self.x0[i] + 0.5 * h * self.k2[i];
        }
        field(&self.tmp, &mut self.k3);
        for i in 0..n {
            self.tmp[i] = self.x0[i] + h * self.k3[i];
        }
        field(&self.tmp, &mut self.k4);
        for i in 0..n {
            self.out[i] = self.x0[i]
                + h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
    }
}

type ResetMap<X> = Arc<dyn Fn(&mut X) + Send + Sync>;

/// A named reset map `x -> x'` applied when an edge is taken.
pub struct Reset<X> {
    pub(crate) name: String,
    map: Option<ResetMap<X>>,
    /// The map as data, for resets built with [`Reset::affine`].
    pub(crate) affine: Option<Arc<super::affine_reset::AffineMap>>,
    /// The rows known as affine data of a reset that is affine in some of
    /// the reals only ([`Reset::partly_affine`]): the map, and which rows
    /// are the reset's own.
    pub(crate) partial: Option<Arc<(super::affine_reset::AffineMap, Vec<bool>)>>,
}

impl<X> Reset<X> {
    /// The identity map `r(q_i, q_j, x) = x`, named `id`.
    pub fn identity() -> Self {
        Reset {
            name: "id".to_string(),
            map: None,
            affine: None,
            partial: None,
        }
    }

    /// A reset called `name` (printed on edges, e.g. `v := -c v`).
    pub fn new(name: &str, f: impl Fn(&mut X) + Send + Sync + 'static) -> Self {
        Reset {
            name: name.to_string(),
            map: Some(Arc::new(f)),
            affine: None,
            partial: None,
        }
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// `true` for [`Reset::identity`].
    pub fn is_identity(&self) -> bool {
        self.map.is_none()
    }

    /// Applies the map to `x`.
    pub fn apply(&self, x: &mut X) {
        if let Some(f) = &self.map {
            f(x);
        }
    }
}

impl<X> Default for Reset<X> {
    fn default() -> Self {
        Reset::identity()
    }
}

impl<X> Clone for Reset<X> {
    fn clone(&self) -> Self {
        Reset {
            name: self.name.clone(),
            map: self.map.clone(),
            affine: self.affine.clone(),
            partial: self.partial.clone(),
        }
    }
}

impl<X> fmt::Debug for Reset<X> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Reset({})", self.name)
    }
}

impl<X> fmt::Display for Reset<X> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_exact_on_a_quadratic() {
        // x' = v, v' = -g: x(t) is a quadratic, which RK4 integrates exactly.
        let g = 9.81;
        let field = move |x: &[f64], dx: &mut [f64]| {
            dx[0] = x[1];
            dx[1] = -g;
        };
        let mut s = Rk4Scratch {
            x0: vec![1.0, 2.0],
            ..Default::default()
        };
        s.step(&field, 0.3);
        let t: f64 = 0.3;
        assert!((s.out[0] - (1.0 + 2.0 * t - 0.5 * g * t * t)).abs() < 1e-12);
        assert!((s.out[1] - (2.0 - g * t)).abs() < 1e-12);
    }

    #[test]
    fn rk4_has_fourth_order_error_on_exp() {
        // x' = x from 1 over one step h: error ~ h^5/120.
        let field = |x: &[f64], dx: &mut [f64]| dx[0] = x[0];
        for h in [0.1, 0.05] {
            let mut s = Rk4Scratch {
                x0: vec![1.0],
                ..Default::default()
            };
            s.step(&field, h);
            let err = (s.out[0] - f64::exp(h)).abs();
            assert!(err < h.powi(5) / 100.0, "h = {h}: err {err}");
        }
    }

    #[test]
    fn reset_identity_and_named() {
        let mut x = 2.0;
        Reset::<f64>::identity().apply(&mut x);
        assert_eq!(x, 2.0);
        let r = Reset::new("x := -x", |x: &mut f64| *x = -*x);
        r.apply(&mut x);
        assert_eq!(x, -2.0);
        assert_eq!(r.name(), "x := -x");
        assert!(Reset::<f64>::identity().is_identity());
    }

    #[test]
    fn ode_parameters_are_checked() {
        let f = |_: &[f64], _: &mut [f64]| {};
        assert!(Ode::new(0.1, f).problem().is_none());
        assert!(Ode::new(0.0, f).problem().is_some());
        assert!(Ode::new(f64::NAN, f).problem().is_some());
        assert!(Ode::new(0.1, f).event_tolerance(0.2).problem().is_some());
        assert!(Ode::new(0.1, f).event_tolerance(0.0).problem().is_some());
    }
}
