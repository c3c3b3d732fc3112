//! `[[budget]]` and `[[let]]` in model files: each mistake is one error
//! at its line and field, and a let reads into the same system, and runs
//! the same, as its expression written out.

use hybrid_automaton::automaton::{Executor, Limits, TraceLevel};
use hybrid_automaton::model_file::{self, ModelFileError};
use hybrid_automaton::system::Model;

const BALL: &str = include_str!("../../spec/examples/budgeted_ball.toml");

fn err(text: &str, set: &[(String, f64)]) -> ModelFileError {
    model_file::parse("m.toml", text, set).unwrap_err()
}

/// The line (from 1) of the first `find` in `text`.
fn line_of(text: &str, find: &str) -> usize {
    let at = text
        .find(find)
        .unwrap_or_else(|| panic!("`{find}` not in the text"));
    text[..at].matches('\n').count() + 1
}

#[test]
fn each_budget_or_let_mistake_is_one_error_at_its_line_and_field() {
    // (what the file says, what it says instead, the field, the message)
    let cases = [
        (
            "edges = [\"bounce\"]",
            "edges = [\"bounse\"]",
            "budget bounces: edges",
            "unknown edge `bounse` (edges: bounce, settle)",
        ),
        (
            "edges = [\"bounce\"]",
            "edges = []",
            "budget bounces: edges",
            "a budget needs an edge that it counts",
        ),
        (
            "max = \"allowed\"",
            "max = -2",
            "budget bounces: max",
            "max -2 is not a number of traversals",
        ),
        (
            "max = \"allowed\"",
            "max = 2.5",
            "budget bounces: max",
            "max 2.5 is not a number of traversals",
        ),
        (
            "max = \"allowed\"",
            "max = \"allowed - 7\"",
            "budget bounces: max",
            "max -2 is not a number of traversals",
        ),
        (
            "max = \"allowed\"",
            "max = \"allowd\"",
            "budget bounces: max",
            "unknown name `allowd`",
        ),
        (
            "[[initial]]",
            "[[budget]]\nname = \"bounces\"\nedges = [\"settle\"]\nmax = 1\n\n[[initial]]",
            "budget bounces",
            "duplicate budget `bounces`",
        ),
        (
            "value = \"-v\"",
            "value = \"-rebound\"",
            "let speed: value",
            "`rebound` is this let or one after it: a let may use only the lets before it",
        ),
        (
            "value = \"c*speed\"",
            "value = \"c*rebound\"",
            "let rebound: value",
            "`rebound` is this let or one after it",
        ),
        (
            "value = \"-v\"",
            "value = \"-w\"",
            "let speed: value",
            "unknown name `w`",
        ),
        (
            "value = \"-v\"",
            "value = \"v > 0\"",
            "let speed: value",
            "",
        ),
        (
            "name = \"speed\"",
            "name = \"x\"",
            "let x",
            "`x` is already a variable or a parameter",
        ),
        (
            "name = \"speed\"",
            "name = \"settle\"",
            "let settle",
            "`settle` is already a variable or a parameter",
        ),
        (
            "name = \"speed\"",
            "name = \"fly\"",
            "let fly",
            "`fly` is already a mode",
        ),
        (
            "name = \"speed\"",
            "name = \"rebound\"",
            "let rebound",
            "duplicate let `rebound`",
        ),
    ];
    for (find, replace, field, message) in cases {
        assert!(BALL.contains(find), "{find}");
        let text = BALL.replacen(find, replace, 1);
        let e = err(&text, &[]);
        assert_eq!(e.file, "m.toml", "{replace}: {e}");
        assert_eq!(e.field, field, "{replace}: {e}");
        assert!(e.message.starts_with(message), "{replace}: {e}");
        // The line of the value at fault (the later table of a duplicate).
        let line = match field {
            "budget bounces" => {
                text[..text.rfind("name = \"bounces\"").unwrap()]
                    .matches('\n')
                    .count()
                    + 1
            }
            "let rebound" => {
                text[..text.rfind("name = \"rebound\"").unwrap()]
                    .matches('\n')
                    .count()
                    + 1
            }
            _ => line_of(&text, replace),
        };
        assert_eq!(e.at.map(|a| a.0), Some(line), "{replace}: {e}");
        assert!(e.to_string().starts_with(&format!("m.toml:{line}:")), "{e}");
    }
    // A parameter that makes the budget fractional is refused at `max`.
    let e = err(BALL, &[("allowed".into(), 2.5)]);
    assert_eq!(e.field, "budget bounces: max", "{e}");
    assert_eq!(e.at.map(|a| a.0), Some(line_of(BALL, "max = \"allowed\"")));
}

#[test]
fn a_chain_of_lets_too_large_once_substituted_is_refused() {
    // Each let doubles the one before: 2^20 nodes once substituted.
    let mut lets = String::from("[[let]]\nname = \"a0\"\nvalue = \"v\"\n");
    for k in 1..=20 {
        lets.push_str(&format!(
            "[[let]]\nname = \"a{k}\"\nvalue = \"a{j} + a{j}\"\n",
            j = k - 1
        ));
    }
    let text = BALL.replacen("\n[[let]]", &format!("\n{lets}[[let]]"), 1);
    let e = err(&text, &[]);
    assert!(e.message.contains("with its lets substituted"), "{e}");
    assert!(e.field.starts_with("let a"), "{e}");
}

/// The ball with its lets written out where they are used.
fn expanded() -> String {
    let start = BALL.find("\n[[let]]").unwrap();
    let end = BALL.find("\n[[mode]]").unwrap();
    format!("{}{}", &BALL[..start], &BALL[end..])
        .replace("speed >= settle", "-v >= settle")
        .replace("speed > 0 & speed < settle", "-v > 0 & -v < settle")
        .replace("v := rebound", "v := c*(-v)")
}

fn run(m: &Model) -> Vec<(String, f64, Vec<f64>)> {
    let (aut, ids) = m.system.automaton(0.01, 1e-9).unwrap();
    let r = Executor::new(&aut)
        .limits(Limits {
            max_steps: 1_000_000,
            max_jumps: 100,
        })
        .trace(TraceLevel::Jumps)
        .run(ids[0], vec![1.0, 0.0], |x: &Vec<f64>| x.clone());
    r.trace
        .jumps
        .iter()
        .map(|j| (j.label.clone(), j.t, j.after.clone()))
        .collect()
}

#[test]
fn a_let_reads_and_runs_as_its_expression_written_out() {
    let text = expanded();
    assert!(
        !text.contains("\n[[let]]") && !text.contains("v := rebound"),
        "{text}"
    );
    let set = [("allowed".to_string(), 20.0)];
    let with_lets = model_file::parse("m.toml", BALL, &set).unwrap();
    let written_out = model_file::parse("m.toml", &text, &set).unwrap();
    // The same trees (spans aside), so the same system.
    assert_eq!(with_lets.system, written_out.system);
    assert_eq!(
        with_lets.system.edges[0].reset[0].1.to_string(),
        written_out.system.edges[0].reset[0].1.to_string()
    );
    let (a, b) = (run(&with_lets), run(&written_out));
    assert!(a.len() > 5, "{a:?}");
    assert_eq!(a, b);
    assert_eq!(a.last().map(|j| j.0.as_str()), Some("settle"));
    // What is printed and exported is the substituted trees: SX, DOT and
    // JSON of the file with lets are those of the file written out.
    let sx = with_lets.system.to_sx_xml().unwrap();
    assert_eq!(sx, written_out.system.to_sx_xml().unwrap());
    assert!(!sx.contains("rebound") && !sx.contains("speed"), "{sx}");
    let (aut, _) = with_lets.system.automaton(0.01, 1e-9).unwrap();
    let (out, _) = written_out.system.automaton(0.01, 1e-9).unwrap();
    assert_eq!(aut.to_dot(), out.to_dot());
    assert_eq!(aut.to_json(), out.to_json());
    assert!(!aut.to_dot().contains("rebound"), "{}", aut.to_dot());
}
