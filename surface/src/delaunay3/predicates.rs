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

/// Shewchuk's first-stage error coefficient of `orient3d` (`robust`'s `O3DERRBOUND_A`).
const O3DERRBOUND_A: f64 = (7.0 + 56.0 * EPS) * EPS;

/// [`orient`] with Shewchuk's first stage inlined: the same determinant and permanent in the
/// same order, so a certain answer is `robust`'s bit for bit; uncertain ones call it. The
/// point-location walk evaluates about fifteen orientations per inserted point, and the call
/// into `robust` (its arguments copied into its own structs) cost a third of each.
#[inline(always)]
pub fn orient_fast(a: Point3, b: Point3, c3: Point3, d: Point3) -> f64 {
    let [adx, ady, adz] = [a[0] - d[0], a[1] - d[1], a[2] - d[2]];
    let [bdx, bdy, bdz] = [b[0] - d[0], b[1] - d[1], b[2] - d[2]];
    let [cdx, cdy, cdz] = [c3[0] - d[0], c3[1] - d[1], c3[2] - d[2]];
    let bdxcdy = bdx * cdy;
    let cdxbdy = cdx * bdy;
    let cdxady = cdx * ady;
    let adxcdy = adx * cdy;
    let adxbdy = adx * bdy;
    let bdxady = bdx * ady;
    let det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
    let permanent = (bdxcdy.abs() + cdxbdy.abs()) * adz.abs()
        + (cdxady.abs() + adxcdy.abs()) * bdz.abs()
        + (adxbdy.abs() + bdxady.abs()) * cdz.abs();
    let errbound = O3DERRBOUND_A * permanent;
    if det > errbound || -det > errbound {
        return -det;
    }
    orient(a, b, c3, d)
}

/// > 0 when `e` is strictly inside the sphere through the positively oriented `a b c d`.
#[inline(always)]
pub fn insphere(a: Point3, b: Point3, c3: Point3, d: Point3, e: Point3) -> f64 {
    // Shewchuk's insphere wants his positive orientation, which is our negative one: swapping
    // a and b makes the tetrahedron Shewchuk-positive without changing the sphere.
    robust::insphere(c(b), c(a), c(c3), c(d), c(e))
}

/// Shewchuk's first-stage error coefficient of `insphere` (`robust`'s `ISPERRBOUND_A`), with
/// his ε = 2⁻⁵³.
const ISPERRBOUND_A: f64 = (16.0 + 224.0 * EPS) * EPS;
const EPS: f64 = f64::EPSILON / 2.0;

/// [`insphere`] with a cheaper floating-point filter in front of `robust`'s.
///
/// Shewchuk's first stage evaluates the determinant and accepts its sign when
/// |det| > ISPERRBOUND_A · permanent, the permanent costing about as much as the determinant.
/// Here the permanent is bounded instead: each of its four lifted terms is at most
/// 6·mx·my·mz · (mx² + my² + mz²), with m the largest |difference| per axis, so
/// 24·mx·my·mz·(mx² + my² + mz²) (plus a relative 10⁻⁹ for its own rounding) bounds it and
/// the same determinant, evaluated in the same order, is certain above that bound. Anything
/// closer, and under- or overflowing bounds, goes to `robust::insphere` (exact).
#[inline(always)]
pub fn insphere_fast(a: Point3, b: Point3, c3: Point3, d: Point3, e: Point3) -> f64 {
    // Shewchuk's argument order, as in [`insphere`]: (b, a, c, d, e).
    let (pa, pb, pc, pd) = (b, a, c3, d);
    let [aex, aey, aez] = [pa[0] - e[0], pa[1] - e[1], pa[2] - e[2]];
    let [bex, bey, bez] = [pb[0] - e[0], pb[1] - e[1], pb[2] - e[2]];
    let [cex, cey, cez] = [pc[0] - e[0], pc[1] - e[1], pc[2] - e[2]];
    let [dex, dey, dez] = [pd[0] - e[0], pd[1] - e[1], pd[2] - e[2]];
    let ab = aex * bey - bex * aey;
    let bc = bex * cey - cex * bey;
    let cd = cex * dey - dex * cey;
    let da = dex * aey - aex * dey;
    let ac = aex * cey - cex * aey;
    let bd = bex * dey - dex * bey;
    let abc = aez * bc - bez * ac + cez * ab;
    let bcd = bez * cd - cez * bd + dez * bc;
    let cda = cez * da + dez * ac + aez * cd;
    let dab = dez * ab + aez * bd + bez * da;
    let alift = aex * aex + aey * aey + aez * aez;
    let blift = bex * bex + bey * bey + bez * bez;
    let clift = cex * cex + cey * cey + cez * cez;
    let dlift = dex * dex + dey * dey + dez * dez;
    let det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd);
    let mx = max4(aex.abs(), bex.abs(), cex.abs(), dex.abs());
    let my = max4(aey.abs(), bey.abs(), cey.abs(), dey.abs());
    let mz = max4(aez.abs(), bez.abs(), cez.abs(), dez.abs());
    let bound =
        ISPERRBOUND_A * (24.0 * (1.0 + 1e-9)) * (mx * my * mz) * (mx * mx + my * my + mz * mz);
    // A bound below the normal range may have lost its relative accuracy: no shortcut then.
    if bound >= f64::MIN_POSITIVE / EPS && det.abs() > bound {
        return det;
    }
    insphere(a, b, c3, d, e)
}

/// Largest of four magnitudes with a plain comparison (one `maxsd` each): `f64::max`'s NaN
/// handling costs several instructions per call, and a NaN here (from infinite differences)
/// would make `det` NaN too, which fails the `>` test and falls through to the exact path.
#[inline(always)]
fn max4(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let m = |x: f64, y: f64| if x > y { x } else { y };
    m(m(a, b), m(c, d))
}

/// Perturbed in-sphere test: `true` when point `q` (perturbation rank `iq`) is inside the
/// sphere of the positively oriented tetrahedron with corners `p`, whose ranks `rank()` gives
/// (asked only on exact ties). Never undecided.
#[inline]
pub fn in_sphere_sos(p: [Point3; 4], rank: impl FnOnce() -> [u32; 4], q: Point3, iq: u32) -> bool {
    let s = insphere_fast(p[0], p[1], p[2], p[3], q);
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The inlined first stage gives robust's orientation on random, lattice (exactly flat)
    /// and nearly flat configurations.
    #[test]
    fn inlined_orient_agrees_with_robust() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut flat = 0;
        for k in 0..200_000 {
            let mut p = [[0.0; 3]; 4];
            for q in &mut p {
                for c in q.iter_mut() {
                    *c = match k % 3 {
                        0 => rng.gen_range(-1.0..1.0),
                        1 => rng.gen_range(-2i32..3) as f64,
                        _ => rng.gen_range(-2i32..3) as f64 + rng.gen_range(-1e-13..1e-13),
                    } * 1e3;
                }
            }
            let fast = orient_fast(p[0], p[1], p[2], p[3]);
            let exact = orient(p[0], p[1], p[2], p[3]);
            assert_eq!(fast.signum(), exact.signum(), "{p:?}");
            assert_eq!(fast == 0.0, exact == 0.0, "{p:?}");
            flat += usize::from(exact.abs() < 1e-3);
        }
        assert!(flat > 1000, "too few near-flat cases: {flat}");
    }

    /// The filtered test gives robust's sign on random, lattice (exactly co-spherical) and
    /// nearly co-spherical configurations.
    #[test]
    fn filtered_insphere_agrees_with_robust() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut near_ties = 0;
        for k in 0..200_000 {
            let mut p = [[0.0; 3]; 5];
            for q in &mut p {
                for c in q.iter_mut() {
                    *c = match k % 3 {
                        0 => rng.gen_range(-1.0..1.0),
                        1 => rng.gen_range(-2i32..3) as f64,
                        _ => rng.gen_range(-2i32..3) as f64 + rng.gen_range(-1e-13..1e-13),
                    } * 1e3;
                }
            }
            if orient(p[0], p[1], p[2], p[3]) <= 0.0 {
                p.swap(0, 1);
            }
            let fast = insphere_fast(p[0], p[1], p[2], p[3], p[4]);
            let exact = insphere(p[0], p[1], p[2], p[3], p[4]);
            assert_eq!(fast.signum(), exact.signum(), "{p:?}");
            assert_eq!(fast == 0.0, exact == 0.0, "{p:?}");
            near_ties += usize::from(exact.abs() < 1e-3);
        }
        assert!(
            near_ties > 1000,
            "too few near-degenerate cases: {near_ties}"
        );
    }
}
