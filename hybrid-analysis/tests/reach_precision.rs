//! Precision of the reachable sets that does not depend on the step: a
//! clock (or any variable at a constant rate) keeps its exact interval
//! along a flowpipe, a guard on a clock is crossed at the guard's value,
//! a guard crossing keeps the correlation of its variables where a box
//! would lose it, and the bounds at a step of 1 s are within 1.1 times
//! those at 0.1 s.

mod support;

use hybrid_analysis::reach::{
    AffineFlow, AffineModel, AffineReset, JumpPolicy, Polytope, ReachOptions, ReachReport,
    SimOptions, analyse, benchmarks, simulate,
};

/// `γ_k = k u / (1 - k u)` (Higham's bound on the rounding of a `k`-term
/// sum), the same quantity the analysis uses.
fn gamma(k: usize) -> f64 {
    let ku = k as f64 * f64::EPSILON / 2.0;
    ku / (1.0 - ku)
}

/// A damped rotation `(x, y)` with a clock `t' = 1` and a variable at the
/// constant rate `s' = -0.5`, from `x ∈ [0.9, 1.1]`, `y ∈ [-0.1, 0.1]`,
/// `t = 0`, `s = 3`.
fn spinning_clock() -> AffineModel {
    let mut b = AffineModel::builder("spinning clock", &["x", "y", "t", "s"]);
    let flow = AffineFlow::new(
        vec![
            vec![-0.05, 0.8, 0.0, 0.0],
            vec![-0.8, -0.05, 0.0, 0.0],
            vec![0.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.0, 0.0, 0.0],
        ],
        vec![0.0, 0.3, 1.0, -0.5],
    );
    let q = b.mode("spin", flow, Polytope::everything());
    b.initial_box(q, vec![0.9, -0.1, 0.0, 3.0], vec![1.1, 0.1, 0.0, 3.0]);
    b.build().unwrap()
}

#[test]
fn a_clock_keeps_its_exact_interval_along_the_flowpipe() {
    let model = spinning_clock();
    let horizon: f64 = 50.0;
    for step in [1.0, 0.1] {
        let r = analyse(&model, &ReachOptions::new(horizon, step)).unwrap();
        assert!(!r.incomplete);
        // The only error in the rows of t and s is the rounding of their
        // own sums: per step at most γ_{n+2} (|c| + |G| 1 + |r b|) plus
        // 2 γ_{n+3} |r b| (eq. 8a), with |c| + |G| 1 <= M + r for
        // M = max(|t|, |s|) <= horizon + 3 + 2 r, so at most 4 γ_{n+3} (M + 2 r);
        // over N steps, N times that; the first segment's rounding and the
        // outward rounding of the bounds add at most γ_{4n+6} (M + r) each.
        let n = 4;
        let big_m = horizon + 3.0 + 2.0 * step;
        let steps = (horizon / step).ceil() + 2.0;
        let slack = steps * 4.0 * gamma(n + 3) * (big_m + 2.0 * step)
            + 4.0 * gamma(4 * n + 6) * (big_m + step);
        // A few ulps of the clock's magnitudes, not a tolerance chosen to pass.
        assert!(slack < 1e-9, "{slack}");
        assert!(r.segments.len() as f64 >= horizon / step);
        for (k, seg) in r.segments.iter().enumerate() {
            let (t0, t1) = (k as f64 * step, (k + 1) as f64 * step);
            let (t_lo, t_hi) = (seg.lo[2], seg.hi[2]);
            assert!(
                t_lo >= t0 - slack && t_hi <= t1 + slack && t_hi - t_lo <= step + slack,
                "step {step}, segment {k}: t in [{t_lo}, {t_hi}], want [{t0}, {t1}]"
            );
            let (s0, s1) = (3.0 - 0.5 * t1, 3.0 - 0.5 * t0);
            let (s_lo, s_hi) = (seg.lo[3], seg.hi[3]);
            assert!(
                s_lo >= s0 - slack && s_hi <= s1 + slack && s_hi - s_lo <= 0.5 * step + slack,
                "step {step}, segment {k}: s in [{s_lo}, {s_hi}], want [{s0}, {s1}]"
            );
        }
    }
}

/// `spinning_clock`'s rotation in `wait` (`t <= 120`), then, from `t >= 120`,
/// a mode `after` (`t >= 120`) where the rotation is undamped.
fn clock_switch() -> AffineModel {
    let mut b = AffineModel::builder("clock switch", &["x", "y", "t"]);
    let flow = |damping: f64| {
        AffineFlow::new(
            vec![
                vec![-damping, 0.8, 0.0],
                vec![-0.8, -damping, 0.0],
                vec![0.0, 0.0, 0.0],
            ],
            vec![0.0, 0.3, 1.0],
        )
    };
    let wait = b.mode(
        "wait",
        flow(0.05),
        Polytope::everything().var_le(3, 2, 120.0),
    );
    let after = b.mode(
        "after",
        flow(0.0),
        Polytope::everything().var_ge(3, 2, 120.0),
    );
    b.edge(
        "switch",
        wait,
        after,
        Polytope::everything().var_ge(3, 2, 120.0),
        AffineReset::Identity,
    );
    b.initial_box(wait, vec![0.9, -0.1, 0.0], vec![1.1, 0.1, 0.0]);
    b.build().unwrap()
}

#[test]
fn a_guard_on_a_clock_is_crossed_at_the_guard() {
    let model = clock_switch();
    // Steps that divide 120 and one that does not (the crossing segment
    // then straddles t = 120).
    for step in [1.0, 0.1, 0.7] {
        let r = analyse(&model, &ReachOptions::new(130.0, step)).unwrap();
        assert!(!r.incomplete);
        assert_eq!(r.jumps.len(), 1, "step {step}: {:?}", r.jumps);
        let jump = &r.jumps[0];
        // The successor's clock starts at 120 up to the rounding of the cut
        // (relative γ_k of the set's magnitude, about 120: some 1e-13). Its
        // flowpipe is labelled from the first crossing segment's start,
        // at least 120 - step, and runs while the label is within the
        // horizon, so its clock ends below 130 + 2 step.
        let (lo, hi) = successor_bounds(&r, 1);
        assert!(
            lo[2] >= 120.0 - 1e-9 && jump.pre_lo[2] >= 120.0 - 1e-9,
            "step {step}: successor t from {}, entry t from {}",
            lo[2],
            jump.pre_lo[2]
        );
        assert!(
            jump.pre_hi[2] <= 120.0 + 1e-9,
            "step {step}: {}",
            jump.pre_hi[2]
        );
        assert!(hi[2] <= 130.0 + 2.0 * step + 1e-9, "step {step}: {}", hi[2]);
        // The entry set is the section t = 120 of the flowpipe: (x, y) is
        // the rotated initial box, of half-width at most 0.1 √2 e^{-0.05·120}
        // around the rotated center plus the first segment's chord error
        // (at most r^2/8 of the speed's derivative, about 0.8^2 · 1.5 r^2 / 8).
        for i in 0..2 {
            let width = jump.pre_hi[i] - jump.pre_lo[i];
            let bound = 2.0 * 0.1 * 2f64.sqrt() * (-0.05f64 * 120.0).exp()
                + 2.0 * 0.8 * 0.8 * 1.5 * step * step / 8.0
                + 1e-9;
            assert!(width <= bound, "step {step}: x{i} width {width} > {bound}");
        }
    }
}

/// The box hull of the sets of mode `mode` (index).
fn successor_bounds(r: &ReachReport, mode: usize) -> (Vec<f64>, Vec<f64>) {
    let n = r.bounds.len();
    let mut lo = vec![f64::INFINITY; n];
    let mut hi = vec![f64::NEG_INFINITY; n];
    for s in r.segments.iter().filter(|s| s.mode.0 == mode) {
        for i in 0..n {
            lo[i] = lo[i].min(s.lo[i]);
            hi[i] = hi[i].max(s.hi[i]);
        }
    }
    (lo, hi)
}

/// Three clocks `x, y, z` from `x ∈ [0, 1]`, `y = 0`, `z ∈ [0, 1]` in `go`
/// (`x <= 5`), stopped in `stop` from `x >= 5`: there `y = 5 - x0` and
/// `z = z0 + 5 - x0`, so `z - y = z0 ∈ [0, 1]`, while the box hull of the
/// crossing is `y ∈ [4, 5]`, `z ∈ [4, 6]`. Forbidden in `stop`: the corner
/// `y <= 4.2, z >= 5.8` of that box, where `z - y >= 1.6`.
fn diagonal_crossing() -> AffineModel {
    let n = 3;
    let mut b = AffineModel::builder("diagonal crossing", &["x", "y", "z"]);
    let still = vec![vec![0.0; n]; n];
    let go = b.mode(
        "go",
        AffineFlow::new(still.clone(), vec![1.0, 1.0, 1.0]),
        Polytope::everything().var_le(n, 0, 5.0),
    );
    let stop = b.mode(
        "stop",
        AffineFlow::new(still, vec![0.0, 0.0, 0.0]),
        Polytope::everything(),
    );
    b.edge(
        "arrive",
        go,
        stop,
        Polytope::everything().var_ge(n, 0, 5.0),
        AffineReset::Identity,
    );
    b.initial_box(go, vec![0.0, 0.0, 0.0], vec![1.0, 0.0, 1.0]);
    b.forbidden(
        Some(stop),
        Polytope::everything().var_le(n, 1, 4.2).var_ge(n, 2, 5.8),
    );
    b.build().unwrap()
}

#[test]
fn a_guard_crossing_keeps_the_correlation_of_its_variables() {
    let model = diagonal_crossing();
    for step in [1.0, 0.1] {
        let r = analyse(&model, &ReachOptions::new(10.0, step)).unwrap();
        // The box hull of the crossing meets the forbidden corner; the
        // parallelotope {y ∈ [4, 5], z - y ∈ [0, 1]} does not.
        let j = &r.jumps[0];
        assert!(
            j.pre_lo[1] <= 4.2 && j.pre_hi[2] >= 5.8,
            "step {step}: {:?} {:?}",
            j.pre_lo,
            j.pre_hi
        );
        assert_eq!(r.verdict.name(), "safe", "step {step}: {:?}", r.verdict);
        // Runs from the initial set's corners and center stay in the sets
        // (the parallelotope's zonotope contains the crossing).
        let init = &model.initial()[0];
        for u in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [0.5, 0.5]] {
            let x0 = [u[0], 0.0, u[1]];
            for policy in [JumpPolicy::Eager, JumpPolicy::Lazy] {
                let so = SimOptions::new(step / 8.0, 10.0, 4).policy(policy);
                let run = simulate(&model, init.mode, &x0, &[], so);
                support::check_run(&model, &r, &run).unwrap();
            }
        }
        // ... and it is no wider than the box along any axis.
        let (lo, hi) = successor_bounds(&r, 1);
        for i in 0..3 {
            assert!(
                hi[i] - lo[i] <= (j.pre_hi[i] - j.pre_lo[i]) * (1.0 + 1e-6) + 1e-9,
                "step {step}: axis {i}: [{}, {}] against [{}, {}]",
                lo[i],
                hi[i],
                j.pre_lo[i],
                j.pre_hi[i]
            );
        }
    }
}

/// The width of each variable's bound over the whole analysis (the hull of
/// every flowpipe set of every mode, as [`ReachReport::bounds`]), then per
/// mode (the hull of that mode's sets).
fn widths(r: &ReachReport, modes: usize) -> Vec<Vec<f64>> {
    let mut out = vec![r.bounds.iter().map(|b| b.hi - b.lo).collect()];
    for m in 0..modes {
        let (lo, hi) = successor_bounds(r, m);
        out.push(lo.iter().zip(&hi).map(|(l, h)| h - l).collect());
    }
    out
}

/// On the rendezvous (200 s, through both switches) and the switched
/// oscillator (200 s, up to 40 jumps), the width of every variable's bound
/// at a step of 1 s is at most 1.1 times its width at 0.1 s: the overall
/// bound (the hull of all flowpipe sets, all modes together) and each
/// mode's (the hull of the sets of that mode).
#[test]
fn the_bounds_at_step_1_are_within_1_1_times_those_at_step_0_1() {
    let cases = [
        (benchmarks::rendezvous(), 200.0, None),
        (benchmarks::switched_oscillator(1.0), 200.0, Some(40)),
    ];
    for (model, horizon, jumps) in cases {
        let modes = model.modes().len();
        let mut w = Vec::new();
        for step in [0.1, 1.0] {
            let opts = ReachOptions::new(horizon, step)
                .jump_bound(jumps)
                .counterexample_runs(0);
            let r = analyse(&model, &opts).unwrap();
            assert!(
                !r.incomplete && r.hits.is_empty(),
                "{}: {:?}",
                model.name(),
                r.verdict
            );
            w.push(widths(&r, modes));
        }
        for (which, (fine, coarse)) in w[0].iter().zip(&w[1]).enumerate() {
            let hull = match which {
                0 => "overall".to_string(),
                m => format!("mode {}", model.modes()[m - 1].name),
            };
            for (i, name) in model.variables().iter().enumerate() {
                let ratio = coarse[i] / fine[i];
                assert!(
                    fine[i] > 0.0 && ratio <= 1.1,
                    "{} {hull} {name}: width {} at step 1, {} at step 0.1 (ratio {ratio})",
                    model.name(),
                    coarse[i],
                    fine[i]
                );
            }
        }
    }
}
