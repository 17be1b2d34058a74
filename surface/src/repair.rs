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
//!    liquid added). Removing them can expose a new pinched edge, so this repeats, at most
//!    [`MAX_ROUNDS`] times ([`Repair::remaining_nonmanifold`] reports any left).
//! 2. **Small shells.** Every shell (component through shared edges) enclosing less than
//!    [`MIN_SHELL_VOLUME`] `dx³` in absolute value is dropped: a flat body is discarded, a flat
//!    cavity filled. The threshold is 1 % of the volume a particle stands for: a flat tetrahedron
//!    of lattice points encloses ≈ 10⁻²⁰ dx³, while the smallest α-shape body a real droplet gives,
//!    four particles at the corners of a lattice cube (a tetrahedron of volume dx³/6 ≈ 0.17 dx³),
//!    is 17 times above it and is exported. A one-, two- or three-particle droplet has no
//!    tetrahedron at all and so no mesh; the droplet analysis counts particles, not meshes, and
//!    still counts those.
//!
//! Locality and blocks. Rule 2 is a function of the facet set. Rule 1 rebuilds the
//! triangulation of the particles within [`SITE_RADIUS`] α of the pinched edge's midpoint (in
//! global index order, so the symbolic perturbation agrees with the whole cloud): there a kept
//! tetrahedron whose circumcentre lies within (`SITE_RADIUS` − 1) α of the midpoint is exactly a
//! kept tetrahedron of the whole cloud (its sphere of radius ≤ α holds only local particles),
//! and across faces of those within (`SITE_RADIUS` − 3) α the neighbours are exact too. The
//! run tetrahedra have circumcentres within 2 α of the midpoint, their kept neighbours within
//! 4 α ([`REGION_RADIUS`]); the facets of the kept tetrahedra there are re-derived before and
//! after the removal and swapped in the mesh. Sites of one round are at least 2·`REGION_RADIUS`
//! α apart, so their changes are independent. Both the single-block and the block-parallel
//! construction hand the same facets to the same repair, so they stay equal facet for facet.

use crate::alpha3::{boundary_facets, kept_tets};
use crate::delaunay3::Delaunay3;
use crate::mesh::canonical;
use crate::real::{cross, dot, norm2, sub, Point3, Real};
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::HashSet;

/// Shells enclosing less than this many `dx³` (in absolute value) are dropped.
pub const MIN_SHELL_VOLUME: Real = 0.01;
/// Radius (in α) of the local triangulation around a pinched edge.
pub const SITE_RADIUS: Real = 8.0;
/// Radius (in α) around a pinched edge whose kept tetrahedra's facets are re-derived.
pub const REGION_RADIUS: Real = 4.0;
/// Rounds of pinched-edge removal.
pub const MAX_ROUNDS: usize = 16;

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
        let sites = independent_sites(points, &pinched, 2.0 * REGION_RADIUS * alpha_abs);
        let fixes: Vec<SiteFix> = sites
            .par_iter()
            .map(|&(m, e)| fix_site(points, alpha_abs, m, e, &removed))
            .collect::<Result<_>>()?;
        let mut gone = HashSet::new();
        let mut added = Vec::new();
        for f in fixes {
            rep.pinched_edges += usize::from(!f.removed.is_empty());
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

/// Greedy choice (in edge order) of pinched edges whose midpoints are more than `sep` apart.
fn independent_sites(points: &[Point3], edges: &[[u32; 2]], sep: Real) -> Vec<(Point3, [u32; 2])> {
    let mut out: Vec<(Point3, [u32; 2])> = Vec::new();
    for &e in edges {
        let m = midpoint(points, e);
        if out.iter().all(|s| norm2(sub(s.0, m)) > sep * sep) {
            out.push((m, e));
        }
    }
    out
}

/// The change of one site: facets leaving and entering the mesh, tetrahedra discarded.
struct SiteFix {
    gone: Vec<[u32; 3]>,
    added: Vec<[u32; 3]>,
    removed: Vec<[u32; 4]>,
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

/// Resolve the pinched edge `e` (midpoint `m`) in a local triangulation.
fn fix_site(
    points: &[Point3],
    alpha_abs: Real,
    m: Point3,
    e: [u32; 2],
    removed: &HashSet<[u32; 4]>,
) -> Result<SiteFix> {
    let none = SiteFix {
        gone: Vec::new(),
        added: Vec::new(),
        removed: Vec::new(),
    };
    let r = SITE_RADIUS * alpha_abs;
    let global: Vec<u32> = (0..points.len() as u32)
        .filter(|&i| norm2(sub(points[i as usize], m)) <= r * r)
        .collect();
    let local: Vec<Point3> = global.iter().map(|&i| points[i as usize]).collect();
    let d = match Delaunay3::new(&local) {
        Ok(d) => d,
        Err(Error::TooFewPoints { .. }) => return Ok(none),
        Err(err) => return Err(err),
    };
    let key = |t: usize| {
        let mut q = d.tet(t).map(|v| global[v as usize]);
        q.sort_unstable();
        q
    };
    let mut kept = kept_tets(&d, alpha_abs);
    if !removed.is_empty() {
        for (t, k) in kept.iter_mut().enumerate() {
            if *k && removed.contains(&key(t)) {
                *k = false;
            }
        }
    }
    let (Ok(la), Ok(lb)) = (global.binary_search(&e[0]), global.binary_search(&e[1])) else {
        return Ok(none);
    };
    let (la, lb) = (la as u32, lb as u32);
    let star: Vec<usize> = (0..d.num_slots())
        .filter(|&t| kept[t] && d.tet(t).contains(&la) && d.tet(t).contains(&lb))
        .collect();
    let mut parent: Vec<u32> = (0..star.len() as u32).collect();
    for (s, &t) in star.iter().enumerate() {
        let v = d.tet(t);
        for i in 0..4 {
            if v[i] == la || v[i] == lb {
                continue;
            }
            if let Some(Ok(s2)) = d.neighbor(t, i).map(|u| star.binary_search(&u)) {
                let (x, y) = (find(&mut parent, s as u32), find(&mut parent, s2 as u32));
                parent[x as usize] = y;
            }
        }
    }
    // Per run root: (volume, smallest tetrahedron key) — the tie-break keeps the choice total.
    let mut runs: Vec<(u32, Real, [u32; 4])> = Vec::new();
    for (s, &t) in star.iter().enumerate() {
        let root = find(&mut parent, s as u32);
        let (v, k) = (volume6(&d, t), key(t));
        match runs.iter_mut().find(|r| r.0 == root) {
            Some(r) => {
                r.1 += v;
                r.2 = r.2.min(k);
            }
            None => runs.push((root, v, k)),
        }
    }
    if runs.len() < 2 {
        return Ok(none);
    }
    let best = runs
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.2.cmp(&a.2)))
        .map(|r| r.0)
        .unwrap_or(0);
    let q2 = (REGION_RADIUS * alpha_abs).powi(2);
    let region = |c: Point3| norm2(sub(c, m)) <= q2;
    let to_global = |f: Vec<[u32; 3]>| -> Vec<[u32; 3]> {
        let mut f: Vec<[u32; 3]> = f
            .into_iter()
            .map(|t| canonical(t.map(|v| global[v as usize])))
            .collect();
        f.sort_unstable();
        f
    };
    let before = to_global(boundary_facets(&d, &kept, region));
    let mut cut = Vec::new();
    for (s, &t) in star.iter().enumerate() {
        if find(&mut parent, s as u32) != best {
            kept[t] = false;
            cut.push(key(t));
        }
    }
    let after = to_global(boundary_facets(&d, &kept, region));
    Ok(SiteFix {
        gone: before
            .iter()
            .filter(|f| after.binary_search(f).is_err())
            .copied()
            .collect(),
        added: after
            .iter()
            .filter(|f| before.binary_search(f).is_err())
            .copied()
            .collect(),
        removed: cut,
    })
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
