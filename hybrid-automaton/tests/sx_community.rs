//! SpaceEx models as the community writes them, on models of our own
//! (`tests/sx_community/` and inline): free inputs, nondeterministic
//! resets, layout elements, empty invariants, variables mapped to numbers,
//! dotted cfg names, parenthesised `loc()` regions, SpaceEx's own cfg
//! options, long flat sums, and the errors that remain.

use hybrid_automaton::expr::ExprKind;
use hybrid_automaton::sx::{SxConfig, SxFile};
use hybrid_automaton::system::simulate::{SimSettings, simulate};
use hybrid_automaton::system::{Flow, Model};
use std::path::Path;

fn dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/sx_community")
}

fn tank() -> Model {
    Model::load(&dir().join("tank.xml"), Some(&dir().join("tank.cfg")), None).unwrap()
}

fn import(xml: &str, cfg: &str) -> Result<Model, String> {
    let file = SxFile::parse("m.xml", xml).map_err(|e| e.to_string())?;
    let cfg = SxConfig::parse("m.cfg", cfg).map_err(|e| e.to_string())?;
    Model::import(&file, Some(&cfg), None).map_err(|e| e.to_string())
}

#[test]
fn the_tank_loads_with_its_input_its_layout_and_its_options() {
    let m = tank();
    let s = &m.system;
    assert_eq!(s.variables, ["x", "u", "y"]);
    let fill = s.mode("fill").unwrap();
    let drain = s.mode("drain").unwrap();
    // u has no flow in fill: a free input bounded by the invariant.
    assert_eq!(s.modes[fill].inputs, [1]);
    assert!(s.modes[drain].inputs.is_empty());
    assert_eq!(m.input_bounds(fill), [(1, 0.0, 1.0)]);
    // c is mapped to 0.5 by the bind, and `c' == 0` says it is constant.
    let Flow::Ode(rates) = &s.modes[fill].flow else {
        panic!("an ODE")
    };
    assert_eq!(rates[0].to_string(), "-0.5 * x + u");
    // The empty <invariant></invariant> is true.
    assert!(matches!(
        s.modes[drain].invariant.kind,
        ExprKind::Bool(true)
    ));
    // The nondeterministic reset 0 <= y' <= 0.5.
    let e = &s.edges[0];
    assert!(e.reset.is_empty());
    assert_eq!(e.ranges.len(), 1);
    assert_eq!(e.ranges[0].0, 2);
    assert_eq!(
        (e.ranges[0].1.to_string(), e.ranges[0].2.to_string()),
        ("0".into(), "0.5".into())
    );
    // Two parenthesised regions with loc() terms, one per mode.
    let p = &m.problem;
    assert_eq!(p.initial.len(), 2);
    assert_eq!(p.initial[0].modes, [fill]);
    assert_eq!(p.initial[1].modes, [drain]);
    assert_eq!(
        p.initial[0].bounds(3).unwrap(),
        (
            vec![0.0, f64::NEG_INFINITY, 0.0],
            vec![1.0, f64::INFINITY, 0.0]
        )
    );
    // forbidden = "" is no forbidden set; tank1.y is y.
    assert!(p.forbidden.is_empty());
    assert_eq!(p.output_variables, [0, 2]);
    assert_eq!(
        p.ignored,
        [
            "scenario",
            "directions",
            "zono.nTaylor",
            "output-variables ranges",
            "nonlinear.linearization-error"
        ]
    );
    let notes = m.notes();
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert!(
        notes[0]
            .starts_with("note: `u` has no flow in mode fill (a free input, bounded in [0, 1])"),
        "{}",
        notes[0]
    );
    assert!(
        notes[1].contains("to_drain reset nondeterministically"),
        "{}",
        notes[1]
    );
}

#[test]
fn simulation_holds_the_input_and_draws_the_reset_in_its_bounds() {
    let m = tank();
    let runs = simulate(
        &m,
        SimSettings {
            samples: 30,
            seed: 7,
        },
    )
    .unwrap();
    let drain = m.system.mode("drain").unwrap();
    let mut jumped = 0;
    let mut ys = Vec::new();
    for r in &runs {
        let u0 = r.start[1];
        assert!((0.0..=1.0).contains(&u0), "{:?}", r.start);
        for (_, _, x) in &r.samples {
            assert_eq!(x[1], u0, "the input is held");
        }
        if let Some((t, _)) = r.jumps.first() {
            jumped += 1;
            // The first sample in drain: y was drawn in [0, 0.5] at the jump.
            let (ts, _, x) = r.samples.iter().find(|s| s.1.index == drain).unwrap();
            let y0 = x[2] - (ts - t);
            assert!((-1e-9..=0.5 + 1e-9).contains(&y0), "y after the jump {y0}");
            ys.push(y0);
        }
    }
    assert!(jumped >= 2, "{jumped} runs jumped");
    // Drawn, not a fixed corner: not all the same.
    assert!(ys.iter().any(|y| (y - ys[0]).abs() > 1e-6), "{ys:?}");
}

#[test]
fn a_5000_term_linear_flow_loads() {
    let sum: Vec<String> = (0..5000).map(|k| format!("-0.0001*x{}", k % 2)).collect();
    let xml = format!(
        r#"<?xml version="1.0"?>
<sspaceex version="0.2" math="SpaceEx">
  <component id="heat">
    <param name="x0" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="x1" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <location id="1" name="on"><flow>x0' == {} &amp; x1' == 0</flow></location>
  </component>
</sspaceex>"#,
        sum.join(" + ")
    );
    let m = import(&xml, "initially = \"x0 == 1 & x1 == 1\"\n").unwrap();
    let Flow::Ode(rates) = &m.system.modes[0].flow else {
        panic!("an ODE")
    };
    let names = hybrid_automaton::expr::Names::new(&m.system.variables);
    let a = hybrid_automaton::expr::Affine::of(&rates[0], &names, 2)
        .unwrap()
        .unwrap();
    assert!(
        (a.coeffs[0] + 0.25).abs() < 1e-12 && (a.coeffs[1] + 0.25).abs() < 1e-12,
        "{a:?}"
    );
    // Parentheses nested past the limit keep one clear error, placed.
    let deep = format!("{}x0{}", "(".repeat(300), ")".repeat(300));
    let bad = xml.replace(&sum.join(" + "), &deep);
    let e = import(&bad, "").unwrap_err();
    assert!(
        e.starts_with("m.xml:6:") && e.contains("nested deeper than 200"),
        "{e}"
    );
}

const NET: &str = r#"<?xml version="1.0"?>
<sspaceex version="0.2" math="SpaceEx">
  <component id="osci">
    <param name="y" type="real" local="true" d1="1" d2="1" dynamics="any"/>
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <location id="1" name="up"><invariant>y &lt;= 1</invariant><flow>y' == 1 &amp; x' == -x</flow></location>
    <location id="2" name="down"><invariant>y &gt;= 0</invariant><flow>y' == -1 &amp; x' == -x</flow></location>
    <transition source="1" target="2"><guard>y &gt;= 1</guard></transition>
    <transition source="2" target="1"><guard>y &lt;= 0</guard><assignment>x' &gt;= x - 1 &amp; x' &lt;= x</assignment></transition>
  </component>
  <component id="osc">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <bind component="osci" as="osci"><map key="x">x</map></bind>
  </component>
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <bind component="osc" as="osc"><map key="x">x</map></bind>
  </component>
</sspaceex>"#;

#[test]
fn dotted_names_in_the_cfg_name_a_variable_of_a_bound_instance() {
    let m = import(
        NET,
        "system = sys\ninitially = \"(loc(osc.osci) == up & osc.osci.y == 0.25 & x == 2)\"\n\
         forbidden = \"(loc(osci)==down & x >= 3) | (loc(osc.osci) == up & osc.osci.y >= 2)\"\n",
    )
    .unwrap();
    assert_eq!(m.system.variables, ["x", "y"]);
    let (lo, hi) = m.problem.initial[0].bounds(2).unwrap();
    assert_eq!((lo, hi), (vec![2.0, 0.25], vec![2.0, 0.25]));
    assert_eq!(m.problem.forbidden.len(), 2);
    // The shifted range x - 1 <= x' <= x.
    let e = m
        .system
        .edges
        .iter()
        .find(|e| !e.ranges.is_empty())
        .unwrap();
    assert_eq!(e.ranges[0].1.to_string(), "x - 1");
    // A dotted name of no instance, or no param, is an error at its place.
    let e = import(NET, "system = sys\ninitially = \"osc.nosuch.y == 0\"\n").unwrap_err();
    assert!(
        e.starts_with("m.cfg:2:14: initially: ")
            && e.contains("no component instance `osc.nosuch`"),
        "{e}"
    );
    let e = import(
        NET,
        "system = sys\ninitially = \"x == 0 & osc.osci.z == 0\"\n",
    )
    .unwrap_err();
    assert!(
        e.contains("m.cfg:2:23") && e.contains("has no param `z`"),
        "{e}"
    );
}

#[test]
fn nondeterministic_resets_need_two_bounds_on_the_primed_variable() {
    let one_side = NET.replace("x' &gt;= x - 1 &amp; x' &lt;= x", "x' &gt;= x - 1");
    let e = import(&one_side, "system = sys\n").unwrap_err();
    assert!(
        e.starts_with("m.xml:9:") && e.contains("bound on one side only"),
        "{e}"
    );
    let unprimed = NET.replace(
        "x' &gt;= x - 1 &amp; x' &lt;= x",
        "x &gt;= x' - 1 &amp; y' &lt;= x'",
    );
    let e = import(&unprimed, "system = sys\n").unwrap_err();
    assert!(
        e.contains("m.xml:9:") && e.contains("a primed variable alone"),
        "{e}"
    );
}

#[test]
fn verify_and_the_cli_accept_free_inputs_and_ranges() {
    let m = tank();
    let (aut, _) = m.system.automaton_to_verify(0.01, 1e-9).unwrap();
    // The reset with a range is not read as affine by the verifier.
    let e = aut.edges().next().unwrap();
    assert_ne!(e.reset_kind, hybrid_automaton::automaton::ResetKind::Affine);
    // Exporting keeps the input without flow and the range.
    let xml = m.system.to_sx_xml().unwrap();
    assert!(
        xml.contains("<flow>x&apos; == -0.5 * x + u &amp; y&apos; == 1</flow>"),
        "{xml}"
    );
    assert!(
        xml.contains("y&apos; &gt;= 0 &amp; y&apos; &lt;= 0.5"),
        "{xml}"
    );
    let file = SxFile::parse("rt.xml", &xml).unwrap();
    let back = Model::import(&file, None, None).unwrap();
    assert_eq!(back.system.modes[0].inputs, [1]);
    assert_eq!(back.system.edges[0].ranges.len(), 1);
}
