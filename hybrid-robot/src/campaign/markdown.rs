//! A campaign report as Markdown tables (`campaign --markdown`): what the
//! README shows, with no wall time, so that the same seed prints the same
//! text on any machine.

use super::compare::PairTotals;
use super::report::CampaignReport;
use super::tally::ControllerTotals;
use std::fmt::Write as _;

fn count(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn pct(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{:.1} %", 100.0 * v))
}

fn times(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.2}x"))
}

fn ratio(t: &PairTotals, key: &str) -> String {
    t.ratio.get(key).map_or("-".into(), |v| format!("{v:.3}"))
}

/// `q5 n, q6 n, budget_bends n, ...`: how the runs ended.
fn ended(t: &ControllerTotals) -> String {
    let parts: Vec<String> = t
        .ended
        .iter()
        .map(|(k, v)| format!("{k} {}", count(*v)))
        .collect();
    parts.join(", ")
}

impl CampaignReport {
    /// The report as Markdown: a table per controller and kind of path, and
    /// a table of the comparisons between controllers.
    pub fn markdown(&self) -> String {
        let h = &self.header;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "| kind | controller | paths | success | ended | control periods | path bound | / path bound | below path bound | over cap | / reference | probe moves | bends |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        let mut rows: Vec<(String, &super::tally::PerController)> = self
            .by_kind
            .iter()
            .map(|(k, per)| (k.name().replace('_', "-"), per))
            .collect();
        rows.push(("all".into(), &self.controllers));
        for (kind, per) in rows {
            for mode in &h.controllers {
                let Some(t) = per.get(mode) else { continue };
                let success = if t.feasible_paths == 0 {
                    "-".to_string()
                } else {
                    format!(
                        "{} ({} of {})",
                        pct(t.success_rate),
                        count(t.succeeded),
                        count(t.feasible_paths)
                    )
                };
                let _ = writeln!(
                    s,
                    "| {kind} | {mode} | {} | {success} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    count(t.paths),
                    ended(t),
                    count(t.control_periods),
                    count(t.path_bound),
                    times(t.control_periods_over_path_bound),
                    count(t.runs_below_path_bound),
                    count(t.runs_exceeding_cap),
                    times(t.control_periods_over_reference),
                    count(t.probe_moves),
                    count(t.bends),
                );
            }
        }
        if !self.pairs.is_empty() {
            let kinds: Vec<String> = h.kinds.iter().map(|k| k.name().replace('_', "-")).collect();
            let _ = writeln!(s);
            let mut head = String::from("| ratio | paths, both as predicted | control periods |");
            let mut rule = String::from("|---|---|---|");
            for k in &kinds {
                let _ = write!(head, " periods, {k} |");
                rule.push_str("---|");
            }
            head.push_str(" probe moves | bends |");
            rule.push_str("---|---|");
            let _ = writeln!(s, "{head}");
            let _ = writeln!(s, "{rule}");
            for (key, p) in &self.pairs {
                let mut row = format!(
                    "| {key} | {} | {} |",
                    count(p.all.paths),
                    ratio(&p.all, "control_periods")
                );
                for k in &h.kinds {
                    let cell = p
                        .by_kind
                        .get(k)
                        .map_or("-".into(), |t| ratio(t, "control_periods"));
                    let _ = write!(row, " {cell} |");
                }
                let _ = write!(
                    row,
                    " {} | {} |",
                    ratio(&p.all, "probe_moves"),
                    ratio(&p.all, "bends")
                );
                let _ = writeln!(s, "{row}");
            }
        }
        let never = if self.edges_never_taken.is_empty() {
            "none".to_string()
        } else {
            self.edges_never_taken.join(", ")
        };
        let unexpected: Vec<String> = h
            .controllers
            .iter()
            .map(|m| {
                let n = self
                    .unexpected
                    .iter()
                    .filter(|u| u.controller == *m)
                    .count();
                format!("{m} {n}")
            })
            .collect();
        let booked: Vec<String> = h
            .controllers
            .iter()
            .filter_map(|m| {
                self.controllers
                    .get(m)
                    .map(|t| format!("{m} {}", count(t.consistency.runs_below_bound)))
            })
            .collect();
        let uncertified: u64 = h
            .controllers
            .first()
            .and_then(|m| self.controllers.get(m))
            .map_or(0, |t| t.paths_without_length_certificate);
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "Runs that ended other than as their kind predicts: {}; edges of Fig. 3 never taken: {never}.",
            unexpected.join(", ")
        );
        let _ = writeln!(
            s,
            "Path bound: step cap {} mm, balls of {} mm; paths whose bound rests on the leg count alone (no length certificate): {}. Consistency, runs below the counts booked from their own motion: {}.",
            h.path_bound_step_mm,
            h.r_th_mm,
            count(uncertified),
            booked.join(", ")
        );
        s
    }
}
