//! Reachability of each affine model of the repository with the settings
//! of its `.cfg` (horizon, step, jump bound): the SpaceEx models of
//! `spec/sx/` imported once outside the timed region, then
//! `reach::analyse` (flowpipes, jumps, forbidden-set checks; no
//! counterexample search is needed, each model is safe). The five-variable,
//! three-mode oscillator also at step 1.0 (the coarsest setting of the
//! side-by-side comparison with Hylaa, `tools/hylaa_compare.py`), and the
//! bouncing ball with each use of linear programs; the ARCH-like
//! rendezvous (`reach::benchmarks::rendezvous`) at steps 0.1 and 1.0 over
//! 200 s.
//!
//! `cargo bench -p hybrid-analysis --bench reach`

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_analysis::reach::import::{self, Imported};
use hybrid_analysis::reach::{AffineModel, LpUse, ReachOptions, Verdict, analyse, benchmarks};
use hybrid_automaton::system::Model;

fn load(stem: &str) -> Imported {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../spec/sx");
    let xml = dir.join(format!("{stem}.xml"));
    let cfg = dir.join(format!("{stem}.cfg"));
    let sx = Model::load(&xml, Some(&cfg), None).expect("the shipped SX model loads");
    import::from_sx(stem, &sx).expect("the shipped SX model is affine")
}

fn options(m: &Imported) -> ReachOptions {
    ReachOptions::new(m.horizon.expect("a horizon"), m.step.expect("a step"))
        .max_jumps(m.max_jumps.expect("a jump bound"))
}

fn bench_reach(c: &mut Criterion) {
    let mut group = c.benchmark_group("reach");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(20);
    let oscillator = load("switched_oscillator");
    let mut cases: Vec<(String, AffineModel, ReachOptions)> = Vec::new();
    for stem in [
        "bouncing_ball",
        "thermostat",
        "water_tank",
        "switched_oscillator",
    ] {
        let m = load(stem);
        let o = options(&m);
        cases.push((format!("{stem} (step {})", o.step), m.model, o));
    }
    let coarse = ReachOptions::new(200.0, 1.0).max_jumps(40);
    cases.push((
        "switched_oscillator (step 1)".to_string(),
        oscillator.model,
        coarse,
    ));
    // The ARCH-like rendezvous (its SX twin is benches/models/rendezvous.xml,
    // which tools/hylaa_compare.py reads) at the two steps of the
    // comparison, over the ARCH benchmarks' 200 s.
    let rendezvous = benchmarks::rendezvous();
    for step in [0.1, 1.0] {
        cases.push((
            format!("rendezvous (step {step})"),
            rendezvous.clone(),
            ReachOptions::new(200.0, step).max_jumps(40),
        ));
    }
    let ball = load("bouncing_ball");
    for lp in [LpUse::Never, LpUse::Everywhere] {
        let o = options(&ball).lp(lp);
        cases.push((format!("bouncing_ball (lp {lp:?})"), ball.model.clone(), o));
    }
    for (name, m, o) in &cases {
        let r = analyse(m, o).expect("valid options");
        println!(
            "{name}: {} with {} sets, {} jumps over {} time units",
            r.verdict.name(),
            r.segments.len(),
            r.jumps.len(),
            o.horizon
        );
        assert_eq!(r.verdict, Verdict::Safe, "{name}");
        group.bench_function(name.as_str(), |b| {
            b.iter(|| {
                analyse(black_box(m), o)
                    .expect("valid options")
                    .segments
                    .len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_reach);
criterion_main!(benches);
