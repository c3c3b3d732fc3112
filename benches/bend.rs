//! One bending solve (eq. 23) on the test link of 10 spheres of 25 mm with
//! `L2 = 250` mm: shortening the straight link for Type 2's first target,
//! and lengthening the shortened link for its later targets (to the cap, and
//! to the straight link). The uniform baseline is measured for scale.
//! Iteration counts are printed before the measurements.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_robot::arm::{AngleLimits, SphereChain};
use hybrid_robot::bend::{
    BendOutcome, BendProblem, BendSettings, bend_link, uniform_bend_baseline,
};

fn problem(link: &SphereChain, d: f64) -> BendProblem<'_> {
    BendProblem {
        link,
        limits: AngleLimits {
            alpha_max: PI / 2.0,
            beta_max: PI / 12.0,
            gamma_max: PI / 2.0,
        },
        target_distance_mm: d,
        l2_mm: 250.0,
        margin_mm: 0.0,
    }
}

fn solve(p: &BendProblem<'_>, s: &BendSettings) -> BendOutcome {
    bend_link(p, s).expect("valid problem")
}

fn bend(c: &mut Criterion) {
    let settings = BendSettings::default();
    let straight = SphereChain::straight(10, 25.0);
    let shorten = problem(&straight, 141.4);
    let first = solve(&shorten, &settings);
    let Some(r) = first.result() else {
        panic!("the first Type 2 bend failed: {first:?}");
    };
    let short = SphereChain::new(25.0, r.angles.clone());
    let to_cap = problem(&short, 242.2);
    let to_straight = problem(&short, 581.3);
    for (name, p) in [
        ("shorten straight -> d 141.4", &shorten),
        ("lengthen -> d 242.2 (cap)", &to_cap),
        ("lengthen -> d 581.3 (straight)", &to_straight),
    ] {
        let out = solve(p, &settings);
        let r = out.result().expect("feasible");
        println!(
            "{name}: {} subproblems, L1 {:.3} -> {:.3} mm (L1* {:.3}), shape change {:.4} rad",
            r.iterations, r.l1_before_mm, r.l1_mm, r.l1_optimum_mm, r.shape_change_rad
        );
    }

    let mut group = c.benchmark_group("bend");
    group.bench_function("shorten_straight_to_141", |b| {
        b.iter(|| solve(black_box(&shorten), &settings))
    });
    group.bench_function("lengthen_to_242_cap", |b| {
        b.iter(|| solve(black_box(&to_cap), &settings))
    });
    group.bench_function("lengthen_to_581_straight", |b| {
        b.iter(|| solve(black_box(&to_straight), &settings))
    });
    group.bench_function("uniform_baseline_141", |b| {
        b.iter(|| uniform_bend_baseline(black_box(&shorten)))
    });
    group.finish();
}

criterion_group!(benches, bend);
criterion_main!(benches);
