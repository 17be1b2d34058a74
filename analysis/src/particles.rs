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

    /// Appends the particles of `other` (same optional columns).
    pub fn extend(&mut self, other: &ParticleSet) {
        self.x.extend_from_slice(&other.x);
        self.y.extend_from_slice(&other.y);
        self.z.extend_from_slice(&other.z);
        if let (Some(v), Some(o)) = (self.velocity.as_mut(), other.velocity.as_ref()) {
            for a in 0..3 {
                v[a].extend_from_slice(&o[a]);
            }
        }
        if let (Some(m), Some(o)) = (self.mass.as_mut(), other.mass.as_ref()) {
            m.extend_from_slice(o);
        }
        if let (Some(r), Some(o)) = (self.density.as_mut(), other.density.as_ref()) {
            r.extend_from_slice(o);
        }
        if let (Some(i), Some(o)) = (self.particle_id.as_mut(), other.particle_id.as_ref()) {
            i.extend_from_slice(o);
        }
    }
}
