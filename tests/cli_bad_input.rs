//! Bad input exits with 2 and one clear message naming the file, the field
//! and the line; no panic, no backtrace, no files left behind.

mod cli_support;
use cli_support::hybrid_robot_in as hybrid_robot;

use std::fs;
use std::path::Path;

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Runs `run bad.toml` on `text`; expects exit 2 and `expected` as the
/// whole message after `error: `.
fn rejects(text: &str, expected: &str) {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("bad.toml"), text).unwrap();
    let r = hybrid_robot(tmp.path(), &["run", "bad.toml"]);
    assert_eq!(r.code, Some(2), "stderr: {}", r.stderr);
    assert_eq!(r.stderr, format!("error: {expected}\n"));
    assert!(r.stdout.is_empty());
    assert!(!r.stderr.contains("panicked") && !r.stderr.contains("backtrace"));
    assert_eq!(listing(tmp.path()), vec!["bad.toml"], "nothing written");
}

const SQUARE: &str =
    "[[path.generator]]\nshape = \"square\"\ncentre = [0, 0, 0]\nnormal = [1, 0, 0]\n";

#[test]
fn a_missing_file() {
    let tmp = tempfile::tempdir().unwrap();
    let r = hybrid_robot(tmp.path(), &["run", "nope.toml"]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr
            .starts_with("error: nope.toml: cannot read the scenario file"),
        "{}",
        r.stderr
    );
    assert!(listing(tmp.path()).is_empty());
}

#[test]
fn malformed_toml() {
    rejects(
        "[path]\ntargets = [[1, 2, 3]\n",
        "bad.toml:2: malformed TOML: unclosed array, expected `]`",
    );
}

#[test]
fn a_wrong_type() {
    rejects(
        &format!("{SQUARE}size = \"big\"\npoints = 8\n"),
        "bad.toml:5: path.generator[1].size: invalid type: string \"big\", expected f64",
    );
}

#[test]
fn an_unknown_key() {
    rejects(
        "[path]\ntargets = [[1, 2, 3]]\n[camera]\nsigma = 0.1\n",
        "bad.toml:4: camera.sigma: unknown key (expected one of: `noise_sigma_mm`, `seed`)",
    );
}

#[test]
fn non_finite_numbers() {
    rejects(
        "[path]\ntargets = [[1, nan, 3]]\n",
        "bad.toml:2: path.targets[1][2]: must be a finite number, got nan",
    );
    rejects(
        "[path]\ntargets = [[1, 2, 3]]\n[controller]\nr_th_mm = -inf\n",
        "bad.toml:4: controller.r_th_mm: must be a finite number, got -inf",
    );
}

#[test]
fn an_empty_path() {
    rejects(
        "[path]\ntargets = []\n",
        "bad.toml:2: path.targets: the path is empty",
    );
    rejects(
        "name = \"x\"\n[path]\n",
        "bad.toml:2: path: the path is empty: give `targets` or `[[path.generator]]` tables",
    );
}

#[test]
fn non_positive_sizes_and_counts() {
    rejects(
        &format!("{SQUARE}size = -3\npoints = 8\n"),
        "bad.toml:5: path.generator[1].size: must be positive, got -3",
    );
    rejects(
        &format!("{SQUARE}size = 3\npoints = 0\n"),
        "bad.toml:6: path.generator[1].points: must be positive, got 0",
    );
}

#[test]
fn bad_flag_values_exit_2_too() {
    let tmp = tempfile::tempdir().unwrap();
    for args in [
        &["fk", "--joints=1,2,3"][..],
        &["fk", "--joints=1,2,x,4"],
        &["fk", "--joints=1,2,nan,4"],
        &["campaign", "--shard", "0/4"],
        &["campaign", "--shard", "5/4"],
        &["campaign", "--paths", "-3"],
        &["export", "--format", "svg"],
        &["campaign", "merge"],
        &["run"],
        &["nonsense"],
    ] {
        let r = hybrid_robot(tmp.path(), args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(r.stderr.starts_with("error: "), "{args:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{args:?}");
    }
    assert!(listing(tmp.path()).is_empty());
}

/// A valid scenario either runs (and then writes exactly the seven files) or
/// fails with 2 (and then writes nothing): never a partial output.
#[test]
fn a_valid_scenario_leaves_all_files_or_none() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/scenarios/type2-long-line.toml");
    let r = hybrid_robot(
        tmp.path(),
        &["run", scenario.to_str().unwrap(), "--out", "o"],
    );
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    match r.code {
        Some(2) => assert!(listing(tmp.path()).is_empty(), "{:?}", listing(tmp.path())),
        Some(0 | 3 | 4) => assert_eq!(
            listing(&tmp.path().join("o")),
            vec![
                "fig-error.svg",
                "fig-joints.svg",
                "fig-path.svg",
                "replay.html",
                "summary.json",
                "trace.csv",
                "trace.json"
            ]
        ),
        other => panic!("unexpected exit {other:?}: {}", r.stderr),
    }
}

const ONE_TARGET: &str = "[path]\ntargets = [[-500, 200, 400]]\n";

#[test]
fn theta_min_above_theta_max() {
    rejects(
        &format!("{ONE_TARGET}[arm]\ntheta_min = [-3.0, -3.0, 3.0, -6.0]\n"),
        "bad.toml:4: arm.theta_min[3]: theta_min[3] = 3 is not below theta_max[3] = 2.6927937030769655",
    );
    // Only theta_max written: the message points at it.
    rejects(
        &format!("{ONE_TARGET}\n[arm]\ntheta_max = [3.0, 3.0, -3.0, 6.0]\n"),
        "bad.toml:5: arm.theta_max[3]: theta_min[3] = -2.6927937030769655 is not below theta_max[3] = -3",
    );
}

#[test]
fn a_non_positive_radius() {
    rejects(
        &format!("{ONE_TARGET}[arm]\nsphere_radius_mm = 0\n"),
        "bad.toml:4: arm.sphere_radius_mm: must be positive, got 0",
    );
    rejects(
        &format!("{ONE_TARGET}[arm]\nsphere_radius_mm = -25.0\n"),
        "bad.toml:4: arm.sphere_radius_mm: must be positive, got -25",
    );
}

#[test]
fn a_non_positive_threshold() {
    rejects(
        &format!("{ONE_TARGET}\n[controller]\nr_th_mm = 0.0\n"),
        "bad.toml:5: controller.r_th_mm: must be a positive number, got 0",
    );
    rejects(
        &format!("{ONE_TARGET}[controller]\nepsilon_max = -1\n"),
        "bad.toml:4: controller.epsilon_max: must be a positive number, got -1",
    );
}

#[test]
fn other_arm_and_controller_contradictions() {
    rejects(
        &format!("{ONE_TARGET}[arm.friction]\ndynamic_friction_n = 600.0\n"),
        "bad.toml:4: arm.friction.dynamic_friction_n: dynamic_friction_n = 600 is not below static_friction_n = 500 (Assumption 1)",
    );
    rejects(
        &format!("{ONE_TARGET}[arm]\ntheta_initial = [0, 0, 3.0, 0]\n"),
        "bad.toml:4: arm.theta_initial[3]: theta_initial[3] = 3 is outside [-2.6927937030769655, 2.6927937030769655]",
    );
    rejects(
        &format!("{ONE_TARGET}[arm.link1]\nspheres = 0\n"),
        "bad.toml:4: arm.link1.spheres: must be positive, got 0",
    );
    // A count the simulator would try to allocate (24 TB of angles) is
    // refused before anything is built (it aborted the process before).
    rejects(
        &format!("{ONE_TARGET}[arm.link1]\nspheres = 1000000000000\n"),
        "bad.toml:4: arm.link1.spheres: must be at most 100, got 1000000000000",
    );
    rejects(
        &format!("{ONE_TARGET}[controller]\nmode = \"best\"\n"),
        "bad.toml:4: controller.mode: unknown variant `best`, expected one of `paper`, `paper-bounded`, `default`, `oracle`",
    );
    // A newline in the value is escaped: the error stays on one line.
    rejects(
        &format!("{ONE_TARGET}[controller]\nmode = \"a\\nb\"\n"),
        "bad.toml:4: controller.mode: unknown variant `a\\nb`, expected one of `paper`, `paper-bounded`, `default`, `oracle`",
    );
    rejects(
        &format!("{ONE_TARGET}[controller]\nphi_max_rad = 2.0\n"),
        "bad.toml:4: controller.phi_max_rad: must lie in (0, pi/2), got 2",
    );
    rejects(
        &format!("{ONE_TARGET}[controller]\nq2_reset_fraction = 0.0\n"),
        "bad.toml:4: controller.q2_reset_fraction: must lie in (0, 1], got 0",
    );
}
