//! Brute-force twin of the triangulation: slow, obviously-correct checks used by the tests.

use super::predicates::{in_sphere_sos, insphere, orient};
use super::{Delaunay3, NONE};
use std::collections::{HashMap, HashSet};

/// What [`verify`] found: counts for the Euler characteristic and the violations.
#[derive(Debug, Default)]
pub struct Report {
    pub vertices: usize,
    pub edges: usize,
    pub faces: usize,
    pub tets: usize,
    /// Tetrahedra that are not strictly positively oriented.
    pub flat_or_inverted: usize,
    /// Neighbour links that are not mutual or whose faces differ.
    pub bad_links: usize,
    /// (tetrahedron, point) pairs with the point strictly inside the circumsphere.
    pub not_empty: usize,
    /// Same with the perturbed predicate (must also be empty: the triangulation is exact).
    pub not_empty_perturbed: usize,
    /// Faces shared by a number of tetrahedra other than 1 (hull) or 2.
    pub bad_faces: usize,
}

impl Report {
    /// V − E + F − T; 1 for a triangulated ball.
    pub fn euler(&self) -> i64 {
        self.vertices as i64 - self.edges as i64 + self.faces as i64 - self.tets as i64
    }
}

/// Check every tetrahedron against every vertex, all links and the face counts. O(T · V).
pub fn verify(d: &Delaunay3) -> Report {
    let mut r = Report::default();
    let mut verts = HashSet::new();
    let mut edges = HashSet::new();
    let mut faces: HashMap<[u32; 3], usize> = HashMap::new();
    let used: Vec<u32> = (0..d.points.len() as u32).collect();
    for t in d.live_tets() {
        r.tets += 1;
        let v = d.tets[t].v;
        let ranks = v.map(|x| d.orig[x as usize]);
        let c = d.corners(t as u32);
        if orient(c[0], c[1], c[2], c[3]) <= 0.0 {
            r.flat_or_inverted += 1;
        }
        for i in 0..4 {
            verts.insert(v[i]);
            for j in i + 1..4 {
                edges.insert((v[i].min(v[j]), v[i].max(v[j])));
            }
            let mut f: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| v[k]).collect();
            f.sort_unstable();
            *faces.entry([f[0], f[1], f[2]]).or_default() += 1;
            let code = d.tets[t].n[i];
            if code != NONE {
                let (u, j) = ((code >> 2) as usize, (code & 3) as usize);
                let back_ok = d.is_live(u) && d.tets[u].n[j] == (t as u32) * 4 + i as u32;
                let mut g: Vec<u32> = (0..4).filter(|&k| k != j).map(|k| d.tets[u].v[k]).collect();
                g.sort_unstable();
                if !back_ok || f != g {
                    r.bad_links += 1;
                }
            }
        }
        for &q in &used {
            if v.contains(&q) {
                continue;
            }
            let pq = d.points[q as usize];
            if insphere(c[0], c[1], c[2], c[3], pq) > 0.0 {
                r.not_empty += 1;
            }
            if in_sphere_sos(c, || ranks, pq, d.orig[q as usize]) {
                r.not_empty_perturbed += 1;
            }
        }
    }
    r.vertices = verts.len();
    r.edges = edges.len();
    r.faces = faces.len();
    r.bad_faces = faces.values().filter(|&&k| k != 1 && k != 2).count();
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Point3;
    use rand::{Rng, SeedableRng};

    fn assert_delaunay(points: &[Point3]) -> Report {
        let d = Delaunay3::new(points).unwrap();
        let r = verify(&d);
        assert_eq!(r.flat_or_inverted, 0, "{r:?}");
        assert_eq!(r.bad_links, 0, "{r:?}");
        assert_eq!(r.bad_faces, 0, "{r:?}");
        assert_eq!(r.not_empty, 0, "{r:?}");
        assert_eq!(r.not_empty_perturbed, 0, "{r:?}");
        assert_eq!(r.euler(), 1, "{r:?}");
        let distinct = (0..points.len())
            .filter(|&i| d.duplicate_of(i).is_none())
            .count();
        assert_eq!(r.vertices, distinct + 4, "every distinct point is a vertex");
        r
    }

    #[test]
    fn predicate_signs() {
        let (a, b, c, d) = ([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        assert!(orient(a, b, c, d) > 0.0);
        assert!(insphere(a, b, c, d, [0.2, 0.2, 0.2]) > 0.0);
        assert!(insphere(a, b, c, d, [2.0, 2.0, 2.0]) < 0.0);
        assert_eq!(insphere(a, b, c, d, [1.0, 1.0, 1.0]), 0.0);
    }

    #[test]
    fn random_cloud() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let pts: Vec<Point3> = (0..1500)
            .map(|_| [rng.gen(), rng.gen(), rng.gen()])
            .collect();
        assert_delaunay(&pts);
    }

    #[test]
    fn cubic_lattice() {
        let mut pts = Vec::new();
        for i in 0..9 {
            for j in 0..9 {
                for k in 0..9 {
                    pts.push([i as f64, j as f64, k as f64]);
                }
            }
        }
        let r = assert_delaunay(&pts);
        // Each unit cube splits into at least 5 tetrahedra: 8³ cubes inside the hull.
        assert!(r.tets >= 5 * 512);
    }

    #[test]
    fn cospherical_points_with_duplicates() {
        // Points on a sphere at exactly representable positions (all permutations and signs of
        // (3, 4, 0), (1, 2, 2) and (5, 0, 0): radius 5), all co-spherical, plus the centre and
        // duplicates of some of them.
        let mut pts: Vec<Point3> = Vec::new();
        let bases = [[3.0, 4.0, 0.0], [5.0, 0.0, 0.0], [1.0, 2.0, 2.0]];
        for b in bases {
            let r2: f64 = b.iter().map(|x| x * x).sum();
            let s = 5.0 / r2.sqrt();
            for perm in [
                [0, 1, 2],
                [0, 2, 1],
                [1, 0, 2],
                [1, 2, 0],
                [2, 0, 1],
                [2, 1, 0],
            ] {
                for sx in [-1.0, 1.0] {
                    for sy in [-1.0, 1.0] {
                        for sz in [-1.0, 1.0] {
                            let p = [
                                sx * b[perm[0]] * s,
                                sy * b[perm[1]] * s,
                                sz * b[perm[2]] * s,
                            ];
                            if !pts.contains(&p) {
                                pts.push(p);
                            }
                        }
                    }
                }
            }
        }
        let on_sphere = pts.len();
        pts.push([0.0; 3]);
        pts.push(pts[3]);
        pts.push(pts[7]);
        let d = Delaunay3::new(&pts).unwrap();
        assert_eq!(d.duplicate_of(on_sphere + 1), Some(3));
        assert_delaunay(&pts);
    }

    #[test]
    fn jittered_lattice_and_planes() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut pts = Vec::new();
        for i in 0..8 {
            for j in 0..8 {
                for k in 0..8 {
                    let jit = if (i + j + k) % 2 == 0 { 0.0 } else { 0.1 };
                    pts.push([i as f64 + jit * rng.gen::<f64>(), j as f64, k as f64 * 0.5]);
                }
            }
        }
        assert_delaunay(&pts);
    }

    #[test]
    fn bad_input() {
        assert!(matches!(
            Delaunay3::new(&[[0.0; 3], [1.0, f64::NAN, 0.0]]),
            Err(crate::Error::NonFinite { index: 1 })
        ));
        assert!(matches!(
            Delaunay3::new(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0; 3]]),
            Err(crate::Error::TooFewPoints { count: 2 })
        ));
    }
}
