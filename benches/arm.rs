//! The arm's hot paths: one end-effector evaluation (cached link
//! transforms), the camera points, the full sphere-by-sphere forward
//! kinematics, and a joint command with and without the friction check.

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_robot::arm::{ArmConfig, DeformableArm};
use nalgebra::Vector4;
use std::hint::black_box;

fn bench_arm(c: &mut Criterion) {
    let arm = DeformableArm::new(ArmConfig::default()).expect("default arm");
    let theta = Vector4::new(0.3, -0.5, 1.2, 0.7);

    c.bench_function("arm/end_effector_at", |b| {
        b.iter(|| arm.end_effector_at(black_box(&theta)))
    });
    c.bench_function("arm/points_at", |b| {
        b.iter(|| arm.points_at(black_box(&theta)))
    });
    c.bench_function("arm/frames_at (full FK, 15 spheres)", |b| {
        b.iter(|| arm.frames_at(black_box(&theta)))
    });

    let mut free = arm.clone();
    let other = Vector4::new(0.31, -0.49, 1.21, 0.71);
    let mut flip = false;
    c.bench_function("arm/command (bound skips the friction check)", |b| {
        b.iter(|| {
            flip = !flip;
            free.command(black_box(if flip { theta } else { other }))
        })
    });

    // A payload that can make a link slip somewhere, at a pose where it
    // does not: the full quasi-static check runs on every command.
    let mut loaded = arm.clone();
    let hanging = Vector4::new(0.0, 1.4, 0.1, 0.0);
    let hanging2 = Vector4::new(0.01, 1.41, 0.1, 0.0);
    loaded.command(hanging);
    loaded.set_payload(1.5).expect("payload");
    c.bench_function("arm/command (friction check)", |b| {
        b.iter(|| {
            flip = !flip;
            loaded.command(black_box(if flip { hanging } else { hanging2 }))
        })
    });
}

criterion_group!(benches, bench_arm);
criterion_main!(benches);
