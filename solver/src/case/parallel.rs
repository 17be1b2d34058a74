//! The `[parallel]` section of a case file (all keys optional): the process grid, the output
//! split, re-balancing and the halo overlap.

use crate::math::Real;
use serde::Deserialize;

/// How the output of a parallel run is split into files.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OutputSplit {
    /// One file per node (ranks sharing memory, `MPI_Comm_split_type(SHARED)`); the node's
    /// ranks send their particles to the node's first rank, which writes.
    #[default]
    PerNode,
    /// One file per rank.
    PerRank,
}

fn d_threshold() -> Real {
    0.1
}
fn d_interval() -> u64 {
    20
}
fn d_overlap() -> bool {
    true
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParallelSpec {
    /// Ranks per axis (their product must equal the rank count); chosen from the domain shape
    /// when absent.
    pub process_grid: Option<Vec<usize>>,
    /// Re-balance when max/mean − 1 of the per-rank particle counts exceeds this.
    #[serde(default = "d_threshold")]
    pub rebalance_threshold: Real,
    /// Steps at least between two re-balancings (a Cartesian grid may not reach the threshold).
    #[serde(default = "d_interval")]
    pub rebalance_interval: u64,
    #[serde(default)]
    pub output: OutputSplit,
    /// Overlap the halo messages with the interior pairs and density (`false`: receive first;
    /// the states are bitwise the same, [`crate::parallel::exchange`]).
    #[serde(default = "d_overlap")]
    pub overlap: bool,
}

impl Default for ParallelSpec {
    fn default() -> Self {
        ParallelSpec {
            process_grid: None,
            rebalance_threshold: d_threshold(),
            rebalance_interval: d_interval(),
            output: OutputSplit::default(),
            overlap: d_overlap(),
        }
    }
}
