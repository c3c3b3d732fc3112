//! The evaluation of atoms, memoised per round of guard reading.

use super::*;

/// The evaluation of atoms, memoised per round of guard reading.
pub(crate) struct Evaluator {
    pub(super) stamp: Vec<u32>,
    pub(super) value: Vec<bool>,
    pub(super) round: u32,
    pub(super) reals: Vec<f64>,
    pub(super) reals_round: u32,
    /// A linear atom that met a state with the wrong number of reals.
    pub(super) bad_dimension: Option<(usize, usize)>,
}

impl Evaluator {
    pub(crate) fn new(atoms: usize) -> Self {
        Evaluator {
            stamp: vec![0; atoms],
            value: vec![false; atoms],
            round: 1,
            reals: Vec::new(),
            reals_round: 0,
            bad_dimension: None,
        }
    }

    /// Forgets the memoised values (the state changed).
    pub(crate) fn next_round(&mut self) {
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.stamp.fill(0);
            self.reals_round = 0;
            self.round = 1;
        }
    }

    fn atom<Q, X>(&mut self, aut: &HybridAutomaton<Q, X>, i: u32, x: &X) -> bool {
        let i = i as usize;
        if self.stamp[i] == self.round {
            return self.value[i];
        }
        let v = match &aut.atoms[i].sem {
            AtomSem::Opaque(p) => p(x),
            AtomSem::Linear(c) => match aut.reals {
                Some(access) => {
                    if self.reals_round != self.round {
                        (access.get)(x, &mut self.reals);
                        self.reals_round = self.round;
                    }
                    if self.reals.len() == c.a.len() {
                        c.holds(&self.reals)
                    } else {
                        self.bad_dimension = Some((i, self.reals.len()));
                        false
                    }
                }
                None => false,
            },
        };
        self.stamp[i] = self.round;
        self.value[i] = v;
        v
    }

    pub(crate) fn eval<Q, X>(&mut self, aut: &HybridAutomaton<Q, X>, e: &Expr, x: &X) -> bool {
        e.eval(&mut |i| self.atom(aut, i, x))
    }
}

/// Equal values of a declared variable: exactly for integers, to a
/// relative 1e-9 for reals.
pub(super) fn same(kind: VarKind, a: f64, b: f64) -> bool {
    match kind {
        VarKind::Int => a == b,
        VarKind::Real => a == b || (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs())),
    }
}

pub(super) enum Choice {
    None,
    Edge(u32),
    Overlap(Vec<u32>),
}
