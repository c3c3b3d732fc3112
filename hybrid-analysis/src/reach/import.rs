//! Affine models from the core's interchange formats: an imported SpaceEx
//! model ([`from_sx`]). Flows, invariants, guards, resets and the `.cfg`'s
//! sets are recognised as affine exactly, by the expression language's
//! [`Affine`]: no expression is approximated, and one that is not affine
//! (or a condition that is not a conjunction of affine comparisons) is an
//! error naming the file, the mode or edge, and the expression.
//!
//! Strict comparisons (`v < 0`) in invariants, guards and initial sets become
//! their closures (`v <= 0`): the reachable set of the closed model
//! contains that of the open one, so a `safe` verdict carries over. The
//! forbidden set keeps them ([`ForbiddenSet::strict`]): it is decided as
//! written.

use super::model::{
    AffineFlow, AffineModel, AffineReset, ForbiddenSet, Halfspace, InitialSet, ModeId, ModelError,
    Polytope,
};
use hybrid_automaton::automaton::{Cmp, LinearConstraint};
use hybrid_automaton::expr::{Affine, AffineComparison, Expr, ExprKind, Names};
use hybrid_automaton::system::{Flow, Model, Region};

/// Why a model is not an affine model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// An expression is not affine in the variables.
    #[error(
        "{file}: {place}: `{expr}` is not affine in the variables ({what}); reachability needs affine flows, resets and constraints"
    )]
    NotAffine {
        /// The model file.
        file: String,
        /// The mode or edge.
        place: String,
        /// Which part (flow of x, invariant, guard, reset of x).
        what: String,
        /// The expression as written (printed back).
        expr: String,
    },
    /// An initial set leaves a variable unbounded.
    #[error(
        "{file}: initial set: variable `{variable}` has no {side} bound of its own (write `{variable} >= a` and `{variable} <= b`, or `{variable} == a`)"
    )]
    Unbounded {
        /// The model file.
        file: String,
        /// The variable.
        variable: String,
        /// `lower` or `upper`.
        side: &'static str,
    },
    /// A free input (a variable without flow in a mode) that neither the
    /// invariant nor the initial set bounds.
    #[error(
        "{file}: location `{mode}`: `{variable}` has no flow there (a free input) and no {side} bound (bound it in the location's invariant, e.g. `{variable} >= a & {variable} <= b`)"
    )]
    UnboundedInput {
        /// The model file.
        file: String,
        /// The mode.
        mode: String,
        /// The variable.
        variable: String,
        /// `lower` or `upper`.
        side: &'static str,
    },
    /// A nondeterministic reset whose bounds are not affine with a constant
    /// width.
    #[error(
        "{file}: transition `{edge}`: the nondeterministic reset of `{variable}` between {between} is not a constant-width affine range ({why})"
    )]
    Range {
        /// The model file.
        file: String,
        /// The edge.
        edge: String,
        /// The variable.
        variable: String,
        /// Its two bounds, printed: `` `lo` and `hi` ``.
        between: String,
        /// Why not.
        why: &'static str,
    },
    /// A mode is a discrete-time map: the flowpipes are of ODEs.
    #[error("{file}: mode `{mode}` is a discrete-time map; reachability needs flows (ODEs)")]
    DiscreteTime {
        /// The model file.
        file: String,
        /// The mode.
        mode: String,
    },
    /// The model is not a valid affine model.
    #[error("{file}: {source}")]
    Model {
        /// The model file.
        file: String,
        /// What is wrong.
        source: ModelError,
    },
}

/// An imported affine model with the analysis its file asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The model.
    pub model: AffineModel,
    /// The time horizon asked for, if any.
    pub horizon: Option<f64>,
    /// The time step asked for, if any.
    pub step: Option<f64>,
    /// The jump bound asked for, if any.
    pub max_jumps: Option<usize>,
    /// The variables to plot, by index.
    pub outputs: Vec<usize>,
    /// Options of the file that the analysis does not use.
    pub ignored: Vec<String>,
}

fn half_spaces(c: &LinearConstraint) -> Vec<Halfspace> {
    let neg: Vec<f64> = c.a.iter().map(|v| -v).collect();
    match c.cmp {
        Cmp::Le | Cmp::Lt => vec![Halfspace::new(c.a.clone(), c.b)],
        Cmp::Ge | Cmp::Gt => vec![Halfspace::new(neg, -c.b)],
        Cmp::Eq => vec![Halfspace::new(c.a.clone(), c.b), Halfspace::new(neg, -c.b)],
    }
}

/// The empty polytope `0 <= -1`.
fn nothing(n: usize) -> Vec<Halfspace> {
    vec![Halfspace::new(vec![0.0; n], -1.0)]
}

struct Reader<'a> {
    file: &'a str,
    names: Names,
    n: usize,
}

impl Reader<'_> {
    fn not_affine(&self, place: &str, what: &str, e: &Expr) -> ImportError {
        ImportError::NotAffine {
            file: self.file.to_string(),
            place: place.to_string(),
            what: what.to_string(),
            expr: e.to_string(),
        }
    }

    /// A condition that is a conjunction of affine comparisons, as a
    /// polytope (closures of strict comparisons).
    fn condition(&self, place: &str, what: &str, e: &Expr) -> Result<Polytope, ImportError> {
        let mut rows = Vec::new();
        let mut stack = vec![e];
        while let Some(c) = stack.pop() {
            match &c.kind {
                ExprKind::And(a, b) => {
                    stack.push(b);
                    stack.push(a);
                }
                ExprKind::Bool(true) => {}
                ExprKind::Bool(false) => rows.extend(nothing(self.n)),
                ExprKind::Compare(..) => match AffineComparison::of(c, &self.names, self.n) {
                    Ok(Some(AffineComparison::Linear(l))) => rows.extend(half_spaces(&l)),
                    Ok(Some(AffineComparison::Constant(true))) => {}
                    Ok(Some(AffineComparison::Constant(false))) => rows.extend(nothing(self.n)),
                    _ => return Err(self.not_affine(place, what, c)),
                },
                _ => {
                    return Err(self.not_affine(
                        place,
                        &format!("{what}: only conjunctions `&` of comparisons are convex"),
                        c,
                    ));
                }
            }
        }
        Ok(Polytope { constraints: rows })
    }

    fn affine(&self, place: &str, what: &str, e: &Expr) -> Result<Affine, ImportError> {
        match Affine::of(e, &self.names, self.n) {
            Ok(Some(a)) if a.constant.is_finite() && a.coeffs.iter().all(|c| c.is_finite()) => {
                Ok(a)
            }
            _ => Err(self.not_affine(place, what, e)),
        }
    }

    fn region_rows(&self, r: &Region) -> Vec<Halfspace> {
        r.constraints.iter().flat_map(half_spaces).collect()
    }
}

/// The bounds of the free inputs of mode `mode` ([`Model::input_bounds`]),
/// each finite, else an error naming the input.
fn input_bounds(
    file: &str,
    sx: &Model,
    mode: usize,
) -> Result<Vec<(usize, f64, f64)>, ImportError> {
    let bounds = sx.input_bounds(mode);
    for &(u, lo, hi) in &bounds {
        for (v, side) in [(lo, "lower"), (hi, "upper")] {
            if !v.is_finite() {
                return Err(ImportError::UnboundedInput {
                    file: file.to_string(),
                    mode: sx.system.modes[mode].name.clone(),
                    variable: sx.system.variables[u].clone(),
                    side,
                });
            }
        }
    }
    Ok(bounds)
}

/// [`split_box`] where the variables of `inputs` need no bound (theirs are
/// set after).
fn split_box_except(
    file: &str,
    variables: &[String],
    mut rows: Vec<Halfspace>,
    inputs: &[(usize, f64, f64)],
) -> Result<(Vec<f64>, Vec<f64>, Polytope), ImportError> {
    let n = variables.len();
    for &(u, lo, hi) in inputs {
        let mut e = vec![0.0; n];
        e[u] = 1.0;
        rows.push(Halfspace::new(e.clone(), hi));
        e[u] = -1.0;
        rows.push(Halfspace::new(e, -lo));
    }
    split_box(file, variables, rows)
}

/// The box of the single-variable rows of `rows` and the other rows; where
/// those leave a side of the box open, the box hull of the polytope they
/// make together (`x + y <= 1 & x >= 0 & y >= 0`), computed exactly.
fn split_box(
    file: &str,
    variables: &[String],
    rows: Vec<Halfspace>,
) -> Result<(Vec<f64>, Vec<f64>, Polytope), ImportError> {
    let n = variables.len();
    let mut lo = vec![f64::NEG_INFINITY; n];
    let mut hi = vec![f64::INFINITY; n];
    let mut rest = Vec::new();
    for h in rows {
        let nz: Vec<usize> = (0..n).filter(|&i| h.normal[i] != 0.0).collect();
        match nz.as_slice() {
            // Dividing rounds: the bound is exact only for coefficients ±1,
            // so others also stay as constraints.
            [i] if h.normal[*i].abs() == 1.0 => {
                let v = h.offset / h.normal[*i];
                if h.normal[*i] > 0.0 {
                    hi[*i] = hi[*i].min(v);
                } else {
                    lo[*i] = lo[*i].max(v);
                }
            }
            [i] => {
                let v = h.offset / h.normal[*i];
                // A bound one ulp outside covers the division's rounding.
                if h.normal[*i] > 0.0 {
                    hi[*i] = hi[*i].min(v.next_up());
                } else {
                    lo[*i] = lo[*i].max(v.next_down());
                }
                rest.push(h);
            }
            _ => rest.push(h),
        }
    }
    if lo.iter().chain(&hi).any(|v| !v.is_finite())
        && let Some((plo, phi)) = polytope_box(&rest, &lo, &hi, n)
    {
        for i in 0..n {
            lo[i] = lo[i].max(plo[i]);
            hi[i] = hi[i].min(phi[i]);
        }
    }
    for i in 0..n {
        for (v, side) in [(lo[i], "lower"), (hi[i], "upper")] {
            if !v.is_finite() {
                return Err(ImportError::Unbounded {
                    file: file.to_string(),
                    variable: variables[i].clone(),
                    side,
                });
            }
        }
    }
    Ok((lo, hi, Polytope { constraints: rest }))
}

/// At most this many variables and vertex candidates (subsets of the
/// rows) in [`polytope_box`].
const BOX_MAX_VARIABLES: usize = 8;
const BOX_MAX_SUBSETS: usize = 20_000;

/// The box hull of the polytope `rows ∩ [lo, hi]` (the box's infinite sides
/// are no rows), computed exactly: every vertex solved in rationals from
/// `n` tight rows and kept when it satisfies every row, and the polytope
/// proved bounded (no nonzero direction `d` with `h·d <= 0` for every row,
/// looked for among the lines of `n - 1` tight rows, both ways). The bounds
/// are the vertices' extremes rounded outward to doubles. `None` when the
/// polytope is unbounded, empty, has no vertex, or is too large to
/// enumerate.
fn polytope_box(
    rows: &[Halfspace],
    lo: &[f64],
    hi: &[f64],
    n: usize,
) -> Option<(Vec<f64>, Vec<f64>)> {
    use hybrid_automaton::certificate::{Rational, f64_of_rational, rational_of_f64};
    if n == 0 || n > BOX_MAX_VARIABLES {
        return None;
    }
    let q = |v: f64| rational_of_f64(v);
    let mut h: Vec<(Vec<Rational>, Rational)> = Vec::new();
    for r in rows {
        let a: Option<Vec<Rational>> = r.normal.iter().map(|&v| q(v)).collect();
        h.push((a?, q(r.offset)?));
    }
    for i in 0..n {
        let mut e = vec![q(0.0)?; n];
        if hi[i].is_finite() {
            e[i] = q(1.0)?;
            h.push((e.clone(), q(hi[i])?));
        }
        if lo[i].is_finite() {
            e[i] = q(-1.0)?;
            h.push((e, q(-lo[i])?));
        }
    }
    let zero = q(0.0)?;
    let m = h.len();
    let subsets = |k: usize| -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        let mut idx: Vec<usize> = (0..k).collect();
        if k > m {
            return out;
        }
        loop {
            out.push(idx.clone());
            if out.len() > BOX_MAX_SUBSETS {
                return out;
            }
            let Some(p) = (0..k).rev().find(|&p| idx[p] < m - k + p) else {
                return out;
            };
            idx[p] += 1;
            for j in p + 1..k {
                idx[j] = idx[j - 1] + 1;
            }
        }
    };
    // Gaussian elimination in rationals: the solution of the rows `pick`
    // of `a x = b` (`b` zero for a direction), or the null direction of
    // `n - 1` rows; `None` when singular (or, for a direction, not a line).
    let eliminate = |pick: &[usize], homogeneous: bool| -> Option<Vec<Rational>> {
        let mut a: Vec<Vec<Rational>> = pick
            .iter()
            .map(|&r| {
                let mut row = h[r].0.clone();
                row.push(if homogeneous {
                    zero.clone()
                } else {
                    h[r].1.clone()
                });
                row
            })
            .collect();
        let mut pivot_col = Vec::new();
        let mut row = 0;
        for col in 0..n {
            let Some(p) = (row..a.len()).find(|&i| a[i][col] != zero) else {
                continue;
            };
            a.swap(row, p);
            let pv = a[row][col].clone();
            for v in a[row].iter_mut() {
                *v = &*v / &pv;
            }
            let pr = a[row].clone();
            for (i, r) in a.iter_mut().enumerate() {
                if i != row && r[col] != zero {
                    let f = r[col].clone();
                    for (v, pvv) in r.iter_mut().zip(&pr) {
                        *v = &*v - &(&f * pvv);
                    }
                }
            }
            pivot_col.push(col);
            row += 1;
        }
        if homogeneous {
            if pivot_col.len() != n - 1 {
                return None;
            }
            let free = (0..n).find(|c| !pivot_col.contains(c))?;
            let mut d = vec![zero.clone(); n];
            d[free] = q(1.0)?;
            for (r, &c) in pivot_col.iter().enumerate() {
                d[c] = -a[r][free].clone();
            }
            Some(d)
        } else {
            if pivot_col.len() != n {
                return None;
            }
            Some((0..n).map(|r| a[r][n].clone()).collect())
        }
    };
    let dot =
        |a: &[Rational], x: &[Rational]| a.iter().zip(x).fold(zero.clone(), |s, (p, v)| s + p * v);
    // Bounded: no recession direction along a line of n - 1 tight rows.
    if n > 1 {
        let pairs = subsets(n - 1);
        if pairs.len() > BOX_MAX_SUBSETS {
            return None;
        }
        for pick in pairs {
            if let Some(d) = eliminate(&pick, true) {
                for sign in [1.0, -1.0] {
                    let s = q(sign)?;
                    let d: Vec<Rational> = d.iter().map(|v| v * &s).collect();
                    if h.iter().all(|(a, _)| dot(a, &d) <= zero) {
                        return None;
                    }
                }
            }
        }
    } else if !(h.iter().any(|(a, _)| a[0] > zero) && h.iter().any(|(a, _)| a[0] < zero)) {
        return None;
    }
    let picks = subsets(n);
    if picks.len() > BOX_MAX_SUBSETS {
        return None;
    }
    let mut best: Option<(Vec<Rational>, Vec<Rational>)> = None;
    for pick in picks {
        let Some(x) = eliminate(&pick, false) else {
            continue;
        };
        if !h.iter().all(|(a, b)| dot(a, &x) <= *b) {
            continue;
        }
        best = Some(match best {
            None => (x.clone(), x),
            Some((l, u)) => (
                l.into_iter()
                    .zip(&x)
                    .map(|(a, b)| if *b < a { b.clone() } else { a })
                    .collect(),
                u.into_iter()
                    .zip(&x)
                    .map(|(a, b)| if *b > a { b.clone() } else { a })
                    .collect(),
            ),
        });
    }
    let (l, u) = best?;
    // Outward to doubles, checked exactly.
    let down = |r: &Rational| {
        let mut v = f64_of_rational(r);
        while rational_of_f64(v).is_some_and(|x| x > *r) {
            v = v.next_down();
        }
        v
    };
    let up = |r: &Rational| {
        let mut v = f64_of_rational(r);
        while rational_of_f64(v).is_some_and(|x| x < *r) {
            v = v.next_up();
        }
        v
    };
    Some((l.iter().map(down).collect(), u.iter().map(up).collect()))
}

/// The affine model of an imported SX model (`file` names it in errors).
pub fn from_sx(file: &str, sx: &Model) -> Result<Imported, ImportError> {
    let sys = &sx.system;
    let n = sys.variables.len();
    let r = Reader {
        file,
        names: Names::new(&sys.variables),
        n,
    };
    let vars: Vec<&str> = sys.variables.iter().map(|s| s.as_str()).collect();
    let mut b = AffineModel::builder(&sys.name, &vars);
    let model_err = |source| ImportError::Model {
        file: file.to_string(),
        source,
    };
    for (k, m) in sys.modes.iter().enumerate() {
        let place = format!("location `{}`", m.name);
        let invariant = r.condition(&place, "invariant", &m.invariant)?;
        match &m.flow {
            Flow::Urgent => {
                b.urgent_mode(&m.name, invariant);
            }
            Flow::Map { .. } => {
                return Err(ImportError::DiscreteTime {
                    file: file.to_string(),
                    mode: m.name.clone(),
                });
            }
            Flow::Ode(rhs) => {
                let mut a = Vec::with_capacity(n);
                let mut c = Vec::with_capacity(n);
                for (i, e) in rhs.iter().enumerate() {
                    let f = r.affine(&place, &format!("flow of {}", sys.variables[i]), e)?;
                    a.push(f.coeffs);
                    c.push(f.constant);
                }
                let mut flow_of = AffineFlow::new(a, c);
                let bounds = input_bounds(file, sx, k)?;
                if !bounds.is_empty() {
                    // A free input u in [lo, hi] is any signal: its terms
                    // a_iu * u leave A for a bounded input of each row
                    // (rounded outward), and u's own row stays 0, its value
                    // set to the whole box on entry.
                    let mut wlo = vec![0.0; n];
                    let mut whi = vec![0.0; n];
                    for (row, (wl, wh)) in flow_of.a.iter_mut().zip(wlo.iter_mut().zip(&mut whi)) {
                        for &(u, lo, hi) in &bounds {
                            let coef = row[u];
                            row[u] = 0.0;
                            if coef == 0.0 {
                                continue;
                            }
                            let (p, q) = (coef * lo, coef * hi);
                            *wl = (*wl + p.min(q).next_down()).next_down();
                            *wh = (*wh + p.max(q).next_up()).next_up();
                        }
                    }
                    flow_of = flow_of.with_input(wlo, whi);
                }
                b.mode(&m.name, flow_of, invariant);
            }
        }
    }
    for e in &sys.edges {
        let place = format!("transition `{}`", e.name);
        let guard = r.condition(&place, "guard", &e.guard)?;
        let entered = input_bounds(file, sx, e.target)?;
        let reset = if e.reset.is_empty() && e.ranges.is_empty() && entered.is_empty() {
            AffineReset::Identity
        } else {
            let mut matrix: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
                .collect();
            let mut offset = vec![0.0; n];
            for (i, rhs) in &e.reset {
                let f = r.affine(&place, &format!("reset of {}", sys.variables[*i]), rhs)?;
                matrix[*i] = f.coeffs;
                offset[*i] = f.constant;
            }
            AffineReset::Map { matrix, offset }
        };
        let mut choice: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut widen = |i: usize, width: f64| {
            let (_, hi) = choice.get_or_insert_with(|| (vec![0.0; n], vec![0.0; n]));
            hi[i] = width;
        };
        let AffineReset::Map { matrix, offset } = &reset else {
            b.edge(&e.name, ModeId(e.source), ModeId(e.target), guard, reset);
            continue;
        };
        let (mut matrix, mut offset) = (matrix.clone(), offset.clone());
        for (i, lo, hi) in &e.ranges {
            let what = format!("reset of {}", sys.variables[*i]);
            let (l, h) = (r.affine(&place, &what, lo)?, r.affine(&place, &what, hi)?);
            let range_err = |why| ImportError::Range {
                file: file.to_string(),
                edge: e.name.clone(),
                variable: sys.variables[*i].clone(),
                between: format!("`{lo}` and `{hi}`"),
                why,
            };
            if l.coeffs != h.coeffs {
                return Err(range_err("its width depends on the state"));
            }
            let width = (h.constant - l.constant).next_up();
            if h.constant < l.constant {
                return Err(range_err("the range is empty"));
            }
            // x_i := l(x) + [0, width]: the reset's own image (β = 0) is
            // a choice the file allows.
            matrix[*i] = l.coeffs;
            offset[*i] = l.constant;
            widen(*i, width);
        }
        for (u, lo, hi) in entered {
            matrix[u] = vec![0.0; n];
            offset[u] = lo;
            widen(u, ((hi - lo).next_up()).max(0.0));
        }
        let id = b.edge(
            &e.name,
            ModeId(e.source),
            ModeId(e.target),
            guard,
            AffineReset::Map { matrix, offset },
        );
        if let Some((lo, hi)) = choice {
            b.reset_choice(id, lo, hi);
        }
    }
    for region in &sx.problem.initial {
        let rows = r.region_rows(region);
        for &m in &region.modes {
            // A free input of the mode starts anywhere in its bounds (it
            // may change at once): the box is widened to them and the rows
            // that read it are left out (a larger set).
            let inputs = input_bounds(file, sx, m)?;
            let reads = |h: &Halfspace| inputs.iter().any(|&(u, _, _)| h.normal[u] != 0.0);
            let rows: Vec<Halfspace> = rows.iter().filter(|h| !reads(h)).cloned().collect();
            let (mut lo, mut hi, constraints) =
                split_box_except(file, &sys.variables, rows, &inputs)?;
            for &(u, l, h) in &inputs {
                lo[u] = l;
                hi[u] = h;
            }
            b.initial_set(InitialSet {
                mode: ModeId(m),
                lo,
                hi,
                constraints,
            });
        }
    }
    for region in &sx.problem.forbidden {
        // The forbidden set keeps its strict comparisons (as indices of its
        // rows): the analysis decides them as written.
        let mut strict = Vec::new();
        let mut rows = Vec::new();
        for c in &region.constraints {
            let hs = half_spaces(c);
            if matches!(c.cmp, Cmp::Lt | Cmp::Gt) {
                strict.extend(rows.len()..rows.len() + hs.len());
            }
            rows.extend(hs);
        }
        let set = Polytope { constraints: rows };
        let modes: Vec<Option<ModeId>> = if region.modes.len() == sys.modes.len() {
            vec![None]
        } else {
            region.modes.iter().map(|&m| Some(ModeId(m))).collect()
        };
        for mode in modes {
            b.forbidden_set(ForbiddenSet {
                mode,
                set: set.clone(),
                strict: strict.clone(),
            });
        }
    }
    let model = b.build().map_err(model_err)?;
    Ok(Imported {
        model,
        horizon: sx.problem.time_horizon,
        step: sx.problem.sampling_time,
        max_jumps: sx.problem.iter_max.map(|k| k as usize),
        outputs: sx.problem.output_variables.clone(),
        ignored: sx.problem.ignored.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybrid_automaton::sx::{SxConfig, SxFile};

    fn import(xml: &str, cfg: &str) -> Result<Imported, ImportError> {
        let file = SxFile::parse("m.xml", xml).unwrap();
        let cfg = SxConfig::parse("m.cfg", cfg).unwrap();
        let sx = Model::import(&file, Some(&cfg), None).unwrap();
        from_sx("m.xml", &sx)
    }

    const BALL: &str = r#"<?xml version="1.0"?>
<sspaceex version="0.2" math="SpaceEx">
  <component id="ball">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <location id="1" name="fly">
      <invariant>x &gt;= 0</invariant>
      <flow>x' == v &amp; v' == -9.81</flow>
    </location>
    <transition source="1" target="1">
      <guard>x &lt;= 0 &amp; v &lt; 0</guard>
      <assignment>v := -0.8*v</assignment>
    </transition>
  </component>
</sspaceex>"#;

    #[test]
    fn flows_resets_and_sets_are_read_exactly() {
        let im = import(
            BALL,
            "initially = \"1 <= x <= 2 & v == 0\"\nforbidden = \"x >= 3\"\ntime-horizon = 5\n",
        )
        .unwrap();
        let m = &im.model;
        assert_eq!(m.variables(), ["x", "v"]);
        let f = &m.modes()[0].flow;
        assert_eq!(f.a, vec![vec![0.0, 1.0], vec![0.0, 0.0]]);
        assert_eq!(f.b, vec![0.0, -9.81]);
        assert_eq!(
            m.modes()[0].invariant.constraints,
            vec![Halfspace::new(vec![-1.0, 0.0], 0.0)]
        );
        let e = &m.edges()[0];
        assert_eq!(
            e.reset,
            AffineReset::Map {
                matrix: vec![vec![1.0, 0.0], vec![0.0, -0.8]],
                offset: vec![0.0, 0.0]
            }
        );
        // x <= 0 and the closure v <= 0 of v < 0.
        assert_eq!(e.guard.constraints.len(), 2);
        assert_eq!(m.initial()[0].lo, vec![1.0, 0.0]);
        assert_eq!(m.initial()[0].hi, vec![2.0, 0.0]);
        assert!(m.initial()[0].constraints.constraints.is_empty());
        assert_eq!(m.forbidden()[0].mode, None);
        assert_eq!(im.horizon, Some(5.0));
    }

    #[test]
    fn polyhedral_initial_sets_get_their_exact_box_hull() {
        let init = |text: &str| import(BALL, &format!("initially = \"{text}\"\n"));
        let im = init("x + v <= 1 & x >= 0 & v >= 0").unwrap();
        let s = &im.model.initial()[0];
        assert_eq!(
            (s.lo.clone(), s.hi.clone()),
            (vec![0.0, 0.0], vec![1.0, 1.0])
        );
        // The polytope itself is kept as constraints.
        assert_eq!(s.constraints.constraints.len(), 1);
        // Thin: a triangle of side 5e-8, bounded outward, never inward.
        let im = init("x + v <= 5e-8 & x >= 0 & v >= 0").unwrap();
        let s = &im.model.initial()[0];
        assert!(
            s.hi[0] >= 5e-8 && s.hi[0] <= 5e-8 * (1.0 + 1e-15),
            "{:?}",
            s.hi
        );
        // A slanted strip: 3x - v in [0, 1], v in [0, 2]: x in [0, 1].
        let im = init("3*x - v >= 0 & 3*x - v <= 1 & v >= 0 & v <= 2").unwrap();
        let s = &im.model.initial()[0];
        assert_eq!(s.lo, vec![0.0, 0.0]);
        assert!(
            s.hi[0] >= 1.0 && s.hi[0] < 1.0 + 1e-15 && s.hi[1] == 2.0,
            "{:?}",
            s.hi
        );
        // Third of 1: rounded outward from 1/3 (no double is exact).
        let im = init("3*x + 3*v <= 1 & x >= 0 & v >= 0").unwrap();
        assert!(im.model.initial()[0].hi[0] * 3.0 >= 1.0);
        // Unbounded (x + v <= 1, x >= 0 leaves x above and v below
        // open): still an error.
        let e = init("x + v <= 1 & x >= 0").unwrap_err();
        assert!(e.to_string().contains("`x` has no upper bound"), "{e}");
        // Empty: no vertex, so no box (an error, not a made-up set).
        assert!(init("x + v <= -1 & x >= 0 & v >= 0").is_err());
    }

    #[test]
    fn non_affine_and_unbounded_are_errors_that_say_where() {
        let bad = BALL.replace("v' == -9.81", "v' == -x*v");
        let e = import(&bad, "initially = \"1 <= x <= 2 & v == 0\"\n").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("location `fly`") && text.contains("flow of v") && text.contains("x * v"),
            "{text}"
        );
        let e = import(BALL, "initially = \"1 <= x & v == 0\"\n").unwrap_err();
        assert!(e.to_string().contains("`x` has no upper bound"), "{e}");
        let or = BALL.replace("x &gt;= 0", "x &gt;= 0 | v &gt;= 0");
        let e = import(&or, "initially = \"1 <= x <= 2 & v == 0\"\n").unwrap_err();
        assert!(e.to_string().contains("conjunctions"), "{e}");
    }
}
