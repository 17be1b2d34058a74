//! `sph-solve run` under `mpirun -n 1/2/4 --oversubscribe`: the same particle states for every
//! rank count (matched by id), restart on another rank count, per-rank and per-node output that
//! merge to the same file, and a failing rank that ends the job instead of hanging it.
//!
//! The reference is the serial run (one rank takes the serial driver, no MPI message at all), so
//! the parallel layer is checked against the code path without it. Tolerance (issue 5): 1e-9
//! relative to the largest magnitude of each field after 20 steps.

use sph_h5part::{AttrValue, Reader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_sph-solve");

/// A small dam break: the sample's tank and column at dx = 0.025 (~3 300 water particles).
fn dam_break(split: &str) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../samples/dambreak-2d.toml"
    ))
    .unwrap();
    let text = text
        .replace("name = \"dambreak-2d\"", "name = \"db\"")
        .replace("dx = 0.01", "dx = 0.025");
    assert!(text.contains("dx = 0.025"));
    format!("{text}\n[parallel]\noutput = \"{split}\"\n")
}

/// A periodic 2D box of 56 × 56 particles with random velocities and particle shifting (no
/// walls, no gravity).
fn periodic_box(split: &str) -> String {
    format!(
        r#"name = "pbox"
dimension = 2
dx = 0.01
domain = {{ min = [0.0, 0.0], max = [0.56, 0.56], periodic = [true, true] }}
physics = {{ background_pressure = 1000.0, shifting = 1.0 }}
time = {{ end_time = 1.0, output_interval = 1.0 }}
[[phase]]
name = "water"
kind = "liquid"
rest_density = 1000.0
viscosity = 1.0e-3
gamma = 7.0
[[fluid]]
phase = "water"
shape = {{ type = "box", min = [-1.0, -1.0], max = [2.0, 2.0] }}
velocity = {{ type = "random", amplitude = 0.5, seed = 11 }}
[parallel]
output = "{split}"
"#
    )
}

/// Run `sph-solve` on `n` ranks; a job that does not end within `limit` fails the test.
fn mpirun(n: usize, args: &[&str], limit: Duration) -> (Output, Duration) {
    let start = Instant::now();
    let mut child = Command::new("mpirun")
        .args(["-n", &n.to_string(), "--oversubscribe", BIN])
        .args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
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

fn run_ok(n: usize, args: &[&str]) {
    let (out, _) = mpirun(n, args, Duration::from_secs(120));
    assert!(
        out.status.success(),
        "mpirun -n {n} {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The pieces of a run's output directory (manifest order), or its single series.
fn pieces(dir: &Path) -> Vec<PathBuf> {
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

const FIELDS: [&str; 9] = ["x", "y", "z", "vx", "vy", "vz", "rho", "p", "m"];

/// Output step `index` of all pieces, sorted by id: (ids, phase, fields), plus (time, step).
struct State {
    ids: Vec<u64>,
    phase: Vec<u8>,
    fields: Vec<Vec<f64>>,
    time: f64,
    step: u64,
}

fn state(dir: &Path, index: u64) -> State {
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

/// Largest difference of each field relative to the field's largest magnitude (a vector's
/// components: the largest magnitude of any component).
fn assert_same(a: &State, b: &State, what: &str) {
    assert_eq!(a.ids, b.ids, "{what}: different particle sets");
    assert_eq!(a.phase, b.phase, "{what}: different phases");
    assert_eq!(a.step, b.step, "{what}: different solver steps");
    assert!(
        (a.time - b.time).abs() <= 1e-9 * a.time.abs(),
        "{what}: times {} vs {}",
        a.time,
        b.time
    );
    // Vector components share one scale (the largest magnitude of any component).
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
        let diff = a.fields[k]
            .iter()
            .zip(&b.fields[k])
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            diff <= 1e-9 * scale,
            "{what}: field {name} differs by {diff:e} (scale {scale:e})"
        );
    }
}

/// Run `case` for 20 steps on 1, 2 and 4 ranks; all final states match the serial one.
fn same_on_1_2_4(name: &str, case_text: impl Fn(&str) -> String, expect_migration: bool) {
    let dir = tempfile::tempdir().unwrap();
    let per_rank = write(dir.path(), "rank.toml", &case_text("per-rank"));
    let per_node = write(dir.path(), "node.toml", &case_text("per-node"));
    let out = |n: usize| dir.path().join(format!("n{n}"));
    run_ok(
        1,
        &[
            "run",
            per_rank.to_str().unwrap(),
            "--out",
            out(1).to_str().unwrap(),
            "--steps",
            "20",
        ],
    );
    run_ok(
        2,
        &[
            "run",
            per_rank.to_str().unwrap(),
            "--out",
            out(2).to_str().unwrap(),
            "--steps",
            "20",
        ],
    );
    run_ok(
        4,
        &[
            "run",
            per_node.to_str().unwrap(),
            "--out",
            out(4).to_str().unwrap(),
            "--steps",
            "20",
        ],
    );
    assert_eq!(
        pieces(&out(2)).len(),
        2,
        "per-rank output on 2 ranks has 2 pieces"
    );
    assert_eq!(
        pieces(&out(4)).len(),
        1,
        "per-node output on one node has 1 piece"
    );
    // Particles changed rank during the run (the migration is exercised).
    let owned = |index: u64| -> Vec<u64> {
        let r = Reader::open(&pieces(&out(2))[0]).unwrap();
        let mut ids = r.step(index).unwrap().read::<u64>("id").unwrap();
        ids.sort_unstable();
        ids
    };
    assert!(
        !expect_migration || owned(0) != owned(1),
        "{name}: no particle migrated"
    );
    let serial = state(&out(1), 1);
    assert_eq!(serial.step, 20);
    assert!(serial.fields[3].iter().any(|&v| v != 0.0), "the flow moves");
    for n in [2, 4] {
        assert_same(&serial, &state(&out(n), 1), &format!("{name} on {n} ranks"));
    }
}

#[test]
fn dam_break_is_the_same_on_1_2_4_ranks() {
    same_on_1_2_4("dam break", dam_break, false);
}

#[test]
fn periodic_box_is_the_same_on_1_2_4_ranks() {
    same_on_1_2_4("periodic box", periodic_box, true);
}

/// With `sorted = false` the compaction keeps the memory order and removes the migrated
/// particles by itself; 3 ranks give uneven slabs.
#[test]
fn unsorted_layout_is_the_same_on_3_ranks() {
    let text =
        periodic_box("per-rank").replace("time = {", "numerics = { sorted = false }\ntime = {");
    assert!(text.contains("sorted = false"));
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "u.toml", &text);
    let out = |n: usize| dir.path().join(format!("n{n}"));
    for n in [1, 3] {
        run_ok(
            n,
            &[
                "run",
                case.to_str().unwrap(),
                "--out",
                out(n).to_str().unwrap(),
                "--steps",
                "20",
            ],
        );
    }
    assert_same(
        &state(&out(1), 1),
        &state(&out(3), 1),
        "unsorted periodic box on 3 ranks",
    );
}

/// The 3D benchmark box (periodic on all axes, random velocities) at 16³ particles split
/// 2 × 2 × 2: faces, edges and corners all cross ranks and periodic faces.
#[test]
fn periodic_3d_box_is_the_same_on_8_ranks() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../samples/periodic-box-3d.toml"
    ))
    .unwrap()
    .replace("dx = 0.03125", "dx = 0.0625");
    assert!(text.contains("dx = 0.0625"));
    let text = format!("{text}\n[parallel]\nprocess_grid = [2, 2, 2]\noutput = \"per-rank\"\n");
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "box3.toml", &text);
    let out = |n: usize| dir.path().join(format!("n{n}"));
    for n in [1, 8] {
        run_ok(
            n,
            &[
                "run",
                case.to_str().unwrap(),
                "--out",
                out(n).to_str().unwrap(),
                "--steps",
                "20",
            ],
        );
    }
    assert_eq!(pieces(&out(8)).len(), 8);
    let last = |n: usize| {
        let r = Reader::open(&pieces(&out(n))[0]).unwrap();
        *r.steps().unwrap().last().unwrap()
    };
    assert_eq!(last(1), last(8));
    let (a, b) = (state(&out(1), last(1)), state(&out(8), last(8)));
    assert_eq!(a.step, 20);
    assert_same(&a, &b, "3D periodic box on 8 ranks");
}

/// A liquid slab drifting through an empty periodic box: with a zero threshold the ranks
/// re-balance as soon as the slab has moved a histogram bin, and the state stays the serial one.
#[test]
fn rebalancing_during_the_run_keeps_the_state() {
    let text = periodic_box("per-rank")
        .replace(
            "min = [-1.0, -1.0], max = [2.0, 2.0] }",
            "min = [0.1, -1.0], max = [0.3, 2.0] }",
        )
        .replace(
            "{ type = \"random\", amplitude = 0.5, seed = 11 }",
            "{ type = \"uniform\", value = [5.0, 0.0] }",
        )
        // c = 4 U: the slab moves ~1.3 dx in 20 steps, across the cut.
        .replace("gamma = 7.0", "gamma = 7.0\nsound_speed = 20.0")
        + "process_grid = [2, 1]\nrebalance_threshold = 0.0\nrebalance_interval = 1\n";
    assert!(text.contains("uniform") && text.contains("0.3, 2.0"));
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "slab.toml", &text);
    let out = |n: usize| dir.path().join(format!("n{n}"));
    run_ok(
        1,
        &[
            "run",
            case.to_str().unwrap(),
            "--out",
            out(1).to_str().unwrap(),
            "--steps",
            "20",
        ],
    );
    let (o, _) = mpirun(
        2,
        &[
            "run",
            case.to_str().unwrap(),
            "--out",
            out(2).to_str().unwrap(),
            "--steps",
            "20",
        ],
        Duration::from_secs(120),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = String::from_utf8_lossy(&o.stdout);
    assert!(
        log.contains("re-balanced"),
        "no re-balancing logged:\n{log}"
    );
    assert_same(
        &state(&out(1), 1),
        &state(&out(2), 1),
        "drifting slab on 2 ranks",
    );
}

#[test]
fn restart_on_another_rank_count_continues() {
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "case.toml", &dam_break("per-rank"));
    let c = case.to_str().unwrap();
    let p = |s: &str| dir.path().join(s).to_str().unwrap().to_string();
    run_ok(1, &["run", c, "--out", &p("whole"), "--steps", "20"]);
    run_ok(2, &["run", c, "--out", &p("first"), "--steps", "10"]);
    // 2 pieces → 4 ranks into a new directory, and 2 pieces → 1 rank.
    run_ok(
        4,
        &[
            "run",
            "--restart",
            &p("first"),
            "--from-step",
            "1",
            "--out",
            &p("on4"),
            "--steps",
            "10",
        ],
    );
    run_ok(
        1,
        &[
            "run",
            "--restart",
            &p("first"),
            "--from-step",
            "1",
            "--out",
            &p("on1"),
            "--steps",
            "10",
        ],
    );
    let whole = state(&dir.path().join("whole"), 1);
    assert_eq!(whole.step, 20);
    for d in ["on4", "on1"] {
        let s = state(&dir.path().join(d), 2);
        assert_same(&whole, &s, &format!("restart {d}"));
    }
    // A step missing from the manifest (a piece was not complete) is refused.
    let manifest = dir.path().join("first").join("db.pieces.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(text.contains("complete_steps = [0, 1]"), "{text}");
    std::fs::write(
        &manifest,
        text.replace("complete_steps = [0, 1]", "complete_steps = [0]"),
    )
    .unwrap();
    let (out, _) = mpirun(
        2,
        &[
            "run",
            "--restart",
            &p("first"),
            "--from-step",
            "1",
            "--out",
            &p("x"),
            "--steps",
            "1",
        ],
        Duration::from_secs(60),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not complete in all pieces"), "{err}");
    std::fs::write(&manifest, text).unwrap();
    // In place on the wrong rank count: refused with the reason, nothing hangs.
    let (out, _) = mpirun(
        4,
        &[
            "run",
            "--restart",
            &p("first"),
            "--from-step",
            "1",
            "--steps",
            "1",
        ],
        Duration::from_secs(60),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--out") && err.contains("2 ranks"), "{err}");
    // In place on the same rank count: the pieces and the manifest continue.
    run_ok(
        2,
        &[
            "run",
            "--restart",
            &p("first"),
            "--from-step",
            "1",
            "--steps",
            "10",
        ],
    );
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(text.contains("complete_steps = [0, 1, 2]"), "{text}");
    assert_same(
        &whole,
        &state(&dir.path().join("first"), 2),
        "restart in place",
    );
}

/// Every attribute and dataset of two files, except the case text (which names the split).
fn assert_identical_files(a: &Path, b: &Path) {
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

#[test]
fn per_rank_and_per_node_output_merge_to_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let rank = write(dir.path(), "rank.toml", &periodic_box("per-rank"));
    let node = write(dir.path(), "node.toml", &periodic_box("per-node"));
    let p = |s: &str| dir.path().join(s).to_str().unwrap().to_string();
    run_ok(
        3,
        &[
            "run",
            rank.to_str().unwrap(),
            "--out",
            &p("rank"),
            "--steps",
            "6",
        ],
    );
    run_ok(
        3,
        &[
            "run",
            node.to_str().unwrap(),
            "--out",
            &p("node"),
            "--steps",
            "6",
        ],
    );
    let rank_pieces = pieces(&dir.path().join("rank"));
    let node_pieces = pieces(&dir.path().join("node"));
    assert_eq!(rank_pieces.len(), 3);
    assert_eq!(node_pieces.len(), 1);
    let (ma, mb) = (dir.path().join("a.h5part"), dir.path().join("b.h5part"));
    sph_h5part::merge(&ma, &rank_pieces, 1000).unwrap();
    sph_h5part::merge(&mb, &node_pieces, 1000).unwrap();
    assert_identical_files(&ma, &mb);
    assert_eq!(Reader::open(&ma).unwrap().steps().unwrap(), vec![0, 1]);
}

#[test]
fn a_failing_rank_ends_the_job_with_its_message() {
    let dir = tempfile::tempdir().unwrap();
    // Fluid on the right half shoots out of the open right side: only the rank owning the right
    // sub-domain sees particles leave the domain.
    let case = write(
        dir.path(),
        "escape.toml",
        r#"name = "escape"
dimension = 2
dx = 0.02
domain = { min = [0.0, 0.0], max = [1.0, 0.5] }
time = { end_time = 1.0, output_interval = 1.0 }
[[phase]]
name = "water"
kind = "liquid"
rest_density = 1000.0
viscosity = 1.0e-3
gamma = 7.0
[[fluid]]
phase = "water"
shape = { type = "box", min = [0.6, 0.0], max = [1.0, 0.5] }
velocity = { type = "uniform", value = [10.0, 0.0] }
[parallel]
process_grid = [2, 1]
"#,
    );
    let o = dir.path().join("o");
    let (out, took) = mpirun(
        2,
        &[
            "run",
            case.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
            "--steps",
            "200",
        ],
        Duration::from_secs(60),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("left the domain") && err.contains("rank 1"),
        "{err}"
    );
    assert!(took < Duration::from_secs(30), "took {took:?}");
    // A malformed case fails on every rank, also without a hang.
    let bad = write(dir.path(), "bad.toml", "name = \"bad\"\ndimension = 5\n");
    let (out, _) = mpirun(
        2,
        &["run", bad.to_str().unwrap(), "--out", o.to_str().unwrap()],
        Duration::from_secs(60),
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.toml"));
}
