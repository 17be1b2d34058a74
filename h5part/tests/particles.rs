//! The phase mask and the masked column reads of [`sph_h5part::particles`] against the whole
//! columns filtered in memory, at chunk lengths that do and do not divide the step.

mod common;

use common::*;
use sph_h5part::schema::{PHASE_GAS, PHASE_LIQUID, PHASE_WALL};
use sph_h5part::{Columns, Reader};

fn pick<T: Copy>(values: &[T], mask: &[bool]) -> Vec<T> {
    values
        .iter()
        .zip(mask)
        .filter_map(|(&v, &m)| m.then_some(v))
        .collect()
}

#[test]
fn masked_particles_equal_the_filtered_columns() {
    let dir = tempfile::tempdir().unwrap();
    let n = 5003;
    let path = write_file(&dir.path().join("p.h5part"), &[0], n, 3, 100);
    let c = columns(3, n, 100);
    let reader = Reader::open(&path).unwrap();
    for chunk in [1, 7, 1000, 1 << 20] {
        let step = reader.step(0).unwrap().with_chunk_len(chunk);
        let phases = step.phase_mask(&[PHASE_LIQUID, PHASE_WALL]).unwrap();
        let want: Vec<bool> = c.phase.iter().map(|&p| p != PHASE_GAS).collect();
        assert_eq!(phases.as_slice(), want.as_slice());
        assert_eq!(phases.selected(), want.iter().filter(|&&m| m).count());
        for p in [PHASE_GAS, PHASE_LIQUID, PHASE_WALL] {
            let count = c.phase.iter().filter(|&&q| q == p).count();
            assert_eq!(phases.count(p), count);
        }

        let set = step
            .read_particles(phases.as_slice(), Columns::all(3))
            .unwrap();
        assert_eq!(set.x, pick(&c.x, &want));
        assert_eq!(set.y, pick(&c.y, &want));
        assert_eq!(set.z, pick(&c.z, &want));
        assert_eq!(set.particle_id, Some(pick(&c.id, &want)));
        // The file has no velocity, mass or density: absent, not an error.
        assert_eq!((set.velocity, set.mass, set.density), (None, None, None));

        let flat = step
            .read_particles(phases.as_slice(), Columns::positions(2))
            .unwrap();
        assert_eq!(flat.x, set.x);
        assert!(flat.z.is_empty() && flat.particle_id.is_none());

        let mut streamed = Vec::new();
        step.for_each_masked_chunk::<sph_h5part::Error>(
            want.as_slice(),
            &["x"],
            chunk,
            |start, cols| {
                assert!(cols[0].len() <= chunk);
                let window = &want[start..start + cols[0].len()];
                assert!(
                    window.iter().any(|&m| m),
                    "a chunk without a selected particle was read"
                );
                streamed.extend(pick(&cols[0], window));
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(streamed, set.x);
    }
}

#[test]
fn a_missing_phase_column_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-phase.h5part");
    let mut w = sph_h5part::Writer::create(&path, Default::default()).unwrap();
    let mut s = w.begin_step(0, 0.0, 0).unwrap();
    s.write("x", &[0.0f64, 1.0]).unwrap();
    s.commit().unwrap();
    w.finish().unwrap();
    let reader = Reader::open(&path).unwrap();
    let e = reader
        .step(0)
        .unwrap()
        .phase_mask(&[1])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no-phase.h5part") && e.contains("`phase`"),
        "{e}"
    );
    assert!(reader.phase_names().unwrap().is_empty());
}
