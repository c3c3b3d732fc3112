//! The termination statement amended with what the time checks showed.

use crate::automaton::Mode;
use crate::verify::{Check, CheckKind, Verdict};

fn list_or(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// The termination statement with what the time checks showed: a stop with
/// no edge enabled is listed only where it is declared an ending or not
/// excluded, and a horizon ends every run only when time diverges.
pub(crate) fn amend_statement<Q: Mode, X>(
    aut: &crate::automaton::HybridAutomaton<Q, X>,
    report: &mut crate::verify::TerminationReport,
    checks: &[Check],
) {
    use crate::automaton::Ending;
    let old = report.ends.clone();
    let mut ends = Vec::new();
    let mut deadlocked = Vec::new();
    for end in &old {
        let stop = end
            .strip_prefix("a stop in ")
            .and_then(|r| r.strip_suffix(" with no edge enabled"));
        let Some(q) = stop else {
            ends.push(end.clone());
            continue;
        };
        let declared = aut
            .modes()
            .any(|m| aut.mode_name(m) == Some(q) && aut.stop_is_ending(m));
        let subject = format!("mode `{q}`");
        let check = checks
            .iter()
            .find(|c| c.kind == CheckKind::Deadlock && c.subject == subject);
        if declared {
            ends.push(format!("a declared stop in {q}"));
        } else if !check.is_some_and(|c| c.verdict == Verdict::Pass) {
            if check.is_some_and(|c| c.verdict.is_failed()) {
                deadlocked.push(q.to_string());
            }
            ends.push(end.clone());
        }
    }
    for q in aut.modes().filter(|&m| aut.stop_is_ending(m)) {
        let t = format!("a declared stop in {q}", q = aut.name_of(q));
        if !ends.contains(&t) {
            ends.push(t);
        }
    }
    let progress = checks.iter().find(|c| c.kind == CheckKind::TimeProgress);
    let diverges = progress.is_some_and(|c| c.verdict.is_proved());
    if let Some(rest) = report
        .statement
        .find("; if they hold, every run ends in ")
        .map(|i| report.statement[..i].to_string())
    {
        report.statement = format!("{rest}; if they hold, every run ends in {}", list_or(&ends));
    } else if report.verdict == Verdict::Pass {
        report.statement = match aut.ending() {
            Ending::Horizon { time } if diverges => {
                let mut all = ends.clone();
                all.push(format!("the horizon t = {time}"));
                format!("every run ends in {}", list_or(&all))
            }
            Ending::Horizon { time } => {
                report.verdict = Verdict::Unverified;
                let why = progress.map(|c| c.summary.clone()).unwrap_or_default();
                if ends.is_empty() {
                    format!(
                        "a run ends at the horizon t = {time} only if time gets there, which is not shown ({why})"
                    )
                } else {
                    format!(
                        "a run ends in {}, or at the horizon t = {time} only if time gets there, which is not shown ({why})",
                        list_or(&ends)
                    )
                }
            }
            Ending::Forever if ends.is_empty() => "no run ends: the model runs forever".to_string(),
            Ending::Forever => format!(
                "a run ends in {}, or never (the model runs forever)",
                list_or(&ends)
            ),
            Ending::Terminal if ends.is_empty() => {
                if aut
                    .modes()
                    .any(|m| aut.mode_rec(m).is_some_and(|r| r.initial))
                {
                    report.verdict = Verdict::Unverified;
                    "no end of a run is shown: no terminal mode, budget or stop can be reached"
                        .to_string()
                } else {
                    "no run can start: no mode is initial".to_string()
                }
            }
            Ending::Terminal => format!("every run ends in {}", list_or(&ends)),
        };
    }
    if !deadlocked.is_empty() && report.verdict != Verdict::Fail {
        report.verdict = Verdict::Fail;
        report.statement = format!(
            "a run can stop in {} with no edge enabled, which the model does not declare an ending (deadlock); {}",
            list_or(&deadlocked),
            report.statement
        );
    }
    report.ends = ends;
}
