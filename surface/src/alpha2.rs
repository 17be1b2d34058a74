//! 2D α-shapes from `spade`'s Delaunay triangulation: the boundary of the union of the
//! triangles with circumradius ≤ α, as closed polylines over the boundary particles.
//!
//! Loops run counter-clockwise around liquid and clockwise around holes (gas bubbles). Where
//! two kept regions touch at a single particle the loops are chained through it in the order
//! the edges are found (the pinch is visited twice). Co-circular lattice quadruples are
//! harmless: both triangulations of such a quadrilateral have the same circumradius, so the
//! union (and hence the boundary) does not depend on spade's choice.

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

/// Directed boundary edges (input indices) of the 2D α-shape: edges of exactly one kept
/// triangle, in that triangle's counter-clockwise direction.
pub fn boundary_edges_2d(points: &[Point2], alpha_abs: Real) -> Result<Vec<[u32; 2]>> {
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
    let tri: DelaunayTriangulation<Vertex> = DelaunayTriangulation::bulk_load_stable(verts)
        .map_err(|e| Error::Empty(format!("cannot triangulate the 2D points: {e:?}")))?;
    let a2 = alpha_abs * alpha_abs;
    let mut kept = vec![false; tri.num_all_faces()];
    for f in tri.inner_faces() {
        let v = f.vertices().map(|h| {
            let d = h.data();
            (d.index, points[d.index as usize])
        });
        kept[f.fix().index()] = canonical_r2(v) <= a2;
    }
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
    Ok(edges)
}

/// The 2D α-shape of `points` as closed boundary polylines.
///
/// Errors: α or dx not positive and finite, non-finite points, no points.
pub fn alpha_shape_2d(points: &[Point2], params: &AlphaParams) -> Result<Polylines> {
    let alpha_abs = params.alpha_abs()?;
    if points.is_empty() {
        return Err(Error::Empty("the point cloud is empty".into()));
    }
    let mut edges = boundary_edges_2d(points, alpha_abs)?;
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
    Ok(out)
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

    /// O(n⁴) twin: Delaunay triangles by empty circumcircle, kept by circumradius, boundary =
    /// edges of exactly one kept triangle, directed counter-clockwise.
    fn brute(points: &[Point2], alpha: Real) -> Vec<[u32; 2]> {
        let n = points.len();
        let mut count = std::collections::HashMap::new();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let (a, b, c) = (points[i], points[j], points[k]);
                    let o = robust::orient2d(
                        robust::Coord { x: a[0], y: a[1] },
                        robust::Coord { x: b[0], y: b[1] },
                        robust::Coord { x: c[0], y: c[1] },
                    );
                    if o == 0.0 || circumradius2(a, b, c) > alpha * alpha {
                        continue;
                    }
                    let (b, c, jj, kk) = if o > 0.0 { (b, c, j, k) } else { (c, b, k, j) };
                    let empty = (0..n).all(|m| {
                        let d = points[m];
                        robust::incircle(
                            robust::Coord { x: a[0], y: a[1] },
                            robust::Coord { x: b[0], y: b[1] },
                            robust::Coord { x: c[0], y: c[1] },
                            robust::Coord { x: d[0], y: d[1] },
                        ) <= 0.0
                    });
                    if empty {
                        for e in [[i, jj], [jj, kk], [kk, i]] {
                            let key = [e[0].min(e[1]), e[0].max(e[1])];
                            count.entry(key).or_insert((0, e)).0 += 1;
                        }
                    }
                }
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
