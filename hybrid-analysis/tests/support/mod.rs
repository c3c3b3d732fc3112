#![allow(dead_code)] // shared by several test crates, each using a part
//! Checks shared by the reachability tests: a simulated run must stay in
//! the computed sets and its jumps among the computed jumps.

use hybrid_analysis::reach::import::{self, Imported};
use hybrid_analysis::reach::{AffineModel, ReachReport, Trajectory};
use hybrid_automaton::system::Model;
use std::path::PathBuf;

/// Every SpaceEx model of the repository (`spec/sx/*.xml` with the `.cfg`
/// of the same name), imported as an affine model, with its file stem.
pub fn spec_sx_models() -> Vec<Imported> {
    spec_sx_files()
        .into_iter()
        .map(|(xml, cfg)| {
            let sx = Model::load(&xml, cfg.as_deref(), None).unwrap_or_else(|e| panic!("{e}"));
            import::from_sx(&xml.display().to_string(), &sx).unwrap_or_else(|e| panic!("{e}"))
        })
        .collect()
}

/// Every affine model file of the repository (`spec/*.toml` and
/// `spec/examples/*.toml` with a `[model]` table whose flows, guards and
/// resets are affine), imported, with the names of those left out as not
/// affine.
pub fn spec_model_files() -> (Vec<Imported>, Vec<String>) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../spec");
    let mut files: Vec<PathBuf> = ["", "examples"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap())
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter(|p| {
            hybrid_automaton::model_file::is_model_file(&std::fs::read_to_string(p).unwrap())
        })
        .collect();
    files.sort();
    let (mut affine, mut not) = (Vec::new(), Vec::new());
    for f in files {
        let m = hybrid_automaton::model_file::load(&f, &[]).unwrap_or_else(|e| panic!("{e}"));
        match import::from_sx(&f.display().to_string(), &m) {
            Ok(im) => affine.push(im),
            Err(_) => not.push(f.file_name().unwrap().to_string_lossy().into_owned()),
        }
    }
    (affine, not)
}

/// `(xml, cfg)` of every SpaceEx model in `spec/sx/`, sorted.
pub fn spec_sx_files() -> Vec<(PathBuf, Option<PathBuf>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../spec/sx");
    let mut out: Vec<(PathBuf, Option<PathBuf>)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .map(|p| {
            let cfg = p.with_extension("cfg");
            let cfg = cfg.exists().then_some(cfg);
            (p, cfg)
        })
        .collect();
    out.sort();
    assert!(out.len() >= 4, "spec/sx has the SX models: {out:?}");
    out
}

/// Relative tolerance of the membership tests (RK4 and event location
/// errors are far below it at the steps the tests use).
pub const TOL: f64 = 1e-6;

/// States of a run checked against the sets: this many, evenly spread,
/// plus those just before and after every jump.
pub const SAMPLES: usize = 30;

/// The time from which `run` may be covered only by sets explored for an
/// earlier entry: that of its first jump that some computed jump covers
/// only as a set contained in one explored before (the analysis does not
/// explore it again, so the states after it are in the sets of the
/// explored one at earlier times). `+∞` when there is none.
pub fn contained_from(report: &ReachReport, run: &Trajectory) -> f64 {
    run.jumps
        .iter()
        .find(|j| {
            let covering: Vec<_> = report.jumps.iter().filter(|r| r.covers(j, TOL)).collect();
            !covering.is_empty() && covering.iter().all(|r| r.contained_in.is_some())
        })
        .map_or(f64::INFINITY, |j| j.t)
}

/// `Err` with the first sampled state or jump of `run` that the report
/// misses. A state is covered by a set of its mode at its time; after the
/// run entered a set the analysis found inside one explored before
/// ([`contained_from`]), by a set of its mode at its time or earlier.
pub fn check_run(
    model: &AffineModel,
    report: &ReachReport,
    run: &Trajectory,
) -> Result<(), String> {
    let len = run.points.len();
    let mut picks: Vec<usize> = (0..SAMPLES)
        .map(|i| i * (len - 1) / (SAMPLES - 1).max(1))
        .collect();
    for (i, w) in run.points.windows(2).enumerate() {
        if w[0].mode != w[1].mode || w[0].t == w[1].t {
            picks.extend([i, i + 1]);
        }
    }
    picks.sort_unstable();
    picks.dedup();
    let shifted = contained_from(report, run);
    for p in picks.into_iter().map(|i| &run.points[i]) {
        let found = report.segments.iter().any(|s| {
            s.mode == p.mode
                && p.t >= s.t_lo - 1e-9 * (1.0 + s.t_lo.abs())
                && (p.t <= s.t_hi + 1e-9 * (1.0 + s.t_hi.abs()) || p.t >= shifted)
                && s.may_contain(&p.x, TOL)
        });
        if !found {
            let near: Vec<String> = report
                .segments
                .iter()
                .filter(|s| s.mode == p.mode && p.t >= s.t_lo - 1e-9 && p.t <= s.t_hi + 1e-9)
                .map(|s| format!("[{:.4}, {:.4}] lo {:?} hi {:?}", s.t_lo, s.t_hi, s.lo, s.hi))
                .take(3)
                .collect();
            return Err(format!(
                "{}: state at t = {} in mode {:?}, x = {:?}, is in no computed set (segments of that mode and time: {near:?})",
                model.name(),
                p.t,
                model.mode(p.mode).name,
                p.x
            ));
        }
    }
    for j in &run.jumps {
        let covered = |r: &hybrid_analysis::reach::JumpRecord| {
            r.covers(j, TOL)
                || (j.t > shifted
                    && j.t >= r.t_lo
                    && r.covers(
                        &hybrid_analysis::reach::SimJump {
                            t: r.t_lo,
                            ..j.clone()
                        },
                        TOL,
                    ))
        };
        if !report.jumps.iter().any(covered) {
            let same: Vec<String> = report
                .jumps
                .iter()
                .filter(|r| r.edge == j.edge)
                .map(|r| {
                    format!(
                        "[{:.4}, {:.4}] pre {:?}..{:?}",
                        r.t_lo, r.t_hi, r.pre_lo, r.pre_hi
                    )
                })
                .take(4)
                .collect();
            return Err(format!(
                "{}: jump by edge {:?} at t = {} from {:?} to {:?} is not among the computed jumps (same edge: {same:?})",
                model.name(),
                model.edge(j.edge).label,
                j.t,
                j.before,
                j.after
            ));
        }
    }
    Ok(())
}
