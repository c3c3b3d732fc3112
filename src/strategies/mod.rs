//! Reusable `proptest` strategies, one file per module they generate inputs
//! for, shared by the unit tests, `tests/` and the verifier's concrete search.

pub mod arm;
pub mod automaton;
pub mod bend;
pub mod controller;
