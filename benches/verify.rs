//! `verify` on two models, with building outside the timed region:
//!
//! - the paper's kinematic-free automaton from `spec/kinematic-free.toml`
//!   (paths of 20 targets), with the concrete search `hybrid-robot verify`
//!   uses (its atoms are opaque: witnesses are drawn controller states);
//! - a generated linear model of 50 modes with 12 linear atoms each over
//!   four named reals (4 atoms in each mode's invariant, 8 in its guards and
//!   stay condition), three edges per mode with affine resets: every check
//!   is decided by the search and its LPs, jumps included;
//! - one mode with 40 linear atoms in its two guards (the twin of
//!   `tests/defects/forty_atoms_disjoint.toml`): their disjointness is
//!   decided (asserted before measuring), where the search once stopped at
//!   16 atoms.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_robot::automaton::{AffineMap, Cmp, Edge, Guard, HybridAutomaton, Reset, Step};
use hybrid_robot::controller::{ControllerParams, build_automaton, sampling};
use hybrid_robot::verify::{self, VerifyOptions};
use hybrid_robot_cli::app::VERIFY_CASES;

/// Deterministic coefficients: a small linear congruential generator.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        // Integers in -4..=4, so that faces and vertices come up.
        ((self.0 >> 33) % 9) as f64 - 4.0
    }
}

/// `modes` modes in a ring, each with `per_mode` linear atoms (4 for its box
/// invariant, the rest for its guards and stay condition), edges to the
/// next mode, to the one after, and to a terminal mode.
fn linear_model(modes: u32, per_mode: usize) -> HybridAutomaton<u32, [f64; 4]> {
    let mut rng = Lcg(0x5eed);
    let stop = modes;
    let mut b = HybridAutomaton::builder("linear ring")
        .variables(&["x", "y", "z", "t"])
        .terminal(stop)
        .initial(0);
    for m in 0..modes {
        b = b.mode(m, |_: &mut [f64; 4]| Step::Advanced { dt: 1.0 });
        let bound = 10.0 + f64::from(m % 7);
        let box_atoms = [
            ([1.0, 0.0, 0.0, 0.0], Cmp::Le, bound),
            ([1.0, 0.0, 0.0, 0.0], Cmp::Ge, -bound),
            ([0.0, 1.0, 0.0, 0.0], Cmp::Le, bound),
            ([0.0, 0.0, 0.0, 1.0], Cmp::Le, 100.0),
        ];
        for (k, (a, c, rhs)) in box_atoms.iter().enumerate() {
            b = b.linear_atom(&format!("I{m}_{k}"), None, a.to_vec(), *c, *rhs);
        }
        let guards = per_mode - box_atoms.len();
        for k in 0..guards {
            let mut a: Vec<f64> = (0..4).map(|_| rng.next()).collect();
            if a.iter().all(|&v| v == 0.0) {
                a[k % 4] = 1.0;
            }
            let cmp = [Cmp::Le, Cmp::Ge, Cmp::Lt, Cmp::Gt][k % 4];
            b = b.linear_atom(&format!("G{m}_{k}"), None, a, cmp, rng.next());
        }
        b = b.invariant(
            m,
            Guard::parse(&format!("I{m}_0 & I{m}_1 & I{m}_2 & I{m}_3")).unwrap(),
        );
        let gd = |s: &str| Guard::parse(&s.replace('#', &m.to_string())).unwrap();
        let shrink = AffineMap::new(
            vec![
                vec![0.5, 0.0, 0.0, 0.0],
                vec![0.0, 0.5, 0.0, 0.0],
                vec![0.0, 0.0, 1.0, 0.0],
                vec![0.0, 0.0, 0.0, 0.0],
            ],
            vec![0.0, 0.0, 0.0, 0.0],
        );
        b = b
            .edge(
                Edge::new(&format!("{m}->next"), m, (m + 1) % modes)
                    .guard(gd("G#_0 & G#_1"))
                    .reset(Reset::affine(shrink.clone()))
                    .priority(2),
            )
            .edge(
                Edge::new(&format!("{m}->skip"), m, (m + 2) % modes)
                    .guard(gd("G#_2 & !G#_3"))
                    .reset(Reset::affine(shrink))
                    .priority(1),
            )
            .edge(Edge::new(&format!("{m}->stop"), m, stop).guard(gd("G#_4 | G#_5")))
            .stay(m, gd("!(G#_6 & G#_7)"));
    }
    b.build().expect("the generated model builds")
}

/// One mode whose two guards have 20 linear atoms each over `x, y` (a box
/// and 16 redundant half-planes): `x in [0, 10]` against `x in [11, 15]`,
/// so the guards are disjoint and the LP's infeasible core is two atoms.
fn forty_atoms() -> HybridAutomaton<&'static str, [f64; 2]> {
    let mut b = HybridAutomaton::builder("forty atoms")
        .variables(&["x", "y"])
        .mode("idle", |_: &mut [f64; 2]| Step::Advanced { dt: 1.0 })
        .terminal("a")
        .terminal("b")
        .initial("idle")
        .stay("idle", Guard::True);
    let mut a_atoms = vec![
        (vec![1.0, 0.0], Cmp::Ge, 0.0),
        (vec![1.0, 0.0], Cmp::Le, 10.0),
        (vec![0.0, 1.0], Cmp::Ge, 0.0),
        (vec![0.0, 1.0], Cmp::Le, 10.0),
    ];
    let mut b_atoms = vec![
        (vec![1.0, 0.0], Cmp::Ge, 11.0),
        (vec![1.0, 0.0], Cmp::Le, 15.0),
        (vec![0.0, 1.0], Cmp::Ge, 5.0),
        (vec![0.0, 1.0], Cmp::Le, 15.0),
    ];
    for k in 1..=16 {
        a_atoms.push((vec![1.0, 1.0], Cmp::Le, 20.0 + f64::from(k)));
        b_atoms.push((vec![1.0, -1.0], Cmp::Le, 10.0 + f64::from(k)));
    }
    let mut guards = Vec::new();
    for (prefix, atoms) in [("A", a_atoms), ("B", b_atoms)] {
        let mut names = Vec::new();
        for (k, (a, cmp, rhs)) in atoms.into_iter().enumerate() {
            let name = format!("{prefix}{k}");
            b = b.linear_atom(&name, None, a, cmp, rhs);
            names.push(name);
        }
        guards.push(Guard::parse(&names.join(" & ")).unwrap());
    }
    let gb = guards.pop().unwrap();
    let ga = guards.pop().unwrap();
    b.edge(Edge::new("to_a", "idle", "a").guard(ga))
        .edge(Edge::new("to_b", "idle", "b").guard(gb))
        .build()
        .expect("the forty-atom model builds")
}

fn bench_verify(c: &mut Criterion) {
    let spec =
        hybrid_robot::controller::kinematic_free_spec().expect("spec/kinematic-free.toml loads");
    let aut = build_automaton(&spec, &ControllerParams::default(), 20).expect("automaton builds");
    let opts = VerifyOptions::new().search(verify::Proptest(sampling::kf_state()), VERIFY_CASES);
    let report = verify::verify(&aut, &opts);
    println!(
        "verify `{}`: {} checks, {} failed, {} unverified",
        report.automaton,
        report.checks.len(),
        report.failures().count(),
        report.unverified().count()
    );
    assert_eq!(
        report.failures().count(),
        0,
        "the paper's model has no failing check"
    );

    let linear = linear_model(50, 12);
    let lopts = VerifyOptions::new();
    let lreport = verify::verify(&linear, &lopts);
    println!(
        "verify `{}` (50 modes, 12 linear atoms each): {} checks, {} failed, {} unverified",
        lreport.automaton,
        lreport.checks.len(),
        lreport.failures().count(),
        lreport.unverified().count()
    );
    let points = lreport
        .checks
        .iter()
        .flat_map(|c| &c.witnesses)
        .filter_map(|w| w.realisation())
        .filter(|r| r.point.is_some());
    let (exact, all) = points.fold((0, 0), |(e, n), r| (e + usize::from(r.exact), n + 1));
    println!("  {exact} of {all} witness points exact");

    let forty = forty_atoms();
    let fopts = VerifyOptions::new();
    let check = verify::disjointness(&forty, "idle", &fopts);
    println!("disjointness of `{}`: {check}", forty.name());
    assert_eq!(
        check.verdict,
        verify::Verdict::Pass,
        "the forty-atom guards are decided disjoint"
    );

    let mut group = c.benchmark_group("verify");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(10);
    group.bench_function("kinematic-free (20 targets, 2000 drawn states)", |b| {
        b.iter(|| verify::verify(black_box(&aut), &opts).checks.len())
    });
    group.bench_function("linear ring (50 modes x 12 linear atoms)", |b| {
        b.iter(|| verify::verify(black_box(&linear), &lopts).checks.len())
    });
    // The guard checks alone (each call builds its own context), apart from
    // the termination analysis that `verify` also runs.
    group.bench_function(
        "linear ring guard checks only (disjointness, exhaustiveness, dead edges, jumps)",
        |b| {
            b.iter(|| {
                let aut = black_box(&linear);
                let mut n = 0;
                for m in 0..50 {
                    n += usize::from(verify::disjointness(aut, m, &lopts).verdict.is_failed());
                    n += usize::from(verify::exhaustiveness(aut, m, &lopts).verdict.is_failed());
                }
                n + verify::dead_edges(aut, &lopts).len()
                    + verify::jump_consistency(aut, &lopts).len()
            })
        },
    );
    group.bench_function("disjointness of 40 linear atoms in one mode", |b| {
        b.iter(|| verify::disjointness(black_box(&forty), "idle", &fopts).verdict)
    });
    group.finish();
}

criterion_group!(benches, bench_verify);
criterion_main!(benches);
