//! A series survives a full disk: a writer on a filesystem of a few hundred kilobytes (a
//! tmpfs of that size, mounted in a mount namespace of the child's own, `unshare -rm`, so it
//! needs neither root nor a mount on the host) reports the failure in one line, leaves no
//! temporary file behind, and the series keeps every step committed before it, readable by
//! this crate, by h5py and by `h5part inspect`, and open for appending (a restart).
//!
//! The child is this test binary itself, re-run with [`CHILD`] naming the series to write;
//! what it leaves on the small filesystem is copied out before its namespace ends.

mod common;

use sph_cli::check::run_ok;
use std::path::Path;
use std::process::Command;

use sph_h5part::{Reader, Writer, WriterOptions};

const CHILD: &str = "SPH_H5PART_FULL_DISK_SERIES";
const TEST: &str = "series_survive_a_full_disk_at_any_point";
/// Particles per step: 3 columns of 8 bytes, ≈ 96 KB a step.
const N: usize = 4000;
const STEPS: u64 = 12;

fn write_step(w: &mut Writer, index: u64) -> sph_h5part::Result<()> {
    let c = common::columns(index, N, index * N as u64);
    let mut s = w.begin_step(index, index as f64, index)?;
    s.write("x", &c.x)?;
    s.write("y", &c.y)?;
    s.write("id", &c.id)?;
    s.commit()
}

/// The child: append steps until a write fails; print each committed step, then the error.
fn child(path: &Path) {
    let run = || -> sph_h5part::Result<()> {
        let mut w = Writer::open_series(path, WriterOptions::default())?;
        w.set_attr("dx", 0.01)?;
        for index in 0..STEPS {
            write_step(&mut w, index)?;
            println!("committed {index}");
        }
        w.finish()
    };
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn check_step(reader: &Reader, index: u64) {
    let c = common::columns(index, N, index * N as u64);
    let s = reader.step(index).unwrap();
    assert_eq!(s.read::<f64>("x").unwrap(), c.x, "Step#{index}");
    assert_eq!(s.read::<u64>("id").unwrap(), c.id, "Step#{index}");
}

#[test]
fn series_survive_a_full_disk_at_any_point() {
    if let Some(path) = std::env::var_os(CHILD) {
        child(Path::new(&path));
        return;
    }
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    let dir = tempfile::tempdir().unwrap();
    let mut seen = std::collections::BTreeSet::new();
    // 60 limits from inside the first step to past the sixth, so the failure falls into every
    // part of a step's write: group, datasets, attributes, the link, the flushes.
    for trial in 0..60u64 {
        let limit = 20_000 + trial * 12_007;
        let mount = dir.path().join(format!("mount-{trial}"));
        let kept = dir.path().join(format!("kept-{trial}"));
        std::fs::create_dir_all(&mount).unwrap();
        std::fs::create_dir_all(&kept).unwrap();
        let path = kept.join("series.h5part");
        let out = Command::new("unshare")
            .args([
                "-rm",
                "sh",
                "-c",
                "mount -t tmpfs -o size=$0 tmpfs \"$1\" || exit 99; \
                 \"$3\" --exact \"$4\" --nocapture --test-threads=1; rc=$?; \
                 cp -a \"$1\"/. \"$2\"/; exit $rc",
            ])
            .arg(limit.to_string())
            .arg(&mount)
            .arg(&kept)
            .arg(std::env::current_exe().unwrap())
            .arg(TEST)
            .env(CHILD, mount.join("series.h5part"))
            .output()
            .expect("unshare (util-linux) runs the child in a mount namespace");
        assert_ne!(
            out.status.code(),
            Some(99),
            "cannot mount a tmpfs in a user and mount namespace: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let committed = stdout.matches("committed ").count() as u64;
        seen.insert(committed);
        assert_eq!(
            out.status.code(),
            Some(1),
            "limit {limit}: {stdout}{stderr}"
        );
        let errors: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        assert!(
            errors.len() == 1 && errors[0].starts_with("error: ") && errors[0].contains(".h5part"),
            "limit {limit}: not one error line:\n{stderr}"
        );
        let temporaries: Vec<_> = walk(&kept)
            .into_iter()
            .filter(|p| p.to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(temporaries.is_empty(), "limit {limit}: {temporaries:?}");
        if committed == 0 {
            // Nothing was committed: nothing appears under the final name.
            assert!(!path.exists(), "limit {limit}");
            continue;
        }
        let reader = Reader::open(&path)
            .unwrap_or_else(|e| panic!("limit {limit}, {committed} committed: {e}"));
        assert_eq!(
            reader.steps().unwrap(),
            (0..committed).collect::<Vec<_>>(),
            "limit {limit}"
        );
        for index in 0..committed {
            check_step(&reader, index);
        }
        drop(reader);
        run_ok(
            Command::new(env!("CARGO_BIN_EXE_h5part"))
                .arg("inspect")
                .arg(&path),
        );
        run_ok(Command::new(&python)
            .args([
                "-c",
                "import h5py, sys\nf = h5py.File(sys.argv[1], 'r')\nfor k in f: f[k]['x'][:]\nprint(sorted(f))",
            ])
            .arg(&path));
        // A restart appends after the newest committed step.
        let mut w = Writer::open_series(&path, WriterOptions::default()).unwrap();
        write_step(&mut w, committed).unwrap();
        w.finish().unwrap();
        let reader = Reader::open(&path).unwrap();
        assert_eq!(reader.steps().unwrap().len() as u64, committed + 1);
        check_step(&reader, committed);
    }
    assert!(seen.len() >= 5, "the limits hit too few steps: {seen:?}");
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            files.extend(walk(&path));
        } else {
            files.push(path);
        }
    }
    files
}
