//! A synthetic `RunReport` shaped like a Type 2 run (used by the figure and
//! output tests; no controller involved): a 20-target line tracked with the
//! step lengths of eq. 13, probe steps in q1, a q4 step at every target, and
//! four bends (targets 1, 6, 9, 18) whose resets make the end effector jump.

#![allow(dead_code)]

use hybrid_robot::controller::KfMode;
use hybrid_robot::controller::report::{
    BendCause, BendRecord, JumpRecord, PeriodRecord, RunReport, Summary, TraceRecord,
};
use std::collections::BTreeMap;

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

struct Sim {
    steps: Vec<PeriodRecord>,
    jumps: Vec<JumpRecord>,
    edges: BTreeMap<String, u64>,
    period: u64,
    jump: u64,
    mode: KfMode,
    target: usize,
    x: [f64; 3],
    goal: [f64; 3],
}

impl Sim {
    fn record(&self) -> PeriodRecord {
        let t = self.period as f64;
        PeriodRecord {
            period: self.period,
            jump: self.jump,
            mode: self.mode,
            target: self.target,
            joints: [
                0.6 * (t / 90.0).sin(),
                -0.4 + 0.3 * (t / 60.0).cos(),
                1.2 - 0.002 * t,
                0.1 * (t / 30.0).sin(),
            ],
            end_effector: self.x,
            target_position: self.goal,
            error_mm: norm(sub(self.goal, self.x)),
        }
    }
    fn step(&mut self, dt: u64) {
        self.period += dt;
        let r = self.record();
        self.steps.push(r);
    }
    fn go(&mut self, to: KfMode) {
        let before = self.record();
        let from = self.mode;
        self.mode = to;
        self.jump += 1;
        let edge = format!("{from}->{to}");
        *self.edges.entry(edge.clone()).or_default() += 1;
        self.jumps.push(JumpRecord {
            period: self.period,
            jump: self.jump,
            edge,
            from,
            to,
            before,
            after: self.record(),
        });
    }
    fn estimate(&mut self) {
        for _ in 0..4 {
            self.step(0);
        }
    }
}

/// The synthetic report; `bends` = whether to include the four bends.
pub fn report(bends: bool) -> RunReport {
    let (a, b) = ([-100.0, 200.0, 300.0], [-500.0, 600.0, 400.0]);
    let path: Vec<[f64; 3]> = (0..20)
        .map(|k| {
            let s = k as f64 / 19.0;
            [
                a[0] + (b[0] - a[0]) * s,
                a[1] + (b[1] - a[1]) * s,
                a[2] + (b[2] - a[2]) * s,
            ]
        })
        .collect();
    let mut sim = Sim {
        steps: Vec::new(),
        jumps: Vec::new(),
        edges: BTreeMap::new(),
        period: 0,
        jump: 0,
        mode: KfMode::Q1,
        target: 1,
        x: [-300.0, 150.0, 200.0],
        goal: path[0],
    };
    let mut bend_records = Vec::new();
    let bend_at = [1usize, 6, 9, 18];
    sim.estimate();
    sim.go(KfMode::Q2);
    let mut estimations = 1;
    for (k, goal) in path.iter().enumerate() {
        sim.target = k + 1;
        sim.goal = *goal;
        let mut bent = !bends || !bend_at.contains(&(k + 1));
        loop {
            let d = sub(sim.goal, sim.x);
            let e = norm(d);
            if e < 3.0 {
                break;
            }
            if !bent && e < 60.0 {
                // stall, then bend (q2 -> q3 -> q1 -> q2)
                sim.go(KfMode::Q3);
                let before = sim.x;
                sim.step(0);
                sim.x = [sim.x[0] + 25.0, sim.x[1] - 30.0, sim.x[2] + 20.0];
                sim.go(KfMode::Q1);
                bend_records.push(BendRecord {
                    target: k + 1,
                    cause: if k + 1 == 6 || k + 1 == 9 {
                        BendCause::Q2
                    } else {
                        BendCause::Q1
                    },
                    l1_before_mm: 500.0 - 10.0 * k as f64,
                    l1_after_mm: 480.0 - 5.0 * k as f64,
                    period: sim.period,
                    end_effector_before: before,
                    end_effector_after: sim.x,
                    outcome: "converged".into(),
                    made: true,
                });
                sim.estimate();
                estimations += 1;
                sim.go(KfMode::Q2);
                bent = true;
                continue;
            }
            let a = if e > 10.0 {
                3.0
            } else if e > 5.0 {
                1.0
            } else {
                0.5
            };
            sim.x = [
                sim.x[0] + a * d[0] / e,
                sim.x[1] + a * d[1] / e,
                sim.x[2] + a * d[2] / e,
            ];
            sim.step(1);
        }
        sim.go(KfMode::Q4);
        sim.step(0);
        sim.go(if k + 1 == path.len() {
            KfMode::Q5
        } else {
            KfMode::Q2
        });
    }
    let steps = sim.steps;
    let summary = Summary {
        scenario: "synthetic-type2".into(),
        controller_mode: hybrid_robot::controller::ControllerMode::Default,
        final_mode: hybrid_robot::controller::KfMode::Q5,
        termination: "terminal mode q5".into(),
        targets_total: path.len(),
        targets_reached: path.len(),
        infeasible_target: None,
        infeasible_reason: None,
        control_periods: sim.period,
        probe_moves: 4 * estimations,
        jacobian_estimations: estimations,
        sags: 0,
        lower_bound_control_periods: sim.period / 2,
        lower_bound_probe_moves: 4 * (1 + bend_records.len() as u64),
        max_period_motion_mm: 3.0,
        outside_motion_mm: 0.0,
        bends: bend_records,
        edges: sim.edges,
        max_error_at_reach_mm: 2.9,
        wall_time_ms: 1.25,
    };
    RunReport {
        summary,
        path,
        trace: TraceRecord {
            steps,
            jumps: sim.jumps,
        },
    }
}
