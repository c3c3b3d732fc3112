//! The termination statement amended with what the time checks showed.

use crate::automaton::{Mode, ModeId};
use crate::verify::termination::End;
use crate::verify::{Check, CheckKind, Subject, Verdict};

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
    typed: &[End],
    checks: &[Check],
) {
    use crate::automaton::Ending;
    let mut kept: Vec<End> = Vec::new();
    let mut deadlocked = Vec::new();
    let declared = |m: ModeId| aut.mode_at(m).is_some_and(|q| aut.stop_is_ending(q));
    for &end in typed {
        let End::Stop(m) = end else {
            kept.push(end);
            continue;
        };
        let check = checks
            .iter()
            .find(|c| c.kind == CheckKind::Deadlock && c.about == Subject::Mode(m));
        if declared(m) {
            kept.push(End::DeclaredStop(m));
        } else if !check.is_some_and(|c| c.verdict == Verdict::Pass) {
            if check.is_some_and(|c| c.verdict.is_failed()) {
                deadlocked.push(aut.mode_at(m).map_or_else(String::new, |q| aut.name_of(q)));
            }
            kept.push(end);
        }
    }
    for q in aut.modes().filter(|&m| aut.stop_is_ending(m)) {
        if let Some(m) = aut.mode_id(q)
            && !kept.contains(&End::DeclaredStop(m))
        {
            kept.push(End::DeclaredStop(m));
        }
    }
    let ends: Vec<String> = kept.iter().map(|e| e.text(aut)).collect();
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
