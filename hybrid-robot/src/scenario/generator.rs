//! The path generators of a scenario (`line`, `square`, `circle`,
//! `figure8`); the exact geometry is in the module docs of [`super`].

use serde::Serialize;

/// A planar closed shape: a square, a circle or a figure-8.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedShape {
    /// Centre (for the figure-8: the crossing point), world mm.
    pub centre: [f64; 3],
    /// Side of the square, diameter of the circle, diameter of each loop of
    /// the figure-8, mm.
    pub size: f64,
    /// Normal of the plane (any length but zero).
    pub normal: [f64; 3],
    /// Number of distinct targets.
    pub points: usize,
    /// Repeat the first target at the end.
    pub closed: bool,
}

/// One path generator (see the module docs for the exact geometry).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Generator {
    /// A straight segment, both ends included.
    Line {
        /// First target, world mm.
        from: [f64; 3],
        /// Last target, world mm.
        to: [f64; 3],
        /// Number of targets (>= 2).
        points: usize,
    },
    /// A square, counter-clockwise from the `-u -v` corner.
    Square(ClosedShape),
    /// A circle, counter-clockwise from `centre + size/2 u`.
    Circle(ClosedShape),
    /// Two touching loops, starting at the crossing.
    Figure8(ClosedShape),
}

/// The in-plane axes `(u, v)` of a plane with normal `n` (see the module
/// docs); `None` when `n` is zero or not finite.
pub fn plane_axes(n: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
    let norm = dot(n, n).sqrt();
    if !norm.is_finite() || norm < 1e-12 {
        return None;
    }
    let n = scale(n, 1.0 / norm);
    let mut axis = 0;
    for i in 1..3 {
        if n[i].abs() < n[axis].abs() {
            axis = i;
        }
    }
    let mut e = [0.0; 3];
    e[axis] = 1.0;
    let u = sub(e, scale(n, dot(e, n)));
    let u = scale(u, 1.0 / dot(u, u).sqrt());
    let v = cross(n, u);
    Some((u, v))
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// `c + a u + b v`.
fn in_plane(c: [f64; 3], u: [f64; 3], v: [f64; 3], a: f64, b: f64) -> [f64; 3] {
    add(c, add(scale(u, a), scale(v, b)))
}

impl Generator {
    /// The number of targets this generator produces.
    pub fn len(&self) -> usize {
        match self {
            Generator::Line { points, .. } => *points,
            Generator::Square(s) | Generator::Circle(s) | Generator::Figure8(s) => {
                s.points + usize::from(s.closed)
            }
        }
    }

    /// `true` when it produces no target (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The targets, world mm, in tracking order.
    pub fn targets(&self) -> Vec<[f64; 3]> {
        use std::f64::consts::TAU;
        let shape = match self {
            Generator::Line { from, to, points } => {
                let n = *points;
                let d = sub(*to, *from);
                return (0..n)
                    .map(|k| {
                        let s = if n > 1 {
                            k as f64 / (n - 1) as f64
                        } else {
                            0.0
                        };
                        add(*from, scale(d, s))
                    })
                    .collect();
            }
            Generator::Square(s) | Generator::Circle(s) | Generator::Figure8(s) => s,
        };
        let Some((u, v)) = plane_axes(shape.normal) else {
            return Vec::new();
        };
        let (c, size, n) = (shape.centre, shape.size, shape.points);
        let r = size / 2.0;
        let mut out: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let s = k as f64 / n as f64; // fraction of the whole curve
                match self {
                    Generator::Square(_) => {
                        let along = 4.0 * s; // sides travelled
                        let side = (along.floor() as usize).min(3);
                        let t = (along - side as f64) * size;
                        let (a, b) = match side {
                            0 => (-r + t, -r),
                            1 => (r, -r + t),
                            2 => (r - t, r),
                            _ => (-r, r - t),
                        };
                        in_plane(c, u, v, a, b)
                    }
                    Generator::Circle(_) => {
                        let phi = TAU * s;
                        in_plane(c, u, v, r * phi.cos(), r * phi.sin())
                    }
                    _ => {
                        let sigma = 2.0 * s;
                        if sigma < 1.0 {
                            let phi = std::f64::consts::PI + TAU * sigma;
                            in_plane(c, u, v, r + r * phi.cos(), r * phi.sin())
                        } else {
                            let phi = -TAU * (sigma - 1.0);
                            in_plane(c, u, v, -r + r * phi.cos(), r * phi.sin())
                        }
                    }
                }
            })
            .collect();
        if shape.closed
            && let Some(first) = out.first().copied()
        {
            out.push(first);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }

    #[test]
    fn plane_axes_are_orthonormal_and_right_handed() {
        for n in [
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            [1.0, 1.0, 1.0],
            [-0.3, 0.2, 5.0],
        ] {
            let (u, v) = plane_axes(n).unwrap();
            let nn = scale(n, 1.0 / norm(n));
            assert!((norm(u) - 1.0).abs() < 1e-12);
            assert!((norm(v) - 1.0).abs() < 1e-12);
            assert!(dot(u, v).abs() < 1e-12 && dot(u, nn).abs() < 1e-12);
            let w = cross(u, v);
            assert!(norm(sub(w, nn)) < 1e-12, "u x v = n");
        }
        assert_eq!(
            plane_axes([1.0, 0.0, 0.0]),
            Some(([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]))
        );
        assert!(plane_axes([0.0, 0.0, 0.0]).is_none());
    }
}
