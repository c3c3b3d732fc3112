//! Prints what the analysis finds on the shipped affine benchmarks:
//! `cargo run -p hybrid-analysis --release --example reach_demo`.

use hybrid_analysis::reach::{ReachOptions, analyse, benchmarks, simulate};

fn main() {
    let cases = [
        (
            "bouncing ball",
            benchmarks::bouncing_ball(),
            ReachOptions::new(40.0, 0.1)
                .max_jumps(5)
                .lp(if std::env::args().nth(1).is_none() {
                    hybrid_analysis::reach::LpUse::Emptiness
                } else {
                    hybrid_analysis::reach::LpUse::Everywhere
                }),
        ),
        (
            "thermostat",
            benchmarks::thermostat(),
            ReachOptions::new(200.0, 0.1)
                .max_jumps(20)
                .lp(if std::env::args().nth(1).is_none() {
                    hybrid_analysis::reach::LpUse::Emptiness
                } else {
                    hybrid_analysis::reach::LpUse::Everywhere
                }),
        ),
        (
            "switched oscillator",
            benchmarks::switched_oscillator(1.0),
            ReachOptions::new(200.0, 0.1)
                .max_jumps(40)
                .lp(if std::env::args().nth(1).is_none() {
                    hybrid_analysis::reach::LpUse::Emptiness
                } else {
                    hybrid_analysis::reach::LpUse::Everywhere
                }),
        ),
    ];
    for (name, model, opts) in cases {
        let r = analyse(&model, &opts).expect("valid options");
        println!(
            "{name}: {} ({} sets, {} jumps, {} guard steps, {:.3} s)",
            r.verdict.name(),
            r.segments.len(),
            r.jumps.len(),
            r.guard_steps,
            r.time_s
        );
        for (v, b) in model.variables().iter().zip(&r.bounds) {
            println!("  {v} in [{:.4}, {:.4}]", b.lo, b.hi);
        }
        if let hybrid_analysis::reach::Verdict::Unknown { reason } = &r.verdict {
            println!("  {reason}");
        }
        let s = &model.initial()[0];
        let x0: Vec<f64> = s.lo.iter().zip(&s.hi).map(|(l, h)| 0.5 * (l + h)).collect();
        let run = simulate::simulate(
            &model,
            s.mode,
            &x0,
            &simulate::center_inputs(&model),
            simulate::SimOptions::new(opts.step / 4.0, opts.horizon, opts.simulation_jumps()),
        );
        let n = model.dim();
        let mut lo = vec![f64::INFINITY; n];
        let mut hi = vec![f64::NEG_INFINITY; n];
        for p in &run.points {
            for i in 0..n {
                lo[i] = lo[i].min(p.x[i]);
                hi[i] = hi[i].max(p.x[i]);
            }
        }
        println!(
            "  run from the center: {} jumps, end {:?}",
            run.jumps.len(),
            run.end
        );
        for (v, (l, h)) in model.variables().iter().zip(lo.iter().zip(&hi)) {
            println!("    {v} in [{l:.4}, {h:.4}]");
        }
    }
}
