//! `simulate` of a bound model file (spec/kinematic-free.toml): the
//! controller built from the file tracks a scenario's path and writes what
//! `run` writes; without a scenario, or with a flag that only a model file
//! takes, it is refused with exit 2 and nothing written.

mod cli_support;
use cli_support::hybrid_robot_here;

use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

fn shipped(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .to_string_lossy()
        .into_owned()
}

/// summary.json without its wall time, which two runs never share.
fn summary(dir: &Path) -> Value {
    let mut v: Value =
        serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    assert!(o.remove("wall_time_ms").is_some(), "no wall time: {o:?}");
    v
}

#[test]
fn simulating_the_bound_spec_on_a_scenario_is_the_run_of_that_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let (sim, run): (PathBuf, PathBuf) = (tmp.path().join("sim"), tmp.path().join("run"));
    let scenario = shipped("spec/scenarios/type2-long-line.toml");
    let s = hybrid_robot_here(&[
        "simulate",
        &shipped("spec/kinematic-free.toml"),
        "--scenario",
        &scenario,
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(s.code, Some(0), "{}", s.stderr);
    assert!(s.stdout.contains("final mode  q5"), "{}", s.stdout);
    let r = hybrid_robot_here(&["run", &scenario, "--out", run.to_str().unwrap()]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    for name in ["trace.json", "trace.csv", "fig-path.svg"] {
        assert_eq!(
            fs::read(sim.join(name)).unwrap(),
            fs::read(run.join(name)).unwrap(),
            "{name}"
        );
    }
    assert_eq!(summary(&sim), summary(&run));
}

#[test]
fn a_bound_spec_without_a_scenario_or_with_a_model_files_flag_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let spec = shipped("spec/kinematic-free.toml");
    let scenario = shipped("spec/scenarios/type2-long-line.toml");
    let o = out.to_str().unwrap();
    for (args, says) in [
        (vec!["simulate", &spec, "--out", o], "--scenario FILE"),
        (
            vec![
                "simulate",
                &spec,
                "--scenario",
                &scenario,
                "--samples",
                "3",
                "--out",
                o,
            ],
            "--samples",
        ),
        (
            vec![
                "simulate",
                &spec,
                "--scenario",
                &scenario,
                "--init",
                "x=1",
                "--out",
                o,
            ],
            "--init",
        ),
        (
            vec![
                "simulate",
                &spec,
                "--scenario",
                &scenario,
                "--set",
                "g=1",
                "--out",
                o,
            ],
            "--set",
        ),
    ] {
        let r = hybrid_robot_here(&args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stdout);
        assert!(r.stderr.contains(says), "{args:?}: {}", r.stderr);
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    let walker = shipped("spec/walker.toml");
    let r = hybrid_robot_here(&["simulate", &walker, "--scenario", &scenario, "--out", o]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr.contains("--scenario goes with a bound model file"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
}
