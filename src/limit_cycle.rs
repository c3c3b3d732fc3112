//! `hybrid-robot cycle`: a periodic orbit of any model through the
//! Poincaré section after one edge's reset, its Floquet multipliers, and
//! its continuation over a parameter (see `hybrid_analysis::cycle`).

use crate::app::{AppError, Outcome, Status, SxArgs, fix_initial, load_sx};
use hybrid_analysis::cycle::{self, CycleSettings, Orbit, Sweep, SweepPoint};
use hybrid_automaton::system::Model;
use hybrid_automaton::system::simulate::horizon_of;
use std::fmt::Write as _;
use std::path::PathBuf;

/// What `cycle` was asked (its command line).
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct CycleArgs {
    /// The model: MODEL.toml (a model file) or MODEL.xml (SpaceEx).
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// The edge whose reset the section follows.
    #[arg(long, value_name = "LABEL")]
    pub edge: String,
    /// The model's parameters, `.cfg` and system, as for `verify`. Not
    /// parsed here: the command flattens [`ModelOptions`](crate::app::ModelOptions)
    /// beside an optional `CycleArgs` and moves it in, because clap leaves
    /// the argument group of a struct with a nested flatten empty, and an
    /// optional flatten is then never present.
    #[arg(skip)]
    pub options: crate::app::ModelOptions,
    /// Start Newton's method with this variable at this value (over the
    /// point of the model's first initial region).
    #[arg(long = "init", value_name = "NAME=VALUE", value_parser = crate::app::parse_assignment, allow_hyphen_values = true)]
    pub init: Vec<(String, f64)>,
    /// Continue the orbit over a parameter, e.g. slope=0.009:0.02:0.001.
    #[arg(long, value_name = "NAME=FROM:TO:STEP", value_parser = parse_sweep)]
    pub sweep: Option<SweepArg>,
    /// Restart the continuation every M grid points from the start of point
    /// 0 (so that shards can run independently) [default: never restart].
    #[arg(long, value_name = "M", requires = "sweep", value_parser = clap::value_parser!(u64).range(1..))]
    pub segment: Option<u64>,
    /// Compute only the K-th (1-based) of N contiguous runs of segments of
    /// the sweep and print its shard report (needs --json; N > 1 needs
    /// --segment); `cycle merge` combines the N reports.
    #[arg(long, value_name = "K/N", requires = "sweep")]
    pub shard: Option<hybrid_robot::campaign::Shard>,
    /// Print JSON: {"state": {...}, "period", "multipliers": [[re, im], ...], "stable"}
    /// (with --sweep: {"points": [...], "stability_lost_at"}).
    #[arg(long)]
    pub json: bool,
}

/// `NAME=FROM:TO:STEP`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepArg {
    /// The parameter.
    pub name: String,
    /// First value.
    pub from: f64,
    /// Last value (included when the steps land on it).
    pub to: f64,
    /// Step (positive; the sweep runs from `from` towards `to`).
    pub step: f64,
}

/// Parses `NAME=FROM:TO:STEP`.
pub fn parse_sweep(s: &str) -> Result<SweepArg, String> {
    let (name, range) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=FROM:TO:STEP"))?;
    let parts: Vec<&str> = range.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        return Err(format!("`{s}`: expected NAME=FROM:TO:STEP"));
    };
    let num = |p: &str| {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{s}`: `{p}` is not a number"))
    };
    let (from, to, step) = (num(from)?, num(to)?, num(step)?);
    if step <= 0.0 {
        return Err(format!("`{s}`: the step must be positive"));
    }
    if ((to - from) / step).abs() > 10_000.0 {
        return Err(format!("`{s}`: more than 10,000 points"));
    }
    Ok(SweepArg {
        name: name.trim().to_string(),
        from,
        to,
        step,
    })
}

/// Bisection tolerance of the loss of stability, in the parameter.
pub const STABILITY_TOLERANCE: f64 = 1e-5;

fn model_args(args: &CycleArgs, set: Vec<(String, f64)>) -> SxArgs {
    SxArgs {
        xml: args.model.clone(),
        cfg: args.options.cfg.clone(),
        system: args.options.system.clone(),
        set,
    }
}

/// The start of Newton's method: the point the first initial region
/// fixes (its equalities, `--init` among them; a variable it only bounds
/// starts at the middle of its bounds, or at its one bound; a region that
/// is not a box fixes nothing).
fn start(m: &Model) -> Vec<f64> {
    let n = m.system.variables.len();
    let (lo, hi) = match m.problem.initial.first().map(|r| r.bounds(n)) {
        Some(Ok(b)) => b,
        _ => (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]),
    };
    (0..n)
        .map(|i| match (lo[i].is_finite(), hi[i].is_finite()) {
            (true, true) => 0.5 * (lo[i] + hi[i]),
            (true, false) => lo[i],
            (false, true) => hi[i],
            (false, false) => 0.0,
        })
        .collect()
}

/// `cycle MODEL --edge LABEL`: exit 0 with an orbit (stable or not), 2 when
/// none is found or the input is wrong.
pub fn cycle(args: &CycleArgs) -> Result<Outcome, AppError> {
    let mut m = load_sx(&model_args(args, args.options.set.clone()))?;
    fix_initial(&mut m, &args.init)?;
    let x0 = start(&m);
    let settings = CycleSettings::new(&args.edge, horizon_of(&m));
    let vars = m.system.variables.clone();
    let Some(sw) = &args.sweep else {
        let orbit = cycle::find(&m, &x0, &settings)
            .map_err(|e| AppError::BadInput(format!("{}: {e}", args.model.display())))?;
        let stdout = if args.json {
            let mut s = serde_json::to_string_pretty(&orbit_json(&vars, &orbit))
                .map_err(|e| AppError::BadInput(e.to_string()))?;
            s.push('\n');
            s
        } else {
            let mut s = format!(
                "model `{}`: periodic orbit through the section after `{}`\n",
                m.system.name, args.edge
            );
            orbit_text(&mut s, &vars, &orbit);
            s
        };
        return Ok(Outcome {
            stdout,
            stderr: None,
            status: Status::Ok,
        });
    };
    let mut values = Vec::new();
    let dir = if sw.to >= sw.from { 1.0 } else { -1.0 };
    let mut k = 0u32;
    loop {
        let v = sw.from + dir * f64::from(k) * sw.step;
        if dir * (v - sw.to) > sw.step * 1e-9 {
            break;
        }
        values.push(v);
        k += 1;
    }
    let model_at = |v: f64| -> Result<Model, AppError> {
        let mut set = args.options.set.clone();
        set.retain(|(n, _)| n != &sw.name);
        set.push((sw.name.clone(), v));
        load_sx(&model_args(args, set))
    };
    let segment = args.segment.map(|m| m as usize);
    let shard = args.shard.unwrap_or_default();
    if args.shard.is_some() && !args.json {
        return Err(AppError::BadInput(
            "--shard: a shard report is JSON: add --json".into(),
        ));
    }
    let range = match segment {
        None if shard.count > 1 => {
            return Err(AppError::BadInput(format!(
                "--shard {shard}: a sharded sweep needs --segment M (the continuation must restart where a shard starts)"
            )));
        }
        None => 0..values.len(),
        Some(m) => {
            let segments = values.len().div_ceil(m) as u64;
            if shard.count > segments {
                return Err(AppError::BadInput(format!(
                    "--shard {shard}: the sweep has {} points in {segments} segments of {m}: N must be at most {segments}",
                    values.len()
                )));
            }
            shard_points(values.len(), m, shard)
        }
    };
    let result = match segment {
        None => cycle::sweep(&model_at, &x0, &values, &settings, STABILITY_TOLERANCE)?,
        Some(m) => segmented_sweep(&model_at, &x0, &values, m, range.clone(), &settings)?,
    };
    let stdout = if args.json {
        let mut report = sweep_json(&vars, &sw.name, &result);
        if let Some(m) = segment {
            report["segment"] = serde_json::json!(m);
        }
        if args.shard.is_some() {
            report["shard"] = serde_json::json!({
                "index": shard.index,
                "count": shard.count,
                "first": range.start,
                "points": range.len(),
                "total": values.len(),
            });
            report["sweep"] = serde_json::json!({
                "model": args.model.display().to_string(),
                "edge": args.edge,
                "set": args.options.set,
                "init": args.init,
                "parameter": sw.name,
                "from": sw.from,
                "to": sw.to,
                "step": sw.step,
                "segment": segment,
            });
        }
        let mut s =
            serde_json::to_string_pretty(&report).map_err(|e| AppError::BadInput(e.to_string()))?;
        s.push('\n');
        s
    } else {
        sweep_text(&m.system.name, &args.edge, &vars, &sw.name, &result)
    };
    Ok(Outcome {
        stdout,
        stderr: None,
        status: Status::Ok,
    })
}

fn orbit_json(vars: &[String], o: &Orbit) -> serde_json::Value {
    let state: serde_json::Map<String, serde_json::Value> = vars
        .iter()
        .zip(&o.state)
        .map(|(n, v)| (n.clone(), serde_json::json!(v)))
        .collect();
    serde_json::json!({
        "state": state,
        "period": o.period,
        "multipliers": o.multipliers.iter().map(|(re, im)| [*re, *im]).collect::<Vec<_>>(),
        "spectral_radius": o.spectral_radius(),
        "stable": o.stable,
        "residual": o.residual,
        "newton_steps": o.iterations,
    })
}

fn orbit_text(s: &mut String, vars: &[String], o: &Orbit) {
    for (n, v) in vars.iter().zip(&o.state) {
        let _ = writeln!(s, "  {n:<12} {v:.10}");
    }
    let _ = writeln!(s, "period       {:.10}", o.period);
    let ms: Vec<String> = o
        .multipliers
        .iter()
        .map(|(re, im)| {
            if im.abs() < 1e-12 {
                format!("{re:.6}")
            } else {
                format!(
                    "{re:.6} {} {:.6}i",
                    if *im < 0.0 { '-' } else { '+' },
                    im.abs()
                )
            }
        })
        .collect();
    let _ = writeln!(s, "multipliers  {}", ms.join(", "));
    let _ = writeln!(
        s,
        "stability    {} (largest |multiplier| {:.6})",
        if o.stable { "stable" } else { "unstable" },
        o.spectral_radius()
    );
    let _ = writeln!(
        s,
        "newton       {} steps, residual {:.1e}",
        o.iterations, o.residual
    );
}

fn sweep_json(vars: &[String], name: &str, sw: &Sweep) -> serde_json::Value {
    let points: Vec<serde_json::Value> = sw
        .points
        .iter()
        .map(|p| match &p.orbit {
            Ok(o) => {
                let mut v = orbit_json(vars, o);
                v[name] = serde_json::json!(p.value);
                v
            }
            Err(e) => serde_json::json!({ name: p.value, "error": e.to_string() }),
        })
        .collect();
    serde_json::json!({
        "parameter": name,
        "points": points,
        "stability_lost_at": sw.stability_lost_at,
        "tolerance": STABILITY_TOLERANCE,
    })
}

fn sweep_text(model: &str, edge: &str, vars: &[String], name: &str, sw: &Sweep) -> String {
    let mut s = format!(
        "model `{model}`: periodic orbit through the section after `{edge}`, continued over `{name}`\n"
    );
    let _ = writeln!(
        s,
        "{name:>10}  {}  {:>12}  {:>10}  stable",
        vars.iter()
            .map(|v| format!("{v:>12}"))
            .collect::<Vec<_>>()
            .join("  "),
        "period",
        "max|mult|"
    );
    for p in &sw.points {
        match &p.orbit {
            Ok(o) => {
                let _ = writeln!(
                    s,
                    "{:>10.5}  {}  {:>12.6}  {:>10.6}  {}",
                    p.value,
                    o.state
                        .iter()
                        .map(|v| format!("{v:>12.6}"))
                        .collect::<Vec<_>>()
                        .join("  "),
                    o.period,
                    o.spectral_radius(),
                    if o.stable { "yes" } else { "no" }
                );
            }
            Err(e) => {
                let _ = writeln!(s, "{:>10.5}  no orbit: {e}", p.value);
            }
        }
    }
    match sw.stability_lost_at {
        Some(v) => {
            let _ = writeln!(
                s,
                "stability lost at {name} = {v:.6} (bisection to {STABILITY_TOLERANCE:e})"
            );
        }
        None => {
            let _ = writeln!(s, "stability not lost over the sweep");
        }
    }
    s
}

/// The grid points of shard `shard` of a sweep of `total` points in
/// segments of `m`: a contiguous run of whole segments (shard K of N takes
/// segments `S(K-1)/N .. SK/N` of the `S = ceil(total/m)`).
pub fn shard_points(
    total: usize,
    m: usize,
    shard: hybrid_robot::campaign::Shard,
) -> std::ops::Range<usize> {
    let segments = total.div_ceil(m) as u64;
    let seg = |k: u64| (segments * k / shard.count) as usize;
    let start = (seg(shard.index - 1) * m).min(total);
    let end = (seg(shard.index) * m).min(total);
    start..end
}

/// The continuation over `values[range]`, restarted from `x0` at every
/// multiple of `m` (each point's Newton otherwise starts from the previous
/// orbit), with the first loss of stability between a point of `range` and
/// the next one bisected as `cycle::sweep` does. When the last point of
/// `range` is stable and no loss was found before, the next grid point
/// (the start of the next shard, so from `x0`) is computed too, to decide
/// and bisect a loss that straddles two shards: the shard holding the left
/// point does it.
fn segmented_sweep(
    model_at: &dyn Fn(f64) -> Result<Model, AppError>,
    x0: &[f64],
    values: &[f64],
    m: usize,
    range: std::ops::Range<usize>,
    settings: &CycleSettings,
) -> Result<Sweep, AppError> {
    let mut points: Vec<SweepPoint> = Vec::new();
    let mut guess = x0.to_vec();
    for i in range.clone() {
        if i % m == 0 {
            guess = x0.to_vec();
        }
        let v = values[i];
        let orbit = cycle::find(&model_at(v)?, &guess, settings);
        if let Ok(o) = &orbit {
            guess = o.state.clone();
        }
        points.push(SweepPoint { value: v, orbit });
    }
    let mut stability_lost_at = None;
    for i in 0..points.len() {
        let a = &points[i];
        let Ok(stable_orbit) = &a.orbit else { continue };
        if !stable_orbit.stable {
            continue;
        }
        let next_stable = match points.get(i + 1) {
            Some(b) => matches!(&b.orbit, Ok(o) if o.stable),
            None if range.end < values.len() => {
                // The next shard's first point, a segment start: from x0.
                let b = cycle::find(&model_at(values[range.end])?, x0, settings);
                matches!(b, Ok(o) if o.stable)
            }
            None => true,
        };
        if next_stable {
            continue;
        }
        let hi = values.get(range.start + i + 1).copied().unwrap_or(a.value);
        stability_lost_at = Some(bisect(
            model_at,
            a.value,
            hi,
            &stable_orbit.state,
            settings,
        )?);
        break;
    }
    Ok(Sweep {
        points,
        stability_lost_at,
    })
}

/// The loss of stability between `lo` (stable, orbit through `from`) and
/// `hi` (unstable or no orbit), by bisection to `STABILITY_TOLERANCE`, each
/// Newton started from the last stable orbit (as `cycle::sweep`).
fn bisect(
    model_at: &dyn Fn(f64) -> Result<Model, AppError>,
    mut lo: f64,
    mut hi: f64,
    from: &[f64],
    settings: &CycleSettings,
) -> Result<f64, AppError> {
    let mut from = from.to_vec();
    while (hi - lo).abs() > STABILITY_TOLERANCE {
        let mid = 0.5 * (lo + hi);
        match cycle::find(&model_at(mid)?, &from, settings) {
            Ok(o) if o.stable => {
                lo = mid;
                from = o.state;
            }
            _ => hi = mid,
        }
    }
    Ok(0.5 * (lo + hi))
}

/// A shard report of `cycle --sweep ... --shard K/N --json`.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ShardReport {
    parameter: String,
    points: Vec<serde_json::Value>,
    stability_lost_at: Option<f64>,
    tolerance: f64,
    segment: Option<u64>,
    shard: ShardInfo,
    sweep: serde_json::Value,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ShardInfo {
    index: u64,
    count: u64,
    first: usize,
    points: usize,
    total: usize,
}

/// `cycle merge FILE...`: the shard reports of one sweep combined into the
/// report the unsharded `cycle --sweep ... [--segment M] --json` prints.
/// Refuses (naming the shard and its file) a file that is not a shard
/// report, a shard given twice, a shard of another sweep or split, a shard
/// whose points do not cover its slice, and a missing shard.
pub fn merge(files: &[PathBuf]) -> Result<Outcome, AppError> {
    use hybrid_robot::campaign::Shard;
    use std::collections::BTreeMap;
    let bad = |f: &PathBuf, what: String| AppError::BadInput(format!("{}: {what}", f.display()));
    let mut shards: BTreeMap<u64, (&PathBuf, ShardReport)> = BTreeMap::new();
    let mut first: Option<(&PathBuf, serde_json::Value, u64)> = None;
    for f in files {
        let text = std::fs::read_to_string(f)
            .map_err(|e| bad(f, format!("cannot read the shard report: {e}")))?;
        let r: ShardReport = serde_json::from_str(&text).map_err(|e| {
            bad(
                f,
                format!(
                    "not a shard report (from `cycle --sweep ... --shard K/N --json`): {}",
                    hybrid_automaton::text::one_line(&e.to_string())
                ),
            )
        })?;
        let shard = Shard {
            index: r.shard.index,
            count: r.shard.count,
        };
        if shard.index == 0 || shard.index > shard.count {
            return Err(bad(f, format!("shard {shard}: need 1 <= K <= N")));
        }
        match &first {
            None => first = Some((f, r.sweep.clone(), shard.count)),
            Some((f0, sweep0, count0)) => {
                if *sweep0 != r.sweep {
                    return Err(bad(
                        f,
                        format!(
                            "shard {shard} is of another sweep than {} ({} vs {})",
                            f0.display(),
                            r.sweep,
                            sweep0
                        ),
                    ));
                }
                if *count0 != shard.count {
                    return Err(bad(
                        f,
                        format!(
                            "shard {shard} of a split in {}, but {} is of a split in {count0}",
                            shard.count,
                            f0.display()
                        ),
                    ));
                }
            }
        }
        let m = r.segment.unwrap_or(r.shard.total as u64).max(1) as usize;
        let slice = shard_points(r.shard.total, m, shard);
        if r.shard.first != slice.start
            || r.shard.points != slice.len()
            || r.points.len() != slice.len()
            || !r
                .points
                .iter()
                .all(|p| p.get(&r.parameter).is_some_and(|v| v.is_f64()))
        {
            return Err(bad(
                f,
                format!(
                    "shard {shard} is corrupt: it has {} points, its slice {}..{} of {} has {}",
                    r.points.len(),
                    slice.start,
                    slice.end,
                    r.shard.total,
                    slice.len()
                ),
            ));
        }
        if let Some((other, _)) = shards.get(&shard.index) {
            return Err(bad(
                f,
                format!(
                    "shard {shard} is also {}: give each shard once",
                    other.display()
                ),
            ));
        }
        shards.insert(shard.index, (f, r));
    }
    let Some((_, _, count)) = first else {
        return Err(AppError::BadInput(
            "cycle merge needs at least one shard report".into(),
        ));
    };
    if let Some(k) = (1..=count).find(|k| !shards.contains_key(k)) {
        return Err(AppError::BadInput(format!(
            "shard {k}/{count} missing: given {} shard reports of {count}",
            shards.len()
        )));
    }
    let reports: Vec<ShardReport> = shards.into_values().map(|(_, r)| r).collect();
    let head = &reports[0];
    let mut report = serde_json::json!({
        "parameter": head.parameter,
        "points": reports.iter().flat_map(|r| r.points.iter().cloned()).collect::<Vec<_>>(),
        "stability_lost_at": reports.iter().find_map(|r| r.stability_lost_at),
        "tolerance": head.tolerance,
    });
    if let Some(m) = head.segment {
        report["segment"] = serde_json::json!(m);
    }
    let mut s =
        serde_json::to_string_pretty(&report).map_err(|e| AppError::BadInput(e.to_string()))?;
    s.push('\n');
    Ok(Outcome {
        stdout: s,
        stderr: None,
        status: Status::Ok,
    })
}
