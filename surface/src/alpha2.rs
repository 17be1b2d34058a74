//! 2D α-shapes from `spade`'s Delaunay triangulation: the boundary of the union of the
//! triangles with circumradius ≤ α, as closed polylines over the boundary particles.
//!
//! Loops run counter-clockwise around liquid and clockwise around holes (gas bubbles).
//!
//! Degenerate pieces, checked against the 3D ones ([`crate::repair`]):
//! - **No zero-area pieces.** Co-circular lattice quadruples are harmless: both triangulations
//!   of such a quadrilateral have the same circumradius, so the union does not depend on spade's
//!   choice and no flat triangle arises (in 3D the lattice square between two cubes is a flat
//!   tetrahedron). A nearly collinear triangle has a circumradius far above α (its largest angle
//!   is near 180°), so it is never kept, and it cannot be a hole among kept triangles either:
//!   its circumcircle spans nearly a half-plane beyond its long edge, empty of particles, so the
//!   triangle across that edge is not kept. A search over 1 000 jittered lattice discs
//!   (jitter 0 … 0.45 dx, α 0.75 … 1.5 dx) found no loop enclosing less than 0.01 dx².
//! - **Pinched vertices** (the 2D pinched edge): where two runs of kept triangles meet at one
//!   particle (α near the cells' circumradius on a disordered lattice: 20 pinched loops in
//!   100 discs of radius 12 dx at α = 1 dx, jitter 0.45 dx; none at α = 1.5 dx), the boundary visits the particle twice.
//!   As in 3D, the run of largest area around the particle stays and the kept triangles of the
//!   others at that particle are discarded, until no particle is pinched (at most
//!   [`MAX_PASSES`] passes; a pinch left after them is chained through, visited twice).
//!   [`boundary_edges_2d`] is the exact α-shape before this repair.

use crate::alpha3::AlphaParams;
use crate::real::{Point2, Real};
use crate::{Error, Result};
use spade::{DelaunayTriangulation, HasPosition, Triangulation};

/// Boundary polylines of a 2D α-shape.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polylines {
    /// Boundary particle positions.
    pub points: Vec<Point2>,
    /// Input index of each point.
    pub source: Vec<u32>,
    /// Closed loops over `points` (the last point connects back to the first).
    pub loops: Vec<Vec<u32>>,
}

impl Polylines {
    /// Signed area enclosed by the loops (holes count negative).
    pub fn area(&self) -> Real {
        let mut a = 0.0;
        for l in &self.loops {
            for k in 0..l.len() {
                let p = self.points[l[k] as usize];
                let q = self.points[l[(k + 1) % l.len()] as usize];
                a += p[0] * q[1] - q[0] * p[1];
            }
        }
        0.5 * a
    }
}

struct Vertex {
    pos: spade::Point2<Real>,
    index: u32,
}

impl HasPosition for Vertex {
    type Scalar = Real;
    fn position(&self) -> spade::Point2<Real> {
        self.pos
    }
}

/// Squared circumradius of a triangle, from its vertices in the given order.
pub fn circumradius2(a: Point2, b: Point2, c: Point2) -> Real {
    let (bx, by) = (b[0] - a[0], b[1] - a[1]);
    let (cx, cy) = (c[0] - a[0], c[1] - a[1]);
    let d = 2.0 * (bx * cy - by * cx);
    let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
    let ux = (cy * b2 - by * c2) / d;
    let uy = (bx * c2 - cx * b2) / d;
    ux * ux + uy * uy
}

/// Squared circumradius with the vertices in increasing index order.
fn canonical_r2(mut t: [(u32, Point2); 3]) -> Real {
    t.sort_unstable_by_key(|v| v.0);
    circumradius2(t[0].1, t[1].1, t[2].1)
}

/// Passes of the pinched-vertex repair.
pub const MAX_PASSES: usize = 64;

type Tri = DelaunayTriangulation<Vertex>;

fn triangulate(points: &[Point2]) -> Result<Tri> {
    if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(Error::NonFinite { index: i });
    }
    let verts = points
        .iter()
        .enumerate()
        .map(|(i, p)| Vertex {
            pos: spade::Point2::new(p[0], p[1]),
            index: i as u32,
        })
        .collect();
    DelaunayTriangulation::bulk_load_stable(verts)
        .map_err(|e| Error::Empty(format!("cannot triangulate the 2D points: {e:?}")))
}

/// Kept flag of every face slot: inner and circumradius ≤ α.
fn kept_faces(tri: &Tri, points: &[Point2], alpha_abs: Real) -> Vec<bool> {
    let a2 = alpha_abs * alpha_abs;
    let mut kept = vec![false; tri.num_all_faces()];
    for f in tri.inner_faces() {
        let v = f.vertices().map(|h| {
            let d = h.data();
            (d.index, points[d.index as usize])
        });
        kept[f.fix().index()] = canonical_r2(v) <= a2;
    }
    kept
}

/// Edges of exactly one kept triangle, in that triangle's counter-clockwise direction.
fn boundary_of(tri: &Tri, kept: &[bool]) -> Vec<[u32; 2]> {
    let mut edges = Vec::new();
    for f in tri.inner_faces() {
        if !kept[f.fix().index()] {
            continue;
        }
        for e in f.adjacent_edges() {
            let other = e.rev().face();
            if other.is_outer() || !kept[other.fix().index()] {
                let [a, b] = e.vertices().map(|h| h.data().index);
                edges.push([a, b]);
            }
        }
    }
    edges
}

/// Twice the area of a triangle, from its vertices in increasing index order.
fn area2(mut t: [(u32, Point2); 3]) -> Real {
    t.sort_unstable_by_key(|v| v.0);
    let [a, b, c] = t.map(|v| v.1);
    ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs()
}

/// Cut every pinched vertex (two or more runs of kept triangles around it) down to its run of
/// largest area; returns the number of cuts.
fn cut_pinched_vertices(tri: &Tri, points: &[Point2], kept: &mut [bool]) -> usize {
    let mut cuts = 0;
    for _ in 0..MAX_PASSES {
        let mut changed = 0;
        for v in tri.vertices() {
            // Kept faces around v, counter-clockwise, as (slot, twice the area, smallest vertex
            // index); the outer face and discarded faces are gaps.
            let ring: Vec<Option<(usize, Real, u32)>> = v
                .out_edges()
                .map(|e| {
                    let f = e.face().as_inner()?;
                    let i = f.fix().index();
                    kept[i].then(|| {
                        let t = f.vertices().map(|h| {
                            let d = h.data();
                            (d.index, points[d.index as usize])
                        });
                        let low = t.iter().map(|x| x.0).min().unwrap_or(u32::MAX);
                        (i, area2(t), low)
                    })
                })
                .collect();
            let Some(gap) = ring.iter().position(|f| f.is_none()) else {
                continue;
            };
            // Runs: (twice the area, smallest vertex index for ties, faces).
            let mut runs: Vec<(Real, u32, Vec<usize>)> = Vec::new();
            let mut open = false;
            for k in 1..=ring.len() {
                match ring[(gap + k) % ring.len()] {
                    Some((i, a, low)) => {
                        if !open {
                            runs.push((0.0, u32::MAX, Vec::new()));
                            open = true;
                        }
                        let r = runs.last_mut().expect("opened above");
                        r.0 += a;
                        r.1 = r.1.min(low);
                        r.2.push(i);
                    }
                    None => open = false,
                }
            }
            if runs.len() < 2 {
                continue;
            }
            let best = (0..runs.len())
                .max_by(|&x, &y| {
                    runs[x]
                        .0
                        .total_cmp(&runs[y].0)
                        .then(runs[y].1.cmp(&runs[x].1))
                })
                .unwrap_or(0);
            for (k, r) in runs.iter().enumerate() {
                if k != best {
                    for &i in &r.2 {
                        kept[i] = false;
                    }
                }
            }
            changed += 1;
        }
        cuts += changed;
        if changed == 0 {
            break;
        }
    }
    cuts
}

/// Directed boundary edges (input indices) of the exact 2D α-shape: edges of exactly one kept
/// triangle, in that triangle's counter-clockwise direction.
pub fn boundary_edges_2d(points: &[Point2], alpha_abs: Real) -> Result<Vec<[u32; 2]>> {
    let tri = triangulate(points)?;
    Ok(boundary_of(&tri, &kept_faces(&tri, points, alpha_abs)))
}

/// [`boundary_edges_2d`] with the pinched vertices cut (see the module doc), and the number of
/// cuts.
pub fn repaired_boundary_edges_2d(
    points: &[Point2],
    alpha_abs: Real,
) -> Result<(Vec<[u32; 2]>, usize)> {
    let tri = triangulate(points)?;
    let mut kept = kept_faces(&tri, points, alpha_abs);
    let cuts = cut_pinched_vertices(&tri, points, &mut kept);
    Ok((boundary_of(&tri, &kept), cuts))
}

/// The 2D α-shape of `points` as closed boundary polylines, pinched vertices cut.
///
/// Errors: α or dx not positive and finite, non-finite points, no points.
pub fn alpha_shape_2d(points: &[Point2], params: &AlphaParams) -> Result<Polylines> {
    let alpha_abs = params.alpha_abs()?;
    if points.is_empty() {
        return Err(Error::Empty("the point cloud is empty".into()));
    }
    Ok(loops(
        points,
        repaired_boundary_edges_2d(points, alpha_abs)?.0,
    ))
}

/// The exact 2D α-shape (no pinched-vertex cut) as closed boundary polylines; a pinched
/// particle is visited twice, the loops chained through it in the order the edges are found.
pub fn alpha_shape_2d_exact(points: &[Point2], params: &AlphaParams) -> Result<Polylines> {
    let alpha_abs = params.alpha_abs()?;
    if points.is_empty() {
        return Err(Error::Empty("the point cloud is empty".into()));
    }
    Ok(loops(points, boundary_edges_2d(points, alpha_abs)?))
}

/// Chain directed boundary edges into closed loops.
fn loops(points: &[Point2], mut edges: Vec<[u32; 2]>) -> Polylines {
    edges.sort_unstable();
    let mut used = vec![false; edges.len()];
    let mut map = vec![u32::MAX; points.len()];
    let mut out = Polylines::default();
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        let mut lp = Vec::new();
        let mut k = start;
        loop {
            used[k] = true;
            let v = edges[k][0] as usize;
            if map[v] == u32::MAX {
                map[v] = out.points.len() as u32;
                out.points.push(points[v]);
                out.source.push(v as u32);
            }
            lp.push(map[v]);
            let next = edges[k][1];
            let lo = edges.partition_point(|e| e[0] < next);
            match (lo..edges.len())
                .take_while(|&j| edges[j][0] == next)
                .find(|&j| !used[j])
            {
                Some(j) => k = j,
                None => break,
            }
        }
        out.loops.push(lp);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn lattice_disc(r: Real, jitter: Real, seed: u64, hole: Real) -> Vec<Point2> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let h = r.ceil() as i64 + 1;
        let mut v = Vec::new();
        for i in -h..=h {
            for j in -h..=h {
                let (x, y) = (i as Real, j as Real);
                let d2 = x * x + y * y;
                if d2 <= r * r && d2 >= hole * hole {
                    let mut p = [x, y];
                    if jitter > 0.0 {
                        p[0] += rng.gen_range(-jitter..jitter);
                        p[1] += rng.gen_range(-jitter..jitter);
                    }
                    v.push(p);
                }
            }
        }
        v
    }

    /// O(n⁴) twin: Delaunay triangles by empty circumcircle and circumradius ≤ α, each
    /// counter-clockwise.
    fn brute_kept(points: &[Point2], alpha: Real) -> Vec<[usize; 3]> {
        let n = points.len();
        let c = |p: Point2| robust::Coord { x: p[0], y: p[1] };
        let mut out = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let (a, b, cc) = (points[i], points[j], points[k]);
                    let o = robust::orient2d(c(a), c(b), c(cc));
                    if o == 0.0 || circumradius2(a, b, cc) > alpha * alpha {
                        continue;
                    }
                    let (b, cc, jj, kk) = if o > 0.0 {
                        (b, cc, j, k)
                    } else {
                        (cc, b, k, j)
                    };
                    let empty =
                        (0..n).all(|m| robust::incircle(c(a), c(b), c(cc), c(points[m])) <= 0.0);
                    if empty {
                        out.push([i, jj, kk]);
                    }
                }
            }
        }
        out
    }

    /// Edges of exactly one of `tris`, directed counter-clockwise, sorted.
    fn brute_boundary(tris: &[[usize; 3]]) -> Vec<[u32; 2]> {
        let mut count = std::collections::HashMap::new();
        for t in tris {
            for e in [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]] {
                let key = [e[0].min(e[1]), e[0].max(e[1])];
                count.entry(key).or_insert((0, e)).0 += 1;
            }
        }
        let mut v: Vec<[u32; 2]> = count
            .values()
            .filter(|c| c.0 == 1)
            .map(|c| [c.1[0] as u32, c.1[1] as u32])
            .collect();
        v.sort_unstable();
        v
    }

    fn brute(points: &[Point2], alpha: Real) -> Vec<[u32; 2]> {
        brute_boundary(&brute_kept(points, alpha))
    }

    /// Twin of the pinched-vertex cut on the brute-force triangles: runs around a vertex are
    /// the groups of its kept triangles joined through shared edges at it (no angular order).
    fn brute_repaired(points: &[Point2], alpha: Real) -> Vec<[u32; 2]> {
        let mut tris = brute_kept(points, alpha);
        let area = |t: &[usize; 3]| {
            let [a, b, c] = t.map(|i| points[i]);
            ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs()
        };
        loop {
            let mut changed = false;
            for v in 0..points.len() {
                let star: Vec<usize> = (0..tris.len()).filter(|&t| tris[t].contains(&v)).collect();
                let mut group: Vec<usize> = (0..star.len()).collect();
                for _ in 0..star.len() {
                    for x in 0..star.len() {
                        for y in 0..star.len() {
                            let shared = tris[star[x]]
                                .iter()
                                .filter(|w| tris[star[y]].contains(w))
                                .count();
                            if x != y && shared == 2 {
                                let g = group[x].min(group[y]);
                                group[x] = g;
                                group[y] = g;
                            }
                        }
                    }
                }
                let mut ids: Vec<usize> = group.clone();
                ids.sort_unstable();
                ids.dedup();
                if ids.len() < 2 {
                    continue;
                }
                let total = |g: usize| -> Real {
                    (0..star.len())
                        .filter(|&x| group[x] == g)
                        .map(|x| area(&tris[star[x]]))
                        .sum()
                };
                let best = ids
                    .iter()
                    .copied()
                    .max_by(|&a, &b| total(a).total_cmp(&total(b)))
                    .unwrap();
                let drop: Vec<usize> = (0..star.len())
                    .filter(|&x| group[x] != best)
                    .map(|x| star[x])
                    .collect();
                tris = (0..tris.len())
                    .filter(|t| !drop.contains(t))
                    .map(|t| tris[t])
                    .collect();
                changed = true;
            }
            if !changed {
                return brute_boundary(&tris);
            }
        }
    }

    /// Particles visited more than once by the boundary.
    fn pinched(edges: &[[u32; 2]]) -> usize {
        let mut from: Vec<u32> = edges.iter().map(|e| e[0]).collect();
        from.sort_unstable();
        from.chunk_by(|a, b| a == b).filter(|c| c.len() > 1).count()
    }

    #[test]
    fn pinched_vertices_are_cut_like_the_twin() {
        // Discs with one and two pinched particles at α = 1 dx (found by a search over seeds).
        for seed in [18, 46] {
            let pts = lattice_disc(5.0, 0.45, seed, 0.0);
            let raw = boundary_edges_2d(&pts, 1.0).unwrap();
            assert!(pinched(&raw) > 0, "seed {seed}");
            let (mut fixed, cuts) = repaired_boundary_edges_2d(&pts, 1.0).unwrap();
            fixed.sort_unstable();
            assert!(cuts > 0 && pinched(&fixed) == 0, "seed {seed}");
            assert_eq!(fixed, brute_repaired(&pts, 1.0), "seed {seed}");
            let p = AlphaParams {
                alpha: 1.0,
                dx: 1.0,
                blocks: 1,
            };
            let s = alpha_shape_2d(&pts, &p).unwrap();
            for l in &s.loops {
                let mut v = l.clone();
                v.sort_unstable();
                v.dedup();
                assert_eq!(
                    v.len(),
                    l.len(),
                    "seed {seed}: a loop visits a particle twice"
                );
            }
            assert!(s.area() > 0.0);
        }
    }

    #[test]
    fn equals_brute_force_twin() {
        let pts = lattice_disc(4.5, 0.35, 3, 1.5);
        for alpha in [0.8, 1.2, 2.0] {
            let mut fast = boundary_edges_2d(&pts, alpha).unwrap();
            fast.sort_unstable();
            assert_eq!(fast, brute(&pts, alpha), "alpha {alpha}");
        }
    }

    #[test]
    fn lattice_disc_area_and_loops() {
        let p = AlphaParams {
            alpha: 1.5,
            dx: 1.0,
            blocks: 1,
        };
        for jitter in [0.0, 0.1] {
            let pts = lattice_disc(20.0, jitter, 1, 0.0);
            let r_eff = (pts.len() as Real / std::f64::consts::PI).sqrt();
            let expected = std::f64::consts::PI * (r_eff - 0.5).powi(2);
            let s = alpha_shape_2d(&pts, &p).unwrap();
            assert_eq!(s.loops.len(), 1);
            let err = (s.area() - expected).abs() / expected;
            assert!(err < 0.03, "area {} vs {expected}", s.area());
        }
        let ring = lattice_disc(12.0, 0.1, 2, 5.0);
        let s = alpha_shape_2d(&ring, &p).unwrap();
        assert_eq!(s.loops.len(), 2, "outer boundary and hole");
        assert!(s.area() > 0.0);
        let e = alpha_shape_2d(&ring, &AlphaParams { alpha: -1.0, ..p }).unwrap_err();
        assert!(e.to_string().contains("alpha"));
    }
}
