//! Exports of the graph: DOT, Mermaid and JSON, with
//! guard and reset labels on the edges; and the discrete skeleton as
//! Promela for the model checker spin ([`promela`]).

mod promela;

pub use promela::{PromelaError, PromelaOptions};

use super::atom::AtomKind;
use super::model::{HybridAutomaton, Mode};
use serde_json::{Value, json};
use std::fmt::Write;

/// The text of an edge label: `label: guard / reset` (the reset is left out
/// when it is the identity).
fn edge_text(label: &str, guard: &str, reset: &str) -> String {
    if reset == "id" {
        format!("{label}: {guard}")
    } else {
        format!("{label}: {guard} / {reset}")
    }
}

fn dot_quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn mermaid_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '"' => out.push_str("#quot;"),
            '#' => out.push_str("#35;"),
            ';' => out.push_str("#59;"),
            '\n' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

impl<Q: Mode, X> HybridAutomaton<Q, X> {
    /// Graphviz DOT: initial modes marked by an arrow from a point, terminal
    /// modes as double circles, edges labelled `label: guard / reset`.
    pub fn to_dot(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "digraph {} {{", dot_quote(&self.name));
        let _ = writeln!(s, "  rankdir=LR;");
        let _ = writeln!(s, "  node [shape=circle];");
        for (i, m) in self.graph.node_weights().enumerate() {
            let shape = if self.is_terminal(m.q) {
                ", shape=doublecircle"
            } else {
                ""
            };
            let _ = writeln!(s, "  m{i} [label={}{shape}];", dot_quote(&m.name));
            if m.initial {
                let _ = writeln!(s, "  start{i} [shape=point, label=\"\"];");
                let _ = writeln!(s, "  start{i} -> m{i};");
            }
        }
        for e in self.graph.edge_indices() {
            let (a, b) = self
                .graph
                .edge_endpoints(e)
                .expect("edge indices come from the graph");
            let rec = &self.graph[e];
            let text = edge_text(&rec.label, &rec.guard.to_string(), rec.reset.name());
            let _ = writeln!(
                s,
                "  m{} -> m{} [label={}];",
                a.index(),
                b.index(),
                dot_quote(&text)
            );
        }
        s.push_str("}\n");
        s
    }

    /// A Mermaid `stateDiagram-v2`: `[*] -->` the initial modes, terminal
    /// modes `--> [*]`, edges labelled `label: guard / reset`.
    pub fn to_mermaid(&self) -> String {
        let mut s = String::from("stateDiagram-v2\n");
        for (i, m) in self.graph.node_weights().enumerate() {
            let _ = writeln!(s, "  state \"{}\" as m{i}", mermaid_text(&m.name));
        }
        for (i, m) in self.graph.node_weights().enumerate() {
            if m.initial {
                let _ = writeln!(s, "  [*] --> m{i}");
            }
            if self.is_terminal(m.q) {
                let _ = writeln!(s, "  m{i} --> [*]");
            }
        }
        for e in self.graph.edge_indices() {
            let (a, b) = self
                .graph
                .edge_endpoints(e)
                .expect("edge indices come from the graph");
            let rec = &self.graph[e];
            let text = edge_text(&rec.label, &rec.guard.to_string(), rec.reset.name());
            let _ = writeln!(
                s,
                "  m{} --> m{} : {}",
                a.index(),
                b.index(),
                mermaid_text(&text)
            );
        }
        s
    }

    /// The structure as JSON: modes (with flow kind, initial, terminal, stay
    /// condition), atoms (with reference and meaning, and the constraint of
    /// linear ones), edges, relations, variants and budgets. Modes are named
    /// by the names the automaton gives them.
    pub fn to_json(&self) -> Value {
        let modes: Vec<Value> = self
            .graph
            .node_weights()
            .map(|m| {
                json!({
                    "name": m.name,
                    "initial": m.initial,
                    "terminal": self.is_terminal(m.q),
                    "flow": m.flow_kind(),
                    "stay": m.stay.to_string(),
                    "dwell": self.dwell(m.q),
                })
            })
            .collect();
        let atoms: Vec<Value> = self
            .atoms()
            .map(|a| {
                let mut v = json!({
                    "name": a.name,
                    "reference": a.reference,
                    "meaning": a.meaning,
                    "kind": match a.kind { AtomKind::Opaque => "opaque", AtomKind::Linear(_) => "linear" },
                });
                if let AtomKind::Linear(c) = a.kind {
                    v["constraint"] = json!(c);
                }
                v
            })
            .collect();
        let edges: Vec<Value> = self
            .edges()
            .map(|e| {
                json!({
                    "id": e.id.index(),
                    "label": e.label,
                    "source": self.name_of(e.source),
                    "target": self.name_of(e.target),
                    "guard": e.guard.to_string(),
                    "reset": e.reset,
                    "priority": e.priority,
                    "update": self.update_text(e.label),
                })
            })
            .collect();
        let relations: Vec<Value> = self
            .relations()
            .map(|(n, g)| json!({"name": n, "holds": g.to_string()}))
            .collect();
        let variants: Vec<Value> = self
            .variants()
            .map(|(n, e)| json!({"name": n, "edges": e}))
            .collect();
        let budgets: Vec<Value> = self
            .budgets()
            .map(|(n, e, max)| json!({"name": n, "edges": e, "max_traversals": max}))
            .collect();
        let variables: Vec<Value> = self
            .vars()
            .map(|v| {
                json!({
                    "name": v.name,
                    "kind": v.kind,
                    "bounds": v.bounds,
                    "initial": v.initial,
                    "meaning": v.meaning,
                })
            })
            .collect();
        json!({
            "name": self.name,
            "variables": variables,
            "modes": modes,
            "atoms": atoms,
            "edges": edges,
            "relations": relations,
            "variants": variants,
            "budgets": budgets,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Edge, Guard, HybridAutomaton, Reset, Step};

    fn model() -> HybridAutomaton<&'static str, f64> {
        HybridAutomaton::builder("two \"modes\"")
            .mode("a", |_: &mut f64| Step::Advanced { dt: 1.0 })
            .terminal("b")
            .initial("a")
            .atom("P", Some("eq. 2"), "p holds", |x: &f64| *x > 0.0)
            .atom("R", None, "r holds", |x: &f64| *x > 1.0)
            .edge(
                Edge::new("go", "a", "b")
                    .guard(Guard::parse("P \\ R").unwrap())
                    .reset(Reset::new("x := 0", |x: &mut f64| *x = 0.0))
                    .priority(2),
            )
            .edge(Edge::new("loop", "a", "a").guard(Guard::atom("R")))
            .build()
            .unwrap()
    }

    #[test]
    fn dot_has_labels_and_escapes() {
        let d = model().to_dot();
        assert!(d.starts_with("digraph \"two \\\"modes\\\"\" {"), "{d}");
        assert!(
            d.contains("m0 -> m1 [label=\"go: P \\\\ R / x := 0\"];"),
            "{d}"
        );
        assert!(d.contains("m0 -> m0 [label=\"loop: R\"];"), "{d}");
        assert!(d.contains("shape=doublecircle"));
        assert!(d.contains("start0 -> m0;"));
    }

    #[test]
    fn mermaid_has_labels() {
        let m = model().to_mermaid();
        assert!(m.starts_with("stateDiagram-v2\n"));
        assert!(m.contains("[*] --> m0"));
        assert!(m.contains("m1 --> [*]"));
        assert!(m.contains("m0 --> m1 : go: P \\ R / x := 0"), "{m}");
    }

    #[test]
    fn json_lists_the_structure() {
        let j = model().to_json();
        assert_eq!(j["edges"][0]["guard"], "P \\ R");
        assert_eq!(j["edges"][0]["reset"], "x := 0");
        assert_eq!(j["edges"][0]["priority"], 2);
        assert_eq!(j["modes"][1]["terminal"], true);
        assert_eq!(j["modes"][0]["flow"]["kind"], "discrete");
        assert_eq!(j["atoms"][0]["reference"], "eq. 2");
    }
}
