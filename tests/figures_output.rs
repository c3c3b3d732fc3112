//! `write_run`: every file of a run, written all or nothing.

mod figures_support;

use hybrid_robot::controller::report::{Summary, TraceRecord};
use hybrid_robot::output::{self, CSV_HEADER, OutputError};
use std::fs;
use std::path::Path;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn writes_the_six_files_and_they_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out").join("synthetic");
    let r = figures_support::report(true);
    let w = output::write_run(&dir, &r).unwrap();
    assert_eq!(w.dir, dir);
    assert_eq!(
        names(&dir),
        vec![
            "fig-error.svg",
            "fig-joints.svg",
            "fig-path.svg",
            "summary.json",
            "trace.csv",
            "trace.json"
        ]
    );
    assert_eq!(w.files.len(), 6);
    let summary: Summary =
        serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, r.summary);
    let trace: TraceRecord =
        serde_json::from_slice(&fs::read(dir.join("trace.json")).unwrap()).unwrap();
    assert_eq!(trace, r.trace);
    // the summary has the keys the issue asks for
    let v: serde_json::Value =
        serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "final_mode",
        "termination",
        "targets_total",
        "targets_reached",
        "infeasible_target",
        "control_periods",
        "probe_moves",
        "jacobian_estimations",
        "bends",
        "edges",
        "max_error_at_reach_mm",
        "wall_time_ms",
    ] {
        assert!(v.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(v["bends"][0]["cause"], "Q1");
    assert_eq!(v["bends"][0]["target"], 1);
}

#[test]
fn trace_csv_has_one_row_per_period_record_that_parses_back() {
    let r = figures_support::report(true);
    let csv = output::trace_csv(&r.trace);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), r.trace.steps.len());
    let columns = CSV_HEADER.split(',').count();
    for (row, s) in rows.iter().zip(&r.trace.steps) {
        let c: Vec<&str> = row.split(',').collect();
        assert_eq!(c.len(), columns);
        assert_eq!(c[0].parse::<u64>().unwrap(), s.period);
        assert_eq!(c[1].parse::<u64>().unwrap(), s.jump);
        assert_eq!(c[2], s.mode.id());
        assert_eq!(c[3].parse::<usize>().unwrap(), s.target);
        for k in 0..4 {
            assert_eq!(c[4 + k].parse::<f64>().unwrap(), s.joints[k], "round trip");
        }
        for k in 0..3 {
            assert_eq!(c[8 + k].parse::<f64>().unwrap(), s.end_effector[k]);
            assert_eq!(c[11 + k].parse::<f64>().unwrap(), s.target_position[k]);
        }
        assert_eq!(c[14].parse::<f64>().unwrap(), s.error_mm);
    }
}

#[test]
fn a_second_run_replaces_the_files_and_leaves_no_temporaries() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    output::write_run(&dir, &figures_support::report(true)).unwrap();
    let mut r = figures_support::report(false);
    r.summary.scenario = "second".into();
    output::write_run(&dir, &r).unwrap();
    assert_eq!(names(&dir).len(), 6, "{:?}", names(&dir));
    let s = fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(s.contains("\"second\""));
}

#[test]
fn a_file_in_the_way_of_the_directory_fails_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let blocker = tmp.path().join("out");
    fs::write(&blocker, b"not a directory").unwrap();
    let err = output::write_run(&blocker.join("run"), &figures_support::report(true)).unwrap_err();
    assert!(matches!(err, OutputError::Io { .. }), "{err}");
    assert!(err.to_string().contains("out"), "{err}");
    assert_eq!(names(tmp.path()), vec!["out"]);
    assert_eq!(fs::read(&blocker).unwrap(), b"not a directory");
}

#[test]
fn the_human_summary_names_the_outcome_and_the_bends() {
    let r = figures_support::report(true);
    let text = output::human_summary(&r.summary, None);
    assert!(text.contains("q5 (task accomplished)"));
    assert!(text.contains("20 of 20 reached"));
    assert!(text.contains("bends       4: target 1 (Q1"));
    let mut s = r.summary.clone();
    s.final_mode = hybrid_robot::controller::KfMode::Q6;
    s.infeasible_target = Some(7);
    s.infeasible_reason = Some("|x_tar7 - r0| = 800 mm > L_max1 + L_max2 = 750 mm".into());
    let text = output::human_summary(&s, None);
    assert!(
        text.contains("infeasible  target 7: |x_tar7 - r0| = 800 mm"),
        "{text}"
    );
}
