//! The triangle mesh every surface method produces and every checker and writer consumes.

use crate::real::{Point3, Real};

/// Per-vertex data carried to the output (particle id, velocity components, droplet id, …).
#[derive(Clone, Debug, PartialEq)]
pub enum AttrData {
    Float(Vec<Real>),
    UInt(Vec<u32>),
}

/// A named per-vertex attribute.
#[derive(Clone, Debug, PartialEq)]
pub struct Attribute {
    pub name: String,
    pub data: AttrData,
}

/// An indexed triangle mesh with outward (counter-clockwise seen from outside) triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<Point3>,
    pub triangles: Vec<[u32; 3]>,
    /// For α-shapes: the input particle index of each vertex (empty for grid iso-surfaces).
    pub source: Vec<u32>,
    pub attributes: Vec<Attribute>,
}

impl Mesh {
    /// Build a mesh from triangles over global point indices: keeps only the referenced points
    /// (in increasing index order) and records their indices in `source`.
    pub fn from_indexed(points: &[Point3], tris: &[[u32; 3]]) -> Mesh {
        let mut map = vec![u32::MAX; points.len()];
        for t in tris {
            for &v in t {
                map[v as usize] = 0;
            }
        }
        let mut source = Vec::new();
        for (i, m) in map.iter_mut().enumerate() {
            if *m == 0 {
                *m = source.len() as u32;
                source.push(i as u32);
            }
        }
        Mesh {
            vertices: source.iter().map(|&i| points[i as usize]).collect(),
            triangles: tris.iter().map(|t| t.map(|v| map[v as usize])).collect(),
            source,
            attributes: Vec::new(),
        }
    }

    /// Attach a per-particle quantity to the vertices of an α-shape through `source`.
    pub fn attach_float(&mut self, name: &str, per_particle: &[Real]) {
        let data = self
            .source
            .iter()
            .map(|&i| per_particle[i as usize])
            .collect();
        self.attributes.push(Attribute {
            name: name.to_string(),
            data: AttrData::Float(data),
        });
    }

    /// Attach a per-particle integer (particle id, droplet id) through `source`.
    pub fn attach_uint(&mut self, name: &str, per_particle: &[u32]) {
        let data = self
            .source
            .iter()
            .map(|&i| per_particle[i as usize])
            .collect();
        self.attributes.push(Attribute {
            name: name.to_string(),
            data: AttrData::UInt(data),
        });
    }

    /// Area-weighted vertex normals (unit length; zero for isolated vertices).
    pub fn vertex_normals(&self) -> Vec<Point3> {
        let mut n = vec![[0.0; 3]; self.vertices.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|v| self.vertices[v as usize]);
            let f = crate::real::cross(crate::real::sub(b, a), crate::real::sub(c, a));
            for &v in t {
                for k in 0..3 {
                    n[v as usize][k] += f[k];
                }
            }
        }
        for v in &mut n {
            let l = crate::real::norm2(*v).sqrt();
            if l > 0.0 {
                v.iter_mut().for_each(|c| *c /= l);
            }
        }
        n
    }

    /// Triangles rotated so their smallest source index comes first, sorted: a canonical form
    /// for comparing two meshes of the same particles facet for facet.
    pub fn canonical_facets(&self) -> Vec<[u32; 3]> {
        let id = |v: u32| {
            if self.source.is_empty() {
                v
            } else {
                self.source[v as usize]
            }
        };
        let mut f: Vec<[u32; 3]> = self
            .triangles
            .iter()
            .map(|t| canonical(t.map(id)))
            .collect();
        f.sort_unstable();
        f
    }
}

/// Rotate a triangle (keeping its orientation) so its smallest index is first.
pub fn canonical(t: [u32; 3]) -> [u32; 3] {
    let m = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
    [t[m], t[(m + 1) % 3], t[(m + 2) % 3]]
}
