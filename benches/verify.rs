//! `verify` on the paper's model: the kinematic-free automaton built from
//! `spec/kinematic-free.toml` for paths of 20 targets, checked with the
//! default options (graph checks, disjointness and exhaustiveness of every
//! non-terminal mode's guards, the spec's relations). Building the
//! automaton is outside the timed region.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_robot::controller::{ControllerParams, ModelSpec, build_automaton};
use hybrid_robot::verify::{self, VerifyOptions};

fn bench_verify(c: &mut Criterion) {
    let spec = ModelSpec::kinematic_free().expect("spec/kinematic-free.toml loads");
    let aut = build_automaton(&spec, &ControllerParams::default(), 20).expect("automaton builds");
    let opts = VerifyOptions::new();
    let report = verify::verify(&aut, &opts);
    println!(
        "verify `{}`: {} checks, {} failed",
        report.automaton,
        report.checks.len(),
        report.failures().count()
    );
    assert!(report.passed(), "the paper's model passes verify");

    let mut group = c.benchmark_group("verify");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(30);
    group.bench_function("kinematic-free (20 targets)", |b| {
        b.iter(|| verify::verify(black_box(&aut), &opts).checks.len())
    });
    group.finish();
}

criterion_group!(benches, bench_verify);
criterion_main!(benches);
