//! The `hybrid-robot` command: parses the command line, calls
//! `hybrid_robot_cli::app`, prints, and turns the result into an exit code.

use clap::{Args, Parser, Subcommand};
use hybrid_robot::campaign::PathKind;
use hybrid_robot::controller::ControllerMode;
use hybrid_robot_cli::app::{
    self, AppError, CampaignArgs, ExportFormat, ModelOptions, Outcome, ReplayArgs, RunArgs,
};
use hybrid_robot_cli::reachability::{self, ReachArgs};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// `simulate`'s points per initial region and their seed when not given
/// (a bound model file takes neither, so the flags are options).
const SIMULATE_SAMPLES: usize = 10;
const SIMULATE_SEED: u64 = 0;

const EXIT_CODES: &str = "\
Exit codes:
  0  ok (run: the path was tracked, q5; verify: every check is proved;
     reach: safe, or no forbidden set)
  1  verify: a check fails (with a witness); reach: unsafe (a run enters the
     forbidden set)
  2  bad input (missing or wrong scenario file, bad flag value) or any other error
  3  run: the path is infeasible (q6); the reason is printed
  4  run: stopped before a terminal mode (a step or jump budget)
  5  verify: no check fails, but some check is unverified (its reason is printed);
     reach: unknown (the over-approximation meets the forbidden set, no run found)
  6  reach: safe-bounded (safe only up to a bound of the analysis's own, named:
     the jump bound, the segment cap, or the default horizon)
(campaign --replay exits as run does)";

/// Kinematic-free control of a deformable manipulator, as a hybrid
/// automaton (Li et al.): run scenarios, verify the model, run campaigns.
#[derive(Debug, Parser)]
#[command(name = "hybrid-robot", version, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Track a scenario's path with the kinematic-free controller.
    ///
    /// Writes summary.json, trace.json, trace.csv, the figures
    /// fig-path.svg, fig-joints.svg, fig-error.svg (like the paper's Figs. 4
    /// and 5) and replay.html (the run in 3-D; open it in a browser) to DIR,
    /// all or nothing, and prints a short summary.
    #[command(after_help = EXIT_CODES)]
    Run(RunArgs),
    /// Run every check of the verifier on the kinematic-free automaton.
    ///
    /// Exit 0 when every check is proved (passes, or is resolved by a
    /// priority, a proved variant or a budget), 1 when a check fails, 5 when
    /// none fails but some check is unverified.
    Verify {
        /// A model to verify instead of the kinematic-free automaton: a
        /// model file (MODEL.toml), an SpaceEx model (MODEL.xml, its
        /// namesake .cfg read if present), or a bound model file of the
        /// kinematic-free controller (spec/kinematic-free.toml).
        #[arg(value_name = "MODEL")]
        model: Option<PathBuf>,
        #[command(flatten)]
        options: ModelOptions,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Whose automaton: `paper` verifies the paper's automaton as
        /// printed (the spec without the atoms and resets it marks as ours,
        /// `as_printed` and `addition`); `paper-bounded`, `default` or
        /// `oracle` (the default) the shipped one, with the bend and
        /// re-estimation bounds, which all three run.
        #[arg(long, value_name = "C", value_parser = app::parse_controller)]
        controller: Option<ControllerMode>,
        /// Verify the automaton of another spec file (same atoms, flows and
        /// resets as spec/kinematic-free.toml) instead of the shipped one.
        #[arg(long, value_name = "FILE", hide = true)]
        spec: Option<PathBuf>,
        /// Also write every question the exact decision procedure answered
        /// (sat or unsat) into DIR, one JSON file each with its answer and
        /// certificate (check them with `check-certificates DIR`).
        #[arg(long, value_name = "DIR")]
        certificates: Option<PathBuf>,
        /// Write every question the LP decided as an SMT-LIB 2 file
        /// (DIR/question-NNNN.smt2, with the verifier's answer as its
        /// `:status`) for an outside solver to judge; the count goes to
        /// stderr.
        #[arg(long, value_name = "DIR")]
        smtlib: Option<PathBuf>,
    },
    /// Run a scenario once as written and once per value of each varied
    /// setting, and print how each run ended as a Markdown table.
    ///
    /// Each `--vary KEY=V1;V2` changes one setting of the scenario's
    /// [controller] or [arm] table, one value per run, every other setting
    /// as written: what the outcome owes to a number the paper does not
    /// give. Writes no files.
    Sensitivity {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// The controller (paper, paper-bounded, default or oracle) instead of the
        /// scenario's `[controller] mode`.
        #[arg(long, value_name = "C", value_parser = app::parse_controller)]
        controller: Option<ControllerMode>,
        /// A setting and its values, `;`-separated
        /// (`controller.probe_rad=0.001;0.02`); repeatable.
        #[arg(long, value_name = "KEY=V1;V2", value_parser = app::parse_vary, required = true)]
        vary: Vec<(String, Vec<String>)>,
    },
    /// Where each controller bends on a scenario, against what its
    /// `[reported]` section says a publication saw (Type 2: the paper's
    /// section IV-B): one Markdown row per source with the end, the control
    /// periods and every bend (target, cause, link 1's length before and
    /// after). Writes no files.
    Bends {
        /// The scenario file (TOML), with a `[reported]` section.
        scenario: PathBuf,
        /// The controllers to run, e.g. paper,paper-bounded,default.
        #[arg(long, value_name = "C1,C2", value_delimiter = ',', value_parser = app::parse_controller, default_value = "paper,paper-bounded,default")]
        compare: Vec<ControllerMode>,
    },
    /// Re-check every certificate file (`*.json`) in DIR with the float-free
    /// checker.
    ///
    /// Prints `N certificates checked, M failed`; exit 0 when all pass, 1
    /// when one fails, 2 when a file cannot be read.
    CheckCertificates {
        /// The directory `verify --certificates DIR` wrote.
        #[arg(value_name = "DIR")]
        dir: PathBuf,
    },
    /// Run many random paths in parallel and report success rates.
    ///
    /// A seeded, reproducible mix of paths inside the workspace (half),
    /// paths needing bends and paths beyond reach (a quarter each). The
    /// report gives per kind and controller the success rate (over feasible
    /// paths), control periods, probe moves and bends against the proved
    /// lower bounds and the reference, how the runs ended (q5, q6, or which
    /// budget stopped them), edge coverage, paths per second, and every run
    /// that ended other than as its kind predicts with the command that
    /// replays it.
    ///
    /// Controllers: paper (the paper as printed, whose automaton does not
    /// terminate: a looping run ends by the jump budget), paper-bounded (the
    /// paper's law with our bend and re-estimation bounds), default (ours),
    /// oracle (the default with the true Jacobian from the arm's
    /// kinematics and no probe move: default/oracle is what the estimate
    /// costs; it is no optimum, the path bound is the reference).
    /// With --compare, each controller is compared with those ranked before
    /// it (oracle, paper, paper-bounded), e.g. default/oracle, on the paths
    /// where both ended as predicted.
    ///
    /// The path bound depends on the paths alone, the same for every
    /// controller: the fewest periods a tool that moves at most the step cap
    /// s per period (and only in periods) needs to enter every target's
    /// r_th-ball in order, the larger of ceil(L / s), with L the shortest
    /// visiting path's length certified by its SOCP dual, and the legs'
    /// count. `runs_exceeding_cap` counts the runs with a period over s;
    /// those and runs that probe or bend are held to the bound weakened by
    /// their own motion (`path_bound_for_runs`), and `runs_below_path_bound`
    /// counts runs under what it proves (0 unless it is wrong). The
    /// `consistency` section checks each run's bookkeeping: periods >= the
    /// sum over the targets reached of ceil((|P_j - P_{j-1}| - M_j) / s_j)
    /// from its reach points and motion, probe moves >= 4 (1 + bends) (0
    /// for the oracle). The reference is not a bound: the periods of an
    /// ideal walker that starts each target at the previous one and steps
    /// 3 mm straight at it until within r_th.
    ///
    /// `campaign merge FILE...` combines the JSON reports of all N shards
    /// into the unsharded report (equal but for wall times).
    #[command(after_help = EXIT_CODES)]
    Campaign(CampaignCommand),
    /// Print the automaton of any model as a graph, JSON or Promela, or an
    /// SX model as SX.
    Export {
        /// A model to export instead of the kinematic-free automaton: a
        /// model file (MODEL.toml), an SpaceEx model (MODEL.xml), or a
        /// bound model file of the kinematic-free controller
        /// (spec/kinematic-free.toml).
        #[arg(value_name = "MODEL")]
        model: Option<PathBuf>,
        #[command(flatten)]
        options: ModelOptions,
        /// With --format sx: also write the .cfg to this file.
        #[arg(long, value_name = "FILE", requires = "model")]
        cfg_out: Option<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = ExportFormat::Dot)]
        format: ExportFormat,
        /// Whose automaton: `paper` exports the paper's automaton as
        /// printed (see `verify --controller`); `paper-bounded`, `default`
        /// or `oracle` (the default) the shipped one.
        #[arg(long, value_name = "C", value_parser = app::parse_controller)]
        controller: Option<ControllerMode>,
    },
    /// Simulate a model file or an SpaceEx model from its initial set.
    ///
    /// One run from each vertex of each initial region (of the model
    /// file, or of the .cfg) and from N random points of it (seeded), until
    /// the time horizon or the jump bound; prints each run's mode sequence,
    /// jump times and why it ended, and writes runs.csv and runs.svg (the
    /// output variables over time) to DIR. A bound model file of the
    /// kinematic-free controller runs on the arm and path of `--scenario`
    /// and writes what `run` writes.
    Simulate {
        /// The model: MODEL.toml (a model file, or a bound model file such
        /// as spec/kinematic-free.toml) or MODEL.xml (SpaceEx).
        #[arg(value_name = "MODEL")]
        model: PathBuf,
        #[command(flatten)]
        options: ModelOptions,
        /// Start every run with this variable at this value.
        #[arg(long = "init", value_name = "NAME=VALUE", value_parser = app::parse_assignment, allow_hyphen_values = true)]
        init: Vec<(String, f64)>,
        #[arg(long, value_name = "N", help = format!(
            "Random initial points per initial region [default: {SIMULATE_SAMPLES}]"
        ))]
        samples: Option<usize>,
        #[arg(long, value_name = "S", help = format!(
            "Seed of the random points [default: {SIMULATE_SEED}]"
        ))]
        seed: Option<u64>,
        /// Output directory [default: out/<model name>/].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Print the runs as JSON.
        #[arg(long)]
        json: bool,
        /// For a bound model file of the kinematic-free controller
        /// (spec/kinematic-free.toml): the scenario whose arm and path it
        /// runs on; the run's files are written as `run` writes them.
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
    },
    /// Print the default arm and controller parameters.
    Info {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Positions (mm, world frame) of r0, r3, r4 and the end effector of the
    /// default arm at the given joint values.
    Fk {
        /// Joint values in radians, e.g. --joints=0,-0.5,1.2,0.
        #[arg(long, value_name = "T1,T2,T3,T4", value_parser = app::parse_joints, allow_hyphen_values = true)]
        joints: [f64; 4],
        /// Print JSON: {"r0": [x, y, z], "r3": ..., "r4": ..., "end_effector": ...}.
        #[arg(long)]
        json: bool,
    },
    /// Set-based reachability of an affine hybrid model (SpaceEx XML or a
    /// model file).
    ///
    /// Computes a sound over-approximation of the states reachable from
    /// the initial set up to the horizon (zonotope flowpipes with every
    /// discretisation and rounding error bounded; a set after a jump inside
    /// one explored before is not explored again) and checks it against
    /// the forbidden set, strict constraints as written: `safe` (the
    /// over-approximation never meets it), `safe-bounded` (the same, but
    /// only up to a bound of the tool's own: the jump bound, the segment
    /// cap, or the default horizon when none was given, each named),
    /// `unsafe` (a simulated run enters it, re-checked at half the step,
    /// its entry state re-checked exactly) or `unknown`. Prints the
    /// verdict, the bounds of each variable over the horizon and the time
    /// intervals in which each mode may be active; writes reach.svg (the
    /// flowpipe projected onto the output variables, simulated runs on
    /// top) and reach.json to DIR.
    ///
    /// Exit codes: 0 safe (or no forbidden set), 1 unsafe, 5 unknown, 6
    /// safe-bounded, 2 bad input.
    #[command(after_help = EXIT_CODES)]
    Reach(ReachArgs),
    /// A periodic orbit (limit cycle) of a model through the Poincaré
    /// section just after an edge's reset.
    ///
    /// Newton's method on the return map (the run from a state just after
    /// the edge's reset to the next time it takes the edge, the jump located
    /// to 1e-10 in time by a 1e-3 RK4 step), started from the model's
    /// initial point; prints the state there by variable name, the period,
    /// the Floquet multipliers (eigenvalues of the return map's Jacobian)
    /// and whether the orbit is stable (all inside the unit circle). With
    /// --sweep, the orbit is continued over a parameter and the first value
    /// where it loses stability is located by bisection to 1e-5.
    ///
    /// `cycle merge FILE...` combines the shard reports of
    /// `--sweep ... --segment M --shard K/N --json` into the report of the
    /// unsharded sweep.
    #[command(subcommand_negates_reqs = true)]
    Cycle(CycleCommand),
    /// The default arm as a URDF document (metres, radians).
    Urdf {
        /// Write to FILE instead of standard output.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Args)]
#[command(subcommand_negates_reqs = true)]
struct CycleCommand {
    #[command(subcommand)]
    merge: Option<CycleSub>,
    #[command(flatten)]
    args: Option<hybrid_robot_cli::limit_cycle::CycleArgs>,
    #[command(flatten)]
    options: ModelOptions,
}

#[derive(Debug, Subcommand)]
enum CycleSub {
    /// Combine the shard reports of a sweep into the JSON report the
    /// unsharded sweep (with the same --segment) prints.
    Merge {
        /// The shard reports (from `cycle --sweep ... --shard K/N --json`).
        #[arg(required = true, value_name = "FILE")]
        files: Vec<PathBuf>,
    },
}

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct CampaignCommand {
    #[command(subcommand)]
    merge: Option<CampaignSub>,
    #[command(flatten)]
    flags: CampaignFlags,
}

#[derive(Debug, Subcommand)]
enum CampaignSub {
    /// Combine sharded campaign JSON reports into the one an unsharded run
    /// would give.
    Merge {
        /// The JSON reports (from `campaign --shard K/N --json`).
        #[arg(required = true, value_name = "FILE")]
        files: Vec<PathBuf>,
        /// Print the merged report as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Args)]
struct CampaignFlags {
    #[command(flatten)]
    campaign: CampaignArgs,
    /// Replay one path from its seed (as the report lists it), with its full
    /// trace; exits as `run` does. Needs --kind; --targets as in the campaign.
    #[arg(long, value_name = "SEED", requires = "kind", conflicts_with_all = ["compare", "kinds", "shard", "jobs", "paths"])]
    replay: Option<u64>,
    /// The kind of the replayed path (inside, needs_bend, beyond).
    #[arg(long, value_name = "KIND", value_parser = app::parse_kind, requires = "replay")]
    kind: Option<PathKind>,
    /// The controller of the replay (paper, paper-bounded, default or oracle).
    #[arg(long, value_name = "C", value_parser = app::parse_controller, default_value = "default", requires = "replay")]
    controller: ControllerMode,
    /// With --replay: write the run's files and a scenario.toml that `run`
    /// loads to DIR.
    #[arg(long, value_name = "DIR", requires = "replay")]
    out: Option<PathBuf>,
}

fn dispatch(command: Command) -> Result<Outcome, AppError> {
    match command {
        Command::Run(args) => app::run(&args),
        Command::Sensitivity {
            scenario,
            controller,
            vary,
        } => app::sensitivity(&scenario, controller, &vary),
        Command::Bends { scenario, compare } => app::bends(&scenario, &compare),
        Command::Verify {
            model: Some(spec),
            options,
            json,
            certificates,
            smtlib,
            controller,
            ..
        } if app::is_bound_spec(&spec) => {
            only_models(&spec, &options)?;
            app::verify(
                json,
                Some(&spec),
                as_printed(controller),
                certificates.as_deref(),
                smtlib.as_deref(),
            )
        }
        Command::Verify {
            model: Some(model),
            controller: Some(_),
            ..
        }
        | Command::Export {
            model: Some(model),
            controller: Some(_),
            ..
        } => Err(not_a_controller_model(&model)),
        Command::Verify {
            model: Some(xml),
            options,
            json,
            certificates,
            smtlib,
            ..
        } => app::verify_sx(
            &sx_args(xml, options)?,
            json,
            certificates.as_deref(),
            smtlib.as_deref(),
        ),
        Command::Verify {
            json,
            spec,
            certificates,
            smtlib,
            controller,
            ..
        } => app::verify(
            json,
            spec.as_deref(),
            as_printed(controller),
            certificates.as_deref(),
            smtlib.as_deref(),
        ),
        Command::CheckCertificates { dir } => app::check_certificates(&dir),
        Command::Campaign(c) => match (c.merge, c.flags.replay, c.flags.kind) {
            (Some(CampaignSub::Merge { files, json }), _, _) => app::campaign_merge(&files, json),
            (None, Some(seed), Some(kind)) => app::campaign_replay(&ReplayArgs {
                seed,
                kind,
                targets: c.flags.campaign.targets,
                controller: c.flags.controller,
                out: c.flags.out,
                json: c.flags.campaign.json,
            }),
            (None, _, _) => app::campaign(&CampaignArgs {
                progress: std::io::stderr().is_terminal(),
                ..c.flags.campaign
            }),
        },
        Command::Export {
            model: Some(_),
            cfg_out: Some(_),
            format,
            ..
        } if format != ExportFormat::Sx => Err(AppError::BadInput(
            "--cfg-out goes with --format sx of an SX model".to_string(),
        )),
        Command::Export {
            model: Some(xml),
            options,
            format,
            controller,
            ..
        } if app::is_bound_spec(&xml) => {
            only_models(&xml, &options)?;
            app::export_spec(format, Some(&xml), as_printed(controller))
        }
        Command::Export {
            model: Some(xml),
            options,
            cfg_out,
            format,
            ..
        } => match format {
            ExportFormat::Sx => app::export_sx(&sx_args(xml, options)?, cfg_out.as_deref()),
            _ => app::export_model(&sx_args(xml, options)?, format),
        },
        Command::Export {
            format, controller, ..
        } => app::export_spec(format, None, as_printed(controller)),
        Command::Simulate {
            model,
            options,
            init,
            samples,
            seed,
            out,
            json,
            scenario,
        } if app::is_bound_spec(&model) => {
            only_models(&model, &options)?;
            if samples.is_some() || seed.is_some() {
                return Err(AppError::BadInput(
                    "--samples and --seed draw points of a model file's or SX model's initial \
                     set; a bound model file runs once, on its scenario"
                        .to_string(),
                ));
            }
            if !init.is_empty() {
                return Err(AppError::BadInput(
                    "--init sets a variable of a model file's or SX model's initial set; \
                     a bound model file starts where its scenario's arm is"
                        .to_string(),
                ));
            }
            app::simulate_spec(&model, scenario.as_deref(), out.as_deref(), json)
        }
        Command::Simulate {
            model,
            scenario: Some(_),
            ..
        } => Err(AppError::BadInput(format!(
            "{}: --scenario goes with a bound model file of the kinematic-free controller \
             (spec/kinematic-free.toml); a model file or SX model runs from its initial set",
            model.display()
        ))),
        Command::Simulate {
            model,
            options,
            init,
            samples,
            seed,
            out,
            json,
            scenario: None,
        } => {
            let out = out.unwrap_or_else(|| {
                let stem = model.file_stem().unwrap_or_default().to_string_lossy();
                PathBuf::from("out").join(stem.as_ref())
            });
            app::simulate_sx(
                &sx_args(model, options)?,
                &init,
                samples.unwrap_or(SIMULATE_SAMPLES),
                seed.unwrap_or(SIMULATE_SEED),
                &out,
                json,
            )
        }
        Command::Info { json } => app::info(json),
        Command::Fk { joints, json } => app::fk(joints, json),
        Command::Urdf { out } => app::urdf(out.as_deref()),
        Command::Cycle(c) => match c.merge {
            Some(CycleSub::Merge { files }) => hybrid_robot_cli::limit_cycle::merge(&files),
            None => match c.args {
                Some(args) => hybrid_robot_cli::limit_cycle::cycle(
                    &hybrid_robot_cli::limit_cycle::CycleArgs {
                        options: c.options,
                        ..args
                    },
                ),
                None => Err(AppError::BadInput("cycle: give MODEL --edge LABEL".into())),
            },
        },
        Command::Reach(args) => reachability::reach(&args),
    }
}

/// The model arguments, for a path that names a model file (`.toml`) or
/// an SX model (`.xml`).
fn sx_args(xml: PathBuf, options: ModelOptions) -> Result<app::SxArgs, AppError> {
    if !app::is_sx(&xml) && !app::is_toml(&xml) {
        return Err(AppError::BadInput(format!(
            "{}: not a model (expected MODEL.toml, a model file, or MODEL.xml, an SpaceEx model)",
            xml.display()
        )));
    }
    let ModelOptions { set, cfg, system } = options;
    Ok(app::SxArgs {
        xml,
        cfg,
        system,
        set,
    })
}

/// Refuses the options of model files and SX models (`--set`, `--cfg`,
/// `--system`) on a bound model file, which has none of them.
fn only_models(spec: &std::path::Path, options: &ModelOptions) -> Result<(), AppError> {
    if options.any() {
        return Err(AppError::BadInput(format!(
            "{}: a bound model file (no [model] table) takes no --set, --cfg or --system; \
             those are for model files and SX models",
            spec.display()
        )));
    }
    Ok(())
}

/// Whether `--controller` asks for the paper's automaton as printed.
fn as_printed(controller: Option<ControllerMode>) -> bool {
    controller == Some(ControllerMode::Paper)
}

/// `--controller` with a model file or an SX model, which have no
/// controllers.
fn not_a_controller_model(model: &std::path::Path) -> AppError {
    AppError::BadInput(format!(
        "{}: --controller chooses among the kinematic-free controllers; it goes with          no MODEL or with a bound model file (spec/kinematic-free.toml)",
        model.display()
    ))
}

/// Writes to a stream, ignoring a closed pipe (`hybrid-robot export | head`).
fn emit(mut w: impl Write, text: &str) {
    let _ = w.write_all(text.as_bytes()).and_then(|_| w.flush());
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(outcome) => {
            emit(std::io::stdout().lock(), &outcome.stdout);
            if let Some(err) = &outcome.stderr {
                emit(std::io::stderr().lock(), err);
            }
            ExitCode::from(outcome.status.exit_code())
        }
        Err(e) => {
            emit(std::io::stderr().lock(), &format!("error: {e}\n"));
            ExitCode::from(2)
        }
    }
}
