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

use crate::text::one_line;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::de::{DeTable, DeValue};

/// The most targets a scenario may produce (a guard against a typo such as
/// `points = 100000000` eating the machine's memory).
pub const MAX_TARGETS: usize = 1_000_000;

/// Where in a scenario file something is: the file and, when known, the line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The scenario file as given.
    pub file: PathBuf,
    /// 1-based line, when it could be found.
    pub line: Option<usize>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}", one_line(&self.file.display().to_string())),
            None => write!(f, "{}", one_line(&self.file.display().to_string())),
        }
    }
}

/// Everything that can be wrong with a scenario file.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: cannot read the scenario file: {source}", one_line(&file.display().to_string()))]
    Read {
        /// The file.
        file: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{at}: malformed TOML: {}", one_line(message))]
    Syntax {
        /// Where.
        at: Location,
        /// The parser's message.
        message: String,
    },
    /// A key that the scenario (or the overridden struct) does not have.
    #[error(
        "{at}: {}: unknown key (expected one of: {})",
        one_line(field),
        one_line(expected)
    )]
    UnknownKey {
        /// Where.
        at: Location,
        /// Dotted path of the key, e.g. `controller.r_thh`.
        field: String,
        /// The keys allowed there.
        expected: String,
    },
    /// A required key is absent.
    #[error("{at}: {}: missing", one_line(field))]
    Missing {
        /// Where (the enclosing table).
        at: Location,
        /// Dotted path of the missing key.
        field: String,
    },
    /// A value of the wrong type.
    #[error("{at}: {}: {}", one_line(field), one_line(message))]
    WrongType {
        /// Where.
        at: Location,
        /// Dotted path of the value.
        field: String,
        /// What was expected and found.
        message: String,
    },
    /// `nan`, `inf` or a float too large for `f64`.
    #[error(
        "{at}: {}: must be a finite number, got {}",
        one_line(field),
        one_line(value)
    )]
    NonFinite {
        /// Where.
        at: Location,
        /// Dotted path of the value.
        field: String,
        /// The value as written.
        value: String,
    },
    /// A value of the right type outside its allowed range, or values that
    /// contradict each other (also used for the messages of the arm's and
    /// the controller's own `validate()`, see [`Source::invalid`]).
    #[error("{at}: {}: {}", one_line(field), one_line(message))]
    Invalid {
        /// Where.
        at: Location,
        /// Dotted path of the value (or of the table it belongs to).
        field: String,
        /// What is wrong, e.g. `must be positive, got -3`.
        message: String,
    },
}

impl ScenarioError {
    /// The location the error points at (`None` for [`ScenarioError::Read`]).
    pub fn location(&self) -> Option<&Location> {
        match self {
            ScenarioError::Read { .. } => None,
            ScenarioError::Syntax { at, .. }
            | ScenarioError::UnknownKey { at, .. }
            | ScenarioError::Missing { at, .. }
            | ScenarioError::WrongType { at, .. }
            | ScenarioError::NonFinite { at, .. }
            | ScenarioError::Invalid { at, .. } => Some(at),
        }
    }

    /// The dotted field path the error names, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            ScenarioError::Read { .. } | ScenarioError::Syntax { .. } => None,
            ScenarioError::UnknownKey { field, .. }
            | ScenarioError::Missing { field, .. }
            | ScenarioError::WrongType { field, .. }
            | ScenarioError::NonFinite { field, .. }
            | ScenarioError::Invalid { field, .. } => Some(field),
        }
    }
}

/// One key or array element of the parsed file and its byte spans.
#[derive(Debug, Clone)]
struct Entry {
    path: String,
    key: Option<Range<usize>>,
    value: Range<usize>,
}

/// The text of a scenario file reduced to what error messages need: the
/// file name and, for every key and array element, its dotted path and line.
#[derive(Debug, Clone, Default)]
pub struct Source {
    file: PathBuf,
    entries: Vec<Entry>,
    line_starts: Vec<usize>,
    len: usize,
}

impl Source {
    /// A source with no text (for overrides built in code): errors name
    /// `name` and no line.
    pub fn inline(name: &str) -> Source {
        Source {
            file: PathBuf::from(name),
            ..Source::default()
        }
    }

    /// Parses `text` (as the contents of `file`), indexes every key, and
    /// rejects non-finite floats anywhere in it.
    fn parse(file: &Path, text: &str) -> Result<Source, ScenarioError> {
        Source::parse_checked(file, text, true)
    }

    /// [`Source::parse`], optionally accepting non-finite floats (in text
    /// generated from a default, which may hold e.g. an infinite bound).
    fn parse_checked(file: &Path, text: &str, finite_only: bool) -> Result<Source, ScenarioError> {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let mut source = Source {
            file: file.to_path_buf(),
            entries: Vec::new(),
            line_starts,
            len: text.len(),
        };
        let doc = DeTable::parse(text).map_err(|e| ScenarioError::Syntax {
            at: source.at_span(e.span()),
            message: e.message().trim().to_string(),
        })?;
        let mut non_finite = None;
        index_table(doc.get_ref(), "", &mut source.entries, &mut non_finite);
        if let Some((field, span, value)) = non_finite.filter(|_| finite_only) {
            return Err(ScenarioError::NonFinite {
                at: source.at_span(Some(span)),
                field,
                value,
            });
        }
        Ok(source)
    }

    /// The file name used in messages.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// 1-based line of `offset` in the text.
    fn line_at(&self, offset: usize) -> Option<usize> {
        if self.line_starts.is_empty() || offset > self.len {
            return None;
        }
        Some(self.line_starts.partition_point(|&s| s <= offset))
    }

    /// The location of a byte span; a span of the whole document (serde
    /// reports a missing top-level key at `0..0`) has no line.
    fn at_span(&self, span: Option<Range<usize>>) -> Location {
        let line = span
            .filter(|s| s.end > 0 && !(s.start == 0 && s.end >= self.len))
            .and_then(|s| self.line_at(s.start));
        Location {
            file: self.file.clone(),
            line,
        }
    }

    /// The line where `field` (a dotted path such as `controller.r_th` or
    /// `path.generator[2].size`) is written; when the key itself is not in
    /// the file, the line of the nearest enclosing table or array that is.
    pub fn line_of(&self, field: &str) -> Option<usize> {
        let mut path = field;
        loop {
            if let Some(e) = self.entries.iter().find(|e| e.path == path) {
                let span = e.key.clone().unwrap_or_else(|| e.value.clone());
                return self.line_at(span.start);
            }
            let cut = path.rfind(['.', '['])?;
            path = &path[..cut];
        }
    }

    /// The location of `field` (see [`Source::line_of`]).
    pub fn locate(&self, field: &str) -> Location {
        Location {
            file: self.file.clone(),
            line: self.line_of(field),
        }
    }

    /// The dotted path of the innermost key or element whose key or value
    /// contains the whole `span` (none: the top level).
    fn path_at(&self, span: &Range<usize>) -> Option<&str> {
        if span.end == 0 {
            return None; // serde's span for the document itself
        }
        let contains = |r: &Range<usize>| r.start <= span.start && span.end <= r.end;
        self.entries
            .iter()
            .filter_map(|e| {
                let key_hit = e.key.as_ref().filter(|k| contains(k));
                let hit = key_hit.or(Some(&e.value).filter(|v| contains(v)))?;
                Some((hit.end - hit.start, e.path.as_str()))
            })
            .min_by_key(|(width, path)| (*width, std::cmp::Reverse(path.len())))
            .map(|(_, path)| path)
    }

    /// Wraps a validation message about `field` (for instance the message of
    /// `ArmConfig::validate()` about `arm.theta_min`) with the file and, when
    /// the key (or its table) is in the file, its line.
    pub fn invalid(&self, field: &str, message: impl fmt::Display) -> ScenarioError {
        ScenarioError::Invalid {
            at: self.locate(field),
            field: field.to_string(),
            message: message.to_string(),
        }
    }

    /// Turns a serde error from deserialising this text (or, with `prefix`,
    /// a section of it) into a [`ScenarioError`] naming the field.
    fn serde_error(&self, err: &toml::de::Error, prefix: &str, lines: &Source) -> ScenarioError {
        let message = err.message().trim().to_string();
        let at_path = err
            .span()
            .and_then(|s| self.path_at(&s))
            .map(str::to_string);
        let join = |tail: &str| -> String {
            match (prefix.is_empty(), tail.is_empty()) {
                (true, _) => tail.to_string(),
                (false, true) => prefix.to_string(),
                (false, false) => format!("{prefix}.{tail}"),
            }
        };
        let field_here = join(at_path.as_deref().unwrap_or(""));
        let at = if prefix.is_empty() {
            self.at_span(err.span())
        } else {
            lines.locate(&field_here)
        };
        if let Some(rest) = message.strip_prefix("unknown field `") {
            let (_, expected) = rest.split_once('`').unwrap_or((rest, ""));
            let expected = expected
                .trim_start_matches(',')
                .trim()
                .trim_start_matches("expected one of ")
                .trim_start_matches("expected ")
                .replace("` or `", "`, `");
            return ScenarioError::UnknownKey {
                at,
                field: shown_key(field_here),
                expected,
            };
        }
        if let Some(rest) = message.strip_prefix("missing field `") {
            let name = rest.split('`').next().unwrap_or(rest);
            let table = at_path.unwrap_or_default();
            let field = join(&if table.is_empty() {
                name.to_string()
            } else {
                format!("{table}.{name}")
            });
            return ScenarioError::Missing { at, field };
        }
        let field = if field_here.is_empty() {
            "(top level)".to_string()
        } else {
            field_here
        };
        ScenarioError::WrongType { at, field, message }
    }
}

/// The dotted path of `key` in the table at `prefix`, the key written as
/// TOML would: bare when it is a bare key, quoted otherwise (so that `' '`,
/// `'a.b'` and `"a\nb"` are named unambiguously, on one line).
fn join_key(prefix: &str, key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    let key = if bare {
        key.to_string()
    } else {
        let mut quoted = String::from("\"");
        for c in key.chars() {
            match c {
                '"' => quoted.push_str("\\\""),
                '\\' => quoted.push_str("\\\\"),
                '\n' => quoted.push_str("\\n"),
                '\t' => quoted.push_str("\\t"),
                '\r' => quoted.push_str("\\r"),
                c if c.is_control() => quoted.push_str(&format!("\\u{:04X}", c as u32)),
                c => quoted.push(c),
            }
        }
        quoted.push('"');
        quoted
    };
    if prefix.is_empty() {
        key
    } else {
        format!("{prefix}.{key}")
    }
}

type NonFiniteHit = Option<(String, Range<usize>, String)>;

fn index_table(table: &DeTable<'_>, prefix: &str, out: &mut Vec<Entry>, bad: &mut NonFiniteHit) {
    for (key, value) in table.iter() {
        let path = join_key(prefix, key.get_ref());
        out.push(Entry {
            path: path.clone(),
            key: Some(key.span()),
            value: value.span(),
        });
        index_value(value.get_ref(), value.span(), &path, out, bad);
    }
}

fn index_value(
    value: &DeValue<'_>,
    span: Range<usize>,
    path: &str,
    out: &mut Vec<Entry>,
    bad: &mut NonFiniteHit,
) {
    match value {
        DeValue::Table(t) => index_table(t, path, out, bad),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = format!("{path}[{}]", i + 1);
                out.push(Entry {
                    path: p.clone(),
                    key: None,
                    value: item.span(),
                });
                index_value(item.get_ref(), item.span(), &p, out, bad);
            }
        }
        DeValue::Float(f) => {
            let finite = f.as_str().parse::<f64>().is_ok_and(f64::is_finite);
            if !finite && bad.is_none() {
                *bad = Some((path.to_string(), span, f.as_str().to_string()));
            }
        }
        _ => {}
    }
}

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

/// A planar closed shape: a square, a circle or a figure-8.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedShape {
    /// Centre (for the figure-8: the crossing point), world mm.
    pub centre: [f64; 3],
    /// Side of the square, diameter of the circle, diameter of each loop of
    /// the figure-8, mm.
    pub size: f64,
    /// Normal of the plane (any length but zero).
    pub normal: [f64; 3],
    /// Number of distinct targets.
    pub points: usize,
    /// Repeat the first target at the end.
    pub closed: bool,
}

/// One path generator (see the module docs for the exact geometry).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Generator {
    /// A straight segment, both ends included.
    Line {
        /// First target, world mm.
        from: [f64; 3],
        /// Last target, world mm.
        to: [f64; 3],
        /// Number of targets (>= 2).
        points: usize,
    },
    /// A square, counter-clockwise from the `-u -v` corner.
    Square(ClosedShape),
    /// A circle, counter-clockwise from `centre + size/2 u`.
    Circle(ClosedShape),
    /// Two touching loops, starting at the crossing.
    Figure8(ClosedShape),
}

/// The in-plane axes `(u, v)` of a plane with normal `n` (see the module
/// docs); `None` when `n` is zero or not finite.
pub fn plane_axes(n: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
    let norm = dot(n, n).sqrt();
    if !norm.is_finite() || norm < 1e-12 {
        return None;
    }
    let n = scale(n, 1.0 / norm);
    let mut axis = 0;
    for i in 1..3 {
        if n[i].abs() < n[axis].abs() {
            axis = i;
        }
    }
    let mut e = [0.0; 3];
    e[axis] = 1.0;
    let u = sub(e, scale(n, dot(e, n)));
    let u = scale(u, 1.0 / dot(u, u).sqrt());
    let v = cross(n, u);
    Some((u, v))
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// `c + a u + b v`.
fn in_plane(c: [f64; 3], u: [f64; 3], v: [f64; 3], a: f64, b: f64) -> [f64; 3] {
    add(c, add(scale(u, a), scale(v, b)))
}

impl Generator {
    /// The number of targets this generator produces.
    pub fn len(&self) -> usize {
        match self {
            Generator::Line { points, .. } => *points,
            Generator::Square(s) | Generator::Circle(s) | Generator::Figure8(s) => {
                s.points + usize::from(s.closed)
            }
        }
    }

    /// `true` when it produces no target (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The targets, world mm, in tracking order.
    pub fn targets(&self) -> Vec<[f64; 3]> {
        use std::f64::consts::TAU;
        let shape = match self {
            Generator::Line { from, to, points } => {
                let n = *points;
                let d = sub(*to, *from);
                return (0..n)
                    .map(|k| {
                        let s = if n > 1 {
                            k as f64 / (n - 1) as f64
                        } else {
                            0.0
                        };
                        add(*from, scale(d, s))
                    })
                    .collect();
            }
            Generator::Square(s) | Generator::Circle(s) | Generator::Figure8(s) => s,
        };
        let Some((u, v)) = plane_axes(shape.normal) else {
            return Vec::new();
        };
        let (c, size, n) = (shape.centre, shape.size, shape.points);
        let r = size / 2.0;
        let mut out: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let s = k as f64 / n as f64; // fraction of the whole curve
                match self {
                    Generator::Square(_) => {
                        let along = 4.0 * s; // sides travelled
                        let side = (along.floor() as usize).min(3);
                        let t = (along - side as f64) * size;
                        let (a, b) = match side {
                            0 => (-r + t, -r),
                            1 => (r, -r + t),
                            2 => (r - t, r),
                            _ => (-r, r - t),
                        };
                        in_plane(c, u, v, a, b)
                    }
                    Generator::Circle(_) => {
                        let phi = TAU * s;
                        in_plane(c, u, v, r * phi.cos(), r * phi.sin())
                    }
                    _ => {
                        let sigma = 2.0 * s;
                        if sigma < 1.0 {
                            let phi = std::f64::consts::PI + TAU * sigma;
                            in_plane(c, u, v, r + r * phi.cos(), r * phi.sin())
                        } else {
                            let phi = -TAU * (sigma - 1.0);
                            in_plane(c, u, v, -r + r * phi.cos(), r * phi.sin())
                        }
                    }
                }
            })
            .collect();
        if shape.closed
            && let Some(first) = out.first().copied()
        {
            out.push(first);
        }
        out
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

/// `default` with the keys of `table` replaced, checked against `default`'s
/// own shape: `default` is serialised to a TOML table; every key of `table`
/// must exist in it (recursively: nested tables are merged key by key, an
/// array is replaced whole and its elements checked against the default's
/// elements); an integer is accepted where the default has a float; any other
/// change of type is an error. The result is deserialised back into `T`.
///
/// Errors name `section.key` (e.g. `controller.r_th`) and, through `source`,
/// the line where the key is written. Keys whose default is `None` are not
/// serialised and so cannot be overridden (they read as unknown).
/// Validation of the values themselves (e.g. `theta_min` below `theta_max`)
/// is left to `T`'s own `validate()`; wrap its message with
/// [`Source::invalid`].
pub fn apply_overrides<T: Serialize + DeserializeOwned>(
    default: &T,
    table: &toml::Table,
    section: &str,
    source: &Source,
) -> Result<T, ScenarioError> {
    let base = toml::Table::try_from(default).map_err(|e| {
        source.invalid(
            section,
            format!("the default cannot be written as a TOML table: {e}"),
        )
    })?;
    let merged = merge_table(&base, table, section, source)?;
    let text = toml::to_string(&merged).map_err(|e| {
        source.invalid(
            section,
            format!("the overridden values cannot be written as TOML: {e}"),
        )
    })?;
    let generated = Source::parse_checked(Path::new(section), &text, false)?;
    toml::from_str(&text).map_err(|e| generated.serde_error(&e, section, source))
}

fn key_list(t: &toml::Table) -> String {
    t.keys()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a datetime",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

fn merge_table(
    base: &toml::Table,
    over: &toml::Table,
    path: &str,
    source: &Source,
) -> Result<toml::Table, ScenarioError> {
    let mut out = base.clone();
    for (key, value) in over {
        let field = join_key(path, key);
        let Some(template) = base.get(key) else {
            let expected = key_list(base);
            return Err(ScenarioError::UnknownKey {
                at: source.locate(&field),
                field: shown_key(field),
                expected,
            });
        };
        let merged = coerce(template, value, &field, source, true)?;
        out.insert(key.clone(), merged);
    }
    Ok(out)
}

/// `over` checked against the type of `template` (tables merged when
/// `merge`, else checked key by key).
fn coerce(
    template: &toml::Value,
    over: &toml::Value,
    field: &str,
    source: &Source,
    merge: bool,
) -> Result<toml::Value, ScenarioError> {
    use toml::Value as V;
    let wrong = || ScenarioError::WrongType {
        at: source.locate(field),
        field: field.to_string(),
        message: format!(
            "expected {}, found {}",
            type_name(template),
            type_name(over)
        ),
    };
    Ok(match (template, over) {
        (V::Table(t), V::Table(o)) => {
            if merge {
                V::Table(merge_table(t, o, field, source)?)
            } else {
                let mut checked = toml::Table::new();
                for (k, v) in o {
                    let f = join_key(field, k);
                    let Some(tv) = t.get(k) else {
                        let expected = key_list(t);
                        return Err(ScenarioError::UnknownKey {
                            at: source.locate(&f),
                            field: f,
                            expected,
                        });
                    };
                    checked.insert(k.clone(), coerce(tv, v, &f, source, false)?);
                }
                V::Table(checked)
            }
        }
        (V::Array(t), V::Array(o)) => {
            let mut items = Vec::with_capacity(o.len());
            for (i, item) in o.iter().enumerate() {
                let f = format!("{field}[{}]", i + 1);
                match t.get(i).or(t.first()) {
                    Some(tt) => items.push(coerce(tt, item, &f, source, false)?),
                    None => items.push(item.clone()),
                }
            }
            V::Array(items)
        }
        (V::Float(_), V::Integer(i)) => V::Float(*i as f64),
        (V::Float(_), V::Float(f)) if !f.is_finite() => {
            return Err(ScenarioError::NonFinite {
                at: source.locate(field),
                field: field.to_string(),
                value: f.to_string(),
            });
        }
        (V::Float(_), V::Float(_))
        | (V::Integer(_), V::Integer(_))
        | (V::String(_), V::String(_))
        | (V::Boolean(_), V::Boolean(_))
        | (V::Datetime(_), V::Datetime(_)) => over.clone(),
        _ => return Err(wrong()),
    })
}

/// A field path as a message shows it: an empty one is spelt `""`, as TOML
/// writes an empty key, so that the message still names a field.
fn shown_key(field: String) -> String {
    if field.is_empty() {
        "\"\"".to_string()
    } else if let Some(parent) = field.strip_suffix('.') {
        format!("{parent}.\"\"")
    } else {
        field
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }

    #[test]
    fn plane_axes_are_orthonormal_and_right_handed() {
        for n in [
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            [1.0, 1.0, 1.0],
            [-0.3, 0.2, 5.0],
        ] {
            let (u, v) = plane_axes(n).unwrap();
            let nn = scale(n, 1.0 / norm(n));
            assert!((norm(u) - 1.0).abs() < 1e-12);
            assert!((norm(v) - 1.0).abs() < 1e-12);
            assert!(dot(u, v).abs() < 1e-12 && dot(u, nn).abs() < 1e-12);
            let w = cross(u, v);
            assert!(norm(sub(w, nn)) < 1e-12, "u x v = n");
        }
        assert_eq!(
            plane_axes([1.0, 0.0, 0.0]),
            Some(([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]))
        );
        assert!(plane_axes([0.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn keys_that_are_not_bare_are_quoted_in_paths() {
        assert_eq!(join_key("", "controller"), "controller");
        assert_eq!(join_key("arm", "link-1_b"), "arm.link-1_b");
        assert_eq!(join_key("", ""), "\"\"");
        assert_eq!(join_key("arm", " "), "arm.\" \"");
        assert_eq!(join_key("", "a.b"), "\"a.b\"");
        assert_eq!(join_key("", "a\nb\"\\"), "\"a\\nb\\\"\\\\\"");
        assert_eq!(join_key("", "\u{7}é"), "\"\\u0007é\"");
    }

    #[test]
    fn line_at_counts_lines_from_one() {
        let s = Source::parse(Path::new("x.toml"), "a = 1\nb = 2\n\nc = 3\n").unwrap();
        assert_eq!(s.line_of("a"), Some(1));
        assert_eq!(s.line_of("b"), Some(2));
        assert_eq!(s.line_of("c"), Some(4));
        assert_eq!(s.line_of("c.d"), Some(4), "falls back to the parent");
        assert_eq!(s.line_of("zzz"), None);
    }
}
