//! Model files read into a system: names, parameters and their overrides,
//! terminal modes and endings, affine initial sets, and one error with
//! file:line:column and the field for each kind of mistake.

use hybrid_automaton::automaton::{Cmp, Ending};
use hybrid_automaton::model_file::{self, ModelFileError};
use hybrid_automaton::system::Flow;

const DOOR: &str = r#"[model]
name = "door"
variables = ["p", "t"]

[parameters]
speed = 0.5

[[mode]]
name = "opening"
flow = ["p' = speed", "t' = 1"]
invariant = "p <= 1"

[[mode]]
name = "open"
terminal = true

[[edge]]
name = "stop"
from = "opening"
to = "open"
guard = "p >= 1"
reset = ["t := 0"]

[[initial]]
modes = ["opening"]
set = "p == 0 & 0 <= t & t <= 2"
"#;

fn err(text: &str) -> ModelFileError {
    model_file::parse("m.toml", text, &[]).unwrap_err()
}

#[test]
fn a_model_reads_into_the_system_it_describes() {
    let m = model_file::parse("door.toml", DOOR, &[]).unwrap();
    let s = &m.system;
    assert_eq!(s.name, "door");
    assert_eq!(s.variables, ["p", "t"]);
    assert_eq!(s.terminal, [1]);
    assert_eq!(s.ending, Ending::Terminal);
    assert_eq!(s.initial, [0]);
    let Flow::Ode(rates) = &s.modes[0].flow else {
        panic!("an ODE")
    };
    // The parameter is folded in.
    assert_eq!(rates[0].to_string(), "0.5");
    assert_eq!(s.edges[0].reset.len(), 1);
    assert_eq!(s.edges[0].reset[0].0, 1);
    let r = &m.problem.initial[0];
    assert_eq!(r.modes, [0]);
    assert_eq!(r.constraints.len(), 3);
    assert_eq!(r.constraints[0].cmp, Cmp::Eq);
    // It builds and runs to the terminal mode.
    let (aut, _) = s.automaton(0.01, 1e-9).unwrap();
    assert_eq!(aut.ending(), Ending::Terminal);
}

#[test]
fn decisions_are_read_with_their_fields_and_checked_like_the_rest() {
    let text = format!(
        "{DOOR}\n[[decision]]\nhole = \"the door's speed\"\nchoice = \"0.5 per second\"\nreason = \"a slow door\"\naddition = true\n"
    );
    let m = model_file::parse("door.toml", &text, &[]).unwrap();
    assert_eq!(m.decisions.len(), 1);
    let d = &m.decisions[0];
    assert_eq!(
        (
            d.hole.as_str(),
            d.choice.as_str(),
            d.reason.as_str(),
            d.addition
        ),
        ("the door's speed", "0.5 per second", "a slow door", true)
    );
    assert!(d.applies_to.is_empty());
    assert!(
        model_file::parse("door.toml", DOOR, &[])
            .unwrap()
            .decisions
            .is_empty()
    );
    // A decision without its reason is an error at its table.
    let text = format!("{DOOR}\n[[decision]]\nhole = \"h\"\nchoice = \"c\"\n");
    let e = err(&text);
    assert!(e.message.contains("missing field `reason`"), "{e}");
    assert_eq!(
        e.at.map(|a| a.0),
        Some(1 + DOOR.matches('\n').count() + 1),
        "{e}"
    );
}

#[test]
fn an_override_replaces_a_parameter() {
    let m = model_file::parse("door.toml", DOOR, &[("speed".into(), 2.0)]).unwrap();
    let Flow::Ode(rates) = &m.system.modes[0].flow else {
        panic!("an ODE")
    };
    assert_eq!(rates[0].to_string(), "2");
    let e = model_file::parse("door.toml", DOOR, &[("sped".into(), 2.0)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "door.toml: --set: `sped` is not a parameter of the model (parameters: speed)"
    );
}

#[test]
fn each_mistake_is_one_error_at_its_place() {
    let cases = [
        (
            "guard = \"p >= 1\"",
            "guard = \"p >= \"",
            "m.toml:21:15: edge stop: guard: ",
        ),
        (
            "guard = \"p >= 1\"",
            "guard = \"q >= 1\"",
            "m.toml:21:10: edge stop: guard: unknown name `q`",
        ),
        (
            "guard = \"p >= 1\"",
            "guard = \"p + 1\"",
            "m.toml:21:10: edge stop: guard: expected a condition",
        ),
        (
            "invariant = \"p <= 1\"",
            "invariant = \"p <= speed2\"",
            "m.toml:11:19: mode opening: invariant: unknown name `speed2`",
        ),
        (
            "\"p' = speed\", ",
            "\"p := speed\", ",
            "m.toml:10:10: mode opening: flow: a flow gives derivatives",
        ),
        (
            "reset = [\"t := 0\"]",
            "reset = [\"t' = 0\"]",
            "m.toml:22:11: edge stop: reset: a reset assigns",
        ),
        (
            "to = \"open\"",
            "to = \"shut\"",
            "m.toml:20:6: edge stop: to: unknown mode `shut` (modes: opening, open)",
        ),
        (
            "from = \"opening\"",
            "from = \"open\"",
            "m.toml:19:8: edge stop: from: mode `open` is terminal",
        ),
        (
            "terminal = true",
            "terminal = false",
            "m.toml:14:8: mode open: a mode that is not terminal needs a `flow`",
        ),
        (
            "variables = [\"p\", \"t\"]",
            "variables = [\"p\", \"p\"]",
            "m.toml:3:19: model: variables: duplicate variable `p`",
        ),
        (
            "speed = 0.5",
            "p = 0.5",
            "m.toml:6:5: parameters: `p` is both a variable and a parameter",
        ),
        (
            "set = \"p == 0 & 0 <= t & t <= 2\"",
            "set = \"p == 0 | t <= 2\"",
            "m.toml:26:8: initial: set: `p == 0 | t <= 2` is not an affine comparison",
        ),
    ];
    for (find, replace, expected) in cases {
        assert!(DOOR.contains(find), "{find}");
        let e = err(&DOOR.replacen(find, replace, 1));
        assert!(
            e.to_string().starts_with(expected),
            "{replace}: {e}\nexpected: {expected}"
        );
        assert!(e.at.is_some());
    }
}

#[test]
fn a_model_that_ends_nowhere_must_say_it_cycles() {
    let text = DOOR.replace("terminal = true", "flow = [\"p' = 0\", \"t' = 1\"]");
    let e = err(&text);
    assert!(
        e.to_string()
            .contains("runs until a terminal mode but declares none"),
        "{e}"
    );
    let text = text.replace(
        "variables = [\"p\", \"t\"]",
        "variables = [\"p\", \"t\"]\nending = \"horizon\"\nhorizon = 3.0",
    );
    let m = model_file::parse("m.toml", &text, &[]).unwrap();
    assert_eq!(m.system.ending, Ending::Horizon { time: 3.0 });
    assert_eq!(m.problem.time_horizon, Some(3.0));
}

#[test]
fn a_toml_error_has_its_place_too() {
    let e = err("[model]\nname = \"x\"\nvariables = [\"a\"\n");
    assert!(e.at.is_some(), "{e}");
    let e = err("[model]\nname = \"x\"\nvariables = [\"a\"]\nbogus = 1\n");
    assert_eq!(e.at, Some((4, 1)), "{e}");
    assert!(e.to_string().contains("unknown field `bogus`"), "{e}");
}

#[test]
fn only_files_with_a_model_table_are_model_files() {
    assert!(model_file::is_model_file(DOOR));
    assert!(!model_file::is_model_file("[controller]\nr_th_mm = 3.0\n"));
}
