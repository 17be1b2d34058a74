//! The `sph-solve` command line: init output read by h5py, bitwise restart, the blow-up guard
//! and case-file errors.

mod common;

use common::cases::{edit, CLI_BOX};
use common::{python, solve};
use std::path::Path;

fn write_case(dir: &Path, text: &str) -> std::path::PathBuf {
    common::write(dir, "case.toml", text)
}

#[test]
fn init_writes_step_zero_that_h5py_reads() {
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(dir.path(), CLI_BOX);
    let out = dir.path().join("out");
    let r = solve(&[
        "init",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let file = out.join("box-2d.h5part");
    let report = python(&format!(
        r##"
import h5py, numpy as np
f = h5py.File({file:?}, "r")
s = f["Step#0"]
n = len(s["x"])
assert all(len(s[k]) == n for k in ["x","y","z","vx","vy","vz","rho","p","m","phase","id"])
assert s.attrs["TimeValue"] == 0.0 and s.attrs["Step"] == 0
assert (s["z"][:] == 0).all()
ids = s["id"][:]
assert len(np.unique(ids)) == n
ph = s["phase"][:]
names = [x.decode() if isinstance(x, bytes) else x for x in f.attrs["phase_names"]]
assert names[1] == "water" and names[2] == "wall", names
assert f.attrs["dimension"] == 2 and f.attrs["kernel"] in ("wendland", b"wendland")
assert abs(f.attrs["h"] - 1.3 * 0.04) < 1e-12
y = s["y"][:]
# walls at least one cut-off (2.6 dx) thick below the water (a particle fills dx/2 around it)
assert y[ph == 2].min() - 0.02 <= -2.6 * 0.04
print(n, (ph == 1).sum(), (ph == 2).sum())
"##
    ));
    let counts: Vec<usize> = report
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    // 20 × 10 water particles and 3 wall layers of 20 below.
    assert_eq!(counts[1], 200, "{report}");
    assert_eq!(counts[2], 60, "{report}");
}

fn datasets(file: &Path, step: &str) -> String {
    python(&format!(
        r##"
import h5py, hashlib
f = h5py.File({file:?}, "r")
s = f[{step:?}]
for k in sorted(s.keys()):
    print(k, hashlib.sha256(s[k][:].tobytes()).hexdigest())
print("t", s.attrs["TimeValue"].hex() if hasattr(s.attrs["TimeValue"], "hex") else float(s.attrs["TimeValue"]).hex(), s.attrs["Step"])
"##
    ))
}

fn last_step(file: &Path) -> String {
    python(&format!(
        r##"
import h5py
f = h5py.File({file:?}, "r")
print(max(f.keys(), key=lambda k: int(k.split("#")[1])))
"##
    ))
    .trim()
    .to_string()
}

#[test]
fn restart_continues_bitwise_identically() {
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(dir.path(), CLI_BOX);
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let c = case.to_str().unwrap();
    let r = solve(&["run", c, "--out", a.to_str().unwrap(), "--steps", "40"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let r = solve(&["run", c, "--out", b.to_str().unwrap(), "--steps", "17"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let fb = b.join("box-2d.h5part");
    let from = last_step(&fb);
    let index = from.trim_start_matches("Step#");
    let r = solve(&[
        "run",
        "--restart",
        b.to_str().unwrap(),
        "--from-step",
        index,
        "--steps",
        "23",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let fa = a.join("box-2d.h5part");
    let (sa, sb) = (last_step(&fa), last_step(&fb));
    let (da, db) = (datasets(&fa, &sa), datasets(&fb, &sb));
    assert!(da.contains(" 40\n"), "{da}");
    assert_eq!(da, db, "restarted run differs from the uninterrupted one");
}

#[test]
fn blow_up_stops_with_a_diagnosis_and_keeps_the_last_good_output() {
    let dir = tempfile::tempdir().unwrap();
    // An acoustic CFL factor of 8 is far beyond the stability limit.
    let case = write_case(
        dir.path(),
        &edit(
            CLI_BOX,
            &[(
                "output_interval = 0.01 }",
                "output_interval = 0.002, cfl = 8.0 }",
            )],
        ),
    );
    let out = dir.path().join("out");
    let r = solve(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--steps",
        "2000",
    ]);
    assert!(!r.status.success(), "an unstable run must fail");
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("blow-up") && err.contains("particle id"),
        "{err}"
    );
    assert!(err.contains("last good output is step"), "{err}");
    let file = out.join("box-2d.h5part");
    let check = python(&format!(
        r##"
import h5py, numpy as np
f = h5py.File({file:?}, "r")
steps = sorted(f.keys(), key=lambda k: int(k.split("#")[1]))
assert all(k.startswith("Step#") for k in steps), steps
for k in steps:
    s = f[k]
    assert np.isfinite(s["x"][:]).all() and np.isfinite(s["vx"][:]).all()
print(len(steps))
"##
    ));
    assert!(check.trim().parse::<usize>().unwrap() >= 1);
}

#[test]
fn bad_case_files_fail_with_the_key_named() {
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(
        dir.path(),
        &edit(CLI_BOX, &[("gamma = 7.0", "gamma = 7.0\ncolour = 1")]),
    );
    let r = solve(&[
        "init",
        case.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("colour") && err.contains("case.toml"), "{err}");
    assert!(!dir.path().join("o").join("box-2d.h5part").exists());
    let missing = solve(&[
        "init",
        "/nonexistent/case.toml",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/case.toml"));
}

#[test]
fn run_overrides_follow_the_case_file_rules() {
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(dir.path(), CLI_BOX);
    let out = dir.path().join("o");
    for (flag, value) in [
        ("--end-time", "nan"),
        ("--end-time=-1", ""),
        ("--end-time", "inf"),
        ("--steps", "0"),
    ] {
        let mut args = vec![
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.push(flag);
        if !value.is_empty() {
            args.push(value);
        }
        let r = solve(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(err.contains(flag.split('=').next().unwrap()), "{err}");
        assert!(!out.exists(), "{flag} {value}: the run started");
    }
    // The same rule in the case file.
    let inf = write_case(
        dir.path(),
        &edit(CLI_BOX, &[("end_time = 1.0", "end_time = inf")]),
    );
    let r = solve(&["run", inf.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("time.end_time") && err.contains("finite"),
        "{err}"
    );
}

/// SIGINT ends a run after the step it is taking, with a final output step and a message, exit
/// 130; the run continues from that step.
#[test]
fn sigint_writes_a_final_step_that_a_restart_continues_from() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(dir.path(), CLI_BOX);
    let out = dir.path().join("o");
    let mut child = std::process::Command::new(common::BIN)
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--end-time", "1000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    // Interrupt after the second output (the run is then in its time loop).
    for line in lines.by_ref() {
        if line.unwrap().starts_with("output    2") {
            break;
        }
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let rest: Vec<String> = lines.map(Result::unwrap).collect();
    let status = child.wait().unwrap();
    let stopped = rest.last().cloned().unwrap_or_default();
    assert_eq!(status.code(), Some(130), "{rest:?}");
    assert!(stopped.starts_with("stopped by SIGINT"), "{rest:?}");
    let series = out.join("box-2d.h5part");
    let last = last_step(&series);
    let index = last.trim_start_matches("Step#");
    assert!(
        stopped.contains(&format!("--from-step {index}")),
        "{stopped} vs {last}"
    );
    let r = solve(&[
        "run",
        "--restart",
        out.to_str().unwrap(),
        "--from-step",
        index,
        "--steps",
        "2",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

/// A run into a directory that holds the case's output already is refused (exit 2, nothing
/// touched) unless --overwrite says to replace it.
#[test]
fn an_existing_series_is_replaced_only_with_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(dir.path(), CLI_BOX);
    let (c, out) = (case.to_str().unwrap(), dir.path().join("o"));
    let o = out.to_str().unwrap();
    let r = solve(&["run", c, "--out", o, "--steps", "3"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let series = out.join("box-2d.h5part");
    // The series' index and its step files.
    let stored = || {
        let steps = sph_h5part::steps_dir(&series);
        let mut files: Vec<_> = std::fs::read_dir(&steps)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        files.insert(0, series.clone());
        files
            .iter()
            .map(|f| std::fs::read(f).unwrap())
            .collect::<Vec<_>>()
    };
    let before = stored();
    for command in [
        &["run", c, "--out", o, "--steps", "1"][..],
        &["init", c, "--out", o],
    ] {
        let r = solve(command);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{command:?}: {err}");
        assert!(
            err.lines().count() == 1 && err.contains("--overwrite") && err.contains(o),
            "{err}"
        );
        assert_eq!(stored(), before, "{command:?}");
    }
    let r = solve(&["run", c, "--out", o, "--steps", "1", "--overwrite"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_ne!(stored(), before);
}
