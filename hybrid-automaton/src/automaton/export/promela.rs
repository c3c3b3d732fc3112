//! The discrete skeleton as Promela, for the model checker spin: an
//! independent check of the verifier's termination verdicts.
//!
//! What is written, one process `skeleton`:
//! - one label per mode; a step of a mode picks the truth of its atoms
//!   nondeterministically among the assignments the declared relations
//!   allow (one `if` option per assignment of the atoms that are not
//!   defined over variables; atoms over variables are macros on them), then
//!   takes the first enabled edge in priority order (edges of equal
//!   priority nondeterministically), or stays when none is enabled and the
//!   stay condition holds; when neither, the process blocks: an invalid end
//!   state, as the executor's `NoEdgeEnabled`;
//! - the declared variables as `int`s with their initial values (chosen by
//!   `select` over an initial range), the declared updates (simultaneous,
//!   through temporaries) and an `assert` of the bounds after each;
//! - edge budgets and dwell budgets as counters; exhausting one jumps to
//!   the end of the process (a valid end state, like a terminal mode). A
//!   dwell budget of `N` steps is written as `min(N, dwell_cap)`: the
//!   variables do not change while a mode stays and its choices do not
//!   depend on how long it has stayed, so every cap of at least 1 reaches
//!   the same modes, variables and end states, with fewer states;
//! - `printf("MODE q")` on entering each mode, so that a trail replayed by
//!   `spin -t` names the modes of a cycle.
//!
//! Real-valued atoms are free booleans here (the reals are not modelled),
//! so the skeleton has at least the behaviours of the automaton. spin then
//! checks that every end state is a terminal mode or a budget stop (`pan`
//! without `-DNP`: no invalid end state, no assertion violation) and that
//! there is no cycle at all (`-DNP`, `pan -l`: no non-progress cycle, as no
//! state is marked progress).

use super::super::compiled::Expr;
use super::super::discrete::Dwell;
use super::super::model::{HybridAutomaton, Mode};
use crate::automaton::{Affine, Cmp};
use std::collections::BTreeSet;
use std::fmt::Write;

/// Settings of [`HybridAutomaton::to_promela`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PromelaOptions {
    /// Largest dwell budget written (see the module documentation).
    pub dwell_cap: u64,
    /// Most free atoms per mode (each mode's step has `2^n` options).
    pub max_atoms: usize,
}

impl Default for PromelaOptions {
    fn default() -> Self {
        PromelaOptions {
            dwell_cap: 2,
            max_atoms: 12,
        }
    }
}

/// Why a model cannot be written as Promela.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PromelaError {
    /// Promela has integers only.
    #[error("variable `{variable}` is real: Promela has integers only")]
    RealVariable {
        /// The variable.
        variable: String,
    },
    /// A coefficient or bound is not an integer.
    #[error("{place} has the non-integer number {value}: Promela has integers only")]
    NotInteger {
        /// Where.
        place: String,
        /// The number.
        value: String,
    },
    /// Too many atoms to enumerate a mode's choices.
    #[error("mode `{mode}` has {atoms} free atoms (limit {max})")]
    TooManyAtoms {
        /// The mode.
        mode: String,
        /// Its free atoms.
        atoms: usize,
        /// The limit.
        max: usize,
    },
}

fn int(v: f64, place: &str) -> Result<i64, PromelaError> {
    if v.fract() != 0.0 || !v.is_finite() || v.abs() > 1e15 {
        return Err(PromelaError::NotInteger {
            place: place.to_string(),
            value: v.to_string(),
        });
    }
    Ok(v as i64)
}

/// A Promela identifier for a name (letters, digits, `_`).
fn ident(prefix: &str, name: &str) -> String {
    let body: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("{prefix}{body}")
}

fn quote(s: &str) -> String {
    s.chars()
        .filter(|c| !c.is_control())
        .map(|c| match c {
            '"' => '\'',
            '\\' => '/',
            '%' => '#',
            c => c,
        })
        .collect()
}

impl<Q: Mode, X> HybridAutomaton<Q, X> {
    /// The discrete skeleton as a Promela model for spin (see
    /// the module `export::promela` for what is written); default settings.
    pub fn to_promela(&self) -> Result<String, PromelaError> {
        self.to_promela_with(PromelaOptions::default())
    }

    /// [`to_promela`](HybridAutomaton::to_promela) with settings.
    pub fn to_promela_with(&self, opts: PromelaOptions) -> Result<String, PromelaError> {
        let d = &self.discrete;
        let vars: Vec<String> = d.names.iter().map(|n| ident("v_", n)).collect();
        let affine = |a: &Affine, place: &str| -> Result<String, PromelaError> {
            let mut s = int(a.constant, place)?.to_string();
            for &(i, c) in &a.terms {
                write_term(&mut s, int(c, place)?, &vars[i]);
            }
            Ok(format!("({s})"))
        };
        let mut out = String::new();
        let w = &mut out;
        let _ = writeln!(
            w,
            "/* The discrete skeleton of `{}`, written by hybrid-automaton. */",
            quote(&self.name)
        );
        let _ = writeln!(
            w,
            "/* Atoms over variables are macros; the others are chosen per step. */"
        );
        if !self.relations.is_empty() {
            let rel: Vec<String> = self
                .relations
                .iter()
                .map(|r| format!("{} ({})", quote(&r.name), quote(&r.holds.to_string())))
                .collect();
            let _ = writeln!(w, "/* Assumed relations: {} */", rel.join("; "));
        }
        for (i, v) in d.vars.iter().enumerate() {
            if v.kind != super::super::discrete::VarKind::Int {
                return Err(PromelaError::RealVariable {
                    variable: v.name.clone(),
                });
            }
            let place = format!("variable `{}`", v.name);
            let init = if v.init[0] == v.init[1] {
                int(v.init[0], &place)?.to_string()
            } else {
                "0".to_string()
            };
            let _ = writeln!(w, "int {} = {init};", vars[i]);
        }
        for (i, _) in d.vars.iter().enumerate() {
            let _ = writeln!(w, "int t_{i};");
        }
        for (a, c) in &d.atoms {
            let name = ident("A_", &self.atoms[*a as usize].name);
            let place = format!("atom `{}`", self.atoms[*a as usize].name);
            let op = match c.cmp {
                Cmp::Le => "<=",
                Cmp::Lt => "<",
                Cmp::Ge => ">=",
                Cmp::Gt => ">",
                Cmp::Eq => "==",
            };
            let _ = writeln!(w, "#define {name} ({} {op} 0)", affine(&c.expr, &place)?);
        }
        for (b, rec) in self.budgets.iter().enumerate() {
            let _ = writeln!(
                w,
                "int used_{b} = 0; /* budget {}: at most {} */",
                quote(&rec.name),
                rec.max
            );
        }
        let _ = writeln!(w, "int dwell = 0;");
        let _ = writeln!(w);
        let _ = writeln!(w, "active proctype skeleton() {{");
        // Initial values over a range.
        for (i, v) in d.vars.iter().enumerate() {
            if v.init[0] != v.init[1] {
                let place = format!("variable `{}`", v.name);
                let _ = writeln!(
                    w,
                    "  select ({} : {} .. {});",
                    vars[i],
                    int(v.init[0], &place)?,
                    int(v.init[1], &place)?
                );
            }
        }
        let label = |n: usize| format!("m{n}");
        let initial: Vec<usize> = self
            .graph
            .node_indices()
            .filter(|&n| self.graph[n].initial)
            .map(|n| n.index())
            .collect();
        let _ = writeln!(w, "  if");
        for n in &initial {
            let _ = writeln!(w, "  :: goto {}", label(*n));
        }
        let _ = writeln!(w, "  fi;");
        for n in self.graph.node_indices() {
            let m = &self.graph[n];
            let q = m.name.clone();
            let _ = writeln!(w, "{}: /* mode {} */", label(n.index()), quote(&q));
            let _ = writeln!(w, "  printf(\"MODE {}\\n\");", quote(&q));
            if self.is_terminal(m.q) {
                let _ = writeln!(w, "  goto done;");
                continue;
            }
            // The free atoms of this mode (and of relations linked to it).
            let mut atoms = BTreeSet::new();
            for &e in &m.out {
                self.edge_rec(e).expr.atoms(&mut atoms);
            }
            m.stay_expr.atoms(&mut atoms);
            let rel_atoms = |r: usize| {
                let mut s = BTreeSet::new();
                self.relations[r].expr.atoms(&mut s);
                s
            };
            loop {
                let before = atoms.len();
                for r in 0..self.relations.len() {
                    let ra = rel_atoms(r);
                    if !ra.is_disjoint(&atoms) {
                        atoms.extend(ra);
                    }
                }
                if atoms.len() == before {
                    break;
                }
            }
            let rels: Vec<usize> = (0..self.relations.len())
                .filter(|&r| rel_atoms(r).is_subset(&atoms))
                .collect();
            let free: Vec<u32> = atoms
                .iter()
                .copied()
                .filter(|a| !d.atoms.contains_key(a))
                .collect();
            if free.len() > opts.max_atoms {
                return Err(PromelaError::TooManyAtoms {
                    mode: q,
                    atoms: free.len(),
                    max: opts.max_atoms,
                });
            }
            let dwell = match d.dwell[n.index()] {
                Dwell::Budget { max_steps } => Some(max_steps.min(opts.dwell_cap)),
                _ => None,
            };
            if dwell.is_some() {
                let _ = writeln!(w, "  dwell = dwell + 1;");
            }
            let _ = writeln!(w, "  if");
            for mask in 0u64..(1u64 << free.len()) {
                let value = |a: u32| -> Option<bool> {
                    free.iter()
                        .position(|&f| f == a)
                        .map(|p| (mask >> p) & 1 == 1)
                };
                let expr = |e: &Expr| self.promela_expr(e, &value);
                let rel: Vec<String> = rels
                    .iter()
                    .map(|&r| expr(&self.relations[r].expr))
                    .collect();
                let choice: Vec<String> = free
                    .iter()
                    .map(|&a| {
                        let n = &self.atoms[a as usize].name;
                        if value(a) == Some(true) {
                            n.clone()
                        } else {
                            format!("!{n}")
                        }
                    })
                    .collect();
                let cond = if rel.is_empty() {
                    "true".to_string()
                } else {
                    rel.join(" && ")
                };
                let _ = writeln!(w, "  :: ({cond}) -> /* {} */", quote(&choice.join(", ")));
                let _ = writeln!(w, "     if");
                let mut higher: Vec<String> = Vec::new();
                let mut level: Vec<String> = Vec::new();
                let mut level_p: Option<Option<i32>> = None;
                for &e in &m.out {
                    let rec = self.edge_rec(e);
                    if level_p != Some(rec.priority) {
                        higher.append(&mut level);
                        level_p = Some(rec.priority);
                    }
                    let g = expr(&rec.expr);
                    let mut parts = vec![g.clone()];
                    parts.extend(higher.iter().map(|h| format!("!({h})")));
                    let _ = writeln!(w, "     :: ({}) -> goto e{e}", parts.join(" && "));
                    level.push(g);
                }
                higher.append(&mut level);
                let mut none: Vec<String> = higher.iter().map(|h| format!("!({h})")).collect();
                none.push(expr(&m.stay_expr));
                match dwell {
                    Some(max) => {
                        let _ = writeln!(
                            w,
                            "     :: ({}) -> if :: (dwell >= {max}) -> goto stop_dwell_{} :: else -> goto {} fi",
                            none.join(" && "),
                            n.index(),
                            label(n.index())
                        );
                    }
                    None => {
                        let _ = writeln!(
                            w,
                            "     :: ({}) -> goto {}",
                            none.join(" && "),
                            label(n.index())
                        );
                    }
                }
                let _ = writeln!(w, "     fi");
            }
            let _ = writeln!(w, "  fi;");
            if dwell.is_some() {
                let _ = writeln!(
                    w,
                    "stop_dwell_{}: /* the step budget of {} */",
                    n.index(),
                    quote(&q)
                );
                let _ = writeln!(w, "  printf(\"BUDGET step budget of {}\\n\");", quote(&q));
                let _ = writeln!(w, "  goto done;");
            }
        }
        // The edges: budgets, then the simultaneous update, then its bounds.
        for e in self.graph.edge_indices() {
            let rec = &self.graph[e];
            let (_, t) = self.graph.edge_endpoints(e).expect("graph edge");
            let _ = writeln!(w, "e{}: /* edge {} */", e.index(), quote(&rec.label));
            let _ = writeln!(w, "  dwell = 0;");
            for &b in &rec.budgets {
                let max = self.budgets[b].max;
                let _ = writeln!(
                    w,
                    "  if :: (used_{b} >= {max}) -> printf(\"BUDGET {}\\n\"); goto done :: else -> used_{b} = used_{b} + 1 fi;",
                    quote(&self.budgets[b].name)
                );
            }
            let upd = &d.updates[e.index()];
            if !upd.is_empty() {
                let place = format!("update of edge `{}`", rec.label);
                let _ = write!(w, "  d_step {{ ");
                for (i, a) in upd {
                    let _ = write!(w, "t_{i} = {}; ", affine(a, &place)?);
                }
                for (i, _) in upd {
                    let _ = write!(w, "{} = t_{i}; ", vars[*i]);
                }
                for (i, _) in upd {
                    let _ = write!(w, "t_{i} = 0; ");
                }
                let _ = writeln!(w, "}}");
                for (i, _) in upd {
                    let v = &d.vars[*i];
                    let mut conds = Vec::new();
                    if v.lo.is_finite() {
                        conds.push(format!(
                            "{} >= {}",
                            vars[*i],
                            int(v.lo, &format!("bound of `{}`", v.name))?
                        ));
                    }
                    if v.hi.is_finite() {
                        conds.push(format!(
                            "{} <= {}",
                            vars[*i],
                            int(v.hi, &format!("bound of `{}`", v.name))?
                        ));
                    }
                    if !conds.is_empty() {
                        let _ = writeln!(w, "  assert({});", conds.join(" && "));
                    }
                }
            }
            let _ = writeln!(w, "  goto {};", label(t.index()));
        }
        let _ = writeln!(w, "done:");
        let _ = writeln!(w, "  skip");
        let _ = writeln!(w, "}}");
        Ok(out)
    }

    /// `e` as a Promela expression: free atoms by `value`, atoms over
    /// variables by their macros.
    fn promela_expr(&self, e: &Expr, value: &dyn Fn(u32) -> Option<bool>) -> String {
        match e {
            Expr::True => "true".into(),
            Expr::False => "false".into(),
            Expr::Atom(a) => match value(*a) {
                Some(true) => "true".into(),
                Some(false) => "false".into(),
                None => ident("A_", &self.atoms[*a as usize].name),
            },
            Expr::Not(x) => format!("!({})", self.promela_expr(x, value)),
            Expr::And(a, b) => format!(
                "({} && {})",
                self.promela_expr(a, value),
                self.promela_expr(b, value)
            ),
            Expr::Or(a, b) => format!(
                "({} || {})",
                self.promela_expr(a, value),
                self.promela_expr(b, value)
            ),
            Expr::Diff(a, b) => format!(
                "({} && !({}))",
                self.promela_expr(a, value),
                self.promela_expr(b, value)
            ),
        }
    }
}

fn write_term(s: &mut String, c: i64, var: &str) {
    match c {
        1 => {
            let _ = write!(s, " + {var}");
        }
        -1 => {
            let _ = write!(s, " - {var}");
        }
        c if c < 0 => {
            let _ = write!(s, " - {} * {var}", -c);
        }
        c => {
            let _ = write!(s, " + {c} * {var}");
        }
    }
}
