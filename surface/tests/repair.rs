//! The α-shape's repair of degenerate lattice pieces (surface/src/repair.rs): clouds that give
//! the exact regularized α-shape a pinched edge or a zero-volume shell, checked before and after
//! with the crate's checker and with trimesh, against a whole-cloud brute-force twin of the
//! pinch rule, and block-parallel against single-block.

mod common;

use sph_surface::alpha3::{
    alpha_shape_3d_regularized, alpha_shape_3d_with_repair, boundary_facets, kept_tets,
};
use sph_surface::check::check_mesh;
use sph_surface::ply::{write_ply, PlyOptions};
use sph_surface::repair::REGION_MARGIN;
use sph_surface::{clouds, AlphaParams, Delaunay3, Mesh, Point3};
use std::collections::HashMap;

fn params(dx: f64, blocks: usize) -> AlphaParams {
    AlphaParams {
        alpha: 1.5,
        dx,
        blocks,
    }
}

/// A jittered lattice ball (radius 6 dx, jitter 0.3 dx, seed 5) whose α-shape (α = 1.5 dx) has
/// one edge shared by four boundary triangles: found by a search over seeds 0..150.
fn pinched_ball() -> Vec<Point3> {
    clouds::ball(6.0, 1.0, 0.3, 5, [0.0; 3])
}

/// trimesh's view of a mesh: (watertight, winding consistent, per body (faces, volume)).
struct Trimesh {
    watertight: bool,
    winding: bool,
    bodies: Vec<(usize, f64)>,
}

const TRIMESH: &str = r#"
import sys, trimesh
m = trimesh.load(sys.argv[1], process=False)
print(int(m.is_watertight), int(m.is_winding_consistent))
for b in m.split(only_watertight=False):
    print(len(b.faces), repr(float(b.volume)))
"#;

fn trimesh(mesh: &Mesh) -> Trimesh {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.ply");
    write_ply(&path, mesh, &PlyOptions::default()).unwrap();
    let out = common::run_python(TRIMESH, &[path.to_str().unwrap()]);
    let mut lines = out.lines();
    let flags: Vec<u8> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    let mut bodies: Vec<(usize, f64)> = lines
        .map(|l| {
            let (f, v) = l.split_once(' ').unwrap();
            (f.parse().unwrap(), v.parse().unwrap())
        })
        .collect();
    bodies.sort_by(|a, b| a.1.total_cmp(&b.1));
    Trimesh {
        watertight: flags[0] == 1,
        winding: flags[1] == 1,
        bodies,
    }
}

/// The repaired mesh as a user sees it: closed, edge- and vertex-manifold, oriented (our
/// checker and trimesh), every shell enclosing more than 0.01 dx³ (a body, or a cavity: negative).
fn assert_clean(mesh: &Mesh, what: &str) -> Trimesh {
    let r = check_mesh(mesh);
    assert!(r.is_valid_closed() && r.vertex_manifold(), "{what}: {r:?}");
    let t = trimesh(mesh);
    assert!(t.watertight && t.winding, "{what}: trimesh disagrees");
    assert_eq!(t.bodies.len(), r.components, "{what}");
    for b in &t.bodies {
        assert!(
            b.1.abs() > 0.01,
            "{what}: shell of {} faces, volume {}",
            b.0,
            b.1
        );
    }
    t
}

/// [`assert_clean`], and every shell is a body of positive volume (no cavities).
fn assert_clean_bodies(mesh: &Mesh, what: &str) -> Trimesh {
    let t = assert_clean(mesh, what);
    assert!(t.bodies.iter().all(|b| b.1 > 0.0), "{what}: a cavity");
    t
}

fn sorted(m: &Mesh) -> Vec<[u32; 3]> {
    m.canonical_facets()
}

fn nonmanifold(facets: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut count: HashMap<[u32; 2], usize> = HashMap::new();
    for t in facets {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    let mut e: Vec<[u32; 2]> = count.into_iter().filter(|c| c.1 > 2).map(|c| c.0).collect();
    e.sort_unstable();
    e
}

/// Brute-force twin of the pinch rule on the whole cloud's triangulation: after every round all
/// facets are re-derived from the kept flags; at each pinched edge the runs of kept tetrahedra
/// around it are found by a flood fill and all but the one of largest volume discarded.
fn twin_pinch_repair(points: &[Point3], alpha: f64) -> Vec<[u32; 3]> {
    let d = Delaunay3::new(points).unwrap();
    let mut kept = kept_tets(&d, alpha);
    loop {
        let mut facets: Vec<[u32; 3]> = boundary_facets(&d, &kept, |_| true)
            .into_iter()
            .map(sph_surface::mesh::canonical)
            .collect();
        facets.sort_unstable();
        let pinched = nonmanifold(&facets);
        if pinched.is_empty() {
            return facets;
        }
        for [a, b] in pinched {
            let has = |t: usize| d.tet(t).contains(&a) && d.tet(t).contains(&b);
            let mut seen = vec![false; d.num_slots()];
            let mut runs: Vec<(f64, Vec<usize>)> = Vec::new();
            for s in 0..d.num_slots() {
                if !kept[s] || seen[s] || !has(s) {
                    continue;
                }
                let (mut run, mut stack, mut vol) = (Vec::new(), vec![s], 0.0);
                seen[s] = true;
                while let Some(t) = stack.pop() {
                    let p = d.tet_points(t);
                    let e = |i: usize| [0, 1, 2].map(|k| p[i][k] - p[0][k]);
                    let (u, v, w) = (e(1), e(2), e(3));
                    vol += (u[0] * (v[1] * w[2] - v[2] * w[1])
                        - u[1] * (v[0] * w[2] - v[2] * w[0])
                        + u[2] * (v[0] * w[1] - v[1] * w[0]))
                        .abs();
                    run.push(t);
                    for i in 0..4 {
                        if let Some(n) = d.neighbor(t, i) {
                            if kept[n] && !seen[n] && has(n) {
                                seen[n] = true;
                                stack.push(n);
                            }
                        }
                    }
                }
                runs.push((vol, run));
            }
            runs.sort_by(|x, y| y.0.total_cmp(&x.0));
            for (_, run) in &runs[1..] {
                for &t in run {
                    kept[t] = false;
                }
            }
        }
    }
}

#[test]
fn pinched_edge_is_cut_like_the_whole_cloud_twin() {
    let pts = pinched_ball();
    let raw = alpha_shape_3d_regularized(&pts, &params(1.0, 1)).unwrap();
    let r = check_mesh(&raw);
    // Before: closed and oriented, but one edge in four triangles; trimesh calls it not
    // watertight.
    assert!(r.closed() && r.oriented(), "{r:?}");
    assert_eq!(r.nonmanifold_edges, 1, "{r:?}");
    assert!(!trimesh(&raw).watertight);
    let pinch = nonmanifold(&sorted(&raw))[0];

    let (fixed, rep) = alpha_shape_3d_with_repair(&pts, &params(1.0, 1)).unwrap();
    assert_eq!(
        (rep.pinched_edges, rep.removed_tets, rep.dropped_shells),
        (1, 1, 0),
        "{rep:?}"
    );
    let t = assert_clean_bodies(&fixed, "repaired ball");
    assert_eq!(t.bodies.len(), 1);
    assert_eq!(sorted(&fixed), twin_pinch_repair(&pts, 1.5));

    // The change is local (within the re-derived region) and α-sized.
    let m = [0, 1, 2].map(|k| 0.5 * (pts[pinch[0] as usize][k] + pts[pinch[1] as usize][k]));
    let (a, b) = (sorted(&raw), sorted(&fixed));
    let changed = a
        .iter()
        .filter(|f| b.binary_search(f).is_err())
        .chain(b.iter().filter(|f| a.binary_search(f).is_err()));
    for f in changed {
        for &v in f {
            let p = pts[v as usize];
            let dist = (0..3).map(|k| (p[k] - m[k]).powi(2)).sum::<f64>().sqrt();
            assert!(dist <= (REGION_MARGIN + 1.0) * 1.5, "facet {f:?} at {dist}");
        }
    }
    let dv = r.volume - check_mesh(&fixed).volume;
    assert!(dv > 0.0 && dv < 1.5f64.powi(3), "volume change {dv}");
}

#[test]
fn zero_volume_cavity_of_a_solver_drop_is_filled() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/crossflow-tiny-step3-liquid.txt"
    ))
    .unwrap();
    let pts: Vec<Point3> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    assert_eq!(pts.len(), 312);
    let raw = alpha_shape_3d_regularized(&pts, &params(0.1, 1)).unwrap();
    // Before: two drops and a 4-triangle shell enclosing nothing (a flat tetrahedron inside the
    // large drop, discarded for its ill-conditioned circumradius).
    let tr = trimesh(&raw);
    assert_eq!(tr.bodies.len(), 3);
    assert_eq!(tr.bodies[0].0, 4);
    assert!(tr.bodies[0].1.abs() < 1e-12, "{}", tr.bodies[0].1);

    let (fixed, rep) = alpha_shape_3d_with_repair(&pts, &params(0.1, 1)).unwrap();
    assert_eq!((rep.dropped_shells, rep.pinched_edges), (1, 0), "{rep:?}");
    let t = assert_clean_bodies(&fixed, "drops");
    assert_eq!(t.bodies.len(), 2);
    for k in 0..2 {
        assert!((t.bodies[k].1 - tr.bodies[k + 1].1).abs() < 1e-12);
    }
    // Exactly the cavity's four facets left.
    let (a, b) = (sorted(&raw), sorted(&fixed));
    assert_eq!(a.len(), b.len() + 4);
    assert!(b.iter().all(|f| a.binary_search(f).is_ok()));
}

#[test]
fn four_particle_droplet_is_kept_and_a_flat_one_dropped() {
    let mut pts = clouds::ball(4.0, 1.0, 0.1, 2, [0.0; 3]);
    // A droplet of four particles at the corners of a lattice cube: volume dx³/6.
    pts.extend([
        [20.0, 0.0, 0.0],
        [21.0, 0.0, 0.0],
        [20.0, 1.0, 0.0],
        [20.0, 0.0, 1.0],
    ]);
    // Four particles of a lattice square, one lifted by 10⁻³ dx: circumradius 0.71 dx ≤ α,
    // volume 1.7·10⁻⁴ dx³.
    pts.extend([
        [0.0, 20.0, 0.0],
        [1.0, 20.0, 0.0],
        [0.0, 21.0, 0.0],
        [1.0, 21.0, 1e-3],
    ]);
    let raw = check_mesh(&alpha_shape_3d_regularized(&pts, &params(1.0, 1)).unwrap());
    assert_eq!(raw.components, 3, "{raw:?}");
    let (fixed, rep) = alpha_shape_3d_with_repair(&pts, &params(1.0, 1)).unwrap();
    assert_eq!(rep.dropped_shells, 1, "{rep:?}");
    let t = assert_clean_bodies(&fixed, "ball and droplets");
    assert_eq!(t.bodies.len(), 2);
    assert_eq!(t.bodies[0].0, 4);
    assert!(
        (t.bodies[0].1 - 1.0 / 6.0).abs() < 1e-12,
        "{}",
        t.bodies[0].1
    );
    // The threshold scales with dx³: the same cloud at dx = 0.01 gives the same shells.
    let small: Vec<Point3> = pts.iter().map(|p| p.map(|c| c * 0.01)).collect();
    let (f2, rep2) = alpha_shape_3d_with_repair(&small, &params(0.01, 1)).unwrap();
    assert_eq!(rep2, rep);
    assert_eq!(sorted(&f2), sorted(&fixed));
}

#[test]
fn block_parallel_repair_equals_single_block() {
    let mut pts = pinched_ball();
    pts.extend(clouds::ball(6.0, 1.0, 0.3, 11, [16.0, 0.0, 0.0]));
    let raw1 = alpha_shape_3d_regularized(&pts, &params(1.0, 1)).unwrap();
    assert!(check_mesh(&raw1).nonmanifold_edges >= 1);
    let (single, rep) = alpha_shape_3d_with_repair(&pts, &params(1.0, 1)).unwrap();
    assert!(rep.pinched_edges >= 1, "{rep:?}");
    assert_clean_bodies(&single, "two balls");
    for blocks in [2, 3] {
        let raw = alpha_shape_3d_regularized(&pts, &params(1.0, blocks)).unwrap();
        assert_eq!(
            sorted(&raw),
            sorted(&raw1),
            "{blocks} blocks, before repair"
        );
        let (multi, rep_b) = alpha_shape_3d_with_repair(&pts, &params(1.0, blocks)).unwrap();
        assert_eq!(rep_b, rep);
        assert_eq!(sorted(&multi), sorted(&single), "{blocks} blocks");
    }
}

#[test]
fn dense_pinched_edges_and_vertices_of_a_riddled_shape_are_all_resolved() {
    // α = 1 dx on a lattice jittered by 0.45 dx barely exceeds the cells' circumradii: the
    // α-shape of this ligament is riddled with cavities (44), pinched along 84 edges and, once
    // those are cut, at dozens of particles.
    let pts = clouds::cylinder(6.0, 12.0, 1.0, 0.45, 3);
    let p = |blocks| AlphaParams {
        alpha: 1.0,
        dx: 1.0,
        blocks,
    };
    let raw = check_mesh(&alpha_shape_3d_regularized(&pts, &p(1)).unwrap());
    assert!(
        raw.nonmanifold_edges > 20 && raw.nonmanifold_vertices > 20,
        "{raw:?}"
    );
    let (fixed, rep) = alpha_shape_3d_with_repair(&pts, &p(1)).unwrap();
    assert_eq!(rep.remaining, 0, "{rep:?}");
    assert!(rep.pinched_edges > 0 && rep.pinched_vertices > 0, "{rep:?}");
    let t = assert_clean(&fixed, "riddled cylinder");
    assert!(t.bodies.iter().any(|b| b.1 > 1000.0), "the ligament stays");
    let vol = check_mesh(&fixed).volume;
    // Only tetrahedra are discarded; the gas pinches between the cavities cost ≈ 13 %.
    assert!(
        vol < raw.volume && vol > 0.8 * raw.volume,
        "{vol} vs {}",
        raw.volume
    );
    let (multi, rep_b) = alpha_shape_3d_with_repair(&pts, &p(3)).unwrap();
    assert_eq!(rep_b, rep);
    assert_eq!(sorted(&multi), sorted(&fixed));
}
