//! Model files through the binary: the simplest walker's gait and its loss
//! of stability (`cycle`), what `verify` says of a model meant to cycle,
//! `simulate` with `--set` and `--init`, and one error with
//! file:line:column and exit 2 for each kind of bad input.

mod cli_support;
use cli_support::{Ran, hybrid_robot_here, hybrid_robot_in};

use serde_json::Value;
use std::path::{Path, PathBuf};

fn spec(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("spec")
        .join(name)
}

/// `hybrid-robot CMD spec/walker.toml ARGS...` in `dir`.
fn walker(dir: &Path, cmd: &str, args: &[&str]) -> Ran {
    let walker = spec("walker.toml");
    let mut all = vec![cmd, walker.to_str().unwrap()];
    all.extend_from_slice(args);
    hybrid_robot_in(dir, &all)
}

/// `hybrid-robot cycle spec/walker.toml --edge heel_strike ARGS...`.
fn cycle(args: &[&str]) -> Ran {
    let mut all = vec!["--edge", "heel_strike"];
    all.extend_from_slice(args);
    walker(Path::new(env!("CARGO_MANIFEST_DIR")), "cycle", &all)
}

fn json(r: &Ran) -> Value {
    assert_eq!(r.code, Some(0), "stderr: {}", r.stderr);
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}", r.stdout))
}

/// The period-one gait of Garcia et al. (1998) at slope 0.009, just after
/// heel strike: theta = 0.20031, theta_dot = -0.19983 (the values of the
/// simulation code the paper's results came from),
/// phi = 2 theta, and phi_dot from the transition equations.
#[test]
fn the_walker_has_the_papers_gait_at_slope_0_009() {
    let v = json(&cycle(&["--set", "slope=0.009", "--json"]));
    let x = |n: &str| v["state"][n].as_f64().unwrap();
    assert!((x("theta") - 0.20031).abs() < 1e-5, "{v}");
    assert!((x("theta_dot") + 0.19983).abs() < 1e-5, "{v}");
    assert!((x("phi") - 2.0 * x("theta")).abs() < 1e-9, "{v}");
    // phi_dot+ = cos(2 theta)(1 - cos(2 theta)) theta_dot-, theta_dot- =
    // theta_dot+ / cos(2 theta).
    let c = (2.0 * x("theta")).cos();
    let expected = (1.0 - c) * x("theta_dot");
    assert!((x("phi_dot") - expected).abs() < 1e-6, "{v}");
    assert!(v["stable"].as_bool().unwrap());
    let ms = v["multipliers"].as_array().unwrap();
    assert_eq!(ms.len(), 4);
    let radius = v["spectral_radius"].as_f64().unwrap();
    assert!(radius > 0.5 && radius < 0.7, "{v}");
    let period = v["period"].as_f64().unwrap();
    assert!(period > 3.0 && period < 4.5, "{v}");
    assert!(v["residual"].as_f64().unwrap() < 1e-9);
}

/// The paper: stable for 0 < slope < 0.015 (period doubling beyond).
#[test]
fn the_sweep_finds_where_the_gait_loses_stability() {
    let v = json(&cycle(&["--sweep", "slope=0.013:0.017:0.001", "--json"]));
    let lost = v["stability_lost_at"].as_f64().unwrap();
    assert!((0.0150..0.0152).contains(&lost), "{lost}");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 5);
    let stable: Vec<bool> = points
        .iter()
        .map(|p| p["stable"].as_bool().unwrap())
        .collect();
    assert_eq!(stable, [true, true, true, false, false]);
    // The text form says the same.
    let r = cycle(&["--sweep", "slope=0.013:0.017:0.001"]);
    assert_eq!(r.code, Some(0));
    assert!(
        r.stdout
            .contains(&format!("stability lost at slope = {lost:.6}")),
        "{}",
        r.stdout
    );
}

#[test]
fn verify_decides_the_walkers_guards_and_says_it_is_meant_to_cycle() {
    let r = walker(Path::new(env!("CARGO_MANIFEST_DIR")), "verify", &[]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("0 failed, 0 unverified"), "{}", r.stdout);
    assert!(
        r.stdout.contains(
            "[pass] disjointness, mode `swing`: the 2 outgoing guard(s) are pairwise disjoint"
        ),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("[pass] exhaustiveness, mode `swing`"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout
            .contains("the model runs forever: reaching a terminal mode is not required"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains(
            "termination [pass]: a run ends in fallen, or never (the model runs forever)"
        ),
        "{}",
        r.stdout
    );
    // The file's decisions are printed, ours marked as ours.
    assert!(
        r.stdout
            .lines()
            .any(|l| l.starts_with("decision: scuffing:")
                && l.contains("theta < -0.01")
                && l.ends_with("(an addition of the model's authors)")),
        "{}",
        r.stdout
    );
    let j = walker(Path::new(env!("CARGO_MANIFEST_DIR")), "verify", &["--json"]);
    let additions: Vec<bool> = json(&j)["decisions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["addition"].as_bool().unwrap())
        .collect();
    assert_eq!(additions, [true, false], "{}", j.stdout);
}

#[test]
fn simulate_takes_parameters_and_a_start() {
    let tmp = tempfile::tempdir().unwrap();
    // Far from the gait (too slow a start), the walker falls back.
    let r = walker(
        tmp.path(),
        "simulate",
        &[
            "--samples",
            "0",
            "--init",
            "theta_dot=-0.1",
            "--out",
            "o",
            "--json",
        ],
    );
    let v = json(&r);
    let run = &v["runs"][0];
    assert_eq!(run["start"][1].as_f64(), Some(-0.1));
    assert_eq!(
        run["modes"].as_array().unwrap().last().unwrap(),
        "fallen",
        "{v}"
    );
    assert!(tmp.path().join("o/runs.csv").is_file());
    // Near the gait, it walks to the horizon.
    let r = walker(
        tmp.path(),
        "simulate",
        &[
            "--samples",
            "0",
            "--set",
            "slope=0.009",
            "--out",
            "o2",
            "--json",
        ],
    );
    let v = json(&r);
    let modes = v["runs"][0]["modes"].as_array().unwrap();
    assert!(modes.iter().all(|m| m == "swing"), "{v}");
    assert!(modes.len() >= 10, "{} steps in 40 s", modes.len() - 1);
}

/// One bad model and the error it must give: `(find, replace, expected)`.
const BAD: &[(&str, &str, &str)] = &[
    (
        "guard = \"x <= 0 & v < 0\"",
        "guard = \"x <= 0 & v +< 0\"",
        "b.toml:28:22: edge bounce: guard: expected a number, a name",
    ),
    (
        "guard = \"x <= 0 & v < 0\"",
        "guard = \"x <= 0 & w < 0\"",
        "b.toml:28:19: edge bounce: guard: unknown name `w` (variables: x, v; parameters: c, g, pi)",
    ),
    (
        "guard = \"x <= 0 & v < 0\"",
        "guard = \"x + v\"",
        "b.toml:28:10: edge bounce: guard: expected a condition",
    ),
    (
        "reset = [\"v := -c*v\"]",
        "reset = [\"u := -c*v\"]",
        "b.toml:29:11: edge bounce: reset: `u` is not a variable (variables: x, v)",
    ),
    (
        "flow = [\"x' = v\", \"v' = -g\"]",
        "flow = [\"x' = v\"]",
        "b.toml:22:8: mode fly: flow: no rate for `v`",
    ),
    (
        "to = \"fly\"",
        "to = \"flying\"",
        "b.toml:27:6: edge bounce: to: unknown mode `flying` (modes: fly)",
    ),
    (
        "ending = \"forever\"",
        "ending = \"terminal\"",
        "b.toml:11:10: model: ending: the model runs until a terminal mode but declares none",
    ),
    (
        "set = \"x == 1 & v == 0\"",
        "set = \"x == 1 & v*v == 0\"",
        "b.toml:33:17: initial: set: `v * v == 0` is not an affine comparison",
    ),
    (
        "step = 0.01",
        "stp = 0.01",
        "b.toml:13:1: unknown field `stp`",
    ),
];

#[test]
fn a_bad_model_gets_one_error_with_its_place_and_exit_2() {
    let ball = std::fs::read_to_string(spec("examples/bouncing_ball.toml")).unwrap();
    for (find, replace, expected) in BAD {
        assert!(ball.contains(find), "{find}");
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("b.toml"), ball.replacen(find, replace, 1)).unwrap();
        let commands: [&[&str]; 2] = [&["verify", "b.toml"], &["simulate", "b.toml", "--out", "o"]];
        for args in commands {
            let cmd = args[0];
            let r = hybrid_robot_in(tmp.path(), args);
            assert_eq!(r.code, Some(2), "{cmd} {replace}: {}{}", r.stdout, r.stderr);
            assert_eq!(r.stdout, "", "{cmd} {replace}");
            assert!(
                r.stderr.starts_with(&format!("error: {expected}")),
                "{cmd} {replace}: {}",
                r.stderr
            );
            assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
            assert!(!tmp.path().join("o").exists(), "nothing written");
        }
    }
}

#[test]
fn set_names_a_declared_parameter() {
    let r = cycle(&["--set", "slop=0.01"]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr
            .contains("--set: `slop` is not a parameter of the model (parameters: slope)"),
        "{}",
        r.stderr
    );
    let r = walker(
        Path::new(env!("CARGO_MANIFEST_DIR")),
        "cycle",
        &["--edge", "heel"],
    );
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr
            .contains("no edge `heel` (edges: heel_strike, fall)"),
        "{}",
        r.stderr
    );
    // A TOML that is neither a model file nor a bound model file (the
    // arm's parameters): refused at its place.
    let arm = spec("arm.toml");
    let r = hybrid_robot_here(&["verify", arm.to_str().unwrap()]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr.contains("arm.toml:39:1: unknown field `base`"),
        "{}",
        r.stderr
    );
    assert!(r.stdout.is_empty(), "{}", r.stdout);
    // A bound model file takes none of the model files' options.
    let kf = spec("kinematic-free.toml");
    let r = hybrid_robot_here(&["verify", kf.to_str().unwrap(), "--set", "a=1"]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("takes no --set"), "{}", r.stderr);
}

#[test]
fn every_command_takes_the_kinematic_free_spec_by_its_path() {
    // `verify` and `export` of spec/kinematic-free.toml are those of the
    // automaton the binary ships, byte for byte.
    let kf = spec("kinematic-free.toml");
    let kf = kf.to_str().unwrap();
    let by_path = hybrid_robot_here(&["verify", kf]);
    let shipped = hybrid_robot_here(&["verify"]);
    assert_eq!(by_path.code, Some(0), "{}", by_path.stderr);
    assert!(
        by_path
            .stdout
            .contains("verification of `kinematic-free`: 47 checks, 0 failed"),
        "{}",
        by_path.stdout
    );
    assert_eq!(by_path.stdout, shipped.stdout);
    for format in ["promela", "dot", "mermaid", "json"] {
        let by_path = hybrid_robot_here(&["export", kf, "--format", format]);
        let shipped = hybrid_robot_here(&["export", "--format", format]);
        assert_eq!(by_path.code, Some(0), "{format}: {}", by_path.stderr);
        assert_eq!(by_path.stdout, shipped.stdout, "{format}");
    }
    let r = hybrid_robot_here(&["export", kf, "--format", "sx"]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("SX cannot express"), "{}", r.stderr);
}

#[test]
fn model_files_and_sx_models_export_in_every_format() {
    for (model, mode) in [
        ("walker.toml", "swing"),
        ("examples/counted_ball.toml", "bounces_left"),
        ("sx/thermostat.xml", "heating"),
    ] {
        let path = spec(model);
        let path = path.to_str().unwrap();
        let dot = hybrid_robot_here(&["export", path, "--format", "dot"]);
        assert_eq!(dot.code, Some(0), "{model}: {}", dot.stderr);
        assert!(
            dot.stdout.starts_with("digraph "),
            "{model}: {}",
            dot.stdout
        );
        let mermaid = hybrid_robot_here(&["export", path, "--format", "mermaid"]);
        assert!(
            mermaid.stdout.starts_with("stateDiagram-v2"),
            "{model}: {}",
            mermaid.stdout
        );
        let j = json(&hybrid_robot_here(&["export", path, "--format", "json"]));
        assert!(j.is_object(), "{model}: {j}");
        let promela = hybrid_robot_here(&["export", path, "--format", "promela"]);
        assert_eq!(promela.code, Some(0), "{model}: {}", promela.stderr);
        assert!(
            promela.stdout.contains("proctype"),
            "{model}: {}",
            promela.stdout
        );
        let all = [dot.stdout, mermaid.stdout, j.to_string(), promela.stdout].concat();
        assert!(all.contains(mode), "{model}: no `{mode}` in {all}");
    }
    // --cfg-out belongs to --format sx.
    let walker = spec("walker.toml");
    let r = hybrid_robot_here(&["export", walker.to_str().unwrap(), "--cfg-out", "x.cfg"]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr.contains("--cfg-out goes with --format sx"),
        "{}",
        r.stderr
    );
}

#[test]
fn reach_proves_the_thermostat_file_safe() {
    let tmp = tempfile::tempdir().unwrap();
    let file = spec("examples/thermostat.toml");
    let r = hybrid_robot_in(
        tmp.path(),
        &["reach", file.to_str().unwrap(), "--out", "o", "--json"],
    );
    let v = json(&r);
    assert_eq!(v["verdict"], "safe", "{v}");
    let t = &v["bounds"]["T"];
    assert!(
        t[0].as_f64().unwrap() <= 15.0 && t[1].as_f64().unwrap() >= 22.0,
        "{v}"
    );
    assert!(t[1].as_f64().unwrap() < 23.0, "{v}");
    assert!(tmp.path().join("o/reach.svg").is_file());
}

/// Two guards that are disjoint only if the declared relation holds; the
/// relation is over nonlinear atoms, so nothing proves it.
const LATCH: &str = r#"[model]
name = "latch"
variables = ["x"]
ending = "forever"
step = 0.01
horizon = 1.0

[[mode]]
name = "a"
flow = ["x' = 1"]

[[mode]]
name = "b"
terminal = true

[[edge]]
name = "up"
from = "a"
to = "b"
guard = "sin(x) > 0.5"

[[edge]]
name = "down"
from = "a"
to = "b"
guard = "sin(x) < -0.5"

[[relation]]
name = "not_both"
holds = "!(sin(x) > 0.5) | !(sin(x) < -0.5)"
"#;

#[test]
fn a_check_resting_on_an_unproved_relation_exits_5_and_names_it() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("latch.toml"), LATCH).unwrap();
    let r = hybrid_robot_in(tmp.path(), &["verify", "latch.toml"]);
    assert_eq!(r.code, Some(5), "{}{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("0 failed"), "{}", r.stdout);
    assert!(
        r.stdout.contains(
            "[unverified] disjointness, mode `a`: the 2 outgoing guard(s) are pairwise disjoint"
        ) && r
            .stdout
            .contains("it rests on relation `not_both`, which is not proved"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("[unverified] relation, `not_both`"),
        "{}",
        r.stdout
    );
    // The JSON says the same.
    let r = hybrid_robot_in(tmp.path(), &["verify", "latch.toml", "--json"]);
    assert_eq!(r.code, Some(5));
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let d = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "disjointness")
        .unwrap();
    assert_eq!(
        d["rests_on"],
        serde_json::json!(["relation `not_both`"]),
        "{d}"
    );
}

/// `verify` on `spec/examples/counted_ball.toml` with `find` replaced by
/// `replace` (each must occur), in a fresh directory.
fn verify_counted_ball(edits: &[(&str, &str)], json: bool) -> Ran {
    let mut text = std::fs::read_to_string(spec("examples/counted_ball.toml")).unwrap();
    for (find, replace) in edits {
        assert!(text.contains(find), "{find}");
        text = text.replacen(find, replace, 1);
    }
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("ball.toml"), text).unwrap();
    let mut args = vec!["verify", "ball.toml"];
    if json {
        args.push("--json");
    }
    hybrid_robot_in(tmp.path(), &args)
}

fn check_of<'v>(v: &'v Value, kind: &str) -> &'v Value {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == kind)
        .unwrap_or_else(|| panic!("no {kind} check: {v}"))
}

/// A counter declared in a model file: the shipped model's variant and
/// bounds are proved, its livelock resolved by the variant and its dwell by
/// the budget; the termination statement names both ends.
#[test]
fn a_declared_counter_proves_that_the_counted_ball_stops() {
    let r = verify_counted_ball(&[], false);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    for line in [
        "[pass] bounds, variable `bounces_left`: every update keeps it in [0, 5]",
        "[pass] variant, variant `bounces_left`: `bounces_left` decreases by at least 1 on bounce",
        "[resolved by variant] livelock, {fly}: every cycle is bounded: `bounces_left` on bounce",
        "[resolved by budget] dwell, mode `fly`",
        // The stop with no edge enabled that the skeleton saw is shown not
        // to happen (the counter is an integer, the exit at x = 0 tangent).
        "[pass] deadlock, mode `fly`",
        "termination [pass]: every run ends in rest or the step budget of fly\n",
    ] {
        assert!(r.stdout.contains(line), "{line}\n{}", r.stdout);
    }
    // The witnesses keep the counter within its bounds (part of where the
    // system can be).
    let v: Value = serde_json::from_str(&verify_counted_ball(&[], true).stdout).unwrap();
    for c in v["checks"].as_array().unwrap() {
        for w in c["witnesses"].as_array().into_iter().flatten() {
            if let Some(n) = w["point"]["bounces_left"].as_f64() {
                assert!((0.0..=5.0).contains(&n), "{c}");
            }
        }
    }
}

/// The variant declared on an edge that no longer decreases it (the
/// bounce's update removed) fails, with the edge and the values before and
/// after; the livelock check that rested on it is no longer proved.
#[test]
fn a_variant_that_does_not_decrease_fails_with_a_witness() {
    let edit = [("update = [\"bounces_left := bounces_left - 1\"]\n", "")];
    let r = verify_counted_ball(&edit, false);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout.contains("[FAIL] variant, variant `bounces_left`"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("[unverified] livelock, {fly}")
            && r.stdout.contains("[rests on variant `bounces_left`]"),
        "{}",
        r.stdout
    );
    let v: Value = serde_json::from_str(&verify_counted_ball(&edit, true).stdout).unwrap();
    let c = check_of(&v, "variant");
    assert_eq!(c["verdict"], "fail", "{c}");
    assert!(!c["witnesses"].as_array().unwrap().is_empty(), "{c}");
    assert!(c.to_string().contains("bounce"), "{c}");
}

/// Without the counter in the bounce's guard, nothing bounds the bounces:
/// the livelock check fails with a lasso through `bounce`.
#[test]
fn an_unbounded_cycle_fails_the_livelock_check() {
    let edits = [
        (
            "guard = \"x <= 0 & v < 0 & bounces_left >= 1\"",
            "guard = \"x <= 0 & v < 0\"",
        ),
        ("update = [\"bounces_left := bounces_left - 1\"]\n", ""),
        ("edges = [\"bounce\"]", "edges = [\"stop\"]"),
    ];
    let r = verify_counted_ball(&edits, false);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("[FAIL] livelock, {fly}"), "{}", r.stdout);
    let v: Value = serde_json::from_str(&verify_counted_ball(&edits, true).stdout).unwrap();
    let c = check_of(&v, "livelock");
    assert_eq!(c["verdict"], "fail", "{c}");
    assert!(c.to_string().contains("bounce"), "{c}");
}

#[test]
fn the_counted_ball_stops_after_its_bounces() {
    let tmp = tempfile::tempdir().unwrap();
    let ball = spec("examples/counted_ball.toml");
    for (bounces, jumps) in [("3", 4), ("5", 6)] {
        let r = hybrid_robot_in(
            tmp.path(),
            &[
                "simulate",
                ball.to_str().unwrap(),
                "--set",
                &format!("bounces={bounces}"),
                "--samples",
                "0",
                "--out",
                "o",
                "--json",
            ],
        );
        let v = json(&r);
        let run = &v["runs"][0];
        let modes = run["modes"].as_array().unwrap();
        assert_eq!(modes.len(), jumps + 1, "{run}");
        assert_eq!(modes.last().unwrap(), "rest", "{run}");
        assert_eq!(run["start"][2].as_f64(), bounces.parse().ok(), "{run}");
    }
}

#[test]
fn a_counter_is_changed_by_updates_only() {
    let ball = std::fs::read_to_string(spec("examples/counted_ball.toml")).unwrap();
    for (find, replace, expected) in [
        (
            "update = [\"bounces_left := bounces_left - 1\"]",
            "update = [\"v := 0\"]",
            "edge bounce: update: `v` is a real variable: a `reset` assigns it",
        ),
        (
            "reset = [\"v := -c*v\"]",
            "reset = [\"bounces_left := 0\"]",
            "edge bounce: reset: `bounces_left` is discrete: an `update` assigns it",
        ),
        (
            "update = [\"bounces_left := bounces_left - 1\"]",
            "update = [\"bounces_left := bounces_left - x\"]",
            "edge bounce: update: `x` is a real variable: this reads discrete variables only",
        ),
        (
            "flow = [\"x' = v\", \"v' = -g\"]",
            "flow = [\"x' = v\", \"v' = -g\", \"bounces_left' = 1\"]",
            "mode fly: flow: `bounces_left` is discrete: no flow changes it",
        ),
        (
            "initial = \"bounces\"",
            "initial = \"bounces + 1\"",
            "discrete bounces_left: initial: initial 6 is not an integer in [0, 5]",
        ),
        (
            "measure = \"bounces_left\"",
            "measure = \"bounces_left * bounces_left\"",
            "variant bounces_left: measure: `bounces_left * bounces_left` is not affine",
        ),
    ] {
        assert!(ball.contains(find), "{find}");
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("b.toml"), ball.replacen(find, replace, 1)).unwrap();
        let r = hybrid_robot_in(tmp.path(), &["verify", "b.toml"]);
        assert_eq!(r.code, Some(2), "{replace}: {}{}", r.stdout, r.stderr);
        assert!(
            r.stderr.starts_with("error: b.toml:") && r.stderr.contains(expected),
            "{replace}: {}",
            r.stderr
        );
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    }
}

const SWINGING: &str = r#"
[model]
name = "swinging"
variables = ["theta", "w"]
ending = "forever"
step = 0.01

[[mode]]
name = "a"
flow = ["theta' = w", "w' = -sin(theta)"]
invariant = "theta >= -4 & theta <= 4"

[[edge]]
name = "up"
from = "a"
to = "a"
guard = "sin(theta) > 0.9"
reset = ["w := -w"]

[[edge]]
name = "down"
from = "a"
to = "a"
guard = "cos(theta) < -0.3"
reset = ["theta := 0"]
"#;

/// Nonlinear guards are decided by a search over drawn states: an overlap
/// found is a failure whose witness satisfies both guards as evaluated; a
/// pair the search cannot break stays unverified (exit 5), never a pass.
#[test]
fn nonlinear_guards_are_searched_on_drawn_states() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), SWINGING).unwrap();
    let r = hybrid_robot_in(tmp.path(), &["verify", "s.toml", "--json"]);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let c = check_of(&v, "disjointness");
    assert_eq!(c["verdict"], "fail", "{c}");
    let p = &c["witnesses"][0]["point"];
    let theta = p["theta"].as_f64().unwrap();
    assert!(theta.sin() > 0.9 && theta.cos() < -0.3, "{c}");
    assert!((-4.0..=4.0).contains(&theta), "inside the invariant: {c}");
    let text = hybrid_robot_in(tmp.path(), &["verify", "s.toml"]).stdout;
    assert!(
        text.contains("search: 2000 states drawn uniformly in theta in [-8, 8], w in [-10, 10]"),
        "{text}"
    );
    // sin(theta) > 0.9 and sin(theta) < -0.9 never meet: not proved either.
    let apart = SWINGING.replace("cos(theta) < -0.3", "sin(theta) < -0.9");
    std::fs::write(tmp.path().join("apart.toml"), apart).unwrap();
    let r = hybrid_robot_in(tmp.path(), &["verify", "apart.toml"]);
    assert_eq!(r.code, Some(5), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout.contains("[unverified] disjointness, mode `a`"),
        "{}",
        r.stdout
    );
}

const HALVING: &str = r#"
[model]
name = "halving"
variables = ["x", "t"]

[[mode]]
name = "halve"
map = ["x := 0.5*x", "t := t + 1"]
period = 1.0
invariant = "x >= 0"
dwell_budget = 1000

[[mode]]
name = "done"
terminal = true

[[edge]]
name = "small"
from = "halve"
to = "done"
guard = "x <= 0.01"

[[initial]]
modes = ["halve"]
set = "x == 1 & t == 0"
"#;

/// A discrete-time mode (`map`, `period`): it halves x once per step, so
/// x first falls to 0.01 or below after 7 steps (1/128), at time 7. SX and
/// reachability have no form for it and say so (exit 2).
#[test]
fn a_discrete_time_map_steps_and_is_refused_where_only_flows_fit() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("h.toml"), HALVING).unwrap();
    let r = hybrid_robot_in(
        tmp.path(),
        &[
            "simulate",
            "h.toml",
            "--samples",
            "0",
            "--out",
            "o",
            "--json",
        ],
    );
    let v = json(&r);
    let run = &v["runs"][0];
    assert_eq!(run["modes"], serde_json::json!(["halve", "done"]), "{run}");
    assert_eq!(run["jump_times"][0].as_f64(), Some(7.0), "{run}");
    assert_eq!(run["edges"], serde_json::json!(["small"]), "{run}");
    let r = hybrid_robot_in(tmp.path(), &["verify", "h.toml"]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .contains("termination [pass]: every run ends in done or the step budget of halve"),
        "{}",
        r.stdout
    );
    for cmd in [
        &["export", "h.toml", "--format", "sx"][..],
        &["reach", "h.toml"][..],
    ] {
        let r = hybrid_robot_in(tmp.path(), cmd);
        assert_eq!(r.code, Some(2), "{cmd:?}: {}{}", r.stdout, r.stderr);
        assert!(
            r.stderr.contains("mode `halve` is a discrete-time map"),
            "{}",
            r.stderr
        );
        assert_eq!(r.stdout, "");
    }
}

#[test]
fn simulate_says_whether_its_horizon_is_the_models_or_the_default() {
    let tmp = tempfile::tempdir().unwrap();
    let ball = std::fs::read_to_string(spec("examples/counted_ball.toml")).unwrap();
    let declared = hybrid_robot_in(
        tmp.path(),
        &[
            "simulate",
            spec("examples/counted_ball.toml").to_str().unwrap(),
            "--samples",
            "0",
            "--out",
            "a",
        ],
    );
    assert_eq!(declared.code, Some(0), "{}", declared.stderr);
    assert!(
        declared
            .stdout
            .contains("horizon 30: declared by the model"),
        "{}",
        declared.stdout
    );
    // The same model without `horizon = 30.0`.
    assert!(ball.contains("horizon = 30.0\n"));
    std::fs::write(
        tmp.path().join("b.toml"),
        ball.replace("horizon = 30.0\n", ""),
    )
    .unwrap();
    let none = hybrid_robot_in(
        tmp.path(),
        &["simulate", "b.toml", "--samples", "0", "--out", "b"],
    );
    assert_eq!(none.code, Some(0), "{}", none.stderr);
    assert!(
        none.stdout.contains("horizon 10: the model declares none"),
        "{}",
        none.stdout
    );
    let j = json(&hybrid_robot_in(
        tmp.path(),
        &[
            "simulate",
            "b.toml",
            "--samples",
            "0",
            "--out",
            "c",
            "--json",
        ],
    ));
    assert_eq!(j["horizon"], 10.0, "{j}");
    assert_eq!(j["horizon_declared"], false, "{j}");
    // A sample count whose traces cannot be held is refused, nothing written.
    let r = hybrid_robot_in(
        tmp.path(),
        &["simulate", "b.toml", "--samples", "100000000", "--out", "d"],
    );
    assert_eq!(r.code, Some(2), "{}", r.stdout);
    assert!(
        r.stderr
            .contains("b.toml: 100000000 random samples would take about"),
        "{}",
        r.stderr
    );
    assert!(!tmp.path().join("d").exists());
}

/// Two sawtooth clocks in one SX file, neither bound by the other: `fast`
/// (x' = 2) and `slow` (x' = 1), each reset to 0 at x = 1.
const SAWTOOTHS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="fast">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="wrap" type="label" local="false" />
    <location id="1" name="rise">
      <invariant>x &lt;= 1</invariant>
      <flow>x' == 2</flow>
    </location>
    <transition source="1" target="1">
      <label>wrap</label>
      <guard>x &gt;= 1</guard>
      <assignment>x := 0</assignment>
    </transition>
  </component>
  <component id="slow">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="wrap" type="label" local="false" />
    <location id="1" name="rise">
      <invariant>x &lt;= 1</invariant>
      <flow>x' == 1</flow>
    </location>
    <transition source="1" target="1">
      <label>wrap</label>
      <guard>x &gt;= 1</guard>
      <assignment>x := 0</assignment>
    </transition>
  </component>
</sspaceex>
"#;

/// `cycle` takes `--cfg` and `--system` as `verify`, `simulate` and
/// `export` do: the component chosen sets the period (0.5 s for `fast`,
/// 1 s for `slow`), whether named on the command line or by the `.cfg`
/// given; a `--cfg` that does not exist is an error naming it.
#[test]
fn cycle_takes_the_cfg_and_the_system_of_an_sx_model() {
    let tmp = tempfile::tempdir().unwrap();
    let xml = tmp.path().join("saw.xml");
    std::fs::write(&xml, SAWTOOTHS).unwrap();
    let cfg = |system: &str| {
        let f = tmp.path().join(format!("{system}.cfg"));
        let text = format!(
            "system = \"{system}\"\ninitially = \"x == 0.5\"\n\
             time-horizon = 5\nsampling-time = 0.01\n"
        );
        std::fs::write(&f, text).unwrap();
        f
    };
    let (fast, slow) = (cfg("fast"), cfg("slow"));
    let period = |args: &[&str]| {
        let mut all = vec!["cycle", xml.to_str().unwrap(), "--edge", "wrap", "--json"];
        all.extend_from_slice(args);
        let v = json(&hybrid_robot_here(&all));
        assert!(v["state"]["x"].as_f64().unwrap().abs() < 1e-9, "{v}");
        v["period"].as_f64().unwrap()
    };
    let by_cfg_fast = period(&["--cfg", fast.to_str().unwrap()]);
    let by_cfg_slow = period(&["--cfg", slow.to_str().unwrap()]);
    assert!((by_cfg_fast - 0.5).abs() < 1e-6, "{by_cfg_fast}");
    assert!((by_cfg_slow - 1.0).abs() < 1e-6, "{by_cfg_slow}");
    // --system overrides the .cfg's system.
    let overridden = period(&["--cfg", fast.to_str().unwrap(), "--system", "slow"]);
    assert!((overridden - 1.0).abs() < 1e-6, "{overridden}");
    let missing = tmp.path().join("none.cfg");
    let r = hybrid_robot_here(&[
        "cycle",
        xml.to_str().unwrap(),
        "--edge",
        "wrap",
        "--cfg",
        missing.to_str().unwrap(),
    ]);
    assert_eq!(r.code, Some(2), "stderr: {}", r.stderr);
    assert!(r.stderr.contains("none.cfg"), "{}", r.stderr);
}
