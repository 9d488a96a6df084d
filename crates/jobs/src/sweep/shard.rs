//! Shards of the full grid: shard `i/n` runs the chunks c with c mod n = i - 1, so shards run as
//! independent jobs and merge into the result of one run.

use super::error::{input, SweepError};
use serde::{Deserialize, Serialize};

/// Shard `index` of `count` (1-based): the chunks c with c mod count = index - 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// The whole grid.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parse `i/n` with 1 <= i <= n.
    pub fn parse(s: &str) -> Result<Shard, SweepError> {
        let msg = || {
            input(format!(
                "--shard must be i/n with 1 <= i <= n (e.g. 1/4 .. 4/4), got `{s}`"
            ))
        };
        let (a, b) = s.trim().split_once('/').ok_or_else(msg)?;
        let index: u64 = a.trim().parse().map_err(|_| msg())?;
        let count: u64 = b.trim().parse().map_err(|_| msg())?;
        if count == 0 || index == 0 || index > count {
            return Err(msg());
        }
        Ok(Shard { index, count })
    }

    /// Whether this is the whole grid.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// Number of the `total` chunks that belong to this shard.
    pub fn chunks(&self, total: u64) -> u64 {
        let first = self.index - 1;
        if first >= total {
            0
        } else {
            (total - first).div_ceil(self.count)
        }
    }

    /// The global index of this shard's `j`-th chunk.
    pub fn chunk(&self, j: u64) -> u64 {
        self.index - 1 + j * self.count
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_the_chunks_once() {
        for total in [0u64, 1, 5, 17] {
            for count in 1..6 {
                let mut all: Vec<u64> = Vec::new();
                for index in 1..=count {
                    let s = Shard { index, count };
                    all.extend((0..s.chunks(total)).map(|j| s.chunk(j)));
                }
                all.sort();
                assert_eq!(all, (0..total).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn parse_shards() {
        assert!(Shard::parse("3/2").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("0/2").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }
}
