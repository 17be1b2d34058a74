//! Block-parallel α-shape: slabs along the longest axis, triangulated independently (rayon),
//! stitched exactly.
//!
//! Each block owns a half-open slab `[c_b, c_{b+1})` and triangulates the points within `3α`
//! of it. A tetrahedron is emitted by the block owning its circumcentre, so every kept
//! tetrahedron has exactly one owner. Why the result equals the single triangulation:
//! - a kept tetrahedron (circumradius R ≤ α) owned by the block has its vertices within α of the
//!   slab, hence in the block, and a globally Delaunay tetrahedron stays Delaunay in any subset;
//! - a block tetrahedron with R ≤ α and circumcentre in the slab has its circumsphere inside
//!   the α-neighbourhood of the slab, which holds all the block's points there, so it is empty
//!   globally too;
//! - across a face of an owned kept tetrahedron, the global neighbour (if kept) has its
//!   vertices within 3α of the slab and so is the block's neighbour as well; a block neighbour
//!   with R ≤ α has its sphere within 3α and so is global. Hence "boundary facet" is decided
//!   identically. This is why the overlap is 3α, more than the 2α a single facet's support needs.
//!
//! Perturbation uses the index order, and each block lists its points in increasing global
//! index, so degenerate (lattice) input is resolved identically in every block.

use crate::alpha3::{boundary_facets, kept_tets};
use crate::delaunay3::Delaunay3;
use crate::real::{Point3, Real};
use crate::{Error, Result};
use rayon::prelude::*;

/// Points per block when the count is chosen automatically: large enough that the 3α overlaps
/// stay a small share (at 10⁶ points 4 blocks cost one CPU second less than 6 and no more than
/// 2), small enough to bound the memory and to give the threads a few blocks each.
const POINTS_PER_BLOCK: usize = 500_000;
/// Below this a single triangulation is cheaper than overlapping blocks.
const MIN_PARALLEL: usize = 166_000;

/// Number of blocks: `requested` if non-zero, otherwise from the point count and threads.
pub fn block_count(n: usize, requested: usize) -> usize {
    if requested > 0 {
        return requested;
    }
    let threads = rayon::current_num_threads().max(1);
    if n < MIN_PARALLEL {
        return 1;
    }
    n.div_ceil(POINTS_PER_BLOCK).div_ceil(threads) * threads
}

/// Boundary facets (global indices, outward) of the α-shape built from at most `blocks` slabs
/// (`automatic`: the count came from [`block_count`] and may be lowered further for thin slabs).
pub fn block_facets(
    points: &[Point3],
    alpha_abs: Real,
    blocks: usize,
    automatic: bool,
) -> Result<Vec<[u32; 3]>> {
    if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(Error::NonFinite { index: i });
    }
    let mut lo = [Real::INFINITY; 3];
    let mut hi = [Real::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    // Slabs thinner than 6α would be mostly overlap; when the count is automatic, keep slabs at
    // least 20α wide so the 3α overlap on each side adds at most 30 % points.
    let width = hi[axis] - lo[axis];
    let min_width = if automatic { 20.0 } else { 6.0 } * alpha_abs;
    let blocks = blocks.min((width / min_width).floor().max(1.0) as usize);
    let mut coords: Vec<Real> = points.iter().map(|p| p[axis]).collect();
    let mut cuts = vec![Real::NEG_INFINITY];
    for b in 1..blocks {
        let k = b * coords.len() / blocks;
        let (_, v, _) = coords.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
        cuts.push(*v);
    }
    cuts.push(Real::INFINITY);
    drop(coords);
    let overlap = 3.0 * alpha_abs;
    let parts: Vec<Result<Vec<[u32; 3]>>> = (0..blocks)
        .into_par_iter()
        .map(|b| {
            let (c0, c1) = (cuts[b], cuts[b + 1]);
            if c0 >= c1 {
                return Ok(Vec::new());
            }
            let (e0, e1) = (c0 - overlap, c1 + overlap);
            let global: Vec<u32> = (0..points.len() as u32)
                .filter(|&i| {
                    let x = points[i as usize][axis];
                    x >= e0 && x < e1
                })
                .collect();
            let local: Vec<Point3> = global.iter().map(|&i| points[i as usize]).collect();
            let d = match Delaunay3::new(&local) {
                Ok(d) => d,
                Err(Error::TooFewPoints { .. }) => return Ok(Vec::new()),
                Err(e) => return Err(e),
            };
            let kept = kept_tets(&d, alpha_abs);
            let f = boundary_facets(&d, &kept, |c| c[axis] >= c0 && c[axis] < c1);
            Ok(f.into_iter()
                .map(|t| t.map(|v| global[v as usize]))
                .collect())
        })
        .collect();
    let mut out = Vec::new();
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}
