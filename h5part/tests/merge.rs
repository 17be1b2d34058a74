//! Domain reconstruction: merged pieces equal the concatenation of the pieces.

mod common;

use common::write_file;
use sph_h5part::{merge, Reader};

#[test]
fn merge_of_four_pieces_equals_their_concatenation() {
    let dir = tempfile::tempdir().unwrap();
    let sizes = [1234, 0, 4321, 77];
    let steps = [0, 5, 10];
    let mut first_id = 0;
    let pieces: Vec<_> = sizes
        .iter()
        .enumerate()
        .map(|(rank, &n)| {
            let p = write_file(
                &dir.path().join(format!("piece{rank}.h5part")),
                &steps,
                n,
                100 * rank as u64,
                first_id,
            );
            first_id += n as u64;
            p
        })
        .collect();
    let out = dir.path().join("merged.h5part");
    // A chunk smaller than the pieces: the copy streams.
    merge(&out, &pieces, 100).unwrap();

    let merged = Reader::open(&out).unwrap();
    assert_eq!(merged.steps().unwrap(), steps);
    assert_eq!(
        merged.attrs().unwrap(),
        Reader::open(&pieces[0]).unwrap().attrs().unwrap()
    );
    for &k in &steps {
        let step = merged.step(k).unwrap();
        assert_eq!(step.len().unwrap(), sizes.iter().sum::<usize>());
        assert_eq!(step.time().unwrap(), 0.1 * k as f64);
        assert_eq!(step.solver_step().unwrap(), Some(10 * k));
        let readers: Vec<_> = pieces.iter().map(|p| Reader::open(p).unwrap()).collect();
        let concat_f64 = |name: &str| -> Vec<f64> {
            readers
                .iter()
                .flat_map(|r| r.step(k).unwrap().read::<f64>(name).unwrap())
                .collect()
        };
        for name in ["x", "y", "z"] {
            assert_eq!(step.read::<f64>(name).unwrap(), concat_f64(name), "{name}");
        }
        let phases: Vec<u8> = readers
            .iter()
            .flat_map(|r| r.step(k).unwrap().read::<u8>("phase").unwrap())
            .collect();
        assert_eq!(step.read::<u8>("phase").unwrap(), phases);
        let ids = step.read::<u64>("id").unwrap();
        assert_eq!(
            ids,
            (0..sizes.iter().sum::<usize>() as u64).collect::<Vec<_>>()
        );
    }
}

#[test]
fn merge_rejects_pieces_of_different_steps_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let a = write_file(&dir.path().join("a.h5part"), &[0, 1], 10, 1, 0);
    let b = write_file(&dir.path().join("b.h5part"), &[0, 2], 10, 2, 10);
    let out = dir.path().join("out.h5part");
    let err = merge(&out, &[a, b.clone()], 1000).unwrap_err().to_string();
    assert!(
        err.contains("b.h5part") && err.contains("other steps"),
        "{err}"
    );
    assert!(!out.exists());
}
