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
use hybrid_automaton::sx::{Region, SxFlow, SxModel};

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

/// The box of the single-variable rows of `rows` and the other rows.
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

/// The affine model of an imported SX model (`file` names it in errors).
pub fn from_sx(file: &str, sx: &SxModel) -> Result<Imported, ImportError> {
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
    for m in &sys.modes {
        let place = format!("location `{}`", m.name);
        let invariant = r.condition(&place, "invariant", &m.invariant)?;
        match &m.flow {
            SxFlow::Urgent => {
                b.urgent_mode(&m.name, invariant);
            }
            SxFlow::Map { .. } => {
                return Err(ImportError::DiscreteTime {
                    file: file.to_string(),
                    mode: m.name.clone(),
                });
            }
            SxFlow::Ode(rhs) => {
                let mut a = Vec::with_capacity(n);
                let mut c = Vec::with_capacity(n);
                for (i, e) in rhs.iter().enumerate() {
                    let f = r.affine(&place, &format!("flow of {}", sys.variables[i]), e)?;
                    a.push(f.coeffs);
                    c.push(f.constant);
                }
                b.mode(&m.name, AffineFlow::new(a, c), invariant);
            }
        }
    }
    for e in &sys.edges {
        let place = format!("transition `{}`", e.name);
        let guard = r.condition(&place, "guard", &e.guard)?;
        let reset = if e.reset.is_empty() {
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
        b.edge(&e.name, ModeId(e.source), ModeId(e.target), guard, reset);
    }
    for region in &sx.problem.initial {
        let rows = r.region_rows(region);
        let (lo, hi, constraints) = split_box(file, &sys.variables, rows)?;
        for &m in &region.modes {
            b.initial_set(InitialSet {
                mode: ModeId(m),
                lo: lo.clone(),
                hi: hi.clone(),
                constraints: constraints.clone(),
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
        let sx = SxModel::import(&file, Some(&cfg), None).unwrap();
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
