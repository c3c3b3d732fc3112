//! Campaigns: many seeded random paths run in parallel, with a report that
//! says how each kind of path fared, and comparisons of controllers.
//!
//! # Paths
//!
//! A campaign of `N` paths runs the first `N` indices `i = 0, 1, 2, ...`
//! whose kind ([`kind_of`]: half [`PathKind::Inside`], a quarter each of
//! [`PathKind::NeedsBend`] and [`PathKind::Beyond`]) is among the selected
//! kinds (all three by default). Path `i` is generated from its own seed
//! [`path_seed`]`(seed, i)` and its kind alone ([`generate_path`]), so a
//! campaign is reproducible and any run can be replayed from that seed and
//! kind ([`replay`], `hybrid-robot campaign --replay SEED --kind KIND`).
//! Paths are tallied a few thousand at a time as they end, so a campaign's
//! memory does not grow with its number of paths (only with the runs that
//! end other than their kind predicts, which the report lists).
//!
//! # Shards
//!
//! `--shard K/N` runs the `K`-th of `N` contiguous, disjoint slices of the
//! campaign's paths ([`Shard::range`]). A report keeps only integer totals
//! (plus wall times), so [`CampaignReport::merge`] of the `N` shard reports
//! adds them up and recomputes every derived figure: the result equals the
//! unsharded report in every field but the wall-time ones.
//!
//! # Bounds and references
//!
//! A **bound** here is a theorem, proved where it is computed, for the
//! runs it says it covers; a figure that is not is called a **reference**.
//!
//! - `path_bound` ([`path_bound()`]): from the path alone, the same for
//!   every controller: the fewest periods a tool that moves at most the step
//!   cap per period, and only in periods, needs to enter every target's
//!   `r_th`-ball in order (the larger of the certified shortest visiting
//!   path over the cap and the legs' count). A run with a period over the
//!   cap (`runs_exceeding_cap`) or motion outside the periods is held to
//!   the bound weakened by its own motion ([`bound_for_run`]);
//!   `runs_below_path_bound` counts runs below what it proves for them.
//! - `consistency`: each run's own bookkeeping, built from its reach points
//!   and motion (`lower_bound_control_periods`, proof on
//!   `KfState::target_reached`; `lower_bound_probe_moves`, proof on
//!   `Counters::lower_bound_probe_moves`) and `runs_below_bound` (0 unless
//!   the bookkeeping is wrong). They depend on the run, so they compare no
//!   controllers.
//! - `reference_control_periods` ([`reference_control_periods`]): the ideal
//!   walker that starts every target at the previous one and steps 3 mm
//!   straight at it; runs can beat it.
//!
//! Why each is sound, and what the runs do that the path bound does not
//! cover: `docs/design/comparisons.md`.
//!
//! # Comparisons
//!
//! With `--compare`, every path runs with each controller. Each controller
//! is compared with those ranked before it (the oracle, then the paper's):
//! [`PairComparison`] divides its totals by the other's over the paths on
//! which both ended as the path's kind predicts, per kind and over all.

mod bounds;
mod compare;
mod end;
mod markdown;
mod path_bound;
mod paths;
mod report;
mod run;
mod shard;
mod tally;

pub use bounds::reference_control_periods;
pub use compare::{PairComparison, PairTotals, Side, pairs_of};
pub use end::RunEnd;
pub use path_bound::{
    DualRejected, GAP_TOLERANCE, PathBound, PathBoundError, check_dual, check_dual_against,
    legs_bound, path_bound,
};
pub use paths::{
    PathKind, RandomPath, generate_from_seed, generate_path, index_of_position, kind_of, path_seed,
};
pub use report::{CampaignHeader, CampaignReport, EDGES, PathBoundTotals, Unexpected};
pub use run::{
    CampaignSettings, MAX_TARGETS, PathResult, Progress, Replay, bound_for_run, replay,
    run_campaign, run_path,
};
pub use shard::Shard;
pub use tally::{Consistency, ControllerTotals, PerController};

use crate::controller::ControllerError;

/// Errors in setting up a campaign or merging reports.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// A setting is out of range.
    #[error("campaign: {0}")]
    Settings(String),
    /// The controller could not be built or run.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// Reports to merge do not make up one campaign.
    #[error("merge: {0}")]
    Merge(String),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{ArmConfig, DeformableArm};
    use crate::controller::ControllerMode;
    use nalgebra::Vector3;
    use run::run_campaign_in_chunks;

    /// The report with every wall-time field set to 0.
    fn without_wall_times(mut r: CampaignReport) -> CampaignReport {
        r.wall_time_s = 0.0;
        r.paths_per_second = 0.0;
        r.controllers
            .values_mut()
            .for_each(|t| t.wall_time_ms = 0.0);
        for per in r.by_kind.values_mut() {
            per.values_mut().for_each(|t| t.wall_time_ms = 0.0);
        }
        for p in r.pairs.values_mut() {
            for t in std::iter::once(&mut p.all).chain(p.by_kind.values_mut()) {
                t.numerator.wall_time_ms = 0.0;
                t.denominator.wall_time_ms = 0.0;
                t.ratio.remove("wall_time_ms");
            }
        }
        r
    }

    #[test]
    fn tallying_in_chunks_gives_the_report_of_one_pass() {
        let settings = CampaignSettings {
            paths: 11,
            targets: 6,
            seed: 3,
            controllers: vec![
                ControllerMode::Paper,
                ControllerMode::Default,
                ControllerMode::Oracle,
            ],
            ..CampaignSettings::default()
        };
        let whole = run_campaign_in_chunks(&settings, &(), u64::MAX).unwrap();
        assert_eq!(whole.header.paths_run, 11);
        assert_eq!(whole.controllers[&ControllerMode::Paper].paths, 11);
        assert_eq!(
            whole.pairs.keys().collect::<Vec<_>>(),
            ["default/oracle", "default/paper", "paper/oracle"]
        );
        for chunk in [1, 4, 11] {
            let chunked = run_campaign_in_chunks(&settings, &(), chunk).unwrap();
            assert_eq!(
                without_wall_times(chunked),
                without_wall_times(whole.clone()),
                "chunk {chunk}"
            );
        }
    }

    #[test]
    fn shards_partition_the_path_set() {
        for paths in [0u64, 1, 7, 100, 1001] {
            for count in 1..=9u64 {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard { index, count }.range(paths);
                    assert_eq!(r.start, next, "contiguous and disjoint");
                    let len = r.end - r.start;
                    assert!(len == paths / count || len == paths / count + 1);
                    next = r.end;
                }
                assert_eq!(next, paths, "covers every path");
            }
        }
    }

    #[test]
    fn shard_syntax() {
        assert_eq!("2/8".parse::<Shard>(), Ok(Shard { index: 2, count: 8 }));
        assert_eq!(Shard { index: 3, count: 4 }.to_string(), "3/4");
        for bad in ["0/4", "5/4", "1/0", "1", "a/b", "-1/4", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn positions_of_a_kind_subset_enumerate_exactly_those_indices() {
        let subsets: [&[PathKind]; 4] = [
            &PathKind::ALL,
            &[PathKind::Inside],
            &[PathKind::NeedsBend, PathKind::Beyond],
            &[PathKind::Beyond, PathKind::Inside],
        ];
        for kinds in subsets {
            // Brute force: the indices of those kinds, in order.
            let expected: Vec<u64> = (0..200).filter(|i| kinds.contains(&kind_of(*i))).collect();
            let got: Vec<u64> = (0..expected.len() as u64)
                .map(|p| index_of_position(p, kinds).unwrap())
                .collect();
            assert_eq!(got, expected, "{kinds:?}");
        }
        assert_eq!(index_of_position(3, &[]), None);
        assert_eq!(index_of_position(5, &PathKind::ALL), Some(5));
    }

    #[test]
    fn path_kind_names_round_trip() {
        for k in PathKind::ALL {
            assert_eq!(k.name().parse::<PathKind>(), Ok(k));
            let json = serde_json::to_value(k).unwrap();
            assert_eq!(json.as_str(), Some(k.name()));
        }
        assert_eq!("needs-bend".parse::<PathKind>(), Ok(PathKind::NeedsBend));
        assert!("outside".parse::<PathKind>().is_err());
    }

    #[test]
    fn a_beyond_path_tracks_only_the_targets_before_the_infeasible_one() {
        let arm = DeformableArm::new(ArmConfig::default()).unwrap();
        for i in 0..40 {
            let p = generate_path(&arm, 7, i, 12);
            assert_eq!(p.targets.len(), 12);
            assert_eq!(p.kind, kind_of(i));
            match p.kind {
                PathKind::Beyond => {
                    let k = p.expected_infeasible_target.unwrap();
                    assert_eq!(p.tracked_targets(), k - 1);
                    let r0 = arm.points().r0;
                    let reach = arm.l_max1() + arm.l_max2();
                    let t = Vector3::from(p.targets[k - 1]);
                    assert!((t - r0).norm() > reach, "target {k} is beyond reach");
                    for q in &p.targets[..k - 1] {
                        assert!((Vector3::from(*q) - r0).norm() <= reach);
                    }
                }
                _ => assert_eq!(p.tracked_targets(), 12),
            }
            // A path is its seed and kind: the replay generator gives the same targets.
            let again = generate_from_seed(&arm, p.kind, p.seed, 12);
            assert_eq!(again.targets, p.targets);
        }
    }
}
