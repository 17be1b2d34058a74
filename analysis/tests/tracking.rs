//! Tracking a synthetic split and merge, and shedding from wall-attached liquid.

mod common;

use common::*;
use sph_analysis::*;

const DX: f64 = 0.01;

struct Scene {
    cloud: Cloud,
    ids: Vec<u64>,
    contact: Vec<bool>,
}

/// Droplet A (ids from 0) splits at step 1 into a big and a small part and merges back at
/// step 2; wall-attached blob W (ids from 10 000) sheds a detached part at step 1.
fn scene(step: usize) -> Scene {
    let a = lattice_ball([0.3, 0.3, 0.3], 6.0 * DX, DX, true);
    let w = lattice_ball([0.7, 0.7, 0.1], 5.0 * DX, DX, true);
    let mut s = Scene {
        cloud: Cloud::default(),
        ids: Vec::new(),
        contact: Vec::new(),
    };
    for i in 0..a.len() {
        let mut p = [a.x[i], a.y[i], a.z[i]];
        if step == 1 && p[0] > 0.3 + 2.5 * DX {
            p[0] += 6.0 * DX;
        }
        s.cloud.push(p);
        s.ids.push(i as u64);
        s.contact.push(false);
    }
    for i in 0..w.len() {
        let mut p = [w.x[i], w.y[i], w.z[i]];
        let shed = step >= 1 && p[1] > 0.7 + 2.5 * DX;
        if shed {
            p[1] += 5.0 * DX;
        }
        s.cloud.push(p);
        s.ids.push(10_000 + i as u64);
        s.contact.push(!shed);
    }
    s
}

fn analysis(step: u64, time: f64, s: &Scene) -> StepAnalysis {
    let set = ParticleSet {
        x: s.cloud.x.clone(),
        y: s.cloud.y.clone(),
        z: s.cloud.z.clone(),
        particle_id: Some(s.ids.clone()),
        ..Default::default()
    };
    let clusters = label_clusters(
        &set.positions(Dim::Three),
        Some(&s.ids),
        &CclParams {
            link_length: 1.5 * DX,
            periodic: Periodic::none(),
        },
    )
    .unwrap();
    let rp = RecordParams {
        dim: Dim::Three,
        dx: DX,
        periodic: Periodic::none(),
        rest_density: None,
    };
    let records = droplet_records(&set, &clusters, Some(&s.contact), &rp, step, time);
    StepAnalysis {
        step,
        time,
        records,
        clusters,
        particle_ids: Some(s.ids.clone()),
    }
}

fn label_of(a: &StepAnalysis, min_id: u64) -> u32 {
    a.records
        .iter()
        .find(|r| r.min_particle_id == min_id)
        .unwrap()
        .droplet
}

#[test]
fn split_merge_and_shedding_are_found() {
    let steps: Vec<StepAnalysis> = (0..3)
        .map(|k| analysis(k as u64, 1e-3 * k as f64, &scene(k)))
        .collect();
    assert_eq!(steps[0].records.len(), 2);
    assert_eq!(steps[1].records.len(), 4);
    assert_eq!(steps[2].records.len(), 3);
    let mut tracker = Tracker::new(TrackParams::default());
    let path = std::path::Path::new("in-memory");
    for s in &steps {
        tracker.push(path, s).unwrap();
    }
    let t = tracker.finish();
    let kinds: Vec<(EventKind, u64)> = t.events.iter().map(|e| (e.kind, e.step)).collect();
    assert_eq!(
        kinds,
        vec![
            (EventKind::Breakup, 1),
            (EventKind::Breakup, 1),
            (EventKind::Coalescence, 2)
        ]
    );
    let a0 = label_of(&steps[0], 0);
    let split = t
        .events
        .iter()
        .find(|e| e.kind == EventKind::Breakup && e.parents == vec![a0])
        .unwrap();
    assert_eq!(split.children.len(), 2);
    assert!(!split.sheds_from_wall);
    let a_centre = steps[0].records[a0 as usize].centre;
    assert_eq!(split.location, a_centre);
    let shed = t
        .events
        .iter()
        .find(|e| e.kind == EventKind::Breakup && e.parents == vec![label_of(&steps[0], 10_000)])
        .unwrap();
    assert!(shed.sheds_from_wall);
    assert_eq!(t.wall_breakups, 1);
    assert!((t.duration - 2e-3).abs() < 1e-15);
    assert!((t.wall_breakup_frequency - 500.0).abs() < 1e-9);
    let merge = &t.events[2];
    assert_eq!(merge.parents.len(), 2);
    assert_eq!(merge.previous_step, 1);
    // The big part of A continues A's track through the split and the merge.
    let track_of = |step: u64, min_id: u64| {
        t.trajectories
            .iter()
            .find(|p| p.record.step == step && p.record.min_particle_id == min_id)
            .unwrap()
            .track
    };
    assert_eq!(track_of(0, 0), track_of(1, 0));
    assert_eq!(track_of(1, 0), track_of(2, 0));
    let small = t
        .trajectories
        .iter()
        .filter(|p| p.record.step == 1 && p.record.min_particle_id < 10_000)
        .map(|p| p.track)
        .max()
        .unwrap();
    assert_ne!(small, track_of(0, 0));
    assert_eq!(t.trajectories.len(), 2 + 4 + 3);
    let csv = t.events_csv();
    assert!(csv.starts_with("kind,previous_step,step,time,"));
    assert_eq!(csv.lines().count(), 4);
}

#[test]
fn shared_particles_counts_overlaps() {
    let before = vec![(1, 0), (2, 0), (3, 1), (5, 1)];
    let after = vec![(1, 4), (2, 3), (3, 3), (4, 0), (5, 3)];
    assert_eq!(
        shared_particles(&before, &after, 1),
        vec![(0, 3, 1), (0, 4, 1), (1, 3, 2)]
    );
    assert_eq!(shared_particles(&before, &after, 2), vec![(1, 3, 2)]);
}

#[test]
fn tracking_a_file_matches_in_memory_and_needs_ids() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("split.h5part");
    let data: Vec<StepData> = (0..3)
        .map(|k| {
            let s = scene(k);
            StepData {
                time: 1e-3 * k as f64,
                phase: vec![1; s.cloud.len()],
                id: s.ids.clone(),
                cloud: s.cloud,
                velocity: None,
            }
        })
        .collect();
    write_h5part(&path, DX, 3, &data);
    let reader = sph_h5part::Reader::open(&path).unwrap();
    let mut seen = Vec::new();
    let t = track(
        &reader,
        &[0, 1, 2],
        &Params::default(),
        &TrackParams::default(),
        |s| seen.push(s),
    )
    .unwrap();
    assert_eq!(seen, vec![0, 1, 2]);
    let kinds: Vec<EventKind> = t.events.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        vec![
            EventKind::Breakup,
            EventKind::Breakup,
            EventKind::Coalescence
        ]
    );
    // No walls in the file: nothing sheds from a wall.
    assert_eq!(t.wall_breakups, 0);
    let written = t.write(&dir.path().join("track")).unwrap();
    assert_eq!(written.len(), 2);

    // A file without `id` cannot be tracked.
    let no_id = dir.path().join("no_id.h5part");
    let mut w = sph_h5part::Writer::create(&no_id, Default::default()).unwrap();
    w.set_attr("dx", DX).unwrap();
    let mut st = w.begin_step(0, 0.0, 0).unwrap();
    for n in ["x", "y", "z"] {
        st.write(n, &[0.0f64, 0.001]).unwrap();
    }
    st.write("phase", &[1u8, 1]).unwrap();
    st.commit().unwrap();
    w.finish().unwrap();
    let reader = sph_h5part::Reader::open(&no_id).unwrap();
    let e = track(
        &reader,
        &[0],
        &Params::default(),
        &TrackParams::default(),
        |_| {},
    )
    .unwrap_err();
    assert!(matches!(e, Error::NoParticleIds { .. }), "{e}");
    assert!(e.to_string().contains("no_id.h5part"));
}
