//! `[[mode]]` and `[[edge]]`: the modes with their invariants and flows
//! (or maps), and the edges with their guards, resets and updates.

use super::raw::RawFile;
use super::{ModeOf, ModelFileError, Scope, is_identifier};
use crate::expr::{Expr, ExprKind};
use crate::system;
use crate::toml_file::Reader;

/// The modes, the terminal ones and the ones whose stop is an ending, by
/// index.
type Modes = (Vec<system::Mode>, Vec<usize>, Vec<usize>);

impl Reader<'_> {
    /// The modes of the file.
    pub(super) fn modes(&self, raw: &RawFile, scope: &Scope) -> Result<Modes, ModelFileError> {
        // Modes.
        let mut modes: Vec<system::Mode> = Vec::new();
        let mut terminal = Vec::new();
        let mut stop_endings = Vec::new();
        for m in &raw.modes {
            let name = m.name.get_ref();
            let f = format!("mode {name}");
            if !is_identifier(name) {
                return Err(self.error(m.name.span().start, &f, "a mode name is a name".into()));
            }
            if modes.iter().any(|o| &o.name == name) {
                return Err(self.error(
                    m.name.span().start,
                    &f,
                    format!("duplicate mode `{name}`"),
                ));
            }
            let invariant = match &m.invariant {
                Some(s) => self.condition(s, &format!("{f}: invariant"), scope)?,
                None => Expr::new(ExprKind::Bool(true)),
            };
            let flow = match (&m.flow, &m.map) {
                (Some(_), Some(map)) => {
                    return Err(self.error(
                        map.span().start,
                        &format!("{f}: map"),
                        "a mode has a `flow` (an ODE) or a `map` (a step), not both".into(),
                    ));
                }
                (Some(list), None) => {
                    if let Some(p) = &m.period {
                        return Err(self.error(
                            p.span().start,
                            &format!("{f}: period"),
                            "`period` is the time of a `map`'s step; an ODE's RK4 step is `[model] step`".into(),
                        ));
                    }
                    system::Flow::Ode(self.flow(list, &format!("{f}: flow"), scope)?)
                }
                (None, Some(list)) => {
                    let field = format!("{f}: map");
                    let mut rows: Vec<Expr> =
                        scope.variables.iter().map(|v| Expr::name(v)).collect();
                    for (i, e) in self.reset(list.get_ref(), &field, scope, false)? {
                        rows[i] = e;
                    }
                    let period = match (&m.period, &raw.model.step) {
                        (Some(p), _) | (None, Some(p)) => p,
                        (None, None) => {
                            return Err(self.error(
                                list.span().start,
                                &field,
                                "a map needs `period = T` (the time one step takes)".into(),
                            ));
                        }
                    };
                    if !(period.get_ref().is_finite() && *period.get_ref() > 0.0) {
                        return Err(self.error(
                            period.span().start,
                            &format!("{f}: period"),
                            format!("{} is not a positive number", period.get_ref()),
                        ));
                    }
                    system::Flow::Map {
                        rows,
                        period: *period.get_ref(),
                    }
                }
                (None, None) if m.terminal => system::Flow::Urgent,
                (None, None) => {
                    return Err(self.error(
                        m.name.span().start,
                        &f,
                        "a mode that is not terminal needs a `flow` or a `map`".into(),
                    ));
                }
            };
            if m.terminal {
                terminal.push(modes.len());
            }
            match m.stop.as_ref().map(|s| (s.get_ref().as_str(), s)) {
                None => {}
                Some(("ending", s)) if m.terminal => {
                    return Err(self.error(
                        s.span().start,
                        &format!("{f}: stop"),
                        "a terminal mode always ends a run: `stop = \"ending\"` is for a mode with a flow".into(),
                    ));
                }
                Some(("ending", _)) => stop_endings.push(modes.len()),
                Some((other, s)) => {
                    return Err(self.error(
                        s.span().start,
                        &format!("{f}: stop"),
                        format!("`{other}` is not a kind of stop (the one kind is `ending`)"),
                    ));
                }
            }
            if let Some(b) = &m.dwell_budget
                && *b.get_ref() == 0
            {
                return Err(self.error(
                    b.span().start,
                    &format!("{f}: dwell_budget"),
                    "a dwell budget is at least one step".into(),
                ));
            }
            modes.push(system::Mode {
                name: name.clone(),
                invariant,
                flow,
                dwell_budget: m.dwell_budget.as_ref().map(|b| *b.get_ref()),
                inputs: Vec::new(),
            });
        }
        if modes.is_empty() {
            return Err(self.error(0, "mode", "a model needs at least one `[[mode]]`".into()));
        }
        Ok((modes, terminal, stop_endings))
    }

    /// The edges of the file, between the modes `mode_of` resolves.
    pub(super) fn edges(
        &self,
        raw: &RawFile,
        scope: &Scope,
        discrete: &[system::Discrete],
        terminal: &[usize],
        mode_of: &ModeOf,
    ) -> Result<Vec<system::Edge>, ModelFileError> {
        // Edges.
        let mut edges: Vec<system::Edge> = Vec::new();
        for e in &raw.edges {
            let name = e.name.get_ref();
            let f = format!("edge {name}");
            if edges.iter().any(|o| &o.name == name) {
                return Err(self.error(
                    e.name.span().start,
                    &f,
                    format!("duplicate edge `{name}`"),
                ));
            }
            let source = mode_of(&e.from, &format!("{f}: from"))?;
            let target = mode_of(&e.to, &format!("{f}: to"))?;
            if terminal.contains(&source) {
                return Err(self.error(
                    e.from.span().start,
                    &format!("{f}: from"),
                    format!("mode `{}` is terminal: no edge leaves it", e.from.get_ref()),
                ));
            }
            let guard = match &e.guard {
                Some(s) => self.condition(s, &format!("{f}: guard"), scope)?,
                None => Expr::new(ExprKind::Bool(true)),
            };
            let mut reset = self.reset(&e.reset, &format!("{f}: reset"), scope, false)?;
            let ints: Vec<usize> = discrete
                .iter()
                .filter(|d| d.integer)
                .map(|d| d.index)
                .collect();
            let update = self.reset(&e.update, &format!("{f}: update"), scope, true)?;
            self.integral_updates(&e.update, &update, &ints, &format!("{f}: update"), scope)?;
            reset.extend(update);
            reset.sort_by_key(|(i, _)| *i);
            edges.push(system::Edge {
                name: name.clone(),
                label: None,
                source,
                target,
                guard,
                reset,
                asap: false,
                priority: e.priority,
                ranges: Vec::new(),
            });
        }
        Ok(edges)
    }
}
