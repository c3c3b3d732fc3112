//! Running imported SX models: the bouncing ball's bounce times against
//! the closed form, the water tank's synchronised switching, the
//! thermostat's verdicts, the disjointness check on overlapping
//! may-guards (decided within the invariants), and SpaceEx's rule that a
//! jump needs its target's invariant.

use hybrid_automaton::sx::{SxConfig, SxFile};
use hybrid_automaton::system::Model;
use hybrid_automaton::system::simulate::{RunEnd, SimSettings, simulate};
use hybrid_automaton::verify::{self, CheckKind, Verdict, VerifyOptions};
use std::path::PathBuf;

fn load(name: &str) -> Model {
    let xml = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../spec/sx")
        .join(format!("{name}.xml"));
    Model::load(&xml, Some(&xml.with_extension("cfg")), None).unwrap()
}

#[test]
fn the_bouncing_ball_bounces_when_the_closed_form_says() {
    let m = load("bouncing_ball");
    let runs = simulate(
        &m,
        SimSettings {
            samples: 0,
            seed: 1,
        },
    )
    .unwrap();
    assert_eq!(runs.len(), 1, "the initial set is a point: one vertex");
    let run = &runs[0];
    // Dropped from h = 10 at rest with g = 9.81, restitution c = 0.8: the
    // first impact at t1 = sqrt(2h/g) with speed v1 = g t1; each bounce
    // leaves with c times the speed it arrived with and flies 2 v / g.
    let (h, g, c) = (10.0f64, 9.81f64, 0.8f64);
    let t1 = (2.0 * h / g).sqrt();
    let mut expected = vec![t1];
    let mut v = g * t1;
    while expected.len() < 20 {
        v *= c;
        let next = expected.last().unwrap() + 2.0 * v / g;
        if next > 10.0 {
            break;
        }
        expected.push(next);
    }
    let times: Vec<f64> = run.jumps.iter().map(|(t, _)| *t).collect();
    assert_eq!(times.len(), expected.len(), "{times:?} vs {expected:?}");
    for (k, (t, e)) in times.iter().zip(&expected).enumerate() {
        assert!((t - e).abs() < 1e-6, "bounce {k}: {t} vs {e}");
    }
    assert!(run.edge_names(&m.system).iter().all(|e| *e == "bounce"));
    assert_eq!(run.end, RunEnd::Horizon);
    // Never above the start (the forbidden set x >= 10.5 is not met).
    assert!(run.samples.iter().all(|(_, _, x)| x[0] <= 10.0 + 1e-9));
}

#[test]
fn the_water_tank_switches_between_its_levels() {
    let m = load("water_tank");
    let runs = simulate(
        &m,
        SimSettings {
            samples: 0,
            seed: 1,
        },
    )
    .unwrap();
    let run = &runs[0];
    // Fill from 3 to 5 at 2/s (1 s), drain to 1 at 1/s (4 s), fill to 5 (2 s), ...
    let times: Vec<f64> = run.jumps.iter().map(|(t, _)| *t).collect();
    let expected = [1.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0];
    assert_eq!(times.len(), expected.len(), "{times:?}");
    for (t, e) in times.iter().zip(expected) {
        assert!((t - e).abs() < 1e-6, "{t} vs {e}");
    }
    let edges = run.edge_names(&m.system);
    assert_eq!(edges[..3], ["close", "open", "close"]);
    assert_eq!(
        run.mode_names(&m.system)[..3],
        [
            "filling.wait_high",
            "draining.wait_low",
            "filling.wait_high"
        ]
    );
    // The controller's clock is reset at each command: c = t - 17 at t = 18.
    let (t, _, x) = run
        .samples
        .iter()
        .find(|(t, _, _)| (*t - 18.0).abs() < 0.006)
        .unwrap();
    assert!((x[1] - (t - 17.0)).abs() < 1e-6, "{x:?} at {t}");
}

#[test]
fn the_thermostat_runs_from_every_vertex_and_random_point() {
    let m = load("thermostat");
    let runs = simulate(
        &m,
        SimSettings {
            samples: 5,
            seed: 7,
        },
    )
    .unwrap();
    assert_eq!(runs.len(), 2 + 5);
    assert_eq!((runs[0].start[0], runs[1].start[0]), (19.0, 21.0));
    for r in &runs {
        assert!((19.0..=21.0).contains(&r.start[0]));
        // 20 switches (iter-max) come before the 200 s horizon.
        assert_eq!(r.end, RunEnd::JumpBound, "{:?}", r.end);
        assert_eq!(r.jumps.len(), 20, "{:?}", r.jumps);
        // Always within [18, 22] up to the event tolerance.
        assert!(
            r.samples
                .iter()
                .all(|(_, _, x)| (18.0 - 1e-6..=22.0 + 1e-6).contains(&x[0]))
        );
    }
    let again = simulate(
        &m,
        SimSettings {
            samples: 5,
            seed: 7,
        },
    )
    .unwrap();
    assert_eq!(runs, again, "seeded");
}

#[test]
fn the_thermostat_guards_are_disjoint_within_their_modes() {
    let m = load("thermostat");
    let (h, _) = m.system.automaton_to_verify(0.1, 1e-7).unwrap();
    let report = verify::verify(&h, &VerifyOptions::new());
    for mode in ["heating", "idle"] {
        let c = report
            .find(CheckKind::Disjointness, &format!("mode `{mode}`"))
            .unwrap();
        assert_eq!(c.verdict, Verdict::Pass, "{c:?}");
    }
}

#[test]
fn overlapping_may_guards_are_reported_as_nondeterminism() {
    // Two transitions out of `a` whose guards both hold for 1 <= x <= 2:
    // SpaceEx may take either; no priority is invented.
    let xml = r#"<?xml version="1.0"?>
<sspaceex version="0.2" math="SpaceEx">
  <component id="c">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <location id="1" name="a"><invariant>x &lt;= 3</invariant><flow>x' == 1</flow></location>
    <location id="2" name="b"><flow>x' == 0</flow></location>
    <location id="3" name="d"><flow>x' == 0</flow></location>
    <transition source="1" target="2"><guard>x &gt;= 1</guard></transition>
    <transition source="1" target="3"><guard>x &lt;= 2</guard></transition>
  </component>
</sspaceex>"#;
    let m = Model::import(&SxFile::parse("m.xml", xml).unwrap(), None, None).unwrap();
    let (h, _) = m.system.automaton_to_verify(0.01, 1e-9).unwrap();
    let report = verify::verify(&h, &VerifyOptions::new());
    let c = report.find(CheckKind::Disjointness, "mode `a`").unwrap();
    assert_eq!(c.verdict, Verdict::Fail, "{c:?}");
    let text = format!("{c:?}");
    assert!(text.contains("to_b") && text.contains("to_d"), "{text}");
    let cfg = SxConfig::parse("m.cfg", "initially = \"loc(c) == a & x == 0\"").unwrap();
    let m = Model::import(&SxFile::parse("m.xml", xml).unwrap(), Some(&cfg), None).unwrap();
    assert_eq!(m.system.initial, [0]);
}

#[test]
fn an_overlap_witness_uses_the_files_names_and_satisfies_both_guards() {
    let xml = r#"<?xml version="1.0"?>
<sspaceex version="0.2" math="SpaceEx">
  <component id="c">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <location id="1" name="a"><invariant>x + y &lt;= 2.5</invariant><flow>x' == 1 &amp; y' == 1</flow></location>
    <location id="2" name="b"><flow>x' == 0 &amp; y' == 0</flow></location>
    <location id="3" name="d"><flow>x' == 0 &amp; y' == 0</flow></location>
    <transition source="1" target="2"><guard>x &gt;= 1</guard></transition>
    <transition source="1" target="3"><guard>y &gt;= 1</guard></transition>
  </component>
</sspaceex>"#;
    let m = Model::import(&SxFile::parse("m.xml", xml).unwrap(), None, None).unwrap();
    let (h, _) = m.system.automaton_to_verify(0.01, 1e-9).unwrap();
    assert_eq!(h.variables(), ["x", "y"]);
    let report = verify::verify(&h, &VerifyOptions::new());
    let c = report.find(CheckKind::Disjointness, "mode `a`").unwrap();
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    let text = c.to_string();
    assert!(text.contains("x = ") && text.contains("y = "), "{text}");
    let json = serde_json::to_value(c).unwrap();
    assert_eq!(json["witnesses"][0]["exact"], true, "{json}");
    let point = &json["witnesses"][0]["point"];
    let (x, y) = (point["x"].as_f64().unwrap(), point["y"].as_f64().unwrap());
    assert!(x >= 1.0 && y >= 1.0, "{point}");
}

/// A model of one component `c` over `x`, `y` with `body` (locations and
/// transitions) and the `.cfg` text `cfg`, if any.
fn one_component(body: &str, cfg: Option<&str>) -> Model {
    let xml = format!(
        r#"<?xml version="1.0"?>
<sspaceex version="0.2" math="SpaceEx">
  <component id="c">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    {body}
  </component>
</sspaceex>"#
    );
    let cfg = cfg.map(|text| SxConfig::parse("m.cfg", text).unwrap());
    Model::import(&SxFile::parse("m.xml", &xml).unwrap(), cfg.as_ref(), None).unwrap()
}

fn verified(m: &Model) -> verify::Report {
    let (h, _) = m.system.automaton_to_verify(0.01, 1e-9).unwrap();
    verify::verify(&h, &VerifyOptions::new())
}

#[test]
fn guards_that_overlap_only_outside_the_invariant_are_disjoint_and_inside_fail() {
    // x >= 1.5 and y >= 1.5 meet only where x + y >= 3, outside a's
    // invariant x + y <= 2.
    let outside = one_component(
        r#"<location id="1" name="a"><invariant>x + y &lt;= 2</invariant><flow>x' == 1 &amp; y' == 1</flow></location>
    <location id="2" name="b"><flow>x' == 0 &amp; y' == 0</flow></location>
    <location id="3" name="d"><flow>x' == 0 &amp; y' == 0</flow></location>
    <transition source="1" target="2"><guard>x &gt;= 1.5</guard></transition>
    <transition source="1" target="3"><guard>y &gt;= 1.5</guard></transition>"#,
        None,
    );
    let report = verified(&outside);
    let c = report.find(CheckKind::Disjointness, "mode `a`").unwrap();
    assert_eq!(c.verdict, Verdict::Pass, "{c}");
    assert!(c.summary.contains("within the invariant"), "{c}");
    // The same guards over every state (the automaton that runs declares
    // no invariant) overlap: the invariant is what makes them disjoint.
    let (run, _) = outside.system.automaton(0.01, 1e-9).unwrap();
    let everywhere = verify::verify(&run, &VerifyOptions::new());
    let c = everywhere
        .find(CheckKind::Disjointness, "mode `a`")
        .unwrap();
    assert_eq!(c.verdict, Verdict::Fail, "{c}");

    // x >= 1 and x <= 1 meet on the segment x = 1 inside 0 <= y <= 1.
    let face = one_component(
        r#"<location id="1" name="a"><invariant>x &lt;= 3 &amp; y &gt;= 0 &amp; y &lt;= 1</invariant><flow>x' == 1 &amp; y' == 0</flow></location>
    <location id="2" name="b"><flow>x' == 0 &amp; y' == 0</flow></location>
    <location id="3" name="d"><flow>x' == 0 &amp; y' == 0</flow></location>
    <transition source="1" target="2"><guard>x &gt;= 1</guard></transition>
    <transition source="1" target="3"><guard>x &lt;= 1</guard></transition>"#,
        None,
    );
    let report = verified(&face);
    let c = report.find(CheckKind::Disjointness, "mode `a`").unwrap();
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
    let json = serde_json::to_value(c).unwrap();
    let w = &json["witnesses"][0];
    assert_eq!(w["exact"], true, "{json}");
    let (x, y) = (
        w["point"]["x"].as_f64().unwrap(),
        w["point"]["y"].as_f64().unwrap(),
    );
    // On the face, inside the invariant, by direct evaluation.
    assert_eq!(x, 1.0, "{w}");
    assert!((0.0..=1.0).contains(&y), "{w}");
}

#[test]
fn a_transition_without_a_guard_waits_for_its_targets_invariant() {
    // SpaceEx may jump from a to b only where b's invariant x >= 1 holds
    // after the jump; x grows at rate 1 from 0, so the jump is at t = 1.
    let m = one_component(
        r#"<location id="1" name="a"><invariant>x &lt;= 2</invariant><flow>x' == 1 &amp; y' == 0</flow></location>
    <location id="2" name="b"><invariant>x &gt;= 1</invariant><flow>x' == 1 &amp; y' == 0</flow></location>
    <transition source="1" target="2"></transition>"#,
        Some(
            "initially = \"loc(c) == a & x == 0 & y == 0\"\ntime-horizon = 3\nsampling-time = 0.01",
        ),
    );
    let runs = simulate(
        &m,
        SimSettings {
            samples: 0,
            seed: 1,
        },
    )
    .unwrap();
    assert_eq!(runs.len(), 1);
    let run = &runs[0];
    assert_eq!(run.mode_names(&m.system), ["a", "b"], "{run:?}");
    let (t, _) = run.jumps[0];
    assert!((t - 1.0).abs() < 1e-5, "jumped at {t}");
    // Verified: the landing is part of the edge, so the jump is consistent
    // and the edge is not dead.
    let report = verified(&m);
    for kind in [CheckKind::JumpConsistency, CheckKind::DeadEdge] {
        let c = report.find(kind, "edge `to_b`").unwrap();
        assert_eq!(c.verdict, Verdict::Pass, "{c}");
    }
}

#[test]
fn an_edge_that_can_never_land_in_its_target_is_dead() {
    // The reset puts x at 5, outside b's invariant x <= 1: under SpaceEx's
    // rule the transition can never be taken.
    let m = one_component(
        r#"<location id="1" name="a"><invariant>x &lt;= 2</invariant><flow>x' == 1 &amp; y' == 0</flow></location>
    <location id="2" name="b"><invariant>x &lt;= 1</invariant><flow>x' == 0 &amp; y' == 0</flow></location>
    <transition source="1" target="2"><guard>x &gt;= 1</guard><assignment>x := 5</assignment></transition>"#,
        None,
    );
    let report = verified(&m);
    let c = report.find(CheckKind::DeadEdge, "edge `to_b`").unwrap();
    assert_eq!(c.verdict, Verdict::Fail, "{c}");
}

#[test]
fn a_sample_count_whose_traces_cannot_fit_in_memory_is_refused_before_running() {
    let m = load("thermostat");
    let err = simulate(
        &m,
        SimSettings {
            samples: 100_000_000,
            seed: 1,
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            hybrid_automaton::system::simulate::SimulateError::TooManySamples {
                samples: 100_000_000,
                ..
            }
        ),
        "{err:?}"
    );
    let err = err.to_string();
    assert!(err.contains("random samples would take about"), "{err}");
    assert!(err.contains("GiB") && err.contains("fit in 4 GiB"), "{err}");
    // A count that fits runs.
    let runs = simulate(
        &m,
        SimSettings {
            samples: 3,
            seed: 1,
        },
    )
    .unwrap();
    assert!(!runs.is_empty());
}

/// Whether `x` satisfies `guard` as the verifier reads it: every linear
/// atom exactly (`LinearConstraint::holds_exactly`), opaque atoms as the
/// automaton evaluates them.
fn holds_exactly(
    aut: &hybrid_automaton::system::SystemAutomaton,
    guard: &hybrid_automaton::automaton::Guard,
    x: &Vec<f64>,
) -> bool {
    use hybrid_automaton::automaton::AtomKind;
    guard.eval(&mut |name| match aut.atom(name).map(|a| a.kind) {
        Some(AtomKind::Linear(c)) => c.holds_exactly(x).expect("finite state"),
        _ => aut.holds(name, x).expect("an atom of the automaton"),
    })
}

/// A run of an SX import takes each jump where the edge's guard (with its
/// landing in the target's invariant) holds exactly, and enters the target
/// where its invariant holds exactly: the executor lands located events on
/// the boundary, so the sets it reads are the ones `verify` decides, with
/// no margin. The shipped models meet their guards on the faces of their
/// invariants (`x <= 0` against `x >= 0`, `y <= 0 & x >= 0`), the case a
/// margin used to paper over.
#[test]
fn every_jump_of_a_run_is_taken_where_its_guard_holds_exactly() {
    use hybrid_automaton::automaton::{Executor, Limits, TraceLevel};
    let mut checked = 0;
    for name in [
        "bouncing_ball",
        "switched_oscillator",
        "thermostat",
        "water_tank",
    ] {
        let m = load(name);
        let n = m.system.variables.len();
        let step = m.problem.sampling_time.unwrap_or(0.01).min(0.05);
        let (aut, ids) = m.system.automaton(step, step * 1e-7).unwrap();
        let region = &m.problem.initial[0];
        let (lo, _) = region.bounds(n).unwrap();
        let run = Executor::new(&aut)
            .limits(Limits {
                max_steps: 1_000_000,
                max_jumps: 30,
            })
            .trace(TraceLevel::Jumps)
            .run(ids[region.modes[0]], lo, |x| x.clone());
        assert!(
            run.trace.jumps.len() >= 4,
            "{name}: {} jumps, end {:?}",
            run.trace.jumps.len(),
            run.termination
        );
        for j in &run.trace.jumps {
            let edge = aut.edge_at(j.edge).unwrap();
            assert!(
                holds_exactly(&aut, edge.guard(), &j.before),
                "{name}: `{}` at t = {} from {:?}",
                j.label,
                j.t,
                j.before
            );
            // An SX location's invariant is its mode's stay condition.
            let inv = aut.stay_guard(j.to).unwrap();
            assert!(
                holds_exactly(&aut, inv, &j.after),
                "{name}: `{}` lands at {:?}, outside `{}`'s invariant",
                j.edge,
                j.after,
                aut.mode_name(j.to).unwrap()
            );
            checked += 1;
        }
    }
    assert!(checked >= 40, "{checked} jumps checked");
}

/// A jump whose landing misses its target's invariant by 5e-7 is never
/// taken, by the run or by the verifier: the run stops in the source at
/// the boundary and `verify` fails the edge as dead. (With the 1e-6
/// landing margin the runs once had, the run took it while `verify`
/// called it dead.) Its twin that lands on the face exactly is taken by
/// both, at x = 1.
#[test]
fn a_landing_a_hair_outside_the_target_is_taken_by_neither_run_nor_verifier() {
    use hybrid_automaton::automaton::{Executor, Limits, Termination, TraceLevel};
    for (reset, taken) in [("x := x + 0.0000005", false), ("x := x", true)] {
        let m = one_component(
            &format!(
                r#"<location id="1" name="a"><invariant>x &lt;= 1</invariant><flow>x' == 1 &amp; y' == 0</flow></location>
    <location id="2" name="b"><invariant>x &lt;= 1</invariant><flow>x' == 0 &amp; y' == 0</flow></location>
    <transition source="1" target="2"><guard>x &gt;= 1</guard><assignment>{reset}</assignment></transition>"#
            ),
            None,
        );
        let (aut, ids) = m.system.automaton(0.01, 1e-9).unwrap();
        let run = Executor::new(&aut)
            .limits(Limits {
                max_steps: 1_000,
                max_jumps: 5,
            })
            .trace(TraceLevel::Jumps)
            .run(ids[0], vec![0.0, 0.0], |x| x.clone());
        assert_eq!(run.jumps == 1, taken, "{reset}: {:?}", run.termination);
        if taken {
            assert_eq!(run.trace.jumps[0].before[0], 1.0, "landed on the face");
        } else {
            assert!(
                matches!(run.termination, Termination::NoEdgeEnabled { .. }),
                "{reset}: {:?}",
                run.termination
            );
            assert!(run.state[0] > 1.0 && run.state[0] < 1.0 + 1e-6);
        }
        let c = verified(&m)
            .find(CheckKind::DeadEdge, "edge `to_b`")
            .unwrap()
            .clone();
        let dead = c.verdict == Verdict::Fail;
        assert_eq!(dead, !taken, "{reset}: {c}");
    }
}

/// Models built to break the landing: a huge real that does not move does
/// not let x travel to a dead guard; an opaque atom that fails at the
/// landed point leaves the run to end, not to loop at the face; a reset
/// that rounds out of its target (`x := x + 0.1` into `x <= 1.1`) enters
/// it exactly; a tolerance below the spacing of the doubles near the
/// event does not hang the bisection.
#[test]
fn landings_move_only_what_the_flow_moved_and_never_loop() {
    use hybrid_automaton::automaton::{Executor, Limits, Termination, TraceLevel};
    let run = |body: &str, x0: Vec<f64>, step: f64, tol: f64| {
        let m = one_component(body, None);
        let (aut, ids) = m.system.automaton(step, tol).unwrap();
        let r = Executor::new(&aut)
            .limits(Limits {
                max_steps: 100_000,
                max_jumps: 5,
            })
            .trace(TraceLevel::Jumps)
            .run(ids[0], x0, |x| x.clone());
        (aut, r)
    };
    let flow = "<flow>x' == 1 &amp; y' == 0</flow>";
    let still = "<flow>x' == 0 &amp; y' == 0</flow>";
    // A dead guard x >= 1000 beside y = 1e20.
    let (_, r) = run(
        &format!(
            r#"<location id="1" name="a"><invariant>x &lt;= 1</invariant>{flow}</location>
    <location id="2" name="b">{still}</location>
    <transition source="1" target="2"><guard>x &gt;= 1000</guard></transition>"#
        ),
        vec![0.0, 1e20],
        0.01,
        1e-9,
    );
    assert_eq!(r.jumps, 0, "{:?}", r.termination);
    assert!(matches!(r.termination, Termination::NoEdgeEnabled { .. }));
    // x >= 1 & x * x > 1: at the landed x = 1 the opaque atom fails.
    let (_, r) = run(
        &format!(
            r#"<location id="1" name="a"><invariant>x &lt;= 1</invariant>{flow}</location>
    <location id="2" name="b"><invariant>x &lt;= 1</invariant>{still}</location>
    <transition source="1" target="2"><guard>x &gt;= 1 &amp; x * x &gt; 1</guard></transition>"#
        ),
        vec![0.0, 0.0],
        0.01,
        1e-9,
    );
    assert!(
        matches!(r.termination, Termination::NoEdgeEnabled { .. }) && r.steps < 200,
        "{:?} after {} steps",
        r.termination,
        r.steps
    );
    // x := x + 0.1 from the face x = 1 into x <= 1.1.
    let (aut, r) = run(
        &format!(
            r#"<location id="1" name="a"><invariant>x &lt;= 1</invariant>{flow}</location>
    <location id="2" name="b"><invariant>x &lt;= 1.1</invariant>{still}</location>
    <transition source="1" target="2"><guard>x &gt;= 1</guard><assignment>x := x + 0.1</assignment></transition>"#
        ),
        vec![0.0, 0.0],
        0.01,
        1e-9,
    );
    assert_eq!(r.jumps, 1, "{:?}", r.termination);
    let j = &r.trace.jumps[0];
    assert_eq!(j.before[0], 1.0);
    assert!(
        holds_exactly(&aut, aut.stay_guard(j.to).unwrap(), &j.after),
        "{:?}",
        j.after
    );
    // Step 100, tolerance 1e-14: below the spacing of the doubles at 99.99.
    let (_, r) = run(
        &format!(
            r#"<location id="1" name="a"><invariant>x &lt;= 99.99</invariant>{flow}</location>
    <location id="2" name="b"><invariant>x &lt;= 99.99</invariant>{still}</location>
    <transition source="1" target="2"><guard>x &gt;= 99.99</guard></transition>"#
        ),
        vec![0.0, 0.0],
        100.0,
        1e-14,
    );
    assert_eq!(r.jumps, 1, "{:?} after {} steps", r.termination, r.steps);
}
