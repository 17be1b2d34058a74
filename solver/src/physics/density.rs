//! Hu & Adams (2006) number density σ_i = Σ_j W_ij, self included
//! (docs/physics/density-and-eos.md).
//!
//! The solver sums σ while it builds the pairs ([`crate::pairs::DensitySink`]); this separate
//! pass over a finished list is the twin the tests compare that with.

use crate::kernel::Kernel;
use crate::math::{norm2, sub, Real, Vector};
use crate::pairs::PairList;

/// σ for every particle touched by a fluid pair (owned walls and ghosts receive partial sums
/// that later passes overwrite; writing them keeps the loop branch-free).
pub fn number_density<const D: usize, K: Kernel<D>>(
    kernel: &K,
    pairs: &PairList,
    pos: &[Vector<D>],
    sigma: &mut [Real],
) {
    sigma.fill(kernel.w(0.0));
    add_number_density(kernel, &pairs.fluid, pairs.symmetric, pos, sigma);
}

/// Add the terms of `fluid` pairs to σ.
fn add_number_density<const D: usize, K: Kernel<D>>(
    kernel: &K,
    fluid: &[[u32; 2]],
    symmetric: bool,
    pos: &[Vector<D>],
    sigma: &mut [Real],
) {
    if symmetric {
        for &[i, j] in fluid {
            let (i, j) = (i as usize, j as usize);
            let w = kernel.w(norm2(&sub(&pos[i], &pos[j])).sqrt());
            sigma[i] += w;
            sigma[j] += w;
        }
    } else {
        for &[i, j] in fluid {
            let (i, j) = (i as usize, j as usize);
            sigma[i] += kernel.w(norm2(&sub(&pos[i], &pos[j])).sqrt());
        }
    }
}
