//! Hu & Adams (2006) momentum equation with the harmonic-mean inter-particle viscosity
//! (docs/physics/momentum.md):
//! m_i dv_i/dt = Σ_j [ −(p_i/σ_i² + p_j/σ_j²) W'_ij e_ij
//!                     + η̄_ij (1/σ_i² + 1/σ_j²) W'_ij v_ij / r_ij ] + F_st,i + m_i g.
//! With F = W'/r both terms are F times a vector, so the loop needs no division; each pair is
//! evaluated once and applied ± when symmetric. The kernel gradient is normalized by the
//! lattice moment M (see [`crate::kernel::lattice_gradient_moment`]).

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

/// Per-particle factors p/σ² and 1/σ², filled for every particle before the force pass, and
/// everything the pair loop reads of a particle packed into one record ([`ForceInput`]).
#[derive(Clone, Debug)]
pub struct ForceFactors<const D: usize> {
    pub p_over_sigma2: Vec<Real>,
    pub inv_sigma2: Vec<Real>,
    pub packed: Vec<ForceInput<D>>,
}

impl<const D: usize> Default for ForceFactors<D> {
    fn default() -> Self {
        ForceFactors {
            p_over_sigma2: Vec::new(),
            inv_sigma2: Vec::new(),
            packed: Vec::new(),
        }
    }
}

/// What the pair loop reads of one particle: position, velocity, p/σ² and 1/σ² (64 bytes in
/// 3D, one cache line). The loop gathers two particles per pair at random-ish offsets; from
/// separate arrays that is four or five cache lines and as many bounds checks per particle, from
/// the record one. The arithmetic is the same, so the forces are bitwise those of the separate
/// arrays.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct ForceInput<const D: usize> {
    pub x: Vector<D>,
    pub v: Vector<D>,
    pub p_over_sigma2: Real,
    pub inv_sigma2: Real,
}

impl<const D: usize> ForceFactors<D> {
    pub fn update(&mut self, pos: &[Vector<D>], vel: &[Vector<D>], sigma: &[Real], p: &[Real]) {
        self.update_from(pos, vel, sigma, p, 0);
    }

    /// Recompute the factors of particles `start..` only (the MPI ghosts after their refresh).
    pub fn update_from(
        &mut self,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        sigma: &[Real],
        p: &[Real],
        start: usize,
    ) {
        self.p_over_sigma2.truncate(start);
        self.inv_sigma2.truncate(start);
        self.packed.truncate(start);
        for k in start..sigma.len() {
            let inv = 1.0 / (sigma[k] * sigma[k]);
            self.inv_sigma2.push(inv);
            self.p_over_sigma2.push(p[k] * inv);
            self.packed.push(ForceInput {
                x: pos[k],
                v: vel[k],
                p_over_sigma2: p[k] * inv,
                inv_sigma2: inv,
            });
        }
    }
}

/// Add the pair forces of `fluid` to `force` pair by pair in list order: the slow, obviously
/// correct twin of [`add_pair_forces`] (and the step's slow twin,
/// [`crate::sim::Simulation::whole_list_passes`]).
#[allow(clippy::too_many_arguments)]
pub fn pair_forces<const D: usize, K: Kernel<D>>(
    kernel: &K,
    fluid: &[[u32; 2]],
    symmetric: bool,
    phase: &[u8],
    n_phases: usize,
    eta_pair: &[Real],
    factors: &ForceFactors<D>,
    gradient_scale: Real,
    force: &mut [Vector<D>],
) {
    for &[i, j] in fluid {
        let (i, j) = (i as usize, j as usize);
        let (a, b) = (&factors.packed[i], &factors.packed[j]);
        let f = pair_force(
            kernel,
            a,
            b,
            eta_pair[phase[i] as usize * n_phases + phase[j] as usize],
        );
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

/// The force of b on a before the gradient scale: −(p/σ²_a + p/σ²_b) F r_ab + η̄ (1/σ²_a +
/// 1/σ²_b) F v_ab.
#[inline(always)]
fn pair_force<const D: usize, K: Kernel<D>>(
    kernel: &K,
    a: &ForceInput<D>,
    b: &ForceInput<D>,
    eta: Real,
) -> Vector<D> {
    let rij = sub(&a.x, &b.x);
    let vij = sub(&a.v, &b.v);
    let f = kernel.grad_factor(norm2(&rij).sqrt());
    let pt = -(a.p_over_sigma2 + b.p_over_sigma2) * f;
    let vt = eta * (a.inv_sigma2 + b.inv_sigma2) * f;
    std::array::from_fn(|d| pt * rij[d] + vt * vij[d])
}

/// Add the pressure and viscous forces of the pairs `range` of `pairs.fluid` to `force` (a
/// parallel step adds its interior pairs while the ghost refresh flies, then the boundary
/// pairs, [`crate::sim`]). Positions, velocities and factors come from `factors.packed`.
///
/// The list is walked by runs of one first particle i ([`PairList::runs_in`]): i's record,
/// its row of the viscosity table and `force[i]` stay in registers over the run (`force[i]`
/// is loaded at the start and stored at the end), instead of being loaded and updated in
/// memory for every pair. No other pair of the run touches `force[i]` (j ≠ i), so the
/// additions happen in the same order as in [`pair_forces`] and the forces are bitwise equal.
#[allow(clippy::too_many_arguments)]
pub fn add_pair_forces<const D: usize, K: Kernel<D>>(
    kernel: &K,
    pairs: &PairList,
    range: std::ops::Range<usize>,
    phase: &[u8],
    n_phases: usize,
    eta_pair: &[Real],
    factors: &ForceFactors<D>,
    gradient_scale: Real,
    force: &mut [Vector<D>],
) {
    // The symmetry is a const parameter so each loop body is compiled without the branch.
    let pair_loop = if pairs.symmetric {
        pair_loop::<D, K, true>
    } else {
        pair_loop::<D, K, false>
    };
    pair_loop(
        kernel,
        pairs,
        range,
        phase,
        n_phases,
        eta_pair,
        &factors.packed,
        gradient_scale,
        force,
    );
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_loop<const D: usize, K: Kernel<D>, const SYMMETRIC: bool>(
    kernel: &K,
    pairs: &PairList,
    range: std::ops::Range<usize>,
    phase: &[u8],
    n_phases: usize,
    eta_pair: &[Real],
    packed: &[ForceInput<D>],
    gradient_scale: Real,
    force: &mut [Vector<D>],
) {
    for (i, run) in pairs.runs_in(range) {
        let a = packed[i];
        let eta_row = &eta_pair[phase[i] as usize * n_phases..][..n_phases];
        let mut sum = force[i];
        for &[_, j] in run {
            let j = j as usize;
            let f = pair_force(kernel, &a, &packed[j], eta_row[phase[j] as usize]);
            let f: Vector<D> = std::array::from_fn(|d| f[d] * gradient_scale);
            for d in 0..D {
                sum[d] += f[d];
            }
            if SYMMETRIC {
                for d in 0..D {
                    force[j][d] -= f[d];
                }
            }
        }
        force[i] = sum;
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

/// The closing stage of the momentum equation: the summed pair forces in `acc` become
/// accelerations a = F/m + g for the particles `is_owned_fluid` picks, zero for every other
/// slot (walls, ghosts). Returns the first owned fluid particle whose acceleration is not
/// finite (the blow-up guard's culprit).
pub fn accelerations<const D: usize>(
    is_owned_fluid: impl Fn(usize) -> bool,
    n_real: usize,
    mass: &[Real],
    g: &Vector<D>,
    acc: &mut [Vector<D>],
) -> Option<usize> {
    let mut bad = None;
    for (i, a) in acc.iter_mut().enumerate() {
        if i < n_real && is_owned_fluid(i) {
            let inv_m = 1.0 / mass[i];
            for d in 0..D {
                a[d] = a[d] * inv_m + g[d];
            }
            if bad.is_none() && !a.iter().all(|c| c.is_finite()) {
                bad = Some(i);
            }
        } else {
            *a = [0.0; D];
        }
    }
    bad
}
