//! `sph-solve run` under `mpirun -n 1/2/4 --oversubscribe`: the same particle states for every
//! rank count (matched by id), restart on another rank count, per-rank and per-node output that
//! merge to the same file, and a failing rank that ends the job instead of hanging it.
//!
//! The reference is the serial run (one rank takes the serial driver, no MPI message at all), so
//! the parallel layer is checked against the code path without it. Tolerance: 1e-9
//! relative to the largest magnitude of each field after 20 steps.

mod common;

use common::cases::{self, edit};
use common::*;
use std::time::Duration;

/// Run `case_text` for 20 steps on 1 and 2 ranks (per-rank pieces) and 4 ranks (per-node
/// pieces); all final states match the serial one. `expect_migration`: particles change rank.
fn same_on_1_2_4(name: &str, case_text: impl Fn(&str) -> String, expect_migration: bool) {
    let dir = tempfile::tempdir().unwrap();
    let per_rank = write(dir.path(), "rank.toml", &case_text("per-rank"));
    let per_node = write(dir.path(), "node.toml", &case_text("per-node"));
    let mut jobs = run_jobs(dir.path(), &per_rank, &[1, 2], 20);
    jobs.extend(run_jobs(dir.path(), &per_node, &[4], 20));
    assert_eq!(pieces(&jobs[1].out).len(), 2, "per-rank output on 2 ranks");
    assert_eq!(pieces(&jobs[2].out).len(), 1, "per-node output on one node");
    let first = &pieces(&jobs[1].out)[0];
    assert!(
        !expect_migration || piece_ids(first, 0) != piece_ids(first, last_index(&jobs[1].out)),
        "{name}: no particle migrated"
    );
    assert_jobs_match(name, &jobs, 20);
}

#[test]
fn dam_break_is_the_same_on_1_2_4_ranks() {
    same_on_1_2_4("dam break", cases::dam_break, false);
}

#[test]
fn periodic_box_is_the_same_on_1_2_4_ranks() {
    same_on_1_2_4("periodic box", cases::periodic_box, true);
}

/// Surface tension: colour gradients, normals and curvature of particles near the cuts need
/// the neighbours' fields across ranks.
#[test]
fn oscillating_droplet_is_the_same_on_1_2_4_ranks() {
    same_on_1_2_4("oscillating droplet", cases::oscillating_droplet, false);
}

/// Wetting: the contact-angle correction of the normals reads the wall neighbours' fields
/// across ranks.
#[test]
fn contact_angle_is_the_same_on_1_2_4_ranks() {
    same_on_1_2_4("contact angle", cases::contact_angle, false);
}

/// Two phases at density ratio 10 with surface tension in 3D; the droplet straddles the
/// periodic x faces, so interfaces cross both the cuts and the periodic images.
#[test]
fn multiphase_3d_box_is_the_same_on_1_2_4_ranks() {
    same_on_1_2_4("3D multiphase box", cases::multiphase_box_3d, true);
}

/// The halo messages overlapped with the interior work or received before it: bitwise the same
/// states (walls in the dam break; surface-tension normals across ranks and periodic faces in
/// the 3D box), and both the serial one within the bound.
#[test]
fn overlapped_halo_is_bitwise_the_blocking_one() {
    for (name, text) in [
        ("dam break", cases::dam_break("per-rank")),
        ("3D multiphase box", cases::multiphase_box_3d("per-rank")),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let overlapped = write(dir.path(), "a.toml", &text);
        let blocking = write(dir.path(), "b.toml", &format!("{text}overlap = false\n"));
        let mut jobs = run_jobs(&dir.path().join("a"), &overlapped, &[1, 4], 20);
        jobs.extend(run_jobs(&dir.path().join("b"), &blocking, &[4], 20));
        assert_bitwise(
            &last_state(&jobs[1].out),
            &last_state(&jobs[2].out),
            &format!("{name}: overlapped vs blocking halo on 4 ranks"),
        );
        assert_jobs_match(name, &jobs, 20);
    }
}

/// The `f32` force pass (`[numerics] precision = "f32"`) on 1, 2 and 3 ranks: the pair terms
/// come from fixed-point positions relative to the global box's corner, so a rank sees the
/// serial run's f32 inputs and only the f64 sums differ in order (3 ranks give uneven slabs);
/// the runs differ from the same case at f64.
#[test]
fn f32_force_pass_is_the_same_on_1_2_3_ranks() {
    for (name, text, (from, to)) in [
        (
            "periodic box",
            cases::periodic_box("per-rank"),
            ("time = {", "numerics = { precision = \"f32\" }\ntime = {"),
        ),
        (
            "3D multiphase box",
            cases::multiphase_box_3d("per-rank"),
            ("[time]", "[numerics]\nprecision = \"f32\"\n\n[time]"),
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let f64_case = write(dir.path(), "f64.toml", &text);
        let f64_job = run_jobs(&dir.path().join("f64"), &f64_case, &[1], 20);
        let case = write(dir.path(), "f32.toml", &edit(&text, &[(from, to)]));
        let jobs = run_jobs(dir.path(), &case, &[1, 2, 3], 20);
        assert_jobs_match(&format!("{name} at f32"), &jobs, 20);
        assert_ne!(
            last_state(&jobs[0].out).fields[0],
            last_state(&f64_job[0].out).fields[0],
            "{name}: the f32 run is the f64 one (precision key not in effect?)"
        );
    }
}

/// With `sorted = false` the compaction keeps the memory order and removes the migrated
/// particles by itself; 3 ranks give uneven slabs.
#[test]
fn unsorted_layout_is_the_same_on_3_ranks() {
    let text = edit(
        &cases::periodic_box("per-rank"),
        &[("time = {", "numerics = { sorted = false }\ntime = {")],
    );
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "u.toml", &text);
    let jobs = run_jobs(dir.path(), &case, &[1, 3], 20);
    assert_jobs_match("unsorted periodic box", &jobs, 20);
}

/// The 3D benchmark box (periodic on all axes, random velocities) at 16³ particles split
/// 2 × 2 × 2: faces, edges and corners all cross ranks and periodic faces.
#[test]
fn periodic_3d_box_is_the_same_on_8_ranks() {
    let text = cases::periodic_box_3d("per-rank", "process_grid = [2, 2, 2]\n");
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "box3.toml", &text);
    let jobs = run_jobs(dir.path(), &case, &[1, 8], 20);
    assert_eq!(pieces(&jobs[1].out).len(), 8);
    assert_eq!(last_index(&jobs[0].out), last_index(&jobs[1].out));
    assert_jobs_match("3D periodic box", &jobs, 20);
}

/// A liquid slab drifting through an empty periodic box: with a zero threshold the ranks
/// re-balance as soon as the slab has moved a histogram bin, and the state stays the serial one.
#[test]
fn rebalancing_during_the_run_keeps_the_state() {
    let text = edit(
        &cases::periodic_box("per-rank"),
        &[
            (
                "min = [-1.0, -1.0], max = [2.0, 2.0] }",
                "min = [0.1, -1.0], max = [0.3, 2.0] }",
            ),
            (
                "{ type = \"random\", amplitude = 0.5, seed = 11 }",
                "{ type = \"uniform\", value = [5.0, 0.0] }",
            ),
            // c = 4 U: the slab moves ~1.3 dx in 20 steps, across the cut.
            ("gamma = 7.0", "gamma = 7.0\nsound_speed = 20.0"),
        ],
    ) + "process_grid = [2, 1]\nrebalance_threshold = 0.0\nrebalance_interval = 1\n";
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "slab.toml", &text);
    let jobs = run_jobs(dir.path(), &case, &[1, 2], 20);
    assert!(
        jobs[1].log.contains("re-balanced"),
        "no re-balancing logged:\n{}",
        jobs[1].log
    );
    assert_jobs_match("drifting slab", &jobs, 20);
}

#[test]
fn restart_on_another_rank_count_continues() {
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "case.toml", &cases::dam_break("per-rank"));
    let c = case.to_str().unwrap();
    let p = |s: &str| dir.path().join(s).to_str().unwrap().to_string();
    let restart = |from: &str, out: Option<&str>, steps: &str| -> Vec<String> {
        let mut a = vec!["run", "--restart", from, "--from-step", "1"];
        if let Some(o) = out {
            a.extend(["--out", o]);
        }
        a.extend(["--steps", steps]);
        a.into_iter().map(String::from).collect()
    };
    fn args(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }
    run_ok(1, &["run", c, "--out", &p("whole"), "--steps", "20"]);
    run_ok(2, &["run", c, "--out", &p("first"), "--steps", "10"]);
    // 2 pieces → 4 ranks into a new directory, and 2 pieces → 1 rank.
    run_ok(4, &args(&restart(&p("first"), Some(&p("on4")), "10")));
    run_ok(1, &args(&restart(&p("first"), Some(&p("on1")), "10")));
    let whole = state(&dir.path().join("whole"), 1);
    assert_eq!(whole.step, 20);
    let restart_state = state(&dir.path().join("first"), 1);
    // A new directory holds a series of its own, numbered from Step#0 = the state it started
    // from (ParaView's H5Part reader reads steps 0..N only).
    for d in ["on4", "on1"] {
        let merged = dir.path().join(format!("{d}.h5part"));
        sph_h5part::merge(&merged, &pieces(&dir.path().join(d)), 1000).unwrap();
        let steps = sph_h5part::Reader::open(&merged).unwrap().steps().unwrap();
        assert_eq!(steps, vec![0, 1], "restart {d}: steps");
        let start = state(&dir.path().join(d), 0);
        assert_same(&restart_state, &start, &format!("restart {d}: its Step#0"));
        let s = state(&dir.path().join(d), 1);
        assert_same(&whole, &s, &format!("restart {d}"));
    }
    // A step missing from the manifest (a piece was not complete) is refused.
    let manifest = dir.path().join("first").join("db.pieces.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(
        &manifest,
        edit(
            &text,
            &[("complete_steps = [0, 1]", "complete_steps = [0]")],
        ),
    )
    .unwrap();
    let limit = Duration::from_secs(60);
    let (out, _) = mpirun(2, &args(&restart(&p("first"), Some(&p("x")), "1")), limit);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not complete in all pieces"), "{err}");
    std::fs::write(&manifest, text).unwrap();
    // In place on the wrong rank count: refused with the reason, nothing hangs.
    let (out, _) = mpirun(4, &args(&restart(&p("first"), None, "1")), limit);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--out") && err.contains("2 ranks"), "{err}");
    // In place on the same rank count: the pieces and the manifest continue.
    run_ok(2, &args(&restart(&p("first"), None, "10")));
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(text.contains("complete_steps = [0, 1, 2]"), "{text}");
    assert_same(
        &whole,
        &state(&dir.path().join("first"), 2),
        "restart in place",
    );
}

#[test]
fn per_rank_and_per_node_output_merge_to_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let rank = write(dir.path(), "rank.toml", &cases::periodic_box("per-rank"));
    let node = write(dir.path(), "node.toml", &cases::periodic_box("per-node"));
    let on_rank = run_jobs(&dir.path().join("rank"), &rank, &[3], 6);
    let on_node = run_jobs(&dir.path().join("node"), &node, &[3], 6);
    let rank_pieces = pieces(&on_rank[0].out);
    let node_pieces = pieces(&on_node[0].out);
    assert_eq!(rank_pieces.len(), 3);
    assert_eq!(node_pieces.len(), 1);
    let (ma, mb) = (dir.path().join("a.h5part"), dir.path().join("b.h5part"));
    sph_h5part::merge(&ma, &rank_pieces, 1000).unwrap();
    sph_h5part::merge(&mb, &node_pieces, 1000).unwrap();
    assert_identical_files(&ma, &mb);
    assert_eq!(
        sph_h5part::Reader::open(&ma).unwrap().steps().unwrap(),
        vec![0, 1]
    );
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

/// A fresh start on 2 and 4 ranks: every rank generates only its own sub-domain of the lattice
/// (the pieces of Step#0 split the domain along the cut axis, each particle once), and the
/// Step#0 state is the serial one.
#[test]
fn fresh_start_generates_each_sub_domain() {
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "db.toml", &cases::dam_break("per-rank"));
    let jobs = run_jobs(dir.path(), &case, &[1, 2, 4], 1);
    let serial = state(&jobs[0].out, 0);
    for job in &jobs[1..] {
        assert_same(
            &serial,
            &state(&job.out, 0),
            &format!("Step#0 on {} ranks", job.ranks),
        );
        let pieces = pieces(&job.out);
        assert_eq!(pieces.len(), job.ranks);
        let total: usize = pieces.iter().map(|p| piece_ids(p, 0).len()).sum();
        assert_eq!(
            total,
            serial.ids.len(),
            "{} ranks: each particle once",
            job.ranks
        );
        for p in &pieces {
            assert!(
                !piece_ids(p, 0).is_empty(),
                "{}: an empty share",
                p.display()
            );
        }
    }
}
