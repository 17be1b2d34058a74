//! Generalized wall boundary condition (Adami, Hu & Adams 2012) for fixed wall particles.
//!
//! For wall particle w with fluid neighbours f:
//! p_w = (Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf) / Σ_f W_wf (a_w = 0, the walls are fixed),
//! and the no-slip viscous term sees the mirrored velocity ṽ_w = 2 v_w − Σ_f v_f W_wf / Σ_f W_wf.
//! The wall volume is that of a lattice particle (σ_w = σ_lattice), independent of the fluid phase, so
//! several fluid phases can touch the same wall.

use crate::kernel::Kernel;
use crate::math::{dot, norm2, sub, Real, Vector};
use crate::pairs::PairList;

/// Scratch sums of the wall pass, kept between steps.
#[derive(Clone, Debug, Default)]
pub struct WallSums<const D: usize> {
    weight: Vec<Real>,
    pressure: Vec<Real>,
    head: Vec<Vector<D>>,
    velocity: Vec<Vector<D>>,
}

/// Set p, σ, ρ and the mirrored velocity of every owned wall particle in `walls` (indices of
/// owned walls). Fluid p, ρ, v (owned and ghost) must be current.
pub fn wall_boundary<const D: usize, K: Kernel<D>>(
    kernel: &K,
    pairs: &PairList,
    walls: &[u32],
    g: &Vector<D>,
    background: Real,
    min_pressure: Option<Real>,
    wall_volume: Real,
    pos: &[Vector<D>],
    mass: &[Real],
    vel: &mut [Vector<D>],
    rho: &mut [Real],
    p: &mut [Real],
    sigma: &mut [Real],
    sums: &mut WallSums<D>,
) {
    let n = pos.len();
    sums.weight.clear();
    sums.weight.resize(n, 0.0);
    sums.pressure.clear();
    sums.pressure.resize(n, 0.0);
    sums.head.clear();
    sums.head.resize(n, [0.0; D]);
    sums.velocity.clear();
    sums.velocity.resize(n, [0.0; D]);
    for &[w, f] in &pairs.wall {
        let (w, f) = (w as usize, f as usize);
        let r = sub(&pos[w], &pos[f]);
        let wt = kernel.w(norm2(&r).sqrt());
        sums.weight[w] += wt;
        sums.pressure[w] += p[f] * wt;
        let rw = rho[f] * wt;
        for d in 0..D {
            sums.head[w][d] += rw * r[d];
            sums.velocity[w][d] += vel[f][d] * wt;
        }
    }
    let sigma_w = 1.0 / wall_volume;
    for &w in walls {
        let w = w as usize;
        let s = sums.weight[w];
        let (pw, vw) = if s > 0.0 {
            let pw = (sums.pressure[w] + dot(g, &sums.head[w])) / s;
            let vw: Vector<D> = std::array::from_fn(|d| -sums.velocity[w][d] / s);
            (pw, vw)
        } else {
            (background, [0.0; D])
        };
        p[w] = match min_pressure {
            Some(m) => pw.max(m),
            None => pw,
        };
        vel[w] = vw;
        sigma[w] = sigma_w;
        rho[w] = mass[w] * sigma_w;
    }
}
