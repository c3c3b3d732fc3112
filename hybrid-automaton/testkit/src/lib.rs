//! Strategies for guards, valuations, linear constraints and expression
//! trees ([`expr`]): used by the
//! tests of [`hybrid_automaton::automaton`] and [`hybrid_automaton::verify`], and by the fuzz
//! target `guard_expr`; and [`spin`], a runner for the model checker.

pub mod models;
pub mod spin;

pub mod expr;

use hybrid_automaton::automaton::{Cmp, Guard, LinearConstraint};
use proptest::prelude::*;
use std::collections::BTreeMap;

/// The names `A0`, `A1`, … `A{n-1}`.
pub fn atom_names(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("A{i}")).collect()
}

/// Random guard expressions over `atoms` (which must not be empty), nested
/// at most `depth` levels of operators, with all five operators and both
/// constants.
pub fn guard_expr(atoms: Vec<String>, depth: u32) -> BoxedStrategy<Guard> {
    let leaf = prop_oneof![
        1 => Just(Guard::True),
        1 => Just(Guard::False),
        6 => proptest::sample::select(atoms).prop_map(Guard::Atom),
    ];
    leaf.prop_recursive(depth, 32, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(Guard::not),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| a.and(b)),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| a.or(b)),
            (inner.clone(), inner).prop_map(|(a, b)| a.minus(b)),
        ]
    })
    .boxed()
}

/// A truth value for each of `atoms`.
pub fn valuation(atoms: Vec<String>) -> impl Strategy<Value = BTreeMap<String, bool>> {
    proptest::collection::vec(any::<bool>(), atoms.len())
        .prop_map(move |bits| atoms.iter().cloned().zip(bits).collect())
}

/// Evaluates `g` under `v` (atoms missing from `v` are false): the
/// reference semantics the tests compare against.
pub fn eval_under(g: &Guard, v: &BTreeMap<String, bool>) -> bool {
    g.eval(&mut |a| v.get(a).copied().unwrap_or(false))
}

/// Every valuation of `atoms` (2^n of them; keep `n` small).
pub fn all_valuations(atoms: &[String]) -> Vec<BTreeMap<String, bool>> {
    let n = atoms.len().min(20);
    (0u32..(1 << n))
        .map(|mask| {
            atoms
                .iter()
                .take(n)
                .enumerate()
                .map(|(i, a)| (a.clone(), (mask >> i) & 1 == 1))
                .collect()
        })
        .collect()
}

/// Random text over the guard alphabet, mostly well-formed and sometimes
/// not: for the parser (which must never panic).
pub fn guard_text() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        Just("A".to_string()),
        Just("B_1".to_string()),
        Just("true".to_string()),
        Just("false".to_string()),
        Just("|".to_string()),
        Just("&".to_string()),
        Just("!".to_string()),
        Just("\\".to_string()),
        Just("(".to_string()),
        Just(")".to_string()),
        Just(" ".to_string()),
        "[ -~]".prop_map(|s| s),
        any::<char>().prop_map(|c| c.to_string()),
    ];
    proptest::collection::vec(token, 0..40).prop_map(|t| t.concat())
}

/// Any comparison.
pub fn cmp() -> impl Strategy<Value = Cmp> {
    prop_oneof![
        Just(Cmp::Le),
        Just(Cmp::Lt),
        Just(Cmp::Ge),
        Just(Cmp::Gt),
        Just(Cmp::Eq),
    ]
}

/// A linear constraint over `dim` reals with small integer coefficients
/// (not all zero) and bound, so that feasible regions are not thin.
/// `with_eq` allows [`Cmp::Eq`].
pub fn linear_constraint(dim: usize, with_eq: bool) -> impl Strategy<Value = LinearConstraint> {
    let cmp = if with_eq {
        cmp().boxed()
    } else {
        prop_oneof![Just(Cmp::Le), Just(Cmp::Lt), Just(Cmp::Ge), Just(Cmp::Gt)].boxed()
    };
    (
        proptest::collection::vec(-3i32..=3, dim.max(1)),
        cmp,
        -5i32..=5,
    )
        .prop_map(|(mut a, cmp, b)| {
            if a.iter().all(|&v| v == 0) {
                a[0] = 1;
            }
            LinearConstraint {
                a: a.into_iter().map(f64::from).collect(),
                cmp,
                b: f64::from(b),
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;

    #[test]
    fn guards_use_only_the_given_atoms() {
        let mut runner = TestRunner::deterministic();
        let atoms = atom_names(3);
        let s = guard_expr(atoms.clone(), 4);
        for _ in 0..50 {
            let g = s.new_tree(&mut runner).unwrap().current();
            assert!(g.atoms().iter().all(|a| atoms.contains(a)), "{g}");
        }
    }

    #[test]
    fn all_valuations_enumerates() {
        let v = all_valuations(&atom_names(3));
        assert_eq!(v.len(), 8);
        assert!(v.iter().all(|m| m.len() == 3));
    }
}
