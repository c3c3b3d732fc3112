//! The inputs and property checks of the fuzz targets in `fuzz/`,
//! kept in the library so that `cargo test` replays them:
//! `tests/random_paths.rs` runs [`check_random_path`] over seeded random
//! paths, and `tests/fuzz_regressions.rs` replays every input a fuzzer found.
//!
//! | fuzz target | input | check |
//! |---|---|---|
//! | `random_path` | [`PathCase`] | [`check_random_path`] |
//! | `scenario_file` | [`ScenarioCase`] | [`check_scenario_text`] |
//! | `guard_expr` | [`GuardCase`] | [`check_guards`] |
//!
//! The fuzz crate derives `arbitrary::Arbitrary` for its own mirror types and
//! converts them into these plain structs (so the library does not depend on
//! `arbitrary`). The `Debug` text of each input here is a Rust expression
//! that rebuilds it exactly (floats print with `{:?}`, which round-trips):
//! paste it into `tests/fuzz_regressions.rs` to replay a finding.
//!
//! Every check returns `Err` with a message naming the broken property; it
//! never panics on its own account, so a panic in a fuzz run is a panic of
//! the code under test.

mod guards;
mod paths;
mod scenarios;

pub use guards::*;
pub use paths::*;
pub use scenarios::*;
