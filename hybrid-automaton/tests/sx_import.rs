//! Importing SX models with their `.cfg`: expressions parsed and bound to
//! the system's variables, constants folded, the initial and forbidden
//! sets as regions, and one error with file:line:column for bad input.

use hybrid_automaton::automaton::{Cmp, LinearConstraint};
use hybrid_automaton::sx::{SxConfig, SxErrorKind, SxFile};
use hybrid_automaton::system::{Flow, Model, Region};
use std::path::PathBuf;

fn spec(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../spec/sx")
        .join(name)
}

fn load(name: &str) -> Model {
    let xml = spec(&format!("{name}.xml"));
    Model::load(&xml, Some(&xml.with_extension("cfg")), None).unwrap()
}

fn flows(m: &Model, mode: usize) -> Vec<String> {
    match &m.system.modes[mode].flow {
        Flow::Urgent => vec!["urgent".to_string()],
        Flow::Ode(f) => f.iter().map(|e| e.to_string()).collect(),
        Flow::Map { .. } => panic!("an SX import has no discrete-time map"),
    }
}

fn constraint(a: &[f64], cmp: Cmp, b: f64) -> LinearConstraint {
    LinearConstraint {
        a: a.to_vec(),
        cmp,
        b,
    }
}

#[test]
fn the_bouncing_ball_with_its_constants_folded() {
    let m = load("bouncing_ball");
    let s = &m.system;
    assert_eq!(s.variables, ["x", "v"]);
    assert_eq!(s.modes.len(), 1);
    assert_eq!(s.modes[0].name, "falling");
    assert_eq!(s.modes[0].invariant.to_string(), "x >= 0");
    assert_eq!(flows(&m, 0), ["v", "-9.81"]);
    let e = &s.edges[0];
    assert_eq!(
        (e.name.as_str(), e.label.as_deref()),
        ("bounce", Some("bounce"))
    );
    assert_eq!(e.guard.to_string(), "x <= 0 & v < 0");
    assert_eq!(e.reset.len(), 1);
    assert_eq!(
        (e.reset[0].0, e.reset[0].1.to_string()),
        (1, "-0.8 * v".to_string())
    );
    let p = &m.problem;
    assert_eq!(
        p.initial,
        [Region {
            modes: vec![0],
            constraints: vec![
                constraint(&[1.0, 0.0], Cmp::Eq, 10.0),
                constraint(&[0.0, 1.0], Cmp::Eq, 0.0)
            ],
        }]
    );
    assert_eq!(
        p.forbidden,
        [Region {
            modes: vec![0],
            constraints: vec![constraint(&[1.0, 0.0], Cmp::Ge, 10.5)],
        }]
    );
    assert_eq!(
        (p.time_horizon, p.sampling_time, p.iter_max),
        (Some(10.0), Some(0.01), Some(20))
    );
    assert_eq!(p.output_variables, [0, 1]);
    assert_eq!(p.ignored, ["scenario", "directions"]);
}

#[test]
fn the_water_tank_keeps_the_product_locations_a_run_can_reach() {
    let m = load("water_tank");
    let names: Vec<&str> = m.system.modes.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["filling.wait_high", "draining.wait_low"]);
    assert_eq!(m.system.initial, [0]);
    assert_eq!(flows(&m, 0), ["2", "1"]);
    assert_eq!(flows(&m, 1), ["-1", "1"]);
    let edges: Vec<(&str, usize, usize)> = m
        .system
        .edges
        .iter()
        .map(|e| (e.name.as_str(), e.source, e.target))
        .collect();
    assert_eq!(edges, [("close", 0, 1), ("open", 1, 0)]);
    assert_eq!(m.system.edges[0].guard.to_string(), "h >= 5");
    assert_eq!(m.system.modes[1].invariant.to_string(), "h >= 1");
    // Without the .cfg every product location is initial and kept.
    let all = Model::load(&spec("water_tank.xml"), None, None).unwrap();
    assert_eq!(all.system.modes.len(), 4);
    assert_eq!(all.problem.initial[0].modes, [0, 1, 2, 3]);
    assert!(all.problem.forbidden.is_empty());
}

#[test]
fn the_thermostat_is_a_system_by_itself_and_its_cfg_names_the_location_by_component() {
    let m = load("thermostat");
    assert_eq!(m.system.initial, [0]);
    assert_eq!(m.problem.initial[0].modes, [0]);
    assert_eq!(
        m.problem.initial[0].constraints,
        [
            constraint(&[-1.0], Cmp::Le, -19.0),
            constraint(&[1.0], Cmp::Le, 21.0)
        ]
    );
    assert_eq!(
        m.problem.forbidden[0].modes,
        [0, 1],
        "no loc() term: every mode"
    );
    let none = Model::load(&spec("thermostat.xml"), None, None).unwrap();
    assert_eq!(none.system.initial, [0, 1]);
}

fn doc(body: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<sspaceex version=\"0.2\" math=\"SpaceEx\">\n{body}\n</sspaceex>\n"
    )
}

const X: &str = r#"<param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>"#;

/// One base component `c` with variable `x`, locations `a` (with `flow`)
/// and `b` (x' == 0), and a transition a -> b with `guard` and
/// `assignment`.
fn single(extra_params: &str, flow: &str, guard: &str, assignment: &str) -> String {
    doc(&format!(
        "<component id=\"c\">{X}{extra_params}\n\
         <location id=\"1\" name=\"a\"><flow>{flow}</flow></location>\n\
         <location id=\"2\" name=\"b\"><flow>x' == 0</flow></location>\n\
         <transition source=\"1\" target=\"2\"><guard>{guard}</guard><assignment>{assignment}</assignment></transition>\n\
         </component>"
    ))
}

fn import(xml: &str, cfg: Option<&str>) -> Result<Model, String> {
    let file = SxFile::parse("m.xml", xml).map_err(|e| e.to_string())?;
    let cfg = cfg
        .map(|c| SxConfig::parse("m.cfg", c))
        .transpose()
        .map_err(|e| e.to_string())?;
    Model::import(&file, cfg.as_ref(), None).map_err(|e| e.to_string())
}

#[test]
fn flows_guards_and_assignments_in_every_sx_form() {
    let m = import(
        &single(
            "",
            "x' == 1 &amp;&amp; true",
            "x &gt;= 1 &amp; 0 &lt;= x &lt;= 2",
            "x' == 2*x",
        ),
        None,
    )
    .unwrap();
    assert_eq!(flows(&m, 0), ["1"]);
    assert_eq!(
        m.system.edges[0].guard.to_string(),
        "x >= 1 & (0 <= x & x <= 2)"
    );
    assert_eq!(m.system.edges[0].reset[0].1.to_string(), "2 * x");
    assert_eq!(m.system.edges[0].name, "to_b");
    // `x := x` and `x' == x` are dropped: the variable keeps its value anyway.
    let m = import(&single("", "x' == 1", "true", "x := x"), None).unwrap();
    assert!(m.system.edges[0].reset.is_empty());
    // `false` as a flow: no time may pass.
    let m = import(&single("", "false", "true", "x := 1"), None).unwrap();
    assert_eq!(flows(&m, 0), ["urgent"]);
}

#[test]
fn a_constant_pinned_by_the_initial_set_is_folded() {
    let k = r#"<param name="k" type="real" local="false" d1="1" d2="1" dynamics="const"/>"#;
    let xml = single(k, "x' == -k*x", "x &lt;= k", "x := k");
    let m = import(&xml, Some("initially = \"x == 1 & k == 2\"")).unwrap();
    assert_eq!(m.system.variables, ["x"]);
    assert_eq!(flows(&m, 0), ["-2 * x"]);
    assert_eq!(m.system.edges[0].guard.to_string(), "x <= 2");
    assert_eq!(
        m.problem.initial[0].constraints,
        [constraint(&[1.0], Cmp::Eq, 1.0)]
    );
    // Not pinned: a variable of the state that never changes.
    let m = import(&xml, Some("initially = \"x == 1 & 1 <= k <= 2\"")).unwrap();
    assert_eq!(m.system.variables, ["x", "k"]);
    assert_eq!(flows(&m, 0), ["-k * x", "0"]);
}

/// The error of importing `xml` with `cfg`.
fn error(xml: &str, cfg: Option<&str>) -> String {
    match import(xml, cfg) {
        Ok(_) => panic!("accepted:\n{xml}"),
        Err(e) => e,
    }
}

#[test]
fn an_unknown_variable_in_an_expression() {
    let e = error(&single("", "x' == 1", "y &gt; 1", "x := 0"), None);
    assert_eq!(
        e,
        "m.xml:6:42: <guard> of <transition source=\"1\" target=\"2\"> in component \"c\": \
         unknown name `y` (params of component `c`: x)"
    );
    let e = error(&single("", "x' == w", "true", "x := 0"), None);
    assert!(
        e.starts_with("m.xml:4:39: <flow> of <location id=\"1\" name=\"a\">"),
        "{e}"
    );
}

#[test]
fn a_bad_expression_is_placed_in_the_file_through_entities() {
    // The guard's text starts at column 42; the `+` is at column 58 of the
    // file, after the 16 bytes of `x &gt;= 1 &amp; ` (9 once decoded).
    let e = error(&single("", "x' == 1", "x &gt;= 1 &amp; +", "x := 0"), None);
    assert!(e.starts_with("m.xml:6:58: <guard>"), "{e}");
    assert!(e.contains("expected"), "{e}");
    let e = error(&single("", "x' == 1", "true", "x := 0 &amp; x := "), None);
    assert!(e.starts_with("m.xml:6:"), "{e}");
}

#[test]
fn a_non_affine_initial_set() {
    let xml = single("", "x' == 1", "true", "x := 0");
    let e = error(&xml, Some("system = c\ninitially = \"x*x <= 1\"\n"));
    assert_eq!(
        e,
        "m.cfg:2:14: initially: not affine in the variables: `x * x <= 1` in `initially`, \
         which must be a union of convex polyhedra: conjunctions of affine comparisons, joined by `|`"
    );
    let e = error(&xml, Some("initially = \"x <= 1 & !(x <= 0)\""));
    assert!(e.contains("not affine"), "{e}");
    let e = error(&xml, Some("forbidden = \"z >= 1\""));
    assert!(
        e.starts_with("m.cfg:1:14: forbidden: unknown name `z`"),
        "{e}"
    );
}

#[test]
fn location_terms_of_the_cfg() {
    let xml = single("", "x' == 1", "true", "x := 0");
    let m = import(
        &xml,
        Some("initially = \"loc() == b & x == 0 | loc(c)==a & x == 1\""),
    )
    .unwrap();
    assert_eq!(m.system.initial, [0, 1]);
    assert_eq!(m.problem.initial[0].modes, [1]);
    assert_eq!(m.problem.initial[1].modes, [0]);
    let e = error(&xml, Some("initially = \"loc(c) == z\""));
    assert_eq!(
        e,
        "m.cfg:1:14: initially: component `c` has no location `z` (its locations: a, b)"
    );
    let e = error(&xml, Some("initially = \"x == 0 & loc(plant) == a\""));
    assert!(
        e.contains("no component instance `plant` (instances: c)"),
        "{e}"
    );
    let e = error(&xml, Some("initially = \"x == 0 & 1 == 2\""));
    assert!(e.contains("the initial set is empty"), "{e}");
    let e = error(&xml, Some("output-variables = \"x, q\""));
    assert!(
        e.contains("`q` is not a variable of the system (its variables: x)"),
        "{e}"
    );
}

#[test]
fn flows_the_executor_cannot_run_are_refused() {
    let e = error(&single("", "x' &lt;= 1", "true", "x := 0"), None);
    assert!(
        e.contains("unsupported: a flow conjunct that is not an equation"),
        "{e}"
    );
    // A variable with no flow is not refused: SpaceEx reads it as a free
    // input of that location (tests/sx_community.rs has the rest).
    let y = r#"<param name="y" type="real" local="false" d1="1" d2="1" dynamics="any"/>"#;
    let m = import(&single(y, "x' == 1", "true", "x := 0"), None).unwrap();
    assert_eq!(m.system.modes[0].inputs, [1]);
    let e = error(&single("", "x' == 1 &amp; x' == 2", "true", "x := 0"), None);
    assert!(e.contains("a second flow for `x` in location `a`"), "{e}");
    assert!(matches!(
        Model::import(
            &SxFile::parse("m.xml", &single("", "x' == 1 &amp; x' == 2", "true", "")).unwrap(),
            None,
            None
        )
        .unwrap_err()
        .kind(),
        SxErrorKind::Conflict { .. }
    ));
}

#[test]
fn assignments_and_conditions_are_checked() {
    let k = r#"<param name="k" type="real" local="false" d1="1" d2="1" dynamics="const"/>"#;
    let e = error(&single(k, "x' == 1", "true", "k := 1"), None);
    assert!(
        e.contains("`k` is a constant and cannot have an assignment"),
        "{e}"
    );
    let e = error(&single("", "x' == 1", "true", "x := 1 &amp; x := 2"), None);
    assert!(e.contains("`x` is assigned twice by one transition"), "{e}");
    let e = error(&single("", "x' == 1", "x' &gt;= 1", "x := 0"), None);
    assert!(
        e.contains("`x'` is only allowed in flows and assignments"),
        "{e}"
    );
    let e = error(&single("", "x' == 1", "x + 1", "x := 0"), None);
    assert!(e.contains("expected a condition"), "{e}");
}
