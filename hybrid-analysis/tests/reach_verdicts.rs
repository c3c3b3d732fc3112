//! Verdicts on models whose answer is known: `safe` where the sound
//! over-approximation stays away from the forbidden set (`safe-bounded`
//! where the jump bound cut the analysis short), `unsafe` with a
//! re-checked run that enters it, `unknown` where only the
//! over-approximation touches it, and never `safe` from a flowpipe whose
//! error bound was lost.

use hybrid_analysis::reach::{
    AffineFlow, AffineModel, AnalysisBound, LpUse, ModeId, Polytope, ReachOptions, Verdict,
    analyse, benchmarks,
};

fn ball_with(forbidden: Polytope) -> AffineModel {
    benchmarks::bouncing_ball().with_forbidden(vec![hybrid_analysis::reach::ForbiddenSet {
        mode: None,
        set: forbidden,
        strict: Vec::new(),
    }])
}

fn ball_options() -> ReachOptions {
    ReachOptions::new(40.0, 0.1).max_jumps(5)
}

/// The ball bounces more than 5 times in 40 s: with 5 jumps the analysis
/// is cut short by its jump bound, and says so.
fn bounded_by_5_jumps() -> Verdict {
    Verdict::SafeBounded {
        bounds: vec![AnalysisBound::Jumps { max: 5 }],
    }
}

#[test]
fn bouncing_ball_is_safe_and_its_bounds_contain_the_closed_form() {
    let model = benchmarks::bouncing_ball();
    let r = analyse(&model, &ball_options()).unwrap();
    assert_eq!(r.verdict, bounded_by_5_jumps());
    // Exact extremes: x in [0, 10.2]; the fastest fall from 10.2 hits the
    // ground at v = -sqrt(2 * 10.2) and bounces to 0.75 of it.
    let v_impact = (2.0f64 * 10.2).sqrt();
    let (x, v) = (r.bounds[0], r.bounds[1]);
    assert!(x.lo <= 0.0 && x.hi >= 10.2 && x.hi < 10.21, "{x:?}");
    assert!(v.lo <= -v_impact && v.lo > -v_impact * 1.01, "{v:?}");
    assert!(
        v.hi >= 0.75 * v_impact && v.hi < 0.75 * v_impact * 1.01,
        "{v:?}"
    );
    // One flowpipe per bounce (the jumps are clustered), five jumps.
    assert_eq!(r.jumps.len(), 5);
    assert_eq!(r.flowpipes.len(), 6);
    assert!(r.jump_bound_reached);
    // The first impact of the fastest and slowest balls: t = sqrt(2 x0).
    let first = &r.jumps[0];
    assert!(first.t_lo <= (2.0f64 * 10.0).sqrt() && first.t_hi >= v_impact);
    assert!(first.t_hi - first.t_lo < 0.5, "{first:?}");
}

#[test]
fn bouncing_ball_reaching_a_speed_is_unsafe_with_the_run() {
    // Every ball falls faster than 4.4 m/s before its first bounce.
    let model = ball_with(Polytope::everything().var_le(2, 1, -4.4));
    let r = analyse(&model, &ball_options()).unwrap();
    let Verdict::Unsafe(cex) = &r.verdict else {
        panic!("{:?}", r.verdict);
    };
    assert!(model.is_forbidden(cex.forbidden, cex.entry.mode, &cex.entry.x));
    assert!(cex.entry.x[1] <= -4.4);
    // Falling freely from x0: v = -t, x = x0 - t^2/2 until the ground.
    let t = cex.entry.t;
    assert!((cex.entry.x[1] + t).abs() < 1e-9, "{cex:?}");
    assert!((cex.entry.x[0] - (cex.x0[0] - t * t / 2.0)).abs() < 1e-9);
    assert!(
        cex.jumps.is_empty(),
        "no bounce before the entry: {:?}",
        cex.jumps
    );
    assert!((cex.recheck_t - t).abs() < 1e-6);
}

#[test]
fn bouncing_ball_after_a_bounce_is_unsafe_through_the_expected_path() {
    // Rising faster than 3.3 m/s happens only after a bounce (0.75 * 4.47).
    let model = ball_with(Polytope::everything().var_ge(2, 1, 3.3));
    let r = analyse(&model, &ball_options()).unwrap();
    let Verdict::Unsafe(cex) = &r.verdict else {
        panic!("{:?}", r.verdict);
    };
    let path: Vec<&str> = cex
        .jumps
        .iter()
        .map(|j| model.edge(j.edge).label.as_str())
        .collect();
    assert_eq!(path, ["hop"]);
    let j = &cex.jumps[0];
    assert!(j.before[0].abs() < 1e-6 && (j.after[1] + 0.75 * j.before[1]).abs() < 1e-12);
    assert!(cex.entry.x[1] >= 3.3 && cex.entry.mode == ModeId(0));
}

#[test]
fn a_forbidden_set_touched_only_by_the_over_approximation_is_unknown() {
    // No ball is ever above its start (at most 10.2); the flowpipe's first
    // set reaches a little higher (the discretisation error), so the
    // analysis meets x >= 10.2005 and no run does.
    let model = ball_with(Polytope::everything().var_ge(2, 0, 10.2005));
    let r = analyse(&model, &ball_options()).unwrap();
    let Verdict::Unknown { reason } = &r.verdict else {
        panic!("{:?}", r.verdict);
    };
    assert!(reason.contains("forbidden set #0"), "{reason}");
    assert!(!r.hits.is_empty() && r.runs_tried > 0);
    // All the hits are in the first segments, before the ball fell 5 mm.
    assert!(r.hits.iter().all(|h| h.t_lo < 0.2), "{:?}", r.hits);
    // With a smaller step the over-approximation no longer meets it.
    let fine = analyse(&model, &ReachOptions::new(40.0, 0.01).max_jumps(5)).unwrap();
    assert_eq!(fine.verdict, bounded_by_5_jumps());
}

#[test]
fn decay_touched_by_the_chord_error_is_unknown_not_safe() {
    // x' = -x from [1, 2]: x(t) <= 2 with equality only at t = 0.
    let mut b = AffineModel::builder("decay", &["x"]);
    let q = b.mode(
        "q",
        AffineFlow::new(vec![vec![-1.0]], vec![0.0]),
        Polytope::everything(),
    );
    b.initial_box(q, vec![1.0], vec![2.0]);
    b.forbidden(None, Polytope::everything().var_ge(1, 0, 2.0 + 1e-9));
    let model = b.build().unwrap();
    let r = analyse(&model, &ReachOptions::new(1.0, 0.05)).unwrap();
    assert_eq!(r.verdict.name(), "unknown", "{:?}", r.verdict);
}

#[test]
fn thermostat_and_switched_oscillator_verdicts() {
    let r = analyse(
        &benchmarks::thermostat(),
        &ReachOptions::new(200.0, 0.1).max_jumps(30),
    )
    .unwrap();
    assert_eq!(r.verdict, Verdict::Safe);
    // The temperature stays in [15, 22] (heating from [15, 16] to 22, idle
    // down to 18): the bounds contain that and are within 0.1 of it.
    let t = r.bounds[0];
    assert!(
        t.lo <= 15.0 && t.lo > 14.9 && t.hi >= 22.0 && t.hi < 22.1,
        "{t:?}"
    );
    // Both modes are active until the horizon.
    for m in &r.activity {
        assert!(m.last().is_some_and(|iv| iv.1 >= 199.9), "{:?}", r.activity);
    }

    let opts = ReachOptions::new(200.0, 0.1).max_jumps(40);
    let safe = analyse(&benchmarks::switched_oscillator(1.0), &opts).unwrap();
    assert_eq!(safe.verdict, Verdict::Safe);
    let model = benchmarks::switched_oscillator(0.8);
    let bad = analyse(&model, &opts).unwrap();
    let Verdict::Unsafe(cex) = &bad.verdict else {
        panic!("{:?}", bad.verdict);
    };
    assert!(cex.entry.x[4] >= 0.8);
    // The filter's output peaks after the state has swung through the
    // upper half-plane into the lower right: the path starts "fall".
    let path: Vec<&str> = cex
        .jumps
        .iter()
        .map(|j| model.edge(j.edge).label.as_str())
        .collect();
    assert_eq!(path.first(), Some(&"fall"), "{path:?}");
    let modes = ["up", "down_right", "down_left"];
    assert!(modes.contains(&model.mode(cex.entry.mode).name.as_str()));
}

#[test]
fn every_lp_setting_gives_the_same_verdicts() {
    for lp in [LpUse::Never, LpUse::Emptiness, LpUse::Everywhere] {
        let opts = ball_options().lp(lp);
        assert_eq!(
            analyse(&benchmarks::bouncing_ball(), &opts)
                .unwrap()
                .verdict,
            bounded_by_5_jumps()
        );
        let touched = ball_with(Polytope::everything().var_ge(2, 0, 10.2005));
        assert_eq!(analyse(&touched, &opts).unwrap().verdict.name(), "unknown");
    }
}

#[test]
fn a_flowpipe_without_a_finite_error_bound_is_never_safe() {
    // e^{800 r} overflows: no sound set, so no verdict but unknown, even
    // though the forbidden set is far away.
    let mut b = AffineModel::builder("blow-up", &["x"]);
    let q = b.mode(
        "q",
        AffineFlow::new(vec![vec![8000.0]], vec![0.0]),
        Polytope::everything(),
    );
    b.initial_box(q, vec![1.0], vec![1.0]);
    b.forbidden(None, Polytope::everything().var_le(1, 0, -1.0));
    let r = analyse(&b.build().unwrap(), &ReachOptions::new(1.0, 0.1)).unwrap();
    assert!(r.incomplete);
    assert_eq!(r.verdict.name(), "unknown", "{:?}", r.verdict);
}

#[test]
fn no_forbidden_set_is_not_checked() {
    let model = benchmarks::bouncing_ball().with_forbidden(Vec::new());
    let r = analyse(&model, &ball_options()).unwrap();
    assert_eq!(r.verdict, Verdict::NotChecked);
}

#[test]
fn bad_options_are_errors() {
    let m = benchmarks::bouncing_ball();
    assert!(analyse(&m, &ReachOptions::new(1.0, 0.0)).is_err());
    assert!(analyse(&m, &ReachOptions::new(f64::NAN, 0.1)).is_err());
    assert!(analyse(&m, &ReachOptions::new(1e12, 1e-6)).is_err());
}

mod support;

#[test]
fn spec_sx_models_are_safe_as_their_cfgs_ask() {
    // Each .cfg of spec/sx names a forbidden set no run reaches; the
    // analysis proves it with the .cfg's own settings.
    let models = support::spec_sx_models();
    let names: Vec<&str> = models.iter().map(|m| m.model.name()).collect();
    assert!(
        names.contains(&"oscillator") && names.contains(&"thermostat"),
        "{names:?}"
    );
    for im in &models {
        let horizon = im.horizon.unwrap();
        let opts = ReachOptions::new(horizon, im.step.unwrap()).max_jumps(im.max_jumps.unwrap());
        let r = analyse(&im.model, &opts).unwrap();
        assert_eq!(
            r.verdict,
            Verdict::Safe,
            "{}: {:?}",
            im.model.name(),
            r.verdict
        );
    }
}

#[test]
fn the_sx_oscillator_is_the_rust_one() {
    let sx = support::spec_sx_models()
        .into_iter()
        .find(|m| m.model.name() == "oscillator")
        .unwrap();
    let rust = benchmarks::switched_oscillator(1.0);
    assert_eq!(sx.model.variables(), rust.variables());
    for (a, b) in sx.model.modes().iter().zip(rust.modes()) {
        assert_eq!(a.flow, b.flow, "{}", a.name);
    }
    let opts = ReachOptions::new(200.0, 0.1).max_jumps(40);
    let (a, b) = (
        analyse(&sx.model, &opts).unwrap(),
        analyse(&rust, &opts).unwrap(),
    );
    assert_eq!(a.segments.len(), b.segments.len());
    for (x, y) in a.bounds.iter().zip(&b.bounds) {
        assert!(
            (x.lo - y.lo).abs() < 1e-9 && (x.hi - y.hi).abs() < 1e-9,
            "{x:?} {y:?}"
        );
    }
}

/// The SX twin of the rendezvous the benches and `tools/hylaa_compare.py`
/// read (`benches/models/rendezvous.xml`) is the Rust model: the same
/// variables and flows, and the same sets at the ARCH-like settings.
#[test]
fn the_sx_rendezvous_is_the_rust_one() {
    use hybrid_analysis::reach::import;
    use hybrid_automaton::system::Model;
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/models");
    let sx = Model::load(
        &dir.join("rendezvous.xml"),
        Some(&dir.join("rendezvous.cfg")),
        None,
    )
    .unwrap();
    let sx = import::from_sx("rendezvous", &sx).unwrap();
    let rust = benchmarks::rendezvous();
    assert_eq!(sx.model.variables(), rust.variables());
    assert_eq!(sx.model.modes().len(), rust.modes().len());
    for (a, b) in sx.model.modes().iter().zip(rust.modes()) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.flow, b.flow, "{}", a.name);
    }
    for step in [0.1, 1.0] {
        let opts = ReachOptions::new(200.0, step).max_jumps(40);
        let (a, b) = (
            analyse(&sx.model, &opts).unwrap(),
            analyse(&rust, &opts).unwrap(),
        );
        assert_eq!(a.verdict, Verdict::Safe);
        assert_eq!(b.verdict, Verdict::Safe);
        assert_eq!(a.segments.len(), b.segments.len(), "step {step}");
        for (x, y) in a.bounds.iter().zip(&b.bounds) {
            assert!(
                (x.lo - y.lo).abs() < 1e-9 && (x.hi - y.hi).abs() < 1e-9,
                "step {step}: {x:?} {y:?}"
            );
        }
    }
}
