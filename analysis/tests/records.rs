//! Droplet records against analytic geometry; wall contact against its brute-force twin; CSV.

mod common;

use common::*;
use sph_analysis::*;

fn set(cloud: &Cloud) -> ParticleSet {
    ParticleSet {
        x: cloud.x.clone(),
        y: cloud.y.clone(),
        z: cloud.z.clone(),
        ..Default::default()
    }
}

fn record_params(dim: Dim, dx: f64) -> RecordParams {
    RecordParams {
        dim,
        dx,
        periodic: Periodic::none(),
        rest_density: Some(1000.0),
    }
}

fn one_record(particles: &ParticleSet, dim: Dim, rp: &RecordParams, link: f64) -> DropletRecord {
    let clusters = label_clusters(
        &particles.positions(dim),
        None,
        &CclParams {
            link_length: link,
            periodic: rp.periodic,
        },
    )
    .unwrap();
    assert_eq!(clusters.count(), 1);
    let mut r = droplet_records(particles, &clusters, None, rp, 3, 0.5);
    r.pop().unwrap()
}

#[test]
fn lattice_ball_has_analytic_volume_centre_diameter_and_is_round() {
    let dx = 1e-5;
    let r = 12.0 * dx;
    let c = [1e-3, 2e-3, -5e-4];
    let ball = lattice_ball(c, r, dx, true);
    let mut p = set(&ball);
    // m = ρ dx³ with ρ = 1000: volume Σ m/ρ is N dx³.
    p.mass = Some(vec![1000.0 * dx * dx * dx; ball.len()]);
    p.density = Some(vec![1000.0; ball.len()]);
    p.velocity = Some([
        vec![2.0; ball.len()],
        vec![-1.0; ball.len()],
        vec![0.5; ball.len()],
    ]);
    let rec = one_record(&p, Dim::Three, &record_params(Dim::Three, dx), 1.5 * dx);
    let exact_volume = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    assert!((rec.volume / exact_volume - 1.0).abs() < 0.02, "{rec:?}");
    assert!((rec.diameter / (2.0 * r) - 1.0).abs() < 0.01);
    assert_eq!(rec.particles as usize, ball.len());
    assert!((rec.volume - ball.len() as f64 * dx * dx * dx).abs() < 1e-12 * rec.volume);
    assert!((rec.mass - 1000.0 * rec.volume).abs() < 1e-9 * rec.mass);
    for a in 0..3 {
        assert!((rec.centre[a] - c[a]).abs() < 1e-12, "{rec:?}");
        assert!((rec.bbox_min[a] - (c[a] - 11.0 * dx)).abs() < 1e-12);
        assert!((rec.bbox_max[a] - (c[a] + 11.0 * dx)).abs() < 1e-12);
    }
    assert!((rec.velocity[0] - 2.0).abs() < 1e-12 && (rec.velocity[1] + 1.0).abs() < 1e-12);
    // Cubic symmetry makes the gyration tensor isotropic.
    assert!((rec.deformation - 1.0).abs() < 1e-9, "{}", rec.deformation);
    assert!(!rec.wall_contact);
    assert_eq!((rec.step, rec.time, rec.droplet), (3, 0.5, 0));
}

#[test]
fn lattice_disc_has_area_equivalent_diameter() {
    let dx = 0.01;
    let r = 0.2;
    let disc = lattice_ball([0.5, 0.5, 0.0], r, dx, false);
    let rec = one_record(
        &set(&disc),
        Dim::Two,
        &record_params(Dim::Two, dx),
        1.5 * dx,
    );
    let area = std::f64::consts::PI * r * r;
    assert!((rec.volume / area - 1.0).abs() < 0.01);
    assert!((rec.diameter / (2.0 * r) - 1.0).abs() < 0.005);
    assert!((rec.deformation - 1.0).abs() < 1e-9);
    // Without m the mass comes from the rest density.
    assert!((rec.mass - 1000.0 * rec.volume).abs() < 1e-9 * rec.mass);
    assert!(rec.velocity[0].is_nan());
}

#[test]
fn lattice_ellipsoid_deformation_is_its_axis_ratio() {
    // Semi-axes 24, 16, 12 dx: a solid ellipsoid's gyration eigenvalues are a²/5, so the
    // deformation index √(λmax/λmin) is a/c = 2.
    let dx = 1.0;
    let (a, b, c) = (24.0, 16.0, 12.0);
    let mut cloud = Cloud::default();
    for i in -25..=25 {
        for j in -17..=17 {
            for k in -13..=13 {
                let (x, y, z) = (i as f64, j as f64, k as f64);
                if (x / a).powi(2) + (y / b).powi(2) + (z / c).powi(2) < 1.0 {
                    cloud.push([x, y, z]);
                }
            }
        }
    }
    let rec = one_record(
        &set(&cloud),
        Dim::Three,
        &record_params(Dim::Three, dx),
        1.5,
    );
    assert!(
        (rec.deformation - a / c).abs() < 0.02 * a / c,
        "{}",
        rec.deformation
    );
}

#[test]
fn droplet_across_a_periodic_face_has_its_true_centre() {
    let dx = 0.01;
    let mut ball = lattice_ball([0.0, 0.5, 0.5], 0.05, dx, true);
    for x in ball.x.iter_mut() {
        if *x < 0.0 {
            *x += 1.0;
        }
    }
    let mut rp = record_params(Dim::Three, dx);
    rp.periodic = Periodic {
        axes: [Some((0.0, 1.0)), None, None],
    };
    let rec = one_record(&set(&ball), Dim::Three, &rp, 1.5 * dx);
    // Centre at x = 0 (≡ 1): distance to the face is round-off.
    let cx = rec.centre[0];
    assert!(cx.min(1.0 - cx) < 1e-12, "{cx}");
    assert!((rec.bbox_max[0] - rec.bbox_min[0] - 8.0 * dx).abs() < 1e-9);
    assert!((rec.deformation - 1.0).abs() < 1e-9);
}

#[test]
fn wall_contact_matches_brute_force_and_flags_droplets() {
    let dx = 0.01;
    let link = 1.5 * dx;
    // Wall: a plate z ∈ {0, -dx}; droplet A touches it (lowest layer at z = 1.4 dx),
    // droplet B hovers (lowest layer at z = 1.6 dx above the plate top).
    let mut walls = Cloud::default();
    for i in 0..40 {
        for j in 0..40 {
            for k in 0..2 {
                walls.push([i as f64 * dx, j as f64 * dx, -(k as f64) * dx]);
            }
        }
    }
    let r = 0.045;
    let a = lattice_ball([0.1, 0.1, 1.4 * dx + 4.0 * dx], r, dx, true);
    let b = lattice_ball([0.3, 0.3, 1.6 * dx + 4.0 * dx], r, dx, true);
    let mut liquid = a.clone();
    concat(&mut liquid, &b);
    let periodic = Periodic::none();
    let fast = wall_contact(
        &liquid.positions(Dim::Three),
        &walls.positions(Dim::Three),
        link,
        &periodic,
    );
    let slow = wall_contact_brute_force(
        &liquid.positions(Dim::Three),
        &walls.positions(Dim::Three),
        link,
        &periodic,
    );
    assert_eq!(fast, slow);
    let p = set(&liquid);
    let clusters = label_clusters(
        &p.positions(Dim::Three),
        None,
        &CclParams {
            link_length: link,
            periodic,
        },
    )
    .unwrap();
    let recs = droplet_records(
        &p,
        &clusters,
        Some(&fast),
        &record_params(Dim::Three, dx),
        0,
        0.0,
    );
    assert_eq!(recs.len(), 2);
    let touching: Vec<bool> = recs.iter().map(|r| r.wall_contact).collect::<Vec<_>>();
    // Same size: label order by smallest id = input index, so A is 0.
    assert_eq!(touching, vec![true, false]);
}

#[test]
fn csv_round_trips_and_has_the_agreed_header() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    let dx = 0.01;
    let ball = lattice_ball([0.2, 0.2, 0.2], 0.05, dx, true);
    let rec = one_record(
        &set(&ball),
        Dim::Three,
        &record_params(Dim::Three, dx),
        1.5 * dx,
    );
    write_csv(&path, std::slice::from_ref(&rec)).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("step,time,droplet,particles,mass,volume,diameter,cx,cy,cz,"));
    let back = read_csv(&path).unwrap();
    assert_eq!(back.len(), 1);
    assert_eq!(back[0].particles, rec.particles);
    assert!(back[0].velocity[0].is_nan());
    let mut a = back[0].clone();
    let mut b = rec.clone();
    a.velocity = [0.0; 3];
    b.velocity = [0.0; 3];
    assert_eq!(a, b);
    // Only the temporary-free final file is left.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    std::fs::write(&path, "step,time,droplet\n").unwrap();
    let err = read_csv(&path).unwrap_err().to_string();
    assert!(err.contains("d.csv") && err.contains("particles"), "{err}");
}
