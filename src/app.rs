//! What each subcommand of `hybrid-robot` does, behind a thin `main.rs`
//! (which only parses the command line and turns a [`Status`] or an error
//! into an exit code).
//!
//! Every function here returns what to print and how the command ended
//! ([`Outcome`]), or an [`AppError`] for bad input (exit 2); nothing here
//! exits the process, so the commands can be driven from tests.

use hybrid_automaton::verify::smtlib;
use hybrid_robot::arm::{ArmConfig, ArmError, DeformableArm};
use hybrid_robot::campaign::{self, CampaignError, CampaignReport, CampaignSettings, PathKind};
use hybrid_robot::controller::report::{BendRecord, RunReport, Summary};
use hybrid_robot::controller::{
    self, ControllerError, ControllerMode, ControllerParams, ModelSpec, RunConfig,
};
use hybrid_robot::output::{self, OutputError};
use hybrid_robot::replay::{self, ReplayError};
use hybrid_robot::scenario::{Scenario, ScenarioError};
use hybrid_robot::verify::{self, Proptest, VerifyOptions};
use nalgebra::{Vector3, Vector4};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

pub use hybrid_robot::campaign::Shard;

/// Why a command failed (the binary exits with 2 for all of them).
#[derive(Debug, Error)]
pub enum AppError {
    /// The scenario file is missing or wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The output files could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A command-line value is wrong, or an input file other than a scenario.
    #[error("{0}")]
    BadInput(String),
    /// The controller refused its input or could not be built.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// A campaign's settings or the reports to merge are wrong.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// The arm refused its configuration.
    #[error("arm: {0}")]
    Arm(#[from] ArmError),
    /// An SX model or its `.cfg` is wrong (file:line:column: element: what).
    #[error(transparent)]
    Sx(#[from] hybrid_automaton::sx::SxError),
    /// The replay page or the MCAP log could not be built.
    #[error(transparent)]
    Replay(#[from] ReplayError),
}

/// How a command ended when it did not fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Done (`run`: ended in q5; `verify`: every check is proved).
    Ok,
    /// `verify` found a check that fails (`reach`: a run enters the
    /// forbidden set).
    VerifyFailed,
    /// `verify`: no check fails, but some check is unverified (`reach`: the
    /// verdict is unknown).
    VerifyUnverified,
    /// `run` ended in q6: the path is infeasible.
    Infeasible,
    /// `run` stopped before a terminal mode (a budget, or any other
    /// termination cause that is not q5 or q6).
    Stopped,
    /// `reach`: safe only up to a bound of the analysis's own (the jump
    /// bound, the segment cap, a default horizon), which it names.
    ReachBounded,
}

impl Status {
    /// The verifier's standing as a status: proved is [`Status::Ok`].
    pub fn of_standing(standing: verify::Standing) -> Status {
        match standing {
            verify::Standing::Proved => Status::Ok,
            verify::Standing::Failed => Status::VerifyFailed,
            verify::Standing::Unverified => Status::VerifyUnverified,
        }
    }

    /// The command's exit code (the table of `hybrid-robot --help`; 2 is
    /// every error, which has no status).
    pub fn exit_code(self) -> u8 {
        match self {
            Status::Ok => 0,
            Status::VerifyFailed => 1,
            Status::VerifyUnverified => 5,
            Status::Infeasible => 3,
            Status::Stopped => 4,
            Status::ReachBounded => 6,
        }
    }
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

// ------------------------------------------------------------------ run

/// The arguments of `run`.
// The field docs are the command's `--help` text (plain, not Markdown).
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(Debug, Clone, PartialEq, Eq, clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML), e.g. spec/scenarios/type2-long-line.toml.
    pub scenario: PathBuf,
    /// Output directory [default: out/<scenario name>/].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print summary.json instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// Run this controller (paper, paper-bounded, default or oracle) instead of the
    /// scenario's `[controller] mode`.
    #[arg(long, value_name = "C", value_parser = parse_controller)]
    pub controller: Option<ControllerMode>,
    /// Override a setting of the scenario's [controller] or [arm] table
    /// (`--set controller.probe_rad=0.001`, `--set
    /// 'arm.tool_offset_mm=[0, 0, 30]'`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_setting)]
    pub set: Vec<(String, String)>,
    /// Also write run.mcap: the run as an MCAP log with Foxglove's JSON
    /// schemas (open it in Foxglove).
    #[arg(long)]
    pub mcap: bool,
    /// Run with the executor's monitor on, in release builds too: at
    /// most one edge enabled at the highest priority, variants
    /// decreasing, the declared updates of the counters matching the
    /// state at every jump (a violation stops the run and is named).
    #[arg(long)]
    pub monitor: bool,
}

/// The default output directory of a scenario: `out/<name>` (relative to
/// the working directory).
pub fn default_out_dir(scenario: &Scenario) -> PathBuf {
    Path::new("out").join(&scenario.name)
}

/// The exit status of a finished run: q5 is [`Status::Ok`], q6 is
/// [`Status::Infeasible`], anything else [`Status::Stopped`].
pub fn run_status(summary: &Summary) -> Status {
    match summary.final_mode {
        controller::KfMode::Q5 => Status::Ok,
        controller::KfMode::Q6 => Status::Infeasible,
        _ => Status::Stopped,
    }
}

/// `run`: load the scenario, run it, write its files, summarise. Nothing is
/// written unless the run finished (see [`output::write_run`] for how a
/// failed write is undone).
pub fn run(args: &RunArgs) -> Result<Outcome, AppError> {
    run_with(args, |s| {
        run_scenario_monitored(s, args.controller, args.monitor)
    })
}

/// [`run`] with another runner in place of [`run_scenario`] (for tests, and
/// for running a scenario with a controller other than the default).
pub fn run_with(
    args: &RunArgs,
    runner: impl FnOnce(&Scenario) -> Result<RunReport, AppError>,
) -> Result<Outcome, AppError> {
    let mut scenario = Scenario::load(&args.scenario)?;
    for (key, value) in &args.set {
        scenario.set(key, value)?;
    }
    let report = runner(&scenario)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out_dir(&scenario));
    let mut files = output::render_run(&report)?;
    files.extend(replay::render_files(
        &scenario.run_config()?,
        &report,
        args.mcap,
    )?);
    let written = write_all(&dir, &files)?;
    Ok(run_outcome(&report.summary, Some(&written), args.json)?)
}

/// Writes rendered files into `dir`, all or nothing.
fn write_all(
    dir: &Path,
    files: &[(&'static str, Vec<u8>)],
) -> Result<output::Written, OutputError> {
    let borrowed: Vec<(&str, &[u8])> = files.iter().map(|(n, c)| (*n, c.as_slice())).collect();
    output::write_files(dir, &borrowed)
}

/// What `run` prints for a finished run, and its status: the human summary
/// (which names the infeasible target and why), or `summary.json` with the
/// infeasibility reason on standard error.
fn run_outcome(
    summary: &Summary,
    written: Option<&output::Written>,
    json: bool,
) -> Result<Outcome, OutputError> {
    let status = run_status(summary);
    let (stdout, stderr) = if json {
        let json = output::summary_json(summary)?;
        let reason = (status == Status::Infeasible).then(|| infeasible_line(summary));
        (String::from_utf8_lossy(&json).into_owned(), reason)
    } else {
        (output::human_summary(summary, written), None)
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

/// Runs the kinematic-free controller on a scenario
/// ([`Scenario::run_config`], then [`controller::run`]) and returns its
/// report with the full trace.
pub fn run_scenario(scenario: &Scenario) -> Result<RunReport, AppError> {
    run_scenario_as(scenario, None)
}

/// [`run_scenario`] with `mode`, when given, as the controller in place of
/// the scenario's `[controller] mode`.
pub fn run_scenario_as(
    scenario: &Scenario,
    mode: Option<ControllerMode>,
) -> Result<RunReport, AppError> {
    run_scenario_monitored(scenario, mode, false)
}

/// [`run_scenario_as`], with the executor's monitor on when `monitor` is
/// set (in release builds too; debug builds have it on anyway).
pub fn run_scenario_monitored(
    scenario: &Scenario,
    mode: Option<ControllerMode>,
    monitor: bool,
) -> Result<RunReport, AppError> {
    let mut cfg = scenario.run_config()?;
    if let Some(mode) = mode {
        cfg.params.mode = mode;
    }
    if monitor {
        cfg.monitor = Some(true);
    }
    Ok(controller::run(&cfg)?.report)
}

/// `sensitivity`: the scenario run once as written and once per value of
/// each setting in `vary` (`controller.probe_rad` with `0.001`, `0.02`),
/// every other setting as the scenario has it; one row per run with how it
/// ended (a terminal mode, or the budget that stopped it and where, as the
/// campaign counts ends), the targets reached, its control periods and its
/// bends, as a Markdown table.
///
/// # Errors
///
/// The scenario does not load, a setting is not one of its tables' keys or
/// its value does not fit ([`AppError::BadInput`], exit 2), before any run
/// is printed.
pub fn sensitivity(
    scenario: &Path,
    controller: Option<ControllerMode>,
    vary: &[(String, Vec<String>)],
) -> Result<Outcome, AppError> {
    let base = Scenario::load(scenario)?;
    let mut runs: Vec<(String, String, Scenario)> = vec![("-".into(), "-".into(), base.clone())];
    for (key, values) in vary {
        for value in values {
            let mut s = base.clone();
            s.set(key, value)?;
            // Checked now, so that a bad setting stops before any run.
            s.run_config()?;
            runs.push((key.clone(), value.clone(), s));
        }
    }
    let mut out = String::new();
    let mode = controller.map_or_else(|| "the scenario's".to_string(), |c| format!("`{c}`"));
    out.push_str(&format!(
        "sensitivity of `{}`, controller {mode}: the first row as the scenario is written, \
         each other with one setting changed\n\n",
        base.name
    ));
    out.push_str(
        "| setting | value | end | targets reached | control periods | bends (target, cause) |\n",
    );
    out.push_str("|---|---|---|---|---|---|\n");
    for (key, value, s) in &runs {
        let mut cfg = s.run_config()?;
        if let Some(mode) = controller {
            cfg.params.mode = mode;
        }
        let run = controller::run(&cfg)?;
        let end = hybrid_robot::campaign::RunEnd::of(&run);
        let m = &run.report.summary;
        // Each bend as `target cause`, repeats of one counted: `1 Q2, 1 Q1 x2`.
        let made: Vec<_> = BendRecord::made(&m.bends).collect();
        let bends = if made.is_empty() {
            "none".to_string()
        } else {
            let list = hybrid_robot::output::counted_runs(
                made.iter().map(|b| format!("{} {:?}", b.target, b.cause)),
            );
            format!("{}: {list}", made.len())
        };
        out.push_str(&format!(
            "| {key} | {value} | {end} | {} of {} | {} | {bends} |\n",
            m.targets_reached, m.targets_total, m.control_periods
        ));
    }
    Ok(Outcome::ok(out))
}

/// `bends`: the scenario run by each of `controllers`, one Markdown row per
/// source with how the run ended, its control periods and every bend
/// (target, cause, link 1's length before and after), the first row what
/// the scenario's `[reported]` section says the publication saw; then, per
/// controller, which of the reported bend targets it bends at.
///
/// # Errors
///
/// The scenario does not load or has no `[reported]` section
/// ([`AppError::BadInput`], exit 2), before any run is printed.
pub fn bends(scenario: &Path, controllers: &[ControllerMode]) -> Result<Outcome, AppError> {
    use hybrid_robot::scenario::LengthChange;
    let s = Scenario::load(scenario)?;
    let Some(reported) = s.reported.clone() else {
        return Err(AppError::BadInput(format!(
            "{}: reported: the scenario has no `[reported]` section to compare with",
            scenario.display()
        )));
    };
    let cfg = s.run_config()?;
    let mut out = format!(
        "bends of `{}`: {} against each controller (L1 in mm; a change under {} mm counts as none)\n\n",
        s.name,
        reported.source,
        LengthChange::SAME_MM
    );
    out.push_str(
        "| source | end | targets reached | control periods | bends: target (cause, L1) |\n",
    );
    out.push_str("|---|---|---|---|---|\n");
    let listed: Vec<String> = reported
        .bends
        .iter()
        .map(|b| format!("{} ({:?}, {})", b.target, b.cause, b.l1.word()))
        .collect();
    out.push_str(&format!(
        "| {} | {} | not given | not given | {}: {} |\n",
        reported.source,
        reported
            .end
            .map_or_else(|| "not given".to_string(), |q| q.to_string()),
        reported.bends.len(),
        listed.join(", ")
    ));
    let wanted: Vec<usize> = {
        let mut t: Vec<usize> = reported.bends.iter().map(|b| b.target).collect();
        t.dedup();
        t
    };
    let mut hits = Vec::new();
    for &mode in controllers {
        let mut c = cfg.clone();
        c.params.mode = mode;
        let run = controller::run(&c)?;
        let end = hybrid_robot::campaign::RunEnd::of(&run);
        let m = &run.report.summary;
        // Consecutive bends alike (target, cause, length change) counted once
        // with `xN`; a visit of q3 that left link 1 as it was is listed as
        // not bent and not counted.
        let list = hybrid_robot::output::counted_runs(m.bends.iter().map(|b| {
            if !b.made {
                return format!(
                    "{} ({:?}, {:.1}, not bent)",
                    b.target, b.cause, b.l1_before_mm
                );
            }
            match LengthChange::of(b.l1_before_mm, b.l1_after_mm) {
                LengthChange::Same => {
                    format!("{} ({:?}, {:.1} same)", b.target, b.cause, b.l1_before_mm)
                }
                change => format!(
                    "{} ({:?}, {:.1} -> {:.1} {})",
                    b.target,
                    b.cause,
                    b.l1_before_mm,
                    b.l1_after_mm,
                    change.word()
                ),
            }
        }));
        out.push_str(&format!(
            "| {mode} | {end} | {} of {} | {} | {}: {} |\n",
            m.targets_reached,
            m.targets_total,
            m.control_periods,
            BendRecord::made(&m.bends).count(),
            if list.is_empty() { "none" } else { &list }
        ));
        let at: Vec<String> = wanted
            .iter()
            .filter(|&&t| BendRecord::made(&m.bends).any(|b| b.target == t))
            .map(|t| t.to_string())
            .collect();
        hits.push(format!(
            "{mode}: {}",
            if at.is_empty() {
                "none".to_string()
            } else {
                at.join(", ")
            }
        ));
    }
    let wanted_text: Vec<String> = wanted.iter().map(|t| t.to_string()).collect();
    out.push_str(&format!(
        "\nbends at the reported bend targets ({}): {}\n",
        wanted_text.join(", "),
        hits.join("; ")
    ));
    Ok(Outcome::ok(out))
}

/// Parses `KEY=V1;V2;...` (`controller.probe_rad=0.001;0.02`) for
/// `sensitivity --vary`: `;` separates the values, since a value may be an
/// array with commas.
pub fn parse_vary(s: &str) -> Result<(String, Vec<String>), String> {
    let (key, values) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected KEY=VALUE;VALUE;..."))?;
    let values: Vec<String> = values
        .split(';')
        .map(|v| v.trim().to_string())
        .filter(|v| !v.is_empty())
        .collect();
    if values.is_empty() {
        return Err(format!("`{s}`: no value after `=`"));
    }
    Ok((key.trim().to_string(), values))
}

/// Parses `KEY=VALUE` (`controller.probe_rad=0.001`) for `run --set`.
pub fn parse_setting(s: &str) -> Result<(String, String), String> {
    let (key, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected KEY=VALUE"))?;
    Ok((key.trim().to_string(), value.trim().to_string()))
}

// ------------------------------------------------------------------ verify

/// The kinematic-free automaton, from the shipped spec or from `spec_file`,
/// with the default parameters (for paths of 20 targets: that only sizes
/// the re-estimation budget); with `as_printed`, the paper's automaton as
/// printed ([`ModelSpec::as_printed`], the paper's parameters).
fn automaton(
    spec_file: Option<&Path>,
    as_printed: bool,
) -> Result<controller::KfAutomaton, AppError> {
    let spec = load_spec(spec_file)?;
    let mode = if as_printed {
        hybrid_robot::controller::ControllerMode::Paper
    } else {
        hybrid_robot::controller::ControllerMode::Default
    };
    let params = ControllerParams {
        mode,
        ..ControllerParams::default()
    };
    Ok(controller::build_automaton(&spec, &params, 20)?)
}

/// The bound model file `spec_file` of the kinematic-free controller, or
/// the shipped one when `None`.
fn load_spec(spec_file: Option<&Path>) -> Result<ModelSpec, AppError> {
    Ok(match spec_file {
        None => hybrid_robot::controller::kinematic_free_spec().map_err(ControllerError::from)?,
        Some(file) => {
            let text = std::fs::read_to_string(file).map_err(|e| {
                AppError::BadInput(format!(
                    "{}: cannot read the spec file: {e}",
                    file.display()
                ))
            })?;
            ModelSpec::from_toml_str(&text, &file.display().to_string())
                .map_err(ControllerError::from)?
        }
    })
}

/// `simulate SPEC.toml --scenario FILE`: the kinematic-free controller
/// built from the bound model file `spec` (its atoms, flows and resets are
/// the registry's Rust functions over the arm) tracks the scenario's path,
/// as `run` does with the shipped spec, and its files are written to `out`
/// (by default `out/<scenario name>/`). A bound model's state is an arm and a
/// path, which only a scenario gives, so without one it is refused.
///
/// # Errors
///
/// No scenario, a spec or scenario that does not load, or a path the
/// controller refuses: [`AppError::BadInput`] (exit 2), nothing written.
pub fn simulate_spec(
    spec: &Path,
    scenario: Option<&Path>,
    out: Option<&Path>,
    json: bool,
) -> Result<Outcome, AppError> {
    let Some(scenario) = scenario else {
        return Err(AppError::BadInput(format!(
            "{}: a bound model file's flows are the arm's motions, so a run needs an arm and \
             a path: give them as a scenario, `--scenario FILE` (e.g. \
             spec/scenarios/type2-long-line.toml)",
            spec.display()
        )));
    };
    let model = load_spec(Some(spec))?;
    let args = RunArgs {
        scenario: scenario.to_path_buf(),
        out: out.map(Path::to_path_buf),
        json,
        controller: None,
        set: Vec::new(),
        mcap: false,
        monitor: false,
    };
    run_with(&args, |s| {
        let cfg = s.run_config()?;
        let aut = controller::build_automaton(&model, &cfg.params, cfg.path.len())?;
        Ok(controller::run_with(&aut, &cfg)?.report)
    })
}

/// States drawn per symbolic witness by `verify`'s concrete search.
pub const VERIFY_CASES: u32 = hybrid_automaton::system::SEARCH_CASES;

/// `verify`: the verifier's report on the kinematic-free automaton (or on
/// the automaton of another spec file with the same names, `spec_file`);
/// [`Status::VerifyFailed`] when a check fails.
///
/// Concrete search: [`VERIFY_CASES`] controller states per witness. With
/// `certificates` or `smtlib`, every decided question is written there (see
/// [`write_evidence`]).
pub fn verify(
    json: bool,
    spec_file: Option<&Path>,
    as_printed: bool,
    certificates: Option<&Path>,
    smtlib: Option<&Path>,
) -> Result<Outcome, AppError> {
    let mut report = kf_report(
        spec_file,
        as_printed,
        certificates.is_some() || smtlib.is_some(),
    )?;
    let stderr = write_evidence(&mut report, certificates, smtlib)?;
    let stdout = if json {
        let mut s = serde_json::to_string_pretty(&report.to_json())
            .map_err(|e| AppError::BadInput(format!("cannot print the report: {e}")))?;
        s.push('\n');
        s
    } else {
        report.to_string()
    };
    Ok(Outcome {
        stdout,
        stderr,
        status: Status::of_standing(report.standing()),
    })
}

/// The verifier's report on the kinematic-free automaton (of `spec_file`,
/// or the shipped one), the decided questions kept when `collect` is set.
/// The opaque atoms' symbolic witnesses are searched for concrete states
/// (and the relations, if any, for counterexamples) over drawn controller
/// states; the search is seeded, so the report is reproducible.
fn kf_report(
    spec_file: Option<&Path>,
    as_printed: bool,
    collect: bool,
) -> Result<verify::Report, AppError> {
    let aut = automaton(spec_file, as_printed)?;
    let only = as_printed.then_some(ControllerMode::Paper);
    let opts = VerifyOptions::new()
        .search(
            Proptest(hybrid_robot::controller::sampling::kf_state_of(only)),
            VERIFY_CASES,
        )
        .collect_questions(collect);
    Ok(verify::verify(&aut, &opts))
}

/// Writes the questions `verify` decided: as certificates (JSON) into
/// `certificates` and as SMT-LIB scripts into `smtlib`, each all files or
/// none; the questions are then taken out of the report, so that its text
/// and JSON stay as without either option. Returns the lines for stderr.
pub fn write_evidence(
    report: &mut verify::Report,
    certificates: Option<&Path>,
    smtlib: Option<&Path>,
) -> Result<Option<String>, AppError> {
    if let Some(dir) = certificates {
        write_certificates(dir, &report.questions)?;
    }
    match smtlib {
        Some(dir) => Ok(Some(write_smtlib(dir, report)?)),
        None => {
            report.questions.clear();
            Ok(None)
        }
    }
}

// ------------------------------------------------------------ certificates

/// Writes each question `verify` decided (answered sat or unsat) into
/// `dir` as `q00001.json` …, with its answer and certificate, all files or
/// none; returns how many.
pub fn write_certificates(
    dir: &Path,
    decided: &[hybrid_automaton::certificate::Decided],
) -> Result<usize, AppError> {
    use hybrid_automaton::certificate::Answer;
    let mut files = Vec::new();
    for d in decided.iter().filter(|d| d.answer != Answer::Unknown) {
        let mut text = serde_json::to_vec_pretty(d)
            .map_err(|e| AppError::BadInput(format!("cannot write a certificate: {e}")))?;
        text.push(b'\n');
        files.push((format!("q{:05}.json", files.len() + 1), text));
    }
    let borrowed: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, c)| (n.as_str(), c.as_slice()))
        .collect();
    hybrid_robot::output::write_files(dir, &borrowed)?;
    Ok(files.len())
}

/// `check-certificates DIR`: re-checks every `*.json` file of `dir` with
/// the float-free checker; [`Status::VerifyFailed`] when one fails, a
/// [`AppError::BadInput`] naming the file when one cannot be read.
pub fn check_certificates(dir: &Path) -> Result<Outcome, AppError> {
    use hybrid_automaton::certificate::{Answer, Decided, check};
    let entries = std::fs::read_dir(dir).map_err(|e| {
        AppError::BadInput(format!("{}: cannot read the directory: {e}", dir.display()))
    })?;
    let mut paths = Vec::new();
    for e in entries {
        let e = e.map_err(|e| AppError::BadInput(format!("{}: {e}", dir.display())))?;
        let p = e.path();
        if p.extension().is_some_and(|x| x == "json") {
            paths.push(p);
        }
    }
    paths.sort();
    let mut failed = Vec::new();
    for p in &paths {
        let text = std::fs::read_to_string(p)
            .map_err(|e| AppError::BadInput(format!("{}: cannot read: {e}", p.display())))?;
        let d: Decided = serde_json::from_str(&text).map_err(|e| {
            AppError::BadInput(format!(
                "{}:{}: not a certificate: {e}",
                p.display(),
                e.line()
            ))
        })?;
        let verdict = match &d.certificate {
            None => Err("no certificate".to_string()),
            Some(c) => match check(&d.question, c) {
                Ok(a) if a == d.answer => Ok(()),
                Ok(a) => Err(format!(
                    "the certificate shows {a:?}, the file says {:?}",
                    d.answer
                )),
                Err(e) => Err(e.to_string()),
            },
        };
        if d.answer == Answer::Unknown {
            failed.push(format!("{}: answer unknown", p.display()));
        } else if let Err(why) = verdict {
            failed.push(format!("{}: {why}", p.display()));
        }
    }
    let mut stdout = String::new();
    for f in &failed {
        stdout.push_str(&format!("FAILED {f}\n"));
    }
    stdout.push_str(&format!(
        "{} certificates checked, {} failed\n",
        paths.len(),
        failed.len()
    ));
    Ok(Outcome {
        stdout,
        stderr: None,
        status: if failed.is_empty() {
            Status::Ok
        } else {
            Status::VerifyFailed
        },
    })
}

/// The questions a report decided, numbered from 1, each with the
/// verifier's answer (`true`: sat) and its comment (an undecided question
/// has no answer to judge and is only counted).
struct SmtScripts {
    questions: Vec<(hybrid_automaton::certificate::Question, bool, String)>,
    sat: usize,
    unsat: usize,
    unknown: usize,
}

/// Takes the decided questions out of `report` (so that its text and JSON
/// stay as without them), each with the verifier's answer (the script's
/// `:status`) and its check and literals as a comment.
fn smtlib_scripts(report: &mut verify::Report) -> SmtScripts {
    use hybrid_automaton::certificate::Answer;
    let mut out = SmtScripts {
        questions: Vec::new(),
        sat: 0,
        unsat: 0,
        unknown: 0,
    };
    for d in std::mem::take(&mut report.questions) {
        let is_sat = match d.answer {
            Answer::Sat => true,
            Answer::Unsat => false,
            Answer::Unknown => {
                out.unknown += 1;
                continue;
            }
        };
        if is_sat {
            out.sat += 1;
        } else {
            out.unsat += 1;
        }
        let n = out.questions.len() + 1;
        let comment = format!(
            "question {n} of verify on `{}`\n{}",
            report.automaton, d.context
        );
        out.questions.push((d.question, is_sat, comment));
    }
    out
}

/// `export --format smtlib`: every question the verifier decided on the
/// automaton, the scripts `verify --smtlib` writes one per file, here one
/// after another in one SMT-LIB 2 stream, each ended by `(reset)` instead of
/// `(exit)` so that a solver reads them all (each sets its own logic after
/// the reset) and prints one answer per question, in order; the stream
/// ends with `(exit)`. Undecided questions are left out, as with `--smtlib`.
fn smtlib_stream(report: &mut verify::Report) -> String {
    let scripts = smtlib_scripts(report);
    let mut text = String::new();
    for (q, sat, comment) in &scripts.questions {
        text.push_str(&smtlib::question(q, *sat, comment));
        text.push_str("(reset)\n");
    }
    text.push_str("(exit)\n");
    text
}

/// Writes every question of `report` that the verifier decided (sat or
/// unsat; an undecided one has no answer to judge) into `dir` as
/// `question-NNNN.smt2`, numbered from 1, with its check and literals in a
/// comment; all files or none (see [`hybrid_robot::output::write_files`]). Files
/// `question-*.smt2` of an earlier run beyond the new count are removed, so
/// the directory holds one run's questions. The questions are taken out of
/// the report, so that its text and JSON stay as without `--smtlib`.
/// Returns the line for stderr.
pub fn write_smtlib(dir: &Path, report: &mut verify::Report) -> Result<String, AppError> {
    let scripts = smtlib_scripts(report);
    let files: Vec<(String, Vec<u8>)> = scripts
        .questions
        .into_iter()
        .enumerate()
        .map(|(i, (q, sat, comment))| {
            let script = smtlib::script(&q, sat, &comment);
            (format!("question-{:04}.smt2", i + 1), script.into_bytes())
        })
        .collect();
    let (sat, unsat, unknown) = (scripts.sat, scripts.unsat, scripts.unknown);
    let borrowed: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, c)| (n.as_str(), c.as_slice()))
        .collect();
    hybrid_robot::output::write_files(dir, &borrowed)?;
    if let Ok(entries) = std::fs::read_dir(dir) {
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            let stale = name
                .strip_prefix("question-")
                .and_then(|r| r.strip_suffix(".smt2"))
                .and_then(|n| n.parse::<usize>().ok())
                .is_some_and(|n| n > files.len());
            if stale {
                std::fs::remove_file(entry.path()).map_err(|e| {
                    AppError::BadInput(format!("cannot remove {}: {e}", entry.path().display()))
                })?;
            }
        }
    }
    let undecided = if unknown > 0 {
        format!("; {unknown} undecided not written")
    } else {
        String::new()
    };
    Ok(format!(
        "smtlib: {} questions written to {} ({sat} sat, {unsat} unsat){undecided}\n",
        files.len(),
        dir.display()
    ))
}

// ------------------------------------------------------------------ campaign

/// The arguments of `campaign` (flattened into the command's, beside the
/// flags of `campaign --replay`).
#[derive(Debug, Clone, PartialEq, Eq, clap::Args)]
pub struct CampaignArgs {
    /// Number of random paths (of the selected kinds).
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub paths: u64,
    /// Targets per path.
    #[arg(long, value_name = "M", default_value_t = 20)]
    pub targets: usize,
    /// Seed of the path set (same seed, same paths).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Run only the K-th (1-based) of N disjoint slices of the path set.
    #[arg(long, value_name = "K/N", default_value_t = Shard::default())]
    pub shard: Shard,
    /// Run these controllers on every path and compare them, e.g. paper,default,oracle.
    #[arg(long, value_name = "C1,C2", value_delimiter = ',', value_parser = parse_controller)]
    pub compare: Vec<ControllerMode>,
    /// Run only paths of these kinds (inside, needs_bend, beyond) [default: all].
    #[arg(long, value_name = "K1,K2", value_delimiter = ',', value_parser = parse_kind)]
    pub kinds: Vec<PathKind>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Print the report as the Markdown tables of the README (no wall time).
    #[arg(long, conflicts_with_all = ["json", "replay"])]
    pub markdown: bool,
    /// Show a progress bar (set by the command when stderr is a terminal).
    #[arg(skip)]
    pub progress: bool,
    /// Write a replay page (replay.html of `run`) for each run the report
    /// lists as unexpected, at most 100, to DIR as path-INDEX-CONTROLLER.html.
    #[arg(long, value_name = "DIR", conflicts_with = "replay")]
    pub replays: Option<PathBuf>,
    /// Run every path with the executor's monitor on, in release builds
    /// too (see `run --monitor`); a violation is counted as an end of its
    /// own (`other_in_QI`).
    #[arg(long)]
    pub monitor: bool,
}

/// The most replay pages `campaign --replays` writes (about 1 MB each).
pub const MAX_REPLAYS: usize = 100;

/// Parses a controller name (`paper`, `default` or `oracle`).
pub fn parse_controller(s: &str) -> Result<ControllerMode, String> {
    ControllerMode::from_name(s.trim()).ok_or_else(|| {
        format!(
            "`{}` is not a controller: write paper, paper-bounded, default or oracle",
            s.trim()
        )
    })
}

/// Parses a path kind (`inside`, `needs_bend`, `beyond`).
pub fn parse_kind(s: &str) -> Result<PathKind, String> {
    s.parse()
}

fn campaign_settings(
    paths: u64,
    targets: usize,
    seed: u64,
    compare: &[ControllerMode],
) -> CampaignSettings {
    CampaignSettings {
        paths,
        targets,
        seed,
        controllers: if compare.is_empty() {
            vec![ControllerMode::Default]
        } else {
            compare.to_vec()
        },
        ..CampaignSettings::default()
    }
}

/// `campaign`: random paths run in parallel, with their report.
pub fn campaign(args: &CampaignArgs) -> Result<Outcome, AppError> {
    if args.replays.is_some() {
        // Refused before the campaign runs, not after.
        pages_available()?;
    }
    if args.paths == 0 {
        return Err(AppError::BadInput("--paths must be at least 1".into()));
    }
    if args.targets == 0 {
        return Err(AppError::BadInput("--targets must be at least 1".into()));
    }
    if args.jobs == Some(0) {
        return Err(AppError::BadInput("--jobs must be at least 1".into()));
    }
    let mut settings = campaign_settings(args.paths, args.targets, args.seed, &args.compare);
    settings.jobs = args.jobs;
    settings.shard = args.shard;
    if args.monitor {
        settings.monitor = Some(true);
    }
    if !args.kinds.is_empty() {
        settings.kinds = args.kinds.clone();
    }
    settings.validate()?;
    let bar = args.progress.then(|| {
        let n = settings.shard.range(settings.paths);
        let bar = indicatif::ProgressBar::new(n.end - n.start);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} paths, {per_sec}, eta {eta}",
        ) {
            bar.set_style(style);
        }
        bar
    });
    let report = campaign::run_campaign(&settings, &Bar(bar.as_ref()));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let report = report?;
    if args.markdown {
        return Ok(Outcome::ok(report.markdown()));
    }
    let mut out = campaign_outcome(&report, args.json)?;
    if let Some(dir) = &args.replays {
        let line = write_replays(dir, &settings, &report)?;
        match (args.json, &mut out.stderr) {
            (false, _) => out.stdout.push_str(&line),
            (true, Some(err)) => err.push_str(&line),
            (true, None) => out.stderr = Some(line),
        }
    }
    Ok(out)
}

/// The campaign's progress as an indicatif bar (none without `--progress`).
struct Bar<'a>(Option<&'a indicatif::ProgressBar>);

impl campaign::Progress for Bar<'_> {
    fn path_done(&self) {
        if let Some(b) = self.0 {
            b.inc(1);
        }
    }
}

/// `campaign --replays DIR`: each unexpected run (the first
/// [`MAX_REPLAYS`]) run again with its trace, as `DIR/path-INDEX-CONTROLLER.html`,
/// all or nothing; returns the line to print.
/// The replay page of `scene`.
#[cfg(feature = "html-replay")]
fn replay_page(scene: &replay::Scene) -> Result<Vec<u8>, AppError> {
    Ok(replay::render_page(scene).into_bytes())
}

#[cfg(not(feature = "html-replay"))]
fn replay_page(_: &replay::Scene) -> Result<Vec<u8>, AppError> {
    pages_available().map(|()| Vec::new())
}

/// Whether this build writes replay pages (the feature `html-replay`, on
/// by default): refused with exit 2 when not.
fn pages_available() -> Result<(), AppError> {
    if cfg!(feature = "html-replay") {
        Ok(())
    } else {
        Err(AppError::BadInput(
            "this hybrid-robot was built without the feature `html-replay`, so it writes no \
             replay pages; build it with default features"
                .to_string(),
        ))
    }
}

fn write_replays(
    dir: &Path,
    settings: &CampaignSettings,
    report: &CampaignReport,
) -> Result<String, AppError> {
    let chosen = &report.unexpected[..report.unexpected.len().min(MAX_REPLAYS)];
    let mut pages = Vec::with_capacity(chosen.len());
    for u in chosen {
        let mode = u.controller;
        let r = campaign::replay(settings, u.kind, u.seed, mode)?;
        let cfg = replay_config(settings, &r);
        let scene = replay::Scene::from_run(&cfg, &r.outcome.report)?;
        let index = u
            .index
            .map_or_else(|| format!("seed{}", u.seed), |i| i.to_string());
        pages.push((
            format!("path-{index}-{}.html", u.controller),
            replay_page(&scene)?,
        ));
    }
    let borrowed: Vec<(&str, &[u8])> = pages
        .iter()
        .map(|(n, c)| (n.as_str(), c.as_slice()))
        .collect();
    output::write_files(dir, &borrowed)?;
    let skipped = report.unexpected.len() - chosen.len();
    Ok(format!(
        "replays     {} pages in {}{}\n",
        chosen.len(),
        dir.display(),
        if skipped > 0 {
            format!(" ({skipped} more unexpected runs not written, {MAX_REPLAYS} at most)")
        } else {
            String::new()
        }
    ))
}

fn campaign_outcome(report: &CampaignReport, json: bool) -> Result<Outcome, AppError> {
    let stdout = if json {
        let mut s = serde_json::to_string_pretty(report)
            .map_err(|e| AppError::BadInput(format!("cannot print the report: {e}")))?;
        s.push('\n');
        s
    } else {
        report.to_string()
    };
    Ok(Outcome::ok(stdout))
}

/// `campaign merge`: combines the JSON reports of every shard of one
/// campaign into the one an unsharded run gives.
///
/// Refuses (naming the file, or the shard whose report is absent) a file
/// that does not read or parse, two files of one shard, files of different
/// splits, a shard report that covers fewer or more paths than its slice
/// (a partial report), and a shard set with a shard missing: a merged
/// report is printed only when every shard is there exactly once.
pub fn campaign_merge(files: &[PathBuf], json: bool) -> Result<Outcome, AppError> {
    if files.is_empty() {
        return Err(AppError::BadInput(
            "campaign merge needs at least one report".into(),
        ));
    }
    let mut reports = Vec::with_capacity(files.len());
    let mut by_shard: BTreeMap<u64, &PathBuf> = BTreeMap::new();
    let mut split: Option<(campaign::Shard, &PathBuf)> = None;
    for f in files {
        let text = std::fs::read_to_string(f).map_err(|e| {
            AppError::BadInput(format!("{}: cannot read the report: {e}", f.display()))
        })?;
        let r: CampaignReport = serde_json::from_str(&text).map_err(|e| {
            AppError::BadInput(format!(
                "{}: not a campaign report (from `campaign --json`): {}",
                f.display(),
                hybrid_automaton::text::one_line(&e.to_string())
            ))
        })?;
        let shard = r.header.shard.unwrap_or_default();
        match split {
            None => split = Some((shard, f)),
            Some((s0, f0)) if s0.count != shard.count => {
                return Err(AppError::BadInput(format!(
                    "{}: shard {shard} of a split in {}, but {} is shard {s0} of a split in {}",
                    f.display(),
                    shard.count,
                    f0.display(),
                    s0.count
                )));
            }
            Some(_) => {}
        }
        if let Some(other) = by_shard.insert(shard.index, f) {
            return Err(AppError::BadInput(format!(
                "{}: shard {shard} is also {}: give each shard once",
                f.display(),
                other.display()
            )));
        }
        let slice = shard.range(r.header.paths);
        let expected = slice.end - slice.start;
        if r.header.paths_run != expected {
            return Err(AppError::BadInput(format!(
                "{}: shard {shard} is partial: it covers {} paths, its slice has {expected}",
                f.display(),
                r.header.paths_run
            )));
        }
        if let Some((m, t)) = r.controllers.iter().find(|(_, t)| t.paths != expected) {
            return Err(AppError::BadInput(format!(
                "{}: shard {shard} is partial: controller {} ran {} paths, its slice has {expected}",
                f.display(),
                m.name(),
                t.paths
            )));
        }
        reports.push(r);
    }
    if let Some((s0, _)) = split {
        let missing: Vec<String> = (1..=s0.count)
            .filter(|k| !by_shard.contains_key(k))
            .map(|k| format!("{k}/{}", s0.count))
            .collect();
        if !missing.is_empty() {
            return Err(AppError::BadInput(format!(
                "campaign merge: shard {} missing ({} of {} shard reports given); \
                 run it again with --shard and merge all {}",
                missing.join(", "),
                by_shard.len(),
                s0.count,
                s0.count
            )));
        }
    }
    campaign_outcome(&CampaignReport::merge(&reports)?, json)
}

/// The arguments of `campaign --replay`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReplayArgs {
    /// The path's own seed (as a campaign report lists it).
    pub seed: u64,
    /// The path's kind.
    pub kind: PathKind,
    /// Targets per path of the campaign.
    pub targets: usize,
    /// The controller.
    pub controller: ControllerMode,
    /// Where to write the run's files and a `scenario.toml` that `run` can
    /// load (nothing is written without it).
    pub out: Option<PathBuf>,
    /// Print `summary.json` instead of the human summary.
    pub json: bool,
}

/// `campaign --replay SEED --kind KIND`: one campaign path run again with
/// its full trace; the exit status is that of `run`. With `--out DIR` the
/// run's files are written as by `run`, plus `scenario.toml`: the same path
/// and controller as a scenario, so `hybrid-robot run DIR/scenario.toml`
/// repeats the run.
pub fn campaign_replay(args: &ReplayArgs) -> Result<Outcome, AppError> {
    let settings = campaign_settings(1, args.targets, 0, &[args.controller]);
    let replay = campaign::replay(&settings, args.kind, args.seed, args.controller)?;
    let report = &replay.outcome.report;
    let written = match &args.out {
        None => None,
        Some(dir) => {
            let mut files = output::render_run(report)?;
            let cfg = replay_config(&settings, &replay);
            files.extend(replay::render_files(&cfg, report, false)?);
            files.push(("scenario.toml", replay_scenario(&replay).into_bytes()));
            Some(write_all(dir, &files)?)
        }
    };
    let mut out = run_outcome(&report.summary, written.as_ref(), args.json)?;
    if !args.json {
        let r = &replay.result;
        let expected = match r.expected_infeasible_target {
            Some(t) => format!("{} at target {t}", r.expected_mode),
            None => r.expected_mode.to_string(),
        };
        let verdict = if r.as_predicted {
            "as predicted"
        } else {
            "NOT as predicted"
        };
        let _ = writeln!(
            out.stdout,
            "replay      {} path, seed {}, controller {}: expected {expected}, {verdict}",
            r.kind,
            r.seed,
            r.controller.name()
        );
        let _ = writeln!(
            out.stdout,
            "path bound  {} control periods from the path alone ({} proved for this run, {}); the path's reference is {} periods",
            r.path_bound,
            r.path_bound_for_run,
            if r.covered_by_path_bound() {
                "no period over the cap, no motion outside the periods".to_string()
            } else {
                format!(
                    "largest period motion {:.2} mm, {:.1} mm outside the periods",
                    r.max_period_motion_mm, r.outside_motion_mm
                )
            },
            r.reference_control_periods
        );
        let _ = writeln!(
            out.stdout,
            "booked      at least {} control periods and {} probe moves from the run's own motion (a bookkeeping check)",
            r.lower_bound_control_periods, r.lower_bound_probe_moves
        );
    }
    Ok(out)
}

/// The run configuration of a replayed campaign path (as the campaign
/// built it: its arm, its parameters under the replay's controller).
fn replay_config(settings: &CampaignSettings, r: &campaign::Replay) -> RunConfig {
    let mut cfg = RunConfig::new(&r.outcome.report.summary.scenario, r.path.points());
    cfg.arm = settings.arm.clone();
    cfg.params = settings.params.clone();
    cfg.params.mode = r.result.controller;
    cfg
}

/// A scenario file for a replayed path (targets written in Rust's
/// round-trip form, so `run` tracks exactly the same points).
fn replay_scenario(r: &campaign::Replay) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Campaign path replayed: `hybrid-robot campaign --replay {} --kind {} --targets {} --controller {}`.",
        r.path.seed,
        r.path.kind,
        r.path.targets.len(),
        r.result.controller.name()
    );
    let expected = match r.path.expected_infeasible_target {
        Some(t) => format!("{} at target {t}", r.path.expected_mode),
        None => r.path.expected_mode.to_string(),
    };
    let _ = writeln!(s, "# Its kind predicts {expected}.");
    let _ = writeln!(s, "name = \"replay-{}-{}\"\n", r.path.seed, r.path.kind);
    let _ = writeln!(s, "[controller]");
    let _ = writeln!(s, "mode = \"{}\"\n", r.result.controller.name());
    let _ = writeln!(s, "[path]\ntargets = [");
    for p in &r.path.targets {
        let _ = writeln!(s, "  [{:?}, {:?}, {:?}],", p[0], p[1], p[2]);
    }
    s.push_str("]\n");
    s
}

// ------------------------------------------------------------------ export, info, fk, urdf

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
    /// SpaceEx SX XML (of an SX model; with `--cfg-out`, its `.cfg` too).
    Sx,
    /// Promela, the discrete skeleton for spin: modes, edges in priority
    /// order, atoms as nondeterministic booleans, the declared variables
    /// with their bounds and updates, dwell budgets as counters.
    Promela,
    /// SMT-LIB 2: every question the verifier decided (QF_LRA, QF_LIA or
    /// QF_LIRA), with its answer as `:status`, one after another, each
    /// ended by `(reset)`: the files of `verify --smtlib` in one stream.
    Smtlib,
}

/// `export`: the kinematic-free automaton in `format`.
pub fn export(format: ExportFormat) -> Result<Outcome, AppError> {
    export_spec(format, None, false)
}

/// `export SPEC.toml`: the automaton of the bound model file `spec`
/// (the kinematic-free controller's format; the shipped one when `None`)
/// in `format`; with `as_printed`, the paper's automaton as printed.
pub fn export_spec(
    format: ExportFormat,
    spec: Option<&Path>,
    as_printed: bool,
) -> Result<Outcome, AppError> {
    if format == ExportFormat::Smtlib {
        let mut report = kf_report(spec, as_printed, true)?;
        return Ok(Outcome::ok(smtlib_stream(&mut report)));
    }
    if format == ExportFormat::Sx {
        return Err(AppError::BadInput(
            "the kinematic-free model's flows and atoms are Rust functions, which SX cannot \
             express; `export MODEL.xml --format sx` exports an SX model"
                .to_string(),
        ));
    }
    Ok(Outcome::ok(render(&automaton(spec, as_printed)?, format)?))
}

/// `export MODEL --format F` for a model file or an SX model in a format
/// other than SX: the automaton `verify` analyses (its invariants
/// declared), drawn or written as for any automaton.
pub fn export_model(args: &SxArgs, format: ExportFormat) -> Result<Outcome, AppError> {
    let m = load_sx(args)?;
    if format == ExportFormat::Smtlib {
        let v = m
            .verification()
            .map_err(|e| AppError::BadInput(format!("{}: {e}", args.xml.display())))?;
        let mut report = verify::verify(&v.automaton, &v.options(VERIFY_CASES, true));
        return Ok(Outcome::ok(smtlib_stream(&mut report)));
    }
    Ok(Outcome::ok(render(&to_verify(args, &m)?, format)?))
}

/// The automaton `verify` analyses of the model `m` loaded from `args`
/// ([`Model::verification`](hybrid_automaton::system::Model::verification)).
fn to_verify(
    args: &SxArgs,
    m: &hybrid_automaton::system::Model,
) -> Result<hybrid_automaton::system::SystemAutomaton, AppError> {
    m.verification()
        .map(|v| v.automaton)
        .map_err(|e| AppError::BadInput(format!("{}: {e}", args.xml.display())))
}

/// `aut` in `format` (not SX, which only an SX model has), ending with a
/// newline.
fn render<Q: hybrid_automaton::automaton::Mode, X: 'static>(
    aut: &hybrid_automaton::automaton::HybridAutomaton<Q, X>,
    format: ExportFormat,
) -> Result<String, AppError> {
    let mut text = match format {
        ExportFormat::Dot => aut.to_dot(),
        ExportFormat::Mermaid => aut.to_mermaid(),
        ExportFormat::Json => serde_json::to_string_pretty(&aut.to_json())
            .map_err(|e| AppError::BadInput(format!("cannot print the automaton: {e}")))?,
        ExportFormat::Promela => aut
            .to_promela()
            .map_err(|e| AppError::BadInput(format!("cannot write Promela: {e}")))?,
        ExportFormat::Sx => {
            return Err(AppError::BadInput(
                "only an SX model exports as SX".to_string(),
            ));
        }
        ExportFormat::Smtlib => {
            return Err(AppError::BadInput(
                "SMT-LIB is written from the verifier's questions, not from the automaton"
                    .to_string(),
            ));
        }
    };
    if !text.ends_with('\n') {
        text.push('\n');
    }
    Ok(text)
}

/// Whether `path` is a `.toml` that is not a model file (no `[model]`
/// table): a bound model file of the kinematic-free controller, such as
/// `spec/kinematic-free.toml`. `false` when it cannot be read (the loader
/// then says why).
pub fn is_bound_spec(path: &Path) -> bool {
    is_toml(path)
        && std::fs::read_to_string(path)
            .is_ok_and(|text| !hybrid_automaton::model_file::is_model_file(&text))
}

fn default_arm() -> Result<DeformableArm, AppError> {
    Ok(DeformableArm::new(ArmConfig::default())?)
}

fn xyz(v: &Vector3<f64>) -> serde_json::Value {
    serde_json::json!([v.x, v.y, v.z])
}

/// What `info --json` prints: the default arm (`r0`, `end_effector`,
/// `l1_mm`, `l2_mm`, `l_max1_mm`, `l_max2_mm`, `tool_offset_mm`,
/// `sphere_radius_mm`, `spheres`, `theta_min`, `theta_max`,
/// `theta_initial`, `joint_axes`, `payload_kg`; mm, rad, world frame) and
/// `controller`, every parameter of the default controller.
pub fn info_json() -> Result<serde_json::Value, AppError> {
    let d = default_arm()?.describe();
    let controller = serde_json::to_value(ControllerParams::default())
        .map_err(|e| AppError::BadInput(format!("cannot print the controller: {e}")))?;
    Ok(serde_json::json!({
        "r0": xyz(&d.r0),
        "end_effector": xyz(&d.end_effector),
        "l1_mm": d.l1_mm,
        "l2_mm": d.l2_mm,
        "l_max1_mm": d.l_max1_mm,
        "l_max2_mm": d.l_max2_mm,
        "tool_offset_mm": d.tool_offset_mm,
        "sphere_radius_mm": d.sphere_radius_mm,
        "spheres": d.spheres,
        "theta_min": d.theta_min,
        "theta_max": d.theta_max,
        "theta_initial": d.theta_initial,
        "joint_axes": d.joint_axes,
        "payload_kg": d.payload_kg,
        "controller": controller,
    }))
}

/// `info`: the default arm and controller.
pub fn info(json: bool) -> Result<Outcome, AppError> {
    let v = info_json()?;
    if json {
        let mut s = serde_json::to_string_pretty(&v)
            .map_err(|e| AppError::BadInput(format!("cannot print: {e}")))?;
        s.push('\n');
        return Ok(Outcome::ok(s));
    }
    let d = default_arm()?.describe();
    let v3 = |v: &Vector3<f64>| format!("[{:.1}, {:.1}, {:.1}]", v.x, v.y, v.z);
    let v4 = |v: &[f64; 4]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", s.join(", "))
    };
    let mut s = String::new();
    let _ = writeln!(s, "arm (spec/arm.toml; mm, rad, world frame)");
    let _ = writeln!(s, "  r0                {}", v3(&d.r0));
    let _ = writeln!(s, "  end_effector      {}", v3(&d.end_effector));
    let _ = writeln!(s, "  L1, L2            {:.1}, {:.1} mm", d.l1_mm, d.l2_mm);
    let _ = writeln!(
        s,
        "  L_max1, L_max2    {:.1}, {:.1} mm",
        d.l_max1_mm, d.l_max2_mm
    );
    let _ = writeln!(
        s,
        "  spheres           {} + {} of radius {} mm",
        d.spheres[0], d.spheres[1], d.sphere_radius_mm
    );
    let _ = writeln!(s, "  tool_offset_mm    {:?}", d.tool_offset_mm);
    let _ = writeln!(s, "  theta_min         {}", v4(&d.theta_min));
    let _ = writeln!(s, "  theta_max         {}", v4(&d.theta_max));
    let _ = writeln!(s, "  theta_initial     {}", v4(&d.theta_initial));
    for (i, a) in d.joint_axes.iter().enumerate() {
        let _ = writeln!(s, "  joint{}            {a}", i + 1);
    }
    let _ = writeln!(
        s,
        "controller (every parameter; override in a scenario's [controller])"
    );
    if let Some(obj) = v.get("controller").and_then(|c| c.as_object()) {
        for (k, val) in obj {
            let _ = writeln!(s, "  {k:<26} {val}");
        }
    }
    Ok(Outcome::ok(s))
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

/// The positions `fk` prints: r0, r3, r4 and the end effector of the
/// default arm at `joints` (rad), world mm. Joint values outside the arm's
/// limits are bad input (the arm would clamp them).
pub fn fk_points(joints: [f64; 4]) -> Result<hybrid_robot::arm::ArmPoints, AppError> {
    let arm = default_arm()?;
    let cfg = arm.config();
    for (k, v) in joints.iter().enumerate() {
        let (lo, hi) = (cfg.theta_min[k], cfg.theta_max[k]);
        if !(lo..=hi).contains(v) {
            return Err(AppError::BadInput(format!(
                "--joints: joint {} = {v} rad is outside its limits [{lo}, {hi}]",
                k + 1
            )));
        }
    }
    Ok(arm.points_at(&Vector4::from(joints)))
}

/// `fk`: r0, r3, r4 and the end effector of the default arm at `joints`
/// (rad), world mm; JSON `{"r0": [x, y, z], "r3": ..., "r4": ..., "end_effector": ...}`.
pub fn fk(joints: [f64; 4], json: bool) -> Result<Outcome, AppError> {
    let p = fk_points(joints)?;
    if json {
        let v = serde_json::json!({
            "r0": xyz(&p.r0),
            "r3": xyz(&p.r3),
            "r4": xyz(&p.r4),
            "end_effector": xyz(&p.end_effector),
        });
        return Ok(Outcome::ok(format!("{v}\n")));
    }
    let mut s = String::new();
    for (name, v) in [
        ("r0", p.r0),
        ("r3", p.r3),
        ("r4", p.r4),
        ("end_effector", p.end_effector),
    ] {
        let _ = writeln!(s, "{name:<13} [{:.3}, {:.3}, {:.3}] mm", v.x, v.y, v.z);
    }
    Ok(Outcome::ok(s))
}

/// The default arm as a URDF document (links in their initial shapes).
pub fn urdf_document() -> Result<String, AppError> {
    Ok(hybrid_robot::urdf::to_urdf(&default_arm()?))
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
    fn joints_syntax() {
        assert_eq!(parse_joints("0, -1.5,2,3e-1"), Ok([0.0, -1.5, 2.0, 0.3]));
        assert!(parse_joints("1,2,3").unwrap_err().contains("four"));
        assert!(parse_joints("1,2,x,4").unwrap_err().contains("joint 3"));
        assert!(parse_joints("1,2,nan,4").unwrap_err().contains("finite"));
        assert!(parse_joints("1,2,3,inf").is_err());
    }

    #[test]
    fn controller_names() {
        assert_eq!(parse_controller("paper"), Ok(ControllerMode::Paper));
        assert_eq!(parse_controller("default"), Ok(ControllerMode::Default));
        assert!(parse_controller("best").is_err());
    }
}

// ------------------------------------------------------------------ SpaceEx models

/// The options of a model named on the command line (`verify`, `export`,
/// `simulate`): a model file's parameters, an SX model's `.cfg` and system.
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct ModelOptions {
    /// Set a parameter of a model file.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment, requires = "model")]
    pub set: Vec<(String, f64)>,
    /// The SX model's .cfg (initial set, system, options) [default: MODEL.cfg
    /// beside it, if there is one].
    #[arg(long, value_name = "FILE.cfg", requires = "model")]
    pub cfg: Option<PathBuf>,
    /// The SX component to take as the system [default: the .cfg's system,
    /// else the one component no other binds].
    #[arg(long, value_name = "NAME", requires = "model")]
    pub system: Option<String>,
}

impl ModelOptions {
    /// Whether any option is given (a bound model file takes none).
    pub fn any(&self) -> bool {
        !self.set.is_empty() || self.cfg.is_some() || self.system.is_some()
    }
}

/// Where a model is (an SX model and its `.cfg`, or a model file), which
/// system to take, and the parameters to set.
#[derive(Debug, Clone, PartialEq)]
pub struct SxArgs {
    /// The SX XML file, or a model file (`.toml` with a `[model]` table).
    pub xml: PathBuf,
    /// The `.cfg` [default: the XML file's namesake `.cfg`, if there is one].
    pub cfg: Option<PathBuf>,
    /// The system component [default: the `.cfg`'s `system`, else the one
    /// component no other binds].
    pub system: Option<String>,
    /// Parameters of a model file set from the command line (`--set`).
    pub set: Vec<(String, f64)>,
}

/// `true` for a path that names an SX model (`.xml`).
pub fn is_sx(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
}

/// `true` for a path that names a model file by its extension (`.toml`);
/// whether the text is one is `model_file::is_model_file`.
pub fn is_toml(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// `NAME=VALUE` of `--set` and `--init`.
pub fn parse_assignment(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=VALUE"))?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: `{value}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("`{s}`: the value is not finite"));
    }
    Ok((name.trim().to_string(), v))
}

/// Imports the model of `args`: a model file, or an SX model with its
/// `.cfg`.
pub fn load_sx(args: &SxArgs) -> Result<hybrid_automaton::system::Model, AppError> {
    if is_toml(&args.xml) {
        if args.cfg.is_some() || args.system.is_some() {
            return Err(AppError::BadInput(format!(
                "{}: --cfg and --system are for SX models; a model file holds its own analysis",
                args.xml.display()
            )));
        }
        let text = std::fs::read_to_string(&args.xml)
            .map_err(|e| AppError::BadInput(format!("{}: cannot read: {e}", args.xml.display())))?;
        if !hybrid_automaton::model_file::is_model_file(&text) {
            return Err(AppError::BadInput(format!(
                "{}: not a model file (no [model] table); the kinematic-free automaton is \
                 verified and exported with no MODEL argument, and a bound model file of its \
                 controller with `verify --spec FILE`",
                args.xml.display()
            )));
        }
        return hybrid_automaton::model_file::parse(
            &args.xml.display().to_string(),
            &text,
            &args.set,
        )
        .map_err(|e| AppError::BadInput(e.to_string()));
    }
    if !args.set.is_empty() {
        return Err(AppError::BadInput(format!(
            "{}: --set works on model files (.toml); an SX model's constants come from its binds and .cfg",
            args.xml.display()
        )));
    }
    let beside = args.xml.with_extension("cfg");
    let cfg = args
        .cfg
        .clone()
        .or_else(|| beside.exists().then_some(beside));
    Ok(hybrid_automaton::system::Model::load(
        &args.xml,
        cfg.as_deref(),
        args.system.as_deref(),
    )?)
}

/// The lines that say what was imported and which options were ignored.
fn sx_header(args: &SxArgs, m: &hybrid_automaton::system::Model) -> String {
    let mut s = format!(
        "{} `{}`: {} modes, {} edges, {} variables ({})\n",
        if is_toml(&args.xml) {
            "model"
        } else {
            "SX system"
        },
        m.system.name,
        m.system.modes.len(),
        m.system.edges.len(),
        m.system.variables.len(),
        m.system.variables.join(", ")
    );
    if !m.problem.ignored.is_empty() {
        let _ = writeln!(
            s,
            "note: ignored (not used here): {}",
            m.problem.ignored.join(", ")
        );
    }
    for note in m.notes() {
        let _ = writeln!(s, "{note}");
    }
    s
}

/// `verify FILE.xml`: the verifier's report on the imported automaton;
/// with `certificates` or `smtlib`, every decided question is written there
/// (see [`write_evidence`]).
pub fn verify_sx(
    args: &SxArgs,
    json: bool,
    certificates: Option<&Path>,
    smtlib: Option<&Path>,
) -> Result<Outcome, AppError> {
    let m = load_sx(args)?;
    let v = m
        .verification()
        .map_err(|e| AppError::BadInput(format!("{}: {e}", args.xml.display())))?;
    let opts = v.options(VERIFY_CASES, certificates.is_some() || smtlib.is_some());
    let (aut, search_box) = (&v.automaton, &v.search_box);
    let mut report = verify::verify(aut, &opts);
    let stderr = write_evidence(&mut report, certificates, smtlib)?;
    let stdout = if json {
        let mut v = report.to_json();
        if let Some(o) = v.as_object_mut() {
            o.insert("ignored".to_string(), serde_json::json!(m.problem.ignored));
            o.insert("decisions".to_string(), serde_json::json!(m.decisions));
        }
        let mut s = serde_json::to_string_pretty(&v)
            .map_err(|e| AppError::BadInput(format!("cannot print the report: {e}")))?;
        s.push('\n');
        s
    } else {
        let search = match search_box {
            None => String::new(),
            Some(b) => format!(
                "search: {VERIFY_CASES} states drawn uniformly in {}\n",
                b.iter()
                    .zip(&m.system.variables)
                    .map(|((lo, hi), v)| format!("{v} in [{lo}, {hi}]"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let decisions: String = m
            .decisions
            .iter()
            .map(|d| {
                let addition = if d.addition {
                    " (an addition of the model's authors)"
                } else {
                    ""
                };
                format!("decision: {}: {}{addition}\n", d.hole, d.choice)
            })
            .collect();
        format!(
            "{}{}{decisions}{search}{report}",
            sx_header(args, &m),
            atom_legend(aut, &m)
        )
    };
    Ok(Outcome {
        stdout,
        stderr,
        status: Status::of_standing(report.standing()),
    })
}

/// What each atom of an imported model's guards and stay conditions is,
/// one line each (the report names atoms, the model wrote comparisons).
fn atom_legend(
    aut: &hybrid_automaton::system::SystemAutomaton,
    m: &hybrid_automaton::system::Model,
) -> String {
    use hybrid_automaton::automaton::AtomKind;
    let mut s = String::new();
    for a in aut.atoms() {
        let _ = match a.kind {
            AtomKind::Linear(c) => writeln!(s, "atom {}: {}", a.name, c.named(&m.system.variables)),
            AtomKind::Opaque => writeln!(s, "atom {}: {}", a.name, a.meaning),
        };
    }
    s
}

/// `export FILE.xml --format sx`: the imported system as one SX base
/// component, and its `.cfg` written to `cfg_out` if given.
pub fn export_sx(args: &SxArgs, cfg_out: Option<&Path>) -> Result<Outcome, AppError> {
    let m = load_sx(args)?;
    // Refused before anything is written.
    let xml = m
        .system
        .to_sx_xml()
        .map_err(|e| AppError::BadInput(format!("{}: {e}", args.xml.display())))?;
    if let Some(path) = cfg_out {
        std::fs::write(path, m.problem.to_sx_cfg(&m.system))
            .map_err(|e| AppError::BadInput(format!("{}: cannot write: {e}", path.display())))?;
    }
    Ok(Outcome::ok(xml))
}

/// Fixes each variable of `init` to its value in every initial region
/// (`--init NAME=VALUE`): the region's bounds on that variable alone are
/// replaced by the equality.
pub(crate) fn fix_initial(
    m: &mut hybrid_automaton::system::Model,
    init: &[(String, f64)],
) -> Result<(), AppError> {
    use hybrid_automaton::automaton::{Cmp, LinearConstraint};
    let n = m.system.variables.len();
    for (name, value) in init {
        let Some(i) = m.system.variable(name) else {
            return Err(AppError::BadInput(format!(
                "--init {name}={value}: `{name}` is not a variable (variables: {})",
                m.system.variables.join(", ")
            )));
        };
        for r in &mut m.problem.initial {
            r.constraints
                .retain(|c| !(c.a[i] != 0.0 && (0..n).all(|k| k == i || c.a[k] == 0.0)));
            let mut a = vec![0.0; n];
            a[i] = 1.0;
            r.constraints.push(LinearConstraint {
                a,
                cmp: Cmp::Eq,
                b: *value,
            });
        }
    }
    Ok(())
}

/// `simulate FILE.xml`: runs from the initial set's vertices and `samples`
/// random points; writes `runs.csv` and `runs.svg` (the output variables
/// over time) to `out`, and prints each run's modes and jump times.
pub fn simulate_sx(
    args: &SxArgs,
    init: &[(String, f64)],
    samples: usize,
    seed: u64,
    out: &Path,
    json: bool,
) -> Result<Outcome, AppError> {
    use hybrid_automaton::system::simulate::{SimSettings, horizon_of, simulate};
    let mut m = load_sx(args)?;
    fix_initial(&mut m, init)?;
    let runs = simulate(&m, SimSettings { samples, seed })
        .map_err(|e| AppError::BadInput(format!("{}: {e}", args.xml.display())))?;
    let vars = &m.system.variables;
    let mut csv = format!("run,t,mode,{}\n", vars.join(","));
    for (k, r) in runs.iter().enumerate() {
        for (t, mode, x) in &r.samples {
            let xs: Vec<String> = x.iter().map(|v| v.to_string()).collect();
            let _ = writeln!(
                csv,
                "{k},{t},{},{}",
                m.system.mode_name(*mode).unwrap_or_default(),
                xs.join(",")
            );
        }
    }
    let svg = sx_svg(&m, &runs);
    std::fs::create_dir_all(out)
        .and_then(|_| std::fs::write(out.join("runs.csv"), &csv))
        .and_then(|_| std::fs::write(out.join("runs.svg"), &svg))
        .map_err(|e| AppError::BadInput(format!("{}: cannot write: {e}", out.display())))?;
    let stdout = if json {
        let v: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| {
                serde_json::json!({
                    "start_kind": r.start_kind,
                    "start": r.start,
                    "modes": r.mode_names(&m.system),
                    "jump_times": r.jumps.iter().map(|j| j.0).collect::<Vec<_>>(),
                    "edges": r.edge_names(&m.system),
                    "end": r.end_text,
                })
            })
            .collect();
        let mut s = serde_json::to_string_pretty(&serde_json::json!({
            "system": m.system.name,
            "variables": vars,
            "horizon": horizon_of(&m),
            "horizon_declared": m.problem.time_horizon.is_some(),
            "runs": v,
            "ignored": m.problem.ignored,
        }))
        .map_err(|e| AppError::BadInput(format!("cannot print the runs: {e}")))?;
        s.push('\n');
        s
    } else {
        let mut s = sx_header(args, &m);
        let _ = writeln!(
            s,
            "horizon {}: {}",
            horizon_of(&m),
            if m.problem.time_horizon.is_some() {
                "declared by the model"
            } else {
                "the model declares none (a model file's `horizon`, a .cfg's `time-horizon`); \
                 this is the default"
            }
        );
        for (k, r) in runs.iter().enumerate() {
            let times: Vec<String> = r.jumps.iter().map(|(t, _)| format!("{t:.6}")).collect();
            let _ = writeln!(
                s,
                "run {k} ({} {:?}): {} jumps, modes {}, jump times [{}], end: {}",
                r.start_kind,
                r.start,
                r.jumps.len(),
                r.mode_names(&m.system).join(" -> "),
                times.join(", "),
                r.end_text
            );
        }
        let _ = writeln!(
            s,
            "wrote {} and {}",
            out.join("runs.csv").display(),
            out.join("runs.svg").display()
        );
        s
    };
    Ok(Outcome::ok(stdout))
}

/// The output variables of every run over time, one panel per variable.
fn sx_svg(
    m: &hybrid_automaton::system::Model,
    runs: &[hybrid_automaton::system::simulate::Run],
) -> String {
    let (w, ph) = (720.0, 180.0);
    let outs = &m.problem.output_variables;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        ph * outs.len() as f64 + 20.0
    );
    let t_max = runs
        .iter()
        .flat_map(|r| r.samples.iter().map(|p| p.0))
        .fold(0.0f64, f64::max)
        .max(1e-9);
    let colours = [
        "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
    ];
    for (panel, &v) in outs.iter().enumerate() {
        let values = runs
            .iter()
            .flat_map(|r| r.samples.iter().map(move |p| p.2[v]));
        let (lo, hi) = hybrid_robot::figures::axis_range(values, 0.0);
        let top = panel as f64 * ph + 10.0;
        let _ = writeln!(
            s,
            "<rect x=\"60\" y=\"{top}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888\"/>\n<text x=\"5\" y=\"{}\" font-size=\"12\">{}</text>\n<text x=\"5\" y=\"{}\" font-size=\"10\">{hi:.3}</text>\n<text x=\"5\" y=\"{}\" font-size=\"10\">{lo:.3}</text>",
            w - 80.0,
            ph - 30.0,
            top + (ph - 30.0) / 2.0,
            m.system.variables[v],
            top + 10.0,
            top + ph - 30.0
        );
        for (k, r) in runs.iter().enumerate() {
            let pts: Vec<String> = r
                .samples
                .iter()
                .map(|(t, _, x)| {
                    format!(
                        "{:.2},{:.2}",
                        60.0 + t / t_max * (w - 80.0),
                        top + (ph - 30.0) * (1.0 - (x[v] - lo) / (hi - lo))
                    )
                })
                .collect();
            let _ = writeln!(
                s,
                "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1\" points=\"{}\"/>",
                colours[k % colours.len()],
                pts.join(" ")
            );
        }
    }
    let _ = writeln!(
        s,
        "<text x=\"60\" y=\"{}\" font-size=\"10\">t from 0 to {t_max:.3}</text>\n</svg>",
        ph * outs.len() as f64 + 10.0
    );
    s
}
