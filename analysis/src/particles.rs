//! Owned particle selections (structure of arrays) as the analysis holds them in memory.

use crate::ccl::Positions;
use crate::math::{Dim, Real};

/// Selected particles of one step. Optional columns are `None` when the file lacks them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSet {
    pub x: Vec<Real>,
    pub y: Vec<Real>,
    pub z: Vec<Real>,
    /// `vx`, `vy`, `vz`.
    pub velocity: Option<[Vec<Real>; 3]>,
    /// `m`.
    pub mass: Option<Vec<Real>>,
    /// `rho`.
    pub density: Option<Vec<Real>>,
    /// `id`.
    pub particle_id: Option<Vec<u64>>,
}

impl ParticleSet {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn positions(&self, dim: Dim) -> Positions<'_> {
        Positions {
            dim,
            x: &self.x,
            y: &self.y,
            z: &self.z,
        }
    }
}
