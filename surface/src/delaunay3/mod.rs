//! 3D Delaunay tetrahedralization: incremental Bowyer–Watson insertion in BRIO/Hilbert order.
//!
//! Layout: flat arrays of tetrahedra (`tets[t]` = four vertex indices, positively oriented) and
//! neighbours (`nbrs[t][i]` = `4·u + j`: tetrahedron `u` lies across the face opposite vertex
//! `i` of `t`, and `t` is across face `j` of `u`), no per-tetrahedron allocation. Point location
//! walks from the last created tetrahedron; the cavity of a new point is found by a breadth-first
//! search with the perturbed in-sphere test, and refilled by a star of new tetrahedra whose
//! mutual faces are linked through a small hash table keyed by the cavity-boundary edge.
//!
//! Choices made here:
//! - Unboundedness is handled by an enclosing super-tetrahedron (four extra vertices far
//!   outside the points, indices `n..n+4`) instead of a vertex at infinity. The result is the
//!   exact (perturbed) Delaunay triangulation of the points plus those four; every tetrahedron
//!   of input points in it is Delaunay for the input alone, and every Delaunay tetrahedron of the
//!   input whose circumsphere avoids the far vertices (all the small ones an α-shape keeps) is in
//!   it. The convex-hull layer of the input may differ from the true hull triangulation.
//! - Degeneracies are resolved by symbolic perturbation ordered by vertex index (see
//!   [`predicates`]), so the triangulation depends only on coordinates and index order, never on
//!   the insertion order: blocks that keep the global index order agree with the whole.
//! - Exact duplicates are not inserted; [`Delaunay3::duplicate_of`] names the kept twin (the
//!   lowest index).

pub mod check;
pub mod order;
pub mod predicates;

use crate::real::Point3;
use crate::{Error, Result};
use predicates::{in_sphere_sos, orient, orient_fast};

/// Marker of an absent neighbour (the outside of the super-tetrahedron) or a dead slot.
pub const NONE: u32 = u32::MAX;

/// A Delaunay tetrahedralization of a point set (plus four enclosing super-vertices).
pub struct Delaunay3 {
    /// Coordinates in insertion order (internal vertex ids), super-vertices last.
    points: Vec<Point3>,
    /// Input index of each internal vertex id (super-vertices: `n..n+4`).
    orig: Vec<u32>,
    /// Internal vertex id of each input index (duplicates: their twin's).
    inv: Vec<u32>,
    n: usize,
    tets: Vec<Tet>,
    dup: Vec<u32>,
}

/// One tetrahedron: internal vertex ids and encoded neighbours, exactly one aligned half cache
/// line (never split across two lines).
#[derive(Clone, Copy)]
#[repr(C, align(32))]
struct Tet {
    v: [u32; 4],
    n: [u32; 4],
}

const DEAD: Tet = Tet {
    v: [NONE; 4],
    n: [NONE; 4],
};

/// Scratch space of the insertion, reused across points.
struct Scratch {
    /// Insertion stamp of the last conflict test of each tetrahedron slot, apart from the
    /// tetrahedra: the cavity search reads the marks of many neighbours whose corners it never
    /// needs, and a dense array of marks keeps those reads in cache.
    marks: Vec<u32>,
    stamp: u32,
    cavity: Vec<u32>,
    /// Boundary facets: (new tetrahedron's vertices, index of the new point, outer neighbour).
    boundary: Vec<([u32; 4], u8, u32)>,
    free: Vec<u32>,
    table: Vec<(u64, u32)>,
    touched: Vec<usize>,
    rng: u32,
}

const EMPTY_KEY: u64 = u64::MAX;

/// `STAR_FACES[i]`: for a new tetrahedron whose new point sits at slot `i`, its three other
/// faces `j` with the two slots of face `j`'s edge that does not contain the new point (the
/// key under which the neighbouring new tetrahedron across face `j` is found).
const STAR_FACES: [[[usize; 3]; 3]; 4] = {
    let mut t = [[[0; 3]; 3]; 4];
    let mut i = 0;
    while i < 4 {
        let mut f = 0;
        let mut j = 0;
        while j < 4 {
            if j != i {
                t[i][f][0] = j;
                let mut n = 1;
                let mut k = 0;
                while k < 4 {
                    if k != i && k != j {
                        t[i][f][n] = k;
                        n += 1;
                    }
                    k += 1;
                }
                f += 1;
            }
            j += 1;
        }
        i += 1;
    }
    t
};

impl Delaunay3 {
    /// Triangulate `points`. Errors on non-finite coordinates or fewer than 4 distinct points.
    pub fn new(points: &[Point3]) -> Result<Delaunay3> {
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(Error::NonFinite { index: i });
        }
        let n = points.len();
        if n >= (u32::MAX / 8) as usize {
            return Err(Error::TooManyPoints { count: n });
        }
        let mut dup = vec![NONE; n];
        mark_duplicates(points, &mut dup);
        // Vertices are stored in insertion order so that the corners of nearby tetrahedra are
        // nearby in memory; the perturbation still uses the input index (`orig`).
        let mut orig: Vec<u32> = order::brio_hilbert(points)
            .into_iter()
            .filter(|&i| dup[i as usize] == NONE)
            .collect();
        if orig.len() < 4 {
            return Err(Error::TooFewPoints { count: orig.len() });
        }
        let mut pts: Vec<Point3> = orig.iter().map(|&i| points[i as usize]).collect();
        pts.extend_from_slice(&super_vertices(points));
        orig.extend(n as u32..n as u32 + 4);
        let mut inv = vec![NONE; n];
        for (k, &i) in orig[..orig.len() - 4].iter().enumerate() {
            inv[i as usize] = k as u32;
        }
        for i in 0..n {
            if dup[i] != NONE {
                inv[i] = inv[dup[i] as usize];
            }
        }
        let m = orig.len() as u32 - 4;
        let mut d = Delaunay3 {
            points: pts,
            orig,
            inv,
            n,
            tets: Vec::with_capacity(7 * n + 16),
            dup,
        };
        d.tets.push(Tet {
            v: [m, m + 1, m + 2, m + 3],
            n: [NONE; 4],
        });
        let mut sc = Scratch {
            marks: Vec::with_capacity(7 * n + 16),
            stamp: 1,
            cavity: Vec::new(),
            boundary: Vec::new(),
            free: Vec::new(),
            table: vec![(EMPTY_KEY, 0); 256],
            touched: Vec::new(),
            rng: 0x9e37_79b9,
        };
        sc.marks.push(0);
        let mut last = 0u32;
        for ip in 0..m {
            last = d.insert(ip, last, &mut sc);
        }
        Ok(d)
    }

    /// Number of input points (super-vertices excluded).
    pub fn num_points(&self) -> usize {
        self.n
    }

    /// Coordinates of vertex `v` (an input index, or `n..n+4` for the super-vertices).
    #[inline]
    pub fn point(&self, v: u32) -> Point3 {
        self.points[self.internal(v) as usize]
    }

    #[inline]
    fn internal(&self, v: u32) -> u32 {
        if (v as usize) < self.n {
            self.inv[v as usize]
        } else {
            self.orig.len() as u32 - 4 + (v - self.n as u32)
        }
    }

    /// `Some(j)` when input point `i` coincides with the inserted point `j`.
    pub fn duplicate_of(&self, i: usize) -> Option<usize> {
        (self.dup[i] != NONE).then(|| self.dup[i] as usize)
    }

    /// Number of tetrahedron slots (live and dead).
    pub fn num_slots(&self) -> usize {
        self.tets.len()
    }

    /// Whether slot `t` holds a tetrahedron.
    #[inline]
    pub fn is_live(&self, t: usize) -> bool {
        self.tets[t].v[0] != NONE
    }

    /// Input indices of the vertices of tetrahedron `t` (positively oriented).
    #[inline]
    pub fn tet(&self, t: usize) -> [u32; 4] {
        self.tets[t].v.map(|v| self.orig[v as usize])
    }

    /// Corner coordinates of tetrahedron `t`, in the order of [`Delaunay3::tet`].
    #[inline]
    pub fn tet_points(&self, t: usize) -> [Point3; 4] {
        self.corners(t as u32)
    }

    /// Whether all four vertices of `t` are input points.
    #[inline]
    pub fn is_finite(&self, t: usize) -> bool {
        let m = self.orig.len() as u32 - 4;
        self.tets[t].v.iter().all(|&v| v < m)
    }

    /// Tetrahedron across the face opposite vertex `i` of `t` (None outside the super-tetrahedron).
    #[inline]
    pub fn neighbor(&self, t: usize, i: usize) -> Option<usize> {
        let c = self.tets[t].n[i];
        (c != NONE).then_some((c >> 2) as usize)
    }

    /// Indices of the live tetrahedra.
    pub fn live_tets(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.tets.len()).filter(|&t| self.is_live(t))
    }

    #[inline(always)]
    fn corners(&self, t: u32) -> [Point3; 4] {
        let v = self.tets[t as usize].v;
        [
            self.points[v[0] as usize],
            self.points[v[1] as usize],
            self.points[v[2] as usize],
            self.points[v[3] as usize],
        ]
    }

    /// Visibility walk from `start` to a tetrahedron whose closure contains `p`.
    fn locate(&self, p: Point3, start: u32, rng: &mut u32) -> u32 {
        let mut t = start;
        let mut from = NONE;
        'walk: loop {
            let c = self.corners(t);
            *rng ^= *rng << 13;
            *rng ^= *rng >> 17;
            *rng ^= *rng << 5;
            let s = (*rng & 3) as usize;
            for k in 0..4 {
                let i = (s + k) & 3;
                let nb = self.tets[t as usize].n[i];
                if nb == NONE || nb >> 2 == from {
                    continue;
                }
                let mut r = c;
                r[i] = p;
                if orient_fast(r[0], r[1], r[2], r[3]) < 0.0 {
                    from = t;
                    t = nb >> 2;
                    continue 'walk;
                }
            }
            return t;
        }
    }

    fn insert(&mut self, ip: u32, last: u32, sc: &mut Scratch) -> u32 {
        let p = self.points[ip as usize];
        let t0 = self.locate(p, last, &mut sc.rng);
        sc.stamp = sc.stamp.wrapping_add(2);
        if sc.stamp < 2 {
            sc.marks.iter_mut().for_each(|m| *m = 0);
            sc.stamp = 2;
        }
        let (conflict, outside) = (sc.stamp, sc.stamp + 1);
        sc.cavity.clear();
        sc.boundary.clear();
        sc.marks[t0 as usize] = conflict;
        sc.cavity.push(t0);
        // Breadth-first: the cavity list is its own queue.
        let mut next = 0;
        while next < sc.cavity.len() {
            let t = sc.cavity[next];
            next += 1;
            for i in 0..4 {
                let code = self.tets[t as usize].n[i];
                let is_boundary = if code == NONE {
                    true
                } else {
                    let u = code >> 2;
                    let m = sc.marks[u as usize];
                    if m == conflict {
                        false
                    } else if m == outside {
                        true
                    } else if in_sphere_sos(
                        self.corners(u),
                        || self.tets[u as usize].v.map(|v| self.orig[v as usize]),
                        p,
                        self.orig[ip as usize],
                    ) {
                        sc.marks[u as usize] = conflict;
                        sc.cavity.push(u);
                        false
                    } else {
                        sc.marks[u as usize] = outside;
                        true
                    }
                };
                if is_boundary {
                    let mut v = self.tets[t as usize].v;
                    v[i] = ip;
                    sc.boundary.push((v, i as u8, code));
                }
            }
        }
        // The star has more tetrahedra than the cavity (F = C + 2 for a cavity without inner
        // vertices, and more otherwise), so it overwrites the cavity's slots in place; only a
        // remainder, if any, goes to the free list.
        let reuse = sc.cavity.len().min(sc.boundary.len());
        for &t in &sc.cavity[reuse..] {
            self.tets[t as usize] = DEAD;
            sc.free.push(t);
        }
        let need = sc.boundary.len() * 4;
        if sc.table.len() < need {
            sc.table = vec![(EMPTY_KEY, 0); need.next_power_of_two()];
        }
        let mask = sc.table.len() - 1;
        let mut newest = NONE;
        for b in 0..sc.boundary.len() {
            let (v, i, code) = sc.boundary[b];
            let nt = if b < reuse {
                sc.cavity[b]
            } else if let Some(t) = sc.free.pop() {
                t
            } else {
                self.tets.push(DEAD);
                sc.marks.push(0);
                (self.tets.len() - 1) as u32
            };
            // Slots are below 4; the masks let the compiler drop the bounds checks.
            let i = i as usize & 3;
            let mut n = [NONE; 4];
            n[i] = code;
            sc.marks[nt as usize] = 0;
            if code != NONE {
                self.tets[(code >> 2) as usize].n[(code & 3) as usize] = nt * 4 + i as u32;
            }
            for &[j, ka, kb] in &STAR_FACES[i] {
                let (j, a, bb) = (j & 3, v[ka & 3], v[kb & 3]);
                let key = ((a.min(bb) as u64) << 32) | a.max(bb) as u64;
                let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as usize & mask;
                loop {
                    let (k, val) = sc.table[h];
                    if k == key {
                        n[j] = val;
                        self.tets[(val >> 2) as usize].n[(val & 3) as usize] = nt * 4 + j as u32;
                        sc.table[h].0 = EMPTY_KEY - 1;
                        break;
                    }
                    if k == EMPTY_KEY {
                        sc.table[h] = (key, nt * 4 + j as u32);
                        sc.touched.push(h);
                        break;
                    }
                    h = (h + 1) & mask;
                }
            }
            self.tets[nt as usize] = Tet { v, n };
            newest = nt;
        }
        for &h in &sc.touched {
            sc.table[h].0 = EMPTY_KEY;
        }
        sc.touched.clear();
        newest
    }
}

/// Point every exact duplicate at the lowest index with the same coordinates, so which twin
/// is kept does not depend on the insertion order.
fn mark_duplicates(points: &[Point3], dup: &mut [u32]) {
    // Sorting (hash, index) pairs keeps the comparisons in contiguous memory.
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let h =
                p[0].to_bits() ^ p[1].to_bits().rotate_left(21) ^ p[2].to_bits().rotate_left(42);
            (h, i as u32)
        })
        .collect();
    keyed.sort_unstable();
    let mut k = 0;
    while k < keyed.len() {
        let mut e = k + 1;
        while e < keyed.len() && keyed[e].0 == keyed[k].0 {
            e += 1;
        }
        // Within one hash run (almost always a single point) compare coordinates exactly; the
        // run is in increasing index order, so the lowest index is kept.
        for a in k..e {
            let ia = keyed[a].1 as usize;
            if dup[ia] != NONE {
                continue;
            }
            for b in a + 1..e {
                let ib = keyed[b].1 as usize;
                if dup[ib] == NONE && points[ib] == points[ia] {
                    dup[ib] = ia as u32;
                }
            }
        }
        k = e;
    }
}

/// Four vertices of a tetrahedron far around the bounding box of `points`, positively oriented.
fn super_vertices(points: &[Point3]) -> [Point3; 4] {
    let mut lo = [0.0f64; 3];
    let mut hi = [0.0f64; 3];
    if let Some(p) = points.first() {
        lo = *p;
        hi = *p;
    }
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    let ext = (0..3).map(|k| hi[k] - lo[k]).fold(1.0, f64::max);
    // Rounded to a power of two so the vertices are exact and the far corners of lattice input
    // stay representable without rounding.
    let r = (64.0 * ext).log2().ceil().exp2();
    let dirs = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let mut s = dirs.map(|d| [c[0] + r * d[0], c[1] + r * d[1], c[2] + r * d[2]]);
    if orient(s[0], s[1], s[2], s[3]) < 0.0 {
        s.swap(0, 1);
    }
    s
}
