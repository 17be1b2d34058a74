//! Grid iso-surface of the liquid colour field (the comparison method of the paper's Fig. 6).
//!
//! Field: `c(x) = Σ_liquid W(x − x_j) / max(Σ_all W(x − x_j), 1/dx³)` with the cubic B-spline
//! kernel `W` (smoothing length `h`, support 2h). Where gas particles surround the liquid
//! (`gas` given) this is the Shepard-normalized colour; where they are absent (liquid-only
//! input, the usual case since gas is dropped on reading) the floor `1/dx³`, the rest number
//! density of the lattice, makes it the SPH volume sum `Σ dx³ W`, which is 1 in the bulk and
//! 0.5 half a spacing outside the outermost particles. Choices: `h` = 1.2 dx by default, level
//! 0.5, grid nodes stored in sparse 8³ bricks that exist only within the kernel support of a
//! particle, the case table of [`crate::mc_table`], crossings interpolated linearly (kept a
//! thousandth of a cell away from the nodes so no triangle degenerates) and welded per grid edge.

use crate::mc_table::{self, CORNERS, EDGES};
use crate::mesh::Mesh;
use crate::real::{Point3, Real};
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Multiplicative hash for the u64 brick and edge keys (SipHash costs more than the work
/// around it here, and the keys are not attacker-controlled).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, x: u64) {
        let h = x.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 29);
    }
}

type KeyMap<V> = HashMap<u64, V, BuildHasherDefault<KeyHasher>>;

/// Entries of the kernel table over q² ∈ [0, 4).
const TABLE: usize = 4096;

/// Parameters of the iso-surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsoParams {
    /// Particle spacing.
    pub dx: Real,
    /// Grid cell size in units of dx.
    pub cell: Real,
    /// Kernel smoothing length in units of dx.
    pub h: Real,
    /// Iso-level of the colour field.
    pub level: Real,
}

impl Default for IsoParams {
    fn default() -> Self {
        IsoParams {
            dx: 1.0,
            cell: 0.5,
            h: 1.2,
            level: 0.5,
        }
    }
}

const B: usize = 8;
const BB: usize = B * B * B;
const BITS: u32 = 20;

/// Sparse node values in 8³ bricks keyed by brick coordinates.
#[derive(Default)]
struct Grid {
    index: KeyMap<u32>,
    bricks: Vec<[f32; BB]>,
}

fn brick_key(b: [i64; 3]) -> u64 {
    ((b[0] as u64) << (2 * BITS)) | ((b[1] as u64) << BITS) | b[2] as u64
}

impl Grid {
    fn brick_mut(&mut self, key: u64) -> &mut [f32; BB] {
        let n = self.bricks.len() as u32;
        let i = *self.index.entry(key).or_insert(n);
        if i == n {
            self.bricks.push([0.0; BB]);
        }
        &mut self.bricks[i as usize]
    }

    fn merge(&mut self, other: Grid) {
        for (k, i) in other.index {
            let src = &other.bricks[i as usize];
            let dst = self.brick_mut(k);
            for (d, s) in dst.iter_mut().zip(src.iter()) {
                *d += s;
            }
        }
    }
}

/// Cubic B-spline (M4) in 3D, normalized: σ = 1/(π h³).
#[inline(always)]
fn m4(q: Real) -> Real {
    if q < 1.0 {
        1.0 - 1.5 * q * q + 0.75 * q * q * q
    } else if q < 2.0 {
        let t = 2.0 - q;
        0.25 * t * t * t
    } else {
        0.0
    }
}

struct Frame {
    origin: Point3,
    cell: Real,
    h: Real,
    weight: Real,
}

/// `weight · M4(√s)` tabulated over `s = q² ∈ [0, 4]` (linear interpolation; the table is
/// fine enough that the error is below 1e-6 of the peak), so the splat loop needs neither a
/// square root nor branches.
fn kernel_table(weight: Real) -> Vec<f32> {
    (0..=TABLE + 1)
        .map(|i| (weight * m4((4.0 * i as Real / TABLE as Real).sqrt())) as f32)
        .collect()
}

/// Splat `points` (sorted spatially by the caller) into a grid, in parallel chunks.
fn splat(points: &[Point3], f: &Frame) -> Grid {
    let threads = rayon::current_num_threads().max(1);
    let chunk = points.len().div_ceil(4 * threads).max(1024);
    let grids: Vec<Grid> = points
        .par_chunks(chunk)
        .map(|ps| {
            let mut g = Grid::default();
            let r = 2.0 * f.h;
            let table = kernel_table(f.weight);
            let to_table = TABLE as Real / (4.0 * f.h * f.h);
            for p in ps {
                let lo = [0, 1, 2].map(|k| ((p[k] - r - f.origin[k]) / f.cell).ceil() as i64 - 1);
                let hi = [0, 1, 2].map(|k| ((p[k] + r - f.origin[k]) / f.cell).floor() as i64);
                let (b0, b1) = (
                    lo.map(|v| v.div_euclid(B as i64)),
                    hi.map(|v| v.div_euclid(B as i64)),
                );
                for bx in b0[0]..=b1[0] {
                    for by in b0[1]..=b1[1] {
                        for bz in b0[2]..=b1[2] {
                            let bk = [bx, by, bz];
                            let brick = g.brick_mut(brick_key(bk));
                            let l = [0, 1, 2].map(|k| lo[k].max(bk[k] * B as i64));
                            let u = [0, 1, 2].map(|k| hi[k].min(bk[k] * B as i64 + B as i64 - 1));
                            for i in l[0]..=u[0] {
                                let dx = f.origin[0] + i as Real * f.cell - p[0];
                                for j in l[1]..=u[1] {
                                    let dy = f.origin[1] + j as Real * f.cell - p[1];
                                    let dxy = dx * dx + dy * dy;
                                    if dxy >= r * r {
                                        continue;
                                    }
                                    let row = ((i - bk[0] * B as i64) as usize * B
                                        + (j - bk[1] * B as i64) as usize)
                                        * B;
                                    let cells = &mut brick[row..row + B];
                                    for k in l[2]..=u[2] {
                                        let dz = f.origin[2] + k as Real * f.cell - p[2];
                                        let s = ((dxy + dz * dz) * to_table).min(TABLE as Real);
                                        let i = s as usize;
                                        let t = (s - i as Real) as f32;
                                        let w = table[i] + t * (table[i + 1] - table[i]);
                                        cells[(k - bk[2] * B as i64) as usize] += w;
                                    }
                                }
                            }
                        }
                    }
                }
            }
            g
        })
        .collect();
    let mut it = grids.into_iter();
    let mut g = it.next().unwrap_or_default();
    for o in it {
        g.merge(o);
    }
    g
}

fn check_points(points: &[Point3]) -> Result<()> {
    match points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        Some(i) => Err(Error::NonFinite { index: i }),
        None => Ok(()),
    }
}

fn sorted_by_cell(points: &[Point3], origin: Point3, size: Real) -> Vec<Point3> {
    let mut v: Vec<(u64, Point3)> = points
        .iter()
        .map(|p| {
            let b = [0, 1, 2].map(|k| ((p[k] - origin[k]) / size) as i64);
            (brick_key(b), *p)
        })
        .collect();
    v.par_sort_unstable_by_key(|e| e.0);
    v.into_iter().map(|e| e.1).collect()
}

/// Iso-surface (level `params.level`) of the colour field of `liquid`, optionally normalized
/// by surrounding `gas` particles. Outward triangles, welded vertices.
///
/// Errors: non-positive parameters, no liquid particles, non-finite positions, a grid wider
/// than 2^20 cells per axis.
pub fn iso_surface(liquid: &[Point3], gas: Option<&[Point3]>, params: &IsoParams) -> Result<Mesh> {
    for (what, value) in [("dx", params.dx), ("cell", params.cell), ("h", params.h)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::BadParameter { what, value });
        }
    }
    if !(params.level > 0.0 && params.level < 1.0) {
        return Err(Error::BadParameter {
            what: "level (in (0, 1))",
            value: params.level,
        });
    }
    if liquid.is_empty() {
        return Err(Error::Empty("no liquid particles".into()));
    }
    check_points(liquid)?;
    let gas = gas.unwrap_or(&[]);
    check_points(gas)?;
    let (cell, h) = (params.cell * params.dx, params.h * params.dx);
    let mut lo = [Real::INFINITY; 3];
    let mut hi = [Real::NEG_INFINITY; 3];
    for p in liquid {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = 2.0 * h + 2.0 * B as Real * cell;
    let origin = lo.map(|v| ((v - pad) / cell).floor() * cell);
    let extent = (0..3)
        .map(|k| (hi[k] + pad - origin[k]) / cell)
        .fold(0.0, Real::max);
    if extent >= (1u64 << BITS) as Real * B as Real {
        return Err(Error::BadParameter {
            what: "cell (grid too large for the cloud)",
            value: params.cell,
        });
    }
    let frame = Frame {
        origin,
        cell,
        h,
        weight: params.dx.powi(3) / (std::f64::consts::PI * h.powi(3)),
    };
    let num = splat(&sorted_by_cell(liquid, origin, cell * B as Real), &frame);
    // Gas far from the liquid never matters: keep only gas within the liquid's padded box.
    let near: Vec<Point3> = gas
        .iter()
        .copied()
        .filter(|p| (0..3).all(|k| p[k] >= origin[k] && p[k] <= hi[k] + pad))
        .collect();
    let den =
        (!near.is_empty()).then(|| splat(&sorted_by_cell(&near, origin, cell * B as Real), &frame));
    let colour = normalize(num, den.as_ref());
    Ok(march(&colour, &frame, params.level as f32))
}

/// Bytes [`iso_surface`] allocates for `liquid` (its node bricks, the per-thread bricks that
/// are merged into them, and the sorted copies of the points), counted without allocating the
/// grid. The count stops once it passes `cap`, so a grid far too fine costs at most `cap` /
/// 128 bytes and a moment to refuse; the figure is then the bound of no overlap between the
/// particles' bricks (clipped to the cloud's box). Assumes valid `params` (see
/// [`iso_surface`]).
pub fn iso_memory(liquid: &[Point3], params: &IsoParams, cap: u64) -> u64 {
    const BRICK_BYTES: u64 = (BB * std::mem::size_of::<f32>() + 16) as u64;
    let size = params.cell * params.dx * B as Real;
    // Splatting touches the nodes within 2h of a particle: the bricks within `reach` bricks
    // of a brick holding one.
    let reach = (2.0 * params.h * params.dx / size).ceil().min(1e6) as i64;
    let brick = |p: &Point3| p.map(|c| (c / size).floor() as i64);
    let holding: std::collections::HashSet<[i64; 3]> = liquid.iter().map(brick).collect();
    let fixed = 2 * liquid.len() as u64 * std::mem::size_of::<(u64, Point3)>() as u64;
    let mut touched = std::collections::HashSet::new();
    for b in &holding {
        for i in -reach..=reach {
            for j in -reach..=reach {
                for k in -reach..=reach {
                    touched.insert([b[0] + i, b[1] + j, b[2] + k]);
                    let bytes = fixed + 2 * touched.len() as u64 * BRICK_BYTES;
                    if bytes > cap {
                        let side = (2 * reach + 1) as f64;
                        let mut lo = [i64::MAX; 3];
                        let mut hi = [i64::MIN; 3];
                        for b in &holding {
                            for a in 0..3 {
                                lo[a] = lo[a].min(b[a]);
                                hi[a] = hi[a].max(b[a]);
                            }
                        }
                        let boxed: f64 = (0..3).map(|a| (hi[a] - lo[a]) as f64 + side).product();
                        let bricks = (holding.len() as f64 * side.powi(3)).min(boxed);
                        return bytes
                            .max((2.0 * bricks * BRICK_BYTES as f64).min(u64::MAX as f64) as u64);
                    }
                }
            }
        }
    }
    fixed + 2 * touched.len() as u64 * BRICK_BYTES
}

/// Colour = liquid / max(liquid + gas, 1) per node (weights already carry dx³).
fn normalize(mut num: Grid, gas: Option<&Grid>) -> Grid {
    let keys: Vec<(u64, u32)> = num.index.iter().map(|(&k, &i)| (k, i)).collect();
    for (k, i) in keys {
        let g = gas.and_then(|g| g.index.get(&k).map(|&j| &g.bricks[j as usize]));
        let b = &mut num.bricks[i as usize];
        for n in 0..BB {
            let all = b[n] + g.map_or(0.0, |g| g[n]);
            b[n] /= all.max(1.0);
        }
    }
    num
}

fn march(g: &Grid, f: &Frame, level: f32) -> Mesh {
    let table = mc_table::build();
    let keys: Vec<(u64, u32)> = g.index.iter().map(|(&k, &i)| (k, i)).collect();
    let mask = (1u64 << BITS) - 1;
    // Per brick: triangles over global edge keys, found in parallel and welded afterwards.
    let parts: Vec<Vec<[u64; 3]>> = keys
        .par_iter()
        .map(|&(key, _)| {
            let b =
                [(key >> (2 * BITS)) & mask, (key >> BITS) & mask, key & mask].map(|v| v as i64);
            let mut nb: [Option<&[f32; BB]>; 8] = [None; 8];
            for (c, slot) in nb.iter_mut().enumerate() {
                let o = [(c & 1) as i64, (c >> 1 & 1) as i64, (c >> 2 & 1) as i64];
                let k = brick_key([b[0] + o[0], b[1] + o[1], b[2] + o[2]]);
                *slot = g.index.get(&k).map(|&i| &g.bricks[i as usize]);
            }
            let value = |l: [usize; 3]| -> f32 {
                let c = (l[0] / B) | (l[1] / B) << 1 | (l[2] / B) << 2;
                nb[c].map_or(0.0, |br| br[((l[0] % B) * B + l[1] % B) * B + l[2] % B])
            };
            let mut out = Vec::new();
            for i in 0..B {
                for j in 0..B {
                    for k in 0..B {
                        let mut v = [0.0f32; 8];
                        let mut case = 0usize;
                        for (c, cc) in CORNERS.iter().enumerate() {
                            v[c] = value([i + cc[0], j + cc[1], k + cc[2]]);
                            if v[c] > level {
                                case |= 1 << c;
                            }
                        }
                        if case == 0 || case == 255 {
                            continue;
                        }
                        let base = [
                            b[0] * B as i64 + i as i64,
                            b[1] * B as i64 + j as i64,
                            b[2] * B as i64 + k as i64,
                        ];
                        let ekey = |e: u8| -> u64 {
                            let [c0, c1] = EDGES[e as usize];
                            let p = CORNERS[c0];
                            let axis = (0..3).find(|&a| CORNERS[c1][a] != p[a]).unwrap_or(0);
                            let n = [0, 1, 2].map(|a| (base[a] + p[a] as i64) as u64);
                            (((n[0] << (2 * BITS)) | (n[1] << BITS) | n[2]) << 2) | axis as u64
                        };
                        for t in &table[case] {
                            out.push(t.map(ekey));
                        }
                    }
                }
            }
            out
        })
        .collect();
    let mut vid: KeyMap<u32> = KeyMap::default();
    let mut mesh = Mesh::default();
    for part in parts {
        for t in part {
            let tri = t.map(|e| {
                *vid.entry(e).or_insert_with(|| {
                    mesh.vertices.push(edge_point(g, f, e, level));
                    (mesh.vertices.len() - 1) as u32
                })
            });
            mesh.triangles.push(tri);
        }
    }
    mesh
}

fn node_value(g: &Grid, n: [u64; 3]) -> f32 {
    let b = n.map(|v| (v / B as u64) as i64);
    g.index.get(&brick_key(b)).map_or(0.0, |&i| {
        let l = n.map(|v| (v % B as u64) as usize);
        g.bricks[i as usize][(l[0] * B + l[1]) * B + l[2]]
    })
}

fn edge_point(g: &Grid, f: &Frame, e: u64, level: f32) -> Point3 {
    let axis = (e & 3) as usize;
    let key = e >> 2;
    let mask = (1u64 << BITS) - 1;
    let n0 = [(key >> (2 * BITS)) & mask, (key >> BITS) & mask, key & mask];
    let mut n1 = n0;
    n1[axis] += 1;
    let (v0, v1) = (node_value(g, n0) as Real, node_value(g, n1) as Real);
    let t = ((level as Real - v0) / (v1 - v0)).clamp(1e-3, 1.0 - 1e-3);
    let mut p = [0, 1, 2].map(|k| f.origin[k] + n0[k] as Real * f.cell);
    p[axis] += t * f.cell;
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force twin of the splat: the field at one node as a direct sum.
    #[test]
    fn sparse_field_equals_direct_sum() {
        let pts = crate::clouds::ball(3.0, 1.0, 0.2, 4, [0.3, 0.1, 0.0]);
        let p = IsoParams::default();
        let (cell, h) = (p.cell, p.h);
        let origin = [-8.0, -8.0, -8.0];
        let f = Frame {
            origin,
            cell,
            h,
            weight: 1.0 / (std::f64::consts::PI * h.powi(3)),
        };
        let g = splat(&pts, &f);
        for n in [[16u64, 16, 16], [10, 17, 16], [22, 15, 13], [5, 5, 5]] {
            let x = n.map(|v| v as Real * cell - 8.0);
            let direct: Real = pts
                .iter()
                .map(|q| {
                    let r = ((x[0] - q[0]).powi(2) + (x[1] - q[1]).powi(2) + (x[2] - q[2]).powi(2))
                        .sqrt();
                    f.weight * m4(r / h)
                })
                .sum();
            assert!((node_value(&g, n) as Real - direct).abs() < 1e-5, "{n:?}");
        }
    }
}
