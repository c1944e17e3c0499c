//! `--shard K/N`: disjoint, deterministic subsets of a sweep's runs for job arrays.

use std::fmt;

use crate::error::SweepError;

/// Shard `k` of `n`, 1-based (`1/4` … `4/4`, as Slurm's `SLURM_ARRAY_TASK_ID` runs from 1 with
/// `--array=1-N`): the runs whose index `i` has `i mod n = k − 1`. The `n` shards are disjoint
/// and cover every run; each holds every `n`-th run, so the shards are balanced over the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, `1..=n`.
    pub k: usize,
    /// How many shards.
    pub n: usize,
}

impl Shard {
    /// Parses `K/N`, naming `--shard` when it is malformed.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        let bad = |why: &str| SweepError::invalid("--shard", format!("{text:?}: {why}"));
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. 1/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(bad("K must be within 1..=N (shards are numbered from 1)"));
        }
        Ok(Self { k, n })
    }

    /// Whether run `index` belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }

    /// This shard's run indices among `0..runs`.
    pub fn indices(&self, runs: usize) -> Vec<usize> {
        (self.k - 1..runs).step_by(self.n).collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_disjoint_and_cover_every_run() {
        for n in 1..6 {
            let mut all: Vec<usize> = (1..=n).flat_map(|k| Shard { k, n }.indices(23)).collect();
            all.sort_unstable();
            assert_eq!(all, (0..23).collect::<Vec<_>>(), "n = {n}");
            for k in 1..=n {
                let s = Shard { k, n };
                assert!(s.indices(23).iter().all(|i| s.contains(*i)));
            }
        }
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
        for bad in ["0/3", "4/3", "1/0", "1", "a/2", "1/b", ""] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.starts_with("--shard:"), "{bad}: {e}");
        }
    }
}
