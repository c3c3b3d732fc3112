//! What each subcommand of `hybrid-robot` does, behind a thin `main.rs`
//! (which only parses the command line and turns a [`Status`] or an error
//! into an exit code).
//!
//! # Seam
//!
//! The functions marked **SEAM** need the controller, the arm or the
//! verifier, which are written elsewhere; until they are wired in, each
//! returns [`AppError::NotYetImplemented`] naming what is missing. Everything
//! around them (argument checks, scenario loading, writing the run's files,
//! printing, exit status) is done here already.

use crate::controller::report::{RunReport, Summary};
use crate::output::{self, OutputError};
use crate::scenario::{Scenario, ScenarioError};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use thiserror::Error;

/// Why a command failed (the binary exits with 2 for all of them).
#[derive(Debug, Error)]
pub enum AppError {
    /// The scenario file is missing or wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The output files could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A command-line value is wrong.
    #[error("{0}")]
    BadInput(String),
    /// A part the command needs is not wired in yet.
    #[error("not yet implemented: {0}")]
    NotYetImplemented(&'static str),
}

/// How a command ended when it did not fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Done (`run`: ended in q5; `verify`: every check passed or is resolved).
    Ok,
    /// `verify` found a check that fails.
    VerifyFailed,
    /// `run` ended in q6: the path is infeasible.
    Infeasible,
    /// `run` stopped before a terminal mode (a budget, or any other
    /// termination cause that is not q5 or q6).
    Stopped,
}

/// What a command prints and how it ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outcome {
    /// Text for standard output.
    pub stdout: String,
    /// Text for standard error (e.g. the infeasibility reason with `--json`).
    pub stderr: Option<String>,
    /// How it ended.
    pub status: Status,
}

impl Outcome {
    fn ok(stdout: String) -> Outcome {
        Outcome {
            stdout,
            stderr: None,
            status: Status::Ok,
        }
    }
}

/// The arguments of `run`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Output directory (default `out/<scenario name>/`).
    pub out: Option<PathBuf>,
    /// Print `summary.json` instead of the human summary.
    pub json: bool,
}

/// The default output directory of a scenario: `out/<name>` (relative to
/// the working directory).
pub fn default_out_dir(scenario: &Scenario) -> PathBuf {
    Path::new("out").join(&scenario.name)
}

/// The exit status of a finished run: q5 is [`Status::Ok`], q6 is
/// [`Status::Infeasible`], anything else [`Status::Stopped`].
pub fn run_status(summary: &Summary) -> Status {
    match summary.final_mode.as_str() {
        "q5" => Status::Ok,
        "q6" => Status::Infeasible,
        _ => Status::Stopped,
    }
}

/// `run`: load the scenario, run it, write its files, summarise. Nothing is
/// written unless the run finished (see [`output::write_run`] for how a
/// failed write is undone).
pub fn run(args: &RunArgs) -> Result<Outcome, AppError> {
    run_with(args, run_scenario)
}

/// [`run`] with another runner in place of [`run_scenario`] (for tests, and
/// for running a scenario with a controller other than the default).
pub fn run_with(
    args: &RunArgs,
    runner: impl FnOnce(&Scenario) -> Result<RunReport, AppError>,
) -> Result<Outcome, AppError> {
    let scenario = Scenario::load(&args.scenario)?;
    let report = runner(&scenario)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out_dir(&scenario));
    let written = output::write_run(&dir, &report)?;
    let status = run_status(&report.summary);
    let (stdout, stderr) = if args.json {
        let json = output::summary_json(&report.summary)?;
        let reason = (status == Status::Infeasible).then(|| infeasible_line(&report.summary));
        (String::from_utf8_lossy(&json).into_owned(), reason)
    } else {
        (output::human_summary(&report.summary, Some(&written)), None)
    };
    Ok(Outcome {
        stdout,
        stderr,
        status,
    })
}

fn infeasible_line(s: &Summary) -> String {
    let target = s
        .infeasible_target
        .map(|t| format!("target {t}"))
        .unwrap_or_else(|| "a target".into());
    let reason = s.infeasible_reason.as_deref().unwrap_or("no reason given");
    format!("path infeasible at {target}: {reason}\n")
}

/// **SEAM** — runs the kinematic-free controller on a scenario.
///
/// To wire in: `let params = scenario.controller_with(&ControllerParams::default())?;`
/// then its `validate()` (wrap a message with
/// `scenario.source.invalid("controller.<field>", msg)`); the same with
/// `scenario.arm_with(&ArmConfig::default())`; the camera
/// (`scenario.camera`), payload, budget and `scenario.targets`; run and
/// return the controller's [`RunReport`].
pub fn run_scenario(scenario: &Scenario) -> Result<RunReport, AppError> {
    let _ = scenario;
    Err(AppError::NotYetImplemented(
        "`run` needs the kinematic-free controller (issue 4)",
    ))
}

/// **SEAM** — `verify`: the verifier's report on the kinematic-free
/// automaton; [`Status::VerifyFailed`] when a check fails.
pub fn verify(json: bool) -> Result<Outcome, AppError> {
    let _ = json;
    Err(AppError::NotYetImplemented(
        "`verify` needs the kinematic-free automaton and the verifier (issues 2 and 4)",
    ))
}

/// One slice of a campaign: the `index`-th (1-based) of `count` disjoint
/// slices of the same seeded path set (written `K/N` on the command line).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, `1..=count`.
    pub index: u64,
    /// How many slices.
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 1, count: 1 }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard: write K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The path indices (0-based, of `0..paths`) in this slice: contiguous,
    /// disjoint across the `count` slices, together covering every path, and
    /// differing in size by at most one.
    pub fn range(&self, paths: u64) -> Range<u64> {
        let slice =
            |k: u64| -> u64 { ((paths as u128 * k as u128) / self.count.max(1) as u128) as u64 };
        slice(self.index - 1)..slice(self.index.min(self.count))
    }
}

/// The arguments of `campaign`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CampaignArgs {
    /// Number of random paths (the whole set, before sharding).
    pub paths: u64,
    /// Targets per path.
    pub targets: usize,
    /// Seed of the path set.
    pub seed: u64,
    /// Worker threads (`None`: one per core).
    pub jobs: Option<usize>,
    /// Which slice of the path set to run.
    pub shard: Shard,
    /// Print the JSON report instead of the text one.
    pub json: bool,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// **SEAM** — `campaign`: random paths run in parallel, with their report.
pub fn campaign(args: &CampaignArgs) -> Result<Outcome, AppError> {
    if args.paths == 0 {
        return Err(AppError::BadInput("--paths must be at least 1".into()));
    }
    if args.targets == 0 {
        return Err(AppError::BadInput("--targets must be at least 1".into()));
    }
    if args.jobs == Some(0) {
        return Err(AppError::BadInput("--jobs must be at least 1".into()));
    }
    Err(AppError::NotYetImplemented(
        "`campaign` needs the kinematic-free controller (issue 4)",
    ))
}

/// **SEAM** — `campaign merge`: combines sharded JSON reports into the one
/// an unsharded run would give.
pub fn campaign_merge(files: &[PathBuf], json: bool) -> Result<Outcome, AppError> {
    let _ = json;
    if files.is_empty() {
        return Err(AppError::BadInput(
            "campaign merge needs at least one report".into(),
        ));
    }
    Err(AppError::NotYetImplemented(
        "`campaign merge` needs the campaign report format",
    ))
}

/// The formats of `export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ExportFormat {
    /// Graphviz DOT.
    #[default]
    Dot,
    /// A Mermaid state diagram.
    Mermaid,
    /// JSON.
    Json,
}

/// **SEAM** — `export`: the kinematic-free automaton in `format`.
pub fn export(format: ExportFormat) -> Result<Outcome, AppError> {
    let _ = format;
    Err(AppError::NotYetImplemented(
        "`export` needs the kinematic-free automaton (issue 4)",
    ))
}

/// **SEAM** — `info`: the default arm and controller.
pub fn info(json: bool) -> Result<Outcome, AppError> {
    let _ = json;
    Err(AppError::NotYetImplemented(
        "`info` needs the default arm and controller (issues 3 and 4)",
    ))
}

/// Parses `T1,T2,T3,T4` (radians) for `fk --joints`.
pub fn parse_joints(s: &str) -> Result<[f64; 4], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        return Err(format!(
            "expected four joint values T1,T2,T3,T4 in radians, got {} in `{s}`",
            parts.len()
        ));
    }
    let mut out = [0.0; 4];
    for (i, (slot, p)) in out.iter_mut().zip(&parts).enumerate() {
        let v: f64 = p
            .parse()
            .map_err(|_| format!("joint {}: `{p}` is not a number", i + 1))?;
        if !v.is_finite() {
            return Err(format!("joint {}: must be a finite number, got {p}", i + 1));
        }
        *slot = v;
    }
    Ok(out)
}

/// **SEAM** — `fk`: r0, r3, r4 and the end effector of the default arm at
/// `joints` (rad), world mm.
pub fn fk(joints: [f64; 4], json: bool) -> Result<Outcome, AppError> {
    let _ = (joints, json);
    Err(AppError::NotYetImplemented(
        "`fk` needs the default arm (issue 3)",
    ))
}

/// **SEAM** — the default arm as a URDF document.
pub fn urdf_document() -> Result<String, AppError> {
    Err(AppError::NotYetImplemented(
        "`urdf` needs the default arm (issue 3)",
    ))
}

/// `urdf`: prints the document, or writes it to `out` (all or nothing).
pub fn urdf(out: Option<&Path>) -> Result<Outcome, AppError> {
    let doc = urdf_document()?;
    match out {
        None => Ok(Outcome::ok(doc)),
        Some(file) => {
            let name = file.file_name().and_then(|n| n.to_str()).ok_or_else(|| {
                AppError::BadInput(format!("--out {}: not a file name", file.display()))
            })?;
            let dir = file
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            output::write_files(dir, &[(name, doc.as_bytes())])?;
            Ok(Outcome::ok(format!("wrote {}\n", file.display())))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_path_set() {
        for paths in [0u64, 1, 7, 100, 1001] {
            for count in 1..=9u64 {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard { index, count }.range(paths);
                    assert_eq!(r.start, next, "contiguous and disjoint");
                    let len = r.end - r.start;
                    assert!(len == paths / count || len == paths / count + 1);
                    next = r.end;
                }
                assert_eq!(next, paths, "covers every path");
            }
        }
    }

    #[test]
    fn shard_syntax() {
        assert_eq!("2/8".parse::<Shard>(), Ok(Shard { index: 2, count: 8 }));
        assert_eq!(Shard { index: 3, count: 4 }.to_string(), "3/4");
        for bad in ["0/4", "5/4", "1/0", "1", "a/b", "-1/4", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn joints_syntax() {
        assert_eq!(parse_joints("0, -1.5,2,3e-1"), Ok([0.0, -1.5, 2.0, 0.3]));
        assert!(parse_joints("1,2,3").unwrap_err().contains("four"));
        assert!(parse_joints("1,2,x,4").unwrap_err().contains("joint 3"));
        assert!(parse_joints("1,2,nan,4").unwrap_err().contains("finite"));
        assert!(parse_joints("1,2,3,inf").is_err());
    }
}
