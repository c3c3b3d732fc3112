//! The `reach` command: an affine hybrid model (a SpaceEx XML file with its
//! `.cfg`) analysed by [`hybrid_analysis::reach`]: the verdict against the
//! forbidden set, the reachable sets' bounds and the modes' activity, as
//! text or JSON, and an SVG of the flowpipe with simulated runs on top.
//!
//! Settings come from the command line, else from the `.cfg`
//! (`time-horizon`, `sampling-time`, `iter-max`, `output-variables`), else
//! the defaults: horizon 10 (the tool's, so a verdict it bounds is
//! `safe-bounded`), step a thousandth of the horizon, no jump bound.

mod figure;
mod json;

use crate::app::{AppError, Outcome, Status};
use hybrid_analysis::reach::import::{self, Imported};
use hybrid_analysis::reach::{
    AffineModel, JumpPolicy, LpUse, ReachOptions, ReachReport, SimOptions, Trajectory, Verdict,
    analyse, simulate,
};
use hybrid_automaton::system::Model;
use hybrid_robot::output;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use figure::reach_figure;
pub use json::report_json;

/// File name of the figure.
pub const REACH_SVG: &str = "reach.svg";
/// File name of the JSON report written next to it.
pub const REACH_JSON: &str = "reach.json";
/// File name of the affine model as analysed (after import), in JSON.
pub const MODEL_JSON: &str = "affine-model.json";

/// Default horizon when neither the command line nor the file gives one
/// (a bound of the tool's: a flowpipe that reaches it makes a `safe`
/// verdict `safe-bounded`).
pub const DEFAULT_HORIZON: f64 = 10.0;
/// Simulated runs drawn on the figure.
pub const FIGURE_RUNS: usize = 12;

/// What `reach` was asked.
// The field docs are the command's `--help` text (plain, not Markdown).
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(Debug, Clone, clap::Args)]
pub struct ReachArgs {
    /// The model: a SpaceEx XML file or a model file (.toml).
    pub model: PathBuf,
    /// The SpaceEx .cfg: initially, forbidden, time-horizon,
    /// sampling-time, iter-max, output-variables.
    #[arg(long, value_name = "FILE.cfg")]
    pub cfg: Option<PathBuf>,
    /// Time horizon [default: the .cfg's time-horizon, else 10, a bound
    /// of the tool's].
    #[arg(long, value_name = "T")]
    pub horizon: Option<f64>,
    /// Time step of the flowpipe [default: the .cfg's sampling-time,
    /// else a thousandth of the horizon].
    #[arg(long, value_name = "DT")]
    pub step: Option<f64>,
    /// Most jumps along a run [default: the .cfg's iter-max, else none
    /// (iter-max = -1 is none)].
    #[arg(long, value_name = "N")]
    pub jumps: Option<usize>,
    /// Variables of the figure: two (a phase plane) or one (over time)
    /// [default: the .cfg's output-variables].
    #[arg(long, value_name = "X,Y", value_delimiter = ',')]
    pub vars: Vec<String>,
    /// Where to use linear programs: never, emptiness (where the cheap
    /// tests leave a guard or forbidden set open), everywhere (also the
    /// jump sets' hulls). Each is sound.
    #[arg(long, value_name = "WHERE", default_value = "emptiness", value_parser = parse_lp)]
    pub lp: LpUse,
    /// Output directory [default: out/<model file stem>/].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the JSON report instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// `--lp WHERE`.
pub fn parse_lp(s: &str) -> Result<LpUse, String> {
    match s {
        "never" => Ok(LpUse::Never),
        "emptiness" => Ok(LpUse::Emptiness),
        "everywhere" => Ok(LpUse::Everywhere),
        _ => Err(format!("`{s}`: expected never, emptiness or everywhere")),
    }
}

/// The model of `args`, with the settings its file asks for.
pub fn load(model: &Path, cfg: Option<&Path>) -> Result<Imported, AppError> {
    let ext = model.extension().and_then(|e| e.to_str()).unwrap_or("");
    match ext {
        "xml" => {
            // The `.cfg` beside the model when none is given, as `verify`
            // and `simulate` read it.
            let beside = model.with_extension("cfg");
            let cfg = cfg.or_else(|| beside.exists().then_some(beside.as_path()));
            let sx =
                Model::load(model, cfg, None).map_err(|e| AppError::BadInput(e.to_string()))?;
            import::from_sx(&model.display().to_string(), &sx)
                .map_err(|e| AppError::BadInput(e.to_string()))
        }
        "toml" => {
            let m = hybrid_automaton::model_file::load(model, &[])
                .map_err(|e| AppError::BadInput(e.to_string()))?;
            import::from_sx(&model.display().to_string(), &m)
                .map_err(|e| AppError::BadInput(e.to_string()))
        }
        _ => Err(AppError::BadInput(format!(
            "{}: reach reads SpaceEx models (.xml, with an optional --cfg) and model files (.toml); this file's extension is {:?}",
            model.display(),
            ext
        ))),
    }
}

fn positive(name: &str, v: f64) -> Result<f64, AppError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(AppError::BadInput(format!(
            "--{name} {v}: must be a positive number"
        )))
    }
}

/// The analysis settings: the command line over the file over the defaults.
/// A horizon from either is the question's; the default is the tool's. The
/// jump bound is the command line's or the file's `iter-max`, else none.
pub fn options(args: &ReachArgs, imported: &Imported) -> Result<ReachOptions, AppError> {
    let (horizon, default_horizon) = match args.horizon.or(imported.horizon) {
        Some(h) if args.horizon.is_some() => (positive("horizon", h)?, false),
        Some(h) => (h, false),
        None => (DEFAULT_HORIZON, true),
    };
    let step = match args.step {
        Some(s) => positive("step", s)?,
        None => imported.step.unwrap_or(horizon / 1000.0),
    };
    Ok(ReachOptions::new(horizon, step)
        .default_horizon(default_horizon)
        .jump_bound(args.jumps.or(imported.max_jumps))
        .lp(args.lp))
}

/// The variables of the figure, by index: `--vars`, else the file's output
/// variables (the first two), else the first two variables.
pub fn figure_vars(args: &ReachArgs, imported: &Imported) -> Result<Vec<usize>, AppError> {
    let model = &imported.model;
    if !args.vars.is_empty() {
        if args.vars.len() > 2 {
            return Err(AppError::BadInput(format!(
                "--vars {}: give one or two variables",
                args.vars.join(",")
            )));
        }
        return args
            .vars
            .iter()
            .map(|v| {
                model.variable_index(v).ok_or_else(|| {
                    AppError::BadInput(format!(
                        "--vars: `{v}` is not a variable of {} (its variables: {})",
                        model.name(),
                        model.variables().join(", ")
                    ))
                })
            })
            .collect();
    }
    let mut v: Vec<usize> = imported.outputs.iter().copied().take(2).collect();
    if v.is_empty() {
        v = (0..model.dim().min(2)).collect();
    }
    Ok(v)
}

/// Runs for the figure: from the center and the corners of each initial
/// set, eager, with the inputs at their centers.
pub fn sample_runs(model: &AffineModel, opts: &ReachOptions, count: usize) -> Vec<Trajectory> {
    let inputs = simulate::center_inputs(model);
    let so = SimOptions::new(opts.step / 4.0, opts.horizon, opts.simulation_jumps())
        .policy(JumpPolicy::Eager);
    let mut out = Vec::new();
    for s in model.initial() {
        let n = s.lo.len();
        let mut starts = vec![
            s.lo.iter()
                .zip(&s.hi)
                .map(|(l, h)| 0.5 * (l + h))
                .collect::<Vec<f64>>(),
        ];
        for c in 0..(1usize << n.min(10)) {
            starts.push(
                (0..n)
                    .map(|i| if (c >> i) & 1 == 1 { s.hi[i] } else { s.lo[i] })
                    .collect(),
            );
        }
        starts.dedup();
        for x0 in starts {
            if out.len() >= count {
                return out;
            }
            if s.constraints.contains(&x0, 0.0) && model.mode(s.mode).invariant.contains(&x0, 0.0) {
                out.push(simulate(model, s.mode, &x0, &inputs, so));
            }
        }
    }
    out
}

/// `reach`: load, analyse, write the figure and the JSON report, print.
/// Exit status: safe 0, unsafe 1, unknown 5, safe-bounded 6 (also without
/// a forbidden set the bounds are printed and the status is 0).
pub fn reach(args: &ReachArgs) -> Result<Outcome, AppError> {
    let imported = load(&args.model, args.cfg.as_deref())?;
    let opts = options(args, &imported)?;
    let vars = figure_vars(args, &imported)?;
    let model = &imported.model;
    let report = analyse(model, &opts).map_err(|e| AppError::BadInput(e.to_string()))?;
    let runs = sample_runs(model, &opts, FIGURE_RUNS);
    let cex_run = match &report.verdict {
        Verdict::Unsafe(cex) => Some(simulate(
            model,
            cex.mode,
            &cex.x0,
            &cex.inputs,
            SimOptions::new(cex.dt, opts.horizon, opts.simulation_jumps())
                .policy(cex.policy)
                .stop_at_forbidden(true),
        )),
        _ => None,
    };
    let svg = reach_figure(model, &report, &opts, &vars, &runs, cex_run.as_ref())
        .map_err(|e| AppError::BadInput(e.to_string()))?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(file_stem(&args.model)));
    let value = report_json(model, &report, &opts, Some(&dir.join(REACH_SVG)));
    let mut text =
        serde_json::to_string_pretty(&value).map_err(|e| AppError::BadInput(e.to_string()))?;
    text.push('\n');
    let mut model_json =
        serde_json::to_string_pretty(model).map_err(|e| AppError::BadInput(e.to_string()))?;
    model_json.push('\n');
    output::write_files(
        &dir,
        &[
            (REACH_SVG, svg.as_bytes()),
            (REACH_JSON, text.as_bytes()),
            (MODEL_JSON, model_json.as_bytes()),
        ],
    )?;
    let stdout = if args.json {
        text
    } else {
        summary(model, &report, &opts, &dir)
    };
    Ok(Outcome {
        stdout,
        stderr: None,
        status: status(&report.verdict),
    })
}

/// The exit status of a verdict.
pub fn status(v: &Verdict) -> Status {
    match v {
        Verdict::Unsafe(_) => Status::VerifyFailed,
        Verdict::Unknown { .. } => Status::VerifyUnverified,
        Verdict::SafeBounded { .. } => Status::ReachBounded,
        _ => Status::Ok,
    }
}

fn file_stem(p: &Path) -> String {
    p.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string()
}

/// The human summary.
pub fn summary(model: &AffineModel, r: &ReachReport, opts: &ReachOptions, dir: &Path) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} (horizon {}{}, step {}, {})",
        model.name(),
        r.verdict.name(),
        opts.horizon,
        if opts.default_horizon {
            " by default"
        } else {
            ""
        },
        opts.step,
        match opts.max_jumps {
            Some(n) => format!("at most {n} jumps"),
            None => "no jump bound".to_string(),
        }
    );
    match &r.verdict {
        Verdict::Unsafe(c) => {
            let path: Vec<String> = c
                .jumps
                .iter()
                .map(|j| format!("{} at t = {:.6}", model.edge(j.edge).label, j.t))
                .collect();
            let x0: Vec<String> = model
                .variables()
                .iter()
                .zip(&c.x0)
                .map(|(v, x)| format!("{v} = {x}"))
                .collect();
            // Every digit: the state printed is the one re-checked exactly.
            let at: Vec<String> = model
                .variables()
                .iter()
                .zip(&c.entry.x)
                .map(|(v, x)| format!("{v} = {x}"))
                .collect();
            let _ = writeln!(
                s,
                "counterexample: from {} in {}, jumps [{}], enters forbidden set #{} at t = {:.6} in {}: {} (RK4 step {}, re-checked at half the step: t = {:.6})",
                x0.join(", "),
                model.mode(c.mode).name,
                path.join(", "),
                c.forbidden,
                c.entry.t,
                model.mode(c.entry.mode).name,
                at.join(", "),
                c.dt,
                c.recheck_t
            );
        }
        Verdict::Unknown { reason } => {
            let _ = writeln!(s, "why: {reason}");
        }
        Verdict::SafeBounded { bounds } => {
            for b in bounds {
                let _ = writeln!(s, "bounded by the {b}");
            }
        }
        _ => {}
    }
    let _ = writeln!(
        s,
        "{} sets in {} flowpipes, {} jumps (from {} guard steps, clustered){}{}{}, {:.3} s",
        r.segments.len(),
        r.flowpipes.len(),
        r.jumps.len(),
        r.guard_steps,
        if r.contained > 0 {
            format!(", {} of them inside sets explored before", r.contained)
        } else {
            String::new()
        },
        if r.jump_bound_reached {
            ", jump bound reached"
        } else {
            ""
        },
        if r.incomplete { ", incomplete" } else { "" },
        r.time_s
    );
    for (v, b) in model.variables().iter().zip(&r.bounds) {
        let _ = writeln!(s, "  {v:>8} in [{:.6}, {:.6}]", b.lo, b.hi);
    }
    for (m, act) in model.modes().iter().zip(&r.activity) {
        let ivs: Vec<String> = act
            .iter()
            .map(|(a, b)| format!("[{a:.3}, {b:.3}]"))
            .collect();
        let _ = writeln!(
            s,
            "  mode {} active in {}",
            m.name,
            if ivs.is_empty() {
                "never".to_string()
            } else {
                ivs.join(" ")
            }
        );
    }
    let _ = writeln!(
        s,
        "wrote {}, {} and {}",
        dir.join(REACH_SVG).display(),
        dir.join(REACH_JSON).display(),
        dir.join(MODEL_JSON).display()
    );
    s
}
