//! Bound model files: a TOML automaton over a Rust state, its names bound
//! by a `Registry`. The file builds the automaton it says, runs the path it
//! says, verifies, and every mistake on either side is one error at its
//! place in the file.

use hybrid_automaton::verify::{CheckKind, Sampler, SearchRng, Standing, Verdict, verify};
use hybrid_automaton::{
    BoundModel, Executor, HybridAutomaton, Registry, Step, Termination, VerifyOptions,
};

/// A cup filled drop by drop and poured, for `cups` cups.
const DISPENSER: &str = r#"
name = "dispenser"
initial = ["fill"]
terminal = ["done"]

[[mode]]
id = "fill"
flow = "add_drop"
stay = "!FULL"
dwell_budget = "drops_per_cup + 1"

[[mode]]
id = "pour"
flow = "pour_out"
stay = "false"

[[mode]]
id = "done"

[[atom]]
name = "FULL"
reference = "the cup's mark"
meaning = "the cup holds its drops"

[[atom]]
name = "MORE"
over = "cups_left >= 1"

[[variable]]
name = "cups_left"
min = "0"
max = "cups"
initial = "cups"

[[edge]]
source = "fill"
target = "pour"
guard = "FULL"

[[edge]]
source = "pour"
target = "fill"
guard = "MORE"
reset = "next_cup"
update = "cups_left := cups_left - 1"

[[edge]]
source = "pour"
target = "done"
guard = "!g(pour,fill)"

[[reset]]
name = "next_cup"

[[variant]]
name = "cups_left"
edges = ["pour->fill"]
measure = "cups_left"

[[decision]]
hole = "what a full cup is"
choice = "three drops"
reason = "the mark of the cup"
applies_to = ["default"]
"#;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum M {
    Fill,
    Pour,
    Done,
}

impl std::fmt::Display for M {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            M::Fill => "fill",
            M::Pour => "pour",
            M::Done => "done",
        })
    }
}

fn mode(id: &str) -> Option<M> {
    [M::Fill, M::Pour, M::Done]
        .into_iter()
        .find(|q| q.to_string() == id)
}

#[derive(Debug, Clone, Default)]
struct Cup {
    drops: u32,
    poured: u32,
    cups_left: u32,
}

const DROPS_PER_CUP: u32 = 3;

fn registry() -> Registry<Cup> {
    Registry::new()
        .atom("FULL", |c: &Cup| c.drops >= DROPS_PER_CUP)
        .flow("add_drop", |c: &mut Cup| {
            c.drops += 1;
            Step::Advanced { dt: 1.0 }
        })
        .flow("pour_out", |c: &mut Cup| {
            c.poured += c.drops;
            c.drops = 0;
            Step::Advanced { dt: 0.0 }
        })
        .reset("next_cup", |c: &mut Cup| c.cups_left -= 1)
        .variable("cups_left", |c: &Cup| f64::from(c.cups_left))
        .constant("cups", 2.0)
        .constant("drops_per_cup", f64::from(DROPS_PER_CUP))
}

fn build(text: &str) -> Result<HybridAutomaton<M, Cup>, String> {
    let file = BoundModel::from_toml_str(text, "dispenser.toml").map_err(|e| e.to_string())?;
    file.build(&registry(), mode).map_err(|e| e.to_string())
}

fn error(text: &str) -> String {
    match build(text) {
        Ok(_) => panic!("the edit is not an error"),
        Err(e) => e,
    }
}

/// `text` with `from` replaced once by `to` (which must change it).
fn edit(from: &str, to: &str) -> String {
    assert!(DISPENSER.contains(from), "`{from}` is not in the file");
    DISPENSER.replacen(from, to, 1)
}

/// Line and column (from 1) of the first `needle` in `text`.
fn place(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("needle in text");
    let line = 1 + text[..at].matches('\n').count();
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

#[test]
fn the_file_builds_the_automaton_it_declares_and_runs_the_path_it_says() {
    let h = build(DISPENSER).unwrap();
    let edges: Vec<(String, M, M)> = h
        .edges()
        .map(|e| (e.label.to_string(), e.source, e.target))
        .collect();
    assert_eq!(
        edges,
        [
            ("fill->pour".to_string(), M::Fill, M::Pour),
            ("pour->fill".to_string(), M::Pour, M::Fill),
            ("pour->done".to_string(), M::Pour, M::Done)
        ]
    );
    assert_eq!(h.atom("FULL").unwrap().reference, Some("the cup's mark"));
    let start = Cup {
        cups_left: 2,
        ..Cup::default()
    };
    let run = Executor::new(&h)
        .monitor(true)
        .run(M::Fill, start, |c| c.clone());
    assert_eq!(run.termination, Termination::Terminal(M::Done));
    let path: Vec<&str> = run.trace.jumps.iter().map(|j| j.label.as_str()).collect();
    assert_eq!(
        path,
        [
            "fill->pour",
            "pour->fill",
            "fill->pour",
            "pour->fill",
            "fill->pour",
            "pour->done"
        ]
    );
    // Three cups of three drops, each poured once.
    assert_eq!(run.state.poured, 9);
    assert_eq!(run.state.cups_left, 0);
}

#[test]
fn a_guard_reference_is_the_referenced_guard() {
    let file = BoundModel::from_toml_str(DISPENSER, "dispenser.toml").unwrap();
    assert_eq!(file.guards()["pour->done"].to_string(), "!MORE");
    assert_eq!(file.decisions[0].applies_to, ["default"]);
}

/// Cups with 0 to 4 drops and 0 to 2 cups left: where the opaque atom
/// `FULL` can be decided by drawn states.
fn cups() -> VerifyOptions<Cup> {
    let cup = |rng: &mut SearchRng| {
        Some(Cup {
            drops: (0u32..5).draw(rng)?,
            poured: 0,
            cups_left: (0u32..3).draw(rng)?,
        })
    };
    VerifyOptions::new().search(cup, 200)
}

#[test]
fn verify_proves_the_guards_the_variant_and_the_dwell_budget() {
    let h = build(DISPENSER).unwrap();
    // Without states to draw, an edge over an opaque atom may be dead.
    let report = verify(&h, &VerifyOptions::new());
    assert_eq!(report.standing(), Standing::Unverified, "{report}");
    let report = verify(&h, &cups());
    assert_eq!(report.standing(), Standing::Proved, "{report}");
    let dwell = report
        .find(CheckKind::Dwell, "mode `fill`")
        .unwrap_or_else(|| panic!("{report}"));
    assert_eq!(dwell.verdict, Verdict::ResolvedByBudget, "{dwell}");
    assert!(dwell.summary.contains("at most 4 steps"), "{dwell}");
    let v = report
        .find(CheckKind::Variant, "variant `cups_left`")
        .unwrap_or_else(|| panic!("{report}"));
    assert_eq!(v.verdict, Verdict::Pass, "{v}");
    // Without the update the variant is refuted, with the edge as witness.
    let h = build(&edit("update = \"cups_left := cups_left - 1\"\n", "")).unwrap();
    let report = verify(&h, &cups());
    let v = report
        .find(CheckKind::Variant, "variant `cups_left`")
        .unwrap_or_else(|| panic!("{report}"));
    assert_eq!(v.verdict, Verdict::Fail, "{v}");
    assert!(v.summary.contains("pour->fill"), "{v}");
}

#[test]
fn a_name_the_registry_does_not_bind_is_an_error_at_its_place() {
    let text = edit("flow = \"add_drop\"", "flow = \"add_drops\"");
    let (line, column) = place(&text, "add_drops");
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:{column}: flow: flow `add_drops` has no rust binding in the registry (it binds add_drop, pour_out)"
        )
    );
    let text = edit("name = \"next_cup\"", "name = \"next\"")
        .replace("reset = \"next_cup\"", "reset = \"next\"");
    let (line, column) = place(&text, "next\"\n\n[[variant]]");
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:{column}: reset: reset `next` has no rust binding in the registry (it binds next_cup)"
        )
    );
}

#[test]
fn a_binding_the_file_never_uses_is_an_error() {
    let file = BoundModel::from_toml_str(DISPENSER, "dispenser.toml").unwrap();
    let err = file
        .build(&registry().atom("EMPTY", |c: &Cup| c.drops == 0), mode)
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "dispenser.toml: bindings: the registry binds atom `EMPTY`, which the file never uses"
    );
    let err = file
        .build(&registry().atom("FULL", |_: &Cup| true), mode)
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "dispenser.toml: bindings: atom `FULL` is bound twice"
    );
}

#[test]
fn bad_guards_are_errors_at_the_offending_character() {
    let text = edit("guard = \"FULL\"", "guard = \"FULL & $\"");
    let (line, column) = place(&text, "$");
    assert_eq!(
        error(&text),
        format!("dispenser.toml:{line}:{column}: edge fill->pour: guard: unexpected character `$`")
    );
    let text = edit("guard = \"FULL\"", "guard = \"FULLER\"");
    let (line, column) = place(&text, "FULLER");
    assert_eq!(
        error(&text),
        format!("dispenser.toml:{line}:{column}: edge fill->pour: guard: unknown atom `FULLER`")
    );
    // Positions after a reference hold: the reference is masked, not cut.
    let text = edit(
        "guard = \"!g(pour,fill)\"",
        "guard = \"!g(pour, fill) & NOPE\"",
    );
    let (line, column) = place(&text, "NOPE");
    assert_eq!(
        error(&text),
        format!("dispenser.toml:{line}:{column}: edge pour->done: guard: unknown atom `NOPE`")
    );
    let text = edit("guard = \"!g(pour,fill)\"", "guard = \"!g(pour,pour)\"");
    let (line, column) = place(&text, "g(pour,pour)");
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:{column}: edge pour->done: guard: unknown edge `pour->pour` in g(..)"
        )
    );
    let text = edit("guard = \"MORE\"", "guard = \"MORE & g(pour,done)\"");
    assert!(
        error(&text).contains("guards refer to each other in a cycle"),
        "{}",
        error(&text)
    );
    // References that copy each other twice over are refused, not expanded.
    let mut text = String::from(
        "name = \"chain\"\ninitial = [\"m0\"]\nterminal = [\"end\"]\n[[mode]]\nid = \"end\"\n[[atom]]\nname = \"A\"\n",
    );
    for k in 0..20 {
        text.push_str(&format!("[[mode]]\nid = \"m{k}\"\nflow = \"f\"\n"));
        let guard = if k == 0 {
            "A".to_string()
        } else {
            format!("g(m{},end) & !g(m{},end)", k - 1, k - 1)
        };
        text.push_str(&format!(
            "[[edge]]\nsource = \"m{k}\"\ntarget = \"end\"\nguard = \"{guard}\"\n"
        ));
    }
    let err = BoundModel::from_toml_str(&text, "chain.toml")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("more than 10000 nodes"), "{err}");
    let text = edit("guard = \"!g(pour,fill)\"", "guard = \"!g(pour)\"");
    assert!(error(&text).contains("needs two modes"), "{}", error(&text));
}

#[test]
fn bad_expressions_are_errors_at_their_column() {
    let text = edit(
        "update = \"cups_left := cups_left - 1\"",
        "update = \"cups_left := cups - spoons\"",
    );
    let (line, column) = place(&text, "spoons");
    let err = error(&text);
    assert!(
        err.starts_with(&format!(
            "dispenser.toml:{line}:{column}: edge pour->fill: update: "
        )),
        "{err}"
    );
    assert!(err.contains("spoons"), "{err}");
    let text = edit("max = \"cups\"", "max = \"mugs\"");
    let (line, column) = place(&text, "mugs");
    assert!(
        error(&text).starts_with(&format!(
            "dispenser.toml:{line}:{column}: variable cups_left: max: "
        )),
        "{}",
        error(&text)
    );
    let text = edit(
        "dwell_budget = \"drops_per_cup + 1\"",
        "dwell_budget = \"drops_per_cup / 2\"",
    );
    assert!(
        error(&text)
            .contains("mode fill: dwell_budget: `drops_per_cup / 2` is 1.5, not a count of steps"),
        "{}",
        error(&text)
    );
}

#[test]
fn structural_mistakes_are_errors_at_their_place() {
    let text = edit("id = \"pour\"", "id = \"fill\"");
    let (line, column) = place(&text, "fill\"\nflow = \"pour_out\"");
    assert_eq!(
        error(&text),
        format!("dispenser.toml:{line}:{column}: mode: id: mode `fill` declared twice")
    );
    let text = edit("terminal = [\"done\"]", "terminal = []");
    let (line, column) = place(&text, "done\"\n");
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:{column}: mode done: a mode without a flow must be listed as terminal"
        )
    );
    let text = edit("target = \"done\"", "target = \"finished\"");
    let (line, column) = place(&text, "finished\"");
    assert_eq!(
        error(&text),
        format!("dispenser.toml:{line}:{column}: edge: unknown mode `finished`")
    );
    let text = edit("stay = \"false\"", "stay = \"false\"\nwait = 3");
    let (line, column) = place(&text, "wait");
    assert!(
        error(&text).starts_with(&format!(
            "dispenser.toml:{line}:{column}: unknown field `wait`"
        )),
        "{}",
        error(&text)
    );
    // What the builder would refuse is refused at its place in the file.
    let text = edit("initial = [\"fill\"]", "initial = []");
    let (line, column) = place(&text, "[]");
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:{column}: initial: no initial mode: a run starts in one of these"
        )
    );
    let text = edit(
        "source = \"pour\"\ntarget = \"done\"",
        "source = \"done\"\ntarget = \"pour\"",
    );
    let (line, column) = place(&text, "done\"\ntarget");
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:{column}: edge done->pour: leaves the terminal mode `done`: a run ends there"
        )
    );
    let text = edit("edges = [\"pour->fill\"]", "edges = []");
    let (line, column) = place(&text, "[]");
    assert_eq!(
        error(&text),
        format!("dispenser.toml:{line}:{column}: variant cups_left: edges: lists no edge")
    );
    let text = edit("max = \"cups\"", "max = \"cups - 3\"");
    let (line, column) = place(&text, "0\"\nmax");
    assert_eq!(
        error(&text),
        format!("dispenser.toml:{line}:{column}: variable cups_left: the bounds [0, -1] are empty")
    );
    let text = edit("initial = \"cups\"", "initial = \"cups + 1\"");
    let (line, column) = place(&text, "cups + 1");
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:{column}: variable cups_left: the initial value 3 is outside the bounds [0, 2]"
        )
    );
    let text = edit("max = \"cups\"", "max = \"cups / 4\"");
    assert!(
        error(&text).ends_with("variable cups_left: max: `cups / 4` is 0.5, not an integer"),
        "{}",
        error(&text)
    );
    // A budget with a measure would be a variant that is not checked.
    let text = format!(
        "{DISPENSER}\n[[budget]]\nname = \"pours\"\nedges = [\"pour->fill\"]\nmeasure = \"cups_left\"\n"
    );
    let line = text.lines().count();
    assert_eq!(
        error(&text),
        format!(
            "dispenser.toml:{line}:12: budget pours: a budget counts traversals: `measure` and `step` belong to a variant"
        )
    );
    let text = edit("measure = \"cups_left\"", "step = 2.0");
    assert!(
        error(&text).contains("variant cups_left: `step` needs a `measure` written in the file"),
        "{}",
        error(&text)
    );
    // A mode id the caller's type does not have.
    let file = BoundModel::from_toml_str(DISPENSER, "dispenser.toml").unwrap();
    let only_fill = |id: &str| (id == "fill").then_some(M::Fill);
    let err = file
        .build(&registry(), only_fill)
        .err()
        .unwrap()
        .to_string();
    let (line, column) = place(DISPENSER, "pour\"\nflow");
    assert_eq!(
        err,
        format!("dispenser.toml:{line}:{column}: mode: no mode of the automaton has the id `pour`")
    );
}
