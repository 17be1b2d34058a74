//! What the `sph-solve` process tests share: the case texts, running the binary (serially and
//! under `mpirun`), the project's Python, reading the output of a run (one series or the pieces
//! of a parallel run, matched by id) and comparing states.
//!
//! Each test crate uses a part of this module, so unused items are expected per crate.
#![allow(dead_code)]

pub mod cases;

use sph_h5part::{AttrValue, Reader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

pub const BIN: &str = env!("CARGO_BIN_EXE_sph-solve");
pub const PYTHON: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../.venv/bin/python");

/// Write `text` as `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `sph-solve ARGS` serially (no mpirun), whatever its exit status.
pub fn solve(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("run sph-solve")
}

/// `sph-solve ARGS` serially; it must succeed.
pub fn solve_ok(args: &[&str]) -> Output {
    let out = solve(args);
    assert!(
        out.status.success(),
        "sph-solve {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Run a Python script with the project's virtualenv (which must exist) and return its stdout.
pub fn python(script: &str) -> String {
    assert!(
        Path::new(PYTHON).exists(),
        "the project virtualenv is missing at {PYTHON} (make test creates it)"
    );
    let out = Command::new(PYTHON)
        .arg("-c")
        .arg(script)
        .output()
        .expect("run python");
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Run `sph-solve` on `n` ranks; a job that does not end within `limit` fails the test.
pub fn mpirun(n: usize, args: &[&str], limit: Duration) -> (Output, Duration) {
    let start = Instant::now();
    // Each job gets its own OpenMPI session directory: concurrent jobs sharing the default
    // one race on creating and removing it ("mkdir … File exists", orte_init fails).
    let session = tempfile::tempdir().unwrap();
    let mut child = Command::new("mpirun")
        .args(["-n", &n.to_string(), "--oversubscribe", BIN])
        .args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_orte_tmpdir_base", session.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mpirun (OpenMPI) must be installed: scripts/setup installs it");
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > limit {
            child.kill().unwrap();
            let out = child.wait_with_output().unwrap();
            panic!(
                "mpirun -n {n} {args:?} did not end within {limit:?} (a hang):\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (out, start.elapsed())
}

/// `mpirun -n N sph-solve ARGS`; it must succeed within two minutes. Returns its stdout.
pub fn run_ok(n: usize, args: &[&str]) -> String {
    let (out, _) = mpirun(n, args, Duration::from_secs(120));
    assert!(
        out.status.success(),
        "mpirun -n {n} {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A finished `mpirun -n ranks sph-solve run CASE --out out --steps S`.
pub struct Job {
    pub ranks: usize,
    pub out: PathBuf,
    pub log: String,
}

/// Run `case` for `steps` steps on each rank count of `ranks`, into `dir/n<ranks>`.
pub fn run_jobs(dir: &Path, case: &Path, ranks: &[usize], steps: u64) -> Vec<Job> {
    std::fs::create_dir_all(dir).unwrap();
    ranks
        .iter()
        .map(|&n| {
            let out = dir.join(format!("n{n}"));
            let log = run_ok(
                n,
                &[
                    "run",
                    case.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                    "--steps",
                    &steps.to_string(),
                ],
            );
            Job { ranks: n, out, log }
        })
        .collect()
}

/// The last output step of every job matches the first job's (the reference), which made
/// `steps` steps and moves.
pub fn assert_jobs_match(name: &str, jobs: &[Job], steps: u64) {
    let reference = last_state(&jobs[0].out);
    assert_eq!(reference.step, steps, "{name}: the reference run");
    assert!(
        reference.fields[3..6].iter().flatten().any(|&v| v != 0.0),
        "{name}: the flow moves"
    );
    for job in &jobs[1..] {
        assert_same(
            &reference,
            &last_state(&job.out),
            &format!("{name} on {} ranks", job.ranks),
        );
    }
}

/// The pieces of a run's output directory (manifest order), or its single series.
pub fn pieces(dir: &Path) -> Vec<PathBuf> {
    let manifest = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().ends_with(".pieces.toml"));
    match manifest {
        Some(m) => {
            let v: toml::Value = toml::from_str(&std::fs::read_to_string(m).unwrap()).unwrap();
            v["pieces"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| dir.join(p.as_str().unwrap()))
                .collect()
        }
        None => std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "h5part"))
            .collect(),
    }
}

/// The ids one piece holds at output step `index`, sorted.
pub fn piece_ids(piece: &Path, index: u64) -> Vec<u64> {
    let mut ids = Reader::open(piece)
        .unwrap()
        .step(index)
        .unwrap()
        .read::<u64>("id")
        .unwrap();
    ids.sort_unstable();
    ids
}

/// Column `name` of output step `step` of one file.
pub fn col(file: &Path, step: u64, name: &str) -> Vec<f64> {
    Reader::open(file)
        .unwrap()
        .step(step)
        .unwrap()
        .read(name)
        .unwrap()
}

pub const FIELDS: [&str; 9] = ["x", "y", "z", "vx", "vy", "vz", "rho", "p", "m"];

/// One output step of all pieces, sorted by id: (ids, phase, [`FIELDS`]), plus (time, step).
pub struct State {
    pub ids: Vec<u64>,
    pub phase: Vec<u8>,
    pub fields: Vec<Vec<f64>>,
    pub time: f64,
    pub step: u64,
}

/// Output step `index` of the run in `dir`.
pub fn state(dir: &Path, index: u64) -> State {
    let (mut ids, mut phase, mut fields) = (Vec::new(), Vec::new(), vec![Vec::new(); FIELDS.len()]);
    let (mut time, mut step) = (0.0, 0);
    for p in pieces(dir) {
        let r = Reader::open(&p).unwrap();
        let s = r.step(index).unwrap();
        ids.extend(s.read::<u64>("id").unwrap());
        phase.extend(s.read::<u8>("phase").unwrap());
        for (f, name) in fields.iter_mut().zip(FIELDS) {
            f.extend(s.read::<f64>(name).unwrap());
        }
        time = s.time().unwrap();
        step = s.solver_step().unwrap().unwrap();
    }
    let mut order: Vec<usize> = (0..ids.len()).collect();
    order.sort_by_key(|&i| ids[i]);
    State {
        ids: order.iter().map(|&i| ids[i]).collect(),
        phase: order.iter().map(|&i| phase[i]).collect(),
        fields: fields
            .iter()
            .map(|f| order.iter().map(|&i| f[i]).collect())
            .collect(),
        time,
        step,
    }
}

/// The index of the last output step of the run in `dir`.
pub fn last_index(dir: &Path) -> u64 {
    let r = Reader::open(&pieces(dir)[0]).unwrap();
    *r.steps().unwrap().last().unwrap()
}

/// The last output step of the run in `dir`.
pub fn last_state(dir: &Path) -> State {
    state(dir, last_index(dir))
}

/// Same ids, phases, step and time, and every field within 1e-9 of the field's largest
/// magnitude (vector components share the scale of the largest component).
pub fn assert_same(a: &State, b: &State, what: &str) {
    assert_eq!(a.ids, b.ids, "{what}: different particle sets");
    assert_eq!(a.phase, b.phase, "{what}: different phases");
    assert_eq!(a.step, b.step, "{what}: different solver steps");
    assert!(
        (a.time - b.time).abs() <= 1e-9 * a.time.abs(),
        "{what}: times {} vs {}",
        a.time,
        b.time
    );
    let group = |k: usize| match k {
        0..=2 => 0..3,
        3..=5 => 3..6,
        _ => k..k + 1,
    };
    for (k, name) in FIELDS.iter().enumerate() {
        let scale = a.fields[group(k)]
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let (worst, diff) = a.fields[k].iter().zip(&b.fields[k]).enumerate().fold(
            (0, 0.0f64),
            |(w, m), (i, (x, y))| {
                let d = (x - y).abs();
                if d > m {
                    (i, d)
                } else {
                    (w, m)
                }
            },
        );
        assert!(
            diff <= 1e-9 * scale,
            "{what}: field {name} differs by {diff:e} (scale {scale:e}) at particle id {}",
            a.ids[worst]
        );
    }
}

/// Same ids, phases, step and bitwise the same time and fields.
pub fn assert_bitwise(a: &State, b: &State, what: &str) {
    assert_eq!(a.ids, b.ids, "{what}: different particle sets");
    assert_eq!(a.phase, b.phase, "{what}: different phases");
    assert_eq!(a.step, b.step, "{what}: different solver steps");
    assert_eq!(a.time.to_bits(), b.time.to_bits(), "{what}: times");
    for (k, name) in FIELDS.iter().enumerate() {
        let same = a.fields[k]
            .iter()
            .zip(&b.fields[k])
            .all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{what}: field {name} differs");
    }
}

/// Every attribute and dataset of two files bitwise equal, except the case text (which names
/// the output split).
pub fn assert_identical_files(a: &Path, b: &Path) {
    let (ra, rb) = (Reader::open(a).unwrap(), Reader::open(b).unwrap());
    let attrs = |r: &Reader| -> Vec<(String, AttrValue)> {
        r.attrs()
            .unwrap()
            .into_iter()
            .filter(|(n, _)| n != "case_toml")
            .collect()
    };
    assert_eq!(format!("{:?}", attrs(&ra)), format!("{:?}", attrs(&rb)));
    assert_eq!(ra.steps().unwrap(), rb.steps().unwrap());
    for s in ra.steps().unwrap() {
        let (sa, sb) = (ra.step(s).unwrap(), rb.step(s).unwrap());
        assert_eq!(
            format!("{:?}", sa.attrs().unwrap()),
            format!("{:?}", sb.attrs().unwrap())
        );
        let names: Vec<String> = sa.datasets().unwrap().into_iter().map(|d| d.name).collect();
        let names_b: Vec<String> = sb.datasets().unwrap().into_iter().map(|d| d.name).collect();
        assert_eq!(names, names_b);
        for n in names.iter().filter(|n| *n != "phase" && *n != "id") {
            let (x, y) = (sa.read::<f64>(n).unwrap(), sb.read::<f64>(n).unwrap());
            assert!(
                x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()) && x.len() == y.len(),
                "step {s} dataset {n}"
            );
        }
        assert_eq!(sa.read::<u64>("id").unwrap(), sb.read::<u64>("id").unwrap());
        assert_eq!(
            sa.read::<u8>("phase").unwrap(),
            sb.read::<u8>("phase").unwrap()
        );
    }
}
