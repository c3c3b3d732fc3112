//! `cycle --sweep ... --segment M --shard K/N --json` and `cycle merge`:
//! the shards of a sweep merge into exactly the unsharded report with the
//! same --segment, for N = 1, 2, 3 (with N = 2 the loss of stability
//! straddles the two shards: the left shard bisects it); a set with a shard
//! missing, a shard given twice, a corrupt shard or a shard of another sweep
//! is refused with exit 2, the shard named, and nothing on standard output.

mod cli_support;

use cli_support::{Ran, hybrid_robot_here};
use std::path::{Path, PathBuf};

/// Five grid points, 0.013 ..= 0.017, one per segment; the gait loses
/// stability between 0.014 and 0.015.
const SWEEP: [&str; 8] = [
    "cycle",
    "spec/walker.toml",
    "--edge",
    "heel_strike",
    "--sweep",
    "slope=0.013:0.017:0.001",
    "--segment",
    "1",
];

fn run(extra: &[&str]) -> Ran {
    let args: Vec<&str> = SWEEP.iter().copied().chain(extra.iter().copied()).collect();
    hybrid_robot_here(&args)
}

fn ok(r: Ran) -> String {
    assert_eq!(r.code, Some(0), "stderr: {}", r.stderr);
    r.stdout
}

fn shards(dir: &Path, n: u64) -> Vec<PathBuf> {
    (1..=n)
        .map(|k| {
            let shard = format!("{k}/{n}");
            let out = ok(run(&["--shard", &shard, "--json"]));
            let f = dir.join(format!("shard-{k}-of-{n}.json"));
            std::fs::write(&f, out).unwrap();
            f
        })
        .collect()
}

fn merge(files: &[PathBuf]) -> Ran {
    let mut args = vec!["cycle".to_string(), "merge".into()];
    args.extend(files.iter().map(|f| f.display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    hybrid_robot_here(&args)
}

fn refused(r: Ran, needle: &str) {
    assert_eq!(r.code, Some(2), "stderr: {}", r.stderr);
    assert!(r.stdout.is_empty(), "printed: {}", r.stdout);
    assert!(r.stderr.contains(needle), "`{needle}` not in: {}", r.stderr);
}

#[test]
fn sharded_sweeps_merge_into_the_unsharded_report_and_bad_sets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let whole = ok(run(&["--json"]));
    let report: serde_json::Value = serde_json::from_str(&whole).unwrap();
    assert_eq!(report["points"].as_array().unwrap().len(), 5);
    let lost = report["stability_lost_at"].as_f64().unwrap();
    assert!((0.014..0.015).contains(&lost), "lost at {lost}");

    let mut two = Vec::new();
    for n in 1..=3 {
        let files = shards(dir.path(), n);
        assert_eq!(ok(merge(&files)), whole, "N = {n}");
        if n == 2 {
            // The loss lies between the last point of shard 1 and the first
            // of shard 2: shard 1 bisected it, shard 2 has none.
            let s: Vec<serde_json::Value> = files
                .iter()
                .map(|f| serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap())
                .collect();
            assert_eq!(s[0]["stability_lost_at"].as_f64(), Some(lost));
            assert!(s[1]["stability_lost_at"].is_null());
            two = files;
        }
    }

    // The shards in another order merge the same.
    assert_eq!(ok(merge(&[two[1].clone(), two[0].clone()])), whole);
    // Missing, duplicated.
    refused(merge(&two[..1]), "shard 2/2 missing");
    refused(
        merge(&[two[0].clone(), two[0].clone(), two[1].clone()]),
        "shard 1/2 is also",
    );
    // Corrupt: cut short, and a point removed.
    let text = std::fs::read_to_string(&two[1]).unwrap();
    let cut = dir.path().join("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    refused(
        merge(&[two[0].clone(), cut.clone()]),
        "cut.json: not a shard report",
    );
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["points"].as_array_mut().unwrap().pop();
    let short = dir.path().join("short.json");
    std::fs::write(&short, serde_json::to_string(&v).unwrap()).unwrap();
    refused(
        merge(&[two[0].clone(), short]),
        "short.json: shard 2/2 is corrupt",
    );
    // Of another sweep: the same shard of another slope range.
    let other = hybrid_robot_here(&[
        "cycle",
        "spec/walker.toml",
        "--edge",
        "heel_strike",
        "--sweep",
        "slope=0.014:0.017:0.001",
        "--segment",
        "1",
        "--shard",
        "2/2",
        "--json",
    ]);
    let other_file = dir.path().join("other.json");
    std::fs::write(&other_file, ok(other)).unwrap();
    refused(
        merge(&[two[0].clone(), other_file]),
        "other.json: shard 2/2 is of another sweep",
    );
    // Shards of different splits.
    refused(
        merge(&[two[0].clone(), dir.path().join("shard-2-of-3.json")]),
        "of a split in 3",
    );
    // A split needs segments, and no more shards than segments.
    refused(
        hybrid_robot_here(&[
            "cycle",
            "spec/walker.toml",
            "--edge",
            "heel_strike",
            "--sweep",
            "slope=0.013:0.017:0.001",
            "--shard",
            "1/2",
            "--json",
        ]),
        "needs --segment",
    );
    refused(run(&["--shard", "6/6", "--json"]), "N must be at most 5");
}
