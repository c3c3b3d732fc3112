//! Periodic orbits of a model whose return map is known in closed form:
//! `x' = 1, y' = 0`, and at `x >= 1` the reset `x := 0, y := a*y + 1`.
//! Just after the reset, `P(0, y) = (0, a*y + 1)`: the fixed point is
//! `y* = 1 / (1 - a)`, the period 1, the multipliers `a` and 0.

use hybrid_analysis::cycle::{self, CycleError, CycleSettings};
use hybrid_automaton::model_file;

fn model(a: f64) -> hybrid_automaton::system::Model {
    let text = format!(
        r#"
[model]
name = "ratchet"
variables = ["x", "y"]
ending = "forever"
horizon = 5.0
step = 0.01

[parameters]
a = {a}

[[mode]]
name = "run"
flow = ["x' = 1", "y' = 0"]

[[edge]]
name = "tick"
from = "run"
to = "run"
guard = "x >= 1"
reset = ["x := 0", "y := a*y + 1"]
"#
    );
    model_file::parse("ratchet.toml", &text, &[]).unwrap()
}

#[test]
fn the_fixed_point_period_and_multipliers_are_the_closed_forms() {
    for a in [0.5, -0.8, 0.0] {
        let o = cycle::find(&model(a), &[0.0, 0.3], &CycleSettings::new("tick", 5.0)).unwrap();
        let y = 1.0 / (1.0 - a);
        assert!(o.state[0].abs() < 1e-12, "{o:?}");
        assert!((o.state[1] - y).abs() < 1e-9, "a = {a}: {o:?}");
        assert!((o.period - 1.0).abs() < 1e-9, "{o:?}");
        assert!((o.multipliers[0].0 - a).abs() < 1e-6, "{o:?}");
        assert!(o.multipliers.iter().all(|m| m.1.abs() < 1e-9));
        assert!(o.stable);
    }
}

#[test]
fn a_multiplier_outside_the_unit_circle_is_unstable() {
    let o = cycle::find(&model(-1.5), &[0.0, 0.0], &CycleSettings::new("tick", 5.0)).unwrap();
    assert!((o.state[1] - 0.4).abs() < 1e-9);
    assert!((o.spectral_radius() - 1.5).abs() < 1e-6);
    assert!(!o.stable);
}

#[test]
fn the_sweep_bisects_where_the_multiplier_leaves_the_unit_circle() {
    // |a| < 1 is stable: over a = -0.5, -0.7, ..., -1.3 stability is lost at a = -1.
    let values: Vec<f64> = (0..5).map(|k| -0.5 - 0.2 * k as f64).collect();
    let sweep = cycle::sweep(
        &|a| Ok::<_, ()>(model(a)),
        &[0.0, 0.0],
        &values,
        &CycleSettings::new("tick", 5.0),
        1e-5,
    )
    .unwrap();
    let lost = sweep.stability_lost_at.unwrap();
    assert!((lost + 1.0).abs() < 2e-5, "{lost}");
    assert_eq!(sweep.points.len(), 5);
}

#[test]
fn an_unknown_edge_is_named() {
    let e = cycle::find(&model(0.5), &[0.0, 0.0], &CycleSettings::new("tock", 5.0)).unwrap_err();
    assert!(
        matches!(&e, CycleError::UnknownEdge { known, .. } if known == "tick"),
        "{e}"
    );
}
