//! `run.mcap` read back: its channels and schemas, one scene message per
//! step of the trace, timestamps in control periods that only increase,
//! and messages that fit Foxglove's schemas.

use hybrid_robot::replay::mcap_log::{SCENE_UPDATE_SCHEMA, TRACK_POINTS, step_times};
use hybrid_robot::replay::{Scene, render_mcap};
use hybrid_robot::scenario::Scenario;
use hybrid_robot::{RunConfig, run};
use hybrid_robot_cli::app::{self, RunArgs};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn type2_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/scenarios/type2-long-line.toml")
}

fn type2() -> (RunConfig, hybrid_robot::controller::Outcome) {
    let cfg = Scenario::load(&type2_file()).unwrap().run_config().unwrap();
    let out = run(&cfg).unwrap();
    (cfg, out)
}

struct Read {
    /// topic -> (schema name, schema encoding, message encoding)
    channels: BTreeMap<String, (String, String, String)>,
    /// topic -> (log time, JSON) in file order
    messages: BTreeMap<String, Vec<(u64, Value)>>,
    /// every log time in file order
    times: Vec<u64>,
}

fn read(bytes: &[u8]) -> Read {
    let mut r = Read {
        channels: BTreeMap::new(),
        messages: BTreeMap::new(),
        times: Vec::new(),
    };
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        r.channels.insert(
            m.channel.topic.clone(),
            (
                schema.name.clone(),
                schema.encoding.clone(),
                m.channel.message_encoding.clone(),
            ),
        );
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        r.messages
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
        r.times.push(m.log_time);
    }
    r
}

/// Checks `v` against the JSON schema `schema` (the parts Foxglove's
/// schemas use: type, properties, required, items, oneOf of consts):
/// returns the first mismatch.
fn check(schema: &Value, v: &Value, at: &str) -> Result<(), String> {
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
        if options.iter().any(|o| o.get("const") == Some(v)) {
            return Ok(());
        }
        return Err(format!("{at}: {v} is none of the allowed constants"));
    }
    let ty = schema.get("type").and_then(Value::as_str);
    let ok = match ty {
        Some("object") => v.is_object(),
        Some("array") => v.is_array(),
        Some("number") => v.is_number(),
        Some("integer") => v.is_u64() || v.is_i64(),
        Some("string") => v.is_string(),
        Some("boolean") => v.is_boolean(),
        _ => true,
    };
    if !ok {
        return Err(format!("{at}: {v} is not of type {ty:?}"));
    }
    if let (Some(props), Some(obj)) = (
        schema.get("properties").and_then(Value::as_object),
        v.as_object(),
    ) {
        for key in obj.keys() {
            if !props.contains_key(key) {
                return Err(format!("{at}: unknown field `{key}`"));
            }
        }
        for req in schema
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let req = req.as_str().unwrap();
            if !obj.contains_key(req) {
                return Err(format!("{at}: missing `{req}`"));
            }
        }
        for (key, value) in obj {
            check(&props[key], value, &format!("{at}.{key}"))?;
        }
    }
    if let (Some(items), Some(arr)) = (schema.get("items"), v.as_array()) {
        for (i, item) in arr.iter().enumerate() {
            check(items, item, &format!("{at}[{i}]"))?;
        }
    }
    Ok(())
}

#[test]
fn the_log_reads_back_with_one_scene_per_step() {
    let (cfg, out) = type2();
    let report = &out.report;
    let scene = Scene::from_run(&cfg, report).unwrap();
    let bytes = render_mcap(&scene, report).unwrap();
    let r = read(&bytes);
    let scene_update = (
        "foxglove.SceneUpdate".to_string(),
        "jsonschema".to_string(),
        "json".to_string(),
    );
    assert_eq!(r.channels["/arm"], scene_update);
    assert_eq!(r.channels["/track"], scene_update);
    assert_eq!(r.channels["/targets"], scene_update);
    assert_eq!(r.channels["/mode"].0, "hybrid_robot.Mode");
    assert_eq!(r.channels["/error"].0, "hybrid_robot.TrackingError");
    assert_eq!(r.channels["/jumps"].0, "foxglove.Log");
    assert_eq!(r.channels.len(), 6);

    let steps = &report.trace.steps;
    for topic in ["/arm", "/track", "/mode", "/error"] {
        assert_eq!(r.messages[topic].len(), steps.len(), "{topic}");
    }
    assert_eq!(r.messages["/jumps"].len(), report.trace.jumps.len());
    // /targets: once at the start, then at each new target and each bend.
    let changes = 1
        + steps
            .windows(2)
            .filter(|w| w[0].target != w[1].target)
            .count()
        + report.summary.bends.len();
    assert_eq!(r.messages["/targets"].len(), changes);

    // Time: strictly increasing on each channel, never back in the file,
    // and its whole seconds are the control periods 0 ..= N.
    for (topic, msgs) in &r.messages {
        assert!(
            msgs.windows(2).all(|w| w[0].0 < w[1].0) || topic == "/jumps",
            "{topic}"
        );
    }
    assert!(r.times.windows(2).all(|w| w[0] <= w[1]));
    let arm_times: Vec<u64> = r.messages["/arm"].iter().map(|m| m.0).collect();
    assert_eq!(arm_times, step_times(&scene));
    let seconds: BTreeSet<u64> = arm_times.iter().map(|t| t / 1_000_000_000).collect();
    let periods = report.summary.control_periods;
    assert_eq!(seconds, (0..=periods).collect::<BTreeSet<u64>>());
    for ((t, m), s) in r.messages["/mode"].iter().zip(steps) {
        assert_eq!(t / 1_000_000_000, s.period);
        assert_eq!(m["mode"], s.mode.id());
        assert_eq!(m["period"], s.period);
        let q: u64 = s.mode.id()[1..].parse().unwrap();
        assert_eq!(m["mode_index"], q);
    }
    for ((_, m), s) in r.messages["/error"].iter().zip(steps) {
        assert_eq!(m["error_mm"].as_f64().unwrap(), s.error_mm);
    }

    // Every scene message fits Foxglove's schema; the arm has 15 spheres
    // and the tool point, in metres; the track is thinned.
    let schema: Value = serde_json::from_str(SCENE_UPDATE_SCHEMA).unwrap();
    for topic in ["/arm", "/track", "/targets"] {
        for (i, (_, m)) in r.messages[topic].iter().enumerate() {
            check(&schema, m, &format!("{topic}[{i}]")).unwrap();
        }
    }
    let (_, last) = r.messages["/arm"].last().unwrap();
    let arm = &last["entities"][0];
    assert_eq!(arm["spheres"].as_array().unwrap().len(), 16);
    let d = arm["spheres"][0]["size"]["x"].as_f64().unwrap();
    assert!((d - 0.05).abs() < 1e-12, "sphere diameter {d} m");
    let tool = &arm["spheres"][15]["pose"]["position"];
    let ee = steps.last().unwrap().end_effector;
    assert!((tool["x"].as_f64().unwrap() - ee[0] / 1000.0).abs() < 1e-5);
    let (_, track) = r.messages["/track"].last().unwrap();
    let pts = track["entities"][0]["lines"][0]["points"]
        .as_array()
        .unwrap()
        .len();
    assert!(pts <= TRACK_POINTS && pts > TRACK_POINTS / 2, "{pts}");
    let (_, targets) = r.messages["/targets"].last().unwrap();
    assert_eq!(
        targets["entities"][0]["spheres"].as_array().unwrap().len(),
        20
    );
    assert_eq!(
        targets["entities"][1]["spheres"].as_array().unwrap().len(),
        2 * report.summary.bends.len()
    );
    let log: Value = serde_json::from_str(hybrid_robot::replay::mcap_log::LOG_SCHEMA).unwrap();
    for (i, (_, m)) in r.messages["/jumps"].iter().enumerate() {
        check(&log, m, &format!("/jumps[{i}]")).unwrap();
    }
    assert!(
        r.messages["/jumps"][0].1["message"]
            .as_str()
            .unwrap()
            .starts_with("q1->q3 at period 0")
    );
}

#[test]
fn the_checker_catches_a_wrong_field() {
    let schema: Value = serde_json::from_str(SCENE_UPDATE_SCHEMA).unwrap();
    let ok = serde_json::json!({ "deletions": [], "entities": [] });
    assert!(check(&schema, &ok, "m").is_ok());
    let typo = serde_json::json!({ "deletions": [], "entity": [] });
    assert_eq!(
        check(&schema, &typo, "m").unwrap_err(),
        "m: unknown field `entity`"
    );
    let missing = serde_json::json!({ "deletions": [] });
    assert_eq!(
        check(&schema, &missing, "m").unwrap_err(),
        "m: missing `entities`"
    );
}

#[test]
fn run_with_mcap_writes_the_log_next_to_the_page() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = app::run(&RunArgs {
        scenario: type2_file(),
        out: Some(out.clone()),
        json: false,
        mcap: true,
        controller: None,
        monitor: false,
        set: Vec::new(),
    })
    .unwrap();
    assert!(o.stdout.contains("run.mcap"), "{}", o.stdout);
    let bytes = std::fs::read(out.join("run.mcap")).unwrap();
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let trace: Value =
        serde_json::from_slice(&std::fs::read(out.join("trace.json")).unwrap()).unwrap();
    let r = read(&bytes);
    assert_eq!(
        r.messages["/arm"].len(),
        trace["steps"].as_array().unwrap().len()
    );
    let last = r.messages["/arm"].last().unwrap().0;
    assert_eq!(
        last / 1_000_000_000,
        summary["control_periods"].as_u64().unwrap()
    );
    assert!(out.join("replay.html").exists());
}
