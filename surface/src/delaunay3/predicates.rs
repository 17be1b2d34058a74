//! Exact geometric predicates (Shewchuk's adaptive ones from the `robust` crate) in the sign
//! convention of this crate, and the symbolic perturbation that resolves co-spherical input.
//!
//! Convention: `orient(a, b, c, d) > 0` when `d` lies on the side of the plane `abc` into which
//! the normal `(b − a) × (c − a)` points (CGAL's `orientation`; the opposite sign of Shewchuk's
//! `orient3d`). Every stored tetrahedron has `orient > 0`.
//!
//! Perturbation (Simulation of Simplicity of the lifting map, as in CGAL's
//! `Delaunay_triangulation_3`): point `i` is lifted to `|p_i|² + ε^(f(i))` with `f` increasing in
//! the vertex index. A zero `insphere` is resolved by the leading non-zero term of the perturbed
//! determinant, which is an orientation of four of the points. The perturbed lifted points are in
//! general position, so the triangulation is unique for given coordinates and index order, is a
//! Delaunay triangulation of the unperturbed points (every circumsphere is empty in the closed
//! sense), and never contains flat tetrahedra (lattices are fine).

use crate::real::Point3;
use robust::Coord3D;

#[inline(always)]
fn c(p: Point3) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Sign of `det[b − a, c − a, d − a]`: > 0, 0 or < 0.
#[inline(always)]
pub fn orient(a: Point3, b: Point3, c3: Point3, d: Point3) -> f64 {
    -robust::orient3d(c(a), c(b), c(c3), c(d))
}

/// > 0 when `e` is strictly inside the sphere through the positively oriented `a b c d`.
#[inline(always)]
pub fn insphere(a: Point3, b: Point3, c3: Point3, d: Point3, e: Point3) -> f64 {
    // Shewchuk's insphere wants his positive orientation, which is our negative one: swapping
    // a and b makes the tetrahedron Shewchuk-positive without changing the sphere.
    robust::insphere(c(b), c(a), c(c3), c(d), c(e))
}

/// Perturbed in-sphere test: `true` when point `q` (perturbation rank `iq`) is inside the
/// sphere of the positively oriented tetrahedron with corners `p`, whose ranks `rank()` gives
/// (asked only on exact ties). Never undecided.
#[inline]
pub fn in_sphere_sos(p: [Point3; 4], rank: impl FnOnce() -> [u32; 4], q: Point3, iq: u32) -> bool {
    let s = insphere(p[0], p[1], p[2], p[3], q);
    if s != 0.0 {
        return s > 0.0;
    }
    in_sphere_tie(p, rank(), q, iq)
}

#[cold]
fn in_sphere_tie(p: [Point3; 4], t: [u32; 4], q: Point3, iq: u32) -> bool {
    // Slots 0..4 are the tetrahedron's vertices, slot 4 the query; visit the most perturbed
    // (largest index) first.
    let mut order = [0usize, 1, 2, 3, 4];
    let idx = |s: usize| if s == 4 { iq } else { t[s] };
    order.sort_unstable_by_key(|&s| std::cmp::Reverse(idx(s)));
    for &s in &order[..3] {
        if s == 4 {
            // The query itself is lifted most: it lies above the sphere, i.e. outside.
            return false;
        }
        let mut r = p;
        r[s] = q;
        let o = orient(r[0], r[1], r[2], r[3]);
        if o != 0.0 {
            return o > 0.0;
        }
    }
    // Unreachable for a non-flat tetrahedron: among the three most perturbed points at least
    // one replacement gives a non-zero orientation. Answer "outside" to stay total.
    false
}
