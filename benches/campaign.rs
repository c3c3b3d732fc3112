//! Campaigns of seeded random paths of 20 targets, on every core rayon
//! finds (2 on the reference machine):
//!
//! - `run_campaign` with `CampaignSettings { paths: 1000, .. }`: seed 1, the
//!   default mix (half inside the initial workspace, a quarter needing
//!   bends, a quarter with a target beyond reach), the default controller;
//! - the same for the paper's controller;
//! - the 1,000 first paths of the mix that need no bend (kind `inside`),
//!   run the way `run_campaign` runs them (one prebuilt automaton, rayon
//!   over the paths), for the paths-per-second figure.
//!
//! Paths per second is 1000 divided by the time per iteration. Each
//! campaign's outcome is printed once before the measurements.

use std::time::Duration;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use hybrid_robot::arm::DeformableArm;
use hybrid_robot::campaign::{
    CampaignReport, CampaignSettings, PathKind, PathResult, generate_path, kind_of, run_campaign,
    run_path,
};
use hybrid_robot::controller::{ControllerMode, KfMode, build_automaton};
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
    run_campaign(s, &|| {}).expect("the campaign runs")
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

    for mode in [ControllerMode::Default, ControllerMode::Paper] {
        let s = settings(mode);
        let r = campaign(&s);
        let t = &r.controllers[&mode];
        println!(
            "campaign {} paths ({}): {:.0} paths/s, success {:.4} of {} feasible, \
             {} as predicted, {} control periods (lower bound {}), {} probe moves (lower bound {}), \
             {} bends",
            PATHS,
            mode.name(),
            r.paths_per_second,
            t.success_rate.unwrap_or(f64::NAN),
            t.feasible_paths,
            t.as_predicted,
            t.control_periods,
            t.lower_bound_control_periods,
            t.probe_moves,
            t.lower_bound_probe_moves,
            t.bends
        );
        for (kind, per) in &r.by_kind {
            if let Some(k) = per.get(&mode) {
                println!(
                    "  {kind}: {} paths, {} succeeded, {} control periods (lower bound {}), \
                     {} probe moves (lower bound {}), {} bends",
                    k.paths,
                    k.succeeded,
                    k.control_periods,
                    k.lower_bound_control_periods,
                    k.probe_moves,
                    k.lower_bound_probe_moves,
                    k.bends
                );
            }
        }
        group.bench_function(format!("run_campaign 1000 paths ({})", mode.name()), |b| {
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

criterion_group!(benches, bench_campaign);
criterion_main!(benches);
