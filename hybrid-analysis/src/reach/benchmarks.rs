//! Affine models to analyse and to measure the analysis on.
//!
//! - [`bouncing_ball`]: SpaceEx's `bball` (JuliaReach's SpaceExParser.jl
//!   examples): `x' = v, v' = -1` in `x >= 0`, bounce at `x = 0, v <= 0`
//!   with `v := -0.75 v`, from `10 <= x <= 10.2, v = 0`; forbidden: above
//!   the start, `x >= 10.5`.
//! - [`thermostat`]: the thermostat of `examples/thermostat.rs` with the
//!   good heater (30 °C): `T' = 0.05 (30 - T)` heating, `T' = 0.05 (10 - T)`
//!   idle, a clock `tau` reset at each switch, heating for at most 60 s;
//!   from `15 <= T <= 16`; forbidden: `T >= 22.5` or `T <= 14`.
//! - [`switched_oscillator`]: five variables, three modes — a damped
//!   rotation `(x, y)` kept oscillating by a relay on the sign of `y`, and a
//!   third-order low-pass filter `f1, f2, f3` of `x`; the modes are the
//!   upper half-plane and the two lower quadrants, one edge resets the
//!   filter's last stage; forbidden: `f3 >= limit` (`limit` is a parameter
//!   so that the same model can be safe, unsafe, or touched only by the
//!   over-approximation).
//! - [`rendezvous`]: a spacecraft rendezvous in the manner of the ARCH
//!   benchmark (Chan and Mitra's SRNA/SRA), with numbers of our own: the
//!   chaser's position `(x, y)` and velocity `(vx, vy)` relative to the
//!   target and a clock `t`; a gentle controller in `approach`
//!   (`x <= -100`), a firmer one in `attempt` (`x >= -100`), free drift in
//!   the linearised orbit dynamics (`passive`) once the mission is aborted
//!   at `t = 120`; forbidden: overshooting the target, `x >= 20` in
//!   `attempt`.

use super::model::{AffineFlow, AffineModel, AffineReset, Polytope};

/// SpaceEx's bouncing ball (see the module docs).
pub fn bouncing_ball() -> AffineModel {
    let n = 2;
    let mut b = AffineModel::builder("bouncing ball", &["x", "v"]);
    let fly = b.mode(
        "always",
        AffineFlow::new(vec![vec![0.0, 1.0], vec![0.0, 0.0]], vec![0.0, -1.0]),
        Polytope::everything().var_ge(n, 0, 0.0),
    );
    b.edge(
        "hop",
        fly,
        fly,
        Polytope::everything()
            .var_le(n, 0, 0.0)
            .var_ge(n, 0, 0.0)
            .var_le(n, 1, 0.0),
        AffineReset::Map {
            matrix: vec![vec![1.0, 0.0], vec![0.0, -0.75]],
            offset: vec![0.0, 0.0],
        },
    );
    b.initial_box(fly, vec![10.0, 0.0], vec![10.2, 0.0]);
    b.forbidden(None, Polytope::everything().var_ge(n, 0, 10.5));
    b.build().expect("a valid model")
}

/// The thermostat (see the module docs).
pub fn thermostat() -> AffineModel {
    let n = 2;
    let (t_max, t_min, rate, heater, room, timeout) = (22.0, 18.0, 0.05, 30.0, 10.0, 60.0);
    let mut b = AffineModel::builder("thermostat", &["T", "tau"]);
    let flow = |target: f64| {
        AffineFlow::new(
            vec![vec![-rate, 0.0], vec![0.0, 0.0]],
            vec![rate * target, 1.0],
        )
    };
    let heating = b.mode(
        "heating",
        flow(heater),
        Polytope::everything()
            .var_le(n, 0, t_max)
            .var_le(n, 1, timeout),
    );
    let idle = b.mode(
        "idle",
        flow(room),
        Polytope::everything().var_ge(n, 0, t_min),
    );
    let restart = || AffineReset::assign(n, &[(1, 0.0)]);
    b.edge(
        "reached",
        heating,
        idle,
        Polytope::everything().var_ge(n, 0, t_max),
        restart(),
    );
    b.edge(
        "timeout",
        heating,
        idle,
        Polytope::everything()
            .var_ge(n, 1, timeout)
            .var_le(n, 0, t_max),
        restart(),
    );
    b.edge(
        "cooled",
        idle,
        heating,
        Polytope::everything().var_le(n, 0, t_min),
        restart(),
    );
    b.initial_box(heating, vec![15.0, 0.0], vec![16.0, 0.0]);
    b.forbidden(None, Polytope::everything().var_ge(n, 0, 22.5));
    b.forbidden(None, Polytope::everything().var_le(n, 0, 14.0));
    b.build().expect("a valid model")
}

/// The switched oscillator with a filter (see the module docs), forbidden
/// set `f3 >= limit`.
pub fn switched_oscillator(limit: f64) -> AffineModel {
    let n = 5;
    let (alpha, omega, relay, beta) = (0.05, 0.25, 0.1, 0.5);
    let flow = |push: f64, damping: f64| {
        AffineFlow::new(
            vec![
                vec![-damping, omega, 0.0, 0.0, 0.0],
                vec![-omega, -damping, 0.0, 0.0, 0.0],
                vec![beta, 0.0, -beta, 0.0, 0.0],
                vec![0.0, 0.0, beta, -beta, 0.0],
                vec![0.0, 0.0, 0.0, beta, -beta],
            ],
            vec![0.0, push, 0.0, 0.0, 0.0],
        )
    };
    let mut b = AffineModel::builder("switched oscillator", &["x", "y", "f1", "f2", "f3"]);
    let up = b.mode(
        "up",
        flow(relay, alpha),
        Polytope::everything().var_ge(n, 1, 0.0),
    );
    let down_right = b.mode(
        "down_right",
        flow(-relay, alpha),
        Polytope::everything().var_le(n, 1, 0.0).var_ge(n, 0, 0.0),
    );
    let down_left = b.mode(
        "down_left",
        flow(-relay, 2.0 * alpha),
        Polytope::everything().var_le(n, 1, 0.0).var_le(n, 0, 0.0),
    );
    b.edge(
        "fall",
        up,
        down_right,
        Polytope::everything().var_le(n, 1, 0.0).var_ge(n, 0, 0.0),
        AffineReset::Identity,
    );
    b.edge(
        "cross",
        down_right,
        down_left,
        Polytope::everything().var_le(n, 0, 0.0),
        AffineReset::Identity,
    );
    let mut bleed: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    bleed[4] = vec![0.0, 0.0, 0.0, 0.2, 0.8];
    b.edge(
        "rise",
        down_left,
        up,
        Polytope::everything().var_ge(n, 1, 0.0),
        AffineReset::Map {
            matrix: bleed,
            offset: vec![0.0; n],
        },
    );
    b.initial_box(
        up,
        vec![-1.1, 0.0, 0.0, 0.0, 0.0],
        vec![-0.9, 0.2, 0.0, 0.0, 0.0],
    );
    b.forbidden(None, Polytope::everything().var_ge(n, 4, limit));
    b.build().expect("a valid model")
}

/// The rendezvous (see the module docs). The controllers are critically
/// damped (`s^2 + 0.2 s + 0.01` in `approach`, `s^2 + 0.4 s + 0.04` in
/// `attempt`) plus the orbit's coupling `2 n` between the axes
/// (`n = 0.004` rad/s); the passive mode is the Clohessy–Wiltshire drift
/// `vx' = 3 n^2 x + 2 n vy`, `vy' = -2 n vx`. Unlike the ARCH models'
/// controllers (damping 2.9 and 19.2 per second), these are slow enough
/// that a step of 1 s is a sensible step for them.
pub fn rendezvous() -> AffineModel {
    let n = 5;
    let orbit: f64 = 0.004;
    let coupling = 2.0 * orbit;
    let controlled = |k: f64, d: f64| {
        AffineFlow::new(
            vec![
                vec![0.0, 0.0, 1.0, 0.0, 0.0],
                vec![0.0, 0.0, 0.0, 1.0, 0.0],
                vec![-k, 0.0, -d, coupling, 0.0],
                vec![0.0, -k, -coupling, -d, 0.0],
                vec![0.0, 0.0, 0.0, 0.0, 0.0],
            ],
            vec![0.0, 0.0, 0.0, 0.0, 1.0],
        )
    };
    let drift = AffineFlow::new(
        vec![
            vec![0.0, 0.0, 1.0, 0.0, 0.0],
            vec![0.0, 0.0, 0.0, 1.0, 0.0],
            vec![3.0 * orbit * orbit, 0.0, 0.0, coupling, 0.0],
            vec![0.0, 0.0, -coupling, 0.0, 0.0],
            vec![0.0, 0.0, 0.0, 0.0, 0.0],
        ],
        vec![0.0, 0.0, 0.0, 0.0, 1.0],
    );
    let (x, t) = (0, 4);
    let (switch, abort) = (-100.0, 120.0);
    let mut b = AffineModel::builder("rendezvous", &["x", "y", "vx", "vy", "t"]);
    let approach = b.mode(
        "approach",
        controlled(0.01, 0.2),
        Polytope::everything()
            .var_le(n, x, switch)
            .var_le(n, t, abort),
    );
    let attempt = b.mode(
        "attempt",
        controlled(0.04, 0.4),
        Polytope::everything()
            .var_ge(n, x, switch)
            .var_le(n, t, abort),
    );
    let passive = b.mode("passive", drift, Polytope::everything().var_ge(n, t, abort));
    b.edge(
        "close",
        approach,
        attempt,
        Polytope::everything().var_ge(n, x, switch),
        AffineReset::Identity,
    );
    for (label, from) in [("abort_approach", approach), ("abort_attempt", attempt)] {
        b.edge(
            label,
            from,
            passive,
            Polytope::everything().var_ge(n, t, abort),
            AffineReset::Identity,
        );
    }
    b.initial_box(
        approach,
        vec![-900.0, -400.0, 0.0, 0.0, 0.0],
        vec![-850.0, -350.0, 0.0, 0.0, 0.0],
    );
    b.forbidden(Some(attempt), Polytope::everything().var_ge(n, x, 20.0));
    b.build().expect("a valid model")
}
