//! Bad SX input gets one error naming file:line:column and the element.

use hybrid_automaton::sx::{SxConfig, SxErrorKind, SxFile};

/// The error of flattening `text` (with `system` as the system).
fn error(text: &str, system: Option<&str>) -> String {
    match SxFile::parse("bad.xml", text).and_then(|f| f.flatten(system)) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const HEAD: &str = "<?xml version=\"1.0\"?>\n<sspaceex version=\"0.2\" math=\"SpaceEx\">\n";
const TAIL: &str = "</sspaceex>\n";
const BALL: &str = r#"  <component id="ball">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="g" type="real" local="false" d1="1" d2="1" dynamics="const"/>
    <location id="1" name="falling"><flow>x' == -g</flow></location>
  </component>
"#;

fn with_system(binds: &str) -> String {
    format!(
        "{HEAD}{BALL}  <component id=\"sys\">\n    <param name=\"x\" type=\"real\" local=\"false\" d1=\"1\" d2=\"1\" dynamics=\"any\"/>\n{binds}  </component>\n{TAIL}"
    )
}

#[test]
fn malformed_xml() {
    let e = error(
        &format!("{HEAD}<component id=\"a\">\n</compnent>\n{TAIL}"),
        None,
    );
    assert!(e.starts_with("bad.xml:4:"), "{e}");
    assert!(e.contains("malformed XML"), "{e}");
    let e = error("", None);
    assert!(e.starts_with("bad.xml:1:1: malformed XML"), "{e}");
}

#[test]
fn not_an_sx_document() {
    let e = error("<html/>", None);
    assert_eq!(
        e,
        "bad.xml:1:1: <html>: the root element is <html>, not <sspaceex>"
    );
    let e = error(
        "<sspaceex version=\"0.3\"><component id=\"a\"/></sspaceex>",
        None,
    );
    assert!(e.contains("unsupported: SX version \"0.3\""), "{e}");
}

#[test]
fn unknown_component() {
    let e = error(
        &with_system("    <bind component=\"bal\" as=\"b\"><map key=\"x\">x</map></bind>\n"),
        Some("sys"),
    );
    assert_eq!(
        e,
        "bad.xml:10:5: <bind component=\"bal\" as=\"b\"> in component \"sys\": \
         unknown component `bal` (declared: ball, sys)"
    );
}

#[test]
fn a_map_to_nothing() {
    let e = error(
        &with_system(
            "    <bind component=\"ball\" as=\"b\">\n      <map key=\"x\">y</map>\n      <map key=\"g\">1</map>\n    </bind>\n",
        ),
        None,
    );
    assert_eq!(
        e,
        "bad.xml:11:7: <map key=\"x\"> of <bind component=\"ball\" as=\"b\"> in component \"sys\": \
         key `x` maps to nothing: component `sys` has no param `y` (its params: x)"
    );
    let e = error(
        &with_system("    <bind component=\"ball\" as=\"b\"><map key=\"g\"> </map></bind>\n"),
        None,
    );
    assert!(
        e.contains("bad.xml:10:35: <map key=\"g\">: key `g` maps to nothing: the map is empty"),
        "{e}"
    );
}

#[test]
fn an_unmapped_param_with_no_namesake() {
    // `g` is not mapped and the network has no `g`.
    let e = error(
        &with_system("    <bind component=\"ball\" as=\"b\"/>\n"),
        None,
    );
    assert!(
        e.starts_with("bad.xml:10:5: <bind component=\"ball\" as=\"b\"> in component \"sys\": unmapped param `g` maps to nothing"),
        "{e}"
    );
}

#[test]
fn a_map_key_the_component_does_not_have() {
    let e = error(
        &with_system(
            "    <bind component=\"ball\" as=\"b\"><map key=\"g\">1</map><map key=\"w\">x</map></bind>\n",
        ),
        None,
    );
    assert!(e.contains("`w` is not a param of component `ball`"), "{e}");
    assert!(e.starts_with("bad.xml:10:55: <map key=\"w\">"), "{e}");
}

#[test]
fn a_variable_mapped_to_a_number_is_that_constant_so_it_has_no_derivative() {
    // SpaceEx accepts a variable mapped to a number (the param is fixed in
    // the instance); a flow that changes it is then the error, at its place.
    let text = with_system(
        "    <bind component=\"ball\" as=\"b\"><map key=\"x\">3</map><map key=\"g\">1</map></bind>\n",
    );
    let file = SxFile::parse("bad.xml", &text).unwrap();
    file.flatten(None).unwrap();
    let e = hybrid_automaton::system::Model::import(&file, None, None)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("bad.xml:6:"), "{e}");
    assert!(
        e.contains("`x` is a constant and cannot have a derivative"),
        "{e}"
    );
}

#[test]
fn a_cycle_of_binds() {
    let text = format!(
        "{HEAD}<component id=\"a\"><bind component=\"b\" as=\"i\"/></component>\n\
         <component id=\"b\"><bind component=\"a\" as=\"j\"/></component>\n\
         <component id=\"top\"><bind component=\"a\" as=\"k\"/></component>\n{TAIL}"
    );
    let e = error(&text, Some("top"));
    assert!(
        e.contains("components bind each other in a cycle: a -> b -> a"),
        "{e}"
    );
    assert!(e.starts_with("bad.xml:4:"), "{e}");
}

#[test]
fn a_missing_system() {
    let text = format!("{HEAD}{BALL}{TAIL}");
    let e = error(&text, Some("plant"));
    assert_eq!(
        e,
        "bad.xml:1:1: no component `plant` to analyse as the system (declared: ball)"
    );
    // Named by the .cfg: the error is the .cfg's, at its `system` line.
    let cfg = SxConfig::parse("bad.cfg", "# options\nsystem = plant\n").unwrap();
    let e = SxFile::parse("bad.xml", &text)
        .unwrap()
        .flatten_for(Some(&cfg), None)
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "bad.cfg:2:10: system: no component `plant` to analyse as the system (declared: in bad.xml: ball)"
    );
    assert!(matches!(e.kind(), SxErrorKind::MissingSystem { .. }));
    // Two components that no other binds: the system must be named.
    let two = format!(
        "{HEAD}{BALL}{}{TAIL}",
        BALL.replace("\"ball\"", "\"other\"")
    );
    let e = error(&two, None);
    assert!(
        e.contains("several components are bound by no other (ball, other)"),
        "{e}"
    );
}

#[test]
fn an_unknown_label_or_location() {
    let text = format!(
        "{HEAD}<component id=\"a\"><param name=\"x\" type=\"real\"/>\n\
         <location id=\"1\" name=\"l\"/>\n\
         <transition source=\"1\" target=\"1\"><label>hop</label></transition>\n\
         </component>\n{TAIL}"
    );
    let e = error(&text, None);
    assert!(e.starts_with("bad.xml:5:42: <label> of <transition"), "{e}");
    assert!(e.ends_with("unknown label `hop`"), "{e}");
    let e = error(&text.replace("target=\"1\"", "target=\"7\""), None);
    assert!(
        e.contains("unknown location id `7` in component `a`"),
        "{e}"
    );
}

#[test]
fn structural_mistakes() {
    let cases = [
        (
            "<component id=\"a\"><param name=\"x\" type=\"int\"/></component>",
            "unsupported: param type \"int\"",
        ),
        (
            "<component id=\"a\"><param name=\"x\" type=\"real\" d1=\"3\"/></component>",
            "only scalar params",
        ),
        (
            "<component id=\"a\"><param name=\"2x\" type=\"real\"/></component>",
            "is not an identifier",
        ),
        (
            "<component id=\"a\"><param name=\"x\" type=\"real\"/><param name=\"x\" type=\"label\"/></component>",
            "duplicate param `x`",
        ),
        (
            "<component id=\"a\"><location id=\"1\" name=\"l\"/><location id=\"1\" name=\"m\"/></component>",
            "duplicate location id `1`",
        ),
        (
            "<component id=\"a\"><location id=\"1\" name=\"l\"><flow>x' == 1</flow><flow>x' == 2</flow></location></component>",
            "has two <flow> elements",
        ),
        (
            "<component id=\"a\"><location id=\"1\"/></component>",
            "attribute `name` is missing or empty",
        ),
        (
            "<component id=\"a\"><wheel/></component>",
            "unexpected element <wheel>",
        ),
        (
            "<component id=\"a\"><location id=\"1\" name=\"l\"/></component><component id=\"a\"/>",
            "duplicate component `a`",
        ),
        (
            "<component id=\"a\"><location id=\"1\" name=\"l\"/><bind component=\"a\" as=\"b\"/></component>",
            "not both",
        ),
        (
            "<component id=\"a\"><location id=\"1\" name=\"l\"/><transition source=\"1\" target=\"1\" asap=\"maybe\"/></component>",
            "attribute `asap` is \"maybe\", not true or false",
        ),
        (
            "<component id=\"a\"/>",
            "base component `a` has no location",
        ),
    ];
    for (body, expected) in cases {
        let e = error(&format!("{HEAD}{body}\n{TAIL}"), None);
        assert!(e.starts_with("bad.xml:3:"), "{body}: {e}");
        assert!(e.contains(expected), "{body}: {e}");
    }
}

#[test]
fn an_unreadable_file() {
    let e = SxFile::load(std::path::Path::new("/nonexistent/model.xml")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/model.xml: cannot read the file"),
        "{e}"
    );
    assert_eq!(e.at(), None);
}
