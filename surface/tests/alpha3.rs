//! 3D α-shape against the CGAL oracle (GUDHI) and analytic shapes.

mod common;

use sph_surface::alpha3::alpha_shape_3d_regularized;
use sph_surface::check::check_mesh;
use sph_surface::clouds;
use sph_surface::{alpha_shape_3d, AlphaParams, Point3};
use std::io::Write;

fn params(alpha: f64, blocks: usize) -> AlphaParams {
    AlphaParams {
        alpha,
        dx: 1.0,
        blocks,
    }
}

/// GUDHI's regularized α-shape: triangles that are faces of exactly one tetrahedron with
/// filtration ≤ α², as sorted vertex triples.
const GUDHI: &str = r#"
import sys, collections
import numpy as np, gudhi
pts = np.loadtxt(sys.argv[1])
a2 = float(sys.argv[2])
st = gudhi.AlphaComplex(points=pts, precision='exact').create_simplex_tree()
count = collections.Counter()
for s, f in st.get_skeleton(3):
    if len(s) == 4 and f <= a2:
        s = sorted(s)
        for k in range(4):
            count[tuple(s[:k] + s[k+1:])] += 1
for t, c in sorted(count.items()):
    if c == 1:
        print(*t)
"#;

fn gudhi_facets(points: &[Point3], alpha: f64) -> Vec<[u32; 3]> {
    let mut f = tempfile::NamedTempFile::new().unwrap();
    for p in points {
        writeln!(f, "{:.17e} {:.17e} {:.17e}", p[0], p[1], p[2]).unwrap();
    }
    f.flush().unwrap();
    let path = f.path().to_str().unwrap().to_string();
    let out = common::run_python(GUDHI, &[&path, &format!("{:.17e}", alpha * alpha)]);
    out.lines()
        .map(|l| {
            let v: Vec<u32> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn sorted_triples(m: &sph_surface::Mesh) -> Vec<[u32; 3]> {
    let mut f: Vec<[u32; 3]> = m
        .canonical_facets()
        .into_iter()
        .map(|mut t| {
            t.sort_unstable();
            t
        })
        .collect();
    f.sort_unstable();
    f
}

#[test]
fn equals_gudhi_facet_for_facet_on_jittered_clouds() {
    for (seed, alpha, jitter) in [(1u64, 1.0, 0.3), (2, 1.3, 0.45), (3, 2.0, 0.3)] {
        let mut pts = clouds::ball(6.0, 1.0, jitter, seed, [0.0; 3]);
        pts.extend(clouds::ball(3.0, 1.0, jitter, seed + 10, [10.0, 0.0, 0.0]));
        let mesh = alpha_shape_3d_regularized(&pts, &params(alpha, 1)).unwrap();
        let ours = sorted_triples(&mesh);
        let oracle = gudhi_facets(&pts, alpha);
        assert!(!oracle.is_empty());
        assert_eq!(ours.len(), oracle.len(), "seed {seed}: facet counts differ");
        assert_eq!(ours, oracle, "seed {seed}: facets differ");
        let r = check_mesh(&mesh);
        assert!(r.oriented() && r.volume > 0.0, "seed {seed}: {r:?}");
    }
}

#[test]
fn lattice_ball_encloses_the_expected_volume() {
    let dx = 1.0;
    let pts = clouds::ball(20.0, dx, 0.1, 7, [0.0; 3]);
    let n = pts.len() as f64;
    let r_eff = (3.0 * n * dx.powi(3) / (4.0 * std::f64::consts::PI)).cbrt();
    let expected = 4.0 / 3.0 * std::f64::consts::PI * (r_eff - dx / 2.0).powi(3);
    let mesh = alpha_shape_3d(&pts, &params(1.5, 1)).unwrap();
    let r = check_mesh(&mesh);
    assert!(r.is_valid_closed(), "{r:?}");
    assert_eq!(r.components, 1, "{r:?}");
    assert_eq!(r.genus(), 0, "{r:?}");
    let err = (r.volume - expected).abs() / expected;
    eprintln!(
        "ball: N={n}, V={}, expected {expected}, rel err {err}",
        r.volume
    );
    assert!(err < 0.03, "volume {} vs {expected}: {err}", r.volume);
    // Every vertex is a particle: the outermost ones, within a spacing of the lattice sphere.
    for &p in &mesh.vertices {
        let rho = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!(
            rho > 20.0 - 2.0 && rho <= 20.0 + 0.2,
            "vertex at radius {rho}"
        );
    }
}

#[test]
fn perfect_lattice_ball_is_closed_too() {
    let pts = clouds::ball(8.0, 1.0, 0.0, 0, [0.0; 3]);
    let mesh = alpha_shape_3d(&pts, &params(1.2, 1)).unwrap();
    let r = check_mesh(&mesh);
    assert!(
        r.is_valid_closed() && r.components == 1 && r.genus() == 0,
        "{r:?}"
    );
}

#[test]
fn two_balls_give_two_components_and_a_torus_genus_one() {
    let mut pts = clouds::ball(5.0, 1.0, 0.15, 3, [0.0; 3]);
    pts.extend(clouds::ball(4.0, 1.0, 0.15, 4, [14.0, 0.0, 0.0]));
    let r = check_mesh(&alpha_shape_3d(&pts, &params(1.5, 1)).unwrap());
    assert!(
        r.is_valid_closed() && r.components == 2 && r.genus() == 0,
        "{r:?}"
    );

    let pts = clouds::torus(10.0, 4.0, 1.0, 0.15, 5);
    let r = check_mesh(&alpha_shape_3d(&pts, &params(1.5, 1)).unwrap());
    assert!(r.is_valid_closed() && r.components == 1, "{r:?}");
    assert_eq!(r.genus(), 1, "{r:?}");
}

#[test]
fn block_parallel_equals_single_block() {
    let mut pts = clouds::cylinder(5.0, 30.0, 1.0, 0.2, 8);
    pts.extend(clouds::ball(4.0, 1.0, 0.0, 0, [0.0, 12.0, 0.0]));
    for alpha in [1.2, 2.5] {
        let single = alpha_shape_3d(&pts, &params(alpha, 1)).unwrap();
        for blocks in [2, 5] {
            let multi = alpha_shape_3d(&pts, &params(alpha, blocks)).unwrap();
            assert_eq!(
                single.canonical_facets(),
                multi.canonical_facets(),
                "alpha {alpha}, {blocks} blocks"
            );
        }
    }
}

#[test]
fn bad_input_gives_errors() {
    let pts = clouds::ball(3.0, 1.0, 0.1, 1, [0.0; 3]);
    for a in [0.0, -1.0, f64::NAN] {
        let e = alpha_shape_3d(&pts, &params(a, 1)).unwrap_err();
        assert!(e.to_string().contains("alpha"), "{e}");
    }
    let mut bad = pts.clone();
    bad[5][1] = f64::NAN;
    let e = alpha_shape_3d(&bad, &params(1.5, 1)).unwrap_err();
    assert!(e.to_string().contains("point 5"), "{e}");
    assert!(alpha_shape_3d(&[], &params(1.5, 1)).is_err());
}
