//! Particle shifting: the transport-velocity correction of the particle positions that keeps the
//! particle distribution regular (the zero-order consistency relaxation of SPHinXsys, after
//! Adami, Hu & Adams 2013, "A transport-velocity formulation for SPH", JCP 241).
//!
//! Once per step of size Δt, after the forces, every owned fluid particle away from a free
//! surface moves by
//! δr_i = −½ C (c_i Δt)² σ_i Σ_j (1/σ_i² + 1/σ_j²) ∇W_ij,
//! which vanishes on a uniform distribution and pushes particles from crowded towards sparse
//! regions otherwise. The sum is the Hu & Adams gradient of a unit pressure, so this is the
//! displacement ½ Δt² a_b that the transport velocity of Adami et al. adds in one step with the
//! transport pressure p_t = C ρ₀ c² (their choice for the Taylor–Green vortex is C = 1);
//! SPHinXsys applies the same correction as δr = −2 α h² Σ_j V_j ∇W_ij with α = 0.2 per advection
//! step. Velocities are not touched, so mass and momentum stay exactly conserved. Without it,
//! particles under a pressure (a background pressure, or the hydrostatic head of a deep tank)
//! or under tension feed noise into the velocity field that grows from round-off into a
//! rearrangement of the lattice.
//!
//! A particle whose number density is below `surface_ratio` × the lattice value has truncated
//! kernel support (a free surface or a splash); it and every particle within its kernel support
//! are not shifted, because their sums see the missing neighbours and would push them out of
//! the fluid.

use crate::kernel::Kernel;
use crate::math::{norm2, sub, Real, Vector};
use crate::pairs::PairList;

/// The shifting parameters of a case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shifting {
    /// C of δr = −½ C (c Δt)² σ_i Σ_j (1/σ_i² + 1/σ_j²) ∇W_ij (0 disables shifting).
    pub coefficient: Real,
    /// Particles with σ below this fraction of the lattice number density mark a free surface.
    pub surface_ratio: Real,
}

impl Default for Shifting {
    fn default() -> Self {
        Shifting {
            coefficient: 0.0,
            surface_ratio: 0.95,
        }
    }
}

/// Accumulate s_i = Σ_j (1/σ_i² + 1/σ_j²) ∇W_ij over the fluid pairs into `sums`, and mark in
/// `near_surface` every particle that is, or has a neighbour that is, below the surface ratio
/// (both zeroed here; one slot per particle, owned and ghost). `inv_sigma2` holds 1/σ² of every
/// particle.
pub fn consistency_sums<const D: usize, K: Kernel<D>>(
    kernel: &K,
    params: &Shifting,
    sigma_lattice: Real,
    pairs: &PairList,
    pos: &[Vector<D>],
    sigma: &[Real],
    inv_sigma2: &[Real],
    gradient_scale: Real,
    sums: &mut Vec<Vector<D>>,
    near_surface: &mut Vec<bool>,
) {
    let threshold = params.surface_ratio * sigma_lattice;
    sums.clear();
    sums.resize(pos.len(), [0.0; D]);
    near_surface.clear();
    near_surface.extend(sigma.iter().map(|&s| s < threshold));
    for &[i, j] in &pairs.fluid {
        let (i, j) = (i as usize, j as usize);
        if sigma[j] < threshold {
            near_surface[i] = true;
        }
        if sigma[i] < threshold {
            near_surface[j] = true;
        }
        let r = sub(&pos[i], &pos[j]);
        let f =
            kernel.grad_factor(norm2(&r).sqrt()) * gradient_scale * (inv_sigma2[i] + inv_sigma2[j]);
        for d in 0..D {
            sums[i][d] += f * r[d];
        }
        if pairs.symmetric {
            for d in 0..D {
                sums[j][d] -= f * r[d];
            }
        }
    }
}

/// The shift of a particle with number density `sigma_i`, sound speed `c` and consistency sum
/// `sum_i` over a step `dt`.
#[inline]
pub fn shift<const D: usize>(
    params: &Shifting,
    c: Real,
    dt: Real,
    sigma_i: Real,
    sum_i: &Vector<D>,
) -> Vector<D> {
    let scale = -0.5 * params.coefficient * (c * dt) * (c * dt) * sigma_i;
    std::array::from_fn(|d| scale * sum_i[d])
}
