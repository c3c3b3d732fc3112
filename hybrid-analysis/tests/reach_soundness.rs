//! Soundness of the reachable sets: runs simulated from random points of
//! the initial set (RK4 with event location, both jump policies, random
//! constant inputs) stay inside the computed sets at every sampled time,
//! and every jump they take is among the computed jumps. Over random
//! stable and unstable affine systems with 2-6 variables and 1-3 modes
//! (also with some variables at a constant rate, which the flowpipe
//! computes without the exponential's error), and over every affine model
//! of the repository.
//!
//! `PROPTEST_CASES=N` runs more cases (the default is 1,000 for the random
//! systems).

mod support;

use hybrid_analysis::reach::{
    AffineFlow, AffineModel, AffineReset, JumpPolicy, ModeId, Polytope, ReachOptions, SimOptions,
    analyse, benchmarks, simulate,
};
use proptest::prelude::*;
use support::check_run;

/// A random mode: `A` with entries in [-1, 1] shifted to be stable
/// (`A - (‖A‖ + s) I`) or unstable (`A + s I`), `b` in [-1, 1].
#[derive(Debug, Clone)]
struct ModeSpec {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    stable: bool,
    shift: f64,
    input: Option<Vec<f64>>,
    normal: Vec<f64>,
    /// Weight of the flow's direction at the initial center in the normal.
    along: f64,
    offset: f64,
    has_invariant: bool,
    reset: Option<(Vec<Vec<f64>>, Vec<f64>)>,
}

#[derive(Debug, Clone)]
struct Case {
    n: usize,
    modes: Vec<ModeSpec>,
    center: Vec<f64>,
    half: Vec<f64>,
    horizon: f64,
    step: f64,
    starts: Vec<Vec<f64>>,
    input_pick: Vec<Vec<f64>>,
}

fn vec_in(n: usize, lo: f64, hi: f64) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(lo..hi, n)
}

fn mode_spec(n: usize) -> impl Strategy<Value = ModeSpec> {
    (
        proptest::collection::vec(vec_in(n, -1.0, 1.0), n),
        vec_in(n, -1.0, 1.0),
        any::<bool>(),
        0.05f64..0.5,
        proptest::option::weighted(0.3, vec_in(n, 0.0, 0.2)),
        vec_in(n, -1.0, 1.0),
        (0.0f64..1.0, 0.02f64..0.6),
        any::<bool>(),
        proptest::option::weighted(
            0.5,
            (
                proptest::collection::vec(vec_in(n, -0.2, 0.2), n),
                vec_in(n, -0.2, 0.2),
            ),
        ),
    )
        .prop_map(
            |(a, b, stable, shift, input, normal, (along, offset), has_invariant, reset)| {
                ModeSpec {
                    a,
                    b,
                    stable,
                    shift,
                    input,
                    normal,
                    along,
                    offset,
                    has_invariant,
                    reset,
                }
            },
        )
}

fn case() -> impl Strategy<Value = Case> {
    (2usize..=6, 1usize..=3).prop_flat_map(|(n, q)| {
        (
            proptest::collection::vec(mode_spec(n), q),
            vec_in(n, -1.0, 1.0),
            proptest::collection::vec(prop_oneof![Just(0.0), 0.0f64..0.2], n),
            0.5f64..2.0,
            prop_oneof![Just(0.05), Just(0.1), Just(0.02)],
            proptest::collection::vec(vec_in(n, 0.0, 1.0), 3),
            proptest::collection::vec(vec_in(n, 0.0, 1.0), q),
        )
            .prop_map(
                move |(modes, center, half, horizon, step, starts, input_pick)| Case {
                    n,
                    modes,
                    center,
                    half,
                    horizon,
                    step,
                    starts,
                    input_pick,
                },
            )
    })
}

/// Mode `i` has the invariant `h_i·x <= k_i` (or none) and an edge to
/// mode `i + 1 (mod q)` with guard `h_i·x >= k_i`, reset identity or
/// `x := (I + R) x + c`. The normal `h_i` leans towards the mode's flow at
/// the initial center and `k_i` lies a little beyond that center, so that
/// runs reach the guards within the horizon.
fn build(c: &Case) -> AffineModel {
    build_with_rates(c, &[])
}

/// [`build`] with the rows `i` of every mode's `A` for which `rates[i]`
/// holds set to zero: `x_i' = b_i` (plus its input), a clock or a constant
/// rate, whose flowpipe rows the analysis treats as exact.
fn build_with_rates(c: &Case, rates: &[bool]) -> AffineModel {
    let n = c.n;
    let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let mut b = AffineModel::builder("random", &refs);
    let q = c.modes.len();
    let mut ids = Vec::new();
    let mut planes = Vec::new();
    for (i, m) in c.modes.iter().enumerate() {
        let norm: f64 =
            m.a.iter()
                .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max);
        let shift = if m.stable { -(norm + m.shift) } else { m.shift };
        let a: Vec<Vec<f64>> = (0..n)
            .map(|r| {
                if rates.get(r).copied().unwrap_or(false) {
                    return vec![0.0; n];
                }
                (0..n)
                    .map(|k| m.a[r][k] + if r == k { shift } else { 0.0 })
                    .collect()
            })
            .collect();
        let mut flow = AffineFlow::new(a, m.b.clone());
        let mut f = vec![0.0; n];
        flow.derivative(&c.center, None, &mut f);
        let f_norm = f.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-9);
        let normal: Vec<f64> = (0..n)
            .map(|k| m.along * f[k] / f_norm + (1.0 - m.along) * m.normal[k])
            .collect();
        let offset = normal
            .iter()
            .zip(&c.center)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            + m.offset;
        if let Some(w) = &m.input {
            flow = flow.with_input(w.iter().map(|v| -v).collect(), w.clone());
        }
        let inv = if m.has_invariant || i == 0 {
            Polytope::everything().le(normal.clone(), offset)
        } else {
            Polytope::everything()
        };
        ids.push(b.mode(&format!("q{i}"), flow, inv));
        planes.push((normal, offset));
    }
    for (i, m) in c.modes.iter().enumerate() {
        let (normal, offset) = planes[i].clone();
        let reset = match &m.reset {
            None => AffineReset::Identity,
            Some((r, off)) => AffineReset::Map {
                matrix: (0..n)
                    .map(|a| {
                        (0..n)
                            .map(|k| r[a][k] + if a == k { 1.0 } else { 0.0 })
                            .collect()
                    })
                    .collect(),
                offset: off.clone(),
            },
        };
        b.edge(
            &format!("e{i}"),
            ids[i],
            ids[(i + 1) % q],
            Polytope::everything().ge(normal, offset),
            reset,
        );
    }
    let lo: Vec<f64> = c.center.iter().zip(&c.half).map(|(x, h)| x - h).collect();
    let hi: Vec<f64> = c.center.iter().zip(&c.half).map(|(x, h)| x + h).collect();
    b.initial_box(ids[0], lo, hi);
    b.build().expect("a valid random model")
}

/// Runs from the given unit-cube points of each initial set, with inputs
/// at the given unit-cube points of each input box, eager and lazy.
fn runs_of(
    model: &AffineModel,
    opts: &ReachOptions,
    starts: &[Vec<f64>],
    input_pick: &[Vec<f64>],
) -> Vec<hybrid_analysis::reach::Trajectory> {
    let inputs: Vec<Option<Vec<f64>>> = model
        .modes()
        .iter()
        .enumerate()
        .map(|(i, m)| {
            m.flow.input.as_ref().map(|(lo, hi)| {
                let pick = &input_pick[i % input_pick.len()];
                (0..lo.len())
                    .map(|k| lo[k] + pick[k % pick.len()] * (hi[k] - lo[k]))
                    .collect()
            })
        })
        .collect();
    let mut out = Vec::new();
    for s in model.initial() {
        for u in starts {
            let x0: Vec<f64> = (0..s.lo.len())
                .map(|k| s.lo[k] + u[k % u.len()] * (s.hi[k] - s.lo[k]))
                .collect();
            if !s.constraints.contains(&x0, 0.0) || !model.mode(s.mode).invariant.contains(&x0, 0.0)
            {
                continue;
            }
            for policy in [JumpPolicy::Eager, JumpPolicy::Lazy] {
                let so = SimOptions::new(opts.step / 8.0, opts.horizon, opts.simulation_jumps())
                    .policy(policy);
                out.push(simulate(model, s.mode, &x0, &inputs, so));
            }
        }
    }
    out
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000)
}

/// The analysis of `model` is complete, and the runs from the case's
/// starts stay in its sets and take only its jumps.
fn stays_in_its_sets(model: &AffineModel, c: &Case) -> Result<(), TestCaseError> {
    let opts = ReachOptions::new(c.horizon, c.step)
        .max_jumps(3)
        .counterexample_runs(0);
    let report = analyse(model, &opts).unwrap();
    prop_assert!(
        !report.incomplete,
        "a flowpipe lost its error bound: {:?}",
        report.flowpipes
    );
    for run in runs_of(model, &opts, &c.starts, &c.input_pick) {
        if let Err(e) = check_run(model, &report, &run) {
            prop_assert!(false, "{e}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn random_affine_systems_stay_in_their_reachable_sets(c in case()) {
        stays_in_its_sets(&build(&c), &c)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases() / 4, ..ProptestConfig::default() })]

    /// The same with some variables at a constant rate (zero rows of `A`):
    /// the rows the flowpipe computes without the exponential's error.
    #[test]
    fn random_systems_with_constant_rates_stay_in_their_reachable_sets(
        c in case(),
        rates in proptest::collection::vec(proptest::bool::weighted(0.4), 6),
    ) {
        stays_in_its_sets(&build_with_rates(&c, &rates), &c)?;
    }
}

/// The repository's affine models: the benchmarks built in Rust, every
/// SpaceEx model in `spec/sx/` (with its `.cfg`) and every affine model
/// file, with horizons shortened to keep the test fast.
fn repository_models() -> Vec<(AffineModel, ReachOptions)> {
    let mut out = vec![
        (
            benchmarks::bouncing_ball(),
            ReachOptions::new(20.0, 0.05).max_jumps(4),
        ),
        (
            benchmarks::thermostat(),
            ReachOptions::new(120.0, 0.1).max_jumps(6),
        ),
        (
            benchmarks::switched_oscillator(1.0),
            ReachOptions::new(40.0, 0.05).max_jumps(8),
        ),
        (
            benchmarks::rendezvous(),
            ReachOptions::new(160.0, 0.5).max_jumps(4),
        ),
    ];
    let (files, not_affine) = support::spec_model_files();
    // The three bouncing balls (plain, counted, budgeted) and the
    // thermostat are affine; the walker is not.
    assert_eq!(
        files.len(),
        4,
        "affine model files: {not_affine:?} left out"
    );
    assert_eq!(not_affine, ["walker.toml"]);
    for im in support::spec_sx_models().into_iter().chain(files) {
        let horizon = im.horizon.unwrap_or(10.0).min(30.0);
        let step = im.step.unwrap_or(horizon / 1000.0).max(horizon / 2000.0);
        out.push((im.model, ReachOptions::new(horizon, step).max_jumps(8)));
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn repository_models_stay_in_their_reachable_sets(
        starts in proptest::collection::vec(vec_in(6, 0.0, 1.0), 2),
        picks in proptest::collection::vec(vec_in(6, 0.0, 1.0), 3),
    ) {
        for (model, opts) in repository_models() {
            let report = analyse(&model, &opts.clone().counterexample_runs(0)).unwrap();
            prop_assert!(!report.incomplete);
            for run in runs_of(&model, &opts, &starts, &picks) {
                if let Err(e) = check_run(&model, &report, &run) {
                    prop_assert!(false, "{e}");
                }
            }
        }
    }
}

#[test]
fn the_check_fails_on_a_state_outside_the_sets() {
    // The check must be able to fail: a run of the bouncing ball from a
    // start above the initial box is not covered.
    let model = benchmarks::bouncing_ball();
    let opts = ReachOptions::new(5.0, 0.05)
        .max_jumps(2)
        .counterexample_runs(0);
    let report = analyse(&model, &opts).unwrap();
    let run = simulate(
        &model,
        ModeId(0),
        &[10.6, 0.0],
        &[],
        SimOptions::new(0.01, 5.0, 2),
    );
    assert!(check_run(&model, &report, &run).is_err());
    let inside = simulate(
        &model,
        ModeId(0),
        &[10.1, 0.0],
        &[],
        SimOptions::new(0.01, 5.0, 2),
    );
    check_run(&model, &report, &inside).unwrap();
}

#[test]
fn the_random_systems_jump_and_grow() {
    // The property above is only as strong as its cases: on a fixed sample
    // of them, many runs must jump (through identity and affine resets),
    // and both stable and unstable modes must occur.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut cases, mut jumping, mut affine_jumps, mut unstable, mut multi_mode) = (0, 0, 0, 0, 0);
    for _ in 0..200 {
        let c = proptest::strategy::ValueTree::current(&case().new_tree(&mut runner).unwrap());
        let model = build(&c);
        let opts = ReachOptions::new(c.horizon, c.step)
            .max_jumps(3)
            .counterexample_runs(0);
        let runs = runs_of(&model, &opts, &c.starts, &c.input_pick);
        cases += 1;
        if runs.iter().any(|r| !r.jumps.is_empty()) {
            jumping += 1;
        }
        if runs
            .iter()
            .flat_map(|r| &r.jumps)
            .any(|j| model.edge(j.edge).reset != AffineReset::Identity)
        {
            affine_jumps += 1;
        }
        unstable += usize::from(c.modes.iter().any(|m| !m.stable));
        multi_mode += usize::from(c.modes.len() > 1);
    }
    eprintln!(
        "{cases} cases: {jumping} with a jump, {affine_jumps} with an affine reset taken, {unstable} with an unstable mode, {multi_mode} with several modes"
    );
    assert!(jumping * 3 >= cases, "{jumping} of {cases} cases jump");
    assert!(
        affine_jumps * 6 >= cases,
        "{affine_jumps} of {cases} take an affine reset"
    );
    assert!(unstable * 3 >= cases && multi_mode * 2 >= cases);
}

/// The tank of `hybrid-automaton/tests/sx_community/`: in `fill`,
/// `x' = -0.5 x + u` with `u` a free input in [0, 1] (no flow there); the
/// jump to `drain` (`x' = -x`) when `x >= 1.5` resets `y` to any value in
/// [0, 0.5].
fn tank() -> (AffineModel, ReachOptions) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../hybrid-automaton/tests/sx_community");
    let sx = hybrid_automaton::system::Model::load(
        &dir.join("tank.xml"),
        Some(&dir.join("tank.cfg")),
        None,
    )
    .unwrap();
    let im = hybrid_analysis::reach::import::from_sx("tank.xml", &sx).unwrap();
    (im.model, ReachOptions::new(4.0, 0.01).max_jumps(3))
}

/// A run of the tank with the input switched to `signal[k]` every 0.1 time
/// units, the jump taken `delay` steps after the guard first holds (while
/// it holds), and `y` reset to `0.5 * choice`: RK4 with the input held
/// constant within each step, which is exact up to RK4's error.
fn tank_run(
    model: &AffineModel,
    x0: f64,
    signal: &[f64],
    delay: usize,
    choice: f64,
) -> hybrid_analysis::reach::Trajectory {
    use hybrid_analysis::reach::{EdgeId, SimEnd, SimJump, SimPoint, Trajectory};
    let dt = 0.01;
    let fill = model.mode_id("fill").unwrap();
    let drain = model.mode_id("drain").unwrap();
    let mut x = vec![x0, signal[0], 0.0];
    let mut mode = fill;
    let mut points = vec![SimPoint {
        t: 0.0,
        mode,
        x: x.clone(),
    }];
    let mut jumps = Vec::new();
    let mut waited = 0;
    for k in 0..400 {
        let t = k as f64 * dt;
        if mode == fill {
            x[1] = signal[(k / 10) % signal.len()];
            if x[0] >= 1.5 {
                if waited == delay {
                    let before = x.clone();
                    x[2] = 0.5 * choice;
                    jumps.push(SimJump {
                        edge: EdgeId(0),
                        t,
                        before: before.clone(),
                        after: x.clone(),
                    });
                    points.push(SimPoint {
                        t,
                        mode: fill,
                        x: before,
                    });
                    mode = drain;
                    points.push(SimPoint {
                        t,
                        mode,
                        x: x.clone(),
                    });
                }
                waited += 1;
            }
        }
        let f = |s: &[f64]| -> Vec<f64> {
            if mode == fill {
                vec![-0.5 * s[0] + s[1], 0.0, 1.0]
            } else {
                vec![-s[0], 0.0, 1.0]
            }
        };
        let add = |a: &[f64], b: &[f64], h: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(p, q)| p + h * q).collect()
        };
        let k1 = f(&x);
        let k2 = f(&add(&x, &k1, dt / 2.0));
        let k3 = f(&add(&x, &k2, dt / 2.0));
        let k4 = f(&add(&x, &k3, dt));
        for i in 0..3 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        points.push(SimPoint {
            t: t + dt,
            mode,
            x: x.clone(),
        });
    }
    Trajectory {
        points,
        jumps,
        end: SimEnd::Horizon,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Free inputs and set-valued resets: runs under random input signals
    /// (switching every 0.1) and random reset choices stay in the sets.
    #[test]
    fn free_inputs_and_set_valued_resets_stay_in_their_reachable_sets(
        x0 in 0.0f64..1.0,
        signal in proptest::collection::vec(0.0f64..1.0, 40),
        delay in 0usize..30,
        choice in 0.0f64..1.0,
    ) {
        let (model, opts) = tank();
        let report = analyse(&model, &opts.counterexample_runs(0)).unwrap();
        let run = tank_run(&model, x0, &signal, delay, choice);
        if let Err(e) = check_run(&model, &report, &run) {
            prop_assert!(false, "{e}");
        }
    }
}

#[test]
fn a_run_with_an_input_outside_its_bounds_leaves_the_sets() {
    // The check above can fail: an input of 3 (outside [0, 1]) drives x
    // where no computed set is.
    let (model, opts) = tank();
    let report = analyse(&model, &opts.counterexample_runs(0)).unwrap();
    let run = tank_run(&model, 0.0, &[3.0; 40], 1000, 0.0);
    assert!(check_run(&model, &report, &run).is_err());
    // And a reset choice outside [0, 0.5] is not among the computed jumps.
    let run = tank_run(&model, 1.0, &[1.0; 40], 0, 3.0);
    assert_eq!(run.jumps.len(), 1);
    assert!(check_run(&model, &report, &run).is_err());
}
