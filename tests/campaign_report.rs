//! `campaign` through the binary and the library: the JSON shape (with
//! `--compare`), totals that add up, shards whose merge is the unsharded
//! report, and replays that repeat a campaign's run.

mod cli_support;
use cli_support::hybrid_robot_in as hybrid_robot;

use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::campaign::{
    self, CampaignReport, CampaignSettings, PathKind, PathResult, generate_path, kind_of,
};
use hybrid_robot::controller::{self, ControllerMode, ControllerParams, KfMode};
use serde_json::Value;
use std::fs;
use std::path::Path;

fn json_of(dir: &Path, args: &[&str]) -> Value {
    let r = hybrid_robot(dir, args);
    assert_eq!(r.code, Some(0), "{args:?}: {}", r.stderr);
    assert!(
        r.stderr.is_empty(),
        "no progress bar off a terminal: {}",
        r.stderr
    );
    serde_json::from_str(&r.stdout).unwrap()
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

/// The report without the fields that depend on the machine's speed.
fn without_wall_times(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| {
                    !matches!(
                        k.as_str(),
                        "wall_time_ms" | "wall_time_s" | "paths_per_second"
                    )
                })
                .map(|(k, v)| (k.clone(), without_wall_times(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_wall_times).collect()),
        other => other.clone(),
    }
}

#[test]
fn a_small_campaign_reports_every_kind_with_totals_that_add_up() {
    let tmp = tempfile::tempdir().unwrap();
    let j = json_of(
        tmp.path(),
        &["campaign", "--paths", "20", "--seed", "4", "--json"],
    );
    let h = &j["header"];
    assert_eq!(
        (u(&h["paths"]), u(&h["targets"]), u(&h["seed"])),
        (20, 20, 4)
    );
    assert_eq!(h["shard"], Value::Null);
    assert_eq!(h["controllers"], serde_json::json!(["default"]));
    let t = &j["controllers"]["default"];
    assert_eq!(u(&t["paths"]), 20);
    // The default mix: half inside, a quarter each of the others.
    let kinds = j["by_kind"].as_object().unwrap();
    let paths_of = |k: &str| u(&kinds[k]["default"]["paths"]);
    assert_eq!(
        (
            paths_of("inside"),
            paths_of("needs_bend"),
            paths_of("beyond")
        ),
        (10, 5, 5)
    );
    assert_eq!(u(&t["feasible_paths"]), 15);
    for key in [
        "probe_moves",
        "control_periods",
        "bends",
        "succeeded",
        "reference_control_periods",
        "path_bound",
        "path_bound_for_runs",
        "runs_exceeding_cap",
        "runs_below_path_bound",
    ] {
        let sum: u64 = kinds.values().map(|c| u(&c["default"][key])).sum();
        assert_eq!(sum, u(&t[key]), "{key} adds up over the kinds");
    }
    for (k, c) in kinds {
        assert_eq!(
            u(&c["default"]["path_bound"]),
            u(&j["path_bound"]["by_kind"][k])
        );
    }
    for key in [
        "lower_bound_control_periods",
        "lower_bound_probe_moves",
        "runs_below_bound",
    ] {
        let sum: u64 = kinds
            .values()
            .map(|c| u(&c["default"]["consistency"][key]))
            .sum();
        assert_eq!(
            sum,
            u(&t["consistency"][key]),
            "{key} adds up over the kinds"
        );
    }
    assert_eq!(u(&j["path_bound"]["all"]), u(&t["path_bound"]));
    assert_eq!(
        u(&t["runs_below_path_bound"]),
        0,
        "no run beats the path bound"
    );
    let modes: u64 = t["final_modes"].as_object().unwrap().values().map(u).sum();
    let ended = t["ended"].as_object().unwrap();
    let causes: u64 = ended.values().map(u).sum();
    assert_eq!((modes, causes), (20, 20));
    // How the runs ended, by typed key: q5, q6 or a budget.
    assert_eq!(
        ended.get("q5").map_or(0, u),
        t["final_modes"].get("q5").map_or(0, u)
    );
    for key in ended.keys() {
        assert!(
            key.parse::<campaign::RunEnd>().is_ok(),
            "`{key}` is a run end"
        );
    }
    assert_eq!(
        u(&t["consistency"]["runs_below_bound"]),
        0,
        "no run is below what its own motion books"
    );
    assert_eq!(
        t["success_rate"].as_f64().unwrap(),
        u(&t["succeeded"]) as f64 / 15.0
    );
    assert_eq!(
        u(&t["consistency"]["lower_bound_probe_moves"]),
        4 * (20 + u(&t["bends"])),
        "4 (1 + bends) per path"
    );
    // Coverage is over the ten edges of Fig. 3.
    let never: Vec<&str> = j["edges_never_taken"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    assert!(never.iter().all(|e| campaign::EDGES.contains(e)));
    for e in never {
        assert_eq!(t["edges"].get(e).map_or(0, u), 0);
    }
    assert!(j["paths_per_second"].as_f64().unwrap() > 0.0);
    // The text report.
    let text = hybrid_robot(tmp.path(), &["campaign", "--paths", "20", "--seed", "4"]);
    assert_eq!(text.code, Some(0));
    assert!(
        text.stdout
            .starts_with("campaign: 20 paths of 20 targets, seed 4")
    );
    assert!(text.stdout.contains("edge coverage: "));
    assert!(text.stdout.contains("throughput: 20 paths in "));
}

#[test]
fn compare_gives_every_controller_and_each_pair_its_ratios() {
    let tmp = tempfile::tempdir().unwrap();
    let j = json_of(
        tmp.path(),
        &[
            "campaign",
            "--paths",
            "20",
            "--compare",
            "paper,default,oracle",
            "--json",
        ],
    );
    assert_eq!(
        j["header"]["controllers"],
        serde_json::json!(["paper", "default", "oracle"])
    );
    for c in ["paper", "default", "oracle"] {
        let t = &j["controllers"][c];
        for key in [
            "success_rate",
            "probe_moves",
            "control_periods",
            "bends",
            "wall_time_ms",
            "reference_control_periods",
            "path_bound",
            "control_periods_over_path_bound",
            "runs_exceeding_cap",
            "runs_below_path_bound",
            "consistency",
            "ended",
        ] {
            assert!(t.get(key).is_some(), "controllers.{c}.{key}");
        }
        assert_eq!(u(&t["paths"]), 20, "every controller ran the 20 paths");
        assert_eq!(u(&t["consistency"]["runs_below_bound"]), 0, "{c}");
        assert_eq!(u(&t["runs_below_path_bound"]), 0, "{c}");
        // The path bound is the paths', whichever controller ran them.
        assert_eq!(
            u(&t["path_bound"]),
            u(&j["controllers"]["paper"]["path_bound"]),
            "{c}"
        );
    }
    assert_eq!(
        u(&j["controllers"]["oracle"]["probe_moves"]),
        0,
        "the oracle never probes"
    );
    let pairs = j["pairs"].as_object().unwrap();
    let keys: Vec<&String> = pairs.keys().collect();
    assert_eq!(keys, ["default/oracle", "default/paper", "paper/oracle"]);
    for (key, p) in pairs {
        let (num, den) = key.split_once('/').unwrap();
        assert_eq!(
            (p["numerator"].as_str(), p["denominator"].as_str()),
            (Some(num), Some(den))
        );
        let all = &p["all"];
        let ratio = |k: &str| u(&all["numerator"][k]) as f64 / u(&all["denominator"][k]) as f64;
        assert_eq!(
            all["ratio"]["control_periods"].as_f64(),
            Some(ratio("control_periods")),
            "{key}"
        );
        // The pair's paths: those both ran as predicted, per kind adding up.
        let by_kind: u64 = p["by_kind"]
            .as_object()
            .unwrap()
            .values()
            .map(|t| u(&t["paths"]))
            .sum();
        assert_eq!(by_kind, u(&all["paths"]), "{key}");
        assert!(u(&all["paths"]) <= 20);
    }
    // Every unexpected run is listed with a replay command.
    let as_predicted: u64 = ["paper", "default", "oracle"]
        .iter()
        .map(|c| u(&j["controllers"][*c]["as_predicted"]))
        .sum();
    let unexpected = j["unexpected"].as_array().unwrap();
    assert_eq!(unexpected.len() as u64, 60 - as_predicted);
    for x in unexpected {
        let replay = x["replay"].as_str().unwrap();
        assert!(replay.starts_with(&format!(
            "hybrid-robot campaign --replay {} --kind ",
            x["seed"]
        )));
    }
}

#[test]
fn the_merge_of_the_shards_is_the_unsharded_report() {
    let tmp = tempfile::tempdir().unwrap();
    let base = [
        "campaign",
        "--paths",
        "22",
        "--seed",
        "9",
        "--compare",
        "paper,default,oracle",
        "--json",
    ];
    let whole = json_of(tmp.path(), &base);
    let mut files = Vec::new();
    let mut run = 0;
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard]);
        let r = hybrid_robot(tmp.path(), &args);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let j: Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(
            j["header"]["shard"],
            serde_json::json!({"index": k, "count": 3})
        );
        run += u(&j["header"]["paths_run"]);
        let file = format!("shard{k}.json");
        fs::write(tmp.path().join(&file), r.stdout).unwrap();
        files.push(file);
    }
    assert_eq!(run, 22, "the shards cover the campaign");
    let mut args = vec!["campaign", "merge", "--json"];
    args.extend(files.iter().map(String::as_str));
    let merged = json_of(tmp.path(), &args);
    assert_eq!(without_wall_times(&merged), without_wall_times(&whole));
    // In any order.
    let merged2 = json_of(
        tmp.path(),
        &[
            "campaign", "merge", "--json", &files[2], &files[0], &files[1],
        ],
    );
    assert_eq!(without_wall_times(&merged2), without_wall_times(&whole));
    // The text form of a merge.
    let text = hybrid_robot(
        tmp.path(),
        &["campaign", "merge", &files[0], &files[1], &files[2]],
    );
    assert_eq!(text.code, Some(0));
    assert!(text.stdout.starts_with("campaign: 22 paths"));
}

#[test]
fn merge_refuses_reports_that_do_not_make_one_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (name, extra) in [
        ("a.json", &["--shard", "1/2"][..]),
        ("b.json", &["--shard", "2/2"]),
        ("other.json", &["--shard", "2/2", "--seed", "5"]),
    ] {
        let mut args = vec!["campaign", "--paths", "6", "--json"];
        args.extend(extra);
        let r = hybrid_robot(d, &args);
        assert_eq!(r.code, Some(0));
        fs::write(d.join(name), r.stdout).unwrap();
    }
    fs::write(d.join("junk.json"), "{\"x\": 1}").unwrap();
    for (files, message) in [
        (
            &["a.json"][..],
            "error: campaign merge: shard 2/2 missing (1 of 2 shard reports given); run it again with --shard and merge all 2\n",
        ),
        (
            &["a.json", "a.json", "b.json"],
            "error: a.json: shard 1/2 is also a.json: give each shard once\n",
        ),
        (
            &["a.json", "other.json"],
            "error: merge: reports of different campaigns: 6 paths of 20 targets, seed 0, kinds inside,needs_bend,beyond, controllers default and 6 paths of 20 targets, seed 5, kinds inside,needs_bend,beyond, controllers default\n",
        ),
    ] {
        let mut args = vec!["campaign", "merge"];
        args.extend(files);
        let r = hybrid_robot(d, &args);
        assert_eq!(r.code, Some(2), "{files:?}");
        assert_eq!(r.stderr, message);
    }
    let r = hybrid_robot(d, &["campaign", "merge", "junk.json"]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr
            .starts_with("error: junk.json: not a campaign report"),
        "{}",
        r.stderr
    );
    // A key with a newline in it stays on the error's one line.
    std::fs::write(d.join("newline.json"), "{\"a\\nb\": 1}").unwrap();
    let r = hybrid_robot(d, &["campaign", "merge", "newline.json"]);
    assert_eq!(r.code, Some(2));
    assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    assert!(r.stderr.contains("unknown field `a\\nb`"), "{}", r.stderr);
    let r = hybrid_robot(d, &["campaign", "merge", "nope.json"]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr
            .starts_with("error: nope.json: cannot read the report")
    );
}

#[test]
fn kinds_selects_paths_of_those_kinds_only() {
    let tmp = tempfile::tempdir().unwrap();
    let j = json_of(
        tmp.path(),
        &["campaign", "--paths", "12", "--kinds", "inside", "--json"],
    );
    assert_eq!(j["header"]["kinds"], serde_json::json!(["inside"]));
    let kinds: Vec<&String> = j["by_kind"].as_object().unwrap().keys().collect();
    assert_eq!(kinds, ["inside"]);
    assert_eq!(u(&j["controllers"]["default"]["paths"]), 12);
    let j = json_of(
        tmp.path(),
        &[
            "campaign",
            "--paths",
            "8",
            "--kinds",
            "beyond,needs_bend",
            "--json",
        ],
    );
    let by = j["by_kind"].as_object().unwrap();
    assert_eq!(u(&by["beyond"]["default"]["paths"]), 4);
    assert_eq!(u(&by["needs_bend"]["default"]["paths"]), 4);
    let r = hybrid_robot(tmp.path(), &["campaign", "--kinds", "outside"]);
    assert_eq!(r.code, Some(2));
}

fn settings() -> CampaignSettings {
    CampaignSettings {
        paths: 8,
        targets: 12,
        seed: 5,
        ..CampaignSettings::default()
    }
}

fn same_run(a: &PathResult, b: &PathResult) {
    let strip = |r: &PathResult| PathResult {
        index: None,
        wall_time_ms: 0.0,
        ..r.clone()
    };
    assert_eq!(strip(a), strip(b));
}

/// A replay from the seed and kind alone repeats the campaign's run.
#[test]
fn a_replay_repeats_the_campaigns_run() {
    let s = settings();
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    let start = arm.points().end_effector;
    let spec = hybrid_robot::controller::kinematic_free_spec().unwrap();
    for mode in ControllerMode::ALL {
        let params = ControllerParams {
            mode,
            ..ControllerParams::default()
        };
        let aut = controller::build_automaton(&spec, &params, s.targets).unwrap();
        for i in 0..4 {
            let path = generate_path(&arm, s.seed, i, s.targets);
            assert_eq!(path.kind, kind_of(i));
            let ran = campaign::run_path(&aut, &s, start, &path, mode).unwrap();
            let again = campaign::replay(&s, path.kind, path.seed, mode).unwrap();
            same_run(&ran, &again.result);
            assert_eq!(again.path.targets, path.targets);
            assert!(!again.outcome.report.trace.steps.is_empty(), "full trace");
        }
    }
}

/// The replay command of a report runs through the binary, exits as `run`
/// would, and writes a scenario that `run` repeats.
#[test]
fn the_replay_command_works_and_its_scenario_runs_the_same_path() {
    let s = settings();
    let arm = DeformableArm::new(ArmConfig::default()).unwrap();
    let path = generate_path(&arm, s.seed, 3, s.targets);
    assert_eq!(path.kind, PathKind::Beyond);
    let r = campaign::replay(&s, path.kind, path.seed, ControllerMode::Default).unwrap();
    let command = r.result.replay_command();
    let words: Vec<&str> = command.split_whitespace().collect();
    assert_eq!(words[0], "hybrid-robot");
    let tmp = tempfile::tempdir().unwrap();
    let mut args = words[1..].to_vec();
    args.extend(["--out", "replay", "--json"]);
    let ran = hybrid_robot(tmp.path(), &args);
    let expected_code = match r.result.final_mode {
        KfMode::Q5 => 0,
        KfMode::Q6 => 3,
        _ => 4,
    };
    assert_eq!(ran.code, Some(expected_code), "{}", ran.stderr);
    let summary: Value = serde_json::from_str(&ran.stdout).unwrap();
    assert_eq!(summary["final_mode"], r.result.final_mode.id());
    assert_eq!(u(&summary["control_periods"]), r.result.control_periods);
    assert_eq!(u(&summary["probe_moves"]), r.result.probe_moves);
    // The scenario written next to the run's files repeats it.
    let again = hybrid_robot(
        tmp.path(),
        &["run", "replay/scenario.toml", "--out", "again", "--json"],
    );
    assert_eq!(again.code, Some(expected_code), "{}", again.stderr);
    let a: Value = serde_json::from_str(&again.stdout).unwrap();
    for key in [
        "final_mode",
        "control_periods",
        "probe_moves",
        "infeasible_target",
        "targets_reached",
    ] {
        assert_eq!(a[key], summary[key], "{key}");
    }
    // The text form says whether the run went as its kind predicts.
    let text = hybrid_robot(tmp.path(), &words[1..]);
    assert!(
        text.stdout.contains("replay      beyond path, seed"),
        "{}",
        text.stdout
    );
    // --kind is required with --replay.
    let bad = hybrid_robot(tmp.path(), &["campaign", "--replay", "3"]);
    assert_eq!(bad.code, Some(2));
}

#[test]
fn a_report_round_trips_through_json() {
    let report = campaign::run_campaign(
        &CampaignSettings {
            paths: 6,
            controllers: ControllerMode::ALL.to_vec(),
            ..settings()
        },
        &(),
    )
    .unwrap();
    let text = serde_json::to_string(&report).unwrap();
    let back: CampaignReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back, report);
    let merged = CampaignReport::merge(std::slice::from_ref(&report)).unwrap();
    assert_eq!(merged, report, "an unsharded report merges into itself");
}
