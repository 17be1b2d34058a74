//! 3D regularized α-shapes from [`Delaunay3`].
//!
//! Kept cells: finite Delaunay tetrahedra with circumradius ≤ α (α given in units of dx). The
//! surface is every face of exactly one kept tetrahedron, i.e. the faces between a kept and a
//! discarded (or super-vertex) tetrahedron, oriented with the normal pointing out of the kept
//! one. This is CGAL's regularized α-shape of the tetrahedra (GUDHI's AlphaComplex filtration
//! ≤ α²), checked facet for facet in the tests. Its vertices are input particles.
//!
//! [`alpha_shape_3d`] then repairs the degenerate pieces lattice clouds give (zero-volume
//! shells of flat tetrahedra, edges or particles where the surface touches itself): see [`crate::repair`] for the rules and
//! their thresholds. [`alpha_shape_3d_regularized`] and [`regularized_facets`] give the exact
//! α-shape before that repair.
//!
//! The circumradius is computed from the vertices in increasing index order, so the same
//! tetrahedron gives bit-identical values in every block of a block-parallel run.

use crate::delaunay3::Delaunay3;
use crate::mesh::Mesh;
use crate::real::{cross, dot, norm2, sub, Point3, Real};
use crate::repair::{repair, Repair};
use crate::{Error, Result};
use rayon::prelude::*;

/// Parameters of the α-shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlphaParams {
    /// Circumradius bound in units of `dx`.
    pub alpha: Real,
    /// Particle spacing.
    pub dx: Real,
    /// Number of blocks for the block-parallel construction (1 = single triangulation,
    /// 0 = chosen from the number of points and threads).
    pub blocks: usize,
}

impl Default for AlphaParams {
    fn default() -> Self {
        AlphaParams {
            alpha: 1.5,
            dx: 1.0,
            blocks: 0,
        }
    }
}

impl AlphaParams {
    /// α in length units, after validating both parameters.
    pub fn alpha_abs(&self) -> Result<Real> {
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return Err(Error::BadAlpha(self.alpha));
        }
        if !(self.dx.is_finite() && self.dx > 0.0) {
            return Err(Error::BadDx(self.dx));
        }
        Ok(self.alpha * self.dx)
    }
}

/// Outward faces of a positively oriented tetrahedron: `FACE_OUT[i]` is the face opposite
/// vertex `i`, ordered so its right-hand normal points away from vertex `i`.
pub const FACE_OUT: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// Circumcentre and squared circumradius of a tetrahedron, from its vertices in the given
/// order (callers pass them sorted by index for reproducibility).
#[inline]
pub fn circumsphere(p: [Point3; 4]) -> (Point3, Real) {
    let (b, c, d) = (sub(p[1], p[0]), sub(p[2], p[0]), sub(p[3], p[0]));
    let cd = cross(c, d);
    let db = cross(d, b);
    let bc = cross(b, c);
    let den = 2.0 * dot(b, cd);
    let (nb, nc, nd) = (norm2(b), norm2(c), norm2(d));
    let o = [
        (nb * cd[0] + nc * db[0] + nd * bc[0]) / den,
        (nb * cd[1] + nc * db[1] + nd * bc[1]) / den,
        (nb * cd[2] + nc * db[2] + nd * bc[2]) / den,
    ];
    ([p[0][0] + o[0], p[0][1] + o[1], p[0][2] + o[2]], norm2(o))
}

/// Circumsphere of tetrahedron `t` of `d` computed in canonical (sorted index) vertex order.
#[inline]
pub fn tet_circumsphere(d: &Delaunay3, t: usize) -> (Point3, Real) {
    let v = d.tet(t);
    let p = d.tet_points(t);
    let mut k = [0usize, 1, 2, 3];
    k.sort_unstable_by_key(|&i| v[i]);
    circumsphere(k.map(|i| p[i]))
}

/// Kept flag of every tetrahedron slot: finite, live and circumradius ≤ `alpha_abs`.
/// Parallel over slots, so a thread whose blocks are done helps with the last ones.
pub fn kept_tets(d: &Delaunay3, alpha_abs: Real) -> Vec<bool> {
    let a2 = alpha_abs * alpha_abs;
    (0..d.num_slots())
        .into_par_iter()
        .with_min_len(4096)
        .map(|t| d.is_live(t) && d.is_finite(t) && tet_circumsphere(d, t).1 <= a2)
        .collect()
}

/// Boundary facets (over `d`'s vertex indices, outward) of the kept tetrahedra whose
/// circumcentre satisfies `owned` (always true for a single block).
pub fn boundary_facets(
    d: &Delaunay3,
    kept: &[bool],
    owned: impl Fn(Point3) -> bool,
) -> Vec<[u32; 3]> {
    let mut out = Vec::new();
    for t in 0..d.num_slots() {
        if !kept[t] {
            continue;
        }
        let mut emitted = false;
        let v = d.tet(t);
        for (i, f) in FACE_OUT.iter().enumerate() {
            let inside = d.neighbor(t, i).is_some_and(|u| kept[u]);
            if inside {
                continue;
            }
            if !emitted {
                if !owned(tet_circumsphere(d, t).0) {
                    break;
                }
                emitted = true;
            }
            out.push([v[f[0]], v[f[1]], v[f[2]]]);
        }
    }
    out
}

/// Boundary facets of the exact regularized α-shape (no repair): canonical (smallest index
/// first, orientation kept) and sorted, over indices of `points`. Equal to GUDHI's (CGAL's)
/// facet for facet on generic clouds.
///
/// Errors: α or dx not positive and finite, non-finite points, fewer than 4 distinct points.
pub fn regularized_facets(points: &[Point3], params: &AlphaParams) -> Result<Vec<[u32; 3]>> {
    let alpha_abs = params.alpha_abs()?;
    if points.is_empty() {
        return Err(Error::Empty("the point cloud is empty".into()));
    }
    let blocks = crate::blocks::block_count(points.len(), params.blocks);
    let facets = if blocks <= 1 {
        let d = Delaunay3::new(points)?;
        let kept = kept_tets(&d, alpha_abs);
        boundary_facets(&d, &kept, |_| true)
    } else {
        crate::blocks::block_facets(points, alpha_abs, blocks, params.blocks == 0)?
    };
    let mut facets: Vec<[u32; 3]> = facets.into_iter().map(crate::mesh::canonical).collect();
    facets.par_sort_unstable();
    Ok(facets)
}

/// The exact regularized α-shape as a mesh, without the [`crate::repair`] of its degenerate
/// pieces (it may hold zero-volume shells and pinched edges or vertices on lattice clouds).
pub fn alpha_shape_3d_regularized(points: &[Point3], params: &AlphaParams) -> Result<Mesh> {
    Ok(Mesh::from_indexed(
        points,
        &regularized_facets(points, params)?,
    ))
}

/// [`alpha_shape_3d`] with what its repair changed.
pub fn alpha_shape_3d_with_repair(
    points: &[Point3],
    params: &AlphaParams,
) -> Result<(Mesh, Repair)> {
    let mut facets = regularized_facets(points, params)?;
    let rep = repair(points, params.alpha_abs()?, params.dx, &mut facets)?;
    Ok((Mesh::from_indexed(points, &facets), rep))
}

/// The α-shape of a point cloud as a triangle mesh over the boundary particles: the regularized
/// α-shape with its degenerate pieces repaired ([`crate::repair`]), so every shell is closed,
/// edge- and vertex-manifold, outward, and encloses more than 0.01 dx³ (a body; a cavity counts
/// negative).
///
/// Errors: α or dx not positive and finite, non-finite points, fewer than 4 distinct points.
pub fn alpha_shape_3d(points: &[Point3], params: &AlphaParams) -> Result<Mesh> {
    alpha_shape_3d_with_repair(points, params).map(|m| m.0)
}
