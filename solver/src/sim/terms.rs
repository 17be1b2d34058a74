//! The force on each owned fluid particle split by term, for the validation's budgets (which
//! force feeds or drains a drop's oscillation): recomputed from the state the last step's
//! accelerations were computed on, so the three parts add up to the force the step used.

use super::Simulation;
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::pairs::OWNED_FLUID;
use crate::physics::forces::pair_force_parts;

/// Forces (not accelerations) on the particles `0..n_real`, zero on all but the owned fluid.
#[derive(Clone, Debug, Default)]
pub struct ForceTerms<const D: usize> {
    /// The pressure part of the pair forces, −Σ_j (p_i/σ_i² + p_j/σ_j²) ∇_i W_ij (walls
    /// included, at the pressure the wall condition gave them).
    pub pressure: Vec<Vector<D>>,
    /// The surface-tension force (zero in a case without surface tension).
    pub surface: Vec<Vector<D>>,
    /// The rest of m (a − g): the viscous force, and where a case has them the mean-velocity
    /// forcing and the accelerations prescribed in inlet and outlet buffers. Taken as the
    /// remainder because the step's viscous term used the half-step velocity, which the closing
    /// half kick has since overwritten.
    pub other: Vec<Vector<D>>,
}

impl<const D: usize, K: Kernel<D>> Simulation<D, K> {
    /// The split of the last step's forces, [`ForceTerms`]. Recomputes the surface-tension pass
    /// (in an MPI run every rank must call it, as it refreshes the normals of the halo), which
    /// leaves the state bitwise as it was.
    pub fn force_terms(&mut self) -> ForceTerms<D> {
        let n = self.parts.n_real;
        let len = self.parts.len();
        // The surface-tension stage adds to the acceleration buffer: lend it a zeroed one.
        let mut surface = vec![[0.0; D]; len];
        std::mem::swap(&mut surface, &mut self.parts.acc);
        self.surface_tension();
        std::mem::swap(&mut surface, &mut self.parts.acc);
        let mut pressure = vec![[0.0; D]; len];
        let scale = self.physics.gradient_scale;
        let n_phases = self.phases.phases.len();
        for &[i, j] in &self.ws.pairs.fluid {
            let (i, j) = (i as usize, j as usize);
            let (f, _) = pair_force_parts(
                &self.kernel,
                i,
                j,
                &self.parts.pos,
                &self.parts.vel,
                &self.parts.phase,
                n_phases,
                &self.eta_pair,
                &self.ws.factors.p_over_sigma2,
                &self.ws.factors.inv_sigma2,
            );
            for d in 0..D {
                pressure[i][d] += scale * f[d];
                if self.ws.pairs.symmetric {
                    pressure[j][d] -= scale * f[d];
                }
            }
        }
        let g = self.physics.body_acceleration_at(self.time);
        let mut terms = ForceTerms {
            pressure: vec![[0.0; D]; n],
            surface: vec![[0.0; D]; n],
            other: vec![[0.0; D]; n],
        };
        for i in 0..n {
            if self.ws.flags[i] & OWNED_FLUID == 0 {
                continue;
            }
            let m = self.parts.mass[i];
            terms.pressure[i] = pressure[i];
            terms.surface[i] = surface[i];
            terms.other[i] = std::array::from_fn(|d| {
                m * (self.parts.acc[i][d] - g[d]) - pressure[i][d] - surface[i][d]
            });
        }
        terms
    }
}
