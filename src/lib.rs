//! # hybrid-robot
//!
//! Model, verify and simulate hybrid automata for robots.
//!
//! (Crate documentation is completed as the modules land; see README.md.)

#![deny(missing_docs)]

pub mod app;
pub mod arm;
pub mod automaton;
pub mod bend;
pub mod campaign;
pub mod controller;
pub mod figures;
pub mod fuzzing;
pub mod output;
pub mod scenario;
pub mod solver;
pub mod strategies;
pub mod urdf;
pub mod verify;
