//! The default's periods against the path bound, on 2,000 paths of each of
//! two seeds other than the README's: at most 1.10x the bound on paths
//! inside the workspace and 1.3x on paths that need bends, with every
//! feasible path tracked. The same campaign with the one-target lookahead
//! (`plan_horizon = 0`, the step the default had before the whole-period
//! planner) is held to the same success and needs more periods inside, so
//! the test fails if the planner stops paying for itself.

use hybrid_robot::campaign::{CampaignSettings, PathKind, run_campaign};
use hybrid_robot::controller::{ControllerMode, ControllerParams};

fn campaign(seed: u64, plan_horizon: u32) -> hybrid_robot::campaign::CampaignReport {
    let settings = CampaignSettings {
        paths: 2000,
        seed,
        controllers: vec![ControllerMode::Default],
        params: ControllerParams {
            plan_horizon,
            ..ControllerParams::default()
        },
        ..CampaignSettings::default()
    };
    run_campaign(&settings, &()).expect("the campaign runs")
}

#[test]
fn the_default_needs_at_most_the_goal_ratios_of_the_path_bound() {
    for seed in [5, 11] {
        let planned = campaign(seed, ControllerParams::default().plan_horizon);
        let lookahead = campaign(seed, 0);
        let of = |r: &hybrid_robot::campaign::CampaignReport, kind| {
            let t = &r.by_kind[&kind][&ControllerMode::Default];
            (
                t.control_periods,
                t.path_bound,
                t.succeeded,
                t.feasible_paths,
            )
        };
        // (kind, goal as numerator / denominator of the path bound)
        for (kind, num, den) in [(PathKind::Inside, 110, 100), (PathKind::NeedsBend, 13, 10)] {
            let (p, b, ok, feasible) = of(&planned, kind);
            assert_eq!(ok, feasible, "seed {seed}: {kind} paths not tracked");
            assert!(
                p * den <= b * num,
                "seed {seed}: {kind} {p} periods > {num}/{den} x the path bound {b}"
            );
            let (l, lb, l_ok, _) = of(&lookahead, kind);
            assert!(
                l_ok <= ok,
                "seed {seed}: the lookahead tracked more {kind} paths"
            );
            if kind == PathKind::Inside {
                assert_eq!(lb, b, "the bound depends on the paths alone");
                assert!(
                    l * 100 >= p * 103,
                    "seed {seed}: the lookahead needs {l}, the planner {p}: no 3 % gain"
                );
            }
        }
    }
}
