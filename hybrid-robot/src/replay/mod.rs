//! Watching a run: `replay.html`, a self-contained 3-D page, and
//! `run.mcap`, a log for Foxglove.
//!
//! | module | what it does |
//! |---|---|
//! | [`scene`] | the arm at every step, rebuilt from the trace's joints and the bends (link shapes are not in the trace) |
//! | [`pack`] | the page's data block: quantised positions and typed columns in base64 |
//! | `page` | the HTML page, with three.js inlined (feature `html-replay`) |
//! | [`mcap_log`] | the MCAP log with Foxglove's JSON schemas |
//!
//! The page inlines the vendored three.js (about 1.2 MB of JavaScript), so
//! it is behind the cargo feature `html-replay`, off by default: a library
//! user who only runs the controller does not carry it. The `hybrid-robot`
//! command turns it on by default.
//!
//! ```
//! use hybrid_robot::replay::Scene;
//! use hybrid_robot::{RunConfig, run};
//! use nalgebra::Vector3;
//!
//! let cfg = RunConfig::new("two", vec![Vector3::new(-540.0, 200.0, 380.0), Vector3::new(-540.0, 220.0, 380.0)]);
//! let out = run(&cfg).unwrap();
//! let scene = Scene::from_run(&cfg, &out.report).unwrap();
//! assert_eq!(scene.steps.len(), out.report.trace.steps.len());
//! assert!(scene.fidelity.exact(), "{:?}", scene.fidelity);
//! #[cfg(feature = "html-replay")]
//! {
//!     let html = hybrid_robot::replay::render_page(&scene);
//!     assert!(html.contains("id=\"replay-data\""));
//! }
//! ```

pub mod mcap_log;
pub mod pack;
#[cfg(feature = "html-replay")]
pub mod page;
pub mod scene;

pub use mcap_log::{RUN_MCAP, render_mcap};
#[cfg(feature = "html-replay")]
pub use page::{REPLAY_HTML, render_page};
pub use scene::{Fidelity, Scene, SceneBend, SceneStep};

use crate::arm::ArmError;
use crate::controller::RunConfig;
use crate::controller::report::RunReport;

/// Building a replay failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The run's arm configuration is refused.
    #[error("replay: {0}")]
    Arm(#[from] ArmError),
    /// A step of the trace has a joint value that is not finite.
    #[error("replay: step {step} of the trace has a joint value that is not finite")]
    Joints {
        /// The step, 0-based.
        step: usize,
    },
    /// The MCAP writer failed (or a message could not be serialised).
    #[error("cannot write run.mcap: {message}")]
    Mcap {
        /// What the writer said.
        message: String,
    },
}

/// The replay files of a run, rendered in memory: `replay.html` (with the
/// feature `html-replay`), and `run.mcap` when `mcap` is set.
pub fn render_files(
    cfg: &RunConfig,
    report: &RunReport,
    mcap: bool,
) -> Result<Vec<(&'static str, Vec<u8>)>, ReplayError> {
    let scene = Scene::from_run(cfg, report)?;
    #[cfg_attr(not(feature = "html-replay"), allow(unused_mut))]
    let mut files = Vec::new();
    #[cfg(feature = "html-replay")]
    files.push((REPLAY_HTML, render_page(&scene).into_bytes()));
    if mcap {
        files.push((RUN_MCAP, render_mcap(&scene, report)?));
    }
    Ok(files)
}
