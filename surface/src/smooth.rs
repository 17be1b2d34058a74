//! Taubin λ|μ smoothing (Taubin 1995): alternating shrink (λ > 0) and inflate (μ < −λ) steps of
//! the uniform umbrella operator, a low-pass filter that does not shrink the mesh the way plain
//! Laplacian smoothing does.
//!
//! "Keeping vertices on the liquid side" is implemented as a bound on how far a vertex may move
//! from where it started, `max_shift` (default 0.5 dx): an α-shape vertex is a surface particle
//! and the interface lies about half a spacing outside it, so a vertex moved by at most dx/2
//! stays on the liquid side of it; an iso-surface vertex stays within half a spacing of its
//! grid position.

use crate::mesh::Mesh;
use crate::real::Real;
use crate::{Error, Result};

/// Parameters of Taubin smoothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothParams {
    /// Number of λ|μ pairs.
    pub iterations: usize,
    pub lambda: Real,
    pub mu: Real,
    /// Largest displacement of a vertex from its original position (length units).
    pub max_shift: Real,
}

impl Default for SmoothParams {
    fn default() -> Self {
        SmoothParams {
            iterations: 10,
            lambda: 0.5,
            mu: -0.53,
            max_shift: 0.5,
        }
    }
}

/// Smooth `mesh` in place (connectivity unchanged).
pub fn taubin(mesh: &mut Mesh, params: &SmoothParams) -> Result<()> {
    if !(params.lambda > 0.0 && params.mu < -params.lambda) {
        return Err(Error::BadParameter {
            what: "Taubin lambda > 0 and mu < -lambda (mu)",
            value: params.mu,
        });
    }
    if params.max_shift.is_nan() || params.max_shift < 0.0 {
        return Err(Error::BadParameter {
            what: "max_shift",
            value: params.max_shift,
        });
    }
    let n = mesh.vertices.len();
    // Unique neighbours per vertex (CSR).
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(mesh.triangles.len() * 6);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            pairs.push((a, b));
            pairs.push((b, a));
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut start = vec![0usize; n + 1];
    for &(a, _) in &pairs {
        start[a as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let original = mesh.vertices.clone();
    let mut next = mesh.vertices.clone();
    let max2 = params.max_shift * params.max_shift;
    for _ in 0..params.iterations {
        for factor in [params.lambda, params.mu] {
            for v in 0..n {
                let nbrs = &pairs[start[v]..start[v + 1]];
                if nbrs.is_empty() {
                    continue;
                }
                let mut c = [0.0; 3];
                for &(_, u) in nbrs {
                    let p = mesh.vertices[u as usize];
                    for k in 0..3 {
                        c[k] += p[k];
                    }
                }
                let inv = 1.0 / nbrs.len() as Real;
                let p = mesh.vertices[v];
                let mut q = [0.0; 3];
                for k in 0..3 {
                    q[k] = p[k] + factor * (c[k] * inv - p[k]);
                }
                let d = crate::real::sub(q, original[v]);
                let d2 = crate::real::norm2(d);
                if d2 > max2 {
                    let s = (max2 / d2).sqrt();
                    for k in 0..3 {
                        q[k] = original[v][k] + s * d[k];
                    }
                }
                next[v] = q;
            }
            std::mem::swap(&mut mesh.vertices, &mut next);
        }
    }
    Ok(())
}
