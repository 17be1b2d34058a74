//! The `sph-analysis` binary end to end: droplets → stats (with plots) and track; bad input.

mod common;

use common::*;
use std::process::Command;

const DX: f64 = 0.01;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sph-analysis"))
}

fn series(path: &std::path::Path) {
    let steps: Vec<StepData> = (0..3)
        .map(|k| {
            let mut s = StepData {
                time: 1e-3 * k as f64,
                ..Default::default()
            };
            let mut a = lattice_ball([0.3, 0.3, 0.3], 6.0 * DX, DX, true);
            if k >= 1 {
                for x in a.x.iter_mut() {
                    if *x > 0.3 + 2.5 * DX {
                        *x += 6.0 * DX;
                    }
                }
            }
            s.add(&a, 1, 0);
            s.add(&lattice_ball([0.7, 0.7, 0.7], 4.0 * DX, DX, true), 1, 5000);
            s.add(&random_cloud(500, true, k as u64), 0, 100_000);
            s
        })
        .collect();
    write_h5part(path, DX, 3, &steps);
}

#[test]
fn droplets_stats_and_track_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let h5 = dir.path().join("series.h5part");
    series(&h5);
    let csv = dir.path().join("droplets.csv");
    let out = bin()
        .arg("droplets")
        .arg(&h5)
        .args(["--steps", "0:2", "--link", "1.5", "--quiet", "--output"])
        .arg(&csv)
        .arg("--hdf5")
        .arg(dir.path().join("droplets.h5"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("step,time,droplet,particles,mass,volume,diameter,cx,cy,cz,"));
    // 2 droplets at step 0, 3 at steps 1 and 2.
    assert_eq!(text.lines().count(), 1 + 2 + 3 + 3);
    assert!(dir.path().join("droplets.h5").exists());

    let stats_dir = dir.path().join("stats");
    let out = bin()
        .arg("stats")
        .arg(&csv)
        .args(["--min-diameter", "0.05", "--output-dir"])
        .arg(&stats_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("D32"), "{table}");
    for f in [
        "stats_summary.csv",
        "stats_histogram.csv",
        "stats_over_time.csv",
        "size_histogram.png",
        "cumulative_volume.png",
        "droplet_count.png",
    ] {
        assert!(stats_dir.join(f).exists(), "{f}");
    }

    let track_dir = dir.path().join("track");
    let out = bin()
        .arg("track")
        .arg(&h5)
        .args(["--quiet", "--output-dir"])
        .arg(&track_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let events = std::fs::read_to_string(track_dir.join("events.csv")).unwrap();
    assert_eq!(events.lines().count(), 2, "{events}");
    assert!(events.lines().nth(1).unwrap().starts_with("breakup,0,1,"));
}

#[test]
fn bad_input_exits_non_zero_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.h5part");
    let out = bin()
        .arg("droplets")
        .arg(&missing)
        .arg("--output")
        .arg(dir.path().join("o.csv"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("missing.h5part"), "{err}");
    assert!(!dir.path().join("o.csv").exists());
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(
        &bad_csv,
        "step,time,droplet,particles,mass,volume,diameter,cx,cy,cz\n1,x,0,1,1,1,1,0,0,0\n",
    )
    .unwrap();
    let out = bin().arg("stats").arg(&bad_csv).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.csv") && err.contains("line 2"), "{err}");
    // A failed run leaves no partial output behind.
    let h5 = dir.path().join("gas.h5part");
    let mut s = StepData::default();
    s.add(&random_cloud(50, true, 3), 0, 0);
    write_h5part(&h5, DX, 3, &[s]);
    let out_csv = dir.path().join("gas.csv");
    let out = bin()
        .arg("droplets")
        .arg(&h5)
        .arg("--quiet")
        .arg("--output")
        .arg(&out_csv)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no particle of phase"));
    assert!(!out_csv.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        leftovers
            .iter()
            .all(|n| !n.to_string_lossy().contains(".tmp")),
        "{leftovers:?}"
    );
}
