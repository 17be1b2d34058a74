//! `sph-solve extrude`: the slab conserves mass, every layer reproduces the 2D state, ids are
//! fresh and unique, and a 3D run continues from the slab keeping it z-invariant.

mod common;

use common::{cases, col, solve_ok, BIN};
use sph_h5part::Reader;
use std::process::Command;

#[test]
fn extruded_slab_conserves_mass_and_repeats_the_2d_state() {
    let dir = tempfile::tempdir().unwrap();
    let c2 = dir.path().join("c2.toml");
    std::fs::write(&c2, cases::slab(2)).unwrap();
    let run2 = dir.path().join("run2");
    solve_ok(&[
        "run",
        c2.to_str().unwrap(),
        "--out",
        run2.to_str().unwrap(),
        "--steps",
        "5",
    ]);
    let f2 = run2.join("slab.h5part");
    let slab_dir = dir.path().join("slab3");
    std::fs::create_dir_all(&slab_dir).unwrap();
    let f3 = slab_dir.join("slab.h5part");
    // A chunk that does not divide the particle count exercises the chunk seams.
    solve_ok(&[
        "extrude",
        f2.to_str().unwrap(),
        "--step",
        "1",
        "--depth",
        "0.04",
        "--out",
        f3.to_str().unwrap(),
        "--chunk",
        "333",
    ]);
    let n = col(&f2, 1, "x").len();
    assert_eq!(n, 32 * 32);
    let layers = 4;
    let r3 = Reader::open(&f3).unwrap();
    assert_eq!(r3.attr("dimension").unwrap().as_u64(), Some(3));
    let s3 = r3.step(0).unwrap();
    assert_eq!(s3.len().unwrap(), n * layers);
    let m2: f64 = col(&f2, 1, "m").iter().sum();
    let m3: f64 = col(&f3, 0, "m").iter().sum();
    assert!(
        (m3 - 0.04 * m2).abs() <= 1e-12 * m3,
        "mass {m3} vs depth × {m2}"
    );
    let mut ids: Vec<u64> = s3.read("id").unwrap();
    let src: Vec<u64> = s3.read("source_id").unwrap();
    let id2: Vec<u64> = Reader::open(&f2)
        .unwrap()
        .step(1)
        .unwrap()
        .read("id")
        .unwrap();
    let ph2: Vec<u8> = Reader::open(&f2)
        .unwrap()
        .step(1)
        .unwrap()
        .read("phase")
        .unwrap();
    let ph3: Vec<u8> = s3.read("phase").unwrap();
    let z = col(&f3, 0, "z");
    let vz = col(&f3, 0, "vz");
    for k in 0..layers {
        let rows = k * n..(k + 1) * n;
        for name in ["x", "y", "vx", "vy", "rho", "p"] {
            assert_eq!(
                col(&f3, 0, name)[rows.clone()],
                col(&f2, 1, name)[..],
                "layer {k} {name}"
            );
        }
        assert_eq!(src[rows.clone()], id2[..]);
        assert_eq!(ph3[rows.clone()], ph2[..]);
        assert!(z[rows.clone()]
            .iter()
            .all(|&v| (v - (k as f64 + 0.5) * 0.01).abs() < 1e-15));
        assert!(vz[rows].iter().all(|&v| v == 0.0));
    }
    ids.sort_unstable();
    assert!(
        ids.iter().enumerate().all(|(i, &id)| id == i as u64),
        "ids not fresh and unique"
    );

    // The 3D run continues from the slab; a z-invariant state stays z-invariant. (Close this
    // process's handles first: HDF5 would serve the reopened file from the stale open one.)
    drop(s3);
    drop(r3);
    let c3 = dir.path().join("c3.toml");
    std::fs::write(&c3, cases::slab(3)).unwrap();
    solve_ok(&[
        "run",
        c3.to_str().unwrap(),
        "--restart",
        slab_dir.to_str().unwrap(),
        "--from-step",
        "0",
        "--steps",
        "3",
    ]);
    let vx = col(&f3, 1, "vx");
    let vz = col(&f3, 1, "vz");
    let vmax = vx.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(vmax > 0.1);
    let vzmax = vz.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(vzmax <= 1e-9 * vmax, "vz {vzmax} after 3 steps");
}

#[test]
fn bad_extrusion_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let c2 = dir.path().join("c2.toml");
    std::fs::write(&c2, cases::slab(2)).unwrap();
    let run2 = dir.path().join("run2");
    solve_ok(&[
        "init",
        c2.to_str().unwrap(),
        "--out",
        run2.to_str().unwrap(),
    ]);
    let f2 = run2.join("slab.h5part");
    let out = dir.path().join("o.h5part");
    let r = Command::new(BIN)
        .args([
            "extrude",
            f2.to_str().unwrap(),
            "--step",
            "0",
            "--depth",
            "0.015",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("multiple of dx") && err.contains("slab.h5part"),
        "{err}"
    );
    assert!(!out.exists());
}
