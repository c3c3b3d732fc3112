//! `run` around the controller: scenario loading, writing the files,
//! printing and the exit status, driven with a synthetic report in place of
//! the controller (`app::run_with`).

#[path = "figures_support/mod.rs"]
mod figures_support;

use hybrid_robot::controller::report::RunReport;
use hybrid_robot::scenario::Scenario;
use hybrid_robot_cli::app::{self, AppError, RunArgs, Status};
use std::fs;
use std::path::{Path, PathBuf};

fn type2() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/scenarios/type2-long-line.toml")
}

fn args(out: &Path, json: bool) -> RunArgs {
    RunArgs {
        scenario: type2(),
        out: Some(out.to_path_buf()),
        json,
        controller: None,
        mcap: false,
        monitor: false,
        set: Vec::new(),
    }
}

fn with_mode(mode: &str) -> RunReport {
    let mut r = figures_support::report(true);
    r.summary.final_mode = hybrid_robot::controller::KfMode::from_id(mode).unwrap();
    r
}

#[test]
fn a_finished_run_writes_its_files_and_prints_a_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let mut seen = None;
    let o = app::run_with(&args(&out, false), |s: &Scenario| {
        seen = Some((s.name.clone(), s.targets.len()));
        Ok(with_mode("q5"))
    })
    .unwrap();
    assert_eq!(
        seen,
        Some(("type2-long-line".to_string(), 20)),
        "the runner gets the scenario"
    );
    assert_eq!(o.status, Status::Ok);
    assert!(o.stdout.contains("q5 (task accomplished)"));
    assert!(o.stdout.contains(&format!("output      {}", out.display())));
    // The three figures, summary.json, trace.json, trace.csv and replay.html.
    assert_eq!(fs::read_dir(&out).unwrap().count(), 7);
}

#[test]
fn json_prints_summary_json_itself() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = app::run_with(&args(&out, true), |_: &Scenario| Ok(with_mode("q5"))).unwrap();
    assert_eq!(
        o.stdout,
        fs::read_to_string(out.join("summary.json")).unwrap()
    );
    assert_eq!(o.stderr, None);
}

#[test]
fn the_final_mode_gives_the_status() {
    let tmp = tempfile::tempdir().unwrap();
    for (mode, status) in [
        ("q5", Status::Ok),
        ("q6", Status::Infeasible),
        ("q2", Status::Stopped),
        ("q1", Status::Stopped),
    ] {
        let mut r = with_mode(mode);
        if mode == "q6" {
            r.summary.infeasible_target = Some(12);
            r.summary.infeasible_reason = Some("too far from the base".into());
        }
        let out = tmp.path().join(mode);
        let o = app::run_with(&args(&out, true), move |_: &Scenario| Ok(r)).unwrap();
        assert_eq!(o.status, status, "{mode}");
        if mode == "q6" {
            assert_eq!(
                o.stderr.as_deref(),
                Some("path infeasible at target 12: too far from the base\n")
            );
        }
    }
}

#[test]
fn a_failed_run_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let e = app::run_with(&args(&out, false), |_: &Scenario| {
        Err(AppError::BadInput("boom".into()))
    });
    assert!(e.is_err());
    assert!(!out.exists());
}

#[test]
fn the_default_output_directory_is_out_slash_name() {
    let s = Scenario::load(&type2()).unwrap();
    assert_eq!(app::default_out_dir(&s), Path::new("out/type2-long-line"));
}
