//! The `guard_expr` target: random guards over a few atoms, whose verdicts
//! and executor choices are checked against brute force over every valuation.

use hybrid_robot::automaton::{
    Edge, EdgeId, Executor, Guard, HybridAutomaton, Limits, MAX_GUARD_DEPTH, Step, Termination,
    TraceLevel,
};
use hybrid_robot::verify::{
    self, Check, Concrete, Verdict, VerifyOptions, Witness, disjointness, exhaustiveness,
};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

/// Most atoms a [`GuardCase`] may use (`A0` … `A5`): brute force enumerates
/// `2^n` valuations.
pub const MAX_GUARD_ATOMS: usize = 6;

/// The input of the `guard_expr` target: one mode `0` whose edges `e{i}`
/// lead to terminal modes `i + 1` with these guards and priorities, a stay
/// condition, relations, and a state: bit `i` of `state` is atom `A{i}`.
#[derive(Clone, PartialEq)]
pub struct GuardCase {
    /// Number of atoms, `1..=`[`MAX_GUARD_ATOMS`].
    pub atoms: usize,
    /// The edges' guards and priorities.
    pub edges: Vec<(Guard, Option<i32>)>,
    /// The stay condition of mode `0`.
    pub stay: Guard,
    /// Declared relations.
    pub relations: Vec<Guard>,
    /// The state: a valuation of the atoms as bits.
    pub state: u8,
    /// States the verifier's concrete search draws (0: no search).
    pub search_cases: u32,
}

/// A guard as Rust code (`Guard::parse` of its text would do, but this
/// keeps the exact tree, e.g. `!!A`).
fn rust_guard(g: &Guard) -> String {
    match g {
        Guard::True => "Guard::True".into(),
        Guard::False => "Guard::False".into(),
        Guard::Atom(a) => format!("Guard::atom({a:?})"),
        Guard::Not(x) => format!("{}.not()", rust_guard(x)),
        Guard::And(a, b) => format!("{}.and({})", rust_guard(a), rust_guard(b)),
        Guard::Or(a, b) => format!("{}.or({})", rust_guard(a), rust_guard(b)),
        Guard::Diff(a, b) => format!("{}.minus({})", rust_guard(a), rust_guard(b)),
    }
}

impl fmt::Debug for GuardCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "GuardCase {{")?;
        writeln!(f, "    atoms: {},", self.atoms)?;
        writeln!(f, "    edges: vec![")?;
        for (g, p) in &self.edges {
            writeln!(f, "        ({}, {p:?}), // {g}", rust_guard(g))?;
        }
        writeln!(f, "    ],")?;
        writeln!(f, "    stay: {}, // {}", rust_guard(&self.stay), self.stay)?;
        writeln!(f, "    relations: vec![")?;
        for r in &self.relations {
            writeln!(f, "        {}, // {r}", rust_guard(r))?;
        }
        writeln!(f, "    ],")?;
        writeln!(f, "    state: {:#010b},", self.state)?;
        writeln!(f, "    search_cases: {},", self.search_cases)?;
        write!(f, "}}")
    }
}

/// What [`check_guards`] found, for statistics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GuardVerdicts {
    /// The verdict on disjointness.
    pub disjointness: Verdict,
    /// The verdict on exhaustiveness.
    pub exhaustiveness: Verdict,
    /// Whether the executor took an edge at the state (else it stayed,
    /// found no edge or found an overlap).
    pub took_edge: bool,
}

fn atom_name(i: usize) -> String {
    format!("A{i}")
}

/// Brute-force truth of `g` under the valuation `bits`; `None` when `g`
/// names an atom outside `A0..A{n-1}`.
fn eval_bits(g: &Guard, n: usize, bits: u32) -> Option<bool> {
    let mut ok = true;
    let v = g.eval(
        &mut |a| match a.strip_prefix('A').and_then(|i| i.parse::<usize>().ok()) {
            Some(i) if i < n && atom_name(i) == a => (bits >> i) & 1 == 1,
            _ => {
                ok = false;
                false
            }
        },
    );
    ok.then_some(v)
}

fn eval_assignment(g: &Guard, a: &BTreeMap<String, bool>) -> bool {
    g.eval(&mut |name| a.get(name).copied().unwrap_or(false))
}

/// Checks the symbolic verdicts of the verifier and the executor's choice
/// against brute-force evaluation over all `2^atoms` valuations:
///
/// - every guard prints and parses back to itself;
/// - `disjointness`: the verdict (pass, resolved by priority, fail where a
///   drawn state shows an overlap, else unverified) and one witness per
///   overlapping pair, as brute force finds them among the valuations the
///   relations allow; each witness's assignment lies in both guards, and a
///   state the concrete search found really does;
/// - `exhaustiveness`: not a pass exactly when some allowed valuation
///   enables no guard and falsifies the stay condition (a fail when a drawn
///   state shows it, else unverified); every witness is such a gap;
/// - each relation passes exactly when it holds in every valuation, and the
///   check of all relations together passes exactly when one valuation
///   satisfies them all;
/// - at `state`, the executor (monitor on) takes the one enabled edge of
///   highest priority, reports an overlap when two tie there, stays when none
///   is enabled and the stay condition holds, and stops otherwise; with the
///   monitor off it takes the first enabled edge in priority order.
///
/// Inputs outside the case's own limits (no atom, more than
/// [`MAX_GUARD_ATOMS`], an atom name outside `A0..`, nesting deeper than
/// [`MAX_GUARD_DEPTH`], no edge) are an `Err` naming the problem: the fuzz
/// mirror never produces them.
pub fn check_guards(case: &GuardCase) -> Result<GuardVerdicts, String> {
    let n = case.atoms;
    if n == 0 || n > MAX_GUARD_ATOMS {
        return Err(format!(
            "the case needs 1 to {MAX_GUARD_ATOMS} atoms, has {n}"
        ));
    }
    if case.edges.is_empty() {
        return Err("the case has no edge".into());
    }
    let all: Vec<&Guard> = case
        .edges
        .iter()
        .map(|(g, _)| g)
        .chain(std::iter::once(&case.stay))
        .chain(&case.relations)
        .collect();
    for g in &all {
        if g.depth() > MAX_GUARD_DEPTH {
            return Err(format!("a guard is nested {} deep", g.depth()));
        }
        if eval_bits(g, n, 0).is_none() {
            return Err(format!("guard `{g}` names an atom outside A0..A{}", n - 1));
        }
        let text = g.to_string();
        match Guard::parse(&text) {
            Ok(back) if &back == *g => {}
            Ok(back) => {
                return Err(format!(
                    "`{text}` parses back as {back:?}, printed from {g:?}"
                ));
            }
            Err(e) => return Err(format!("`{text}` (printed from {g:?}) does not parse: {e}")),
        }
    }
    // The model.
    let mut b = HybridAutomaton::<u8, u8>::builder("fuzz")
        .mode(0, |_: &mut u8| Step::Advanced { dt: 1.0 })
        .initial(0)
        .stay(0, case.stay.clone());
    for i in 0..n {
        b = b.atom(&atom_name(i), None, "bit i of the state", move |x: &u8| {
            (x >> i) & 1 == 1
        });
    }
    for (i, (g, p)) in case.edges.iter().enumerate() {
        let target = u8::try_from(i + 1).map_err(|_| "too many edges".to_string())?;
        b = b.terminal(target).edge(
            Edge::new(&format!("e{i}"), 0, target)
                .guard(g.clone())
                .priority(*p),
        );
    }
    for (i, r) in case.relations.iter().enumerate() {
        b = b.relation(&format!("r{i}"), r.clone());
    }
    let aut = b
        .build()
        .map_err(|e| format!("the model did not build: {e}"))?;
    let valuations = 0u32..(1 << n);
    let allowed = |v: u32| {
        case.relations
            .iter()
            .all(|r| eval_bits(r, n, v) == Some(true))
    };
    let holds = |g: &Guard, v: u32| eval_bits(g, n, v) == Some(true);
    let states = 1u8 << n;
    let mut opts = VerifyOptions::new();
    if case.search_cases > 0 {
        opts = opts.search(0u8..states, case.search_cases.min(1000));
    }

    // Disjointness.
    let check = disjointness(&aut, 0, &opts);
    let k = case.edges.len();
    let mut overlapping = 0;
    let mut must_fail = false;
    let mut pairs = BTreeSet::new();
    for i in 0..k {
        for j in i + 1..k {
            let (gi, gj) = (&case.edges[i].0, &case.edges[j].0);
            if valuations
                .clone()
                .any(|v| allowed(v) && holds(gi, v) && holds(gj, v))
            {
                overlapping += 1;
                must_fail |= case.edges[i].1 == case.edges[j].1;
                pairs.insert((format!("e{i}"), format!("e{j}")));
            }
        }
    }
    // An overlap not separated by priority fails only where a drawn state
    // shows it; a symbolic one alone leaves the check unverified.
    let shown = check.witnesses.iter().any(
        |w| matches!(w, Witness::Overlap { resolved_by_priority: false, at, .. } if at.realised()),
    );
    let expected = if overlapping == 0 {
        Verdict::Pass
    } else if must_fail && shown {
        Verdict::Fail
    } else if must_fail {
        Verdict::Unverified
    } else {
        Verdict::ResolvedByPriority
    };
    let explain = |c: &Check| format!("{c}\n{case:?}");
    if check.verdict != expected || check.witnesses.len() != overlapping {
        return Err(format!(
            "disjointness: verdict {} with {} witnesses, brute force {expected} with {overlapping} pairs: {}",
            check.verdict,
            check.witnesses.len(),
            explain(&check)
        ));
    }
    for w in &check.witnesses {
        let Witness::Overlap { edges, at, .. } = w else {
            return Err(format!("disjointness: not an overlap witness: {w}"));
        };
        let index = |l: &String| l.strip_prefix('e').and_then(|i| i.parse::<usize>().ok());
        let (Some(i), Some(j)) = (edges.first().and_then(index), edges.get(1).and_then(index))
        else {
            return Err(format!("disjointness: witness names edges {edges:?}"));
        };
        if !pairs.contains(&(format!("e{i}"), format!("e{j}"))) {
            return Err(format!(
                "disjointness: e{i} and e{j} do not overlap: {}",
                explain(&check)
            ));
        }
        let (gi, gj) = (&case.edges[i].0, &case.edges[j].0);
        if !(eval_assignment(gi, &at.assignment) && eval_assignment(gj, &at.assignment)) {
            return Err(format!(
                "disjointness: the witness assignment misses a guard: {w}"
            ));
        }
        realised_in(&at.concrete, &|x| {
            aut.eval_guard(gi, x) == Some(true) && aut.eval_guard(gj, x) == Some(true)
        })?;
    }

    // Exhaustiveness.
    let check = exhaustiveness(&aut, 0, &opts);
    let is_gap = |v: u32| !case.edges.iter().any(|(g, _)| holds(g, v)) && !holds(&case.stay, v);
    let gaps = valuations
        .clone()
        .filter(|&v| allowed(v) && is_gap(v))
        .count();
    let shown = check.witnesses.iter().any(|w| match w {
        Witness::Gap { at, .. } => at.realised(),
        _ => false,
    });
    let expected_gaps = match (gaps > 0, shown) {
        (false, _) => Verdict::Pass,
        (true, true) => Verdict::Fail,
        (true, false) => Verdict::Unverified,
    };
    if check.verdict != expected_gaps {
        return Err(format!(
            "exhaustiveness: verdict {}, brute force finds {gaps} gap valuations: {}",
            check.verdict,
            explain(&check)
        ));
    }
    // One witness per gap projected onto the mode's own atoms, up to the cap.
    let mode_mask: u32 = case
        .edges
        .iter()
        .map(|(g, _)| g)
        .chain(std::iter::once(&case.stay))
        .flat_map(|g| g.atoms())
        .filter_map(|a| a.strip_prefix('A').and_then(|i| i.parse::<u32>().ok()))
        .fold(0, |mask, i| mask | (1 << i));
    let projected: BTreeSet<u32> = valuations
        .clone()
        .filter(|&v| allowed(v) && is_gap(v))
        .map(|v| v & mode_mask)
        .collect();
    let cap = verify::VerifyConfig::default().max_witnesses;
    // One witness per case found (a case is a partial assignment all of
    // whose completions are gaps), up to the cap.
    if check.witnesses.len() > cap || check.witnesses.is_empty() != projected.is_empty() {
        return Err(format!(
            "exhaustiveness: {} witnesses, brute force finds {} gaps of the mode's atoms: {}",
            check.witnesses.len(),
            projected.len(),
            explain(&check)
        ));
    }
    for w in &check.witnesses {
        let Witness::Gap { at, .. } = w else {
            return Err(format!("exhaustiveness: not a gap witness: {w}"));
        };
        let a = &at.assignment;
        if case.edges.iter().any(|(g, _)| eval_assignment(g, a)) || eval_assignment(&case.stay, a) {
            return Err(format!("exhaustiveness: the witness is no gap: {w}"));
        }
        realised_in(&at.concrete, &|x| {
            case.edges
                .iter()
                .all(|(g, _)| aut.eval_guard(g, x) == Some(false))
                && aut.eval_guard(&case.stay, x) == Some(false)
        })?;
    }
    let disjoint_verdict = expected;
    let exhaustive_verdict = check.verdict;

    // Relations.
    let checks = verify::relations(&aut, &opts);
    let want = case.relations.len() + usize::from(!case.relations.is_empty());
    if checks.len() != want {
        return Err(format!(
            "relations: {} checks for {} relations",
            checks.len(),
            case.relations.len()
        ));
    }
    for (r, c) in case.relations.iter().zip(&checks) {
        let valid = valuations.clone().all(|v| holds(r, v));
        let ok = if valid {
            c.verdict == Verdict::Pass
        } else {
            matches!(c.verdict, Verdict::Fail | Verdict::Unverified)
        };
        if !ok {
            return Err(format!(
                "relation `{r}`: verdict {}, valid in every valuation: {valid}: {c}",
                c.verdict
            ));
        }
    }
    if let Some(c) = checks.get(case.relations.len()) {
        let satisfiable = valuations.clone().any(allowed);
        let want = if satisfiable {
            Verdict::Pass
        } else {
            Verdict::Fail
        };
        if c.verdict != want {
            return Err(format!(
                "all relations together: verdict {}, satisfiable: {satisfiable}: {c}",
                c.verdict
            ));
        }
    }

    // The executor at `state`.
    let x = case.state & (states - 1);
    let v = u32::from(x);
    let enabled: Vec<usize> = (0..k).filter(|&i| holds(&case.edges[i].0, v)).collect();
    let top = enabled.iter().map(|&i| case.edges[i].1).max();
    let tied: Vec<usize> = enabled
        .iter()
        .copied()
        .filter(|&i| Some(case.edges[i].1) == top)
        .collect();
    let budget = Limits {
        max_steps: 1,
        max_jumps: 1,
    };
    let run = Executor::new(&aut)
        .monitor(true)
        .limits(budget)
        .trace(TraceLevel::Off)
        .run(0, x, |_| ());
    let expected = match tied.as_slice() {
        [] if holds(&case.stay, v) => Termination::StepBudget,
        [] => Termination::NoEdgeEnabled { mode: 0 },
        [i] => Termination::Terminal((i + 1) as u8),
        several => Termination::Overlap {
            mode: 0,
            // Edge `e{i}` is the i-th declared.
            edges: several.iter().map(|&i| EdgeId::new(i)).collect(),
        },
    };
    if run.termination != expected {
        return Err(format!(
            "executor (monitor on) at state {x:#b}: {:?}, brute force: {expected:?}\n{case:?}",
            run.termination
        ));
    }
    let run = Executor::new(&aut)
        .monitor(false)
        .limits(budget)
        .trace(TraceLevel::Off)
        .run(0, x, |_| ());
    let first = tied.first().map(|i| Termination::Terminal((i + 1) as u8));
    let expected_off = first.unwrap_or(expected.clone());
    if run.termination != expected_off {
        return Err(format!(
            "executor (monitor off) at state {x:#b}: {:?}, brute force: {expected_off:?}\n{case:?}",
            run.termination
        ));
    }
    Ok(GuardVerdicts {
        disjointness: disjoint_verdict,
        exhaustiveness: exhaustive_verdict,
        took_edge: matches!(expected, Termination::Terminal(_)),
    })
}

/// A state the concrete search reports must satisfy `pred`.
fn realised_in(c: &Concrete, pred: &dyn Fn(&u8) -> bool) -> Result<(), String> {
    if let Concrete::Found { state } = c {
        let x: u8 = state
            .parse()
            .map_err(|_| format!("the search reports state `{state}`, which is no state"))?;
        if !pred(&x) {
            return Err(format!(
                "the search reports state {x:#b}, which does not realise the witness"
            ));
        }
    }
    Ok(())
}

/// Checks the guard parser on any text: it never panics, accepts nothing
/// nested deeper than [`MAX_GUARD_DEPTH`], and what it accepts prints back
/// to text that parses to the same guard. Returns whether the text parsed.
pub fn check_guard_text(text: &str) -> Result<bool, String> {
    let Ok(g) = Guard::parse(text) else {
        return Ok(false);
    };
    if g.depth() > MAX_GUARD_DEPTH + 1 {
        return Err(format!("{text:?} parsed to a guard {} deep", g.depth()));
    }
    let printed = g.to_string();
    match Guard::parse(&printed) {
        Ok(back) if back == g => Ok(true),
        Ok(back) => Err(format!(
            "{text:?} parsed to {g:?}, printed as {printed:?}, which parses to {back:?}"
        )),
        Err(e) => Err(format!(
            "{text:?} parsed to {g:?}, printed as {printed:?}, which does not parse: {e}"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a(i: usize) -> Guard {
        Guard::atom(&atom_name(i))
    }

    #[test]
    fn guard_cases_agree_with_brute_force() {
        // e0 and e1 overlap where A0 & A1; the state 0b11 enables both.
        let mut case = GuardCase {
            atoms: 2,
            edges: vec![(a(0), None), (a(1), None)],
            stay: Guard::False,
            relations: vec![],
            state: 0b11,
            search_cases: 16,
        };
        let v = check_guards(&case).unwrap();
        assert_eq!(v.disjointness, Verdict::Fail);
        assert_eq!(v.exhaustiveness, Verdict::Fail, "neither atom: a gap");
        assert!(!v.took_edge, "an overlap at 0b11");
        // A priority resolves it, the relation `!A0 | !A1` rules it out.
        case.edges[1].1 = Some(1);
        assert_eq!(
            check_guards(&case).unwrap().disjointness,
            Verdict::ResolvedByPriority
        );
        case.edges[1].1 = None;
        case.relations = vec![a(0).not().or(a(1).not())];
        case.state = 0b01;
        let v = check_guards(&case).unwrap();
        assert_eq!(v.disjointness, Verdict::Pass);
        assert!(v.took_edge);
        // Cases outside the limits are refused.
        let mut bad = case.clone();
        bad.atoms = 0;
        assert!(check_guards(&bad).is_err());
        let mut bad = case.clone();
        bad.stay = a(5);
        assert!(check_guards(&bad).is_err(), "A5 with 2 atoms");
        // The reproducer rebuilds the exact tree.
        let text = format!("{case:?}");
        assert!(
            text.contains("Guard::atom(\"A0\").not().or(Guard::atom(\"A1\").not())"),
            "{text}"
        );
    }

    #[test]
    fn guard_cases_from_the_shared_strategies_pass() {
        use hybrid_automaton_testkit::{atom_names, guard_expr};
        use proptest::prelude::*;
        use proptest::test_runner::TestRunner;
        let names = atom_names(4);
        let strategy = (
            proptest::collection::vec(
                (guard_expr(names.clone(), 3), proptest::option::of(0i32..2)),
                1..4,
            ),
            guard_expr(names.clone(), 2),
            proptest::collection::vec(guard_expr(names, 2), 0..2),
            any::<u8>(),
        );
        let mut runner = TestRunner::deterministic();
        runner
            .run(&strategy, |(edges, stay, relations, state)| {
                let case = GuardCase {
                    atoms: 4,
                    edges,
                    stay,
                    relations,
                    state,
                    search_cases: 0,
                };
                check_guards(&case).map_err(proptest::test_runner::TestCaseError::fail)?;
                Ok(())
            })
            .unwrap();
    }

    #[test]
    fn guard_texts_round_trip_or_are_refused() {
        assert_eq!(check_guard_text("A | B \\ C & !D"), Ok(true));
        assert_eq!(check_guard_text("(("), Ok(false));
        assert_eq!(check_guard_text(&"!".repeat(10_000)), Ok(false));
    }
}
