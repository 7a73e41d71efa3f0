//! Deterministic slices of a benchmark, so a cluster job array can split one run.

use std::fmt;
use std::str::FromStr;

use crate::BenchError;

/// Shard `index` of `count` (0-based index), written `i/n` on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, 0 ≤ index < count.
    pub index: usize,
    /// How many slices in all.
    pub count: usize,
}

impl Shard {
    /// The whole benchmark as one shard.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether the episode at position `position` of the canonical episode list belongs here.
    /// Round-robin keeps every shard's mix of domains and families alike.
    pub fn contains(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = BenchError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || BenchError::BadShard(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_episode_list() {
        let shards: Vec<Shard> = (0..3).map(|i| format!("{i}/3").parse().unwrap()).collect();
        for pos in 0..30 {
            assert_eq!(shards.iter().filter(|s| s.contains(pos)).count(), 1);
        }
    }

    #[test]
    fn malformed_shards_are_rejected() {
        for s in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(s.parse::<Shard>().is_err(), "{s}");
        }
    }
}
