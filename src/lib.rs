//! # hybrid-robot-cli
//!
//! The `hybrid-robot` command: its subcommands, their arguments (clap), the
//! progress bar (indicatif) and the mapping of verdicts to exit codes, on
//! top of the `hybrid-robot` library (the arm and its controller), the
//! `hybrid-automaton` core and `hybrid-analysis` (reachability).
//!
//! | module | what it is |
//! |---|---|
//! | [`app`] | what each subcommand does, as a function from its arguments to an [`app::Outcome`] |
//! | [`limit_cycle`] | `cycle`: periodic orbits of any model, their Floquet multipliers, continuation over a parameter |
//! | [`reachability`] | `reach`: the flowpipe analysis of `hybrid-analysis` on a model file or SpaceEx model, its report and figure |

#![deny(missing_docs)]

pub mod app;
pub mod limit_cycle;
pub mod reachability;
