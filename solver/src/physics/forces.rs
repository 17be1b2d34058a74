//! Hu & Adams (2006) momentum equation with the harmonic-mean inter-particle viscosity:
//! m_i dv_i/dt = Σ_j [ −(p_i/σ_i² + p_j/σ_j²) W'_ij e_ij + η̄_ij (1/σ_i² + 1/σ_j²) W'_ij v_ij / r_ij ]
//! (+ surface tension in issue 4) + m_i g. With F = W'/r both terms are F times a vector, so the
//! loop needs no division; each pair is evaluated once and applied ± when symmetric. The kernel
//! gradient is normalized by the lattice moment M (see [`crate::kernel::lattice_gradient_moment`]).

use crate::kernel::Kernel;
use crate::math::{norm2, sub, Real, Vector};
use crate::pairs::PairList;
use crate::particles::PhaseTable;

/// η̄ for every ordered pair of phase slots; a fluid–wall pair uses the fluid's own viscosity
/// (the no-slip wall shears the fluid at the fluid's viscosity).
pub fn pair_viscosity_table(phases: &PhaseTable) -> Vec<Real> {
    let n = phases.phases.len();
    let mut t = vec![0.0; n * n];
    for (a, pa) in phases.phases.iter().enumerate() {
        for (b, pb) in phases.phases.iter().enumerate() {
            let (ea, eb) = (pa.effective_viscosity(), pb.effective_viscosity());
            t[a * n + b] = match (pa.is_fluid(), pb.is_fluid()) {
                (true, true) if ea + eb > 0.0 => 2.0 * ea * eb / (ea + eb),
                (true, false) => ea,
                (false, true) => eb,
                _ => 0.0,
            };
        }
    }
    t
}

/// Per-particle factors p/σ² and 1/σ², filled for every particle before the force pass.
#[derive(Clone, Debug, Default)]
pub struct ForceFactors {
    pub p_over_sigma2: Vec<Real>,
    pub inv_sigma2: Vec<Real>,
}

impl ForceFactors {
    pub fn update(&mut self, sigma: &[Real], p: &[Real]) {
        self.update_from(sigma, p, 0);
    }

    /// Recompute the factors of particles `start..` only (the MPI ghosts after their refresh).
    pub fn update_from(&mut self, sigma: &[Real], p: &[Real], start: usize) {
        self.p_over_sigma2.truncate(start);
        self.inv_sigma2.truncate(start);
        for (&s, &pp) in sigma[start..].iter().zip(&p[start..]) {
            let inv = 1.0 / (s * s);
            self.inv_sigma2.push(inv);
            self.p_over_sigma2.push(pp * inv);
        }
    }
}

/// Accumulate the pair forces into `force` (zeroed here).
pub fn pair_forces<const D: usize, K: Kernel<D>>(
    kernel: &K,
    pairs: &PairList,
    pos: &[Vector<D>],
    vel: &[Vector<D>],
    phase: &[u8],
    n_phases: usize,
    eta_pair: &[Real],
    factors: &ForceFactors,
    gradient_scale: Real,
    force: &mut [Vector<D>],
) {
    force.fill([0.0; D]);
    add_pair_forces(
        kernel,
        &pairs.fluid,
        pairs.symmetric,
        pos,
        vel,
        phase,
        n_phases,
        eta_pair,
        factors,
        gradient_scale,
        force,
    );
}

/// Add the pressure and viscous forces of `fluid` pairs to `force` (a parallel step adds its
/// interior pairs while the ghost refresh flies, then the boundary pairs, [`crate::sim`]).
#[allow(clippy::too_many_arguments)]
pub fn add_pair_forces<const D: usize, K: Kernel<D>>(
    kernel: &K,
    fluid: &[[u32; 2]],
    symmetric: bool,
    pos: &[Vector<D>],
    vel: &[Vector<D>],
    phase: &[u8],
    n_phases: usize,
    eta_pair: &[Real],
    factors: &ForceFactors,
    gradient_scale: Real,
    force: &mut [Vector<D>],
) {
    let ps2 = &factors.p_over_sigma2;
    let is2 = &factors.inv_sigma2;
    for &[i, j] in fluid {
        let (i, j) = (i as usize, j as usize);
        let f = pair_force(kernel, i, j, pos, vel, phase, n_phases, eta_pair, ps2, is2);
        let f: Vector<D> = std::array::from_fn(|d| f[d] * gradient_scale);
        for d in 0..D {
            force[i][d] += f[d];
        }
        if symmetric {
            for d in 0..D {
                force[j][d] -= f[d];
            }
        }
    }
}

/// The force of j on i, split into its pressure and viscous parts (used by the diagnosis).
#[inline(always)]
pub fn pair_force_parts<const D: usize, K: Kernel<D>>(
    kernel: &K,
    i: usize,
    j: usize,
    pos: &[Vector<D>],
    vel: &[Vector<D>],
    phase: &[u8],
    n_phases: usize,
    eta_pair: &[Real],
    ps2: &[Real],
    is2: &[Real],
) -> (Vector<D>, Vector<D>) {
    let rij = sub(&pos[i], &pos[j]);
    let vij = sub(&vel[i], &vel[j]);
    let f = kernel.grad_factor(norm2(&rij).sqrt());
    let eta = eta_pair[phase[i] as usize * n_phases + phase[j] as usize];
    let pt = -(ps2[i] + ps2[j]) * f;
    let vt = eta * (is2[i] + is2[j]) * f;
    (
        std::array::from_fn(|d| pt * rij[d]),
        std::array::from_fn(|d| vt * vij[d]),
    )
}

#[inline(always)]
fn pair_force<const D: usize, K: Kernel<D>>(
    kernel: &K,
    i: usize,
    j: usize,
    pos: &[Vector<D>],
    vel: &[Vector<D>],
    phase: &[u8],
    n_phases: usize,
    eta_pair: &[Real],
    ps2: &[Real],
    is2: &[Real],
) -> Vector<D> {
    let (a, b) = pair_force_parts(kernel, i, j, pos, vel, phase, n_phases, eta_pair, ps2, is2);
    std::array::from_fn(|d| a[d] + b[d])
}
