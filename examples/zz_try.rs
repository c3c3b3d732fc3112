use hybrid_robot::controller::*;
use hybrid_robot::scenario::Scenario;
use nalgebra::Vector3;
fn main() {
    let file = std::env::args().nth(1).unwrap();
    let mode = std::env::args().nth(2).unwrap_or("default".into());
    let s = Scenario::load(std::path::Path::new(&file)).unwrap();
    let mut params: ControllerParams = s.controller_with(&ControllerParams::default()).unwrap();
    params.mode = if mode == "paper" {
        ControllerMode::Paper
    } else {
        ControllerMode::Default
    };
    let mut cfg = RunConfig::new(
        &s.name,
        s.targets.iter().map(|p| Vector3::from(*p)).collect(),
    );
    cfg.params = params;
    let out = run(&cfg).unwrap();
    let sm = &out.report.summary;
    println!(
        "{} {} reached {}/{} periods {} probes {} est {} maxerr {:.3} wall {:.2}ms",
        sm.final_mode,
        sm.termination,
        sm.targets_reached,
        sm.targets_total,
        sm.control_periods,
        sm.probe_moves,
        sm.jacobian_estimations,
        sm.max_error_at_reach_mm,
        sm.wall_time_ms
    );
    for b in &sm.bends {
        println!(
            "  bend target {} {:?} L1 {:.1} -> {:.1} {}",
            b.target, b.cause, b.l1_before_mm, b.l1_after_mm, b.outcome
        );
    }
    println!("  edges {:?}", sm.edges);
    if let Some(r) = &sm.infeasible_reason {
        println!("  {r}");
    }
}
