//! Scenario files: the shipped ones, the generators' geometry (checked against
//! closed forms), and every kind of bad input named with file, field and line.

use hybrid_robot::scenario::{
    ClosedShape, Generator, PathSpec, Scenario, ScenarioError, plane_axes,
};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(text, Path::new("spec/x.toml"))
}

fn err(text: &str) -> ScenarioError {
    match parse(text) {
        Ok(s) => panic!(
            "expected an error, got a scenario with {} targets",
            s.targets.len()
        ),
        Err(e) => e,
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(sub(a, b), sub(a, b)).sqrt()
}

#[test]
fn type2_is_twenty_evenly_spaced_targets_from_the_papers_ends() {
    let s = Scenario::load(&repo("spec/scenarios/type2-long-line.toml")).unwrap();
    assert_eq!(s.name, "type2-long-line");
    assert_eq!(s.targets.len(), 20);
    assert_eq!(s.targets[0], [-100.0, 200.0, 300.0]);
    let last = s.targets[19];
    assert!(dist(last, [-500.0, 600.0, 400.0]) < 1e-9);
    let step = [-400.0 / 19.0, 400.0 / 19.0, 100.0 / 19.0];
    for w in s.targets.windows(2) {
        assert!(dist(sub(w[1], w[0]), step) < 1e-9);
    }
    assert!(s.controller.is_empty());
    assert!(s.payload.is_none());
}

#[test]
fn type1_is_a_closed_square_then_a_closed_figure8_in_the_yz_plane() {
    let s = Scenario::load(&repo("spec/scenarios/type1-square-figure8.toml")).unwrap();
    assert_eq!(
        s.controller.get("r_th_mm").and_then(|v| v.as_float()),
        Some(1.5)
    );
    assert_eq!(s.targets.len(), 41 + 41);
    let c = [-540.0, 200.0, 400.0];
    assert_eq!(
        s.targets[0],
        [-540.0, 100.0, 300.0],
        "square starts at the -u -v corner"
    );
    assert_eq!(s.targets[40], s.targets[0], "closed: start repeated");
    for p in &s.targets[..41] {
        assert!((p[0] - c[0]).abs() < 1e-9, "in the plane x = -540");
        let (a, b) = (p[1] - c[1], p[2] - c[2]);
        assert!((a.abs().max(b.abs()) - 100.0).abs() < 1e-9, "on the square");
    }
    assert!(
        dist(s.targets[41], c) < 1e-9,
        "the figure-8 starts at the crossing"
    );
    assert!(dist(s.targets[81], c) < 1e-9, "and ends there");
    for p in &s.targets[41..] {
        let on_a = (dist(*p, [c[0], c[1] + 50.0, c[2]]) - 50.0).abs() < 1e-9;
        let on_b = (dist(*p, [c[0], c[1] - 50.0, c[2]]) - 50.0).abs() < 1e-9;
        assert!(on_a || on_b, "{p:?} on a loop");
    }
    // the paper's sizes: 200 mm side, two 100 mm circles
    let ys: Vec<f64> = s.targets[..41].iter().map(|p| p[1]).collect();
    let span =
        ys.iter().cloned().fold(f64::MIN, f64::max) - ys.iter().cloned().fold(f64::MAX, f64::min);
    assert!((span - 200.0).abs() < 1e-9);
}

#[test]
fn explicit_targets_and_the_default_name_from_the_file_stem() {
    let s = Scenario::from_toml_str(
        "[path]\ntargets = [[1, 2, 3], [4.5, 5, 6]]\n",
        Path::new("dir/my-path.toml"),
    )
    .unwrap();
    assert_eq!(s.name, "my-path");
    assert_eq!(s.targets, vec![[1.0, 2.0, 3.0], [4.5, 5.0, 6.0]]);
    assert!(matches!(s.path, PathSpec::Targets(_)));
    assert_eq!(s.camera.noise_sigma_mm, 0.0);
    assert_eq!(s.budget.max_steps, None);
}

#[test]
fn camera_payload_and_budget_are_read() {
    let s = parse(
        "[path]\ntargets = [[1,2,3],[2,3,4],[3,4,5]]\n[camera]\nnoise_sigma_mm = 0.2\nseed = 7\n\
         [payload]\nkg = 2.5\nfrom_target = 3\n[budget]\nmax_steps = 1000\nmax_jumps = 50\n",
    )
    .unwrap();
    assert_eq!(s.camera.noise_sigma_mm, 0.2);
    assert_eq!(s.camera.seed, 7);
    let p = s.payload.unwrap();
    assert_eq!((p.kg, p.from_target), (2.5, 3));
    assert_eq!(
        (s.budget.max_steps, s.budget.max_jumps),
        (Some(1000), Some(50))
    );
}

#[test]
fn generators_are_concatenated_in_file_order() {
    let s = parse(
        "[[path.generator]]\nshape = \"line\"\nfrom = [0,0,0]\nto = [10,0,0]\npoints = 3\n\
         [[path.generator]]\nshape = \"circle\"\ncentre = [0,0,0]\nsize = 2\nnormal = [0,0,1]\npoints = 4\n",
    )
    .unwrap();
    let expect = [
        [0.0, 0.0, 0.0],
        [5.0, 0.0, 0.0],
        [10.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
    ];
    assert_eq!(s.targets.len(), expect.len());
    for (p, e) in s.targets.iter().zip(expect) {
        assert!(dist(*p, e) < 1e-12, "{p:?} != {e:?}");
    }
}

/// The square's arc-length position of a point, computed from its in-plane
/// coordinates (an oracle independent of the generator's parametrisation).
fn square_arc(a: f64, b: f64, s: f64) -> f64 {
    let h = s / 2.0;
    let eps = 1e-9;
    if (b + h).abs() < eps && a < h - eps {
        a + h
    } else if (a - h).abs() < eps && b < h - eps {
        s + b + h
    } else if (b - h).abs() < eps && a > -h + eps {
        2.0 * s + h - a
    } else {
        3.0 * s + h - b
    }
}

fn shape_strategy() -> impl Strategy<Value = ClosedShape> {
    (
        prop::array::uniform3(-500.0..500.0f64),
        1.0..300.0f64,
        prop::array::uniform3(-1.0..1.0f64).prop_filter("non-zero normal", |n| dot(*n, *n) > 1e-2),
        3usize..60,
        any::<bool>(),
    )
        .prop_map(|(centre, size, normal, points, closed)| ClosedShape {
            centre,
            size,
            normal,
            points,
            closed,
        })
}

proptest! {
    #[test]
    fn square_points_lie_on_the_square_evenly_by_arc_length(shape in shape_strategy()) {
        let g = Generator::Square(shape.clone());
        let t = g.targets();
        prop_assert_eq!(t.len(), g.len());
        let (u, v) = plane_axes(shape.normal).unwrap();
        let per = 4.0 * shape.size / shape.points as f64;
        for (k, p) in t.iter().take(shape.points).enumerate() {
            let d = sub(*p, shape.centre);
            let (a, b) = (dot(d, u), dot(d, v));
            let n = dot(d, shape.normal) / dot(shape.normal, shape.normal).sqrt();
            prop_assert!(n.abs() < 1e-9, "in the plane");
            prop_assert!((a.abs().max(b.abs()) - shape.size / 2.0).abs() < 1e-9, "on the square");
            prop_assert!((square_arc(a, b, shape.size) - k as f64 * per).abs() < 1e-7);
        }
        if shape.closed {
            prop_assert_eq!(t.last(), t.first());
        }
    }

    #[test]
    fn circle_points_are_counter_clockwise_about_the_normal(shape in shape_strategy()) {
        let t = Generator::Circle(shape.clone()).targets();
        let (u, v) = plane_axes(shape.normal).unwrap();
        let r = shape.size / 2.0;
        for (k, p) in t.iter().take(shape.points).enumerate() {
            let d = sub(*p, shape.centre);
            prop_assert!((dist(*p, shape.centre) - r).abs() < 1e-9);
            let angle = dot(d, v).atan2(dot(d, u)).rem_euclid(std::f64::consts::TAU);
            let want = std::f64::consts::TAU * k as f64 / shape.points as f64;
            let diff = (angle - want).abs();
            prop_assert!(diff < 1e-9 || (diff - std::f64::consts::TAU).abs() < 1e-9);
        }
        prop_assert_eq!(t.len(), shape.points + usize::from(shape.closed));
    }

    #[test]
    fn figure8_runs_the_plus_u_loop_then_the_minus_u_loop(shape in shape_strategy()) {
        let t = Generator::Figure8(shape.clone()).targets();
        let (u, _) = plane_axes(shape.normal).unwrap();
        let r = shape.size / 2.0;
        let ca = [shape.centre[0] + r * u[0], shape.centre[1] + r * u[1], shape.centre[2] + r * u[2]];
        let cb = [shape.centre[0] - r * u[0], shape.centre[1] - r * u[1], shape.centre[2] - r * u[2]];
        prop_assert!(dist(t[0], shape.centre) < 1e-9);
        for (k, p) in t.iter().take(shape.points).enumerate() {
            let first_half = 2 * k < shape.points;
            let c = if first_half { ca } else { cb };
            prop_assert!((dist(*p, c) - r).abs() < 1e-9, "target {} on its loop", k);
        }
        // evenly spread by arc length: each step turns 4 pi / N on its loop,
        // so consecutive targets on one loop are a chord 2 r sin(2 pi / N) apart
        let chord = 2.0 * r * (std::f64::consts::TAU / shape.points as f64).sin();
        for k in 1..shape.points {
            if (2 * k < shape.points) == (2 * (k - 1) < shape.points) {
                prop_assert!((dist(t[k], t[k - 1]) - chord).abs() < 1e-7);
            }
        }
        // it leaves the crossing heading -v (seen once a step is under half a loop)
        let (_, v) = plane_axes(shape.normal).unwrap();
        if shape.points > 4 {
            prop_assert!(dot(sub(t[1], t[0]), v) < 0.0);
        }
        if shape.points % 2 == 0 {
            prop_assert!(dist(t[shape.points / 2], shape.centre) < 1e-9, "crossing in the middle");
        }
    }

    #[test]
    fn line_points_include_both_ends(from in prop::array::uniform3(-500.0..500.0f64),
                                     to in prop::array::uniform3(-500.0..500.0f64),
                                     points in 2usize..50) {
        let t = Generator::Line { from, to, points }.targets();
        prop_assert_eq!(t.len(), points);
        prop_assert_eq!(t[0], from);
        prop_assert!(dist(t[points - 1], to) < 1e-9);
        let len = dist(from, to);
        for w in t.windows(2) {
            prop_assert!((dist(w[0], w[1]) - len / (points - 1) as f64).abs() < 1e-9);
        }
    }
}

fn assert_err(text: &str, line: Option<usize>, field: &str, contains: &str) {
    let e = err(text);
    let msg = e.to_string();
    assert_eq!(e.field(), Some(field), "{msg}");
    assert_eq!(e.location().and_then(|l| l.line), line, "{msg}");
    assert!(msg.starts_with("spec/x.toml"), "{msg}");
    assert!(msg.contains(field), "{msg}");
    assert!(msg.contains(contains), "`{msg}` lacks `{contains}`");
}

const SQUARE: &str =
    "[[path.generator]]\nshape = \"square\"\ncentre = [0, 0, 0]\nnormal = [1, 0, 0]\n";

#[test]
fn non_positive_size_names_file_field_and_line() {
    let e = err(&format!("{SQUARE}size = -3\npoints = 8\n"));
    assert_eq!(
        e.to_string(),
        "spec/x.toml:5: path.generator[1].size: must be positive, got -3"
    );
}

#[test]
fn non_positive_point_counts_are_rejected() {
    assert_err(
        &format!("{SQUARE}size = 3\npoints = 0\n"),
        Some(6),
        "path.generator[1].points",
        "must be positive, got 0",
    );
    assert_err(
        &format!("{SQUARE}size = 3\npoints = -2\n"),
        Some(6),
        "path.generator[1].points",
        "must be positive",
    );
    assert_err(
        &format!("{SQUARE}size = 3\npoints = 2\n"),
        Some(6),
        "path.generator[1].points",
        "at least 3",
    );
}

#[test]
fn non_finite_numbers_anywhere_are_rejected() {
    assert_err(
        "[path]\ntargets = [[1, 2, nan]]\n",
        Some(2),
        "path.targets[1][3]",
        "finite",
    );
    assert_err(
        "[path]\ntargets = [[1, 2, 3]]\n[controller]\nr_th_mm = inf\n",
        Some(4),
        "controller.r_th_mm",
        "got inf",
    );
    assert_err(
        "[path]\ntargets = [[1, 2, 3]]\n[arm]\nx = -inf\n",
        Some(4),
        "arm.x",
        "finite",
    );
    assert_err(
        "[path]\ntargets = [[1, 2, 3]]\n[camera]\nnoise_sigma_mm = 1e999\n",
        Some(4),
        "camera.noise_sigma_mm",
        "finite",
    );
}

#[test]
fn unknown_keys_are_rejected_with_the_keys_allowed() {
    assert_err(
        "[path]\ntargets = [[1, 2, 3]]\n\n[camera]\nsigma = 1\n",
        Some(5),
        "camera.sigma",
        "unknown key",
    );
    assert_err(
        "nmae = \"a\"\n[path]\ntargets = [[1, 2, 3]]\n",
        Some(1),
        "nmae",
        "`name`",
    );
    assert_err(
        &format!("{SQUARE}size = 3\npoints = 8\nradius = 2\n"),
        Some(7),
        "path.generator[1].radius",
        "unknown key",
    );
}

#[test]
fn wrong_types_are_rejected() {
    assert_err(
        "[path]\ntargets = [[1, 2, \"3\"]]\n",
        Some(2),
        "path.targets[1][3]",
        "invalid type",
    );
    assert_err(
        "[path]\ntargets = [[1, 2]]\n",
        Some(2),
        "path.targets[1]",
        "length 2",
    );
    assert_err(
        "name = 5\n[path]\ntargets = [[1, 2, 3]]\n",
        Some(1),
        "name",
        "expected a string",
    );
    assert_err(
        "controller = 5\n[path]\ntargets = [[1, 2, 3]]\n",
        Some(1),
        "controller",
        "invalid type",
    );
    assert_err(
        &format!("{SQUARE}size = \"big\"\npoints = 8\n"),
        Some(5),
        "path.generator[1].size",
        "invalid type",
    );
    assert_err(
        "[[path.generator]]\nshape = \"hexagon\"\npoints = 3\n",
        Some(2),
        "path.generator[1].shape",
        "unknown variant",
    );
}

#[test]
fn empty_and_ambiguous_paths_are_rejected() {
    assert_err("[path]\ntargets = []\n", Some(2), "path.targets", "empty");
    assert_err("[path]\n", Some(1), "path", "empty");
    assert_err(
        "[path]\ntargets = [[1,2,3]]\n[[path.generator]]\nshape = \"line\"\nfrom = [0,0,0]\nto = [1,0,0]\npoints = 2\n",
        Some(1),
        "path",
        "not both",
    );
    let e = err("[camera]\nseed = 1\n");
    assert!(matches!(e, ScenarioError::Missing { .. }), "{e}");
    assert_eq!(e.to_string(), "spec/x.toml: path: missing");
}

#[test]
fn generator_fields_must_fit_the_shape() {
    assert_err(
        "[[path.generator]]\nshape = \"line\"\nfrom = [0,0,0]\npoints = 3\n",
        Some(1),
        "path.generator[1].to",
        "missing",
    );
    assert_err(
        "[[path.generator]]\nshape = \"line\"\nfrom = [0,0,0]\nto = [0,0,0]\npoints = 3\n",
        Some(4),
        "path.generator[1].to",
        "zero length",
    );
    assert_err(
        "[[path.generator]]\nshape = \"line\"\nfrom = [0,0,0]\nto = [1,0,0]\nsize = 3\npoints = 3\n",
        Some(5),
        "path.generator[1].size",
        "not used",
    );
    assert_err(
        &format!("{SQUARE}points = 8\n"),
        Some(1),
        "path.generator[1].size",
        "missing",
    );
    assert_err(
        "[[path.generator]]\nshape = \"circle\"\ncentre = [0,0,0]\nsize = 1\nnormal = [0,0,0]\npoints = 8\n",
        Some(5),
        "path.generator[1].normal",
        "zero",
    );
}

#[test]
fn other_values_out_of_range() {
    let base = "[path]\ntargets = [[1, 2, 3], [4, 5, 6]]\n";
    assert_err(
        &format!("{base}[camera]\nnoise_sigma_mm = -0.1\n"),
        Some(4),
        "camera.noise_sigma_mm",
        "negative",
    );
    assert_err(
        &format!("{base}[camera]\nseed = -1\n"),
        Some(4),
        "camera.seed",
        "u64",
    );
    assert_err(
        &format!("{base}[payload]\nkg = -1\n"),
        Some(4),
        "payload.kg",
        "negative",
    );
    assert_err(
        &format!("{base}[payload]\nkg = 1\nfrom_target = 3\n"),
        Some(5),
        "payload.from_target",
        "1 to 2",
    );
    assert_err(
        &format!("{base}[budget]\nmax_jumps = 0\n"),
        Some(4),
        "budget.max_jumps",
        "positive",
    );
    assert_err(
        &format!("name = \"../evil\"\n{base}"),
        Some(1),
        "name",
        "directory name",
    );
    assert_err(
        &format!("{SQUARE}size = 3\npoints = 100000000\n"),
        Some(6),
        "path.generator[1].points",
        "at most",
    );
}

#[test]
fn malformed_toml_names_the_line() {
    let e = err("[path]\ntargets = [[1, 2, 3]\n");
    assert!(matches!(e, ScenarioError::Syntax { .. }));
    assert!(
        e.to_string().starts_with("spec/x.toml:2: malformed TOML"),
        "{e}"
    );
    let e = err("a = 1\na = 2\n");
    assert!(
        e.to_string().starts_with("spec/x.toml:2: malformed TOML"),
        "{e}"
    );
}

#[test]
fn a_missing_file_names_the_file() {
    let e = Scenario::load(Path::new("/nonexistent/nope.toml")).unwrap_err();
    assert!(matches!(e, ScenarioError::Read { .. }));
    assert!(
        e.to_string()
            .starts_with("/nonexistent/nope.toml: cannot read"),
        "{e}"
    );
}
