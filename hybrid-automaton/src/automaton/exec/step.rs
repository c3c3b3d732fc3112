//! One step of a run: choosing the edge, locating an ODE's event, entering
//! a mode exactly, settling a jump.

use super::*;

impl<'a, Q: Mode, X> Executor<'a, Q, X> {
    /// The run's end when a linear atom met a state of the wrong length.
    pub(super) fn bad_dimension(&self, ev: &Evaluator, q: Q) -> Option<Termination<Q>> {
        let (atom, found) = ev.bad_dimension?;
        Some(Termination::Blocked {
            mode: q,
            reason: format!(
                "linear atom `{}` needs {} reals but the state has {found}",
                self.aut.atoms[atom].name,
                self.aut.dimension.unwrap_or(0)
            ),
        })
    }

    /// The enabled edge out of `m`, after priorities.
    #[inline]
    pub(super) fn choose(&self, m: &ModeRec<Q, X>, x: &X, ev: &mut Evaluator) -> Choice {
        let aut = self.aut;
        for (k, &e) in m.out.iter().enumerate() {
            if !ev.eval(aut, &aut.edge_rec(e).expr, x) {
                continue;
            }
            if !self.monitor {
                return Choice::Edge(e);
            }
            let p = aut.edge_rec(e).priority;
            let mut tied: Option<Vec<u32>> = None;
            for &f in &m.out[k + 1..] {
                let rec = aut.edge_rec(f);
                if rec.priority != p {
                    break; // sorted: the rest rank lower
                }
                if ev.eval(aut, &rec.expr, x) {
                    tied.get_or_insert_with(|| vec![e]).push(f);
                }
            }
            return match tied {
                None => Choice::Edge(e),
                Some(edges) => Choice::Overlap(edges),
            };
        }
        Choice::None
    }

    /// `true` where the flow of `m` must stop: an outgoing guard holds, or
    /// the invariant or the stay condition fails.
    pub(super) fn event(&self, m: &ModeRec<Q, X>, x: &X, ev: &mut Evaluator) -> bool {
        ev.next_round();
        let aut = self.aut;
        m.out
            .iter()
            .any(|&e| ev.eval(aut, &aut.edge_rec(e).expr, x))
            || !ev.eval(aut, &m.invariant_expr, x)
            || !ev.eval(aut, &m.stay_expr, x)
    }

    /// One RK4 step of an ODE mode, shortened by bisection to the first
    /// instant (within the event tolerance) at which the flow must stop.
    /// If that already holds on entry into the mode, the step is one event
    /// tolerance long, so that the flow still runs once.
    pub(super) fn ode_step(
        &self,
        ode: &Ode,
        m: &ModeRec<Q, X>,
        x: &mut X,
        ev: &mut Evaluator,
        rk: &mut Rk4Scratch,
        entered: bool,
    ) -> Result<f64, String> {
        let q = m.name.as_str();
        let Some(access) = self.aut.reals else {
            return Err(format!("ode mode `{q}` has no access to the reals"));
        };
        (access.get)(x, &mut rk.x0);
        if rk.x0.iter().any(|v| !v.is_finite()) {
            return Err(format!("state of ode mode `{q}` has non-finite reals"));
        }
        let advance = |x: &mut X, rk: &mut Rk4Scratch, h: f64| -> Result<(), String> {
            rk.step(&*ode.field, h);
            if rk.out.iter().any(|v| !v.is_finite()) {
                return Err(format!("ode of mode `{q}` produced non-finite reals"));
            }
            (access.set)(x, &rk.out);
            Ok(())
        };
        let tol = ode.event_tolerance;
        rk.located = false;
        let h = if entered && self.event(m, x, ev) {
            tol
        } else {
            ode.step
        };
        advance(x, rk, h)?;
        if h <= tol {
            // The flow runs once on entry, one tolerance long: a located
            // event too, where the mode may not stay after it.
            if ode.lands_on_boundary {
                rk.bound = super::super::landing::bounds(&rk.x0, &rk.out);
                rk.located = true;
            }
            return Ok(h);
        }
        if !self.event(m, x, ev) {
            return Ok(h);
        }
        // The event is false at 0 and true at `hi`: bisect.
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > tol {
            let mid = 0.5 * (lo + hi);
            // A tolerance below the spacing of the doubles near the event
            // ends here: the bracket cannot shrink further.
            if !(mid > lo && mid < hi) {
                break;
            }
            advance(x, rk, mid)?;
            if self.event(m, x, ev) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        if ode.lands_on_boundary {
            advance(x, rk, lo)?;
            std::mem::swap(&mut rk.lo, &mut rk.out);
        }
        advance(x, rk, hi)?;
        if ode.lands_on_boundary {
            rk.bound = super::super::landing::bounds(&rk.lo, &rk.out);
            rk.located = true;
        }
        Ok(hi)
    }

    /// On entry into a mode that lands on the boundary: `true` where its
    /// stay condition holds exactly at `x`, or holds exactly once `x` moves
    /// by a few units in the last place of each real (the reset's rounding:
    /// `x := x + 0.1` from 1 gives fl(1.1), above 11/10), `x` then moved;
    /// `false` where it does not (the jump would land outside the target).
    /// Other modes: always `true`.
    pub(super) fn enter_exactly(&self, node: NodeIndex, x: &mut X, ev: &mut Evaluator) -> bool {
        let aut = self.aut;
        let m = &aut.graph[node];
        let ModeKind::Ode(ode) = &m.kind else {
            return true;
        };
        let Some(access) = aut.reals else {
            return true;
        };
        if !ode.lands_on_boundary {
            return true;
        }
        let mut reals = Vec::new();
        (access.get)(x, &mut reals);
        if self.holds_exactly(&m.stay_expr, x, &reals, ev) {
            return true;
        }
        let Some(stays) = disjuncts(&m.stay_expr, true) else {
            return false;
        };
        let bound = super::super::landing::bounds(&reals, &reals);
        for literals in &stays {
            let linear = aut.linear_of(literals);
            if let Some(p) = super::super::landing::nearest(&linear, &reals, &bound) {
                (access.set)(x, &p);
                if self.holds_exactly(&m.stay_expr, x, &p, ev) {
                    return true;
                }
                (access.set)(x, &reals);
            }
        }
        // No double within a rounding satisfies it exactly: as read in
        // doubles, the executor's reading.
        ev.next_round();
        ev.eval(aut, &m.stay_expr, x)
    }

    /// Whether `e` holds at `x` as the verifier reads it: linear atoms
    /// exactly (`LinearConstraint::holds_exactly`), opaque ones as
    /// evaluated.
    pub(super) fn holds_exactly(&self, e: &Expr, x: &X, reals: &[f64], ev: &mut Evaluator) -> bool {
        let aut = self.aut;
        ev.next_round();
        e.eval(&mut |i| match &aut.atoms[i as usize].sem {
            AtomSem::Linear(c) => c.holds_exactly(reals).unwrap_or(false),
            AtomSem::Opaque(_) => ev.eval(aut, &Expr::Atom(i), x),
        })
    }

    /// The edge a mode that lands on the boundary takes from `x`, exactly:
    /// `taken` (the executor's choice in doubles) where its guard and the
    /// mode's stay condition hold there exactly; otherwise, where an event
    /// was located or an edge chosen, the first edge in priority order
    /// whose guard and stay condition, each written as at most
    /// [`MAX_DISJUNCTS`] conjunctions, have a conjunction of linear
    /// literals (opaque ones must hold) with a point within the landing
    /// bounds
    /// ([`landing::nearest`](super::super::landing::nearest)), `x` moved there
    /// and the edge the first one, in priority order, that holds there
    /// exactly; otherwise `taken` where the stay condition holds in doubles
    /// (the guard and the stay condition meet only where no double lies);
    /// otherwise none, `x` unchanged. Returns the edge and whether `x`
    /// moved.
    pub(super) fn settle(
        &self,
        m: &ModeRec<Q, X>,
        x: &mut X,
        taken: Option<u32>,
        rk: &Rk4Scratch,
        ev: &mut Evaluator,
    ) -> (Option<u32>, bool) {
        let aut = self.aut;
        let Some(access) = aut.reals else {
            return (taken, false);
        };
        let mut reals = Vec::new();
        (access.get)(x, &mut reals);
        let exact_at = |e: u32, x: &X, reals: &[f64], ev: &mut Evaluator| {
            self.holds_exactly(&aut.edge_rec(e).expr, x, reals, ev)
                && self.holds_exactly(&m.stay_expr, x, reals, ev)
        };
        match taken {
            Some(e) if exact_at(e, x, &reals, ev) => return (taken, false),
            None if !rk.located => return (None, false),
            None => {
                // No edge, and the mode may stay: nothing to land.
                ev.next_round();
                if ev.eval(aut, &m.invariant_expr, x) && ev.eval(aut, &m.stay_expr, x) {
                    return (None, false);
                }
            }
            _ => {}
        }
        let bound = if rk.located && rk.bound.len() == reals.len() {
            rk.bound.clone()
        } else {
            super::super::landing::bounds(&reals, &reals)
        };
        let Some(stays) = disjuncts(&m.stay_expr, true) else {
            return (None, false);
        };
        // Exactly first; then, where the guard and the stay condition meet
        // only where no double lies exactly (a face `y + k x = 0` with a
        // decimal `k` of 16 digits), as the executor reads them, in doubles.
        for exact in [true, false] {
            for guards in m
                .out
                .iter()
                .filter_map(|&e| disjuncts(&aut.edge_rec(e).expr, true))
            {
                for (g, st) in guards
                    .iter()
                    .flat_map(|g| stays.iter().map(move |st| (g, st)))
                {
                    let literals: Vec<(u32, bool)> = g.iter().chain(st).copied().collect();
                    let mut linear = Vec::new();
                    let mut opaque_hold = true;
                    for &(atom, want) in &literals {
                        match &aut.atoms[atom as usize].sem {
                            AtomSem::Linear(c) => linear.push((c, want)),
                            AtomSem::Opaque(_) => {
                                ev.next_round();
                                opaque_hold &= ev.eval(aut, &Expr::Atom(atom), x) == want;
                            }
                        }
                    }
                    if !opaque_hold {
                        continue;
                    }
                    let Some(p) = super::super::landing::nearest_in(&linear, &reals, &bound, exact)
                    else {
                        continue;
                    };
                    (access.set)(x, &p);
                    let holds = |f: u32, ev: &mut Evaluator| {
                        if exact {
                            exact_at(f, x, &p, ev)
                        } else {
                            ev.next_round();
                            ev.eval(aut, &aut.edge_rec(f).expr, x) && ev.eval(aut, &m.stay_expr, x)
                        }
                    };
                    if let Some(&f) = m.out.iter().find(|&&f| holds(f, ev)) {
                        return (Some(f), true);
                    }
                    (access.set)(x, &reals);
                }
            }
        }
        // No landing within the bounds: the edge chosen in doubles where
        // the stay condition holds in doubles too (they meet where no
        // double lies: `x >= 99.99` against `x <= 99.99` meet at 9999/100
        // only), the model read in doubles, a rounding of the decimal one.
        if let Some(e) = taken {
            ev.next_round();
            if ev.eval(aut, &m.stay_expr, x) {
                return (Some(e), false);
            }
        }
        (None, false)
    }
}

/// Most conjunctions [`disjuncts`] writes a guard as.
const MAX_DISJUNCTS: usize = 64;

/// Conjunctions of literals (atom, wanted truth value), one per disjunct.
type Dnf = Vec<Vec<(u32, bool)>>;

/// `e` (or its negation, `want = false`) as a disjunction of conjunctions
/// of literals; `None` past [`MAX_DISJUNCTS`].
fn disjuncts(e: &Expr, want: bool) -> Option<Dnf> {
    let union = |mut a: Dnf, b: Dnf| {
        a.extend(b);
        (a.len() <= MAX_DISJUNCTS).then_some(a)
    };
    let cross = |a: Dnf, b: Dnf| {
        if a.len() * b.len() > MAX_DISJUNCTS {
            return None;
        }
        Some(
            a.iter()
                .flat_map(|x| {
                    b.iter().map(move |y| {
                        let mut c = x.clone();
                        c.extend_from_slice(y);
                        c
                    })
                })
                .collect(),
        )
    };
    match (e, want) {
        (Expr::True, true) | (Expr::False, false) => Some(vec![Vec::new()]),
        (Expr::True, false) | (Expr::False, true) => Some(Vec::new()),
        (Expr::Atom(i), w) => Some(vec![vec![(*i, w)]]),
        (Expr::Not(a), w) => disjuncts(a, !w),
        (Expr::And(a, b), true) => cross(disjuncts(a, true)?, disjuncts(b, true)?),
        (Expr::And(a, b), false) => union(disjuncts(a, false)?, disjuncts(b, false)?),
        (Expr::Or(a, b), true) => union(disjuncts(a, true)?, disjuncts(b, true)?),
        (Expr::Or(a, b), false) => cross(disjuncts(a, false)?, disjuncts(b, false)?),
        (Expr::Diff(a, b), true) => cross(disjuncts(a, true)?, disjuncts(b, false)?),
        (Expr::Diff(a, b), false) => union(disjuncts(a, false)?, disjuncts(b, true)?),
    }
}
