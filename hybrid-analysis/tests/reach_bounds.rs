//! Verdicts that say only what was shown, on SpaceEx models of our own
//! (`tests/reach_models/`): a strict forbidden constraint is decided as
//! written (a set that only touches its boundary is `safe`, a witness is
//! re-checked in exact rational arithmetic), the jump bound is the `.cfg`'s
//! `iter-max` or none (reaching it, or any bound of the analysis's own, is
//! `safe-bounded`), and a cycling jump tree closes by containment.

mod support;

use hybrid_analysis::reach::import::{self, Imported};
use hybrid_analysis::reach::{
    AnalysisBound, FlowpipeEnd, JumpPolicy, ReachOptions, ReachReport, SimOptions, Verdict,
    analyse, simulate,
};
use hybrid_automaton::certificate::{Rational, rational_of_f64};
use hybrid_automaton::sx::{SxConfig, SxFile};
use hybrid_automaton::system::Model;
use std::path::PathBuf;

fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/reach_models")
}

/// `name.xml` with the `.cfg` text `cfg` (after `edit` on the XML).
fn load(name: &str, edit: impl Fn(String) -> String, cfg: &str) -> Imported {
    let xml = std::fs::read_to_string(models_dir().join(format!("{name}.xml"))).unwrap();
    let file = SxFile::parse(&format!("{name}.xml"), &edit(xml)).unwrap();
    let cfg = SxConfig::parse(&format!("{name}.cfg"), cfg).unwrap();
    let sx = Model::import(&file, Some(&cfg), None).unwrap();
    import::from_sx(&format!("{name}.xml"), &sx).unwrap()
}

/// The shipped `name.cfg` text.
fn cfg(name: &str) -> String {
    std::fs::read_to_string(models_dir().join(format!("{name}.cfg"))).unwrap()
}

/// The options the `.cfg` asks for (its horizon, step and iter-max).
fn options(im: &Imported) -> ReachOptions {
    ReachOptions::new(im.horizon.unwrap(), im.step.unwrap()).jump_bound(im.max_jumps)
}

fn q(v: f64) -> Rational {
    rational_of_f64(v).unwrap()
}

/// Whether `x` satisfies every constraint of forbidden polytope `index`
/// (strict ones strictly) in exact rational arithmetic.
fn in_forbidden_exactly(im: &Imported, index: usize, x: &[f64]) -> bool {
    let f = &im.model.forbidden()[index];
    f.set.constraints.iter().enumerate().all(|(i, h)| {
        let mut v = q(0.0);
        for (a, xi) in h.normal.iter().zip(x) {
            v += q(*a) * q(*xi);
        }
        if f.is_strict(i) {
            v < q(h.offset)
        } else {
            v <= q(h.offset)
        }
    })
}

/// Eager and lazy runs from the initial point stay in the computed sets.
fn runs_stay_in_the_sets(im: &Imported, opts: &ReachOptions, report: &ReachReport) {
    let s = &im.model.initial()[0];
    for policy in [JumpPolicy::Eager, JumpPolicy::Lazy] {
        let so = SimOptions::new(opts.step / 8.0, opts.horizon.min(60.0), 200).policy(policy);
        let run = simulate(&im.model, s.mode, &s.lo, &[], so);
        support::check_run(&im.model, report, &run).unwrap();
    }
}

#[test]
fn a_strict_forbidden_set_met_only_at_its_boundary_is_safe() {
    // In `after`, t >= 120 everywhere; `t < 120` there is met by the
    // closure of the sets only (at t = 120).
    let im = load("threshold", |x| x, &cfg("threshold"));
    assert_eq!(im.model.forbidden()[0].strict.len(), 1);
    let opts = options(&im);
    let r = analyse(&im.model, &opts).unwrap();
    assert_eq!(r.verdict, Verdict::Safe, "{:?}", r.verdict);
    assert!(r.hits.is_empty() && r.boundary_only > 0, "{:?}", r.hits);
    runs_stay_in_the_sets(&im, &opts, &r);
    // The same with tiny steps, where the set at the switch is thin.
    for step in [0.01, 0.001] {
        let r = analyse(&im.model, &ReachOptions::new(125.0, step)).unwrap();
        assert_eq!(r.verdict, Verdict::Safe, "step {step}: {:?}", r.verdict);
    }

    // The closed set `t <= 120` is entered, at t = 120 exactly.
    let closed = cfg("threshold").replace("t < 120", "t <= 120");
    let im = load("threshold", |x| x, &closed);
    assert!(im.model.forbidden()[0].strict.is_empty());
    let r = analyse(&im.model, &options(&im)).unwrap();
    let Verdict::Unsafe(cex) = &r.verdict else {
        panic!("{:?}", r.verdict);
    };
    assert_eq!(im.model.mode(cex.entry.mode).name, "after");
    assert!(in_forbidden_exactly(&im, cex.forbidden, &cex.entry.x));
    assert_eq!(q(cex.entry.x[0]), q(120.0), "{cex:?}");
}

#[test]
fn a_strict_forbidden_set_entered_5e_8_inside_is_unsafe_with_an_exact_witness() {
    // Moved 5e-8 below 120, the switch lets runs into `after` with
    // t in [119.99999995, 120): `t < 120` there is really entered.
    let thin = |x: String| {
        x.replace("<guard>t &gt;= 120", "<guard>t &gt;= 119.99999995")
            .replace("<invariant>t &gt;= 120", "<invariant>t &gt;= 119.99999995")
    };
    let im = load("threshold", thin, &cfg("threshold"));
    let r = analyse(&im.model, &options(&im)).unwrap();
    let Verdict::Unsafe(cex) = &r.verdict else {
        panic!("{:?}", r.verdict);
    };
    assert_eq!(im.model.mode(cex.entry.mode).name, "after");
    // The witness satisfies the strict set as written, exactly ...
    assert!(in_forbidden_exactly(&im, cex.forbidden, &cex.entry.x));
    assert!(q(cex.entry.x[0]) < q(120.0), "{cex:?}");
    // ... and the after-mode invariant.
    assert!(q(cex.entry.x[0]) >= q(119.99999995), "{cex:?}");
    // The same model with the strict set met only at the boundary of the
    // thin invariant (`t < 119.99999995`) is not unsafe: no run is inside.
    let im = load(
        "threshold",
        thin,
        &cfg("threshold").replace("t < 120", "t < 119.99999995"),
    );
    let r = analyse(&im.model, &options(&im)).unwrap();
    assert!(
        matches!(r.verdict, Verdict::Safe | Verdict::Unknown { .. }),
        "{:?}",
        r.verdict
    );
}

#[test]
fn a_counter_reaching_the_forbidden_set_after_25_jumps_is_unsafe_without_iter_max() {
    let im = load("counter", |x| x, &cfg("counter"));
    assert_eq!(im.max_jumps, None);
    let opts = options(&im);
    assert_eq!(opts.max_jumps, None, "no hidden jump bound");
    let r = analyse(&im.model, &opts).unwrap();
    let Verdict::Unsafe(cex) = &r.verdict else {
        panic!("{:?}", r.verdict);
    };
    assert_eq!(cex.jumps.len(), 25, "{:?}", cex.jumps);
    assert!(in_forbidden_exactly(&im, cex.forbidden, &cex.entry.x));
    assert!((cex.entry.t - 25.0).abs() < 1e-6, "{}", cex.entry.t);
    assert!(r.stopped_by.is_empty(), "{:?}", r.stopped_by);
}

#[test]
fn the_same_counter_with_iter_max_20_is_safe_bounded_naming_the_bound() {
    let im = load(
        "counter",
        |x| x,
        &format!("{}iter-max = 20\n", cfg("counter")),
    );
    assert_eq!(im.max_jumps, Some(20));
    let r = analyse(&im.model, &options(&im)).unwrap();
    assert_eq!(
        r.verdict,
        Verdict::SafeBounded {
            bounds: vec![AnalysisBound::Jumps { max: 20 }]
        }
    );
    assert_eq!(r.verdict.name(), "safe-bounded");
    assert!(r.jump_bound_reached && r.hits.is_empty());
    // `iter-max = -1` is no bound.
    let im = load(
        "counter",
        |x| x,
        &format!("{}iter-max = -1\n", cfg("counter")),
    );
    assert_eq!(im.max_jumps, None);
    assert_eq!(
        analyse(&im.model, &options(&im)).unwrap().verdict.name(),
        "unsafe"
    );
}

#[test]
fn a_jump_tree_that_does_not_close_stops_at_the_horizon_asked_for() {
    // The counter never repeats an entry set; far from c = 1000, the
    // analysis runs to the .cfg's horizon, part of the question: `safe`.
    let text = cfg("counter")
        .replace("c >= 25", "c >= 1000")
        .replace("time-horizon = 40", "time-horizon = 30");
    let im = load("counter", |x| x, &text);
    let opts = options(&im);
    let r = analyse(&im.model, &opts).unwrap();
    assert_eq!(r.verdict, Verdict::Safe, "{:?}", r.verdict);
    assert_eq!(r.contained, 0);
    assert!(r.flowpipes.iter().any(|f| f.end == FlowpipeEnd::Horizon));
    assert!(r.jumps.len() >= 29, "{}", r.jumps.len());
    runs_stay_in_the_sets(&im, &opts, &r);
    // The same horizon as a default of the tool's bounds the verdict.
    let r = analyse(&im.model, &opts.clone().default_horizon(true)).unwrap();
    assert_eq!(
        r.verdict,
        Verdict::SafeBounded {
            bounds: vec![AnalysisBound::DefaultHorizon { horizon: 30.0 }]
        }
    );
    // So does the segment cap.
    let r = analyse(&im.model, &opts.clone().max_segments(100)).unwrap();
    assert_eq!(
        r.verdict,
        Verdict::SafeBounded {
            bounds: vec![AnalysisBound::Segments { max: 100 }]
        }
    );
}

#[test]
fn a_cycling_model_without_a_jump_bound_terminates_by_containment() {
    // iter-max = -1 and a horizon of 100,000: without containment the jump
    // tree would grow until the segment cap. The entry sets repeat, so it
    // closes after a few flowpipes, every one left through its invariant.
    let im = load("pingpong", |x| x, &cfg("pingpong"));
    assert_eq!(im.max_jumps, None);
    let opts = options(&im);
    let r = analyse(&im.model, &opts).unwrap();
    assert_eq!(r.verdict, Verdict::Safe, "{:?}", r.verdict);
    assert!(r.contained >= 1, "{}", r.contained);
    assert!(r.flowpipes.len() <= 10, "{} flowpipes", r.flowpipes.len());
    assert!(
        r.flowpipes
            .iter()
            .all(|f| f.end == FlowpipeEnd::LeftInvariant),
        "{:?}",
        r.flowpipes
    );
    // Every jump is explored or inside an explored entry set.
    assert!(
        r.jumps
            .iter()
            .all(|j| j.flowpipe.is_some() != j.contained_in.is_some())
    );
    // The mode activity covers the runs after the pruned entries (to the
    // horizon), and the runs (tens of round trips) stay in the sets.
    for act in &r.activity {
        assert_eq!(act.last().map(|iv| iv.1), Some(opts.horizon));
    }
    runs_stay_in_the_sets(&im, &opts, &r);
    // A forbidden set the cycling runs do reach is found through the
    // explored sets: unsafe.
    let im = load(
        "pingpong",
        |x| x,
        &cfg("pingpong").replace("x >= 2", "loc(sys) == left & x <= 0.25"),
    );
    let r = analyse(&im.model, &options(&im)).unwrap();
    let Verdict::Unsafe(cex) = &r.verdict else {
        panic!("{:?}", r.verdict);
    };
    assert!(in_forbidden_exactly(&im, cex.forbidden, &cex.entry.x));
}
