//! The inputs of the fuzz targets: `Arbitrary` mirrors of the plain inputs
//! in `hybrid_robot_testkit::fuzzing`, each with the conversion into that input.
//! `Debug` of each mirror prints the converted input, which is a Rust
//! expression that rebuilds it (paste it into `tests/fuzz_regressions.rs`),
//! so `cargo fuzz fmt TARGET ARTIFACT` prints the reproducer.

use arbitrary::Arbitrary;
use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::automaton::Guard;
use hybrid_robot::controller::{ControllerMode, PayloadPlan};
use hybrid_robot_testkit::fuzzing::{
    GuardCase, MAX_GUARD_ATOMS, PARAM_RANGES, PathCase, ScenarioCase, TargetPiece, expand_path,
    params_from_knobs,
};
use std::f64::consts::PI;
use std::fmt;
use std::sync::LazyLock;

/// The default arm, built once.
pub static ARM: LazyLock<DeformableArm> =
    LazyLock::new(|| DeformableArm::new(ArmConfig::default()).expect("the default arm"));

// ------------------------------------------------------------ random_path

/// The largest power of ten a [`RawPiece::Huge`] coordinate reaches:
/// 1e12 mm. The path builder pulls every coordinate onto the controller's
/// edge, `MAX_COORDINATE_MM` (1e6 mm); beyond it the controller refuses the
/// path (two fuzz findings, fixed and replayed in
/// `tests/fuzz_regressions.rs`).
pub const MAX_EXPONENT: u16 = 12;

/// One piece of a path, in raw numbers.
#[derive(Arbitrary, Debug, Clone)]
pub enum RawPiece {
    /// Joints: `i16 / 32768 * 2 pi` each (clamped into the limits).
    Reachable([i16; 4]),
    /// A move of `i16 / 100` mm per axis (up to 327 mm).
    Step([i16; 3]),
    /// A direction and a distance from the base of `u16 / 32` mm (0 to 2 m):
    /// near the base, in reach, beyond.
    FromBase([i8; 3], u16),
    /// A direction and a distance of `L_max1 + L_max2 + i16 / 1000` mm: on
    /// the boundary of eq. 2 (within 33 mm).
    AtReach([i8; 3], i16),
    /// A point anywhere: `i32 / 16` mm per axis (up to 134 km).
    Far([i32; 3]),
    /// A point `10^(u16 % (MAX_EXPONENT + 1))` mm from the origin in a
    /// direction: far beyond reach, up to where numbers overflow.
    Huge(u16, [i8; 3]),
    /// The previous target `u8 % 16` more times.
    Repeat(u8),
    /// `u8 % 64` targets continuing by `i16 / 100` mm per axis.
    Collinear([i16; 3], u8),
}

impl RawPiece {
    fn piece(&self) -> TargetPiece {
        let dir = |d: &[i8; 3]| d.map(f64::from);
        match self {
            RawPiece::Reachable(j) => TargetPiece::Reachable {
                joints: j.map(|v| f64::from(v) / 32768.0 * 2.0 * PI),
            },
            RawPiece::Step(d) => TargetPiece::Step {
                delta_mm: d.map(|v| f64::from(v) / 100.0),
            },
            RawPiece::FromBase(d, r) => TargetPiece::FromBase {
                direction: dir(d),
                distance_mm: f64::from(*r) / 32.0,
            },
            RawPiece::AtReach(d, e) => TargetPiece::FromBase {
                direction: dir(d),
                distance_mm: ARM.l_max1() + ARM.l_max2() + f64::from(*e) / 1000.0,
            },
            RawPiece::Far(p) => TargetPiece::Absolute {
                point_mm: p.map(|v| f64::from(v) / 16.0),
            },
            RawPiece::Huge(e, d) => {
                let scale = 10f64.powi(i32::from(*e % (MAX_EXPONENT + 1)));
                TargetPiece::Absolute {
                    point_mm: d.map(|v| f64::from(v) / 128.0 * scale),
                }
            }
            RawPiece::Repeat(n) => TargetPiece::Repeat {
                times: usize::from(n % 16),
            },
            RawPiece::Collinear(s, n) => TargetPiece::Collinear {
                step_mm: s.map(|v| f64::from(v) / 100.0),
                count: usize::from(n % 64),
            },
        }
    }
}

/// The input of `random_path`.
#[derive(Arbitrary, Clone)]
pub struct RandomPathInput {
    /// The path's pieces (the path is capped at 300 targets).
    pub pieces: Vec<RawPiece>,
    /// `mode = paper` (else `default`).
    pub paper: bool,
    /// One knob per entry of `PARAM_RANGES`, `u16 / 65535`; `None` keeps
    /// the paper's value.
    pub knobs: [Option<u16>; PARAM_RANGES.len()],
    /// Camera noise: sigma `u16 / 65535` mm (up to 1 mm), and the seed.
    pub noise: Option<(u16, u64)>,
    /// A payload: `u16 / 65535 * 5` kg, from the target `1 + u16 % m`.
    pub payload: Option<(u16, u16)>,
}

impl RandomPathInput {
    /// The path case this input describes.
    pub fn case(&self) -> PathCase {
        let pieces: Vec<TargetPiece> = self.pieces.iter().map(RawPiece::piece).collect();
        let targets = expand_path(&ARM, &pieces, 300);
        let m = targets.len();
        let mode = if self.paper {
            ControllerMode::Paper
        } else {
            ControllerMode::Default
        };
        let knobs = self
            .knobs
            .map(|k| k.map_or(-1.0, |k| f64::from(k) / 65535.0));
        PathCase {
            params: params_from_knobs(mode, &knobs),
            camera_noise_mm: self.noise.map_or(0.0, |(s, _)| f64::from(s) / 65535.0),
            camera_seed: self.noise.map_or(0, |(_, seed)| seed),
            payload: self.payload.map(|(kg, at)| PayloadPlan {
                kg: f64::from(kg) / 65535.0 * 5.0,
                from_target: 1 + usize::from(at) % m,
            }),
            targets,
        }
    }
}

impl fmt::Debug for RandomPathInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.case())
    }
}

// ------------------------------------------------------------ scenario_file

/// A value in a generated scenario.
#[derive(Arbitrary, Debug, Clone)]
pub enum RawValue {
    /// A small integer.
    Int(i16),
    /// Any integer.
    BigInt(i64),
    /// A float `i32 / 64`.
    Float(i32),
    /// A float from bits (anything, including NaN and infinities, printed
    /// as TOML would).
    Bits(u64),
    /// A special number: NaN, infinities, out of range, the largest and
    /// smallest floats, huge finite ones, the integer extremes.
    Special(u8),
    /// A boolean.
    Bool(bool),
    /// A string from the scenario's words (shapes, modes), or any string.
    Word(u8),
    /// Any string.
    Str(String),
    /// `[x, y, z]`, `i16 / 4` each.
    Vec3([i16; 3]),
    /// A list of `[x, y, z]`: points near the initial end effector.
    Points(Vec<[i8; 3]>),
    /// An array of values.
    Array(Vec<RawValue>),
    /// A 4x4 matrix: the base frame of eq. 22, each entry perturbed by `i8 / 64`.
    Matrix([i8; 4]),
    /// An inline table `{ key = value, ... }`.
    Inline(Vec<(u8, RawValue)>),
}

const WORDS: &[&str] = &[
    "line", "square", "circle", "figure8", "paper", "default", "Line", "", "q5", "type2", "a/b",
    "..", "fuzz",
];

const SPECIALS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e400",
    "-0.0",
    "1e-400",
    "+inf",
    "-nan",
    "1e300",
    "-1e300",
    "1.7976931348623157e308",
    "5e-324",
    "1e160",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
];

/// Keys per table, plus typos; the generator picks `u8 % len`.
const TABLES: &[(&str, &[&str])] = &[
    ("", &["name", "nmae"]),
    ("path", &["targets", "tagrets"]),
    (
        "path.generator",
        &[
            "shape", "from", "to", "centre", "size", "normal", "points", "closed", "center",
        ],
    ),
    (
        "controller",
        &[
            "mode",
            "r_th_mm",
            "epsilon_max",
            "phi_max_rad",
            "weights",
            "lambda",
            "probe_rad",
            "step_far_mm",
            "step_mid_mm",
            "step_near_mm",
            "max_step_mm",
            "bend_margin_mm",
            "max_bends_per_target",
            "max_estimations_per_target",
            "stall_periods",
            "stall_progress_mm",
            "centring_max_rad",
            "broyden_min_motion_rad",
            "damping",
            "damping_threshold",
            "q2_reset_fraction",
            "r_th",
        ],
    ),
    (
        "controller.bend",
        &[
            "tolerance_mm",
            "max_iterations",
            "trust_region_rad",
            "min_trust_region_rad",
            "shape_change_weight",
        ],
    ),
    (
        "arm",
        &[
            "sphere_radius_mm",
            "tool_offset_mm",
            "base",
            "theta_min",
            "theta_max",
            "theta_initial",
            "spheres",
        ],
    ),
    ("arm.link1", &["spheres", "initial", "limits"]),
    ("arm.link2", &["spheres", "initial", "limits"]),
    ("arm.link1.limits", &["alpha_max", "beta_max", "gamma_max"]),
    (
        "arm.friction",
        &[
            "sphere_mass_kg",
            "static_friction_n",
            "dynamic_friction_n",
            "gravity_m_s2",
            "payload_kg",
        ],
    ),
    ("camera", &["noise_sigma_mm", "seed"]),
    ("payload", &["kg", "from_target"]),
    ("budget", &["max_steps", "max_jumps"]),
];

/// One `key = value` line of a generated scenario.
#[derive(Arbitrary, Debug, Clone)]
pub struct RawEntry {
    /// The table (`u8 % tables`); generator tables are numbered by `copy`.
    pub table: u8,
    /// Which `[[path.generator]]` table (0 to 3).
    pub copy: u8,
    /// The key (`u8 % keys of the table`).
    pub key: u8,
    /// The value.
    pub value: RawValue,
}

/// The input of `scenario_file`: raw text, or a scenario built from tables
/// and keys the format knows (mostly well-formed, often valid).
#[derive(Arbitrary, Clone)]
pub enum ScenarioInput {
    /// Any text.
    Text(String),
    /// Lines grouped into the tables they name.
    Built(Vec<RawEntry>),
}

fn render_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

fn render(v: &RawValue, depth: u32) -> String {
    let near = ARM.points().end_effector;
    match v {
        RawValue::Int(i) => i.to_string(),
        RawValue::BigInt(i) => i.to_string(),
        RawValue::Float(f) => render_f64(f64::from(*f) / 64.0),
        RawValue::Bits(b) => render_f64(f64::from_bits(*b)),
        RawValue::Special(s) => SPECIALS[usize::from(*s) % SPECIALS.len()].into(),
        RawValue::Bool(b) => b.to_string(),
        RawValue::Word(w) => format!("{:?}", WORDS[usize::from(*w) % WORDS.len()]),
        RawValue::Str(s) => format!("{s:?}"),
        RawValue::Vec3(p) => format!(
            "[{}, {}, {}]",
            p[0] as f64 / 4.0,
            p[1] as f64 / 4.0,
            p[2] as f64 / 4.0
        ),
        RawValue::Points(ps) => {
            let items: Vec<String> = ps
                .iter()
                .take(80)
                .map(|p| {
                    format!(
                        "[{}, {}, {}]",
                        render_f64(near.x + f64::from(p[0])),
                        render_f64(near.y + f64::from(p[1])),
                        render_f64(near.z + f64::from(p[2]))
                    )
                })
                .collect();
            format!("[{}]", items.join(", "))
        }
        RawValue::Array(items) if depth < 3 => {
            let items: Vec<String> = items.iter().take(8).map(|v| render(v, depth + 1)).collect();
            format!("[{}]", items.join(", "))
        }
        RawValue::Matrix(d) => {
            let mut m = ArmConfig::default().base;
            for (k, e) in d.iter().enumerate() {
                m[k][k % 4] += f64::from(*e) / 64.0;
            }
            let rows: Vec<String> = m
                .iter()
                .map(|r| format!("[{}]", r.map(render_f64).join(", ")))
                .collect();
            format!("[{}]", rows.join(", "))
        }
        RawValue::Inline(kv) if depth < 3 => {
            let keys = [
                "alpha_max",
                "beta_max",
                "gamma_max",
                "alpha",
                "beta",
                "gamma",
                "x",
            ];
            let items: Vec<String> = kv
                .iter()
                .take(6)
                .map(|(k, v)| {
                    format!(
                        "{} = {}",
                        keys[usize::from(*k) % keys.len()],
                        render(v, depth + 1)
                    )
                })
                .collect();
            format!("{{ {} }}", items.join(", "))
        }
        RawValue::Array(_) | RawValue::Inline(_) => "0".into(),
    }
}

impl ScenarioInput {
    /// The text this input describes.
    pub fn text(&self) -> String {
        match self {
            ScenarioInput::Text(t) => t.clone(),
            ScenarioInput::Built(entries) => {
                // (table header, copy) -> lines, in first-use order.
                let mut tables: Vec<((usize, u8), Vec<String>)> = Vec::new();
                for e in entries.iter().take(64) {
                    let t = usize::from(e.table) % TABLES.len();
                    let (name, keys) = TABLES[t];
                    let copy = if name == "path.generator" {
                        e.copy % 4
                    } else {
                        0
                    };
                    let key = keys[usize::from(e.key) % keys.len()];
                    let line = format!("{key} = {}", render(&e.value, 0));
                    match tables.iter_mut().find(|(k, _)| *k == (t, copy)) {
                        Some((_, lines)) => lines.push(line),
                        None => tables.push(((t, copy), vec![line])),
                    }
                }
                // Top-level keys first, then the tables.
                tables.sort_by_key(|((t, _), _)| *t != 0);
                let mut out = String::new();
                for ((t, _), lines) in &tables {
                    let name = TABLES[*t].0;
                    match name {
                        "" => {}
                        "path.generator" => out.push_str("[[path.generator]]\n"),
                        _ => out.push_str(&format!("[{name}]\n")),
                    }
                    for l in lines {
                        out.push_str(l);
                        out.push('\n');
                    }
                }
                out
            }
        }
    }

    /// The scenario case this input describes.
    pub fn case(&self) -> ScenarioCase {
        ScenarioCase { text: self.text() }
    }
}

impl fmt::Debug for ScenarioInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.case())
    }
}

// ------------------------------------------------------------ guard_expr

/// A guard over atoms `A{u8 % n}`.
#[derive(Arbitrary, Debug, Clone)]
pub enum RawGuard {
    /// `true`.
    True,
    /// `false`.
    False,
    /// An atom.
    Atom(u8),
    /// `!g`.
    Not(Box<RawGuard>),
    /// `a & b`.
    And(Box<RawGuard>, Box<RawGuard>),
    /// `a | b`.
    Or(Box<RawGuard>, Box<RawGuard>),
    /// `a \ b`.
    Diff(Box<RawGuard>, Box<RawGuard>),
}

/// Deepest guard the conversion keeps (deeper subtrees become atoms): at
/// most 2^6 nodes, so one input stays cheap.
pub const MAX_RAW_DEPTH: u32 = 6;

impl RawGuard {
    fn guard(&self, n: usize, depth: u32) -> Guard {
        let atom = |i: u8| Guard::Atom(format!("A{}", usize::from(i) % n));
        let sub = |g: &RawGuard| g.guard(n, depth + 1);
        if depth >= MAX_RAW_DEPTH {
            return match self {
                RawGuard::True => Guard::True,
                RawGuard::False => Guard::False,
                RawGuard::Atom(i) => atom(*i),
                _ => atom(depth as u8),
            };
        }
        match self {
            RawGuard::True => Guard::True,
            RawGuard::False => Guard::False,
            RawGuard::Atom(i) => atom(*i),
            RawGuard::Not(g) => sub(g).not(),
            RawGuard::And(a, b) => sub(a).and(sub(b)),
            RawGuard::Or(a, b) => sub(a).or(sub(b)),
            RawGuard::Diff(a, b) => sub(a).minus(sub(b)),
        }
    }
}

/// The input of `guard_expr`.
#[derive(Arbitrary, Clone)]
pub struct GuardInput {
    /// Atoms: `1 + u8 % 6`.
    pub atoms: u8,
    /// Up to 4 edges (a `true` edge when none), priorities `i8 % 3` or none.
    pub edges: Vec<(RawGuard, Option<i8>)>,
    /// The stay condition.
    pub stay: RawGuard,
    /// Up to 2 relations.
    pub relations: Vec<RawGuard>,
    /// The state (bits of the atoms).
    pub state: u8,
    /// Concrete search: `0`, `16` or `64` states (`u8 % 3`).
    pub search: u8,
    /// Text for the guard parser.
    pub text: String,
}

impl GuardInput {
    /// The guard case this input describes.
    pub fn case(&self) -> GuardCase {
        let n = 1 + usize::from(self.atoms) % MAX_GUARD_ATOMS;
        let mut edges: Vec<(Guard, Option<i32>)> = self
            .edges
            .iter()
            .take(4)
            .map(|(g, p)| (g.guard(n, 1), p.map(|p| i32::from(p % 3))))
            .collect();
        if edges.is_empty() {
            edges.push((Guard::True, None));
        }
        GuardCase {
            atoms: n,
            edges,
            stay: self.stay.guard(n, 1),
            relations: self
                .relations
                .iter()
                .take(2)
                .map(|r| r.guard(n, 1))
                .collect(),
            state: self.state,
            search_cases: [0, 16, 64][usize::from(self.search % 3)],
        }
    }
}

impl fmt::Debug for GuardInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}\n// parser text: {:?}", self.case(), self.text)
    }
}

// ------------------------------------------------------------ sx_file, model_file

/// Runs an imported model briefly (a horizon of 0.5, steps of 0.05, at most
/// 5 jumps, one random start per region), so that a fuzz input costs a
/// bounded time; the run must not panic.
pub fn run_briefly(model: &hybrid_automaton::system::Model) {
    use hybrid_automaton::system::simulate::{SimSettings, simulate};
    let mut short = model.clone();
    short.problem.time_horizon = Some(0.5);
    short.problem.sampling_time = Some(0.05);
    short.problem.iter_max = Some(5);
    let _ = simulate(
        &short,
        SimSettings {
            samples: 1,
            seed: 0,
        },
    );
}
