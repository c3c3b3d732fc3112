//! `verify`, `export`, `info`, `fk` and `urdf` through the binary, checked
//! against the library (and, for `urdf`, against an XML parser).

mod cli_support;
use cli_support::{Ran, hybrid_robot_here as hybrid_robot};

use hybrid_robot::arm::{ArmConfig, DeformableArm};
use hybrid_robot::controller::ControllerParams;
use hybrid_robot::controller::spec::KINEMATIC_FREE_TOML;
use nalgebra::Vector4;
use serde_json::Value;
use std::fs;

fn json(r: &Ran) -> Value {
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}", r.stdout))
}

fn arm() -> DeformableArm {
    DeformableArm::new(ArmConfig::default()).unwrap()
}

#[test]
fn verify_passes_on_the_shipped_model_and_prints_the_report() {
    let r = hybrid_robot(&["verify"]);
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    let head = r.stdout.lines().next().unwrap_or_default();
    assert!(
        head.starts_with("verification of `kinematic-free`: ")
            && head.contains(" checks, 0 failed, 0 unverified"),
        "{}",
        r.stdout
    );
    // q2's dwell budget and the statement of how every run ends.
    assert!(
        r.stdout.lines().any(|l| l.contains("dwell, mode `q2`")
            && l.contains("at most 2000 steps per visit by its step budget")),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout
            .contains("termination [pass]: every run ends in q5, q6 or the step budget of q2"),
        "{}",
        r.stdout
    );
    let j = json(&hybrid_robot(&["verify", "--json"]));
    assert_eq!(j["automaton"], "kinematic-free");
    let checks = j["checks"].as_array().unwrap();
    let n: usize = head
        .trim_start_matches("verification of `kinematic-free`: ")
        .split(' ')
        .next()
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("{head}"));
    assert_eq!(checks.len(), n);
    assert!(
        checks
            .iter()
            .all(|c| c["verdict"] != "fail" && c["verdict"] != "unverified"),
        "{j}"
    );
}

/// `verify --spec` on the shipped spec edited by `edit`.
fn verify_edited(edit: impl Fn(&str) -> String) -> Ran {
    let spec = edit(KINEMATIC_FREE_TOML);
    assert_ne!(spec, KINEMATIC_FREE_TOML, "the edit changed nothing");
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("mutant.toml");
    fs::write(&file, spec).unwrap();
    hybrid_robot(&["verify", "--spec", file.to_str().unwrap()])
}

#[test]
fn verify_exits_1_with_a_witness_on_a_variant_that_an_edge_does_not_decrease() {
    let r = verify_edited(|t| {
        t.replace(
            "edges = [\"q4->q2\"]\nmeasure = \"targets_left\"",
            "edges = [\"q4->q2\", \"q2->q1\"]\nmeasure = \"targets_left\"",
        )
    });
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    let line = r
        .stdout
        .lines()
        .find(|l| l.contains("[FAIL] variant, variant `targets_left`"))
        .unwrap_or_else(|| panic!("{}", r.stdout));
    assert!(
        line.contains("edge `q2->q1` does not decrease it by 1"),
        "{line}"
    );
}

#[test]
fn verify_exits_1_with_the_cycle_when_the_reestimation_allowance_is_removed() {
    let r = verify_edited(|t| {
        let t = t
            .replace(
                "guard = \"JACOBIAN_BAD & ESTIMATION_LEFT\"",
                "guard = \"JACOBIAN_BAD\"",
            )
            .replace(
                "update = \"estimations_left := estimations_left - 1\"\n",
                "",
            );
        let start = t.find("[[variant]]\nname = \"estimations_left\"").unwrap();
        let end = start + t[start..].find("\n\n").unwrap() + 2;
        format!("{}{}", &t[..start], &t[end..])
    });
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .lines()
            .any(|l| l.contains("[FAIL] livelock") && l.contains("the cycle q1 -> q2 -> q1")),
        "{}",
        r.stdout
    );
}

#[test]
fn verify_exits_1_when_a_check_fails() {
    // q1 -> q2 guarded by `true` overlaps q1 -> q3 and q1 -> q6, with no priority.
    let eq10 = r#"guard = "(true \\ g(q1,q3)) \\ g(q1,q6)""#;
    assert!(KINEMATIC_FREE_TOML.contains(eq10));
    let spec = KINEMATIC_FREE_TOML.replace(eq10, r#"guard = "true""#);
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("overlap.toml");
    fs::write(&file, spec).unwrap();
    let r = hybrid_robot(&["verify", "--spec", file.to_str().unwrap()]);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .lines()
            .any(|l| l.contains("[FAIL] disjointness, mode `q1`")),
        "{}",
        r.stdout
    );
    let j = json(&hybrid_robot(&[
        "verify",
        "--json",
        "--spec",
        file.to_str().unwrap(),
    ]));
    assert!(
        j["checks"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["verdict"] == "fail")
    );
    // A spec that does not parse is bad input.
    fs::write(&file, "name = 3\n").unwrap();
    let r = hybrid_robot(&["verify", "--spec", file.to_str().unwrap()]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.starts_with("error: "), "{}", r.stderr);
    // A key with a newline in it is named on the one line of the error,
    // with the line of the file.
    fs::write(&file, "name = \"k\"\n\"a\\nb\" = 1\n").unwrap();
    let r = hybrid_robot(&["verify", "--spec", file.to_str().unwrap()]);
    assert_eq!(r.code, Some(2));
    assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    assert!(
        r.stderr.starts_with(&format!(
            "error: {}:2:1: unknown field `a\\nb`",
            file.display()
        )),
        "{}",
        r.stderr
    );
    // A spec that names an atom with no Rust binding is bad input, and the
    // error names that file (not the shipped one), the atom's line and
    // column, and what the registry does bind.
    let renamed = KINEMATIC_FREE_TOML
        .replace("name = \"NO_BEND_LEFT\"", "name = \"NO_BEND\"")
        .replace("& NO_BEND_LEFT)", "& NO_BEND)")
        .replace("| NO_BEND_LEFT)", "| NO_BEND)");
    let line = 1 + renamed[..renamed.find("name = \"NO_BEND\"").unwrap()]
        .matches('\n')
        .count();
    fs::write(&file, renamed).unwrap();
    let r = hybrid_robot(&["verify", "--spec", file.to_str().unwrap()]);
    assert_eq!(r.code, Some(2), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stderr.starts_with(&format!(
            "error: {}:{line}:9: atom: atom `NO_BEND` has no rust binding in the registry (it binds FAR, Q1, Q2, REACHED, JACOBIAN_BAD, NO_BEND_LEFT)",
            file.display()
        )),
        "{}",
        r.stderr
    );
}

#[test]
fn export_prints_the_ten_edges_in_each_format() {
    let dot = hybrid_robot(&["export", "--format", "dot"]);
    assert_eq!(dot.code, Some(0));
    assert!(dot.stdout.starts_with("digraph \"kinematic-free\""));
    assert_eq!(
        dot.stdout.matches(" -> ").count(),
        10 + 1,
        "ten edges and the initial arrow"
    );
    let mermaid = hybrid_robot(&["export", "--format", "mermaid"]);
    assert_eq!(mermaid.code, Some(0));
    assert!(mermaid.stdout.starts_with("stateDiagram-v2"));
    let j = json(&hybrid_robot(&["export", "--format", "json"]));
    let edges = j["edges"].as_array().unwrap();
    let mut labels: Vec<&str> = edges.iter().map(|e| e["label"].as_str().unwrap()).collect();
    labels.sort();
    assert_eq!(labels, hybrid_robot::campaign::EDGES);
    assert_eq!(
        hybrid_robot(&["export"]).stdout,
        dot.stdout,
        "dot is the default"
    );
}

#[test]
fn info_json_has_the_keys_of_the_issue_with_the_librarys_values() {
    let r = hybrid_robot(&["info", "--json"]);
    assert_eq!(r.code, Some(0));
    let j = json(&r);
    let d = arm().describe();
    let v3 = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    assert_eq!(v3(&j["r0"]), vec![d.r0.x, d.r0.y, d.r0.z]);
    assert_eq!(
        v3(&j["end_effector"]),
        vec![d.end_effector.x, d.end_effector.y, d.end_effector.z]
    );
    for (key, value) in [
        ("l1_mm", d.l1_mm),
        ("l2_mm", d.l2_mm),
        ("l_max1_mm", d.l_max1_mm),
        ("l_max2_mm", d.l_max2_mm),
        ("sphere_radius_mm", d.sphere_radius_mm),
    ] {
        assert_eq!(j[key].as_f64(), Some(value), "{key}");
    }
    assert_eq!(v3(&j["tool_offset_mm"]), d.tool_offset_mm.to_vec());
    assert_eq!(v3(&j["theta_min"]), d.theta_min.to_vec());
    assert_eq!(v3(&j["theta_max"]), d.theta_max.to_vec());
    assert_eq!(v3(&j["theta_initial"]), d.theta_initial.to_vec());
    // `controller` has every parameter, with its value.
    let expected = serde_json::to_value(ControllerParams::default()).unwrap();
    assert_eq!(j["controller"], expected);
    let back: ControllerParams = serde_json::from_value(j["controller"].clone()).unwrap();
    assert_eq!(back, ControllerParams::default());
    // The text form names the same things.
    let text = hybrid_robot(&["info"]);
    assert_eq!(text.code, Some(0));
    for word in ["r0", "end_effector", "theta_min", "r_th_mm", "epsilon_max"] {
        assert!(text.stdout.contains(word), "{word}:\n{}", text.stdout);
    }
}

#[test]
fn fk_json_gives_the_four_points_of_the_library() {
    let joints = [0.3, -0.7, 1.1, 2.0];
    let r = hybrid_robot(&["fk", "--joints=0.3,-0.7,1.1,2.0", "--json"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let j = json(&r);
    let obj = j.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(keys, ["end_effector", "r0", "r3", "r4"]);
    let p = arm().points_at(&Vector4::from(joints));
    for (key, v) in [
        ("r0", p.r0),
        ("r3", p.r3),
        ("r4", p.r4),
        ("end_effector", p.end_effector),
    ] {
        let got: Vec<f64> = j[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(got, vec![v.x, v.y, v.z], "{key}");
    }
    // Text form, and the negative first value written without `=`.
    let t = hybrid_robot(&["fk", "--joints", "-0.3,0,1,0"]);
    assert_eq!(t.code, Some(0), "{}", t.stderr);
    assert!(
        t.stdout
            .starts_with("r0            [0.000, 200.000, 400.000] mm")
    );
}

#[test]
fn fk_refuses_joints_beyond_the_limits() {
    let r = hybrid_robot(&["fk", "--joints=0,0,3.0,0"]);
    assert_eq!(r.code, Some(2));
    assert_eq!(
        r.stderr,
        "error: --joints: joint 3 = 3 rad is outside its limits [-2.6927937030769655, 2.6927937030769655]\n"
    );
    assert!(r.stdout.is_empty());
}

#[test]
fn urdf_is_xml_with_the_four_joints_and_out_writes_the_same_document() {
    let r = hybrid_robot(&["urdf"]);
    assert_eq!(r.code, Some(0));
    let doc = roxmltree::Document::parse(&r.stdout).unwrap();
    let robot = doc.root_element();
    assert_eq!(robot.tag_name().name(), "robot");
    let joint = |name: &str| {
        robot
            .children()
            .find(|n| n.has_tag_name("joint") && n.attribute("name") == Some(name))
    };
    let cfg = ArmConfig::default();
    for (i, lim) in cfg.theta_max.iter().enumerate() {
        let j = joint(&format!("joint{}", i + 1)).unwrap();
        assert_eq!(j.attribute("type"), Some("revolute"));
        let limit = j.children().find(|n| n.has_tag_name("limit")).unwrap();
        let upper: f64 = limit.attribute("upper").unwrap().parse().unwrap();
        let lower: f64 = limit.attribute("lower").unwrap().parse().unwrap();
        assert_eq!((lower, upper), (cfg.theta_min[i], *lim));
    }
    let links: Vec<&str> = robot
        .children()
        .filter(|n| n.has_tag_name("link"))
        .filter_map(|n| n.attribute("name"))
        .collect();
    assert!(links.contains(&"world") && links.contains(&"end_effector"));
    assert_eq!(links.iter().filter(|l| l.contains("sphere")).count(), 15);

    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("arm.urdf");
    let w = hybrid_robot(&["urdf", "--out", file.to_str().unwrap()]);
    assert_eq!(w.code, Some(0), "{}", w.stderr);
    assert_eq!(w.stdout, format!("wrote {}\n", file.display()));
    assert_eq!(fs::read_to_string(&file).unwrap(), r.stdout);
}

/// `verify --controller paper`: the paper's automaton as printed fails
/// with its bend cycle and a state (exit 1), while the shipped automaton,
/// which both controllers run, is proved (exit 0); `export --controller
/// paper` draws the printed guards; a model file has no controllers.
#[test]
fn verify_controller_paper_refutes_the_papers_automaton_as_printed() {
    let r = hybrid_robot(&["verify", "--controller", "paper"]);
    assert_eq!(r.code, Some(1), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .starts_with("verification of `kinematic-free (as printed)`: "),
        "{}",
        r.stdout
    );
    // Its witnesses are states of the paper's controller.
    assert!(
        r.stdout.contains("mode: paper") && !r.stdout.contains("mode: default"),
        "{}",
        r.stdout
    );
    let livelock = r
        .stdout
        .lines()
        .position(|l| l.contains("[FAIL] livelock"))
        .unwrap_or_else(|| panic!("{}", r.stdout));
    let lines: Vec<&str> = r.stdout.lines().collect();
    assert!(
        lines[livelock].contains("the cycle q1 -> q3 -> q1"),
        "{}",
        r.stdout
    );
    assert!(
        lines[livelock + 2].contains("for ever q1 -(q1->q3)-> q3 -(q3->q1)->")
            && lines[livelock + 2].contains("targets_left = 20"),
        "{}",
        r.stdout
    );
    // With the two termination bounds (the paper's law in the shipped
    // automaton) every run is proved to end.
    for default in [
        hybrid_robot(&["verify", "--controller", "paper-bounded"]),
        hybrid_robot(&["verify", "--controller", "default"]),
        hybrid_robot(&["verify"]),
    ] {
        assert_eq!(default.code, Some(0), "{}", default.stdout);
        assert!(
            default
                .stdout
                .contains("termination [pass]: every run ends in q5, q6"),
            "{}",
            default.stdout
        );
    }
    let printed = hybrid_robot(&["export", "--controller", "paper", "--format", "json"]);
    assert_eq!(printed.code, Some(0), "{}", printed.stderr);
    let shipped = hybrid_robot(&["export", "--format", "json"]);
    assert!(shipped.stdout.contains("BEND_LEFT") && shipped.stdout.contains("ESTIMATION_LEFT"));
    assert!(
        !printed.stdout.contains("BEND_LEFT")
            && !printed.stdout.contains("ESTIMATION_LEFT")
            && !printed.stdout.contains("estimations_left"),
        "{}",
        printed.stdout
    );
    let walker = concat!(env!("CARGO_MANIFEST_DIR"), "/spec/walker.toml");
    let refused = hybrid_robot(&["verify", walker, "--controller", "paper"]);
    assert_eq!(refused.code, Some(2), "{}", refused.stdout);
    assert!(
        refused.stderr.contains("--controller"),
        "{}",
        refused.stderr
    );
}

/// `run --set` overrides one setting of the scenario's tables as the file
/// would, and `sensitivity` prints one row per run; a key the tables do
/// not have, or a section other than controller and arm, is refused with
/// exit 2 naming it, before any run.
#[test]
fn run_set_and_sensitivity_change_one_setting_and_refuse_unknown_keys() {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/spec/scenarios/type2-long-line.toml"
    );
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let small = hybrid_robot(&[
        "run",
        scenario,
        "--controller",
        "paper-bounded",
        "--set",
        "controller.probe_rad=0.001",
        "--out",
        out.to_str().unwrap(),
    ]);
    // The smaller probe spends the bounded paper's bends at target 16 and
    // leaves its run in q2 until the dwell budget (exit 4).
    assert_eq!(small.code, Some(4), "{}{}", small.stdout, small.stderr);
    assert!(small.stdout.contains("final mode  q2"), "{}", small.stdout);
    let table = hybrid_robot(&[
        "sensitivity",
        scenario,
        "--controller",
        "paper-bounded",
        "--vary",
        "controller.probe_rad=0.001;0.005",
    ]);
    assert_eq!(table.code, Some(0), "{}", table.stderr);
    let rows: Vec<&str> = table
        .stdout
        .lines()
        .filter(|l| l.starts_with("| "))
        .collect();
    assert_eq!(rows.len(), 4, "{}", table.stdout);
    let tail = |r: &str| r.splitn(4, '|').nth(3).unwrap_or_default().to_string();
    assert!(
        rows[2].starts_with("| controller.probe_rad | 0.001 | dwell_budget_in_q2 |"),
        "{}",
        rows[2]
    );
    // The paper as printed has no bend bound: without the tool offset it
    // bends at target 8 until the executor's jump budget ends the run; a
    // bare word is a string setting (eq. 19 read in millimetres).
    let printed = hybrid_robot(&[
        "sensitivity",
        scenario,
        "--controller",
        "paper",
        "--vary",
        "arm.tool_offset_mm=[0,0,0]",
        "--vary",
        "controller.epsilon_max_unit=mm",
    ]);
    assert_eq!(printed.code, Some(0), "{}", printed.stderr);
    let prows: Vec<&str> = printed
        .stdout
        .lines()
        .filter(|l| l.starts_with("| "))
        .collect();
    assert_eq!(prows.len(), 4, "{}", printed.stdout);
    assert!(
        prows[2].starts_with("| arm.tool_offset_mm | [0,0,0] | jump_budget_in_q1 |"),
        "{}",
        prows[2]
    );
    assert!(
        prows[3].starts_with("| controller.epsilon_max_unit | mm | q5 |")
            && tail(prows[3]) != tail(prows[1]),
        "{}",
        printed.stdout
    );
    // 0.005 is the default: the same run as the scenario as written.
    assert_eq!(tail(rows[1]), tail(rows[3]), "{}", table.stdout);
    for bad in [
        "controller.nope=1",
        "camera.sigma=1",
        "controller.probe_rad=abc",
    ] {
        let r = hybrid_robot(&["sensitivity", scenario, "--vary", bad]);
        assert_eq!(r.code, Some(2), "{bad}: {}", r.stdout);
        assert!(r.stdout.is_empty(), "{bad}: {}", r.stdout);
        let key = bad.split('=').next().unwrap();
        assert!(r.stderr.contains(key), "{bad}: {}", r.stderr);
    }
}

/// `bends` puts each controller's bends beside what the scenario's
/// `[reported]` section says the paper saw, and refuses a scenario without
/// one, or with a reported bend at a target the path does not have (exit 2).
#[test]
fn bends_compares_each_controllers_bends_with_the_reported_ones() {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/spec/scenarios/type2-long-line.toml"
    );
    let r = hybrid_robot(&["bends", scenario, "--compare", "paper,default"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let rows: Vec<&str> = r.stdout.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(rows.len(), 4, "{}", r.stdout);
    assert!(
        rows[1]
            .ends_with("| 4: 1 (Q1, shorter), 6 (Q2, longer), 9 (Q2, longer), 18 (Q1, longer) |"),
        "{}",
        rows[1]
    );
    assert!(
        rows[2].starts_with("| paper | q5 | 20 of 20 |"),
        "{}",
        rows[2]
    );
    assert!(
        rows[3].starts_with("| default | q5 | 20 of 20 |"),
        "{}",
        rows[3]
    );
    // The first bend of the default shortens L1 (its shell test).
    assert!(rows[3].contains("1 (Q1, 500.0 -> "), "{}", rows[3]);
    assert!(
        r.stdout
            .contains("bends at the reported bend targets (1, 6, 9, 18): paper: 1; default: 1"),
        "{}",
        r.stdout
    );
    let tmp = tempfile::tempdir().unwrap();
    let plain = tmp.path().join("plain.toml");
    std::fs::write(&plain, "[path]\ntargets = [[-540.0, 200.0, 400.0]]\n").unwrap();
    let refused = hybrid_robot(&["bends", plain.to_str().unwrap()]);
    assert_eq!(refused.code, Some(2), "{}", refused.stdout);
    assert!(refused.stderr.contains("reported"), "{}", refused.stderr);
    let wrong = tmp.path().join("wrong.toml");
    std::fs::write(
        &wrong,
        "[path]\ntargets = [[-540.0, 200.0, 400.0]]\n\n[reported]\nsource = \"x\"\nbends = [{ target = 2, cause = \"Q1\", l1 = \"longer\" }]\n",
    )
    .unwrap();
    let refused = hybrid_robot(&["bends", wrong.to_str().unwrap()]);
    assert_eq!(refused.code, Some(2), "{}", refused.stdout);
    assert!(
        refused.stderr.contains("reported.bends[0].target"),
        "{}",
        refused.stderr
    );
    assert!(refused.stdout.is_empty(), "{}", refused.stdout);
}
