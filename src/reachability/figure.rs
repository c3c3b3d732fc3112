//! The figure of `reach`: the flowpipe projected onto two variables (each
//! group of consecutive sets of a flowpipe drawn as the polygon of its
//! template hull in 16 directions, which contains every state of the
//! group), or one variable over time (each group as its box), coloured by
//! mode; the forbidden set where it is a region of the plotted variables;
//! simulated runs on top, and the counterexample in red.

use hybrid_analysis::reach::{
    AffineModel, Polytope, ReachOptions, ReachReport, Segment, Trajectory, projection,
};
use hybrid_robot::figures::{axis_range, draw_legend};
use plotters::prelude::*;

const FONT: &str = "sans-serif";
/// Polygons drawn at most (consecutive sets of a flowpipe are merged into
/// one hull above that).
pub const MAX_POLYGONS: usize = 1500;
/// Directions of each polygon's template hull.
pub const DIRECTIONS: usize = 16;

const MODE_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];
const FORBIDDEN: RGBColor = RGBColor(214, 39, 40);

/// Groups of consecutive segments of one flowpipe, at most
/// [`MAX_POLYGONS`] in all.
fn groups(r: &ReachReport) -> Vec<Vec<&Segment>> {
    let per = r.segments.len().div_ceil(MAX_POLYGONS).max(1);
    let mut out: Vec<Vec<&Segment>> = Vec::new();
    for s in &r.segments {
        match out.last_mut() {
            Some(g) if g.len() < per && g[0].flowpipe == s.flowpipe => g.push(s),
            _ => out.push(vec![s]),
        }
    }
    out
}

/// The part of the rectangle `[x0, x1] × [y0, y1]` inside `p`, if `p`
/// constrains only variables `i` and `j` (`j = None`: `i` over time, the
/// time axis unconstrained).
fn clip(p: &Polytope, i: usize, j: Option<usize>, rect: [f64; 4]) -> Option<Vec<(f64, f64)>> {
    let mut poly = vec![
        (rect[0], rect[2]),
        (rect[1], rect[2]),
        (rect[1], rect[3]),
        (rect[0], rect[3]),
    ];
    for h in &p.constraints {
        let (a, b) = match j {
            Some(j) => (h.normal[i], h.normal[j]),
            None => (0.0, h.normal[i]),
        };
        let others = h
            .normal
            .iter()
            .enumerate()
            .any(|(k, v)| *v != 0.0 && k != i && Some(k) != j);
        if others {
            return None;
        }
        let inside = |q: &(f64, f64)| a * q.0 + b * q.1 <= h.offset;
        let mut next = Vec::new();
        for k in 0..poly.len() {
            let (p0, p1) = (poly[k], poly[(k + 1) % poly.len()]);
            if inside(&p0) {
                next.push(p0);
            }
            if inside(&p0) != inside(&p1) {
                let f0 = a * p0.0 + b * p0.1 - h.offset;
                let f1 = a * p1.0 + b * p1.1 - h.offset;
                let t = f0 / (f0 - f1);
                next.push((p0.0 + t * (p1.0 - p0.0), p0.1 + t * (p1.1 - p0.1)));
            }
        }
        poly = next;
        if poly.is_empty() {
            return Some(poly);
        }
    }
    Some(poly)
}

/// The figure as an SVG document. `vars` holds one or two variable
/// indices; `runs` are drawn in black, `cex` in red.
pub fn reach_figure(
    model: &AffineModel,
    r: &ReachReport,
    opts: &ReachOptions,
    vars: &[usize],
    runs: &[Trajectory],
    cex: Option<&Trajectory>,
) -> Result<String, String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let (i, j) = match vars {
        [i] => (*i, None),
        [i, j, ..] => (*i, Some(*j)),
        [] => (0, (model.dim() > 1).then_some(1)),
    };
    let names = model.variables();
    let groups = groups(r);
    // Shapes in plot coordinates, each with its mode.
    let shapes: Vec<(usize, Vec<(f64, f64)>)> = groups
        .iter()
        .map(|g| {
            let pts = match j {
                Some(j) => projection(g, i, j, DIRECTIONS),
                None => {
                    let (t0, t1) = (g[0].t_lo, g[g.len() - 1].t_hi.min(opts.horizon));
                    let lo = g.iter().map(|s| s.lo[i]).fold(f64::INFINITY, f64::min);
                    let hi = g.iter().map(|s| s.hi[i]).fold(f64::NEG_INFINITY, f64::max);
                    vec![(t0, lo), (t1, lo), (t1, hi), (t0, hi)]
                }
            };
            (g[0].mode.0, pts)
        })
        .filter(|(_, p)| p.len() >= 3 && p.iter().all(|q| q.0.is_finite() && q.1.is_finite()))
        .collect();
    let point = |t: f64, x: &[f64]| match j {
        Some(j) => (x[i], x[j]),
        None => (t, x[i]),
    };
    let all_runs = runs.iter().chain(cex);
    let xs = shapes
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.0))
        .chain(
            all_runs
                .clone()
                .flat_map(|t| t.points.iter().map(|p| point(p.t, &p.x).0)),
        );
    let ys = shapes
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.1))
        .chain(all_runs.flat_map(|t| t.points.iter().map(|p| point(p.t, &p.x).1)));
    let (xr, yr) = (axis_range(xs, 0.06), axis_range(ys, 0.06));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let view = match j {
            Some(j) => format!("{} and {}", names[i], names[j]),
            None => format!("{} over time", names[i]),
        };
        let title = format!(
            "{}: {} — {} sets, {} jumps ({view})",
            model.name(),
            r.verdict.name(),
            r.segments.len(),
            r.jumps.len()
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(match j {
                Some(_) => names[i].as_str(),
                None => "t",
            })
            .y_desc(match j {
                Some(j) => names[j].as_str(),
                None => names[i].as_str(),
            })
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(|x| e(&x))?;
        let rect = [xr.0, xr.1, yr.0, yr.1];
        for (k, f) in model.forbidden().iter().enumerate() {
            if let Some(poly) = clip(&f.set, i, j, rect).filter(|p| p.len() >= 3) {
                let anno = chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly,
                        FORBIDDEN.mix(0.18).filled(),
                    )))
                    .map_err(|x| e(&x))?;
                if k == 0 {
                    anno.label("forbidden").legend(|(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 16, y + 5)], FORBIDDEN.mix(0.3).filled())
                    });
                }
            }
        }
        let mut labelled = vec![false; model.modes().len()];
        for (m, pts) in &shapes {
            let c = MODE_COLOURS[m % MODE_COLOURS.len()];
            chart
                .draw_series(std::iter::once(Polygon::new(
                    pts.clone(),
                    c.mix(0.25).filled(),
                )))
                .map_err(|x| e(&x))?;
            let mut outline = pts.clone();
            outline.push(pts[0]);
            let anno = chart
                .draw_series(std::iter::once(PathElement::new(
                    outline,
                    c.mix(0.6).stroke_width(1),
                )))
                .map_err(|x| e(&x))?;
            if !labelled[*m] {
                labelled[*m] = true;
                let name = format!("mode {}", model.modes()[*m].name);
                anno.label(name).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 16, y + 5)], c.mix(0.5).filled())
                });
            }
        }
        let mut draw_run =
            |t: &Trajectory, style: ShapeStyle, label: Option<&str>| -> Result<(), String> {
                // Split at jumps: a reset is not motion.
                let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for w in t.points.windows(2) {
                    if let Some(p) = pieces.last_mut()
                        && p.is_empty()
                    {
                        p.push(point(w[0].t, &w[0].x));
                    }
                    if w[0].t == w[1].t && w[0].x != w[1].x || w[0].mode != w[1].mode {
                        pieces.push(Vec::new());
                    } else if let Some(p) = pieces.last_mut() {
                        p.push(point(w[1].t, &w[1].x));
                    }
                }
                for (k, p) in pieces.into_iter().filter(|p| p.len() >= 2).enumerate() {
                    let anno = chart
                        .draw_series(LineSeries::new(p, style))
                        .map_err(|x| e(&x))?;
                    if k == 0
                        && let Some(l) = label
                    {
                        let s = style;
                        anno.label(l)
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], s));
                    }
                }
                Ok(())
            };
        for (k, t) in runs.iter().enumerate() {
            draw_run(
                t,
                BLACK.mix(0.8).stroke_width(1),
                (k == 0).then_some("simulated runs"),
            )?;
        }
        if let Some(t) = cex {
            draw_run(t, FORBIDDEN.stroke_width(3), Some("counterexample"))?;
            if let Some(last) = t.points.last() {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        point(last.t, &last.x),
                        6,
                        FORBIDDEN.filled(),
                    )))
                    .map_err(|x| e(&x))?;
            }
        }
        draw_legend(&mut chart, 0.85).map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}
