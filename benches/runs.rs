//! Whole runs of the paper's two scenarios, for both controllers, through
//! `controller::run` with `TraceLevel::Off` (what the command line and the
//! campaigns do; `run` also builds the automaton from the shipped spec,
//! which is measured on its own for scale):
//!
//! - Type 1 (`spec/scenarios/type1-square-figure8.toml`): 82 targets, no bend;
//! - Type 2 (`spec/scenarios/type2-long-line.toml`): 20 targets, bends included.
//!
//! Each run's outcome (final mode, periods, probe moves, bends) is printed
//! before the measurements, with a note when it does not end in q5.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_robot::automaton::TraceLevel;
use hybrid_robot::controller::{
    self, ControllerMode, ControllerParams, KfMode, Outcome, RunConfig, build_automaton,
};
use hybrid_robot::scenario::Scenario;

/// The run a scenario file describes (as `hybrid-robot run` would set it up),
/// with `mode` as the controller and no trace.
fn config(file: &str, mode: ControllerMode) -> RunConfig {
    let s = Scenario::load(Path::new(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
    let mut cfg = s.run_config().unwrap_or_else(|e| panic!("{file}: {e}"));
    cfg.params.mode = mode;
    cfg.trace = TraceLevel::Off;
    cfg
}

fn run(cfg: &RunConfig) -> Outcome {
    controller::run(cfg).expect("the scenario runs")
}

fn runs(c: &mut Criterion) {
    let cases = [
        ("type1", "spec/scenarios/type1-square-figure8.toml"),
        ("type2", "spec/scenarios/type2-long-line.toml"),
    ];
    let mut configs = Vec::new();
    for (name, file) in cases {
        for mode in [ControllerMode::Paper, ControllerMode::Default] {
            let cfg = config(file, mode);
            let out = run(&cfg);
            let s = &out.report.summary;
            println!(
                "{name} ({}): {} ({}), {}/{} targets, {} control periods, {} probe moves, \
                 {} bends, {:.2} ms",
                mode.name(),
                s.final_mode,
                s.termination,
                s.targets_reached,
                s.targets_total,
                s.control_periods,
                s.probe_moves,
                s.bends.len(),
                s.wall_time_ms
            );
            if out.final_mode != KfMode::Q5 {
                println!(
                    "  NOTE: {name} ({}) does not track its path ({}); its run is measured as it is",
                    mode.name(),
                    s.infeasible_reason.as_deref().unwrap_or("no reason given")
                );
            }
            configs.push((name, mode, cfg));
        }
    }

    let spec =
        hybrid_robot::controller::kinematic_free_spec().expect("spec/kinematic-free.toml loads");
    let mut group = c.benchmark_group("runs");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(30);
    group.bench_function("build_automaton (spec parse + build)", |b| {
        b.iter(|| {
            let spec = hybrid_robot::controller::kinematic_free_spec().expect("spec loads");
            build_automaton(&spec, &ControllerParams::default(), black_box(20)).expect("builds")
        })
    });
    drop(spec);
    for (name, mode, cfg) in &configs {
        group.bench_function(format!("{name} whole run ({})", mode.name()), |b| {
            b.iter(|| run(black_box(cfg)).report.summary.control_periods)
        });
    }
    group.finish();
}

/// The cost of the executor's run-time monitor (`run --monitor`): a whole
/// Type 2 run with the default controller with the monitor off and on, as
/// two criterion benches, and their ratio from runs interleaved in one loop
/// (so that both see the same machine load).
fn monitor(c: &mut Criterion) {
    let mut off = config(
        "spec/scenarios/type2-long-line.toml",
        ControllerMode::Default,
    );
    off.monitor = Some(false);
    let mut on = off.clone();
    on.monitor = Some(true);
    let (a, b) = (run(&off), run(&on));
    assert_eq!(
        a.report.summary.control_periods, b.report.summary.control_periods,
        "the monitor changes nothing but the cost"
    );
    let rounds = 200;
    let (mut t_off, mut t_on) = (Duration::ZERO, Duration::ZERO);
    for _ in 0..rounds {
        let t = std::time::Instant::now();
        black_box(run(&off));
        t_off += t.elapsed();
        let t = std::time::Instant::now();
        black_box(run(&on));
        t_on += t.elapsed();
    }
    println!(
        "monitor: type2 (default) {:.3} ms off, {:.3} ms on, ratio on/off {:.3} ({rounds} interleaved runs each)",
        t_off.as_secs_f64() * 1e3 / rounds as f64,
        t_on.as_secs_f64() * 1e3 / rounds as f64,
        t_on.as_secs_f64() / t_off.as_secs_f64()
    );
    let mut group = c.benchmark_group("monitor");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(30);
    group.bench_function("type2 whole run (default), monitor off", |b| {
        b.iter(|| run(black_box(&off)).report.summary.control_periods)
    });
    group.bench_function("type2 whole run (default), monitor on", |b| {
        b.iter(|| run(black_box(&on)).report.summary.control_periods)
    });
    group.finish();
}

criterion_group!(benches, runs, monitor);
criterion_main!(benches);
