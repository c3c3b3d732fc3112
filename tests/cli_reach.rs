//! `reach` through the binary: the verdicts and their exit codes (0 safe,
//! 1 unsafe, 5 unknown, 6 safe-bounded, 2 bad input), the JSON report's
//! keys, the files it writes (all or nothing), and one error per bad input.

mod cli_support;
use cli_support::{Ran, hybrid_robot_in};

use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

fn spec_sx(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("spec/sx")
        .join(name)
}

/// `reach` of the shipped bouncing ball with the `.cfg` text `cfg`, in a
/// temporary directory, output to `o/`.
fn ball_with_cfg(cfg: &str, extra: &[&str]) -> (tempfile::TempDir, Ran) {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("b.cfg"), cfg).unwrap();
    let xml = spec_sx("bouncing_ball.xml");
    let mut args = vec![
        "reach",
        xml.to_str().unwrap(),
        "--cfg",
        "b.cfg",
        "--out",
        "o",
        "--json",
    ];
    args.extend_from_slice(extra);
    let r = hybrid_robot_in(tmp.path(), &args);
    (tmp, r)
}

const BALL: &str = "initially = \"x == 10 & v == 0\"\ntime-horizon = 10\nsampling-time = 0.01\niter-max = 20\noutput-variables = \"x, v\"\n";

fn json(r: &Ran) -> Value {
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}{}", r.stdout, r.stderr))
}

#[test]
fn the_shipped_ball_is_safe_with_every_key_and_file() {
    let (tmp, r) = ball_with_cfg(&format!("{BALL}forbidden = \"x >= 10.5\"\n"), &[]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "safe");
    for key in [
        "verdict",
        "sets",
        "jumps",
        "time_s",
        "bounds",
        "modes",
        "jump_sets",
        "horizon",
        "step",
    ] {
        assert!(!v[key].is_null(), "missing {key}: {v}");
    }
    // x in [0, 10] (up to the over-approximation), 7 bounces in 10 s.
    let x = &v["bounds"]["x"];
    assert!(x[0].as_f64().unwrap() <= 0.0 && x[1].as_f64().unwrap() >= 10.0);
    assert!(x[1].as_f64().unwrap() < 10.001);
    assert_eq!(v["jumps"], 7);
    let active = v["modes"]["falling"].as_array().unwrap();
    assert_eq!(active.len(), 1);
    assert_eq!(active[0][1].as_f64().unwrap(), 10.0);
    let dir = tmp.path().join("o");
    let svg = fs::read_to_string(dir.join("reach.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("safe"));
    let written: Value =
        serde_json::from_str(&fs::read_to_string(dir.join("reach.json")).unwrap()).unwrap();
    assert_eq!(written["verdict"], "safe");
    let model: Value =
        serde_json::from_str(&fs::read_to_string(dir.join("affine-model.json")).unwrap()).unwrap();
    assert_eq!(model["variables"], serde_json::json!(["x", "v"]));
}

#[test]
fn a_reachable_forbidden_set_is_unsafe_with_the_counterexample() {
    // The ball hits the ground at sqrt(2 * 9.81 * 10) = 14.0 m/s.
    let (_tmp, r) = ball_with_cfg(&format!("{BALL}forbidden = \"v <= -13\"\n"), &[]);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "unsafe");
    let c = &v["counterexample"];
    assert!(c["entry"]["v"].as_f64().unwrap() <= -13.0, "{c}");
    assert_eq!(c["jumps"].as_array().unwrap().len(), 0);
    // Falling from 10 m: v = -g t at the entry.
    let t = c["t"].as_f64().unwrap();
    assert!(
        (c["entry"]["v"].as_f64().unwrap() + 9.81 * t).abs() < 1e-6,
        "{c}"
    );
    assert!((c["recheck_t"].as_f64().unwrap() - t).abs() < 1e-6);
}

#[test]
fn a_forbidden_set_only_the_over_approximation_touches_is_unknown() {
    // The ball never rises above 10 m; the first set of the flowpipe does,
    // by its discretisation error (about 1e-4 m at step 0.01).
    let (_tmp, r) = ball_with_cfg(&format!("{BALL}forbidden = \"x >= 10.00005\"\n"), &[]);
    assert_eq!(r.code, Some(5), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "unknown");
    assert!(
        v["reason"].as_str().unwrap().contains("did not enter it"),
        "{v}"
    );
    // A smaller step proves it.
    let (_tmp, r) = ball_with_cfg(
        &format!("{BALL}forbidden = \"x >= 10.00005\"\n"),
        &["--step", "0.001"],
    );
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
}

#[test]
fn without_a_forbidden_set_the_bounds_are_reported_and_the_verdict_is_not_checked() {
    let (_tmp, r) = ball_with_cfg(BALL, &["--vars", "v"]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    assert_eq!(json(&r)["verdict"], "not_checked");
}

#[test]
fn the_human_summary_names_the_verdict_and_the_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (xml, cfg) = (spec_sx("thermostat.xml"), spec_sx("thermostat.cfg"));
    let r = hybrid_robot_in(
        tmp.path(),
        &[
            "reach",
            xml.to_str().unwrap(),
            "--cfg",
            cfg.to_str().unwrap(),
        ],
    );
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .starts_with("thermostat: safe (horizon 200, step 0.1, at most 20 jumps)"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("mode heating active in [0.000, "));
    assert!(tmp.path().join("out/thermostat/reach.svg").exists());
}

#[test]
fn bad_input_is_one_error_and_exit_2_with_nothing_written() {
    let tmp = tempfile::tempdir().unwrap();
    let xml = spec_sx("bouncing_ball.xml");
    let xml = xml.to_str().unwrap();
    // The flags are checked on a model that loads (the ball with its .cfg).
    let cfg = spec_sx("bouncing_ball.cfg");
    let cfg = cfg.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["reach", "missing.xml", "--out", "o"], "missing.xml"),
        (
            vec!["reach", "model.json", "--out", "o"],
            "reach reads SpaceEx models (.xml, with an optional --cfg) and model files (.toml)",
        ),
        (
            vec!["reach", xml, "--cfg", cfg, "--step", "0", "--out", "o"],
            "--step 0",
        ),
        (
            vec!["reach", xml, "--cfg", cfg, "--horizon=-1", "--out", "o"],
            "--horizon -1",
        ),
        (
            vec!["reach", xml, "--cfg", cfg, "--vars", "x,q", "--out", "o"],
            "`q` is not a variable",
        ),
        (
            vec![
                "reach",
                xml,
                "--cfg",
                cfg,
                "--lp",
                "sometimes",
                "--out",
                "o",
            ],
            "expected never, emptiness or everywhere",
        ),
    ];
    for (args, want) in cases {
        let r = hybrid_robot_in(tmp.path(), &args);
        assert_eq!(r.code, Some(2), "{args:?}: {}{}", r.stdout, r.stderr);
        assert!(r.stderr.contains(want), "{args:?}: {}", r.stderr);
        assert_eq!(
            r.stderr.lines().filter(|l| l.starts_with("error")).count(),
            1,
            "{}",
            r.stderr
        );
        assert!(!tmp.path().join("o").exists(), "{args:?} wrote files");
    }
    // A flow that is not affine: the location and the expression.
    let text = fs::read_to_string(xml)
        .unwrap()
        .replace("v' == -g", "v' == -g*x*v");
    fs::write(tmp.path().join("nl.xml"), text).unwrap();
    let r = hybrid_robot_in(tmp.path(), &["reach", "nl.xml", "--out", "o"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("nl.xml: location `falling`: `") && r.stderr.contains("flow of v"),
        "{}",
        r.stderr
    );
    assert!(!tmp.path().join("o").exists());
}

fn reach_model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reach_models")
        .join(name)
}

/// `reach` of `tests/reach_models/NAME.xml` with the `.cfg` text `cfg`,
/// JSON on stdout.
fn model_with_cfg(name: &str, cfg: &str, extra: &[&str]) -> Ran {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("m.cfg"), cfg).unwrap();
    let xml = reach_model(&format!("{name}.xml"));
    let mut args = vec![
        "reach",
        xml.to_str().unwrap(),
        "--cfg",
        "m.cfg",
        "--out",
        "o",
        "--json",
    ];
    args.extend_from_slice(extra);
    hybrid_robot_in(tmp.path(), &args)
}

fn shipped_cfg(name: &str) -> String {
    fs::read_to_string(reach_model(&format!("{name}.cfg"))).unwrap()
}

#[test]
fn a_strict_forbidden_set_touched_only_at_its_boundary_is_safe_and_a_closed_one_unsafe() {
    let r = model_with_cfg("threshold", &shipped_cfg("threshold"), &[]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "safe");
    assert!(v["boundary_only"].as_u64().unwrap() > 0, "{v}");
    // `t <= 120` is entered at t = 120, and the printed state is in it.
    let closed = shipped_cfg("threshold").replace("t < 120", "t <= 120");
    let r = model_with_cfg("threshold", &closed, &[]);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(
        v["counterexample"]["entry"]["t"].as_f64(),
        Some(120.0),
        "{v}"
    );
}

#[test]
fn without_iter_max_there_is_no_jump_bound_and_with_it_the_verdict_is_safe_bounded() {
    // The counter enters c >= 25 after 25 jumps, at t = 25 of 40.
    let r = model_with_cfg("counter", &shipped_cfg("counter"), &[]);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "unsafe");
    assert!(v["max_jumps"].is_null(), "{v}");
    assert_eq!(v["counterexample"]["jumps"].as_array().unwrap().len(), 25);
    assert!(v["counterexample"]["entry"]["c"].as_f64().unwrap() >= 25.0);
    // iter-max = 20: safe only up to the bound, exit 6, the bound named.
    let cfg = format!("{}iter-max = 20\n", shipped_cfg("counter"));
    let r = model_with_cfg("counter", &cfg, &[]);
    assert_eq!(r.code, Some(6), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "safe-bounded");
    let why = v["stopped_by"].as_array().unwrap();
    assert_eq!(why.len(), 1, "{v}");
    assert!(why[0].as_str().unwrap().starts_with("jump bound 20"), "{v}");
    // --jumps on the command line is such a bound too.
    let r = model_with_cfg("counter", &shipped_cfg("counter"), &["--jumps", "10"]);
    assert_eq!(r.code, Some(6), "{}{}", r.stdout, r.stderr);
    // The human summary names the verdict and the bound.
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("m.cfg"), &cfg).unwrap();
    let xml = reach_model("counter.xml");
    let r = hybrid_robot_in(
        tmp.path(),
        &["reach", xml.to_str().unwrap(), "--cfg", "m.cfg"],
    );
    assert_eq!(r.code, Some(6), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .starts_with("sys: safe-bounded (horizon 40, step 0.05, at most 20 jumps)\nbounded by the jump bound 20"),
        "{}",
        r.stdout
    );
}

#[test]
fn the_horizon_of_the_cfg_is_the_question_and_the_default_horizon_a_bound() {
    // c >= 1000 is never reached; the jump tree never closes.
    let far = shipped_cfg("counter").replace("c >= 25", "c >= 1000");
    let r = model_with_cfg("counter", &far, &[]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    assert_eq!(json(&r)["verdict"], "safe");
    // --horizon is asked for as well.
    let r = model_with_cfg("counter", &far, &["--horizon", "12"]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    // Without a horizon, the default 10 is the tool's: safe-bounded.
    let none = far.replace("time-horizon = 40\n", "");
    assert!(!none.contains("time-horizon"));
    let r = model_with_cfg("counter", &none, &[]);
    assert_eq!(r.code, Some(6), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "safe-bounded");
    assert_eq!(v["default_horizon"], true);
    assert!(
        v["stopped_by"][0]
            .as_str()
            .unwrap()
            .starts_with("default horizon 10"),
        "{v}"
    );
}

#[test]
fn a_cycling_model_with_iter_max_minus_one_answers_by_containment() {
    let r = model_with_cfg("pingpong", &shipped_cfg("pingpong"), &[]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    let v = json(&r);
    assert_eq!(v["verdict"], "safe");
    assert!(v["max_jumps"].is_null());
    assert!(v["contained"].as_u64().unwrap() >= 1, "{v}");
    assert!(v["flowpipes"].as_u64().unwrap() <= 10, "{v}");
}
