//! Shards: disjoint slices of one campaign's paths.

use super::CampaignError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::str::FromStr;

/// One slice of a campaign: the `index`-th (1-based) of `count` disjoint
/// slices of the same seeded path set (written `K/N` on the command line).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// Which slice, `1..=count`.
    pub index: u64,
    /// How many slices.
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 1, count: 1 }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard: write K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        let shard = Shard { index, count };
        shard.check().map_err(|_| bad())?;
        Ok(shard)
    }
}

impl Shard {
    /// The whole campaign, `1/1`.
    pub fn whole(&self) -> bool {
        self.count == 1
    }

    pub(super) fn check(&self) -> Result<(), CampaignError> {
        if self.count == 0 || self.index == 0 || self.index > self.count {
            return Err(CampaignError::Settings(format!(
                "shard {self}: need 1 <= K <= N"
            )));
        }
        Ok(())
    }

    /// The path positions (0-based, of `0..paths`) in this slice: contiguous,
    /// disjoint across the `count` slices, together covering every path, and
    /// differing in size by at most one.
    pub fn range(&self, paths: u64) -> Range<u64> {
        let count = self.count.max(1) as u128;
        let slice = |k: u64| -> u64 { ((paths as u128 * k as u128) / count) as u64 };
        let index = self.index.clamp(1, self.count.max(1));
        slice(index - 1)..slice(index)
    }
}
