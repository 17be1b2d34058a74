//! Iso-surface and smoothing on lattice balls.

use sph_surface::check::{check_mesh, distance_stats, Analytic};
use sph_surface::iso::{iso_surface, IsoParams};
use sph_surface::smooth::{taubin, SmoothParams};
use sph_surface::{alpha_shape_3d, clouds, AlphaParams};

#[test]
fn iso_ball_is_closed_and_encloses_n_dx3() {
    for (dx, jitter) in [(1.0, 0.1), (0.01, 0.0)] {
        let pts = clouds::ball(12.0, dx, jitter, 2, [0.0; 3]);
        let expected = pts.len() as f64 * dx.powi(3);
        let mesh = iso_surface(
            &pts,
            None,
            &IsoParams {
                dx,
                ..IsoParams::default()
            },
        )
        .unwrap();
        let r = check_mesh(&mesh);
        assert!(r.is_valid_closed(), "{r:?}");
        assert_eq!((r.components, r.genus()), (1, 0), "{r:?}");
        let err = (r.volume - expected).abs() / expected;
        assert!(
            err < 0.03,
            "dx {dx}: volume {} vs N dx³ = {expected}",
            r.volume
        );
    }
}

#[test]
fn iso_surface_of_torus_and_two_balls() {
    let pts = clouds::torus(9.0, 4.0, 1.0, 0.1, 3);
    let r = check_mesh(&iso_surface(&pts, None, &IsoParams::default()).unwrap());
    assert!(
        r.is_valid_closed() && r.components == 1 && r.genus() == 1,
        "{r:?}"
    );
    let mut pts = clouds::ball(4.0, 1.0, 0.1, 1, [0.0; 3]);
    pts.extend(clouds::ball(4.0, 1.0, 0.1, 2, [13.0, 0.0, 0.0]));
    let r = check_mesh(&iso_surface(&pts, None, &IsoParams::default()).unwrap());
    assert!(r.is_valid_closed() && r.components == 2, "{r:?}");
}

#[test]
fn gas_particles_normalize_the_colour() {
    // A liquid ball inside a gas lattice: the Shepard-normalized colour puts the interface
    // halfway between the phases, as the liquid-only volume sum does.
    let all = clouds::ball(14.0, 1.0, 0.0, 0, [0.0; 3]);
    let (liquid, gas): (Vec<_>, Vec<_>) = all
        .into_iter()
        .partition(|p| p.iter().map(|c| c * c).sum::<f64>() <= 64.0);
    let expected = liquid.len() as f64;
    let r = check_mesh(&iso_surface(&liquid, Some(&gas), &IsoParams::default()).unwrap());
    assert!(r.is_valid_closed() && r.components == 1, "{r:?}");
    assert!(
        (r.volume - expected).abs() / expected < 0.03,
        "{} vs {expected}",
        r.volume
    );
}

#[test]
fn taubin_smoothing_keeps_the_volume_and_approaches_the_sphere() {
    let pts = clouds::ball(12.0, 1.0, 0.1, 5, [0.0; 3]);
    let sphere = Analytic::Sphere {
        center: [0.0; 3],
        radius: 12.0,
    };
    let alpha = alpha_shape_3d(
        &pts,
        &AlphaParams {
            alpha: 1.5,
            dx: 1.0,
            blocks: 1,
        },
    )
    .unwrap();
    let iso = iso_surface(&pts, None, &IsoParams::default()).unwrap();
    for mesh in [alpha, iso] {
        let before = check_mesh(&mesh);
        let rough = distance_stats(&mesh, &sphere);
        let mut smooth = mesh.clone();
        taubin(&mut smooth, &SmoothParams::default()).unwrap();
        let after = check_mesh(&smooth);
        assert!(after.is_valid_closed(), "{after:?}");
        let shrink = (before.volume - after.volume) / before.volume;
        assert!(shrink.abs() <= 0.005, "volume changed by {shrink}");
        let smoothed = distance_stats(&smooth, &sphere);
        // Smoothing removes the lattice steps: vertices scatter less around a sphere.
        let spread = |m: &sph_surface::Mesh, s: &sph_surface::check::DistanceStats| {
            let var: f64 = m
                .vertices
                .iter()
                .map(|&p| (sph_surface::check::signed_distance(&sphere, p) - s.mean_signed).powi(2))
                .sum::<f64>()
                / m.vertices.len() as f64;
            var.sqrt()
        };
        assert!(
            spread(&smooth, &smoothed) < spread(&mesh, &rough),
            "not smoother"
        );
        assert!(after.area < before.area);
    }
}

#[test]
fn bad_parameters_give_errors() {
    let pts = clouds::ball(3.0, 1.0, 0.1, 1, [0.0; 3]);
    assert!(iso_surface(&[], None, &IsoParams::default()).is_err());
    let e = iso_surface(
        &pts,
        None,
        &IsoParams {
            cell: 0.0,
            ..IsoParams::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("cell"), "{e}");
    let mut bad = pts.clone();
    bad[2][0] = f64::INFINITY;
    assert!(iso_surface(&bad, None, &IsoParams::default())
        .unwrap_err()
        .to_string()
        .contains("point 2"));
    let mut m = iso_surface(&pts, None, &IsoParams::default()).unwrap();
    assert!(taubin(
        &mut m,
        &SmoothParams {
            mu: -0.1,
            ..SmoothParams::default()
        }
    )
    .is_err());
}
