//! The particle state as a structure of arrays, and the per-phase property table.
//!
//! Indices `0..n_real` are the particles this rank owns; `n_real..len()` are ghost particles
//! (periodic images and MPI halo copies), rebuilt every step and never written out.
//! Phase indices are the file schema's ([`sph_h5part::schema`]): 0 gas, 1 liquid, 2 wall,
//! further phases from 3 on.

use crate::math::{Real, Vector};

/// Index of the wall phase in every phase table.
pub use sph_h5part::schema::PHASE_WALL as WALL_PHASE;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseKind {
    Gas,
    Liquid,
    Wall,
    /// A table slot no particle uses (keeps the schema's 0 gas / 1 liquid / 2 wall numbering).
    Unused,
}

/// Material properties of one phase. Fluids use a Tait equation of state
/// p = p₀((ρ/ρ₀)^γ − 1) + p_b with p₀ = ρ₀ c² / γ.
#[derive(Clone, Debug)]
pub struct Phase {
    pub name: String,
    pub kind: PhaseKind,
    pub rest_density: Real,
    /// Dynamic viscosity η.
    pub viscosity: Real,
    pub gamma: Real,
    pub sound_speed: Real,
    /// Artificial viscosity as an added dynamic viscosity α ρ₀ c h / (2(D + 2)) (Monaghan's
    /// equivalence ν = α c h / 8 in 2D, / 10 in 3D), applied in the physical viscous term.
    pub artificial_viscosity: Real,
}

impl Phase {
    pub fn unused() -> Phase {
        Phase {
            name: "unused".into(),
            kind: PhaseKind::Unused,
            rest_density: 0.0,
            viscosity: 0.0,
            gamma: 1.0,
            sound_speed: 0.0,
            artificial_viscosity: 0.0,
        }
    }

    /// Physical plus artificial dynamic viscosity.
    pub fn effective_viscosity(&self) -> Real {
        self.viscosity + self.artificial_viscosity
    }

    pub fn is_fluid(&self) -> bool {
        matches!(self.kind, PhaseKind::Gas | PhaseKind::Liquid)
    }

    /// Tait reference pressure p₀ = ρ₀ c² / γ.
    pub fn tait_p0(&self) -> Real {
        self.rest_density * self.sound_speed * self.sound_speed / self.gamma
    }
}

/// The phases of a case, indexed by the `phase` column.
#[derive(Clone, Debug)]
pub struct PhaseTable {
    pub phases: Vec<Phase>,
}

impl PhaseTable {
    pub fn get(&self, phase: u8) -> &Phase {
        &self.phases[phase as usize]
    }

    pub fn fluids(&self) -> impl Iterator<Item = (u8, &Phase)> {
        self.phases
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_fluid())
            .map(|(i, p)| (i as u8, p))
    }

    pub fn max_sound_speed(&self) -> Real {
        self.fluids()
            .map(|(_, p)| p.sound_speed)
            .fold(0.0, Real::max)
    }
}

/// Structure of arrays of the particle state. Persistent attributes (`pos`, `vel`, `acc`, `mass`,
/// `phase`, `particle_id`) are carried from step to step; `sigma`, `rho` and `p` are recomputed
/// from positions every step.
#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    pub pos: Vec<Vector<D>>,
    /// Velocity. Wall particles carry the extrapolated no-slip velocity of the generalized wall
    /// boundary condition here during a step (their physical velocity is zero).
    pub vel: Vec<Vector<D>>,
    pub acc: Vec<Vector<D>>,
    pub mass: Vec<Real>,
    pub phase: Vec<u8>,
    pub particle_id: Vec<u64>,
    /// Number density σ = Σ_j W_ij.
    pub sigma: Vec<Real>,
    pub rho: Vec<Real>,
    pub p: Vec<Real>,
    /// Number of owned particles; the rest are ghosts.
    pub n_real: usize,
    /// For each ghost (index − n_real), the owned particle it images.
    pub ghost_source: Vec<u32>,
}

impl<const D: usize> Particles<D> {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Append one owned particle (ghosts must not exist yet).
    pub fn push(&mut self, pos: Vector<D>, vel: Vector<D>, mass: Real, phase: u8, id: u64) {
        debug_assert_eq!(self.n_real, self.pos.len());
        self.pos.push(pos);
        self.vel.push(vel);
        self.acc.push([0.0; D]);
        self.mass.push(mass);
        self.phase.push(phase);
        self.particle_id.push(id);
        self.sigma.push(0.0);
        self.rho.push(0.0);
        self.p.push(0.0);
        self.n_real += 1;
    }

    /// Drop all ghosts.
    pub fn truncate_ghosts(&mut self) {
        let n = self.n_real;
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.acc.truncate(n);
        self.mass.truncate(n);
        self.phase.truncate(n);
        self.particle_id.truncate(n);
        self.sigma.truncate(n);
        self.rho.truncate(n);
        self.p.truncate(n);
        self.ghost_source.clear();
    }

    /// Append a ghost image of owned particle `src` at `pos`.
    pub fn push_ghost(&mut self, src: usize, pos: Vector<D>) {
        self.pos.push(pos);
        self.vel.push(self.vel[src]);
        self.acc.push([0.0; D]);
        self.mass.push(self.mass[src]);
        self.phase.push(self.phase[src]);
        self.particle_id.push(self.particle_id[src]);
        self.sigma.push(self.sigma[src]);
        self.rho.push(self.rho[src]);
        self.p.push(self.p[src]);
        self.ghost_source.push(src as u32);
    }

    /// Refresh the fields the force pass reads on every ghost from its source (the second
    /// halo exchange of a step).
    pub fn update_ghosts(&mut self) {
        for (k, &src) in self.ghost_source.iter().enumerate() {
            let g = self.n_real + k;
            let s = src as usize;
            self.sigma[g] = self.sigma[s];
            self.rho[g] = self.rho[s];
            self.p[g] = self.p[s];
            self.vel[g] = self.vel[s];
        }
    }

    /// Total mass of the owned particles of fluid phases.
    pub fn fluid_mass(&self, phases: &PhaseTable) -> Real {
        (0..self.n_real)
            .filter(|&i| phases.get(self.phase[i]).is_fluid())
            .map(|i| self.mass[i])
            .sum()
    }
}
