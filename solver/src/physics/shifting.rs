//! Particle shifting: the transport-velocity correction of the particle positions that keeps the
//! particle distribution regular (after Adami, Hu & Adams 2013; the model and its references:
//! docs/physics/shifting.md).
//!
//! Once per step of size Δt, after the forces, every owned fluid particle away from a free
//! surface moves by
//! δr_i = −½ C (c_i Δt)² σ_i Σ_j (1/σ_i² + 1/σ_j²) ∇W_ij,
//! which vanishes on a uniform distribution and pushes particles from crowded towards sparse
//! regions otherwise. Velocities are not touched, so mass and momentum stay exactly conserved.
//! It is not meant for columns compressed by gravity: it also acts on the physical density
//! gradient of a hydrostatic head and drives a spurious upward drift there.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Wendland;

    /// A 15 × 15 lattice with the centre particle displaced by `offset`; brute-force ordered
    /// pairs. Returns the centre's shift and the near-surface flags of the centre and a corner.
    fn centre_shift(offset: [Real; 2]) -> (Vector<2>, [bool; 2]) {
        let dx = 0.1;
        let kernel = <Wendland as Kernel<2>>::new(1.3 * dx);
        let cutoff = Kernel::<2>::cutoff(&kernel);
        let n = 15;
        let centre = (n / 2) * n + n / 2;
        let mut pos: Vec<Vector<2>> = (0..n * n)
            .map(|k| [(k % n) as Real * dx, (k / n) as Real * dx])
            .collect();
        pos[centre][0] += offset[0];
        pos[centre][1] += offset[1];
        let mut pairs = PairList::default();
        for i in 0..pos.len() {
            for j in 0..pos.len() {
                if i != j && norm2(&sub(&pos[i], &pos[j])) < cutoff * cutoff {
                    pairs.fluid.push([i as u32, j as u32]);
                }
            }
        }
        pairs.symmetric = false;
        let sigma: Vec<Real> = (0..pos.len())
            .map(|i| {
                pos.iter()
                    .map(|x| Kernel::<2>::w(&kernel, norm2(&sub(&pos[i], x)).sqrt()))
                    .sum()
            })
            .collect();
        let inv2: Vec<Real> = sigma.iter().map(|s| 1.0 / (s * s)).collect();
        let sigma_lattice = sigma[centre - 2 * n - 2];
        let params = Shifting {
            coefficient: 1.0,
            surface_ratio: 0.95,
        };
        let (mut sums, mut near) = (Vec::new(), Vec::new());
        consistency_sums(
            &kernel,
            &params,
            sigma_lattice,
            &pairs,
            &pos,
            &sigma,
            &inv2,
            1.0,
            &mut sums,
            &mut near,
        );
        let dr = shift(
            &params,
            10.0,
            0.25 * 0.13 / 10.0,
            sigma[centre],
            &sums[centre],
        );
        (dr, [near[centre], near[0]])
    }

    #[test]
    fn a_regular_lattice_is_not_shifted() {
        let (dr, near) = centre_shift([0.0, 0.0]);
        assert!(dr.iter().all(|c| c.abs() < 1e-15), "{dr:?}");
        assert_eq!(
            near,
            [false, true],
            "only the lattice's rim is a free surface"
        );
    }

    #[test]
    fn a_displaced_particle_is_pushed_back_towards_its_site() {
        for offset in [[0.02, 0.0], [0.0, -0.015], [0.01, 0.01]] {
            let (dr, _) = centre_shift(offset);
            let along = dr[0] * offset[0] + dr[1] * offset[1];
            let across = dr[0] * offset[1] - dr[1] * offset[0];
            assert!(along < 0.0, "{offset:?} → {dr:?}");
            assert!(
                across.abs() < 1e-9 * along.abs().max(1e-30) + 1e-18,
                "{dr:?}"
            );
            assert!(
                norm2(&dr).sqrt() < norm2(&offset).sqrt(),
                "overshoot: {dr:?}"
            );
        }
    }
}
