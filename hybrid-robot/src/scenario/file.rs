//! A scenario file: its sections, read and validated.

use super::MAX_TARGETS;
use super::error::ScenarioError;
use super::generator::{ClosedShape, Generator, plane_axes};
use super::overrides::apply_overrides;
use super::source::Source;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Camera settings (Assumptions 3-4): exact by default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default, expecting = "a table")]
pub struct CameraSettings {
    /// Standard deviation of the Gaussian measurement noise, mm (0 = exact).
    pub noise_sigma_mm: f64,
    /// Seed of the noise.
    pub seed: u64,
}

/// A payload at the end effector, applied from one target on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct PayloadSettings {
    /// Mass, kg.
    pub kg: f64,
    /// The 1-based target from which on it is applied (1 = from the start).
    #[serde(default = "first_target")]
    pub from_target: usize,
}

fn first_target() -> usize {
    1
}

/// Budgets that stop a run; `None` leaves the executor's own default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default, expecting = "a table")]
pub struct BudgetSettings {
    /// Most steps of the modes' flows.
    pub max_steps: Option<u64>,
    /// Most discrete transitions (the Zeno guard).
    pub max_jumps: Option<u64>,
}

/// What a publication reports of this scenario's run, for comparing runs
/// with it (`hybrid-robot bends`): the source, how the run ended and every
/// bend in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct Reported {
    /// Where it is reported (`the paper, section IV-B and Fig. 5`).
    pub source: String,
    /// The mode the reported run ended in (`q5`), if the source says.
    #[serde(default)]
    pub end: Option<crate::controller::KfMode>,
    /// The bends, in order.
    #[serde(default)]
    pub bends: Vec<ReportedBend>,
}

/// One reported bend.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct ReportedBend {
    /// The target being tracked, 1-based.
    pub target: usize,
    /// What caused it.
    pub cause: crate::controller::BendCause,
    /// How link 1's length changed.
    pub l1: LengthChange,
}

/// How a bend changed link 1's length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthChange {
    /// Shortened.
    Shorter,
    /// Lengthened.
    Longer,
    /// Left as it was (within [`LengthChange::SAME_MM`]).
    Same,
}

impl LengthChange {
    /// Changes of link 1's length below this count as none, mm.
    pub const SAME_MM: f64 = 0.05;

    /// The change from `before` to `after`, mm.
    pub fn of(before: f64, after: f64) -> LengthChange {
        if (after - before).abs() < LengthChange::SAME_MM {
            LengthChange::Same
        } else if after < before {
            LengthChange::Shorter
        } else {
            LengthChange::Longer
        }
    }

    /// `shorter`, `longer` or `same`.
    pub fn word(self) -> &'static str {
        match self {
            LengthChange::Shorter => "shorter",
            LengthChange::Longer => "longer",
            LengthChange::Same => "same",
        }
    }
}

/// How the path was given.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PathSpec {
    /// An explicit list of targets, world mm.
    Targets(Vec<[f64; 3]>),
    /// Generators, concatenated in order.
    Generators(Vec<Generator>),
}

/// A parsed and validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (the file stem unless the file sets `name`); used for the
    /// default output directory `out/<name>/`.
    pub name: String,
    /// The path as written.
    pub path: PathSpec,
    /// The targets `x_tar1 ... x_tarM`, world mm (the path expanded).
    pub targets: Vec<[f64; 3]>,
    /// Overrides of the controller's parameters, as written (apply with
    /// [`Scenario::controller_with`]).
    pub controller: toml::Table,
    /// Overrides of the arm's configuration, as written (apply with
    /// [`Scenario::arm_with`]).
    pub arm: toml::Table,
    /// Camera noise.
    pub camera: CameraSettings,
    /// Optional payload.
    pub payload: Option<PayloadSettings>,
    /// Budgets.
    pub budget: BudgetSettings,
    /// What a publication reports of this run, if the file says.
    pub reported: Option<Reported>,
    /// File name and line index, for messages about this scenario.
    pub source: Source,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a scenario table")]
struct RawScenario {
    name: Option<String>,
    path: RawPath,
    controller: Option<toml::Table>,
    arm: Option<toml::Table>,
    camera: Option<CameraSettings>,
    payload: Option<PayloadSettings>,
    budget: Option<BudgetSettings>,
    reported: Option<Reported>,
}

#[derive(Debug, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a table with `targets` or `[[path.generator]]` tables"
)]
struct RawPath {
    targets: Option<Vec<[f64; 3]>>,
    generator: Option<Vec<RawGenerator>>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum ShapeKind {
    Line,
    Square,
    Circle,
    Figure8,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a generator table")]
struct RawGenerator {
    shape: ShapeKind,
    from: Option<[f64; 3]>,
    to: Option<[f64; 3]>,
    centre: Option<[f64; 3]>,
    size: Option<f64>,
    normal: Option<[f64; 3]>,
    points: i64,
    closed: Option<bool>,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(file: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(file).map_err(|source| ScenarioError::Read {
            file: file.to_path_buf(),
            source,
        })?;
        Scenario::from_toml_str(&text, file)
    }

    /// Parses and validates `text` as the contents of `file` (used in
    /// messages and for the default name).
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Scenario, ScenarioError> {
        let source = Source::parse(file, text)?;
        let raw: RawScenario =
            toml::from_str(text).map_err(|e| source.serde_error(&e, "", &source))?;
        let name = match raw.name {
            Some(name) => {
                check_name(&name).map_err(|m| source.invalid("name", m))?;
                name
            }
            None => {
                let stem = file
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                check_name(&stem).map_err(|m| {
                    source.invalid("name", format!("the file stem `{stem}` {m}; set `name`"))
                })?;
                stem
            }
        };
        let path = build_path(raw.path, &source)?;
        let targets = match &path {
            PathSpec::Targets(t) => t.clone(),
            PathSpec::Generators(g) => g.iter().flat_map(Generator::targets).collect(),
        };
        let camera = raw.camera.unwrap_or_default();
        if camera.noise_sigma_mm < 0.0 {
            return Err(source.invalid(
                "camera.noise_sigma_mm",
                format!("must not be negative, got {}", camera.noise_sigma_mm),
            ));
        }
        if let Some(p) = &raw.payload {
            if p.kg < 0.0 {
                return Err(
                    source.invalid("payload.kg", format!("must not be negative, got {}", p.kg))
                );
            }
            if p.from_target == 0 || p.from_target > targets.len() {
                return Err(source.invalid(
                    "payload.from_target",
                    format!(
                        "must be a target of the path (1 to {}), got {}",
                        targets.len(),
                        p.from_target
                    ),
                ));
            }
        }
        if let Some(r) = &raw.reported {
            for (k, bend) in r.bends.iter().enumerate() {
                if bend.target == 0 || bend.target > targets.len() {
                    return Err(source.invalid(
                        &format!("reported.bends[{k}].target"),
                        format!(
                            "must be a target of the path (1 to {}), got {}",
                            targets.len(),
                            bend.target
                        ),
                    ));
                }
            }
        }
        let budget = raw.budget.unwrap_or_default();
        for (field, value) in [
            ("budget.max_steps", budget.max_steps),
            ("budget.max_jumps", budget.max_jumps),
        ] {
            if value == Some(0) {
                return Err(source.invalid(field, "must be positive, got 0"));
            }
        }
        Ok(Scenario {
            name,
            path,
            targets,
            controller: raw.controller.unwrap_or_default(),
            arm: raw.arm.unwrap_or_default(),
            camera,
            payload: raw.payload,
            budget,
            reported: raw.reported,
            source,
        })
    }

    /// The controller's parameters: `default` with this scenario's
    /// `[controller]` table applied (see [`apply_overrides`]).
    pub fn controller_with<T: Serialize + DeserializeOwned>(
        &self,
        default: &T,
    ) -> Result<T, ScenarioError> {
        apply_overrides(default, &self.controller, "controller", &self.source)
    }

    /// Sets `key` (`controller.probe_rad`, `arm.tool_offset_mm`,
    /// `controller.bend.max_iterations`) to `value`, a TOML value (`0.001`,
    /// `[0.0, 0.0, 30.0]`, `true`), as if the file wrote it in its
    /// `[controller]` or `[arm]` table. Whether the key exists and the value
    /// has its type is checked where the tables are applied
    /// ([`Scenario::run_config`]), like a key of the file.
    ///
    /// # Errors
    ///
    /// A key outside `controller.` and `arm.`, or a value that is no TOML
    /// value, naming the key.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ScenarioError> {
        // A bare word (`mm`, `paper`) is a string, so that a shell needs no
        // quotes for it; anything else is read as a TOML value.
        let bare = !value.is_empty()
            && value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            && value.starts_with(|c: char| c.is_ascii_alphabetic())
            && !matches!(value, "true" | "false" | "inf" | "nan");
        let text = if bare {
            format!("v = \"{value}\"")
        } else {
            format!("v = {value}")
        };
        let parsed: toml::Table = toml::from_str(&text).map_err(|_| {
            self.source.invalid(
                key,
                format!(
                    "`{value}` is not a TOML value (a number, array, table, true, false or a bare word)"
                ),
            )
        })?;
        let Some(value) = parsed.get("v").cloned() else {
            return Err(self.source.invalid(key, "no value".to_string()));
        };
        let mut parts = key.split('.');
        let table = match parts.next() {
            Some("controller") => &mut self.controller,
            Some("arm") => &mut self.arm,
            _ => {
                return Err(self.source.invalid(
                    key,
                    "a setting is `controller.KEY` or `arm.KEY`".to_string(),
                ));
            }
        };
        let path: Vec<&str> = parts.collect();
        let Some((last, inner)) = path.split_last() else {
            return Err(self
                .source
                .invalid(key, "no key after the section".to_string()));
        };
        let mut at = table;
        for name in inner {
            let entry = at
                .entry(name.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let toml::Value::Table(t) = entry else {
                return Err(self.source.invalid(key, format!("`{name}` is not a table")));
            };
            at = t;
        }
        at.insert(last.to_string(), value);
        Ok(())
    }

    /// The arm's configuration: `default` with this scenario's `[arm]` table
    /// applied (see [`apply_overrides`]).
    pub fn arm_with<T: Serialize + DeserializeOwned>(
        &self,
        default: &T,
    ) -> Result<T, ScenarioError> {
        apply_overrides(default, &self.arm, "arm", &self.source)
    }
}

/// A name must be usable as one directory name under `out/`.
fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("must not be empty".into());
    }
    if name == "." || name == ".." {
        return Err(format!("must not be `{name}`"));
    }
    if name.len() > 100 {
        return Err(format!("must be at most 100 bytes, got {}", name.len()));
    }
    if let Some(c) = name
        .chars()
        .find(|c| matches!(c, '/' | '\\' | ':') || c.is_control())
    {
        return Err(format!(
            "must be usable as a directory name, but contains {c:?}"
        ));
    }
    Ok(())
}

fn build_path(raw: RawPath, source: &Source) -> Result<PathSpec, ScenarioError> {
    let spec = match (raw.targets, raw.generator) {
        (Some(_), Some(_)) => {
            return Err(source.invalid(
                "path",
                "give either `targets` or `[[path.generator]]` tables, not both",
            ));
        }
        (None, None) => {
            return Err(source.invalid(
                "path",
                "the path is empty: give `targets` or `[[path.generator]]` tables",
            ));
        }
        (Some(t), None) => {
            if t.is_empty() {
                return Err(source.invalid("path.targets", "the path is empty"));
            }
            if t.len() > MAX_TARGETS {
                return Err(source.invalid(
                    "path.targets",
                    format!("at most {MAX_TARGETS} targets, got {}", t.len()),
                ));
            }
            PathSpec::Targets(t)
        }
        (None, Some(g)) => {
            if g.is_empty() {
                return Err(source.invalid("path.generator", "the path is empty"));
            }
            let mut out = Vec::with_capacity(g.len());
            let mut total = 0usize;
            for (i, raw) in g.into_iter().enumerate() {
                let generator =
                    build_generator(raw, &format!("path.generator[{}]", i + 1), source)?;
                total = total.saturating_add(generator.len());
                if total > MAX_TARGETS {
                    return Err(source.invalid(
                        &format!("path.generator[{}].points", i + 1),
                        format!("the path would have more than {MAX_TARGETS} targets"),
                    ));
                }
                out.push(generator);
            }
            PathSpec::Generators(out)
        }
    };
    Ok(spec)
}

fn build_generator(
    raw: RawGenerator,
    at: &str,
    source: &Source,
) -> Result<Generator, ScenarioError> {
    let field = |name: &str| format!("{at}.{name}");
    let kind = raw.shape;
    let shape_name = match kind {
        ShapeKind::Line => "line",
        ShapeKind::Square => "square",
        ShapeKind::Circle => "circle",
        ShapeKind::Figure8 => "figure8",
    };
    let unused = |name: &str, present: bool| -> Result<(), ScenarioError> {
        if present {
            Err(source.invalid(&field(name), format!("not used by shape `{shape_name}`")))
        } else {
            Ok(())
        }
    };
    let needed = |name: &str| ScenarioError::Missing {
        at: source.locate(at),
        field: field(name),
    };
    let min_points: i64 = if matches!(kind, ShapeKind::Line) {
        2
    } else {
        3
    };
    if raw.points < min_points {
        let why = if raw.points <= 0 {
            format!("must be positive, got {}", raw.points)
        } else {
            format!(
                "shape `{shape_name}` needs at least {min_points}, got {}",
                raw.points
            )
        };
        return Err(source.invalid(&field("points"), why));
    }
    let points = usize::try_from(raw.points)
        .ok()
        .filter(|&p| p <= MAX_TARGETS)
        .ok_or_else(|| {
            source.invalid(
                &field("points"),
                format!("at most {MAX_TARGETS}, got {}", raw.points),
            )
        })?;
    if let ShapeKind::Line = kind {
        unused("centre", raw.centre.is_some())?;
        unused("size", raw.size.is_some())?;
        unused("normal", raw.normal.is_some())?;
        unused("closed", raw.closed.is_some())?;
        let from = raw.from.ok_or_else(|| needed("from"))?;
        let to = raw.to.ok_or_else(|| needed("to"))?;
        if from == to {
            return Err(
                source.invalid(&field("to"), "the line has zero length: `from` equals `to`")
            );
        }
        return Ok(Generator::Line { from, to, points });
    }
    unused("from", raw.from.is_some())?;
    unused("to", raw.to.is_some())?;
    let centre = raw.centre.ok_or_else(|| needed("centre"))?;
    let size = raw.size.ok_or_else(|| needed("size"))?;
    let normal = raw.normal.ok_or_else(|| needed("normal"))?;
    if size <= 0.0 {
        return Err(source.invalid(&field("size"), format!("must be positive, got {size}")));
    }
    if plane_axes(normal).is_none() {
        return Err(source.invalid(&field("normal"), "must not be the zero vector"));
    }
    let shape = ClosedShape {
        centre,
        size,
        normal,
        points,
        closed: raw.closed.unwrap_or(false),
    };
    Ok(match kind {
        ShapeKind::Square => Generator::Square(shape),
        ShapeKind::Circle => Generator::Circle(shape),
        _ => Generator::Figure8(shape),
    })
}
