//! `campaign merge` over the shard reports of one campaign, as a cluster
//! leaves them: the full set merges into the unsharded report (but for wall
//! times); a set with a shard missing, a shard given twice, a partial or a
//! corrupt shard report, or shards of different splits is refused with
//! exit 2, the shard or its file named, and nothing on standard output.

mod cli_support;

use cli_support::{Ran, hybrid_robot_in};
use serde_json::Value;
use std::path::{Path, PathBuf};

const SHARDS: u64 = 4;

/// `campaign --paths 10 --targets 4 --seed 5 [--shard K/N] --json`.
fn campaign(dir: &Path, shard: Option<(u64, u64)>) -> String {
    let mut args = vec![
        "campaign".to_string(),
        "--paths".into(),
        "10".into(),
        "--targets".into(),
        "4".into(),
        "--seed".into(),
        "5".into(),
        "--jobs".into(),
        "1".into(),
        "--json".into(),
    ];
    if let Some((k, n)) = shard {
        args.push("--shard".into());
        args.push(format!("{k}/{n}"));
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let ran = hybrid_robot_in(dir, &args);
    assert_eq!(ran.code, Some(0), "{}", ran.stderr);
    ran.stdout
}

/// The shard reports `shard-K.json` of a split in `n`, written to `dir`.
fn shard_files(dir: &Path, n: u64) -> Vec<PathBuf> {
    (1..=n)
        .map(|k| {
            let f = dir.join(format!("shard-{k}.json"));
            std::fs::write(&f, campaign(dir, Some((k, n)))).unwrap();
            f
        })
        .collect()
}

fn merge(dir: &Path, files: &[PathBuf]) -> Ran {
    let mut args = vec!["campaign".to_string(), "merge".into(), "--json".into()];
    args.extend(files.iter().map(|f| f.display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    hybrid_robot_in(dir, &args)
}

/// A report with its wall-time fields removed (they are the only fields a
/// merge does not reproduce).
fn without_wall_times(v: &mut Value) {
    match v {
        Value::Object(map) => {
            map.retain(|k, _| {
                !matches!(
                    k.as_str(),
                    "wall_time_s" | "paths_per_second" | "wall_time_ms"
                )
            });
            map.values_mut().for_each(without_wall_times);
        }
        Value::Array(items) => items.iter_mut().for_each(without_wall_times),
        _ => {}
    }
}

/// Asserts a refusal: exit 2, no report printed, and `needles` in the error.
fn assert_refused(ran: &Ran, needles: &[&str]) {
    assert_eq!(
        ran.code,
        Some(2),
        "stdout: {}\nstderr: {}",
        ran.stdout,
        ran.stderr
    );
    assert!(
        ran.stdout.is_empty(),
        "a partial report was printed: {}",
        ran.stdout
    );
    for n in needles {
        assert!(ran.stderr.contains(n), "`{n}` not in: {}", ran.stderr);
    }
    assert!(!ran.stderr.contains("panicked"), "{}", ran.stderr);
}

#[test]
fn the_full_shard_set_merges_into_the_unsharded_report() {
    let tmp = tempfile::tempdir().unwrap();
    let files = shard_files(tmp.path(), SHARDS);
    let ran = merge(tmp.path(), &files);
    assert_eq!(ran.code, Some(0), "{}", ran.stderr);
    let mut merged: Value = serde_json::from_str(&ran.stdout).unwrap();
    let mut whole: Value = serde_json::from_str(&campaign(tmp.path(), None)).unwrap();
    without_wall_times(&mut merged);
    without_wall_times(&mut whole);
    assert_eq!(merged, whole);
    assert_eq!(merged["header"]["paths_run"], 10);
}

#[test]
fn a_missing_shard_is_refused_by_its_name() {
    let tmp = tempfile::tempdir().unwrap();
    let mut files = shard_files(tmp.path(), SHARDS);
    files.remove(2);
    assert_refused(&merge(tmp.path(), &files), &["shard 3/4 missing"]);
}

#[test]
fn a_shard_given_twice_is_refused_naming_both_files() {
    let tmp = tempfile::tempdir().unwrap();
    let mut files = shard_files(tmp.path(), SHARDS);
    let copy = tmp.path().join("copy-of-2.json");
    std::fs::copy(&files[1], &copy).unwrap();
    files[3] = copy;
    assert_refused(
        &merge(tmp.path(), &files),
        &["copy-of-2.json", "shard-2.json", "shard 2/4"],
    );
}

#[test]
fn a_truncated_shard_report_is_refused_by_its_file() {
    let tmp = tempfile::tempdir().unwrap();
    let files = shard_files(tmp.path(), SHARDS);
    // A task killed while it wrote: half a JSON document.
    let text = std::fs::read_to_string(&files[1]).unwrap();
    std::fs::write(&files[1], &text[..text.len() / 2]).unwrap();
    assert_refused(
        &merge(tmp.path(), &files),
        &["shard-2.json", "not a campaign report"],
    );
}

#[test]
fn a_corrupt_shard_report_is_refused_by_its_file() {
    let tmp = tempfile::tempdir().unwrap();
    let files = shard_files(tmp.path(), SHARDS);
    std::fs::write(&files[0], "srun: error: task 0: Killed\n").unwrap();
    assert_refused(&merge(tmp.path(), &files), &["shard-1.json"]);
    std::fs::write(&files[0], "").unwrap();
    assert_refused(&merge(tmp.path(), &files), &["shard-1.json"]);
}

#[test]
fn a_partial_shard_report_is_refused_by_its_file() {
    let tmp = tempfile::tempdir().unwrap();
    let files = shard_files(tmp.path(), SHARDS);
    // Well-formed JSON that covers fewer paths than its slice.
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&files[2]).unwrap()).unwrap();
    let run = v["header"]["paths_run"].as_u64().unwrap();
    v["header"]["paths_run"] = Value::from(run - 1);
    std::fs::write(&files[2], v.to_string()).unwrap();
    assert_refused(
        &merge(tmp.path(), &files),
        &["shard-3.json", "shard 3/4 is partial", "its slice has"],
    );
}

#[test]
fn shards_of_different_splits_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let mut files = shard_files(tmp.path(), SHARDS);
    let other = tmp.path().join("of-three.json");
    std::fs::write(&other, campaign(tmp.path(), Some((2, 3)))).unwrap();
    files[1] = other;
    assert_refused(&merge(tmp.path(), &files), &["of-three.json", "split in 3"]);
}

#[test]
fn a_missing_file_is_refused_by_its_name() {
    let tmp = tempfile::tempdir().unwrap();
    let mut files = shard_files(tmp.path(), SHARDS);
    files[3] = tmp.path().join("shard-4-never-written.json");
    assert_refused(
        &merge(tmp.path(), &files),
        &["shard-4-never-written.json", "cannot read"],
    );
}
