//! `run.mcap`: the run as an MCAP log for Foxglove and the other viewers
//! that read Foxglove's well-known JSON schemas.
//!
//! | topic | schema | messages |
//! |---|---|---|
//! | `/arm` | `foxglove.SceneUpdate` | one per step: the spheres of both links, the base, the tool point and the mode as a text |
//! | `/track` | `foxglove.SceneUpdate` | one per step: the end-effector track so far (at most [`TRACK_POINTS`] points, evenly thinned) |
//! | `/targets` | `foxglove.SceneUpdate` | at the first step and whenever the current target or the bends change: targets (reached, current, pending), the path, the bends' `x_k^-` and `x_k^+` |
//! | `/mode` | `hybrid_robot.Mode` | one per step: the mode as a name and as 1 ... 6 (plottable) |
//! | `/error` | `hybrid_robot.TrackingError` | one per step: `|x_tar - x|` in mm (plottable) |
//! | `/jumps` | `foxglove.Log` | one per discrete transition |
//!
//! Time is counted in control periods: step `k` of period `t` is logged at
//! `t` seconds plus `k` times a spacing (1 microsecond, or less when one
//! period holds more than a million steps), so the log is strictly
//! increasing while periods read as seconds. Positions are in metres
//! (Foxglove's unit; the trace and the page use mm), in the frame `world`.

use super::ReplayError;
use super::pack::{colours, mode_code};
use super::scene::Scene;
use crate::controller::report::{JumpRecord, RunReport};
use mcap::records::{MessageHeader, Metadata};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::Cursor;

/// The file name of the log.
pub const RUN_MCAP: &str = "run.mcap";

/// The largest number of points of the track in one `/track` message.
pub const TRACK_POINTS: usize = 200;

/// Foxglove's `foxglove.SceneUpdate` JSON schema (from `@foxglove/schemas`).
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("../../vendor/foxglove/SceneUpdate.json");
/// Foxglove's `foxglove.Log` JSON schema.
pub const LOG_SCHEMA: &str = include_str!("../../vendor/foxglove/Log.json");

const FRAME: &str = "world";

fn mcap_error(e: impl std::fmt::Display) -> ReplayError {
    ReplayError::Mcap {
        message: e.to_string(),
    }
}

fn stamp(ns: u64) -> Value {
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

/// mm to m, rounded to 0.01 mm.
fn metres(v: f64) -> f64 {
    (v * 100.0).round() / 100_000.0
}

fn vec3(p: &[f64; 3]) -> Value {
    json!({ "x": metres(p[0]), "y": metres(p[1]), "z": metres(p[2]) })
}

fn pose(p: &[f64; 3]) -> Value {
    json!({ "position": vec3(p), "orientation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 } })
}

fn colour(hex: &str, alpha: f64) -> Value {
    let c = |i: usize| {
        hex.get(i..i + 2)
            .and_then(|s| u8::from_str_radix(s, 16).ok())
            .map_or(0.5, |v| v as f64 / 255.0)
    };
    json!({ "r": c(1), "g": c(3), "b": c(5), "a": alpha })
}

fn sphere(p: &[f64; 3], diameter_mm: f64, hex: &str) -> Value {
    let d = metres(diameter_mm);
    json!({ "pose": pose(p), "size": { "x": d, "y": d, "z": d }, "color": colour(hex, 1.0) })
}

fn line(points: &[[f64; 3]], thickness_px: f64, hex: &str) -> Value {
    json!({
        "type": 0,
        "pose": pose(&[0.0; 3]),
        "thickness": thickness_px,
        "scale_invariant": true,
        "points": points.iter().map(vec3).collect::<Vec<_>>(),
        "color": colour(hex, 1.0),
        "colors": [],
        "indices": [],
    })
}

/// One entity with every primitive list present (the schema requires them).
fn entity(ns: u64, id: &str, parts: &[(&str, Vec<Value>)]) -> Value {
    let mut e = json!({
        "timestamp": stamp(ns),
        "frame_id": FRAME,
        "id": id,
        "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": false,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [], "triangles": [], "texts": [], "models": [],
    });
    for (key, values) in parts {
        e[*key] = Value::Array(values.clone());
    }
    e
}

fn update(entities: Vec<Value>) -> Value {
    json!({ "deletions": [], "entities": entities })
}

/// The log time of every step, ns (see the module docs).
pub fn step_times(scene: &Scene) -> Vec<u64> {
    let mut most = 1u64;
    let mut run = 0u64;
    for (i, s) in scene.steps.iter().enumerate() {
        run = if i > 0 && scene.steps[i - 1].period == s.period {
            run + 1
        } else {
            1
        };
        most = most.max(run);
    }
    let spacing = (1_000_000_000 / most).min(1_000);
    let mut times = Vec::with_capacity(scene.steps.len());
    let mut k = 0u64;
    for (i, s) in scene.steps.iter().enumerate() {
        k = if i > 0 && scene.steps[i - 1].period == s.period {
            k + 1
        } else {
            0
        };
        times.push(
            s.period
                .saturating_mul(1_000_000_000)
                .saturating_add(k * spacing),
        );
    }
    times
}

const MODE_NAMES: [&str; 6] = ["JEM", "DSM", "BOM", "reached", "done", "infeasible"];

fn mode_schema() -> Value {
    json!({
        "title": "hybrid_robot.Mode",
        "description": "The mode of the kinematic-free automaton at one step",
        "type": "object",
        "properties": {
            "timestamp": { "type": "object", "properties": {
                "sec": { "type": "integer", "minimum": 0 }, "nsec": { "type": "integer", "minimum": 0 } } },
            "step": { "type": "integer", "description": "index of the step in the trace" },
            "period": { "type": "integer", "description": "control periods elapsed (hybrid time t)" },
            "jump": { "type": "integer", "description": "jumps taken (hybrid time j)" },
            "mode": { "type": "string", "description": "q1 ... q6" },
            "mode_index": { "type": "integer", "description": "1 ... 6 for q1 ... q6" },
            "name": { "type": "string", "description": "JEM, DSM, BOM, reached, done, infeasible" },
            "target": { "type": "integer", "description": "the target tracked, 1-based (0 when done)" }
        },
        "required": ["timestamp", "step", "period", "jump", "mode", "mode_index", "name", "target"]
    })
}

fn error_schema() -> Value {
    json!({
        "title": "hybrid_robot.TrackingError",
        "description": "The tracking error |x_tar - x_cur| (eq. 5) at one step",
        "type": "object",
        "properties": {
            "timestamp": { "type": "object", "properties": {
                "sec": { "type": "integer", "minimum": 0 }, "nsec": { "type": "integer", "minimum": 0 } } },
            "step": { "type": "integer" },
            "period": { "type": "integer" },
            "target": { "type": "integer" },
            "error_mm": { "type": "number", "description": "|x_tar - x_cur|, mm" }
        },
        "required": ["timestamp", "step", "period", "target", "error_mm"]
    })
}

struct Log {
    writer: mcap::Writer<Cursor<Vec<u8>>>,
    sequence: BTreeMap<u16, u32>,
}

impl Log {
    fn channel(&mut self, topic: &str, schema: &str, data: &[u8]) -> Result<u16, ReplayError> {
        let id = self
            .writer
            .add_schema(schema, "jsonschema", data)
            .map_err(mcap_error)?;
        self.writer
            .add_channel(id, topic, "json", &BTreeMap::new())
            .map_err(mcap_error)
    }

    fn write(&mut self, channel: u16, ns: u64, message: &Value) -> Result<(), ReplayError> {
        let seq = self.sequence.entry(channel).or_insert(0);
        let header = MessageHeader {
            channel_id: channel,
            sequence: *seq,
            log_time: ns,
            publish_time: ns,
        };
        *seq += 1;
        let bytes = serde_json::to_vec(message).map_err(mcap_error)?;
        self.writer
            .write_to_known_channel(&header, &bytes)
            .map_err(mcap_error)
    }
}

/// The evenly thinned track up to step `i` (always ending at `i`).
fn thinned(scene: &Scene, i: usize) -> Vec<[f64; 3]> {
    let n = i + 1;
    if n <= TRACK_POINTS {
        return scene.steps[..n].iter().map(|s| s.seen).collect();
    }
    let stride = n.div_ceil(TRACK_POINTS - 1);
    let mut pts: Vec<[f64; 3]> = (0..i)
        .step_by(stride)
        .map(|k| scene.steps[k].seen)
        .collect();
    pts.push(scene.steps[i].seen);
    pts
}

fn targets_update(scene: &Scene, ns: u64, target: usize, bends_done: usize) -> Value {
    let r = scene.sphere_radius_mm;
    let targets: Vec<Value> = scene
        .path
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let c = if target == 0 || k + 1 < target {
                "#2fb36a"
            } else if k + 1 == target {
                "#ffd23f"
            } else {
                "#7d848f"
            };
            sphere(p, (0.56 * r).max(8.0), c)
        })
        .collect();
    let mut marks = Vec::new();
    let mut jumps = Vec::new();
    for b in scene.bends.iter().take(bends_done) {
        marks.push(sphere(&b.before, (0.64 * r).max(10.0), "#ff4d4d"));
        marks.push(sphere(&b.after, (0.64 * r).max(10.0), "#ff9df5"));
        jumps.push(line(&[b.before, b.after], 2.0, "#ff9df5"));
    }
    let mut entities = vec![entity(
        ns,
        "targets",
        &[
            ("spheres", targets),
            ("lines", vec![line(&scene.path, 1.5, "#59606b")]),
        ],
    )];
    entities.push(entity(ns, "bends", &[("spheres", marks), ("lines", jumps)]));
    update(entities)
}

fn jump_message(j: &JumpRecord, ns: u64) -> Value {
    let text = format!(
        "{} at period {} (jump {}): target {}, error {:.3} mm",
        j.edge, j.period, j.jump, j.after.target, j.after.error_mm
    );
    json!({ "timestamp": stamp(ns), "level": 2, "message": text,
            "name": "automaton", "file": "", "line": 0 })
}

/// `run.mcap` of `scene` (and the jumps of `report`), in memory.
pub fn render_mcap(scene: &Scene, report: &RunReport) -> Result<Vec<u8>, ReplayError> {
    let writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .library(concat!("hybrid-robot ", env!("CARGO_PKG_VERSION")))
        .create(Cursor::new(Vec::new()))
        .map_err(mcap_error)?;
    let mut log = Log {
        writer,
        sequence: BTreeMap::new(),
    };
    let scene_schema = SCENE_UPDATE_SCHEMA.as_bytes();
    let arm = log.channel("/arm", "foxglove.SceneUpdate", scene_schema)?;
    let track = log.channel("/track", "foxglove.SceneUpdate", scene_schema)?;
    let targets = log.channel("/targets", "foxglove.SceneUpdate", scene_schema)?;
    let mode = log.channel(
        "/mode",
        "hybrid_robot.Mode",
        mode_schema().to_string().as_bytes(),
    )?;
    let error = log.channel(
        "/error",
        "hybrid_robot.TrackingError",
        error_schema().to_string().as_bytes(),
    )?;
    let jumps = log.channel("/jumps", "foxglove.Log", LOG_SCHEMA.as_bytes())?;

    let times = step_times(scene);
    let r = scene.sphere_radius_mm;
    let n1 = scene.spheres[0];
    let mut shown: Option<(usize, usize)> = None;
    let mut jump_records = report.trace.jumps.iter().peekable();
    for (i, (s, &ns)) in scene.steps.iter().zip(&times).enumerate() {
        // Jumps into this step are logged at its time.
        while let Some(j) = jump_records.next_if(|j| j.jump <= s.jump) {
            log.write(jumps, ns, &jump_message(j, ns))?;
        }
        let bends_done = scene
            .bends
            .iter()
            .filter(|b| b.step.is_some_and(|k| k <= i))
            .count();
        if shown != Some((s.target, bends_done)) {
            log.write(
                targets,
                ns,
                &targets_update(scene, ns, s.target, bends_done),
            )?;
            shown = Some((s.target, bends_done));
        }
        let q = mode_code(s.mode) as usize;
        let mode_colour = colours::MODES.get(q.wrapping_sub(1)).unwrap_or(&"#888888");
        let spheres: Vec<Value> = s
            .centres
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let hex = if k < n1 {
                    colours::LINK1
                } else {
                    colours::LINK2
                };
                sphere(c, 2.0 * r, hex)
            })
            .chain([sphere(&s.tool, 0.7 * r, "#ffffff")])
            .collect();
        let mut chain = vec![scene.base];
        chain.extend(s.centres.iter().copied());
        chain.push(s.tool);
        let label_at = [scene.base[0], scene.base[1], scene.base[2] + 4.0 * r];
        let text = json!({
            "pose": pose(&label_at),
            "billboard": true,
            "font_size": 18.0,
            "scale_invariant": true,
            "color": colour(mode_colour, 1.0),
            "text": format!("{} {} | period {} | target {}", s.mode, MODE_NAMES.get(q.wrapping_sub(1)).unwrap_or(&""), s.period, s.target),
        });
        let base = json!({
            "pose": pose(&scene.base),
            "size": { "x": metres(2.2 * r), "y": metres(2.2 * r), "z": metres(2.2 * r) },
            "color": colour("#8b919b", 1.0),
        });
        let arm_update = update(vec![entity(
            ns,
            "arm",
            &[
                ("spheres", spheres),
                ("lines", vec![line(&chain, 1.5, "#d8d8d8")]),
                ("cubes", vec![base]),
                ("texts", vec![text]),
            ],
        )]);
        log.write(arm, ns, &arm_update)?;
        let track_update = update(vec![entity(
            ns,
            "track",
            &[("lines", vec![line(&thinned(scene, i), 2.0, "#8fd3ff")])],
        )]);
        log.write(track, ns, &track_update)?;
        log.write(
            mode,
            ns,
            &json!({
                "timestamp": stamp(ns), "step": i, "period": s.period, "jump": s.jump,
                "mode": s.mode.id(), "mode_index": q,
                "name": MODE_NAMES.get(q.wrapping_sub(1)).unwrap_or(&""), "target": s.target,
            }),
        )?;
        log.write(
            error,
            ns,
            &json!({
                "timestamp": stamp(ns), "step": i, "period": s.period, "target": s.target,
                "error_mm": if s.error_mm.is_finite() { json!(s.error_mm) } else { Value::Null },
            }),
        )?;
    }
    // Jumps after the last step (into a terminal mode) follow it by 1 us.
    let end = times.last().map_or(0, |t| t + 1_000);
    for j in jump_records {
        log.write(jumps, end, &jump_message(j, end))?;
    }
    let f = &scene.fidelity;
    let metadata = BTreeMap::from([
        ("scenario".to_string(), scene.name.clone()),
        ("controller_mode".to_string(), scene.controller_mode.clone()),
        ("final_mode".to_string(), scene.final_mode.clone()),
        ("termination".to_string(), scene.termination.clone()),
        ("steps".to_string(), scene.steps.len().to_string()),
        (
            "control_periods".to_string(),
            scene.control_periods.to_string(),
        ),
        (
            "time_unit".to_string(),
            "1 s = 1 control period".to_string(),
        ),
        (
            "max_tool_gap_mm".to_string(),
            format!("{}", f.max_tool_gap_mm),
        ),
    ]);
    log.writer
        .write_metadata(&Metadata {
            name: "hybrid-robot run".to_string(),
            metadata,
        })
        .map_err(mcap_error)?;
    log.writer.finish().map_err(mcap_error)?;
    Ok(log.writer.into_inner().into_inner())
}
