//! Mesh checks and metrics: topology (closed, edge-manifold, consistently oriented, degenerate
//! and duplicate triangles, components, genus), geometry (area, enclosed volume) and distance
//! statistics to an analytic sphere, cylinder or plane (parry3d point projection).

use crate::mesh::Mesh;
use crate::real::{cross, dot, norm2, sub, Point3, Real};
use std::collections::HashMap;

/// Everything [`check_mesh`] measures.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshReport {
    pub vertices: usize,
    pub triangles: usize,
    /// Edges used by an odd number of triangles (holes in the surface).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles (e.g. two kept tetrahedra of an α-shape
    /// touching along an edge only).
    pub nonmanifold_edges: usize,
    /// Vertices whose triangles form more than one fan through the vertex's edges (two bodies,
    /// or one body twice, touching at a single particle); MeshLab reports these.
    pub nonmanifold_vertices: usize,
    /// Edges traversed more often in one direction than in the other (for a manifold edge:
    /// its two triangles run it the same way).
    pub misoriented_edges: usize,
    /// Triangles with a repeated vertex or zero area.
    pub degenerate_triangles: usize,
    /// Triangles with the same vertex set as an earlier one.
    pub duplicate_triangles: usize,
    /// Connected components (through shared edges).
    pub components: usize,
    /// Euler characteristic V − E + F of the referenced vertices.
    pub euler: i64,
    pub area: Real,
    /// Signed enclosed volume (positive for outward triangles).
    pub volume: Real,
}

impl MeshReport {
    /// No edge in an odd number of triangles: the surface bounds a volume (it may still touch
    /// itself along non-manifold edges; see [`MeshReport::edge_manifold`]).
    pub fn closed(&self) -> bool {
        self.boundary_edges == 0
    }
    /// No edge in more than two triangles.
    pub fn edge_manifold(&self) -> bool {
        self.nonmanifold_edges == 0
    }
    /// No vertex where the surface touches itself (see [`MeshReport::nonmanifold_vertices`]).
    pub fn vertex_manifold(&self) -> bool {
        self.nonmanifold_vertices == 0
    }
    /// Neighbouring triangles agree on orientation.
    pub fn oriented(&self) -> bool {
        self.misoriented_edges == 0
    }
    /// Closed, edge-manifold, oriented and free of degenerate or duplicate triangles.
    pub fn is_valid_closed(&self) -> bool {
        self.closed()
            && self.edge_manifold()
            && self.oriented()
            && self.degenerate_triangles == 0
            && self.duplicate_triangles == 0
    }
    /// Total genus of a closed orientable surface: Σ (2 − χ_c)/2 = components − χ/2.
    pub fn genus(&self) -> i64 {
        self.components as i64 - self.euler / 2
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let g = parent[parent[x as usize] as usize];
        parent[x as usize] = g;
        x = g;
    }
    x
}

/// Check a mesh and measure it. O(F log F); never fails (bad meshes give bad counts).
pub fn check_mesh(mesh: &Mesh) -> MeshReport {
    let nv = mesh.vertices.len();
    // Directed counts per undirected edge: (forward a<b, backward).
    let mut edges: HashMap<(u32, u32), (u32, u32, u32)> = HashMap::new();
    let mut faces: HashMap<[u32; 3], u32> = HashMap::new();
    let mut parent: Vec<u32> = (0..mesh.triangles.len() as u32).collect();
    let mut degenerate = 0;
    let mut duplicate = 0;
    let (mut area, mut volume) = (0.0, 0.0);
    let mut used = vec![false; nv];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        if t.iter().any(|&v| v as usize >= nv) {
            degenerate += 1;
            continue;
        }
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
        let n = cross(sub(b, a), sub(c, a));
        let twice = norm2(n).sqrt();
        area += 0.5 * twice;
        volume += dot(a, cross(b, c)) / 6.0;
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || twice == 0.0 {
            degenerate += 1;
        }
        let mut key = *t;
        key.sort_unstable();
        if faces.insert(key, ti as u32).is_some() {
            duplicate += 1;
        }
        for k in 0..3 {
            used[t[k] as usize] = true;
            let (u, v) = (t[k], t[(k + 1) % 3]);
            let e = edges
                .entry((u.min(v), u.max(v)))
                .or_insert((0, 0, ti as u32));
            if u < v {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
            let (r1, r2) = (find(&mut parent, e.2), find(&mut parent, ti as u32));
            parent[r1 as usize] = r2;
        }
    }
    let (mut boundary, mut nonmanifold, mut misoriented) = (0, 0, 0);
    for &(f, b, _) in edges.values() {
        if (f + b) % 2 == 1 {
            boundary += 1;
        } else if f != b {
            misoriented += 1;
        }
        if f + b > 2 {
            nonmanifold += 1;
        }
    }
    let nonmanifold_vertices = pinched_vertices(nv, &mesh.triangles).len();
    let components = (0..mesh.triangles.len() as u32)
        .filter(|&t| find(&mut parent, t) == t)
        .count();
    let v_used = used.iter().filter(|&&u| u).count();
    MeshReport {
        vertices: nv,
        triangles: mesh.triangles.len(),
        boundary_edges: boundary,
        nonmanifold_edges: nonmanifold,
        nonmanifold_vertices,
        misoriented_edges: misoriented,
        degenerate_triangles: degenerate,
        duplicate_triangles: duplicate,
        components,
        euler: v_used as i64 - edges.len() as i64 + mesh.triangles.len() as i64,
        area,
        volume,
    }
}

/// Vertices (of `0..nv`) whose incident triangles fall into more than one group joined through
/// edges at the vertex, in increasing order.
pub fn pinched_vertices(nv: usize, tris: &[[u32; 3]]) -> Vec<u32> {
    let mut start = vec![0u32; nv + 1];
    for t in tris.iter().filter(|t| t.iter().all(|&v| (v as usize) < nv)) {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut star = vec![0u32; start[nv] as usize];
    for (ti, t) in tris.iter().enumerate() {
        if t.iter().all(|&v| (v as usize) < nv) {
            for &v in t {
                star[fill[v as usize] as usize] = ti as u32;
                fill[v as usize] += 1;
            }
        }
    }
    let mut group = Vec::new();
    (0..nv)
        .filter(|&v| {
            let ts = &star[start[v] as usize..start[v + 1] as usize];
            // Flood the fan from the first triangle through triangles sharing a second vertex.
            group.clear();
            group.resize(ts.len(), false);
            let mut stack = Vec::new();
            if ts.is_empty() {
                return false;
            }
            group[0] = true;
            stack.push(0);
            while let Some(i) = stack.pop() {
                let a = tris[ts[i] as usize];
                for j in 0..ts.len() {
                    if !group[j] {
                        let b = tris[ts[j] as usize];
                        let shared = a.iter().filter(|&&x| x != v as u32 && b.contains(&x));
                        if shared.count() > 0 {
                            group[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
            group.iter().any(|g| !g)
        })
        .map(|v| v as u32)
        .collect()
}

/// An analytic reference surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Analytic {
    Sphere {
        center: Point3,
        radius: Real,
    },
    /// Infinite circular cylinder through `point` along `axis`.
    Cylinder {
        point: Point3,
        axis: Point3,
        radius: Real,
    },
    Plane {
        point: Point3,
        normal: Point3,
    },
}

impl std::str::FromStr for Analytic {
    type Err = String;
    /// `sphere:cx,cy,cz,r`, `cylinder:px,py,pz,ax,ay,az,r`, `plane:px,py,pz,nx,ny,nz`.
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, rest) = s
            .split_once(':')
            .ok_or_else(|| format!("'{s}': expected KIND:NUMBERS"))?;
        let v: Vec<Real> = rest
            .split(',')
            .map(|x| x.trim().parse::<Real>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("'{s}': {e}"))?;
        let p = |i: usize| [v[i], v[i + 1], v[i + 2]];
        match (kind, v.len()) {
            ("sphere", 4) => Ok(Analytic::Sphere { center: p(0), radius: v[3] }),
            ("cylinder", 7) => Ok(Analytic::Cylinder { point: p(0), axis: p(3), radius: v[6] }),
            ("plane", 6) => Ok(Analytic::Plane { point: p(0), normal: p(3) }),
            _ => Err(format!(
                "'{s}': expected sphere:cx,cy,cz,r | cylinder:px,py,pz,ax,ay,az,r | plane:px,py,pz,nx,ny,nz"
            )),
        }
    }
}

/// Distance statistics of the mesh vertices to an analytic surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistanceStats {
    pub mean: Real,
    pub rms: Real,
    pub max: Real,
    /// Mean signed distance (positive outside).
    pub mean_signed: Real,
}

/// Signed distance of `p` to the analytic surface, via parry3d's point projection in the
/// shape's local frame (parry3d works in f32).
pub fn signed_distance(shape: &Analytic, p: Point3) -> Real {
    use parry3d::math::{Pose, Vector};
    use parry3d::query::PointQuery;
    let unit = |a: Point3| {
        let l = norm2(a).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let (local, proj) = match *shape {
        Analytic::Sphere { center, radius } => {
            let r = sub(p, center);
            let local = Vector::new(r[0] as f32, r[1] as f32, r[2] as f32);
            (
                local,
                parry3d::shape::Ball::new(radius as f32).project_point(
                    &Pose::IDENTITY,
                    local,
                    false,
                ),
            )
        }
        Analytic::Cylinder {
            point,
            axis,
            radius,
        } => {
            let a = unit(axis);
            let r = sub(p, point);
            let along = dot(r, a);
            let perp = norm2(sub(r, [a[0] * along, a[1] * along, a[2] * along])).sqrt();
            // Axisymmetric: the point's radial distance and height suffice; the cylinder is
            // made long enough never to reach its caps.
            let local = Vector::new(perp as f32, 0.0, 0.0);
            let cyl = parry3d::shape::Cylinder::new(1.0e6, radius as f32);
            (local, cyl.project_point(&Pose::IDENTITY, local, false))
        }
        Analytic::Plane { point, normal } => {
            let h = dot(sub(p, point), unit(normal));
            let local = Vector::new(0.0, h as f32, 0.0);
            let hs = parry3d::shape::HalfSpace::new(Vector::Y);
            (local, hs.project_point(&Pose::IDENTITY, local, false))
        }
    };
    let d = (proj.point - local).length() as Real;
    if proj.is_inside {
        -d
    } else {
        d
    }
}

/// Distance statistics of all vertices of `mesh` to `shape`.
pub fn distance_stats(mesh: &Mesh, shape: &Analytic) -> DistanceStats {
    let n = mesh.vertices.len().max(1) as Real;
    let (mut s, mut s2, mut m, mut ss) = (0.0, 0.0, 0.0f64, 0.0);
    for &p in &mesh.vertices {
        let d = signed_distance(shape, p);
        s += d.abs();
        s2 += d * d;
        m = m.max(d.abs());
        ss += d;
    }
    DistanceStats {
        mean: s / n,
        rms: (s2 / n).sqrt(),
        max: m,
        mean_signed: ss / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Mesh {
        let v = (0..8)
            .map(|i| {
                [
                    (i & 1) as Real,
                    ((i >> 1) & 1) as Real,
                    ((i >> 2) & 1) as Real,
                ]
            })
            .collect();
        let q = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = q
            .iter()
            .flat_map(|f: &[u32; 4]| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]])
            .collect();
        Mesh {
            vertices: v,
            triangles,
            ..Mesh::default()
        }
    }

    #[test]
    fn unit_cube_is_closed_with_volume_one() {
        let r = check_mesh(&cube());
        assert!(r.is_valid_closed(), "{r:?}");
        assert_eq!((r.components, r.euler, r.genus()), (1, 2, 0));
        assert!((r.area - 6.0).abs() < 1e-12 && (r.volume - 1.0).abs() < 1e-12);
    }

    #[test]
    fn defects_are_counted() {
        let mut m = cube();
        m.triangles[0].swap(1, 2);
        let r = check_mesh(&m);
        assert_eq!(r.misoriented_edges, 3);
        m.triangles.pop();
        m.triangles.push([0, 0, 1]);
        m.triangles.push(m.triangles[1]);
        let r = check_mesh(&m);
        assert!(!r.closed() && r.degenerate_triangles == 1 && r.duplicate_triangles == 1);
    }

    #[test]
    fn cubes_touching_at_a_corner_are_vertex_nonmanifold() {
        let a = cube();
        let mut m = cube();
        // A second cube whose corner 0 is the first cube's corner 7 (1, 1, 1).
        m.vertices.extend(
            a.vertices[1..]
                .iter()
                .map(|p| [p[0] + 1.0, p[1] + 1.0, p[2] + 1.0]),
        );
        let shift = |v: u32| if v == 0 { 7 } else { v + 7 };
        m.triangles.extend(a.triangles.iter().map(|t| t.map(shift)));
        let r = check_mesh(&m);
        assert!(r.is_valid_closed() && r.components == 2, "{r:?}");
        assert_eq!(r.nonmanifold_vertices, 1, "{r:?}");
        assert_eq!(check_mesh(&a).nonmanifold_vertices, 0);
    }

    #[test]
    fn analytic_distances() {
        let s = Analytic::Sphere {
            center: [1.0, 0.0, 0.0],
            radius: 2.0,
        };
        assert!((signed_distance(&s, [4.0, 0.0, 0.0]) - 1.0).abs() < 1e-6);
        assert!((signed_distance(&s, [1.5, 0.0, 0.0]) + 1.5).abs() < 1e-6);
        let c: Analytic = "cylinder:0,0,0,0,0,1,1".parse().unwrap();
        assert!((signed_distance(&c, [3.0, 4.0, 7.0]) - 4.0).abs() < 1e-5);
        let p: Analytic = "plane:0,0,1,0,0,2".parse().unwrap();
        assert!((signed_distance(&p, [5.0, 5.0, -1.0]) + 2.0).abs() < 1e-6);
        assert!("torus:1".parse::<Analytic>().is_err());
    }
}
