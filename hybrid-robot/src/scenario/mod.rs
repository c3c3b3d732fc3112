//! Scenario files: the path to track and the run's settings, in TOML.
//!
//! A scenario names a path `P_tar = {x_tar1, ..., x_tarM}` (section II of the
//! paper) in the world frame, in millimetres, plus optional overrides of the
//! controller and the arm, camera noise, a payload and a budget:
//!
//! ```toml
//! name = "type2-long-line"          # optional; defaults to the file stem
//!
//! [path]                            # either `targets` ...
//! targets = [[-100, 200, 300], [-120, 220, 305]]
//!
//! # ... or one or more generators, concatenated in the order written:
//! # [[path.generator]]
//! # shape = "line"                  # line | square | circle | figure8
//! # from = [-100, 200, 300]
//! # to = [-500, 600, 400]
//! # points = 20
//!
//! [controller]                      # overrides of the controller's defaults
//! r_th = 1.5
//!
//! [arm]                             # overrides of `spec/arm.toml`
//!
//! [camera]
//! noise_sigma_mm = 0.0
//! seed = 0
//!
//! [payload]                         # for the sag experiments
//! kg = 2.0
//! from_target = 5                   # 1-based; the payload is applied from this target on
//!
//! [budget]
//! max_steps = 100000
//! max_jumps = 10000
//! ```
//!
//! # Generators
//!
//! Every closed shape lies in the plane through `centre` with normal
//! `normal`. Its in-plane axes `(u, v)` are fixed by the normal alone, so a
//! file means the same thing everywhere: `e` is the world axis least aligned
//! with the normal (the first of x, y, z on a tie), `u` is `e` made orthogonal
//! to the normal and normalised, and `v = n x u` (so `u x v = n`, and a
//! counter-clockwise turn is seen from the tip of the normal). For a normal
//! along world x (the y-z plane) `u` is world y and `v` is world z; for a normal
//! along z, `u = x` and `v = y`.
//!
//! `points` is the number of distinct targets; they are spread evenly by arc
//! length. A closed shape does not repeat its first point at the end unless
//! `closed = true`, which appends it once more (`points + 1` targets).
//!
//! - `line`: `from` to `to`, both included, `points >= 2` evenly spaced.
//! - `square`: side `size`; starts at the corner `centre - size/2 (u + v)` and
//!   runs along `+u`, then `+v`, `-u`, `-v` (counter-clockwise). Corners are
//!   targets when `points` is a multiple of 4.
//! - `circle`: diameter `size`; starts at `centre + size/2 u`, counter-clockwise.
//! - `figure8`: two loops of diameter `size` that touch at `centre` (the
//!   crossing point), their centres at `centre +- size/2 u`. It starts at the
//!   crossing heading `-v`, runs the `+u` loop counter-clockwise, then the `-u`
//!   loop clockwise (a smooth curve). With an even `points` the crossing is
//!   also the middle target.
//!
//! # Errors
//!
//! Everything that can be wrong in a file is one [`ScenarioError`] whose
//! message names the file, the field and, when it can be found, the line:
//! `spec/x.toml:12: path.generator[1].size: must be positive, got -3`.
//! Indices in field paths are 1-based, as the paper numbers its targets.
//! Non-finite numbers (TOML accepts `nan` and `inf`) are rejected anywhere in
//! the file, the override tables included.

mod convert;
mod error;
mod file;
mod generator;
mod overrides;
mod source;

pub use convert::arm_error_field;
pub use error::{Location, ScenarioError};
pub use file::{
    BudgetSettings, CameraSettings, LengthChange, PathSpec, PayloadSettings, Reported,
    ReportedBend, Scenario,
};
pub use generator::{ClosedShape, Generator, plane_axes};
pub use overrides::apply_overrides;
pub use source::Source;

/// The most targets a scenario may produce (a guard against a typo such as
/// `points = 100000000` eating the machine's memory).
pub const MAX_TARGETS: usize = 1_000_000;
