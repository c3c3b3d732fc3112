//! The expression fields of a model file: conditions, flows, resets and
//! updates, numbers over the parameters and the affine sets of
//! `[[initial]]` and `[[forbidden]]`, parsed and bound in the file's
//! [`Scope`], with their errors placed in the file.

use super::raw::{self, RawRegion};
use super::{ModeOf, ModelFileError, Scope};
use crate::automaton::LinearConstraint;
use crate::expr::{AffineComparison, Assignment, AssignmentKind, Expr, ExprKind, Names};
use crate::expr::{Bound, conjuncts, rebind};
use crate::system::Region;
use crate::toml_file::Reader;
use toml::Spanned;

impl Reader<'_> {
    /// Parses the expression in the string at `s` with `parse`, placing its
    /// errors in the file.
    pub(super) fn parse_in(
        &self,
        s: &Spanned<String>,
        field: &str,
        parse: impl Fn(&str) -> Result<Expr, crate::expr::ParseError>,
    ) -> Result<Expr, ModelFileError> {
        let start = self.content_start(&s.span());
        parse(s.get_ref()).map_err(|e| self.error(start + e.span.start, field, e.to_string()))
    }

    /// `e` with its names bound: lets substituted, variables kept,
    /// parameters folded in.
    pub(super) fn bind(
        &self,
        e: &Expr,
        start: usize,
        field: &str,
        scope: &Scope,
    ) -> Result<Expr, ModelFileError> {
        let e = &self.expand(e, start, field, scope)?;
        let bind = |n: &str| {
            if scope.variables.iter().any(|v| v == n) {
                Ok(Bound::Name(n.to_string()))
            } else if let Some(v) = scope.parameters.get(n) {
                Ok(Bound::Value(*v))
            } else if scope.later.iter().any(|l| l == n) {
                Err(format!(
                    "`{n}` is this let or one after it: a let may use only the lets before it"
                ))
            } else {
                Err(format!(
                    "unknown name `{n}` (variables: {}; parameters: {})",
                    scope.variables.join(", "),
                    scope
                        .parameters
                        .keys()
                        .map(String::as_str)
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
        };
        rebind(e, &bind).map_err(|(span, why)| self.error(start + span.start, field, why))
    }

    pub(super) fn condition(
        &self,
        s: &Spanned<String>,
        field: &str,
        scope: &Scope,
    ) -> Result<Expr, ModelFileError> {
        let e = self.parse_in(s, field, Expr::parse_condition)?;
        self.bind(&e, self.content_start(&s.span()), field, scope)
    }

    /// `x' = e` for every variable, in the variables' order.
    pub(super) fn flow(
        &self,
        list: &Spanned<Vec<Spanned<String>>>,
        field: &str,
        scope: &Scope,
    ) -> Result<Vec<Expr>, ModelFileError> {
        let mut rates: Vec<Option<Expr>> = vec![None; scope.variables.len()];
        // No flow changes a discrete variable.
        for r in rates.iter_mut().skip(scope.reals) {
            *r = Some(Expr::num(0.0));
        }
        for s in list.get_ref() {
            let (a, start) = self.assignment(s, field)?;
            if a.kind != AssignmentKind::Derivative {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("a flow gives derivatives (`{}' = ...`), not `:=`", a.target),
                ));
            }
            let i = self.variable(&a, start, field, scope)?;
            if scope.is_discrete(i) {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!(
                        "`{}` is discrete: no flow changes it (an edge's `update` does)",
                        a.target
                    ),
                ));
            }
            if rates[i].is_some() {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("two rates for `{}`", a.target),
                ));
            }
            rates[i] = Some(self.bind(&a.value, start, field, scope)?);
        }
        rates
            .into_iter()
            .enumerate()
            .map(|(i, r)| {
                r.ok_or_else(|| {
                    self.error(
                        list.span().start,
                        field,
                        format!(
                            "no rate for `{}` (write `{}' = 0` for a constant)",
                            scope.variables[i], scope.variables[i]
                        ),
                    )
                })
            })
            .collect()
    }

    /// `x := e` assignments, by variable index ascending; each reads the
    /// state before the jump. A `reset` assigns real variables; an
    /// `update` (`discrete`) assigns discrete ones from discrete ones.
    pub(super) fn reset(
        &self,
        list: &[Spanned<String>],
        field: &str,
        scope: &Scope,
        discrete: bool,
    ) -> Result<Vec<(usize, Expr)>, ModelFileError> {
        let mut out: Vec<(usize, Expr)> = Vec::new();
        for s in list {
            let (a, start) = self.assignment(s, field)?;
            if a.kind != AssignmentKind::Set {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("a reset assigns (`{} := ...`), not a derivative", a.target),
                ));
            }
            let i = self.variable(&a, start, field, scope)?;
            if scope.is_discrete(i) != discrete {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    if discrete {
                        format!("`{}` is a real variable: a `reset` assigns it", a.target)
                    } else {
                        format!("`{}` is discrete: an `update` assigns it", a.target)
                    },
                ));
            }
            if out.iter().any(|(j, _)| *j == i) {
                return Err(self.error(
                    start + a.target_span.start,
                    field,
                    format!("`{}` is assigned twice", a.target),
                ));
            }
            let value = self.bind(&a.value, start, field, scope)?;
            if discrete {
                self.discrete_only(&value, start, field, scope)?;
            }
            out.push((i, value));
        }
        out.sort_by_key(|(i, _)| *i);
        Ok(out)
    }

    /// `Err` unless each update of an integer counter keeps it integral: its
    /// coefficients on integer counters and its constant are integers, and
    /// it reads no real-valued counter. Reason: a fractional update gives a
    /// counter values the verifier's integer reasoning says it never has.
    pub(super) fn integral_updates(
        &self,
        list: &[Spanned<String>],
        update: &[(usize, Expr)],
        ints: &[usize],
        field: &str,
        scope: &Scope,
    ) -> Result<(), ModelFileError> {
        let names = Names::new(&scope.variables);
        for (i, value) in update {
            if !ints.contains(i) {
                continue;
            }
            let Ok(Some(a)) = crate::expr::Affine::of(value, &names, scope.variables.len()) else {
                continue;
            };
            let bad = a.constant.fract() != 0.0
                || a.coeffs
                    .iter()
                    .enumerate()
                    .any(|(j, &c)| c != 0.0 && (!ints.contains(&j) || c.fract() != 0.0));
            if !bad {
                continue;
            }
            let target = &scope.variables[*i];
            // The assignment's place: the list entry that assigns the target.
            let s = list
                .iter()
                .find(|s| {
                    s.get_ref()
                        .split(":=")
                        .next()
                        .is_some_and(|l| l.trim() == target)
                })
                .unwrap_or(&list[0]);
            let (a, start) = self.assignment(s, field)?;
            return Err(self.error(
                start + a.value.span.start,
                field,
                format!(
                    "`{target}` is an integer counter: its update `{value}` must have integer coefficients on integer counters and an integer constant"
                ),
            ));
        }
        Ok(())
    }

    /// `Err` unless `e` (bound) reads discrete variables only and is
    /// affine in them: what the verifier's proofs on updates and measures
    /// need.
    pub(super) fn discrete_only(
        &self,
        e: &Expr,
        start: usize,
        field: &str,
        scope: &Scope,
    ) -> Result<(), ModelFileError> {
        let mut real = None;
        e.visit(&mut |x| {
            if let ExprKind::Name(n) = &x.kind
                && real.is_none()
                && scope.variables[..scope.reals].contains(n)
            {
                real = Some((n.clone(), x.span));
            }
        });
        if let Some((n, span)) = real {
            return Err(self.error(
                start + span.start,
                field,
                format!("`{n}` is a real variable: this reads discrete variables only"),
            ));
        }
        let names = Names::new(&scope.variables);
        match crate::expr::Affine::of(e, &names, scope.variables.len()) {
            Ok(Some(_)) => Ok(()),
            _ => Err(self.error(
                start + e.span.start,
                field,
                format!("`{e}` is not affine in the discrete variables"),
            )),
        }
    }

    /// A number, or an expression over the parameters.
    pub(super) fn number(
        &self,
        v: &Spanned<raw::RawNumber>,
        field: &str,
        scope: &Scope,
    ) -> Result<f64, ModelFileError> {
        let text = match v.get_ref() {
            raw::RawNumber::Int(i) => return Ok(*i as f64),
            raw::RawNumber::Float(x) if x.is_finite() => return Ok(*x),
            raw::RawNumber::Float(x) => {
                return Err(self.error(v.span().start, field, format!("{x} is not finite")));
            }
            raw::RawNumber::Expr(t) => t,
        };
        let start = self.content_start(&v.span());
        let e = Expr::parse_real(text)
            .map_err(|e| self.error(start + e.span.start, field, e.to_string()))?;
        let only_parameters = Scope {
            variables: Vec::new(),
            reals: 0,
            parameters: scope.parameters.clone(),
            lets: scope.lets.clone(),
            later: Vec::new(),
        };
        let e = self.bind(&e, start, field, &only_parameters)?;
        let p = crate::expr::Program::compile(&e, &Names::new::<String>(&[]))
            .map_err(|err| self.error(start, field, err.to_string()))?;
        match p.constant() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.error(start, field, format!("`{text}` is not a finite number"))),
        }
    }

    pub(super) fn assignment(
        &self,
        s: &Spanned<String>,
        field: &str,
    ) -> Result<(Assignment, usize), ModelFileError> {
        let start = self.content_start(&s.span());
        Assignment::parse(s.get_ref())
            .map(|a| (a, start))
            .map_err(|e| self.error(start + e.span.start, field, e.to_string()))
    }

    pub(super) fn variable(
        &self,
        a: &Assignment,
        start: usize,
        field: &str,
        scope: &Scope,
    ) -> Result<usize, ModelFileError> {
        scope
            .variables
            .iter()
            .position(|v| *v == a.target)
            .ok_or_else(|| {
                self.error(
                    start + a.target_span.start,
                    field,
                    format!(
                        "`{}` is not a variable (variables: {})",
                        a.target,
                        scope.variables.join(", ")
                    ),
                )
            })
    }

    /// `[[initial]]` or `[[forbidden]]`: each a set of modes and a
    /// conjunction of affine comparisons.
    pub(super) fn regions(
        &self,
        raw: &[RawRegion],
        key: &str,
        scope: &Scope,
        mode_of: &ModeOf,
    ) -> Result<Vec<Region>, ModelFileError> {
        let n = scope.variables.len();
        let names = Names::new(&scope.variables);
        let mut out = Vec::new();
        for r in raw {
            let f = format!("{key}: modes");
            let mut modes = r
                .modes
                .get_ref()
                .iter()
                .map(|m| mode_of(m, &f))
                .collect::<Result<Vec<_>, _>>()?;
            if modes.is_empty() {
                return Err(self.error(r.modes.span().start, &f, "no mode".into()));
            }
            modes.sort_unstable();
            modes.dedup();
            let mut constraints: Vec<LinearConstraint> = Vec::new();
            if let Some(s) = &r.set {
                let f = format!("{key}: set");
                let start = self.content_start(&s.span());
                let e = self.condition(s, &f, scope)?;
                for c in conjuncts(&e) {
                    let not_affine = || {
                        self.error(
                            start + c.span.start,
                            &f,
                            format!(
                                "`{c}` is not an affine comparison (a set is a conjunction \
                                 `&` of affine comparisons of the variables)"
                            ),
                        )
                    };
                    match &c.kind {
                        ExprKind::Bool(true) => continue,
                        ExprKind::Compare(..) => {}
                        _ => return Err(not_affine()),
                    }
                    match AffineComparison::of(c, &names, n) {
                        Ok(Some(AffineComparison::Linear(l))) => constraints.push(l),
                        Ok(Some(AffineComparison::Constant(true))) => {}
                        Ok(Some(AffineComparison::Constant(false))) => {
                            return Err(self.error(
                                start + c.span.start,
                                &f,
                                format!("`{c}` is false: the set is empty"),
                            ));
                        }
                        _ => return Err(not_affine()),
                    }
                }
            }
            out.push(Region { modes, constraints });
        }
        Ok(out)
    }
}
