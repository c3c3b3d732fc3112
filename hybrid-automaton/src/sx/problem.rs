//! What the `.cfg` asks about the system: the initial and forbidden sets,
//! each a union of regions (a set of modes and a convex polyhedron over the
//! variables), the time horizon, the jump bound and the output variables,
//! in a plain type for simulation and reachability.
//!
//! `initially` and `forbidden` are disjunctions (`|`) of conjunctions (`&`)
//! of affine comparisons, which may be chained (`10 <= x <= 10.2`), and of
//! location terms `loc(instance) == location` (`loc()` when the system
//! has one instance; the instance is named by its bind name or its dotted
//! path, or for a base component as system by the component's id).

use super::cfg::SxConfig;
use super::component::{Body, SxDocument};
use super::error::{SxError, SxErrorKind};
use super::expr::{Piece, conjuncts, split_top};
use super::flatten::FlatSystem;
use super::source::SxText;
use crate::automaton::LinearConstraint;
use crate::expr::{AffineComparison, ExprKind, Names};
use crate::system::Region;
use std::collections::BTreeMap;

/// A region over the flattened system: location terms (instance, location
/// index) and constraints over the flat variables.
#[derive(Debug, Clone)]
pub(crate) struct RawRegion {
    pub(crate) locations: Vec<(usize, usize)>,
    pub(crate) constraints: Vec<LinearConstraint>,
}

impl RawRegion {
    /// Whether product location `parts` satisfies the location terms.
    pub(crate) fn admits(&self, parts: &[usize]) -> bool {
        self.locations.iter().all(|&(i, l)| parts[i] == l)
    }
}

/// The regions of option `key` of `cfg` (`None` when it is not given),
/// over the flattened system; regions that are empty by a constant
/// comparison (`0 == 1`) are left out.
pub(crate) fn raw_regions(
    cfg: &SxConfig,
    key: &str,
    flat: &FlatSystem,
    doc: &SxDocument,
) -> Result<Option<Vec<RawRegion>>, SxError> {
    let Some(text) = cfg.value_of(key) else {
        return Ok(None);
    };
    let text = &undot(&cfg.source, key, text, flat)?;
    let piece = Piece {
        source: &cfg.source,
        text,
        element: key,
    };
    let names: Vec<&str> = flat.variables.iter().map(|v| v.name.as_str()).collect();
    let scope = Names::new(&names);
    let n = names.len();
    let mut out = Vec::new();
    let s = text.as_str();
    'regions: for (a, b) in pieces(s, (0, s.len()), b'|') {
        let mut region = RawRegion {
            locations: Vec::new(),
            constraints: Vec::new(),
        };
        for (c0, c1) in pieces(s, (a, b), b'&') {
            let part = &s[c0..c1];
            let lead = part.len() - part.trim_start().len();
            let part = part.trim();
            let at = c0 + lead;
            if part.is_empty() {
                return Err(piece.error(
                    at,
                    SxErrorKind::Cfg {
                        reason: "an empty term".to_string(),
                    },
                ));
            }
            if let Some(term) = location_term(part) {
                region
                    .locations
                    .push(resolve_location(&piece, at, term, flat, doc)?);
                continue;
            }
            let e = piece.condition((at, at + part.len()))?;
            for c in conjuncts(&e) {
                let not_affine = || {
                    piece.error_in(
                        at,
                        c.span,
                        SxErrorKind::NotAffine {
                            what: format!(
                                "`{c}` in `{key}`, which must be a union of convex polyhedra: \
                                 conjunctions of affine comparisons, joined by `|`"
                            ),
                        },
                    )
                };
                match &c.kind {
                    ExprKind::Bool(true) => continue,
                    ExprKind::Bool(false) => continue 'regions,
                    ExprKind::Compare(..) => {}
                    _ => return Err(not_affine()),
                }
                match AffineComparison::of(c, &scope, n) {
                    Err(e) => return Err(piece.compile_error(at, &e)),
                    Ok(None) => return Err(not_affine()),
                    Ok(Some(AffineComparison::Constant(true))) => {}
                    Ok(Some(AffineComparison::Constant(false))) => continue 'regions,
                    Ok(Some(AffineComparison::Linear(l))) => region.constraints.push(l),
                }
            }
        }
        out.push(region);
    }
    Ok(Some(out))
}

/// Bytes `range` of `s` without white space and parentheses around all of
/// it (`  ((x <= 1)) ` gives `x <= 1`).
fn strip_outer(s: &str, range: (usize, usize)) -> (usize, usize) {
    let (mut a, mut b) = range;
    loop {
        while a < b && s.as_bytes()[a].is_ascii_whitespace() {
            a += 1;
        }
        while b > a && s.as_bytes()[b - 1].is_ascii_whitespace() {
            b -= 1;
        }
        if !(b > a + 1 && s.as_bytes()[a] == b'(' && s.as_bytes()[b - 1] == b')') {
            return (a, b);
        }
        // The first `(` must close at the last byte.
        let mut depth = 0i64;
        let mut closes_at = None;
        for (k, c) in s[a..b].bytes().enumerate() {
            match c {
                b'(' => depth += 1,
                b')' => {
                    depth -= 1;
                    if depth == 0 {
                        closes_at = Some(a + k);
                        break;
                    }
                }
                _ => {}
            }
        }
        if closes_at != Some(b - 1) {
            return (a, b);
        }
        a += 1;
        b -= 1;
    }
}

/// The parts of bytes `range` of `s` between the separators `sep` outside
/// parentheses, each without surrounding parentheses and split again where
/// those hid more separators: `(loc(a) == l & x <= 1) | (...)` gives the
/// two disjuncts, and each the two conjuncts. An empty part stays (empty),
/// for its error.
fn pieces(s: &str, range: (usize, usize), sep: u8) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let (a, b) = range;
    for (p0, p1) in split_top(&s[a..b], sep) {
        let (q0, q1) = strip_outer(s, (a + p0, a + p1));
        let inner = split_top(&s[q0..q1], sep);
        if inner.len() > 1 && (q0, q1) != (a + p0, a + p1) {
            out.extend(pieces(s, (q0, q1), sep));
        } else if q0 == q1 {
            out.push((a + p0, a + p1));
        } else {
            out.push((q0, q1));
        }
    }
    out
}

/// What the dotted name `path.param` (`osc.osci.y`: param `y` of the
/// instance at bind path `osc.osci`, or of the one instance whose bind name
/// is `osci`) stands for in the flattened system: the name of the variable
/// it is, or the number its constant is mapped to. `Err` says why not.
pub(crate) fn resolve_dotted(flat: &FlatSystem, name: &str) -> Result<String, String> {
    use super::flatten::Binding;
    let Some((path, param)) = name.rsplit_once('.') else {
        return Ok(name.to_string());
    };
    let Some(i) = flat.instance(path) else {
        let paths: Vec<&str> = flat.instances.iter().map(|i| i.path.as_str()).collect();
        return Err(format!(
            "`{name}`: no component instance `{path}` (instances: {})",
            paths.join(", ")
        ));
    };
    match flat.instances[i].scope.get(param) {
        Some(Binding::Variable(v)) => Ok(flat.variables[*v].name.clone()),
        Some(Binding::Constant(c)) => Ok(format!("({c:?})")),
        Some(Binding::Label(_)) => Err(format!("`{name}` is a label, not a variable")),
        None => Err(format!(
            "`{name}`: instance `{path}` has no param `{param}`"
        )),
    }
}

/// `text` with every dotted name (`osc.osci.y`) replaced by what it
/// stands for ([`resolve_dotted`]); the names inside `loc(...)` stay.
fn undot(
    source: &std::sync::Arc<super::source::Source>,
    key: &str,
    text: &SxText,
    flat: &FlatSystem,
) -> Result<SxText, SxError> {
    let mut out = text.clone();
    let mut i = 0;
    loop {
        let s = out.as_str();
        let b = s.as_bytes();
        if i >= b.len() {
            return Ok(out);
        }
        let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
        if b[i].is_ascii_digit() {
            // A number (`1.5e-3`): its dot is no path.
            while i < b.len() && (word(b[i]) || b[i] == b'.') {
                i += 1;
            }
            continue;
        }
        if !(b[i].is_ascii_alphabetic() || b[i] == b'_') {
            i += 1;
            continue;
        }
        let start = i;
        while i < b.len()
            && (word(b[i])
                || (b[i] == b'.'
                    && b.get(i + 1)
                        .is_some_and(|c| c.is_ascii_alphabetic() || *c == b'_')))
        {
            i += 1;
        }
        let name = &s[start..i];
        let in_loc = s[..start].trim_end().ends_with('(')
            && s[..start]
                .trim_end()
                .trim_end_matches('(')
                .trim_end()
                .ends_with("loc");
        // The location of `loc(a) == name` is a location's name, which a
        // flattened export writes as `filling.wait_high`: no path either.
        let is_location = s[..start]
            .trim_end()
            .strip_suffix("==")
            .map(str::trim_end)
            .and_then(|t| t.strip_suffix(')'))
            .and_then(|t| t.rfind('(').map(|k| &t[..k]))
            .is_some_and(|t| t.trim_end().ends_with("loc"));
        if !name.contains('.') || in_loc || is_location {
            continue;
        }
        let with = resolve_dotted(flat, name).map_err(|reason| {
            SxErrorKind::Cfg { reason }.at(source, text_offset(&out, start), key)
        })?;
        let end = i;
        out = out.replaced(start..end, &with);
        i = start + with.len();
    }
}

fn text_offset(t: &SxText, i: usize) -> usize {
    t.file_offset(i)
}

/// `loc(instance) == location`, as (instance, location), if `part` is one.
fn location_term(part: &str) -> Option<(&str, &str)> {
    let rest = part.strip_prefix("loc")?.trim_start();
    let rest = rest.strip_prefix('(')?;
    let close = rest.find(')')?;
    let instance = rest[..close].trim();
    let rest = rest[close + 1..].trim_start().strip_prefix("==")?;
    Some((instance, rest.trim()))
}

fn resolve_location(
    piece: &Piece,
    at: usize,
    (instance, location): (&str, &str),
    flat: &FlatSystem,
    doc: &SxDocument,
) -> Result<(usize, usize), SxError> {
    let err = |reason: String| piece.error(at, SxErrorKind::Cfg { reason });
    let i = if instance.is_empty() {
        if flat.instances.len() != 1 {
            return Err(err(format!(
                "`loc()` names no instance, but the system has {} (name one: {})",
                flat.instances.len(),
                instance_names(flat)
            )));
        }
        0
    } else {
        let single = flat.instances.len() == 1 && flat.instances[0].path.is_empty();
        let by_id = single && (instance == flat.system);
        match flat.instance(instance) {
            Some(i) => i,
            None if by_id => 0,
            None => {
                return Err(err(format!(
                    "no component instance `{instance}` (instances: {})",
                    instance_names(flat)
                )));
            }
        }
    };
    let comp = &doc.components[flat.instances[i].component];
    let Body::Base { locations, .. } = &comp.body else {
        return Err(err(format!("`{instance}` is not a base component")));
    };
    locations
        .iter()
        .position(|l| l.name == location)
        .map(|l| (i, l))
        .ok_or_else(|| {
            let names: Vec<&str> = locations.iter().map(|l| l.name.as_str()).collect();
            err(format!(
                "component `{}` has no location `{location}` (its locations: {})",
                comp.id,
                names.join(", ")
            ))
        })
}

fn instance_names(flat: &FlatSystem) -> String {
    flat.instances
        .iter()
        .map(|i| {
            if i.path.is_empty() {
                flat.system.as_str()
            } else {
                i.path.as_str()
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The constants (flat variables that are constants without a value) that
/// every initial region fixes to one and the same value by an equation
/// `k == v`.
pub(crate) fn pinned(flat: &FlatSystem, initial: Option<&[RawRegion]>) -> BTreeMap<usize, f64> {
    let mut out = BTreeMap::new();
    let Some(regions) = initial.filter(|r| !r.is_empty()) else {
        return out;
    };
    for (i, v) in flat.variables.iter().enumerate() {
        if !v.constant {
            continue;
        }
        let value_in = |r: &RawRegion| {
            r.constraints.iter().find_map(|c| {
                let only_i = c.a.iter().enumerate().all(|(j, &x)| (j == i) == (x != 0.0));
                (c.cmp == crate::automaton::Cmp::Eq && only_i).then(|| c.b / c.a[i])
            })
        };
        let values: Vec<Option<f64>> = regions.iter().map(value_in).collect();
        if let Some(Some(first)) = values.first()
            && values.iter().all(|v| *v == Some(*first))
        {
            out.insert(i, *first);
        }
    }
    out
}

/// `raw` over the system: the kept locations it admits (`keep[m]` is the
/// product location of mode `m`), its constraints over the kept variables
/// (`var_map`), with fixed variables' terms moved to the right-hand side.
/// `None` when a constraint became constant and false.
pub(crate) fn region(
    raw: &RawRegion,
    flat: &FlatSystem,
    keep: &[usize],
    var_map: &[Option<usize>],
    fixed: &BTreeMap<usize, f64>,
) -> Option<Region> {
    let modes = keep
        .iter()
        .enumerate()
        .filter(|(_, l)| raw.admits(&flat.locations[**l].parts))
        .map(|(m, _)| m)
        .collect();
    let n = var_map.iter().flatten().count();
    let mut constraints = Vec::new();
    for c in &raw.constraints {
        let mut a = vec![0.0; n];
        let mut b = c.b;
        for (i, &x) in c.a.iter().enumerate() {
            match (var_map[i], fixed.get(&i)) {
                (Some(j), _) => a[j] = x + 0.0,
                (None, Some(v)) => b -= x * v,
                (None, None) => {}
            }
        }
        if a.iter().all(|&x| x == 0.0) {
            if !(LinearConstraint {
                a: vec![0.0],
                cmp: c.cmp,
                b,
            })
            .holds(&[0.0])
            {
                return None;
            }
            continue;
        }
        constraints.push(LinearConstraint {
            a,
            cmp: c.cmp,
            b: b + 0.0,
        });
    }
    Some(Region { modes, constraints })
}
