//! Affine resets `x' = A x + c` as data the verifier can read.
//!
//! A [`Reset::new`] is an opaque Rust function: the verifier can only try it
//! on concrete states. A [`Reset::affine`] carries its matrix and offset, so
//! that the jump-consistency check decides by linear programming whether
//! the reset maps the guard (within the source invariant) into the target
//! invariant. The executor applies the same map, through
//! [`AffineMap::apply_into`], so that what is checked is what runs.

use super::atom::{RealVector, default_names, write_terms};
use super::error::BuildError;
use super::flow::Reset;
use std::cell::RefCell;
use std::fmt;
use std::sync::Arc;

thread_local! {
    /// Scratch of the affine resets, so that a jump does not allocate.
    static SCRATCH: RefCell<(Vec<f64>, Vec<f64>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// The map `x' = A x + c` on the state's reals (`A` square, one row per real).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineMap {
    rows: Vec<Vec<f64>>,
    offset: Vec<f64>,
}

impl AffineMap {
    /// The map with matrix `rows` (row `i` gives the new value of real `i`)
    /// and offset `offset`. The builder checks that it is square, finite and
    /// of the state's length.
    pub fn new(rows: Vec<Vec<f64>>, offset: Vec<f64>) -> AffineMap {
        AffineMap { rows, offset }
    }

    /// The identity on `n` reals.
    pub fn identity(n: usize) -> AffineMap {
        let rows = (0..n)
            .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
            .collect();
        AffineMap {
            rows,
            offset: vec![0.0; n],
        }
    }

    /// The matrix, row by row.
    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    /// The offset `c`.
    pub fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// Number of reals it maps.
    pub fn len(&self) -> usize {
        self.offset.len()
    }

    /// `true` for a map of no reals.
    pub fn is_empty(&self) -> bool {
        self.offset.is_empty()
    }

    /// Writes `A x + c` into `out` (cleared first). Row `i` is summed left
    /// to right and `c_i` added last: the one evaluation used by the
    /// executor and the verifier alike.
    pub fn apply_into(&self, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.offset.len()).map(|i| self.apply_row(i, x)));
    }

    /// Row `i` of `A x + c`, evaluated as [`AffineMap::apply_into`] does.
    pub fn apply_row(&self, i: usize, x: &[f64]) -> f64 {
        let s: f64 = self.rows[i].iter().zip(x).map(|(a, x)| a * x).sum();
        s + self.offset[i]
    }

    /// `A x + c`.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.offset.len());
        self.apply_into(x, &mut out);
        out
    }

    /// `None` when the map is usable on `n` reals, else why not.
    pub(crate) fn problem(&self, n: usize) -> Option<String> {
        if self.offset.len() != n {
            return Some(format!(
                "the offset has {} entries but the state has {n} reals",
                self.offset.len()
            ));
        }
        if self.rows.len() != n {
            return Some(format!(
                "the matrix has {} rows but the state has {n} reals",
                self.rows.len()
            ));
        }
        if let Some(i) = self.rows.iter().position(|r| r.len() != n) {
            return Some(format!(
                "row {i} of the matrix has {} entries but the state has {n} reals",
                self.rows[i].len()
            ));
        }
        if self
            .rows
            .iter()
            .flatten()
            .chain(&self.offset)
            .any(|v| !v.is_finite())
        {
            return Some("the map has a non-finite entry".to_string());
        }
        None
    }

    /// The map as assignments with the given names (`v := -0.8 v; t := 0`),
    /// leaving out reals it keeps; `id` when it keeps them all.
    pub fn named<'a>(&'a self, names: &'a [String]) -> impl fmt::Display + 'a {
        NamedMap { m: self, names }
    }
}

struct NamedMap<'a> {
    m: &'a AffineMap,
    names: &'a [String],
}

impl fmt::Display for NamedMap<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut any = false;
        for (i, (row, &c)) in self.m.rows.iter().zip(&self.m.offset).enumerate() {
            let keeps = c == 0.0
                && row
                    .iter()
                    .enumerate()
                    .all(|(j, &a)| a == if i == j { 1.0 } else { 0.0 });
            if keeps {
                continue;
            }
            if any {
                f.write_str("; ")?;
            }
            any = true;
            match self.names.get(i) {
                Some(n) => write!(f, "{n} := ")?,
                None => write!(f, "x{i} := ")?,
            }
            let zero_row = row.iter().all(|&a| a == 0.0);
            if zero_row {
                write!(f, "{c}")?;
            } else {
                write_terms(f, row, self.names)?;
                if c > 0.0 {
                    write!(f, " + {c}")?;
                } else if c < 0.0 {
                    write!(f, " - {}", -c)?;
                }
            }
        }
        if !any {
            f.write_str("id")?;
        }
        Ok(())
    }
}

/// What the verifier can read of a reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ResetKind {
    /// The identity.
    Identity,
    /// An affine map `x' = A x + c` ([`Reset::affine`]).
    Affine,
    /// Affine in some of the reals only ([`Reset::partly_affine`]).
    PartlyAffine,
    /// An opaque function: the verifier can only try it on states.
    Opaque,
}

/// `reset` checked against the state (`names`, or `dim` reals when the
/// model names none) and, when it is affine and unnamed, named by its
/// assignments.
pub(crate) fn checked<X>(
    mut reset: Reset<X>,
    label: &str,
    names: Option<&[String]>,
    dim: Option<usize>,
) -> Result<Reset<X>, BuildError> {
    let Some(map) = reset.affine.clone() else {
        return Ok(reset);
    };
    let n = names.map(<[String]>::len).or(dim);
    let problem = match n {
        Some(n) => map.problem(n),
        None => Some("the model's number of reals is not known: declare its variables".to_string()),
    };
    if let Some(reason) = problem {
        return Err(BuildError::BadReset {
            label: label.to_string(),
            reason,
        });
    }
    if reset.name.is_empty() {
        let shown = names
            .map(<[String]>::to_vec)
            .unwrap_or_else(|| default_names(map.len()));
        reset.name = map.named(&shown).to_string();
    }
    Ok(reset)
}

impl<X> Reset<X> {
    /// The affine reset `x' = A x + c` on the state's reals. Its name is
    /// written from the map with the model's variable names when the
    /// automaton is built (`v := -0.8 v`), unless set with
    /// [`Reset::named`].
    pub fn affine(map: AffineMap) -> Self
    where
        X: RealVector + 'static,
    {
        let map = Arc::new(map);
        let m = map.clone();
        let mut r = Reset::new("", move |x: &mut X| {
            SCRATCH.with(|s| {
                let (from, to) = &mut *s.borrow_mut();
                x.reals_into(from);
                m.apply_into(from, to);
                x.set_reals(to);
            })
        });
        r.affine = Some(map);
        r
    }

    /// A reset `f` that is affine in some of the reals: row `i` of `map`
    /// is the new value of real `i` where `known[i]`, and `f` must compute
    /// those rows as [`AffineMap::apply_row`] does (the other rows of `map`
    /// are not read). The verifier pulls a linear target invariant back
    /// through the known rows when the invariant reads only those reals.
    pub fn partly_affine(
        name: &str,
        map: AffineMap,
        known: Vec<bool>,
        f: impl Fn(&mut X) + Send + Sync + 'static,
    ) -> Self {
        let mut r = Reset::new(name, f);
        r.partial = Some(Arc::new((map, known)));
        r
    }

    /// What the verifier can read of it.
    pub fn kind(&self) -> ResetKind {
        if self.is_identity() {
            ResetKind::Identity
        } else {
            match self.affine_rows() {
                Some((_, None)) => ResetKind::Affine,
                Some((_, Some(_))) => ResetKind::PartlyAffine,
                None => ResetKind::Opaque,
            }
        }
    }

    /// The rows of the reset known as affine data: the whole map of a
    /// [`Reset::affine`] (`None` for which rows: all of them), or the known
    /// rows of a [`Reset::partly_affine`].
    pub(crate) fn affine_rows(&self) -> Option<(&AffineMap, Option<&[bool]>)> {
        match (&self.affine, &self.partial) {
            (Some(m), _) => Some((m, None)),
            (None, Some(p)) => Some((&p.0, Some(&p.1))),
            (None, None) => None,
        }
    }

    /// The affine map of a reset built with [`Reset::affine`] (the identity
    /// reports `None` here; see [`Reset::is_identity`]).
    pub fn affine_map(&self) -> Option<&AffineMap> {
        self.affine.as_deref()
    }

    /// The same reset under another name.
    #[must_use]
    pub fn named(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn applies_rows_then_offset() {
        let m = AffineMap::new(vec![vec![-0.5, 0.0], vec![1.0, 1.0]], vec![0.0, 2.0]);
        assert_eq!(m.apply(&[2.0, 3.0]), vec![-1.0, 7.0]);
        assert!(m.problem(2).is_none());
        assert!(m.problem(3).is_some());
        let names = vec!["v".to_string(), "t".to_string()];
        assert_eq!(m.named(&names).to_string(), "v := -0.5 v; t := v + t + 2");
        assert_eq!(AffineMap::identity(2).named(&names).to_string(), "id");
    }

    #[test]
    fn the_reset_runs_the_map() {
        let r: Reset<[f64; 2]> = Reset::affine(AffineMap::new(
            vec![vec![0.0, 1.0], vec![1.0, 0.0]],
            vec![1.0, 0.0],
        ));
        let mut x = [1.0, 5.0];
        r.apply(&mut x);
        assert_eq!(x, [6.0, 1.0]);
        assert!(r.affine_map().is_some());
        assert_eq!(r.named("swap").name(), "swap");
    }
}
