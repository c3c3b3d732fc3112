//! Campaigns of seeded random paths of 20 targets, on every core rayon
//! finds (2 on the reference machine):
//!
//! - `run_campaign` with `CampaignSettings { paths: 1000, .. }`: seed 1, the
//!   default mix (half inside the initial workspace, a quarter needing
//!   bends, a quarter with a target beyond reach), the default controller;
//! - the same with the default's one-target lookahead step instead of its
//!   whole-period planner (`plan_horizon = 0`), side by side: the planner's
//!   cost in time and what it saves in periods (each campaign prints its
//!   periods per path kind against the path bound, and the default's are
//!   asserted to meet the goals, 1.10x inside and 1.3x needing bends);
//! - the same for the paper's controller;
//! - the 1,000 first paths of the mix that need no bend (kind `inside`),
//!   run the way `run_campaign` runs them (one prebuilt automaton, rayon
//!   over the paths), for the paths-per-second figure.
//!
//! Paths per second is 1000 divided by the time per iteration. Each
//! campaign's outcome is printed once before the measurements.
//!
//! Group `merge`: `campaign merge --json` (`app::campaign_merge`: read,
//! parse and check every shard file, merge, print the JSON report) over
//! the 8, 64 and 512 shard reports of one campaign of 2,048 paths of 20
//! targets (seed 1, default controller), written once to a temporary
//! directory; the merged report is checked against the unsharded one
//! before it is measured.

use std::time::Duration;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use hybrid_robot::arm::DeformableArm;
use hybrid_robot::campaign::{
    CampaignReport, CampaignSettings, PathKind, PathResult, Shard, generate_path, kind_of,
    run_campaign, run_path,
};
use hybrid_robot::controller::{ControllerMode, ControllerParams, KfMode, build_automaton};
use hybrid_robot_cli::app;
use rayon::prelude::*;

const PATHS: u64 = 1000;

fn settings(mode: ControllerMode) -> CampaignSettings {
    CampaignSettings {
        paths: PATHS,
        controllers: vec![mode],
        ..CampaignSettings::default()
    }
}

fn campaign(s: &CampaignSettings) -> CampaignReport {
    run_campaign(s, &()).expect("the campaign runs")
}

/// The first `PATHS` indices of the default mix whose kind is `inside`.
fn inside_indices() -> Vec<u64> {
    (0..)
        .filter(|&i| kind_of(i) == PathKind::Inside)
        .take(PATHS as usize)
        .collect()
}

fn bench_campaign(c: &mut Criterion) {
    let mut group = c.benchmark_group("campaign");
    group
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));

    // The default with its whole-period planner, the default with the
    // one-target lookahead step instead (`plan_horizon = 0`), side by side,
    // and the paper's method.
    let lookahead = CampaignSettings {
        params: ControllerParams {
            plan_horizon: 0,
            ..ControllerParams::default()
        },
        ..settings(ControllerMode::Default)
    };
    let runs = [
        ("default", settings(ControllerMode::Default)),
        ("default, one-target lookahead", lookahead),
        ("paper", settings(ControllerMode::Paper)),
    ];
    for (name, s) in runs {
        let mode = s.controllers[0];
        let r = campaign(&s);
        let t = &r.controllers[&mode];
        println!(
            "campaign {} paths ({name}): {:.0} paths/s, success {:.4} of {} feasible, \
             {} as predicted, {} control periods (path bound {}), {} probe moves (booked {}), \
             {} bends",
            PATHS,
            r.paths_per_second,
            t.success_rate.unwrap_or(f64::NAN),
            t.feasible_paths,
            t.as_predicted,
            t.control_periods,
            t.path_bound,
            t.probe_moves,
            t.consistency.lower_bound_probe_moves,
            t.bends
        );
        for (kind, per) in &r.by_kind {
            if let Some(k) = per.get(&mode) {
                println!(
                    "  {kind}: {} paths, {} succeeded, {} control periods (path bound {}, \
                     {:.4}x), {} probe moves (booked {}), {} bends",
                    k.paths,
                    k.succeeded,
                    k.control_periods,
                    k.path_bound,
                    k.control_periods_over_path_bound.unwrap_or(f64::NAN),
                    k.probe_moves,
                    k.consistency.lower_bound_probe_moves,
                    k.bends
                );
            }
        }
        if name == "default" {
            // The goals of the default against the path bound, on the paths
            // measured here: 1.10x inside the workspace, 1.3x needing bends,
            // every feasible path tracked.
            for (kind, goal) in [(PathKind::Inside, 1.10), (PathKind::NeedsBend, 1.3)] {
                let k = &r.by_kind[&kind][&mode];
                assert_eq!(
                    k.succeeded, k.feasible_paths,
                    "{kind}: not every path tracked"
                );
                assert!(
                    k.control_periods as f64 <= goal * k.path_bound as f64,
                    "{kind}: {} periods over {goal} x the path bound {}",
                    k.control_periods,
                    k.path_bound
                );
            }
        }
        group.bench_function(format!("run_campaign 1000 paths ({name})"), |b| {
            b.iter(|| campaign(&s).controllers.len())
        });
    }

    // The paths that need no bend.
    let s = settings(ControllerMode::Default);
    let arm = DeformableArm::new(s.arm.clone()).expect("the default arm builds");
    let spec =
        hybrid_robot::controller::kinematic_free_spec().expect("spec/kinematic-free.toml loads");
    let aut = build_automaton(&spec, &s.params, s.targets).expect("automaton builds");
    let indices = inside_indices();
    let start = arm.points().end_effector;
    let run_all = || -> Vec<PathResult> {
        indices
            .par_iter()
            .map(|&i| {
                let path = generate_path(&arm, s.seed, i, s.targets);
                run_path(&aut, &s, start, &path, ControllerMode::Default).expect("the path runs")
            })
            .collect()
    };
    let started = std::time::Instant::now();
    let results = run_all();
    let wall = started.elapsed().as_secs_f64();
    let ok = results
        .iter()
        .filter(|r| r.final_mode == KfMode::Q5)
        .count();
    let bends: u64 = results.iter().map(|r| r.bends).sum();
    println!(
        "inside-only {} paths (default): {:.0} paths/s, {ok} in q5, {bends} bends",
        results.len(),
        results.len() as f64 / wall
    );
    group.bench_function("inside-only 1000 paths, no bend (default)", |b| {
        b.iter(|| run_all().len())
    });
    group.finish();
}

/// Paths of the campaign whose shards the `merge` group merges.
const MERGE_PATHS: u64 = 2048;

fn bench_merge(c: &mut Criterion) {
    let whole = campaign(&CampaignSettings {
        paths: MERGE_PATHS,
        jobs: Some(1),
        ..settings(ControllerMode::Default)
    });
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mut group = c.benchmark_group("merge");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    for count in [8u64, 64, 512] {
        let files: Vec<std::path::PathBuf> = (1..=count)
            .map(|index| {
                let r = campaign(&CampaignSettings {
                    paths: MERGE_PATHS,
                    jobs: Some(1),
                    shard: Shard { index, count },
                    ..settings(ControllerMode::Default)
                });
                let f = dir.path().join(format!("{count}-shard-{index}.json"));
                std::fs::write(&f, serde_json::to_string_pretty(&r).expect("JSON"))
                    .expect("the shard file is written");
                f
            })
            .collect();
        let bytes: u64 = files
            .iter()
            .map(|f| std::fs::metadata(f).expect("written").len())
            .sum();
        let merged = app::campaign_merge(&files, true).expect("the shards merge");
        let merged: CampaignReport = serde_json::from_str(&merged.stdout).expect("a report");
        assert_eq!(
            merged.controllers.keys().collect::<Vec<_>>(),
            whole.controllers.keys().collect::<Vec<_>>()
        );
        assert_eq!(merged.header.paths_run, whole.header.paths_run);
        assert_eq!(merged.unexpected, whole.unexpected);
        assert_eq!(merged.edges_never_taken, whole.edges_never_taken);
        println!(
            "merge: {count} shard files of a {MERGE_PATHS}-path campaign, {:.1} KiB in all",
            bytes as f64 / 1024.0
        );
        group.bench_function(format!("campaign merge {count} shard files"), |b| {
            b.iter(|| {
                app::campaign_merge(&files, true)
                    .expect("the shards merge")
                    .stdout
                    .len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_campaign, bench_merge);
criterion_main!(benches);
