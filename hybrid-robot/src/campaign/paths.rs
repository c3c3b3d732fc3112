//! The random paths of a campaign: three kinds, each generated from its own
//! seed, with the outcome its kind predicts.

use crate::arm::DeformableArm;
use crate::controller::KfMode;
use nalgebra::{Vector3, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The kinds of random path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathKind {
    /// A random walk of reachable points of the initial workspace: q5, no bend.
    Inside,
    /// A line from near the base (inside the initial workspace's hole) outwards: q5 after bends.
    NeedsBend,
    /// Reachable targets, then one beyond `L_max1 + L_max2`: q6 at that target.
    Beyond,
}

impl PathKind {
    /// All kinds, in the order of the default mix.
    pub const ALL: [PathKind; 3] = [PathKind::Inside, PathKind::NeedsBend, PathKind::Beyond];

    /// Whether a kinematic-free controller can track it.
    pub fn feasible(self) -> bool {
        self != PathKind::Beyond
    }

    /// `inside`, `needs_bend` or `beyond` (as in the JSON report).
    pub fn name(self) -> &'static str {
        match self {
            PathKind::Inside => "inside",
            PathKind::NeedsBend => "needs_bend",
            PathKind::Beyond => "beyond",
        }
    }
}

impl fmt::Display for PathKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PathKind {
    type Err = String;
    fn from_str(s: &str) -> Result<PathKind, String> {
        match s.trim() {
            "inside" => Ok(PathKind::Inside),
            "needs_bend" | "needs-bend" => Ok(PathKind::NeedsBend),
            "beyond" => Ok(PathKind::Beyond),
            other => Err(format!(
                "`{other}` is not a path kind: write inside, needs_bend or beyond"
            )),
        }
    }
}

/// One random path and what its kind predicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RandomPath {
    /// Index in the campaign (`None` for a replay from a seed).
    pub index: Option<u64>,
    /// Seed it was generated from.
    pub seed: u64,
    /// Its kind.
    pub kind: PathKind,
    /// The targets, world mm.
    pub targets: Vec<[f64; 3]>,
    /// The predicted final mode (`q5` or `q6`).
    pub expected_mode: KfMode,
    /// For `Beyond`: the first infeasible target (1-based).
    pub expected_infeasible_target: Option<usize>,
}

impl RandomPath {
    /// How many targets the run must track: all of a feasible path, those
    /// before the first infeasible one of a `Beyond` path.
    pub fn tracked_targets(&self) -> usize {
        match self.expected_infeasible_target {
            Some(k) => k.saturating_sub(1).min(self.targets.len()),
            None => self.targets.len(),
        }
    }

    /// The targets as vectors.
    pub fn points(&self) -> Vec<Vector3<f64>> {
        self.targets.iter().map(|p| Vector3::from(*p)).collect()
    }
}

/// The per-path seed: a 64-bit mix of the campaign seed and the index.
pub fn path_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The kind of path `index` in the default mix (half inside, a quarter each of the others).
pub fn kind_of(index: u64) -> PathKind {
    match index % 4 {
        0 | 1 => PathKind::Inside,
        2 => PathKind::NeedsBend,
        _ => PathKind::Beyond,
    }
}

/// The campaign index of position `position` when only `kinds` are run:
/// the `position`-th (0-based) index whose [`kind_of`] is in `kinds`.
/// `None` when `kinds` is empty.
pub fn index_of_position(position: u64, kinds: &[PathKind]) -> Option<u64> {
    let residues: Vec<u64> = (0..4).filter(|r| kinds.contains(&kind_of(*r))).collect();
    let per_block = residues.len() as u64;
    let r = residues.get((position % per_block.max(1)) as usize)?;
    Some((position / per_block) * 4 + r)
}

/// Generates path `index` of a campaign of `targets` targets per path.
pub fn generate_path(arm: &DeformableArm, seed: u64, index: u64, targets: usize) -> RandomPath {
    let mut p = generate_from_seed(arm, kind_of(index), path_seed(seed, index), targets);
    p.index = Some(index);
    p
}

/// Generates the path of `kind` from its own seed (what [`generate_path`]
/// does for index `i` with `path_seed(seed, i)` and `kind_of(i)`).
pub fn generate_from_seed(
    arm: &DeformableArm,
    kind: PathKind,
    path_seed: u64,
    targets: usize,
) -> RandomPath {
    let mut rng = ChaCha8Rng::seed_from_u64(path_seed);
    let targets = targets.max(1);
    let (pts, infeasible) = match kind {
        PathKind::Inside => (random_walk(arm, &mut rng, targets), None),
        PathKind::NeedsBend => (inward_line(arm, &mut rng, targets), None),
        PathKind::Beyond => {
            let k = if targets > 1 {
                rng.random_range(1..targets)
            } else {
                0
            };
            let mut pts = random_walk(arm, &mut rng, k);
            let r0 = arm.points().r0;
            let reach = arm.l_max1() + arm.l_max2();
            let dir = random_unit(&mut rng);
            let d = reach + rng.random_range(50.0..300.0);
            while pts.len() < targets {
                pts.push(r0 + dir * (d + 10.0 * (pts.len() - k) as f64));
            }
            (pts, Some(k + 1))
        }
    };
    RandomPath {
        index: None,
        seed: path_seed,
        kind,
        targets: pts.iter().map(|p| [p.x, p.y, p.z]).collect(),
        expected_mode: if kind.feasible() {
            KfMode::Q5
        } else {
            KfMode::Q6
        },
        expected_infeasible_target: infeasible,
    }
}

fn random_unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

/// Targets about 10 mm apart, each the end effector of a joint vector that
/// stays well inside the limits: reachable with the initial link shapes.
fn random_walk(arm: &DeformableArm, rng: &mut ChaCha8Rng, n: usize) -> Vec<Vector3<f64>> {
    let cfg = arm.config();
    let lo = Vector4::from(cfg.theta_min);
    let hi = Vector4::from(cfg.theta_max);
    let mut theta = arm.joints();
    let mut out = Vec::with_capacity(n);
    let mut last = arm.points().end_effector;
    while out.len() < n {
        // A random joint direction scaled to move the tool about 10 mm.
        let dir = Vector4::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let mut step = dir * 0.01;
        for _ in 0..8 {
            let x = arm.end_effector_at(&(theta + step));
            let moved = (x - last).norm();
            if moved > 1e-9 {
                step *= 10.0 / moved;
            }
        }
        let mut next = theta + step;
        // Keep joints in the middle 60 % of their range (pull back towards the start otherwise).
        for i in 0..4 {
            let c = 0.5 * (lo[i] + hi[i]);
            let half = 0.3 * (hi[i] - lo[i]);
            if (next[i] - c).abs() > half {
                next[i] = theta[i] - step[i];
            }
        }
        theta = next;
        last = arm.end_effector_at(&theta);
        out.push(last);
    }
    out
}

/// A line from 150-200 mm from the base (inside the hole of the initial
/// workspace) out to 350-550 mm, in front of the base (within 40 degrees of
/// its z axis), like Type 2.
fn inward_line(arm: &DeformableArm, rng: &mut ChaCha8Rng, n: usize) -> Vec<Vector3<f64>> {
    let base = arm.config().base;
    let z = Vector3::new(base[0][2], base[1][2], base[2][2]);
    let r0 = arm.points().r0;
    let mut dir = || loop {
        let u = random_unit(rng);
        if u.dot(&z) > 40f64.to_radians().cos() {
            return u;
        }
    };
    let (u0, u1) = (dir(), dir());
    let d0 = rng.random_range(150.0..200.0);
    let d1 = rng.random_range(350.0..550.0);
    let (p0, p1) = (r0 + u0 * d0, r0 + u1 * d1);
    (0..n)
        .map(|i| {
            let t = if n > 1 {
                i as f64 / (n - 1) as f64
            } else {
                0.0
            };
            p0 + (p1 - p0) * t
        })
        .collect()
}
