//! The measurement behind the `q2_reset_fraction` decision in
//! `spec/kinematic-free.toml`: the default controller on the paths that need
//! a bend, for several fractions of the way eq. 11 moves a joint that hit
//! its limit back towards its middle (1 is the paper's: all the way).
//!
//! `cargo run --release --example q2_reset_fraction [PATHS]` prints, per
//! seed and fraction, the control periods of the paths that ended as
//! predicted, how many did, and the change against the paper's fraction.

use hybrid_robot::campaign::{CampaignSettings, PathKind, run_campaign};
use hybrid_robot::controller::{ControllerMode, ControllerParams};

fn main() {
    let paths: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(2000);
    let fractions = [0.1, 0.25, 0.4, 0.5, 0.6, 1.0];
    println!("needs_bend paths per seed: {paths}, controller default");
    println!("seed  fraction  as_predicted  control_periods  vs 1.0");
    for seed in [0u64, 1, 7] {
        let mut rows = Vec::new();
        for &f in &fractions {
            let settings = CampaignSettings {
                paths,
                seed,
                kinds: vec![PathKind::NeedsBend],
                controllers: vec![ControllerMode::Default],
                params: ControllerParams {
                    q2_reset_fraction: f,
                    ..ControllerParams::default()
                },
                ..CampaignSettings::default()
            };
            let report = run_campaign(&settings, &()).expect("a valid campaign");
            let t = &report.controllers[&ControllerMode::Default];
            rows.push((f, t.as_predicted, t.control_periods));
        }
        let paper = rows.last().map(|r| r.2 as f64).unwrap_or(f64::NAN);
        for (f, ok, periods) in rows {
            println!(
                "{seed:>4}  {f:>8}  {ok:>12}  {periods:>15}  {:>+6.1} %",
                100.0 * (periods as f64 / paper - 1.0)
            );
        }
    }
}
