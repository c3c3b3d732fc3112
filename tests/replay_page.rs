//! `replay.html` without a browser: the data block decodes to the run's
//! steps, the drawn arm is the plant's, the page names no network URL,
//! and a 10,000-step run stays under 5 MB.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use hybrid_robot::arm::LinkId;
use hybrid_robot::controller::report::{PeriodRecord, RunReport};
use hybrid_robot::replay::{Scene, page, render_page};
use hybrid_robot::scenario::Scenario;
use hybrid_robot::{KfMode, RunConfig, run};
use hybrid_robot_cli::app::{self, RunArgs};
use nalgebra::Vector4;
use serde_json::Value;
use std::path::Path;

fn type2() -> (RunConfig, hybrid_robot::controller::Outcome) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/scenarios/type2-long-line.toml");
    let cfg = Scenario::load(&file).unwrap().run_config().unwrap();
    let out = run(&cfg).unwrap();
    (cfg, out)
}

/// The text of the element `<script ... id="ID">`.
fn element<'a>(html: &'a str, open: &str) -> &'a str {
    let start = html.find(open).unwrap_or_else(|| panic!("no {open}")) + open.len();
    let end = html[start..].find("</script>").unwrap() + start;
    &html[start..end]
}

fn data_block(html: &str) -> Value {
    serde_json::from_str(element(
        html,
        "<script type=\"application/json\" id=\"replay-data\">",
    ))
    .unwrap()
}

fn column(block: &Value, name: &str) -> Vec<u8> {
    STANDARD
        .decode(block["columns"][name].as_str().unwrap())
        .unwrap()
}

fn u32s(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Positions of a quantised column, mm.
fn points(block: &Value, name: &str) -> Vec<[f64; 3]> {
    let origin: Vec<f64> = block["grid"]["origin"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let q = block["grid"]["quantum_mm"].as_f64().unwrap();
    column(block, name)
        .chunks_exact(6)
        .map(|c| {
            let v = |k: usize| i16::from_le_bytes([c[2 * k], c[2 * k + 1]]) as f64;
            [
                origin[0] + q * v(0),
                origin[1] + q * v(1),
                origin[2] + q * v(2),
            ]
        })
        .collect()
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn the_data_block_decodes_to_the_runs_steps() {
    let (cfg, out) = type2();
    let report = &out.report;
    let steps = &report.trace.steps;
    let html = render_page(&Scene::from_run(&cfg, report).unwrap());
    let block = data_block(&html);
    assert_eq!(block["steps"].as_u64().unwrap() as usize, steps.len());
    assert_eq!(block["spheres"], serde_json::json!([10, 5]));
    assert_eq!(
        block["control_periods"].as_u64(),
        Some(report.summary.control_periods)
    );
    let period = u32s(&column(&block, "period"));
    let jump = u32s(&column(&block, "jump"));
    let target = u32s(&column(&block, "target"));
    let mode = column(&block, "mode");
    let error = f32s(&column(&block, "error"));
    let joints = f32s(&column(&block, "joints"));
    let seen = points(&block, "seen");
    let centres = points(&block, "centres");
    assert_eq!(centres.len(), 15 * steps.len());
    let quantum = block["grid"]["quantum_mm"].as_f64().unwrap();
    assert!(quantum <= 0.05, "{quantum}");
    let modes = ["q1", "q2", "q3", "q4", "q5", "q6"];
    for (i, s) in steps.iter().enumerate() {
        assert_eq!(period[i] as u64, s.period, "step {i}");
        assert_eq!(jump[i] as u64, s.jump, "step {i}");
        assert_eq!(target[i] as usize, s.target, "step {i}");
        assert_eq!(modes[mode[i] as usize - 1], s.mode.id(), "step {i}");
        assert!((error[i] as f64 - s.error_mm).abs() < 1e-4, "step {i}");
        for k in 0..4 {
            assert!((joints[4 * i + k] as f64 - s.joints[k]).abs() < 1e-6);
        }
        // Quantised to the grid: within half a step on each axis.
        assert!(
            dist(&seen[i], &s.end_effector) <= quantum * 0.87,
            "step {i}"
        );
    }
    // The last step's spheres are the plant's at the end of the run.
    let last = steps.len() - 1;
    let arm = &out.state.plant().arm;
    let frames = arm.frames_at(&Vector4::from(steps[last].joints));
    for (k, c) in frames.sphere_centres().enumerate() {
        let c = [c.x, c.y, c.z];
        assert!(
            dist(&centres[15 * last + k], &c) <= quantum * 0.87,
            "sphere {k}"
        );
    }
    // Every bend is marked at the step that bent.
    let bends = block["bends"].as_array().unwrap();
    assert_eq!(bends.len(), report.summary.bends.len());
    assert!(!bends.is_empty(), "Type 2 bends");
    for (b, rec) in bends.iter().zip(&report.summary.bends) {
        let step = b["step"].as_u64().unwrap() as usize;
        assert_eq!(steps[step].mode, KfMode::Q3);
        assert_eq!(steps[step].period, rec.period);
        assert_eq!(b["target"].as_u64(), Some(rec.target as u64));
    }
}

#[test]
fn with_an_exact_camera_the_drawn_arm_is_the_plants() {
    let (cfg, out) = type2();
    let scene = Scene::from_run(&cfg, &out.report).unwrap();
    let f = scene.fidelity;
    assert_eq!(f.bends_total, out.report.summary.bends.len());
    assert_eq!(f.bends_matched, f.bends_total, "{f:?}");
    assert!(f.max_tool_gap_mm < 1e-6, "{f:?}");
    assert!(f.exact());
    // The rebuilt link 1 ends the run in the plant's shape.
    let last = scene.steps.last().unwrap();
    let plant = out.state.plant().arm.frames_at(&Vector4::from(last.joints));
    for (k, c) in plant.link(LinkId::Link1).iter().skip(1).enumerate() {
        let d = dist(
            &last.centres[k],
            &[c.translation.x, c.translation.y, c.translation.z],
        );
        assert!(d < 1e-9, "sphere {k}: {d} mm");
    }
}

#[test]
fn a_noisy_camera_is_measured_not_hidden() {
    let (mut cfg, _) = type2();
    cfg.camera_noise_mm = 0.5;
    cfg.camera_seed = 7;
    let out = run(&cfg).unwrap();
    let scene = Scene::from_run(&cfg, &out.report).unwrap();
    let f = scene.fidelity;
    // The camera's own noise is in the gap: it cannot be below it.
    assert!(f.max_tool_gap_mm > 0.5, "{f:?}");
    assert!(!f.exact());
    let block = data_block(&render_page(&scene));
    assert_eq!(block["fidelity"]["exact"], false);
    assert_eq!(block["fidelity"]["camera_noise_mm"], 0.5);
}

/// Every `http://` or `https://` in `text`.
fn urls(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for scheme in ["http://", "https://"] {
        let mut rest = text;
        while let Some(i) = rest.find(scheme) {
            let tail = &rest[i..];
            let end = tail
                .find(|c: char| c.is_whitespace() || "\"'`)<>\\".contains(c))
                .unwrap_or(tail.len());
            out.push(tail[..end].to_string());
            rest = &tail[end..];
        }
    }
    out
}

#[test]
fn the_page_names_no_network_url() {
    let (cfg, out) = type2();
    let html = render_page(&Scene::from_run(&cfg, &out.report).unwrap());
    // The page's own text: no URL, no attribute that loads anything.
    assert_eq!(urls(&html), Vec::<String>::new());
    for loader in [
        "src=",
        "href=",
        "<link",
        "<iframe",
        "@import",
        "url(",
        "fetch(",
        "XMLHttpRequest",
    ] {
        assert!(!html.contains(loader), "the page contains {loader}");
    }
    // The modules of the import map are data: URLs; inside them the only
    // URLs are an XML namespace and a paper cited in a shader comment,
    // neither of which is fetched.
    let map: Value = serde_json::from_str(element(&html, "<script type=\"importmap\">")).unwrap();
    let imports = map["imports"].as_object().unwrap();
    assert_eq!(imports.len(), 3);
    let mut found = Vec::new();
    for (name, url) in imports {
        let b64 = url
            .as_str()
            .unwrap()
            .strip_prefix("data:text/javascript;base64,")
            .unwrap_or_else(|| panic!("{name} is not a data: URL"));
        let js = String::from_utf8(STANDARD.decode(b64).unwrap()).unwrap();
        found.extend(urls(&js));
    }
    found.sort();
    assert_eq!(
        found,
        vec![
            "http://www.w3.org/1999/xhtml".to_string(),
            "https://jcgt.org/published/0007/04/01/".to_string()
        ]
    );
    assert!(imports.contains_key("three/core"));
    assert!(page::THREE_LICENSE.contains("three.js authors"));
}

fn synthetic(steps: usize) -> RunReport {
    let (_, out) = type2();
    let mut r = out.report;
    r.summary.bends.clear();
    r.trace.jumps.clear();
    r.trace.steps = (0..steps)
        .map(|i| {
            let t = i as f64 / steps as f64;
            PeriodRecord {
                period: i as u64,
                jump: 1,
                mode: KfMode::Q2,
                target: 1 + (i * 20) / steps,
                joints: [0.5 * t, -0.5 + 0.3 * t, 0.8 - 0.2 * t, 0.3 * t],
                end_effector: [-500.0 + 100.0 * t, 200.0 + 300.0 * t, 350.0],
                target_position: [-500.0, 300.0, 350.0],
                error_mm: 10.0 * (1.0 - t),
            }
        })
        .collect();
    r
}

#[test]
fn a_ten_thousand_step_page_stays_under_five_megabytes() {
    let (cfg, _) = type2();
    let report = synthetic(10_000);
    let scene = Scene::from_run(&cfg, &report).unwrap();
    let html = render_page(&scene);
    assert!(html.len() < 5_000_000, "{} bytes", html.len());
    // The size is three.js plus a fixed cost per step, whatever the numbers.
    let small = render_page(&Scene::from_run(&cfg, &synthetic(1_000)).unwrap());
    let per_step = (html.len() - small.len()) as f64 / 9_000.0;
    assert!(per_step < 200.0, "{per_step} bytes per step");
}

#[test]
fn a_name_cannot_break_out_of_the_page() {
    let (cfg, out) = type2();
    let mut report = out.report;
    report.summary.scenario = "a</script><script>alert(1)</script><!--".into();
    let html = render_page(&Scene::from_run(&cfg, &report).unwrap());
    assert_eq!(html.matches("</script>").count(), 4);
    assert!(html.contains("<title>a&lt;/script&gt;"));
    assert_eq!(
        data_block(&html)["name"],
        "a</script><script>alert(1)</script><!--"
    );
}

#[test]
fn an_empty_trace_gives_a_page_with_no_step() {
    let (cfg, out) = type2();
    let mut report = out.report;
    report.trace.steps.clear();
    let scene = Scene::from_run(&cfg, &report).unwrap();
    assert!(scene.steps.is_empty());
    assert_eq!(scene.bends.len(), report.summary.bends.len());
    assert!(scene.bends.iter().all(|b| b.step.is_none()));
    assert_eq!(data_block(&render_page(&scene))["steps"], 0);
}

#[test]
fn the_trace_names_its_modes_as_the_spec_does() {
    let (_, out) = type2();
    let step = serde_json::to_value(&out.report.trace.steps[0]).unwrap();
    assert_eq!(step["mode"], "q1");
    let jump = serde_json::to_value(&out.report.trace.jumps[0]).unwrap();
    // The first target of Type 2 needs a bend.
    assert_eq!((&jump["from"], &jump["to"]), (&"q1".into(), &"q3".into()));
    // A mode that is not one of q1 ... q6 is no trace.
    let bad = step.to_string().replace("\"q1\"", "\"q9\"");
    assert!(serde_json::from_str::<PeriodRecord>(&bad).is_err());
}

#[test]
fn run_writes_the_page_next_to_the_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/scenarios/type2-long-line.toml");
    let o = app::run(&RunArgs {
        scenario,
        out: Some(out.clone()),
        json: false,
        mcap: false,
        controller: None,
        monitor: false,
        set: Vec::new(),
    })
    .unwrap();
    assert!(o.stdout.contains("replay.html"), "{}", o.stdout);
    let html = std::fs::read_to_string(out.join("replay.html")).unwrap();
    assert!(out.join("fig-path.svg").exists());
    assert!(!out.join("run.mcap").exists(), "only with --mcap");
    let block = data_block(&html);
    assert_eq!(block["name"], "type2-long-line");
    assert_eq!(block["final_mode"], "q5");
}
