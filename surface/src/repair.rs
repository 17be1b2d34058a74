//! Manifold repair of the 3D α-shape: the exported mesh is a set of closed, edge-manifold,
//! outward shells of positive volume, as MeshLab and trimesh expect.
//!
//! Why. The regularized α-shape ([`crate::alpha3`]) is exact, but on lattice clouds (SPH
//! particles start on one) it has two kinds of degenerate pieces:
//! - **zero-volume shells**: four nearly coplanar, nearly co-circular particles (a lattice
//!   square) form a flat tetrahedron whose circumradius is ill-conditioned: a displacement of
//!   10⁻³ dx moves it anywhere between the square's 0.71 dx and infinity. A discarded flat
//!   tetrahedron inside the liquid leaves a 4-triangle cavity of volume ≈ 0 (seen from step 3 of
//!   the end-to-end case, a drop at rest); a kept one standing alone is a 4-triangle body of
//!   volume ≈ 0;
//! - **pinched edges**: a kept tetrahedron hanging on a body by one face (circumradius just
//!   below α) that touches the body again along an edge: that edge is shared by four boundary
//!   triangles (1 edge in the 10⁶-particle benchmark cloud).
//!
//! The rules, applied in this order:
//! 1. **Pinched edges.** Around an edge used by more than two boundary triangles, the kept
//!    tetrahedra incident to the edge fall into two or more *runs* (chains of kept tetrahedra
//!    joined through faces containing the edge). The run of largest volume stays; the kept
//!    tetrahedra of the other runs at that edge are discarded (a fin of α-size is cut off, never
//!    liquid added). Removing them can expose a new pinched edge nearby, so this repeats until
//!    none is left, at most [`MAX_ROUNDS`] rounds ([`Repair::remaining_nonmanifold`] reports
//!    any left; none in the benchmark clouds or tests).
//! 2. **Small shells.** Every shell (component through shared edges) enclosing less than
//!    [`MIN_SHELL_VOLUME`] `dx³` in absolute value is dropped: a flat body is discarded, a flat
//!    cavity filled. The threshold is 1 % of the volume a particle stands for: a flat tetrahedron
//!    of lattice points encloses ≈ 10⁻²⁰ dx³, while the smallest α-shape body a real droplet gives,
//!    four particles at the corners of a lattice cube (a tetrahedron of volume dx³/6 ≈ 0.17 dx³),
//!    is 17 times above it and is exported. A one-, two- or three-particle droplet has no
//!    tetrahedron at all and so no mesh; the droplet analysis counts particles, not meshes, and
//!    still counts those.
//!
//! Locality and blocks. Rule 2 is a function of the facet set. Rule 1 works on *sites*: the
//! pinched edges' midpoints, grouped into boxes more than [`SITE_GAP`] α apart. A site
//! triangulates the particles within [`SITE_MARGIN`] = 8 α of its box (in global index order,
//! so the symbolic perturbation agrees with the whole cloud). There a tetrahedron with
//! circumradius ≤ α and circumcentre within 7 α of the box is exactly a kept tetrahedron of the
//! whole cloud (its sphere holds only local particles), and the kept neighbours of those within
//! 5 α are exact too. A pinched edge with its midpoint in the box has its runs within 2 α of the
//! box and their neighbours within 4 α, so the facets of the kept tetrahedra within
//! [`REGION_MARGIN`] = 5 α are re-derived before and after the site's passes and swapped in the
//! mesh; sites 10 α apart neither read nor change each other's tetrahedra. Both the single-block
//! and the block-parallel construction hand the same facets to the same repair, so they stay
//! equal facet for facet; a test checks the repair against a twin that applies rule 1 to the
//! whole cloud's triangulation.

use crate::alpha3::{boundary_facets, kept_tets};
use crate::delaunay3::Delaunay3;
use crate::mesh::canonical;
use crate::real::{cross, dot, norm2, sub, Point3, Real};
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::HashSet;

/// Shells enclosing less than this many `dx³` (in absolute value) are dropped.
pub const MIN_SHELL_VOLUME: Real = 0.01;
/// Margin (in α) of the local triangulation around a site's box.
pub const SITE_MARGIN: Real = 8.0;
/// Margin (in α) around a site's box within which kept tetrahedra's facets are re-derived.
pub const REGION_MARGIN: Real = 5.0;
/// Sites whose boxes are closer than this (in α) are merged into one.
pub const SITE_GAP: Real = 10.0;
/// Rounds of site repair over the whole mesh.
pub const MAX_ROUNDS: usize = 8;
/// Passes over one site's pinched edges within its local triangulation.
const MAX_PASSES: usize = 64;

/// What the repair changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Repair {
    /// Pinched (non-manifold) edges resolved.
    pub pinched_edges: usize,
    /// Kept tetrahedra discarded at pinched edges.
    pub removed_tets: usize,
    /// Shells dropped for enclosing less than [`MIN_SHELL_VOLUME`] dx³.
    pub dropped_shells: usize,
    /// Non-manifold edges still present after [`MAX_ROUNDS`] rounds (0 unless pathological).
    pub remaining_nonmanifold: usize,
}

/// Repair `facets` (canonical, sorted, over indices of `points`; kept canonical and sorted).
pub fn repair(
    points: &[Point3],
    alpha_abs: Real,
    dx: Real,
    facets: &mut Vec<[u32; 3]>,
) -> Result<Repair> {
    let mut rep = Repair::default();
    let mut removed: HashSet<[u32; 4]> = HashSet::new();
    let mut pinched = nonmanifold_edges(facets);
    for _ in 0..MAX_ROUNDS {
        if pinched.is_empty() {
            break;
        }
        let sites = site_boxes(points, &pinched, SITE_GAP * alpha_abs);
        let fixes: Vec<SiteFix> = sites
            .par_iter()
            .map(|b| fix_site(points, alpha_abs, b, &removed))
            .collect::<Result<_>>()?;
        let mut gone = HashSet::new();
        let mut added = Vec::new();
        for f in fixes {
            rep.pinched_edges += f.edges;
            rep.removed_tets += f.removed.len();
            removed.extend(f.removed);
            gone.extend(f.gone);
            added.extend(f.added);
        }
        if gone.is_empty() && added.is_empty() {
            break;
        }
        facets.retain(|f| !gone.contains(f));
        facets.extend(added);
        facets.par_sort_unstable();
        facets.dedup();
        pinched = nonmanifold_edges(facets);
    }
    rep.remaining_nonmanifold = pinched.len();
    rep.dropped_shells = drop_small_shells(points, facets, MIN_SHELL_VOLUME * dx * dx * dx);
    Ok(rep)
}

/// Undirected edges (smaller index first) used by more than two facets, sorted.
pub fn nonmanifold_edges(facets: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut e = facet_edges(facets);
    e.par_sort_unstable();
    e.chunk_by(|a, b| a.0 == b.0)
        .filter(|c| c.len() > 2)
        .map(|c| c[0].0)
        .collect()
}

/// Every facet edge as (undirected edge, facet index).
fn facet_edges(facets: &[[u32; 3]]) -> Vec<([u32; 2], u32)> {
    facets
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, t)| {
            (0..3).map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                ([a.min(b), a.max(b)], i as u32)
            })
        })
        .collect()
}

fn midpoint(points: &[Point3], e: [u32; 2]) -> Point3 {
    let (a, b) = (points[e[0] as usize], points[e[1] as usize]);
    [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]))
}

/// An axis-aligned box: a site's core, holding the midpoints of the pinched edges it repairs.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Box3 {
    lo: Point3,
    hi: Point3,
}

impl Box3 {
    /// Euclidean distance of `p` to the box (0 inside); 1-Lipschitz in `p`, which the
    /// exactness margins rely on.
    fn dist(&self, p: Point3) -> Real {
        let d = [0, 1, 2].map(|k| (self.lo[k] - p[k]).max(p[k] - self.hi[k]).max(0.0));
        norm2(d).sqrt()
    }
    fn contains(&self, p: Point3) -> bool {
        (0..3).all(|k| self.lo[k] <= p[k] && p[k] <= self.hi[k])
    }
    fn gap(&self, o: &Box3) -> Real {
        let d = [0, 1, 2].map(|k| (o.lo[k] - self.hi[k]).max(self.lo[k] - o.hi[k]).max(0.0));
        norm2(d).sqrt()
    }
    fn merge(&mut self, o: &Box3) {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(o.lo[k]);
            self.hi[k] = self.hi[k].max(o.hi[k]);
        }
    }
}

/// Boxes of the pinched edges' midpoints, merged until every two are more than `gap` apart
/// (then no site's change reaches another's re-derived region).
fn site_boxes(points: &[Point3], edges: &[[u32; 2]], gap: Real) -> Vec<Box3> {
    let mut boxes: Vec<Box3> = Vec::new();
    for &e in edges {
        let m = midpoint(points, e);
        let mut b = Box3 { lo: m, hi: m };
        // Absorb every box within reach, repeatedly: a grown box may reach boxes it did not.
        loop {
            let before = boxes.len();
            boxes.retain(|o| {
                let near = b.gap(o) <= gap;
                if near {
                    b.merge(o);
                }
                !near
            });
            if boxes.len() == before {
                break;
            }
        }
        boxes.push(b);
    }
    boxes
}

/// The change of one site: facets leaving and entering the mesh, tetrahedra discarded, edges
/// resolved.
struct SiteFix {
    gone: Vec<[u32; 3]>,
    added: Vec<[u32; 3]>,
    removed: Vec<[u32; 4]>,
    edges: usize,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let g = parent[parent[x as usize] as usize];
        parent[x as usize] = g;
        x = g;
    }
    x
}

/// Six times the volume of tetrahedron `t` from its corners in index order (deterministic).
fn volume6(d: &Delaunay3, t: usize) -> Real {
    let v = d.tet(t);
    let p = d.tet_points(t);
    let mut k = [0usize, 1, 2, 3];
    k.sort_unstable_by_key(|&i| v[i]);
    let [a, b, c, e] = k.map(|i| p[i]);
    dot(sub(b, a), cross(sub(c, a), sub(e, a))).abs()
}

/// A site's local triangulation with the kept flags as repaired so far.
struct Local {
    d: Delaunay3,
    /// Global index of each local point (increasing).
    global: Vec<u32>,
    kept: Vec<bool>,
    /// Live finite tetrahedra of each local vertex (CSR).
    start: Vec<u32>,
    incident: Vec<u32>,
}

impl Local {
    fn key(&self, t: usize) -> [u32; 4] {
        let mut q = self.d.tet(t).map(|v| self.global[v as usize]);
        q.sort_unstable();
        q
    }

    /// Keep only the run of largest volume among the kept tetrahedra around local edge
    /// `(a, b)`; returns the global keys of the tetrahedra discarded.
    fn cut_edge(&mut self, a: u32, b: u32) -> Vec<[u32; 4]> {
        let (s, e) = (self.start[a as usize], self.start[a as usize + 1]);
        let star: Vec<usize> = self.incident[s as usize..e as usize]
            .iter()
            .map(|&t| t as usize)
            .filter(|&t| self.kept[t] && self.d.tet(t).contains(&b))
            .collect();
        let mut parent: Vec<u32> = (0..star.len() as u32).collect();
        for (i, &t) in star.iter().enumerate() {
            let v = self.d.tet(t);
            for k in 0..4 {
                if v[k] == a || v[k] == b {
                    continue;
                }
                if let Some(Ok(j)) = self.d.neighbor(t, k).map(|u| star.binary_search(&u)) {
                    let (x, y) = (find(&mut parent, i as u32), find(&mut parent, j as u32));
                    parent[x as usize] = y;
                }
            }
        }
        // Per run root: (volume, smallest tetrahedron key); the key breaks ties.
        let mut runs: Vec<(u32, Real, [u32; 4])> = Vec::new();
        for (i, &t) in star.iter().enumerate() {
            let root = find(&mut parent, i as u32);
            let (v, k) = (volume6(&self.d, t), self.key(t));
            match runs.iter_mut().find(|r| r.0 == root) {
                Some(r) => {
                    r.1 += v;
                    r.2 = r.2.min(k);
                }
                None => runs.push((root, v, k)),
            }
        }
        if runs.len() < 2 {
            return Vec::new();
        }
        let best = runs
            .iter()
            .max_by(|x, y| x.1.total_cmp(&y.1).then(y.2.cmp(&x.2)))
            .map_or(0, |r| r.0);
        let mut cut = Vec::new();
        for (i, &t) in star.iter().enumerate() {
            if find(&mut parent, i as u32) != best {
                self.kept[t] = false;
                cut.push(self.key(t));
            }
        }
        cut
    }
}

/// Repair the pinched edges whose midpoints lie in `core`, in a triangulation of the points
/// within [`SITE_MARGIN`] α of it, pass after pass until none is left there.
fn fix_site(
    points: &[Point3],
    alpha_abs: Real,
    core: &Box3,
    removed: &HashSet<[u32; 4]>,
) -> Result<SiteFix> {
    let mut fix = SiteFix {
        gone: Vec::new(),
        added: Vec::new(),
        removed: Vec::new(),
        edges: 0,
    };
    let reach = SITE_MARGIN * alpha_abs;
    let global: Vec<u32> = (0..points.len() as u32)
        .into_par_iter()
        .with_min_len(8192)
        .filter(|&i| core.dist(points[i as usize]) <= reach)
        .collect();
    let local: Vec<Point3> = global.iter().map(|&i| points[i as usize]).collect();
    let d = match Delaunay3::new(&local) {
        Ok(d) => d,
        Err(Error::TooFewPoints { .. }) => return Ok(fix),
        Err(err) => return Err(err),
    };
    let kept = kept_tets(&d, alpha_abs);
    let mut start = vec![0u32; local.len() + 1];
    for t in 0..d.num_slots() {
        if d.is_live(t) && d.is_finite(t) {
            for v in d.tet(t) {
                start[v as usize + 1] += 1;
            }
        }
    }
    for i in 0..local.len() {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut incident = vec![0u32; start[local.len()] as usize];
    for t in 0..d.num_slots() {
        if d.is_live(t) && d.is_finite(t) {
            for v in d.tet(t) {
                incident[fill[v as usize] as usize] = t as u32;
                fill[v as usize] += 1;
            }
        }
    }
    let mut l = Local {
        d,
        global,
        kept,
        start,
        incident,
    };
    if !removed.is_empty() {
        for t in 0..l.d.num_slots() {
            if l.kept[t] && removed.contains(&l.key(t)) {
                l.kept[t] = false;
            }
        }
    }
    let region = REGION_MARGIN * alpha_abs;
    let facets = |l: &Local| -> Vec<[u32; 3]> {
        let mut f: Vec<[u32; 3]> = boundary_facets(&l.d, &l.kept, |c| core.dist(c) <= region)
            .into_iter()
            .map(|t| canonical(t.map(|v| l.global[v as usize])))
            .collect();
        f.sort_unstable();
        f
    };
    let before = facets(&l);
    let mut current = before.clone();
    for _ in 0..MAX_PASSES {
        let pinched: Vec<[u32; 2]> = nonmanifold_edges(&current)
            .into_iter()
            .filter(|&e| core.contains(midpoint(points, e)))
            .collect();
        let mut changed = false;
        for [a, b] in pinched {
            let (Ok(la), Ok(lb)) = (l.global.binary_search(&a), l.global.binary_search(&b)) else {
                continue;
            };
            let cut = l.cut_edge(la as u32, lb as u32);
            if !cut.is_empty() {
                fix.edges += 1;
                changed = true;
                fix.removed.extend(cut);
            }
        }
        if !changed {
            break;
        }
        current = facets(&l);
    }
    fix.gone = before
        .iter()
        .filter(|f| current.binary_search(f).is_err())
        .copied()
        .collect();
    fix.added = current
        .iter()
        .filter(|f| before.binary_search(f).is_err())
        .copied()
        .collect();
    Ok(fix)
}

/// Drop the shells (components through shared edges) enclosing less than `min_volume` in
/// absolute value; returns how many. Volumes are summed in facet order, relative to a vertex of
/// the shell (no cancellation against the origin).
fn drop_small_shells(points: &[Point3], facets: &mut Vec<[u32; 3]>, min_volume: Real) -> usize {
    let mut e = facet_edges(facets);
    e.par_sort_unstable();
    let mut parent: Vec<u32> = (0..facets.len() as u32).collect();
    for c in e.chunk_by(|a, b| a.0 == b.0) {
        for w in c.windows(2) {
            let (x, y) = (find(&mut parent, w[0].1), find(&mut parent, w[1].1));
            parent[x as usize] = y;
        }
    }
    let roots: Vec<u32> = (0..facets.len() as u32)
        .map(|i| find(&mut parent, i))
        .collect();
    let mut volume = vec![0.0; facets.len()];
    for (f, &r) in facets.iter().zip(&roots) {
        let o = points[facets[r as usize][0] as usize];
        let [a, b, c] = f.map(|v| sub(points[v as usize], o));
        volume[r as usize] += dot(a, cross(b, c)) / 6.0;
    }
    let dropped = (0..facets.len())
        .filter(|&i| roots[i] == i as u32 && volume[i].abs() < min_volume)
        .count();
    if dropped > 0 {
        let mut i = 0;
        facets.retain(|_| {
            let keep = volume[roots[i] as usize].abs() >= min_volume;
            i += 1;
            keep
        });
    }
    dropped
}
