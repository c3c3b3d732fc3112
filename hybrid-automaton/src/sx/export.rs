//! Export to SX: a system as one base component (XML, version 0.2) and
//! its analysis as a `.cfg`, written so that importing them gives the same
//! system and problem back (the expressions print with the fewest
//! parentheses that parse back to the same trees).

use crate::automaton::{Cmp, LinearConstraint};
use crate::system::{self, System};
use crate::system::{Problem, Region};
use std::collections::BTreeSet;
use std::fmt::Write;

/// `s` with the five XML special characters escaped.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Why a system has no SX form.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// A mode is a discrete-time map, which SpaceEx's format cannot say.
    #[error("mode `{mode}` is a discrete-time map (`map`): SpaceEx's format has flows only")]
    DiscreteTime {
        /// The mode.
        mode: String,
    },
}

impl System {
    /// The system as SX XML: one base component with its variables, the
    /// labels of its edges, a location per mode (invariant, flow) and a
    /// transition per edge (label, guard, assignment, `asap`, priority).
    pub fn to_sx_xml(&self) -> Result<String, ExportError> {
        let mut s = String::new();
        let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            s,
            r#"<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">"#
        );
        let _ = writeln!(s, r#"  <component id="{}">"#, escape(&self.name));
        for v in &self.variables {
            let _ = writeln!(
                s,
                r#"    <param name="{}" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />"#,
                escape(v)
            );
        }
        let labels: BTreeSet<&str> = self
            .edges
            .iter()
            .filter_map(|e| e.label.as_deref())
            .collect();
        for l in labels {
            let _ = writeln!(
                s,
                r#"    <param name="{}" type="label" local="false" />"#,
                escape(l)
            );
        }
        for (k, m) in self.modes.iter().enumerate() {
            let _ = writeln!(
                s,
                r#"    <location id="{}" name="{}">"#,
                k + 1,
                escape(&m.name)
            );
            let inv = m.invariant.to_string();
            if inv != "true" {
                let _ = writeln!(s, "      <invariant>{}</invariant>", escape(&inv));
            }
            let flow = match &m.flow {
                system::Flow::Urgent => "false".to_string(),
                // A free input has no flow, as in the file it came from.
                system::Flow::Ode(rates) => rates
                    .iter()
                    .zip(&self.variables)
                    .enumerate()
                    .filter(|(i, _)| !m.inputs.contains(i))
                    .map(|(_, (r, v))| format!("{v}' == {r}"))
                    .collect::<Vec<_>>()
                    .join(" & "),
                system::Flow::Map { .. } => {
                    return Err(ExportError::DiscreteTime {
                        mode: m.name.clone(),
                    });
                }
            };
            if !flow.is_empty() {
                let _ = writeln!(s, "      <flow>{}</flow>", escape(&flow));
            }
            let _ = writeln!(s, "    </location>");
        }
        for e in &self.edges {
            let mut attrs = String::new();
            if e.asap {
                attrs.push_str(r#" asap="true""#);
            }
            if let Some(p) = e.priority {
                let _ = write!(attrs, r#" priority="{p}""#);
            }
            let _ = writeln!(
                s,
                r#"    <transition source="{}" target="{}"{attrs}>"#,
                e.source + 1,
                e.target + 1
            );
            if let Some(l) = &e.label {
                let _ = writeln!(s, "      <label>{}</label>", escape(l));
            }
            let guard = e.guard.to_string();
            if guard != "true" {
                let _ = writeln!(s, "      <guard>{}</guard>", escape(&guard));
            }
            if !(e.reset.is_empty() && e.ranges.is_empty()) {
                let a = e
                    .reset
                    .iter()
                    .map(|(i, v)| format!("{} := {v}", self.variables[*i]))
                    .chain(e.ranges.iter().map(|(i, lo, hi)| {
                        let v = &self.variables[*i];
                        format!("{v}' >= {lo} & {v}' <= {hi}")
                    }))
                    .collect::<Vec<_>>()
                    .join(" & ");
                let _ = writeln!(s, "      <assignment>{}</assignment>", escape(&a));
            }
            let _ = writeln!(s, "    </transition>");
        }
        let _ = writeln!(s, "  </component>");
        let _ = writeln!(s, "</sspaceex>");
        Ok(s)
    }
}

/// `a·x cmp b` over `vars` as text (`2*x + -1*v <= 3`).
fn constraint_text(c: &LinearConstraint, vars: &[String]) -> String {
    let terms: Vec<String> =
        c.a.iter()
            .zip(vars)
            .filter(|(a, _)| **a != 0.0)
            .map(|(a, v)| format!("{a}*{v}"))
            .collect();
    let cmp = match c.cmp {
        Cmp::Le => "<=",
        Cmp::Lt => "<",
        Cmp::Ge => ">=",
        Cmp::Gt => ">",
        Cmp::Eq => "==",
    };
    format!("{} {cmp} {}", terms.join(" + "), c.b)
}

/// A union of regions as `.cfg` text: one disjunct per region and mode
/// (none for a region of every mode), location terms by the system's name.
fn regions_text(regions: &[Region], system: &System) -> String {
    let mut disjuncts = Vec::new();
    for r in regions {
        let constraints: Vec<String> = r
            .constraints
            .iter()
            .map(|c| constraint_text(c, &system.variables))
            .collect();
        let every = r.modes.len() == system.modes.len();
        let modes: Vec<Option<usize>> = if every {
            vec![None]
        } else {
            r.modes.iter().map(|&m| Some(m)).collect()
        };
        for m in modes {
            let mut terms = Vec::new();
            if let Some(m) = m {
                terms.push(format!("loc({}) == {}", system.name, system.modes[m].name));
            }
            terms.extend(constraints.iter().cloned());
            if terms.is_empty() {
                terms.push("true".to_string());
            }
            disjuncts.push(terms.join(" & "));
        }
    }
    disjuncts.join(" | ")
}

impl Problem {
    /// The problem as a `.cfg` for the exported `system`.
    pub fn to_sx_cfg(&self, system: &System) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# written by hybrid-robot");
        let _ = writeln!(s, "system = \"{}\"", system.name);
        let every = self.initial.len() == 1
            && self.initial[0].constraints.is_empty()
            && self.initial[0].modes.len() == system.modes.len();
        if !every {
            let _ = writeln!(s, "initially = \"{}\"", regions_text(&self.initial, system));
        }
        if !self.forbidden.is_empty() {
            let _ = writeln!(
                s,
                "forbidden = \"{}\"",
                regions_text(&self.forbidden, system)
            );
        }
        if let Some(t) = self.time_horizon {
            let _ = writeln!(s, "time-horizon = {t}");
        }
        if let Some(t) = self.sampling_time {
            let _ = writeln!(s, "sampling-time = {t}");
        }
        if let Some(n) = self.iter_max {
            let _ = writeln!(s, "iter-max = {n}");
        }
        let outs: Vec<&str> = self
            .output_variables
            .iter()
            .map(|&i| system.variables[i].as_str())
            .collect();
        let _ = writeln!(s, "output-variables = \"{}\"", outs.join(", "));
        s
    }
}
