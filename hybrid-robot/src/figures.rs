//! SVG figures of a run, like the paper's Figs. 4 and 5:
//!
//! - (a) [`path_figure`]: the path (the targets) and the end-effector track in
//!   three projections (x-y, x-z, y-z, each with equal millimetres per pixel
//!   on both axes) and an oblique 3-D view, with the start and every bending
//!   point marked (`x_k^-` just before bend `k`, `x_k^+` just after, joined by
//!   a dashed line: the jump of the reset `r(q3, q1, x)`);
//! - (b) [`joints_figure`]: the four joint positions (rad) over control
//!   periods, bends marked by vertical lines;
//! - (c) [`error_figure`]: the error norm `|x_tar - x_cur|` over control
//!   periods on bands coloured by the mode of each step, with a legend.
//!
//! Drawn with `plotters`' SVG backend alone (no system fonts: text is left to
//! the SVG viewer). The x axis of (b) and (c) is `PeriodRecord::period`, the
//! control periods elapsed; modes whose steps take no control period (the
//! instantaneous ones, e.g. q4) would make bands of zero width, so each band
//! is drawn at least [`MIN_BAND_FRACTION`] of the axis wide. Points that are
//! not finite are left out of every figure.

use crate::controller::KfMode;
use crate::controller::report::{BendRecord, PeriodRecord, RunReport};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use thiserror::Error;

/// File name of figure (a).
pub const PATH_SVG: &str = "fig-path.svg";
/// File name of figure (b).
pub const JOINTS_SVG: &str = "fig-joints.svg";
/// File name of figure (c).
pub const ERROR_SVG: &str = "fig-error.svg";

/// The narrowest mode band in figure (c), as a fraction of the x axis.
pub const MIN_BAND_FRACTION: f64 = 0.002;

const FONT: &str = "sans-serif";

/// A figure could not be drawn.
#[derive(Debug, Error)]
pub enum FigureError {
    /// The plotting library reported an error.
    #[error("cannot draw figure {figure}: {message}")]
    Draw {
        /// Which figure (`path`, `joints`, `error`).
        figure: &'static str,
        /// What the library said.
        message: String,
    },
}

/// The three figures of a run, as SVG documents.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// (a) path and track.
    pub path: String,
    /// (b) joint positions.
    pub joints: String,
    /// (c) error norm and modes.
    pub error: String,
}

impl Figures {
    /// `(file name, SVG text)` of each figure.
    pub fn files(&self) -> [(&'static str, &str); 3] {
        [
            (PATH_SVG, self.path.as_str()),
            (JOINTS_SVG, self.joints.as_str()),
            (ERROR_SVG, self.error.as_str()),
        ]
    }
}

/// All three figures of `report`.
pub fn render(report: &RunReport) -> Result<Figures, FigureError> {
    Ok(Figures {
        path: path_figure(report)?,
        joints: joints_figure(report)?,
        error: error_figure(report)?,
    })
}

/// The colour (RGB) and the legend name of a mode.
pub fn mode_style(mode: KfMode) -> ([u8; 3], &'static str) {
    match mode {
        KfMode::Q1 => ([255, 187, 120], "q1 JEM (Jacobian estimation)"),
        KfMode::Q2 => ([174, 199, 232], "q2 DSM (differential motion)"),
        KfMode::Q3 => ([255, 152, 150], "q3 BOM (bending)"),
        KfMode::Q4 => ([152, 223, 138], "q4 target reached"),
        KfMode::Q5 => ([199, 199, 199], "q5 task accomplished"),
        KfMode::Q6 => ([127, 127, 127], "q6 infeasible"),
    }
}

const TARGET_COLOUR: RGBColor = RGBColor(230, 0, 180); // the paper's fuchsia
const TRACK_COLOUR: RGBColor = RGBColor(31, 119, 180);
const BEND_COLOUR: RGBColor = RGBColor(214, 39, 40);
const START_COLOUR: RGBColor = RGBColor(44, 160, 44);
const RESET_COLOUR: RGBColor = RGBColor(148, 103, 189);
/// The box of a bend label's character and line, pixels (13 px text,
/// which the SVG writes at about 10.5 px).
const LABEL_CHAR_PX: f64 = 7.5;
const LABEL_H_PX: f64 = 14.0;
const JOINT_COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

fn finite3(p: &[f64; 3]) -> bool {
    p.iter().all(|c| c.is_finite())
}

/// The range of a plot's axis: `[lo, hi]` of the finite `values` (`[0, 1]`
/// when there is none; a flat range widened by 5 % of its value, at least
/// 1), then widened by `pad_fraction` of its span on each side. The one
/// range rule of every figure the workspace draws (the run's figures, the
/// reach set, simulated runs).
///
/// # Examples
///
/// ```
/// use hybrid_robot::figures::axis_range;
///
/// assert_eq!(axis_range([1.0, f64::NAN, 3.0].into_iter(), 0.5), (0.0, 4.0));
/// assert_eq!(axis_range(std::iter::empty(), 0.0), (0.0, 1.0));
/// assert_eq!(axis_range([40.0].into_iter(), 0.0), (38.0, 42.0));
/// ```
pub fn axis_range(values: impl Iterator<Item = f64>, pad_fraction: f64) -> (f64, f64) {
    pad(range_of(values), pad_fraction)
}

/// `[lo, hi]` of the finite values, widened so that it is never empty.
fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        let pad = (lo.abs() * 0.05).max(1.0);
        return (lo - pad, hi + pad);
    }
    (lo, hi)
}

fn pad(r: (f64, f64), fraction: f64) -> (f64, f64) {
    let d = (r.1 - r.0) * fraction;
    (r.0 - d, r.1 + d)
}

/// The legend of every figure (the reachability figure of the command
/// too): upper right, on a white panel of the given opacity, with a black
/// border.
///
/// # Errors
///
/// What the backend reports while drawing.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    opacity: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(opacity))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .draw()
}

fn draw_err<E: std::fmt::Display>(figure: &'static str) -> impl Fn(E) -> FigureError {
    move |e| FigureError::Draw {
        figure,
        message: e.to_string(),
    }
}

/// Track segments: the end-effector positions split at every bending jump
/// (`q3 -> q1`), so the figure does not draw the jump as motion.
fn track_segments(report: &RunReport) -> Vec<Vec<[f64; 3]>> {
    let bend_jumps: Vec<u64> = report
        .trace
        .jumps
        .iter()
        .filter(|j| j.from == KfMode::Q3)
        .map(|j| j.jump)
        .collect();
    let mut segments: Vec<Vec<[f64; 3]>> = vec![Vec::new()];
    let mut prev: Option<&PeriodRecord> = None;
    for s in &report.trace.steps {
        if let Some(p) = prev
            && bend_jumps.iter().any(|&j| p.jump < j && j <= s.jump)
        {
            segments.push(Vec::new());
        }
        if finite3(&s.end_effector)
            && let Some(seg) = segments.last_mut()
        {
            seg.push(s.end_effector);
        }
        prev = Some(s);
    }
    segments.retain(|s| !s.is_empty());
    segments
}

/// Figure (a): path, track and bending points in three projections and an
/// oblique view.
pub fn path_figure(report: &RunReport) -> Result<String, FigureError> {
    let e = draw_err("path");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 1040)).into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let title = format!(
            "{}, {} controller: path and end-effector track (world frame, mm)",
            report.summary.scenario, report.summary.controller_mode
        );
        let root = root.titled(&title, (FONT, 26)).map_err(&e)?;
        let panels = root.split_evenly((2, 2));
        let segments = track_segments(report);
        let targets: Vec<[f64; 3]> = report.path.iter().copied().filter(finite3).collect();
        let bends: Vec<&BendRecord> = BendRecord::made(&report.summary.bends).collect();
        let resets = eq11_resets(report);
        let start = report
            .trace
            .steps
            .first()
            .map(|s| s.end_effector)
            .filter(finite3);
        let all: Vec<[f64; 3]> = targets
            .iter()
            .copied()
            .chain(segments.iter().flatten().copied())
            .chain(
                bends
                    .iter()
                    .flat_map(|b| [b.end_effector_before, b.end_effector_after]),
            )
            .chain(resets.iter().flat_map(|&(a, b)| [a, b]))
            .filter(finite3)
            .collect();
        let views = [
            (0, 1, "x-y projection"),
            (0, 2, "x-z projection"),
            (1, 2, "y-z projection"),
        ];
        for (panel, (i, j, caption)) in panels.iter().zip(views) {
            let data = PathData {
                targets: &targets,
                segments: &segments,
                bends: &bends,
                resets: &resets,
                start,
                all: &all,
            };
            projection_panel(panel, &data, i, j, caption, i == 0 && j == 1).map_err(&e)?;
        }
        if let Some(panel) = panels.get(3) {
            let data = PathData {
                targets: &targets,
                segments: &segments,
                bends: &bends,
                resets: &resets,
                start,
                all: &all,
            };
            oblique_panel(panel, &data).map_err(&e)?;
        }
        root.present().map_err(&e)?;
    }
    Ok(svg)
}

/// The eq. 11 resets of a run: the end effector before and after each
/// `q3 -> q1` jump that moved it (after a bend caused by Q2, the joints that
/// hit a limit are moved towards their middle).
fn eq11_resets(report: &RunReport) -> Vec<([f64; 3], [f64; 3])> {
    report
        .trace
        .jumps
        .iter()
        .filter(|j| j.from == KfMode::Q3 && j.to == KfMode::Q1)
        .map(|j| (j.before.end_effector, j.after.end_effector))
        .filter(|(a, b)| finite3(a) && finite3(b) && a != b)
        .collect()
}

struct PathData<'a> {
    targets: &'a [[f64; 3]],
    segments: &'a [Vec<[f64; 3]>],
    bends: &'a [&'a BendRecord],
    resets: &'a [([f64; 3], [f64; 3])],
    start: Option<[f64; 3]>,
    all: &'a [[f64; 3]],
}

const AXIS_NAMES: [&str; 3] = ["x (mm)", "y (mm)", "z (mm)"];

type DrawResult =
    Result<(), DrawingAreaErrorKind<<SVGBackend<'static> as DrawingBackend>::ErrorType>>;

fn projection_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    d: &PathData<'_>,
    i: usize,
    j: usize,
    caption: &str,
    legend: bool,
) -> DrawResult {
    let area = area.titled(caption, (FONT, 20))?;
    let (w, h) = area.dim_in_pixel();
    let (margin, x_label, y_label) = (12u32, 45u32, 70u32);
    let plot_w = w.saturating_sub(2 * margin + y_label).max(1) as f64;
    let plot_h = h.saturating_sub(2 * margin + x_label).max(1) as f64;
    // equal mm per pixel on both axes
    let (xr, yr) = (
        axis_range(d.all.iter().map(|p| p[i]), 0.08),
        axis_range(d.all.iter().map(|p| p[j]), 0.08),
    );
    let per_px = ((xr.1 - xr.0) / plot_w).max((yr.1 - yr.0) / plot_h);
    let centred = |r: (f64, f64), px: f64| {
        let c = (r.0 + r.1) / 2.0;
        (c - per_px * px / 2.0, c + per_px * px / 2.0)
    };
    let (xr, yr) = (centred(xr, plot_w), centred(yr, plot_h));
    let mut chart = ChartBuilder::on(&area)
        .margin(margin)
        .x_label_area_size(x_label)
        .y_label_area_size(y_label)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .x_desc(AXIS_NAMES[i])
        .y_desc(AXIS_NAMES[j])
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let proj = |p: &[f64; 3]| (p[i], p[j]);
    chart
        .draw_series(
            d.targets
                .iter()
                .map(|p| Circle::new(proj(p), 3, TARGET_COLOUR.filled())),
        )?
        .label("path (targets)")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, TARGET_COLOUR.filled()));
    for (k, seg) in d.segments.iter().enumerate() {
        let anno = chart.draw_series(LineSeries::new(
            seg.iter().map(proj),
            TRACK_COLOUR.stroke_width(2),
        ))?;
        if k == 0 {
            anno.label("end-effector track").legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], TRACK_COLOUR.stroke_width(2))
            });
        }
    }
    if let Some(s) = d.start {
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(proj(&s))
                    + Rectangle::new([(-5, -5), (5, 5)], START_COLOUR.filled()),
            ))?
            .label("start")
            .legend(|(x, y)| {
                Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], START_COLOUR.filled())
            });
    }
    draw_bends_2d(&mut chart, d.bends, &proj, per_px)?;
    if !d.resets.is_empty() {
        for (a, b) in d.resets {
            chart.draw_series(DashedLineSeries::new(
                [proj(a), proj(b)],
                2,
                3,
                RESET_COLOUR.stroke_width(2),
            ))?;
        }
        chart
            .draw_series(d.resets.iter().map(|(_, b)| {
                EmptyElement::at(proj(b))
                    + Rectangle::new([(-4, -4), (4, 4)], RESET_COLOUR.stroke_width(2))
            }))?
            .label("eq. 11 reset (joints at a limit moved towards their middle)")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x + 6, y - 4), (x + 14, y + 4)],
                    RESET_COLOUR.stroke_width(2),
                )
            });
    }
    if legend {
        draw_legend(&mut chart, 0.85)?;
    }
    Ok(())
}

fn draw_bends_2d<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    bends: &[&BendRecord],
    proj: &dyn Fn(&[f64; 3]) -> (f64, f64),
    per_px: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let bends: Vec<&&BendRecord> = bends
        .iter()
        .filter(|b| finite3(&b.end_effector_before) && finite3(&b.end_effector_after))
        .collect();
    if bends.is_empty() {
        return Ok(());
    }
    for b in &bends {
        chart.draw_series(DashedLineSeries::new(
            [proj(&b.end_effector_before), proj(&b.end_effector_after)],
            5,
            4,
            BEND_COLOUR.stroke_width(2),
        ))?;
    }
    chart
        .draw_series(bends.iter().map(|b| {
            EmptyElement::at(proj(&b.end_effector_before))
                + TriangleMarker::new((0, 0), 7, BEND_COLOUR.stroke_width(2))
        }))?
        .label("x_k^- (before a bend)")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BEND_COLOUR.stroke_width(2)));
    chart
        .draw_series(bends.iter().map(|b| {
            EmptyElement::at(proj(&b.end_effector_after))
                + Circle::new((0, 0), 5, BEND_COLOUR.filled())
        }))?
        .label("x_k^+ (after a bend)")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BEND_COLOUR.filled()));
    // Each label goes on the lowest line above its bend where its box
    // (pixels, from the equal mm per pixel of the panel) meets no label
    // placed before it, so that labels of nearby bends (Type 2's at targets
    // 19 and 20) do not overlap.
    let anchors: Vec<(f64, f64)> = bends.iter().map(|b| proj(&b.end_effector_before)).collect();
    let texts: Vec<String> = bends
        .iter()
        .enumerate()
        .map(|(k, b)| format!("k{} ({:?}, target {})", k + 1, b.cause, b.target))
        .collect();
    let mut boxes: Vec<(f64, f64, f64, f64)> = Vec::with_capacity(anchors.len());
    let mut rows: Vec<u32> = Vec::with_capacity(anchors.len());
    for (k, &(x, y)) in anchors.iter().enumerate() {
        let (px, py) = (x / per_px, -y / per_px);
        let w = LABEL_CHAR_PX * texts[k].chars().count() as f64;
        let at = |row: u32| {
            let top = py - 18.0 - f64::from(row) * LABEL_H_PX;
            (px + 8.0, top, px + 8.0 + w, top + LABEL_H_PX)
        };
        let free = |r: &(f64, f64, f64, f64)| {
            boxes
                .iter()
                .all(|o| r.2 <= o.0 || o.2 <= r.0 || r.3 <= o.1 || o.3 <= r.1)
        };
        let row = (0..64).find(|&r| free(&at(r))).unwrap_or(0);
        boxes.push(at(row));
        rows.push(row);
    }
    chart.draw_series((0..bends.len()).map(|k| {
        let lift = 18 + (f64::from(rows[k]) * LABEL_H_PX) as i32;
        EmptyElement::at(anchors[k])
            + Text::new(
                texts[k].clone(),
                (8, -lift),
                (FONT, 13).into_font().color(&BEND_COLOUR),
            )
    }))?;
    Ok(())
}

fn oblique_panel(area: &DrawingArea<SVGBackend<'_>, Shift>, d: &PathData<'_>) -> DrawResult {
    // plotters' 3-D charts have their second axis up: world z goes there.
    let rx = range_of(d.all.iter().map(|p| p[0]));
    let ry = range_of(d.all.iter().map(|p| p[1]));
    let rz = range_of(d.all.iter().map(|p| p[2]));
    let half = [rx, ry, rz]
        .iter()
        .map(|r| (r.1 - r.0) / 2.0)
        .fold(0.0, f64::max)
        * 1.1;
    let cube = |r: (f64, f64)| {
        let c = (r.0 + r.1) / 2.0;
        (c - half)..(c + half)
    };
    let mut chart = ChartBuilder::on(area)
        .caption("oblique view (x, y, z in mm; z up)", (FONT, 20))
        .margin(12)
        .build_cartesian_3d(cube(rx), cube(rz), cube(ry))?;
    chart.with_projection(|mut p| {
        p.yaw = 0.6;
        p.pitch = 0.35;
        p.scale = 0.8;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style((FONT, 11))
        .light_grid_style(RGBColor(235, 235, 235))
        .max_light_lines(3)
        .draw()?;
    let p3 = |p: &[f64; 3]| (p[0], p[2], p[1]);
    let (x0, x1) = (cube(rx).start, cube(rx).end);
    let (z0, z1) = (cube(rz).start, cube(rz).end);
    let (y0, y1) = (cube(ry).start, cube(ry).end);
    let axis_font = (FONT, 15).into_font().color(&BLACK);
    let mid = |a: f64, b: f64| (a + b) / 2.0;
    // axis names beside the tick labels, offset in pixels
    chart.draw_series([
        EmptyElement::at((mid(x0, x1), z0, y1)) + Text::new("x (mm)", (-40, 26), axis_font.clone()),
        EmptyElement::at((x1, z0, mid(y0, y1))) + Text::new("y (mm)", (45, 12), axis_font.clone()),
        EmptyElement::at((x0, z1, y1)) + Text::new("z (mm)", (-30, -24), axis_font),
    ])?;
    chart.draw_series(
        d.targets
            .iter()
            .map(|p| Circle::new(p3(p), 3, TARGET_COLOUR.filled())),
    )?;
    for seg in d.segments {
        chart.draw_series(LineSeries::new(
            seg.iter().map(p3),
            TRACK_COLOUR.stroke_width(2),
        ))?;
    }
    if let Some(s) = d.start {
        chart.draw_series(std::iter::once(
            EmptyElement::at(p3(&s)) + Rectangle::new([(-5, -5), (5, 5)], START_COLOUR.filled()),
        ))?;
    }
    for b in d
        .bends
        .iter()
        .filter(|b| finite3(&b.end_effector_before) && finite3(&b.end_effector_after))
    {
        chart.draw_series(DashedLineSeries::new(
            [p3(&b.end_effector_before), p3(&b.end_effector_after)],
            5,
            4,
            BEND_COLOUR.stroke_width(2),
        ))?;
        chart.draw_series([EmptyElement::at(p3(&b.end_effector_before))
            + TriangleMarker::new((0, 0), 7, BEND_COLOUR.stroke_width(2))])?;
        chart.draw_series([EmptyElement::at(p3(&b.end_effector_after))
            + Circle::new((0, 0), 5, BEND_COLOUR.filled())])?;
    }
    Ok(())
}

fn period_range(report: &RunReport) -> (f64, f64) {
    let r = range_of(report.trace.steps.iter().map(|s| s.period as f64));
    if report.trace.steps.is_empty() {
        r
    } else {
        (r.0.min(0.0), r.1)
    }
}

/// A chart over control periods (x) and a real quantity (y).
type PeriodChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart over control periods, titled by the run's scenario, its
/// controller and `what`: figures (b) and (c).
fn period_chart<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    report: &RunReport,
    what: &str,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<PeriodChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(root)
        .caption(
            format!(
                "{}, {} controller: {what}",
                report.summary.scenario, report.summary.controller_mode
            ),
            (FONT, 24),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
}

/// The mesh of a chart over control periods, its y axis described by
/// `y_desc`, its light lines drawn in `light`.
fn period_mesh<DB: DrawingBackend>(
    chart: &mut PeriodChart<'_, DB>,
    y_desc: &str,
    light: ShapeStyle,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_mesh()
        .x_desc("control period")
        .y_desc(y_desc)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(light)
        .draw()
}

/// Figure (b): joint positions over control periods.
pub fn joints_figure(report: &RunReport) -> Result<String, FigureError> {
    let e = draw_err("joints");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let steps = &report.trace.steps;
        let xr = period_range(report);
        let yr = axis_range(steps.iter().flat_map(|s| s.joints.iter().copied()), 0.08);
        let mut chart = period_chart(&root, report, "joint positions", xr, yr).map_err(&e)?;
        period_mesh(
            &mut chart,
            "joint position (rad)",
            RGBColor(235, 235, 235).into(),
        )
        .map_err(&e)?;
        for b in BendRecord::made(&report.summary.bends) {
            let x = b.period as f64;
            chart
                .draw_series(DashedLineSeries::new(
                    [(x, yr.0), (x, yr.1)],
                    6,
                    4,
                    BEND_COLOUR.stroke_width(1),
                ))
                .map_err(&e)?;
        }
        if BendRecord::made(&report.summary.bends).next().is_some() {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(&e)?
                .label("bending operation")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], BEND_COLOUR.stroke_width(1))
                });
        }
        for (k, colour) in JOINT_COLOURS.iter().enumerate() {
            chart
                .draw_series(LineSeries::new(
                    steps
                        .iter()
                        .filter(|s| s.joints[k].is_finite())
                        .map(|s| (s.period as f64, s.joints[k])),
                    colour.stroke_width(2),
                ))
                .map_err(&e)?
                .label(format!("theta{}", k + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        draw_legend(&mut chart, 0.85).map_err(&e)?;
        root.present().map_err(&e)?;
    }
    Ok(svg)
}

/// One band of figure (c): a run of consecutive steps in the same mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeBand {
    /// The mode.
    pub mode: KfMode,
    /// First period of the band.
    pub start: f64,
    /// End of the band (the first period of the next band).
    pub end: f64,
}

/// The mode bands of figure (c): consecutive steps in one mode make one
/// band from its first step's period to the next band's first period (the
/// last band ends at its last step's period); a band narrower than
/// `min_width` is widened to it.
pub fn mode_bands(steps: &[PeriodRecord], min_width: f64) -> Vec<ModeBand> {
    let mut bands: Vec<ModeBand> = Vec::new();
    for s in steps {
        let x = s.period as f64;
        match bands.last_mut() {
            Some(b) if b.mode == s.mode => b.end = x,
            _ => {
                if let Some(b) = bands.last_mut() {
                    b.end = x;
                }
                bands.push(ModeBand {
                    mode: s.mode,
                    start: x,
                    end: x,
                });
            }
        }
    }
    for b in &mut bands {
        if b.end - b.start < min_width {
            b.end = b.start + min_width;
        }
    }
    bands
}

/// Figure (c): error norm over control periods, on bands coloured by mode.
pub fn error_figure(report: &RunReport) -> Result<String, FigureError> {
    let e = draw_err("error");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let steps = &report.trace.steps;
        let xr = period_range(report);
        let top = range_of(steps.iter().map(|s| s.error_mm)).1.max(0.0) * 1.08;
        let yr = (0.0, if top > 0.0 { top } else { 1.0 });
        let mut chart = period_chart(&root, report, "error norm and modes", xr, yr).map_err(&e)?;
        let bands = mode_bands(steps, (xr.1 - xr.0) * MIN_BAND_FRACTION);
        let mut modes: Vec<KfMode> = bands.iter().map(|b| b.mode).collect();
        modes.sort_unstable();
        modes.dedup();
        for mode in &modes {
            let ([r, g, b], name) = mode_style(*mode);
            let colour = RGBColor(r, g, b);
            chart
                .draw_series(bands.iter().filter(|b| b.mode == *mode).map(|b| {
                    Rectangle::new([(b.start, yr.0), (b.end, yr.1)], colour.mix(0.55).filled())
                }))
                .map_err(&e)?
                .label(name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], colour.filled())
                });
        }
        period_mesh(
            &mut chart,
            "error norm |x_tar - x_cur| (mm)",
            RGBColor(225, 225, 225).mix(0.6).into(),
        )
        .map_err(&e)?;
        chart
            .draw_series(LineSeries::new(
                steps
                    .iter()
                    .filter(|s| s.error_mm.is_finite())
                    .map(|s| (s.period as f64, s.error_mm)),
                BLACK.stroke_width(2),
            ))
            .map_err(&e)?
            .label("error norm")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        draw_legend(&mut chart, 0.9).map_err(&e)?;
        root.present().map_err(&e)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(period: u64, mode: &str) -> PeriodRecord {
        PeriodRecord {
            period,
            jump: 0,
            mode: KfMode::from_id(mode).unwrap(),
            target: 1,
            joints: [0.0; 4],
            end_effector: [0.0; 3],
            target_position: [0.0; 3],
            error_mm: 1.0,
        }
    }

    #[test]
    fn bands_cover_runs_of_one_mode_and_touch() {
        let steps = [
            step(0, "q1"),
            step(0, "q1"),
            step(1, "q2"),
            step(5, "q2"),
            step(5, "q4"),
            step(6, "q2"),
            step(9, "q2"),
        ];
        let b = mode_bands(&steps, 0.0);
        let got: Vec<(&str, f64, f64)> = b.iter().map(|b| (b.mode.id(), b.start, b.end)).collect();
        assert_eq!(
            got,
            vec![
                ("q1", 0.0, 1.0),
                ("q2", 1.0, 5.0),
                ("q4", 5.0, 6.0),
                ("q2", 6.0, 9.0)
            ]
        );
        let b = mode_bands(&[step(3, "q4"), step(3, "q2")], 0.5);
        assert_eq!((b[0].start, b[0].end), (3.0, 3.5), "widened");
    }

    #[test]
    fn ranges_are_never_empty_and_skip_non_finite_values() {
        assert_eq!(
            range_of([f64::NAN, 2.0, f64::INFINITY, 4.0].into_iter()),
            (2.0, 4.0)
        );
        assert_eq!(range_of(std::iter::empty()), (0.0, 1.0));
        let (lo, hi) = range_of([5.0].into_iter());
        assert!(lo < 5.0 && hi > 5.0);
    }
}
