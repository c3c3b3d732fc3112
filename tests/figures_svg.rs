//! The figures are real SVG documents with the expected panels and series
//! (checked on a synthetic report built in the test, no controller needed).
//! Set `FIGURES_OUT=DIR` to also keep a copy of them there for a look.

mod figures_support;

use hybrid_robot::controller::KfMode;
use hybrid_robot::controller::report::{RunReport, TraceRecord};
use hybrid_robot::figures::{self, mode_bands, mode_style};

fn parse(svg: &str) -> roxmltree::Document<'_> {
    let doc = roxmltree::Document::parse(svg).expect("the SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    assert!(root.attribute("width").is_some() && root.attribute("viewBox").is_some());
    doc
}

fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

fn elements<'a>(
    doc: &'a roxmltree::Document<'a>,
    tag: &'a str,
    attr: &'a str,
    value: &'a str,
) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute(attr) == Some(value))
        .collect()
}

fn points(node: &roxmltree::Node<'_, '_>) -> Vec<(f64, f64)> {
    node.attribute("points")
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|p| {
            let (x, y) = p.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2])
}

#[test]
fn the_three_figures_are_written_as_files_that_parse_as_svg() {
    let f = figures::render(&figures_support::report(true)).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let kept = std::env::var_os("FIGURES_OUT").map(std::path::PathBuf::from);
    let mut names = Vec::new();
    for (name, svg) in f.files() {
        let file = tmp.path().join(name);
        std::fs::write(&file, svg).unwrap();
        let back = std::fs::read_to_string(&file).unwrap();
        assert_eq!(back, svg, "{name} round-trips");
        let doc = parse(&back);
        assert!(
            doc.descendants().filter(|n| n.is_element()).count() > 20,
            "{name} draws something"
        );
        if let Some(dir) = &kept {
            std::fs::write(dir.join(name), svg).unwrap();
        }
        names.push(name);
    }
    assert_eq!(names, ["fig-path.svg", "fig-joints.svg", "fig-error.svg"]);
}

#[test]
fn path_figure_has_three_projections_an_oblique_view_and_the_bends() {
    let r = figures_support::report(true);
    let svg = figures::path_figure(&r).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    for caption in ["x-y projection", "x-z projection", "y-z projection"] {
        assert_eq!(t.iter().filter(|s| *s == caption).count(), 1, "{caption}");
    }
    assert!(t.iter().any(|s| s.starts_with("oblique view")));
    for axis in ["x (mm)", "y (mm)", "z (mm)"] {
        // two projections use each axis, and the oblique view names it once
        assert_eq!(t.iter().filter(|s| *s == axis).count(), 3, "{axis}");
    }
    // every target in each of the four panels, plus one in the legend
    let targets = elements(&doc, "circle", "fill", "#E600B4");
    assert_eq!(targets.len(), 4 * r.path.len() + 1);
    // the track is split at each bend: bends + 1 pieces per panel, + legend
    let track: Vec<_> = elements(&doc, "polyline", "stroke", "#1F77B4")
        .into_iter()
        .filter(|n| n.attribute("stroke-width") == Some("2"))
        .collect();
    assert_eq!(r.summary.bends.len(), 4);
    assert_eq!(track.len(), 4 * (r.summary.bends.len() + 1) + 1);
    for (k, b) in r.summary.bends.iter().enumerate() {
        let label = format!("k{} ({:?}, target {})", k + 1, b.cause, b.target);
        assert_eq!(t.iter().filter(|s| **s == label).count(), 3, "{label}");
    }
    for legend in [
        "path (targets)",
        "end-effector track",
        "x_k^- (before a bend)",
        "x_k^+ (after a bend)",
        "start",
    ] {
        assert!(t.iter().any(|s| s == legend), "legend {legend}");
    }
}

#[test]
fn projections_use_equal_millimetres_per_pixel() {
    let r = figures_support::report(false);
    let svg = figures::path_figure(&r).unwrap();
    let doc = parse(&svg);
    let circles: Vec<_> = elements(&doc, "circle", "fill", "#E600B4")
        .into_iter()
        .filter(|n| n.attribute("r") == Some("3")) // not the legend's
        .collect();
    let px = |n: &roxmltree::Node<'_, '_>| -> (f64, f64) {
        (
            n.attribute("cx").unwrap().parse().unwrap(),
            n.attribute("cy").unwrap().parse().unwrap(),
        )
    };
    let m = r.path.len();
    // panel order: x-y, x-z, y-z; the axes of each
    for (panel, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
        let (a, b) = (px(&circles[panel * m]), px(&circles[panel * m + m - 1]));
        let (pa, pb) = (r.path[0], r.path[m - 1]);
        let sx = (b.0 - a.0) / (pb[i] - pa[i]);
        let sy = -(b.1 - a.1) / (pb[j] - pa[j]);
        assert!(sx.abs() > 0.1, "panel {panel}");
        assert!(
            (sx.abs() - sy.abs()).abs() / sx.abs() < 0.015,
            "panel {panel}: {sx} vs {sy} px/mm"
        );
        assert!(sx > 0.0 && sy > 0.0, "axes grow right and up");
    }
}

#[test]
fn joints_figure_has_four_series_over_every_step() {
    let r = figures_support::report(true);
    let svg = figures::joints_figure(&r).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    for name in [
        "theta1",
        "theta2",
        "theta3",
        "theta4",
        "bending operation",
        "control period",
        "joint position (rad)",
    ] {
        assert!(t.iter().any(|s| s == name), "{name}");
    }
    let series: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("2"))
        .map(|n| points(&n).len())
        .filter(|&len| len > 2)
        .collect();
    assert_eq!(series, vec![r.trace.steps.len(); 4]);
}

#[test]
fn error_figure_shades_every_mode_run_and_plots_every_step() {
    let r = figures_support::report(true);
    let svg = figures::error_figure(&r).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    let bands = mode_bands(&r.trace.steps, 0.0);
    for mode in [KfMode::Q1, KfMode::Q2, KfMode::Q3, KfMode::Q4] {
        let (colour, name) = mode_style(mode);
        assert!(t.iter().any(|s| s == name), "legend {name}");
        let fill = hex(colour);
        let rects = elements(&doc, "rect", "fill", &fill);
        let want = bands.iter().filter(|b| b.mode == mode).count();
        // one rectangle per band plus the legend swatch
        assert_eq!(rects.len(), want + 1, "{mode}");
    }
    assert!(t.iter().any(|s| s == "error norm |x_tar - x_cur| (mm)"));
    let line = elements(&doc, "polyline", "stroke", "#000000")
        .into_iter()
        .map(|n| points(&n))
        .find(|p| p.len() == r.trace.steps.len())
        .expect("the error series has one point per step");
    // the largest error is drawn highest (smallest y in pixels)
    let worst = r
        .trace
        .steps
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.error_mm.total_cmp(&b.1.error_mm))
        .unwrap()
        .0;
    let top = line.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    assert_eq!(line[worst].1, top);
}

#[test]
fn an_empty_trace_and_non_finite_values_still_give_valid_svgs() {
    let mut r: RunReport = figures_support::report(true);
    r.trace = TraceRecord::default();
    r.summary.bends.clear();
    for svg in [
        figures::path_figure(&r),
        figures::joints_figure(&r),
        figures::error_figure(&r),
    ] {
        parse(&svg.unwrap());
    }
    let mut r = figures_support::report(true);
    r.path[3] = [f64::NAN, 0.0, 0.0];
    r.trace.steps[5].error_mm = f64::INFINITY;
    r.trace.steps[6].joints[2] = f64::NAN;
    r.trace.steps[7].end_effector = [f64::NEG_INFINITY, 1.0, 2.0];
    r.summary.bends[0].end_effector_after = [f64::NAN; 3];
    let f = figures::render(&r).unwrap();
    for (name, svg) in f.files() {
        parse(svg);
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "{name} has a non-finite coordinate"
        );
    }
}

/// On Type 2's default run with a lengthening spare of 20 mm (bends at
/// targets 19 and 20, their labels' anchors close together):
/// every figure's title names the controller, no two bend labels of the
/// path figure overlap (boxes from the SVG's text positions and font size,
/// a character taken as 0.62 em wide), and the eq. 11 reset after a Q2
/// visit of q3 is drawn with its legend entry.
#[test]
fn type2_figures_name_the_controller_keep_bend_labels_apart_and_mark_the_eq11_reset() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario =
        hybrid_robot::scenario::Scenario::load(&root.join("spec/scenarios/type2-long-line.toml"))
            .unwrap();
    let mut cfg = scenario.run_config().unwrap();
    cfg.params.lengthen_spare_mm = 20.0;
    let out = hybrid_robot::controller::run(&cfg).unwrap();
    let drawn = figures::render(&out.report).unwrap();
    for (name, svg) in drawn.files() {
        let doc = parse(svg);
        assert!(
            texts(&doc)
                .iter()
                .any(|t| t.starts_with("type2-long-line, default controller: ")),
            "{name} does not name its controller"
        );
    }
    let (_, path) = drawn
        .files()
        .into_iter()
        .find(|(n, _)| *n == "fig-path.svg")
        .unwrap();
    let doc = parse(path);
    let labels: Vec<(f64, f64, f64, f64)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter(|n| {
            let t = n.text().unwrap_or("").trim();
            t.starts_with('k') && t.contains("target ")
        })
        .map(|n| {
            let num = |a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
            let size = num("font-size");
            let chars = n.text().unwrap().trim().chars().count() as f64;
            (num("x"), num("y"), 0.62 * size * chars, size)
        })
        .collect();
    // Every bend in each of 3 projections, one at target 19, one at 20.
    let bends = &out.report.summary.bends;
    assert_eq!(labels.len(), 3 * bends.len(), "{labels:?}");
    assert!(bends.iter().any(|b| b.target == 19) && bends.iter().any(|b| b.target == 20));
    for (a, la) in labels.iter().enumerate() {
        for lb in &labels[a + 1..] {
            let apart = la.0 + la.2 <= lb.0
                || lb.0 + lb.2 <= la.0
                || la.1 + la.3 <= lb.1
                || lb.1 + lb.3 <= la.1;
            assert!(apart, "labels overlap: {la:?} and {lb:?}");
        }
    }
    // With eq. 23's largest L1 for lengthening, the bend at target 19 is
    // followed by a visit of q3 for a Q2 (a bend not made), whose eq. 11
    // reset moves the joints.
    cfg.params.lengthen_spare_mm = 1e6;
    let out = hybrid_robot::controller::run(&cfg).unwrap();
    let svg = figures::path_figure(&out.report).unwrap();
    let doc = parse(&svg);
    assert!(
        texts(&doc).iter().any(|t| t.starts_with("eq. 11 reset")),
        "no eq. 11 reset in the legend"
    );
    let resets = out
        .report
        .trace
        .jumps
        .iter()
        .filter(|j| j.from == KfMode::Q3 && j.before.end_effector != j.after.end_effector)
        .count();
    assert!(resets >= 1, "Type 2's Q2 bend moves the joints");
}
