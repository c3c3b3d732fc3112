//! The page's data block: a [`Scene`] as one JSON object whose per-step
//! columns are little-endian typed arrays in base64.
//!
//! Positions are quantised to 16-bit integers on a grid of [`QUANTUM_MM`]
//! (coarser only when the scene is wider than the grid's 6.5 m reach):
//! `x = origin + quantum * q`. A step of the default arm then costs
//! `(15 spheres + tool + camera point) * 3 * 2 = 102` bytes of positions
//! plus 28 bytes of joints, error, period, jump, target and mode, about
//! 175 bytes in base64, so that a 10,000-period run stays well under 5 MB
//! with the 1 MB of three.js.
//!
//! | key | type | per step |
//! |---|---|---|
//! | `centres` | i16 | `3 (N1 + N2)`: sphere centres, link 1 then link 2 |
//! | `tool` | i16 | 3: the drawn tool point |
//! | `seen` | i16 | 3: the end effector as the camera saw it |
//! | `joints` | f32 | 4, rad |
//! | `error` | f32 | 1, mm |
//! | `period` | u32 | 1 |
//! | `jump` | u32 | 1 |
//! | `target` | u32 | 1 (1-based, 0 when done) |
//! | `mode` | u8 | 1 (1 ... 6 for q1 ... q6) |

use super::scene::Scene;
use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use serde_json::{Value, json};

/// The finest grid of the quantised positions, mm.
pub const QUANTUM_MM: f64 = 0.05;

/// The version of the data block's layout.
pub const FORMAT: u32 = 1;

/// The colours the page draws with, `#rrggbb`: link 1, link 2, and the
/// modes q1 ... q6.
pub mod colours {
    /// Link 1's spheres.
    pub const LINK1: &str = "#f07818";
    /// Link 2's spheres.
    pub const LINK2: &str = "#2a7be4";
    /// The modes q1 ... q6 (JEM, DSM, BOM, reached, done, infeasible).
    pub const MODES: [&str; 6] = [
        "#b04ad8", "#2fb36a", "#e03c3c", "#e6c229", "#20b8c8", "#8a8a8a",
    ];
}

/// The grid of the quantised positions: `x = origin + quantum * q`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// The centre of the scene, mm.
    pub origin: [f64; 3],
    /// The grid step, mm.
    pub quantum: f64,
}

impl Grid {
    /// The grid that holds every point of `scene` in 16 bits.
    pub fn of(scene: &Scene) -> Grid {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut add = |p: &[f64; 3]| {
            for k in 0..3 {
                if p[k].is_finite() {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        };
        add(&scene.base);
        scene.path.iter().for_each(&mut add);
        for s in &scene.steps {
            s.centres.iter().for_each(&mut add);
            add(&s.tool);
            add(&s.seen);
        }
        let mut origin = [0.0; 3];
        let mut half = 0.0f64;
        for k in 0..3 {
            if lo[k] <= hi[k] {
                origin[k] = ((lo[k] + hi[k]) / 2.0).round();
                half = half.max(hi[k] - origin[k]).max(origin[k] - lo[k]);
            }
        }
        Grid {
            origin,
            quantum: QUANTUM_MM.max(half / 32_000.0),
        }
    }

    /// `p` on the grid (a non-finite coordinate becomes `i16::MIN`).
    pub fn quantise(&self, p: &[f64; 3]) -> [i16; 3] {
        let mut q = [0i16; 3];
        for k in 0..3 {
            let v = ((p[k] - self.origin[k]) / self.quantum).round();
            q[k] = if v.is_finite() {
                v.clamp(-32_767.0, 32_767.0) as i16
            } else {
                i16::MIN
            };
        }
        q
    }
}

fn b64(bytes: &[u8]) -> String {
    STANDARD.encode(bytes)
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn point(p: &[f64; 3]) -> Value {
    json!([round3(p[0]), round3(p[1]), round3(p[2])])
}

/// The index of a mode in the `mode` column (1 ... 6).
pub fn mode_code(mode: crate::controller::KfMode) -> u8 {
    crate::controller::KfMode::ALL
        .iter()
        .position(|q| *q == mode)
        .map_or(0, |i| i as u8 + 1)
}

/// The data block of `scene` (see the module docs for the columns).
pub fn data_block(scene: &Scene) -> Value {
    let grid = Grid::of(scene);
    let n = scene.steps.len();
    let per = scene.spheres[0] + scene.spheres[1];
    let mut centres = Vec::with_capacity(n * per * 6);
    let mut tool = Vec::with_capacity(n * 6);
    let mut seen = Vec::with_capacity(n * 6);
    let mut joints = Vec::with_capacity(n * 16);
    let mut error = Vec::with_capacity(n * 4);
    let mut period = Vec::with_capacity(n * 4);
    let mut jump = Vec::with_capacity(n * 4);
    let mut target = Vec::with_capacity(n * 4);
    let mut mode = Vec::with_capacity(n);
    let push3 = |out: &mut Vec<u8>, p: &[f64; 3]| {
        for q in grid.quantise(p) {
            out.extend_from_slice(&q.to_le_bytes());
        }
    };
    for s in &scene.steps {
        for c in s.centres.iter().take(per) {
            push3(&mut centres, c);
        }
        for _ in s.centres.len()..per {
            push3(&mut centres, &[f64::NAN; 3]);
        }
        push3(&mut tool, &s.tool);
        push3(&mut seen, &s.seen);
        for j in s.joints {
            joints.extend_from_slice(&(j as f32).to_le_bytes());
        }
        error.extend_from_slice(&(s.error_mm as f32).to_le_bytes());
        let u32_of = |v: u64| u32::try_from(v).unwrap_or(u32::MAX).to_le_bytes();
        period.extend_from_slice(&u32_of(s.period));
        jump.extend_from_slice(&u32_of(s.jump));
        target.extend_from_slice(&u32_of(s.target as u64));
        mode.push(mode_code(s.mode));
    }
    let bends: Vec<Value> = scene
        .bends
        .iter()
        .map(|b| {
            json!({
                "step": b.step,
                "period": b.period,
                "target": b.target,
                "cause": format!("{:?}", b.cause),
                "before": point(&b.before),
                "after": point(&b.after),
                "l1_mm": [round3(b.l1_mm[0]), round3(b.l1_mm[1])],
            })
        })
        .collect();
    let f = &scene.fidelity;
    json!({
        "format": FORMAT,
        "name": scene.name,
        "controller_mode": scene.controller_mode,
        "final_mode": scene.final_mode,
        "termination": scene.termination,
        "targets_reached": scene.targets_reached,
        "control_periods": scene.control_periods,
        "steps": n,
        "spheres": scene.spheres,
        "radius_mm": scene.sphere_radius_mm,
        "base": point(&scene.base),
        "path": scene.path.iter().map(point).collect::<Vec<_>>(),
        "bends": bends,
        "grid": { "origin": grid.origin, "quantum_mm": grid.quantum },
        "fidelity": {
            "max_tool_gap_mm": f.max_tool_gap_mm,
            "worst_step": f.worst_step,
            "camera_noise_mm": f.camera_noise_mm,
            "bends_matched": f.bends_matched,
            "bends_total": f.bends_total,
            "exact": f.exact(),
        },
        "colours": {
            "link1": colours::LINK1,
            "link2": colours::LINK2,
            "modes": colours::MODES,
        },
        "columns": {
            "centres": b64(&centres),
            "tool": b64(&tool),
            "seen": b64(&seen),
            "joints": b64(&joints),
            "error": b64(&error),
            "period": b64(&period),
            "jump": b64(&jump),
            "target": b64(&target),
            "mode": b64(&mode),
        },
    })
}
