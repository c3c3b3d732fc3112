//! `==` means `|a·x - b| <= 1e-9 (1 + |b|)` in the verifier as in the
//! executor: the overlap points `verify` prints for an equality beside a
//! strict bound are re-read here from the JSON report and checked in exact
//! arithmetic against the band, and integer counters are integers.

mod cli_support;
use cli_support::hybrid_robot_here;
use hybrid_automaton::automaton::eq_margin_exact;
use hybrid_automaton::certificate::{Rational, parse_rational, rational_of_f64};

fn overlap_point(model: &str) -> serde_json::Map<String, serde_json::Value> {
    let path = format!("{}/tests/defects/{model}", env!("CARGO_MANIFEST_DIR"));
    let ran = hybrid_robot_here(&["verify", &path, "--json"]);
    assert_eq!(ran.code, Some(1), "{}{}", ran.stdout, ran.stderr);
    let report: serde_json::Value = serde_json::from_str(&ran.stdout).unwrap();
    let check = report["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "disjointness")
        .expect("a disjointness check");
    assert_eq!(check["verdict"], "fail", "{check}");
    let w = &check["witnesses"][0];
    assert_eq!(w["exact"], true, "{w}");
    w["rational"].as_object().expect("a rational point").clone()
}

fn value(point: &serde_json::Map<String, serde_json::Value>, name: &str) -> Rational {
    parse_rational(point[name].as_str().unwrap()).unwrap()
}

#[test]
fn the_overlap_of_an_equality_and_a_tiny_strict_bound_is_in_the_band() {
    let x = value(&overlap_point("eq_tiny_strict.toml"), "x");
    let zero = Rational::from_integer(0.into());
    // x == 0 within δ(0) = 1/10^9, x > fl(1e-10), x <= 1 (the invariant).
    assert_eq!(
        eq_margin_exact(&zero),
        parse_rational("1/1000000000").unwrap()
    );
    assert!(
        x <= eq_margin_exact(&zero) && x >= -eq_margin_exact(&zero),
        "{x}"
    );
    assert!(x > rational_of_f64(1e-10).unwrap(), "{x}");
}

#[test]
fn a_real_counter_overlaps_its_equality_band_and_an_integer_one_does_not() {
    let n = value(&overlap_point("integer_eq_guard_control.toml"), "n");
    let three = Rational::from_integer(3.into());
    // n == 3 and n > 3: n in (3, 3 + 4/10^9], no integer.
    assert!(n > three && n <= &three + eq_margin_exact(&three), "{n}");
    assert!(!n.is_integer());
    let path = format!(
        "{}/tests/defects/integer_eq_guard.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let ran = hybrid_robot_here(&["verify", &path]);
    assert_eq!(ran.code, Some(0), "{}{}", ran.stdout, ran.stderr);
    assert!(
        ran.stdout.contains("[pass] disjointness, mode `idle`"),
        "{}",
        ran.stdout
    );
}
